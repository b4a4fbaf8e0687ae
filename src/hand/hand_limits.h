#pragma once
/// @file hand/hand_limits.h
/// @brief Private limits of hand models, shared by the geometry
///        (hand_model.cpp) and the hand-file reader (hand_yaml.cpp).

#include <cstddef>

namespace graspability::detail {

/// Limits that keep the quadratic simplicity and symmetry checks (and every
/// later rasterisation) bounded for any input: far above any real gripper.
constexpr std::size_t kMaxFingers = 64;
constexpr std::size_t kMaxPolygonVertices = 10000;

}  // namespace graspability::detail
