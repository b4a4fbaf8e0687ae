#pragma once
/// @file format_util.h
/// @brief Private helper shared by the search modules (evaluator.cpp,
///        refine.cpp) for numbers in error messages.

#include <sstream>
#include <string>

namespace graspability::detail {

/// A number as error messages print it: up to 10 significant digits, so that
/// the value a user passed is recognisable ("0.0005", "1e+300", "nan").
inline std::string formatNumber(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

}  // namespace graspability::detail
