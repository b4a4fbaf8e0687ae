#pragma once
/// @file detail/angles.h
/// @brief Private: π and angle wrapping, one home for every module.

#include <cmath>

namespace graspability::detail {

constexpr double kPi = 3.14159265358979323846;  ///< π
constexpr double kTwoPi = 2.0 * kPi;            ///< 2π
constexpr double kDegToRad = kPi / 180.0;       ///< radians per degree
constexpr double kRadToDeg = 180.0 / kPi;       ///< degrees per radian

/// `a` wrapped to [0, period) (radians; period > 0): a state angle on the
/// hand's symmetry period. Exactly 0 for a multiple of the period, never `period`.
inline double wrapAngle(double a, double period) {
  double w = std::fmod(a, period);
  if (w < 0) w += period;
  if (w >= period) w -= period;
  return w;
}

/// An angle difference wrapped to [−π, π] (IEEE remainder by 2π): the
/// signed distance between two directions.
inline double wrapAngleDifference(double a) { return std::remainder(a, kTwoPi); }

}  // namespace graspability::detail
