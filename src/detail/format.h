#pragma once
/// @file detail/format.h
/// @brief Private helper: numbers in error messages (one home for the
///        search, hand, and io modules).

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <locale>
#include <string>
#include <vector>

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

/// Parses `text` as exactly `count` comma-separated finite numbers (C locale)
/// into `out`. On failure returns false; `bad_token` (if not null) receives
/// the first token that is not a finite number, or is left empty when the
/// count is wrong. One parser for the CLI's and the eval manifest's number lists.
inline bool parseFiniteNumbers(const std::string& text, std::size_t count, std::vector<double>& out,
                               std::string* bad_token = nullptr) {
  out.clear();
  if (bad_token) bad_token->clear();
  std::stringstream in(text);
  in.imbue(std::locale::classic());
  std::string tok;
  while (std::getline(in, tok, ',')) {
    std::istringstream t(tok);
    t.imbue(std::locale::classic());
    double v = 0;
    t >> v;
    if (t.fail() || !(t >> std::ws).eof() || !std::isfinite(v)) {
      if (bad_token) *bad_token = tok;
      return false;
    }
    out.push_back(v);
  }
  return out.size() == count;
}

}  // namespace graspability::detail
