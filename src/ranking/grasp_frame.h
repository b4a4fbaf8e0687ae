#pragma once
/// @file ranking/grasp_frame.h
/// @brief Internal helpers shared by grasp.cpp and grasp_verifier.cpp.

#include <graspability/ranking/grasp.h>

#include <cmath>

namespace graspability::detail {

/// Camera-frame directions of the unrotated hand frame's x and y axes of a
/// grasp. The grasp's closing axis is finger 0's outward direction φ0, so the
/// hand-frame x axis is the closing axis rotated back by φ0 about the approach.
inline void graspHandAxes(const Grasp& grasp, const HandModel& hand, Eigen::Vector3d& ex,
                          Eigen::Vector3d& ey) {
  const double phi0 = hand.fingers().empty() ? 0.0 : hand.fingers().front().direction_rad;
  const double c = std::cos(phi0), s = std::sin(phi0);
  ex = c * grasp.closing() - s * grasp.breadth();
  ey = s * grasp.closing() + c * grasp.breadth();
}

/// Camera-frame point of hand-frame point `p` (unrotated hand frame, metres) in
/// the plane of the fingertips of `grasp`.
inline Eigen::Vector3d graspHandPoint(const Grasp& grasp, const Eigen::Vector3d& ex,
                                      const Eigen::Vector3d& ey, const Eigen::Vector2d& p) {
  return grasp.position_m + p.x() * ex + p.y() * ey;
}

}  // namespace graspability::detail
