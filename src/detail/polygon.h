#pragma once
/// @file detail/polygon.h
/// @brief Private: the shoelace formula, one home for the hand model
///        (polygonArea()) and the template rasteriser (template_bank.cpp).

#include <cstddef>

namespace graspability::detail {

/// Signed area of the polygon `p` (a vector of vertices; positive when
/// counter-clockwise); `x(v)` and `y(v)` read a vertex's coordinates. 0 for
/// fewer than 3 vertices.
template <typename Points, typename GetX, typename GetY>
double shoelaceArea(const Points& p, GetX x, GetY y) {
  const std::size_t n = p.size();
  if (n < 3) return 0.0;
  double twice = 0.0;
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) twice += x(p[j]) * y(p[i]) - x(p[i]) * y(p[j]);
  return 0.5 * twice;
}

}  // namespace graspability::detail
