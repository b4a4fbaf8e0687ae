#pragma once
// Test-only helpers: an independent brute-force check of grasps against the
// input points (no point grid, no height map), used by every scene test.
#include <graspability/ranking/grasp.h>
#include <graspability/hand/hand_model.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <string>
#include <vector>

namespace graspability::test {

struct PointCheck {
  int finger_points = 0;  ///< points inside a finger prism above the fingertips
  int gap_points = 0;     ///< points inside the contact region above the fingertips
};

/// Brute force over every finite point: in the grasp frame (closing, breadth,
/// approach) a point at height z_up = −(p − position)·approach > 0 above the
/// fingertips whose (closing, breadth) coordinates fall inside a finger
/// polygon (or the contact polygon) is counted.
PointCheck bruteForceCheck(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Grasp& grasp,
                           const HandModel& hand);

/// Even-odd point-in-polygon test.
bool insidePolygon(const Polygon2d& polygon, const Eigen::Vector2d& point);

/// Source-tree path of a bundled file (clouds/, hands/).
std::string sourcePath(const std::string& relative);
/// Path in ../shared/data, or "" when the data folder is absent.
std::string dataPath(const std::string& relative);

}  // namespace graspability::test
