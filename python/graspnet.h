#pragma once
// Grasps in the layout of graspnetAPI (GraspNet-1Billion): a GraspGroup row
// [score, width, height, depth, rotation_matrix (9, row-major), translation (3),
// object_id] and the gripper pose it describes, for the Python module's
// to_graspnet() and to_graspnet_poses().
//
// GraspNet's gripper frame: x is the approach (the fingers reach `depth`
// beyond the translation along +x), y the closing axis (the fingers' inner
// faces at y = +-width/2), z = x cross y (the fingers are `height` thick
// along it). Ours: columns closing, breadth, approach, with position_m at the
// fingertips' deepest point. So GraspNet's rotation is (approach, closing,
// breadth), its translation position_m - insertion_depth_m * approach (the
// grasp level h on the approach line), depth the insertion depth,
// width the opening width and height the finger breadth; metres.

#include <graspability/ranking/grasp.h>

#include <Eigen/Core>

#include <array>

namespace graspability::python {

/// Length of a graspnetAPI grasp row (GRASP_ARRAY_LEN).
constexpr int kGraspNetRowLength = 17;

/// The GraspNet gripper pose of `g`: rotation (approach, closing, breadth) and
/// translation position_m - insertion_depth_m * approach, metres.
Eigen::Matrix4d graspNetPose(const Grasp& g);

/// The graspnetAPI row of `g`: `height_m` is the hand's finger breadth,
/// object_id as given.
std::array<double, kGraspNetRowLength> graspNetRow(const Grasp& g, double height_m, int object_id);

}  // namespace graspability::python
