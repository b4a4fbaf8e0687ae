#pragma once
/// @file ranking/grasp.h
/// @brief A 3D grasp in the camera frame (docs/method.md, "Frames and grasps")
///        and back-projection of height-map candidates.

#include <graspability/hand/hand_model.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace graspability {

/// @brief One grasp, camera frame, metres and radians.
struct Grasp {
  /// Midway between the fingertips at their deepest point (height h − w).
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  /// Columns: closing axis (finger 0's outward direction), finger-breadth axis,
  /// approach axis. Right-handed.
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  double opening_width_m = 0;    ///< d, metres
  double insertion_depth_m = 0;  ///< w, metres
  double level_m = 0;            ///< h, metres, in height-map heights (HeightMapFrame)
  double score = 0;              ///< G in [0, 1], dimensionless
  double angle_rad = 0;          ///< θ in the height-map plane, radians
  Eigen::Vector2d pixel{0, 0};   ///< height-map cell coordinates (col, row) of the centre, cells
  int rank = 0;                  ///< 1 = best

  /// Closing axis (unit, camera frame): rotation column 0.
  Eigen::Vector3d closing() const { return rotation.col(0); }
  /// Finger-breadth axis (unit, camera frame): rotation column 1.
  Eigen::Vector3d breadth() const { return rotation.col(1); }
  /// Approach axis (unit, camera frame; the gripper moves along it): rotation column 2.
  Eigen::Vector3d approach() const { return rotation.col(2); }
  /// The rotation as a unit quaternion (camera frame).
  Eigen::Quaterniond quaternion() const { return Eigen::Quaterniond(rotation).normalized(); }
  /// Camera-frame fingertip centres (contact-edge centres at depth h − w), metres.
  std::vector<Eigen::Vector3d> fingertips(const HandModel& hand) const;
  /// Each finger as a prism, in the grasp's frame, metres: its cross-section's
  /// corners at the fingertips' depth, then the same corners `height_m` back
  /// along the approach (2·n points for an n-gon).
  std::vector<std::vector<Eigen::Vector3d>> fingerPrisms(const HandModel& hand,
                                                         double height_m) const;
  /// The grasp as a rigid transform: rotation (closing, breadth, approach) and
  /// translation position_m, in the grasp's frame (camera, or the frame of
  /// transformGrasp()).
  Eigen::Isometry3d pose() const;
  /// The tool-centre point: `tcp_offset_m` back from position_m along the
  /// approach (towards the robot; 0 = the fingertip midpoint itself), metres.
  Eigen::Vector3d tcpPosition_m(double tcp_offset_m) const {
    return position_m - tcp_offset_m * approach();
  }
  /// The pre-grasp point: `distance_m` further back than the TCP along the
  /// approach (the robot moves from there along approach() to tcpPosition_m()).
  Eigen::Vector3d pregraspPosition_m(double tcp_offset_m, double distance_m) const {
    return tcpPosition_m(tcp_offset_m) - distance_m * approach();
  }
};

/// Why `transform` is not a rigid transform in metres ("" if it is): every
/// entry finite, last row 0 0 0 1, rotation orthonormal (max |RᵀR − I| <=
/// 1e-4) with determinant +1, translation under 100 m (a pose in millimetres
/// is refused).
std::string rigidTransformProblem(const Eigen::Matrix4d& transform);

/// `grasp` in another frame: position_m, rotation (and so fingertips())
/// mapped by `target_from_camera` (e.g. the camera-to-robot-base pose of a
/// hand-eye calibration); level_m, angle_rad and pixel stay height-map
/// quantities.
/// @throws std::invalid_argument if rigidTransformProblem() finds a problem.
Grasp transformGrasp(const Grasp& grasp, const Eigen::Isometry3d& target_from_camera);

/// Parameters of the final ranking.
struct RankingParams {
  int top_k = 10;  ///< grasps returned at most
  /// Two candidates closer than this (centre distance, metres) are the same
  /// grasp; the weaker is suppressed. <= 0: automatic = half the smallest opening.
  double nms_distance_m = 0.0;
  /// false: the ranking suppresses nothing, every candidate (state, level,
  /// cell) is a grasp of its own and nms_distance_m is unused (the bench's
  /// reference keeps its near-ties this way). `detect` always suppresses; the
  /// PCL class follows setRankingParams(); the refinement's choice of the
  /// candidates it refines always suppresses.
  bool suppress = true;
};

}  // namespace graspability
