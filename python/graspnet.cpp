// Grasps in the layout of graspnetAPI (graspnet.h).

#include "graspnet.h"

namespace graspability::python {

Eigen::Matrix4d graspNetPose(const Grasp& g) {
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  t.block<3, 1>(0, 0) = g.approach();
  t.block<3, 1>(0, 1) = g.closing();
  t.block<3, 1>(0, 2) = g.breadth();
  t.block<3, 1>(0, 3) = g.position_m - g.insertion_depth_m * g.approach();
  return t;
}

std::array<double, kGraspNetRowLength> graspNetRow(const Grasp& g, double height_m, int object_id) {
  const Eigen::Matrix4d pose = graspNetPose(g);
  std::array<double, kGraspNetRowLength> row{};
  row[0] = g.score;
  row[1] = g.opening_width_m;
  row[2] = height_m;
  row[3] = g.insertion_depth_m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) row[static_cast<std::size_t>(4 + 3 * r + c)] = pose(r, c);
  }
  for (int i = 0; i < 3; ++i) row[static_cast<std::size_t>(13 + i)] = pose(i, 3);
  row[16] = object_id;
  return row;
}

}  // namespace graspability::python
