#pragma once
/// @file ranking/metrics.h
/// @brief The detection error of the paper's eq. 13 (Mano et al. 2019).

#include <graspability/hand/hand_model.h>
#include <graspability/ranking/grasp.h>

#include <Eigen/Core>

#include <vector>

namespace graspability {

/// Detection error of the paper's eq. 13 between two grasps of the same hand:
/// sqrt(Σ_i |R_i − A_i|²) over matching fingertip positions, where the
/// fingertips are given in a common metric frame. The finger correspondence
/// that minimises the error over the hand's symmetry (cyclic shifts) is used.
/// Metres, like the fingertips. @throws std::invalid_argument if the two
/// lists differ in size or are empty.
double detectionError(const std::vector<Eigen::Vector2d>& reference_fingertips,
                      const std::vector<Eigen::Vector2d>& detected_fingertips);

/// Eq. 13 for fingertips in a common 3D frame (metres); the same
/// minimisation over cyclic shifts. @throws std::invalid_argument like the 2D one.
double detectionError(const std::vector<Eigen::Vector3d>& reference_fingertips,
                      const std::vector<Eigen::Vector3d>& detected_fingertips);

/// Eq. 13: sqrt(Σ_k |R_k − A_k|²) over the fingertip centres of the two grasps
/// (camera frame), minimised over the cyclic relabellings of the fingers (the
/// hand's symmetry), in metres.
/// @throws std::invalid_argument if the hands give different finger counts.
double detectionError_m(const Grasp& reference, const Grasp& detected, const HandModel& hand);

}  // namespace graspability
