#pragma once
// The grasps of the `graspability` Python module (Grasp objects) and the
// arrays made of them: poses, image pixels and GraspNet rows.

#include <graspability/hand/hand_model.h>
#include <graspability/ranking/grasp.h>

#include "graspnet.h"

#include <Eigen/Core>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <array>
#include <functional>
#include <optional>
#include <vector>

namespace graspability::python {

namespace py = pybind11;

/// One grasp with the values the JSON output holds for it.
struct PyGrasp {
  Grasp grasp;
  std::vector<Eigen::Vector3d> fingertips_m;
  Eigen::Vector3d tcp_position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d pregrasp_position_m = Eigen::Vector3d::Zero();
  /// (u, v) = (column, row) of position_m in the input's image, as the JSON's
  /// "image_pixel"; none for an input without an image (unorganized points).
  std::optional<Eigen::Vector2d> image_pixel;
  HandType hand_type = HandType::Parallel;
  double finger_breadth_m = 0;  ///< the hand's: GraspNet's "height"
};

/// The row of to_graspnet(); ValueError unless the grasp is a parallel hand's
/// (a GraspNet gripper is one).
std::array<double, kGraspNetRowLength> graspNetRowOf(const PyGrasp& g, int object_id);

/// The (K, 17) float32 array of to_graspnet().
py::array_t<float> graspNetArray(const std::vector<PyGrasp>& grasps, int object_id);

/// (K, 4, 4) of one 4x4 matrix per grasp.
py::array_t<double> poseArray(const std::vector<PyGrasp>& grasps,
                              const std::function<Eigen::Matrix4d(const Grasp&)>& pose);

/// Grasp.image_pixel: (u, v) or None.
py::object imagePixelOf(const PyGrasp& g);

}  // namespace graspability::python
