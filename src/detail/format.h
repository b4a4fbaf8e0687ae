#pragma once
/// @file detail/format.h
/// @brief Private helper: numbers in error messages (one home for the
///        search, hand, and io modules).

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

namespace graspability::detail {

/// A number as error messages print it: up to `significant_digits` significant
/// digits (default 10), so that the value a user passed is recognisable
/// ("0.0005", "1e+300", "nan").
inline std::string formatNumber(double v, int significant_digits = 10) {
  std::ostringstream s;
  s.precision(significant_digits);
  s << v;
  return s.str();
}

/// Shortest decimal text (15 to 17 significant digits) that reads back to
/// exactly `v`: numbers written to files that are read again (hand files).
inline std::string formatShortest(double v) {
  char buf[64];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof(buf), "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

}  // namespace graspability::detail
