#pragma once
/// @file hand/hand_limits.h
/// @brief Private limits of hand models, shared by the geometry
///        (hand_model.cpp) and the hand-file reader (hand_yaml.cpp).

#include <cstddef>

namespace graspability::detail {

/// Limits that keep the quadratic simplicity and symmetry checks (and every
/// later rasterisation) bounded for any input: far above any real gripper.
constexpr std::size_t kMaxFingers = 64;
// Vertex caps bound the O(n^2) simplicity check (at most ~5e5 segment pairs
// per finger) and the template rendering cost of a hostile hand file (YAML
// aliases can repeat one large finger many times).
constexpr std::size_t kMaxPolygonVertices = 1000;
constexpr std::size_t kMaxTotalVertices = 4096;

}  // namespace graspability::detail
