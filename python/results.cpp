// The grasps of the `graspability` Python module and their arrays (results.h).

#include "results.h"

#include <string>

namespace graspability::python {

/// The row of to_graspnet(): a GraspNet gripper is a parallel hand.
std::array<double, kGraspNetRowLength> graspNetRowOf(const PyGrasp& g, int object_id) {
  if (g.hand_type != HandType::Parallel) {
    throw py::value_error(
        "to_graspnet() needs a parallel hand (GraspNet's grasps are two-finger grasps); these "
        "grasps are of a " +
        std::string(g.hand_type == HandType::ThreeFinger ? "three_finger" : "polygon") + " hand");
  }
  return graspNetRow(g.grasp, g.finger_breadth_m, object_id);
}

/// The (K, 17) float32 array of to_graspnet().
py::array_t<float> graspNetArray(const std::vector<PyGrasp>& grasps, int object_id) {
  py::array_t<float> a(
      {static_cast<py::ssize_t>(grasps.size()), static_cast<py::ssize_t>(kGraspNetRowLength)});
  auto m = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    const auto row = graspNetRowOf(grasps[i], object_id);
    for (int j = 0; j < kGraspNetRowLength; ++j) {
      m(static_cast<py::ssize_t>(i), j) = static_cast<float>(row[static_cast<std::size_t>(j)]);
    }
  }
  return a;
}

/// (K, 4, 4) of one 4x4 matrix per grasp.
py::array_t<double> poseArray(const std::vector<PyGrasp>& grasps,
                              const std::function<Eigen::Matrix4d(const Grasp&)>& pose) {
  py::array_t<double> a({static_cast<py::ssize_t>(grasps.size()), py::ssize_t{4}, py::ssize_t{4}});
  auto m = a.mutable_unchecked<3>();
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    const Eigen::Matrix4d t = pose(grasps[i].grasp);
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(static_cast<py::ssize_t>(i), r, c) = t(r, c);
  }
  return a;
}

/// Grasp.image_pixel: (u, v) or None.
py::object imagePixelOf(const PyGrasp& g) {
  if (!g.image_pixel) return py::none();
  return py::make_tuple((*g.image_pixel)[0], (*g.image_pixel)[1]);
}

}  // namespace graspability::python
