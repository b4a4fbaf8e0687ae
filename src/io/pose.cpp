/// @file io/pose.cpp
/// @brief loadPose(): a camera pose (4x4 or 3x4 text matrix, camera to robot
///        base) for grasps in the robot's frame.

#include <graspability/io/io.h>

#include "io/input_file.h"
#include "io/io_util.h"

#include <stdexcept>
#include <string>
#include <vector>

namespace graspability {

Eigen::Isometry3d loadPose(const std::string& path) {
  using io_detail::quoted;
  const std::string forms =
      "a camera pose file holds the camera-to-base transform as a 4x4 matrix (16 numbers, "
      "row-major, last row 0 0 0 1) or its top 3x4 rows (12 numbers), in metres";
  const std::string text = detail::readSmallInput(path, "camera pose", 1 << 20);
  std::vector<double> v;
  if (!io_detail::parseNumberList(text, v)) {
    throw std::runtime_error("camera pose file " + quoted(path) +
                             " holds text that is not a number; " + forms);
  }
  if (v.size() != 16 && v.size() != 12) {
    throw std::runtime_error("camera pose file " + quoted(path) + " holds " +
                             std::to_string(v.size()) + " numbers; " + forms);
  }
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  for (std::size_t i = 0; i < v.size(); ++i)
    m(static_cast<int>(i / 4), static_cast<int>(i % 4)) = v[i];
  const std::string problem = rigidTransformProblem(m);
  if (!problem.empty()) {
    throw std::runtime_error("camera pose file " + quoted(path) +
                             " is not a rigid transform in metres: " + problem + "; " + forms);
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.matrix() = m;
  return pose;
}

}  // namespace graspability
