// The `graspability` Python module: hands, point clouds and depth images as
// NumPy arrays in, ranked grasps as NumPy arrays and Grasp objects out.
//
// detect() and detect_depth() run GraspabilityEstimation<pcl::PointXYZ>, set
// up by configureEstimation() (detect/detect_settings.h) exactly as
// `graspability detect` sets it up, so the same input and options give the
// same grasps as the CLI. Options are keyword arguments named and measured
// like the CLI's flags (--width-step-mm is width_step_mm=, in mm), read from
// the same option table (options.cpp, detect/detect_options.h); the array
// conversions are in conversions.cpp, the Grasp objects and the arrays made
// of them (poses, image pixels, GraspNet rows) in results.cpp and graspnet.cpp.

#include <graspability/graspability_estimation.h>
#include <graspability/hand/hand_lookup.h>
#include <graspability/hand/hand_model.h>
#include <graspability/io/io.h>
#include <graspability/method.h>
#include <graspability/version.h>

#include <graspability/detail/points.h>

#include "detail/angles.h"
#include "detect/detect_settings.h"

#include "conversions.h"
#include "graspnet.h"
#include "options.h"
#include "results.h"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <opencv2/core/mat.hpp>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/operators.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <future>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace py = pybind11;

namespace graspability::python {
namespace {

using detail::kPi;

/// Millimetres of a length in metres, for repr ("%g").
std::string mm(double m) { return shortNumber(m * 1000.0); }

// ---------------------------------------------------------------------------
// Hands.

/// Hand.parallel() and Hand.three_finger(): the YAML text of a hand file with
/// these keys, read by the hand-file reader (same units, checks and messages).
HandModel builtinHand(const char* type, const char* where, double finger_width_mm,
                      double finger_breadth_mm, double opening_min_mm, double opening_max_mm,
                      double insertion_depth_mm, std::optional<double> min_grip_depth_mm) {
  std::ostringstream yaml;
  yaml << "type: " << type << "\n"
       << "finger_width_mm: " << exactNumber(finger_width_mm) << "\n"
       << "finger_breadth_mm: " << exactNumber(finger_breadth_mm) << "\n"
       << "opening_min_mm: " << exactNumber(opening_min_mm) << "\n"
       << "opening_max_mm: " << exactNumber(opening_max_mm) << "\n"
       << "insertion_depth_mm: " << exactNumber(insertion_depth_mm) << "\n";
  if (min_grip_depth_mm) yaml << "min_grip_depth_mm: " << exactNumber(*min_grip_depth_mm) << "\n";
  try {
    return HandModel::fromYamlString(yaml.str(), where);
  } catch (const std::runtime_error& e) {
    throw py::value_error(e.what());
  }
}

std::string handRepr(const HandModel& h) {
  std::ostringstream os;
  os << "Hand(" << h.typeName() << ", " << h.fingers().size() << " fingers";
  if (h.type() != HandType::Polygon) {
    os << " " << mm(h.fingerWidth_m()) << " x " << mm(h.fingerBreadth_m()) << " mm";
  }
  os << ", opening " << mm(h.openingMin_m()) << "-" << mm(h.openingMax_m()) << " mm, insertion "
     << mm(h.insertionDepth_m()) << " mm)";
  return os.str();
}

/// A hand file or a shipped hand's name (hand/hand_lookup.h): FileNotFoundError
/// for a missing file or an unknown name, RuntimeError for a bad file.
HandModel handFromFileOrName(const std::string& arg) {
  const std::string file = loadingFile(arg, [&] { return resolveHandFile(arg); });
  return loadingFile(file, [&] { return HandModel::fromFile(file); });
}

/// A Hand argument: a Hand, a hand file, a shipped hand's name (as the CLI's
/// --hand: hand/hand_lookup.h) or None (the default parallel hand).
HandModel handFrom(const py::handle& h) {
  if (h.is_none()) return defaultParallelHand();
  const py::module_ os = py::module_::import("os");
  if (py::isinstance<py::str>(h) || py::isinstance(h, os.attr("PathLike"))) {
    const std::string arg = py::str(os.attr("fspath")(h));
    return handFromFileOrName(arg);
  }
  try {
    return h.cast<HandModel>();
  } catch (const py::cast_error&) {
    throw py::type_error(
        "hand= must be a graspability.Hand, a hand file, a shipped hand's name "
        "(e.g. 'parallel_wide') or None; got " +
        py::str(py::type::of(h).attr("__name__")).cast<std::string>());
  }
}

// ---------------------------------------------------------------------------
// Results.

Eigen::MatrixX3d rowsOf(const std::vector<Eigen::Vector3d>& points) {
  Eigen::MatrixX3d m(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i)
    m.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  return m;
}

std::string graspRepr(const PyGrasp& g) {
  const Grasp& q = g.grasp;
  char buf[256];
  std::snprintf(buf, sizeof(buf),
                "Grasp(rank=%d, score=%.3f, position_mm=(%.1f, %.1f, %.1f), width_mm=%.1f, "
                "angle_deg=%.1f)",
                q.rank, q.score, q.position_m.x() * 1000, q.position_m.y() * 1000,
                q.position_m.z() * 1000, q.opening_width_m * 1000, q.angle_rad * 180 / kPi);
  return buf;
}

/// What detect() returns.
struct Detection {
  std::vector<PyGrasp> grasps;
  HandModel hand = defaultParallelHand();
  ContainerInfo container;
  JsonFrame frame;
  DetectionRecord record;
  std::string diagnosis;
  std::map<std::string, double> stage_times;
  int rejected = 0;

  std::vector<Grasp> plainGrasps() const {
    std::vector<Grasp> out;
    for (const PyGrasp& g : grasps) out.push_back(g.grasp);
    return out;
  }
  /// (K, ...) array of one value per grasp.
  template <int N>
  py::array_t<double> stack(
      const std::function<Eigen::Matrix<double, N, 1>(const PyGrasp&)>& f) const {
    py::array_t<double> a({static_cast<py::ssize_t>(grasps.size()), static_cast<py::ssize_t>(N)});
    auto m = a.mutable_unchecked<2>();
    for (std::size_t i = 0; i < grasps.size(); ++i) {
      const Eigen::Matrix<double, N, 1> v = f(grasps[i]);
      for (int j = 0; j < N; ++j) m(static_cast<py::ssize_t>(i), j) = v[j];
    }
    return a;
  }
  py::array_t<double> scalars(const std::function<double(const PyGrasp&)>& f) const {
    py::array_t<double> a(static_cast<py::ssize_t>(grasps.size()));
    auto m = a.mutable_unchecked<1>();
    for (std::size_t i = 0; i < grasps.size(); ++i) m(static_cast<py::ssize_t>(i)) = f(grasps[i]);
    return a;
  }
};

// ---------------------------------------------------------------------------
// Detection.

/// Indices of the usable points of `cloud` inside the roi box (as the CLI's --roi).
pcl::IndicesPtr roiIndices(const Cloud& cloud, const std::array<double, 6>& box) {
  auto indices = pcl::make_shared<pcl::Indices>();
  const Eigen::Vector3d lo(box[0], box[1], box[2]), hi(box[3], box[4], box[5]);
  detail::forEachUsableIndex(cloud, nullptr, "detect", [&](pcl::index_t i, const pcl::PointXYZ& p) {
    const Eigen::Vector3d q(p.x, p.y, p.z);
    if ((q.array() >= lo.array()).all() && (q.array() <= hi.array()).all()) indices->push_back(i);
  });
  if (indices->empty()) {
    throw py::value_error("no usable point of the input lies inside roi= (camera frame, metres)");
  }
  return indices;
}

/// Indices of the non-zero pixels of an (H, W) mask aligned with the organized `cloud`.
pcl::IndicesPtr maskIndices(const py::handle& mask, const Cloud& cloud) {
  if (py::isinstance<py::str>(mask)) {
    const std::string path = mask.cast<std::string>();
    return loadingFile(path, [&] { return loadObjectMask(path, cloud, "the input"); });
  }
  const py::array a = py::array::ensure(mask);
  if (!a) throw py::type_error("mask= must be an (H, W) array or a PNG file name");
  if (cloud.height <= 1) {
    throw py::value_error("mask= needs an organized input ((H, W, 3) points or a depth image)");
  }
  if (a.ndim() != 2 || a.shape(0) != static_cast<py::ssize_t>(cloud.height) ||
      a.shape(1) != static_cast<py::ssize_t>(cloud.width)) {
    throw py::value_error("mask= has shape " + shapeText(a) + " but the input is " +
                          std::to_string(cloud.height) + " x " + std::to_string(cloud.width) +
                          " (rows x columns)");
  }
  const auto m = numericArray<double>(a, "mask=");
  auto indices = pcl::make_shared<pcl::Indices>();
  for (py::ssize_t i = 0; i < m.size(); ++i) {
    if (m.data()[i] != 0) indices->push_back(static_cast<pcl::index_t>(i));
  }
  if (indices->empty()) throw py::value_error("mask= has no object pixel (all zero)");
  return indices;
}

Eigen::Isometry3d poseFrom(const py::handle& pose) {
  if (py::isinstance<py::str>(pose)) {
    const std::string path = pose.cast<std::string>();
    return loadingFile(path, [&] { return loadPose(path); });
  }
  const py::array a = py::array::ensure(pose);
  if (!a || a.ndim() != 2 || !(a.shape(0) == 4 || a.shape(0) == 3) || a.shape(1) != 4) {
    throw py::value_error(
        "camera_pose= must be a 4x4 (or 3x4) camera-to-base matrix in metres or "
        "a text file with one");
  }
  const auto m = numericArray<double>(a, "camera_pose=");
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  for (int r = 0; r < m.shape(0); ++r) {
    for (int c = 0; c < 4; ++c) t(r, c) = m.at(r, c);
  }
  const std::string problem = rigidTransformProblem(t);
  if (!problem.empty()) throw py::value_error("camera_pose=: " + problem);
  Eigen::Isometry3d iso;
  iso.matrix() = t;
  return iso;
}

/// est.compute() without the GIL, on a thread of its own, while this thread
/// checks for signals (Ctrl-C) every 50 ms: a pending KeyboardInterrupt (or
/// any exception a signal handler raises) abandons the search through the
/// progress callback and is raised here.
bool computeInterruptibly(GraspabilityEstimation<pcl::PointXYZ>& est, std::vector<Grasp>& grasps) {
  std::atomic<bool> cancel{false};
  est.setProgressCallback([&cancel](const char*, std::size_t, std::size_t) {
    if (cancel.load()) throw std::runtime_error("interrupted");
  });
  bool ok = false;
  bool interrupted = false;
  {
    py::gil_scoped_release release;
    std::future<bool> search = std::async(std::launch::async, [&] { return est.compute(grasps); });
    while (search.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) {
      if (interrupted) continue;
      py::gil_scoped_acquire acquire;
      if (PyErr_CheckSignals() != 0) {  // the error stays set until it is raised below
        interrupted = true;
        cancel = true;
      }
    }
    ok = search.get();
  }
  if (interrupted) throw py::error_already_set();
  return ok;
}

Detection run(const Cloud::Ptr& cloud, const HandModel& hand, const Request& r,
              const std::function<Cloud::Ptr(const py::handle&)>& background_cloud) {
  GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(cloud);
  est.setHand(hand);
  est.setPrintErrors(false);  // a failure is raised below, in the module's terms
  try {
    configureEstimation(est, r.values);
  } catch (const std::invalid_argument& e) {
    throw py::value_error(pythonTerms(e.what()));
  }
  if (!r.background.is_none()) est.setBackgroundCloud(background_cloud(r.background));
  Detection out;
  out.hand = hand;
  if (!r.camera_pose.is_none()) {
    const Eigen::Isometry3d pose = poseFrom(r.camera_pose);
    est.setSensorPose(pose);
    out.frame.to_cloud = pose.inverse();  // image_pixel: back to the cloud's frame first
    // As the CLI's JSON: the pose file's name, when the pose came from one.
    const std::string source =
        py::isinstance<py::str>(r.camera_pose)
            ? "the camera pose of '" + r.camera_pose.cast<std::string>() + "'"
            : std::string("camera_pose");
    out.frame.description =
        "robot base (" + source + ", camera to base, applied); lengths in metres";
  }
  if (!r.mask.is_none()) est.setGraspMask(maskIndices(r.mask, *cloud));
  if (r.roi) est.setIndices(roiIndices(*cloud, *r.roi));
  out.frame.image = fitImageProjection(*cloud);  // image_pixel in the JSON, as the CLI's
  out.frame.tcp_offset_m = r.values.tcp_offset_mm / 1000.0;
  out.frame.pregrasp_distance_m = r.values.pregrasp_mm / 1000.0;

  std::vector<Grasp> grasps;
  const bool ok = computeInterruptibly(est, grasps);
  if (!ok) throw std::runtime_error("detection failed: " + pythonTerms(est.getError()));
  for (const Grasp& g : grasps) {
    PyGrasp p;
    p.grasp = g;
    p.fingertips_m = g.fingertips(hand);
    p.tcp_position_m = g.tcpPosition_m(out.frame.tcp_offset_m);
    p.pregrasp_position_m =
        g.pregraspPosition_m(out.frame.tcp_offset_m, out.frame.pregrasp_distance_m);
    Eigen::Vector2d uv;
    if (out.frame.image.project(out.frame.to_cloud * g.position_m, uv)) p.image_pixel = uv;
    p.hand_type = hand.type();
    p.finger_breadth_m = hand.fingerBreadth_m();
    out.grasps.push_back(std::move(p));
  }
  out.record = describeDetection(est, GRASPABILITY_VERSION);
  out.container = est.getContainer();
  out.diagnosis = pythonTerms(est.getDiagnosis());
  out.stage_times = est.getStageTimes();
  out.rejected = est.getRejectedCount();
  return out;
}

/// graspability.Hand.
void bindHand(py::module_& m) {
  py::class_<HandModel>(m, "Hand",
                        "A hand model (metres inside). Build it with Hand.from_file(), "
                        "Hand.from_yaml(), Hand.parallel() or Hand.three_finger().")
      .def_static(
          "from_file", [](const std::string& path) { return handFromFileOrName(path); },
          py::arg("path"),
          "Loads a hand YAML file (see README \"Hand files\") or a shipped hand by its name as "
          "--hand takes it ('parallel_wide'). Raises FileNotFoundError for a missing file or "
          "an unknown name (listing the shipped ones), RuntimeError naming the file and key for "
          "a bad one.")
      .def_static(
          "from_yaml",
          [](const std::string& text, const std::string& name) {
            try {
              return HandModel::fromYamlString(text, name);
            } catch (const std::runtime_error& e) {
              throw py::value_error(e.what());
            }
          },
          py::arg("text"), py::arg("name") = "<string>",
          "Reads hand YAML text (the hand-file format); `name` names it in error messages.")
      .def_static(
          "parallel",
          [](double w, double b, double lo, double hi, double depth, std::optional<double> grip) {
            return builtinHand("parallel", "Hand.parallel()", w, b, lo, hi, depth, grip);
          },
          py::kw_only(), py::arg("finger_width_mm") = 10.0, py::arg("finger_breadth_mm") = 20.0,
          py::arg("opening_min_mm") = 20.0, py::arg("opening_max_mm") = 60.0,
          py::arg("insertion_depth_mm") = 30.0, py::arg("min_grip_depth_mm") = py::none(),
          "Parallel two-finger hand; the keys and units (mm) of a `type: parallel` hand file. "
          "The defaults are hands/parallel.yaml (the library's default hand). Raises ValueError "
          "naming the key for a bad value.")
      .def_static(
          "three_finger",
          [](double w, double b, double lo, double hi, double depth, std::optional<double> grip) {
            return builtinHand("three_finger", "Hand.three_finger()", w, b, lo, hi, depth, grip);
          },
          py::kw_only(), py::arg("finger_width_mm"), py::arg("finger_breadth_mm"),
          py::arg("opening_min_mm"), py::arg("opening_max_mm"), py::arg("insertion_depth_mm"),
          py::arg("min_grip_depth_mm") = py::none(),
          "Three fingers 120 degrees apart; the keys and units (mm) of a `type: three_finger` "
          "hand file.")
      .def("to_yaml", &HandModel::toYamlString, "Hand-file YAML text (mm, degrees) of this hand.")
      .def_property_readonly("type", &HandModel::typeName,
                             "'parallel', 'three_finger' or 'polygon'")
      .def_property_readonly("finger_count", [](const HandModel& h) { return h.fingers().size(); })
      .def_property_readonly("finger_width_m", &HandModel::fingerWidth_m, "metres")
      .def_property_readonly("finger_breadth_m", &HandModel::fingerBreadth_m, "metres")
      .def_property_readonly("opening_min_m", &HandModel::openingMin_m, "metres")
      .def_property_readonly("opening_max_m", &HandModel::openingMax_m, "metres")
      .def_property_readonly("insertion_depth_m", &HandModel::insertionDepth_m, "metres")
      .def_property_readonly("min_grip_depth_m", &HandModel::minGripDepth_m, "metres")
      .def_property_readonly("symmetry_period_rad", &HandModel::symmetryPeriod_rad, "radians")
      .def(py::self == py::self)  // NOLINT(misc-redundant-expression)
      .def("__repr__", &handRepr);
}

/// graspability.Grasp.
void bindGrasp(py::module_& m) {
  py::class_<PyGrasp>(m, "Grasp",
                      "One grasp: metres and radians, camera frame (robot base with camera_pose=).")
      .def_property_readonly(
          "rank", [](const PyGrasp& g) { return g.grasp.rank; }, "1 = best")
      .def_property_readonly(
          "score", [](const PyGrasp& g) { return g.grasp.score; }, "G in [0, 1]")
      .def_property_readonly(
          "position_m", [](const PyGrasp& g) { return g.grasp.position_m; },
          "(3,) midway between the fingertips at their deepest point")
      .def_property_readonly(
          "rotation", [](const PyGrasp& g) { return g.grasp.rotation; },
          "(3, 3) columns: closing, breadth, approach axes")
      .def_property_readonly("closing",
                             [](const PyGrasp& g) { return Eigen::Vector3d(g.grasp.closing()); })
      .def_property_readonly("breadth",
                             [](const PyGrasp& g) { return Eigen::Vector3d(g.grasp.breadth()); })
      .def_property_readonly(
          "approach", [](const PyGrasp& g) { return Eigen::Vector3d(g.grasp.approach()); },
          "(3,) unit axis the gripper moves along")
      .def_property_readonly("quaternion_xyzw",
                             [](const PyGrasp& g) {
                               const Eigen::Quaterniond q = g.grasp.quaternion();
                               return Eigen::Vector4d(q.x(), q.y(), q.z(), q.w());
                             })
      .def_property_readonly(
          "pose", [](const PyGrasp& g) { return Eigen::Matrix4d(g.grasp.pose().matrix()); },
          "(4, 4) rigid transform: rotation and position_m")
      .def_property_readonly("opening_width_m",
                             [](const PyGrasp& g) { return g.grasp.opening_width_m; })
      .def_property_readonly("insertion_depth_m",
                             [](const PyGrasp& g) { return g.grasp.insertion_depth_m; })
      .def_property_readonly(
          "level_m", [](const PyGrasp& g) { return g.grasp.level_m; },
          "grasp level h, height-map heights")
      .def_property_readonly("angle_rad", [](const PyGrasp& g) { return g.grasp.angle_rad; })
      .def_property_readonly("angle_deg",
                             [](const PyGrasp& g) { return g.grasp.angle_rad * 180 / kPi; })
      .def_property_readonly(
          "pixel", [](const PyGrasp& g) { return Eigen::Vector2d(g.grasp.pixel); },
          "(col, row) height-map cell of the centre")
      .def_property_readonly("image_pixel", &imagePixelOf,
                             "(u, v) = (column, row) of position_m in the input's image (depth "
                             "image or organized points), as the JSON's image_pixel; None "
                             "without an image (unorganized points)")
      .def_property_readonly(
          "fingertips_m", [](const PyGrasp& g) { return Eigen::MatrixX3d(rowsOf(g.fingertips_m)); },
          "(F, 3) fingertip centres")
      .def_property_readonly(
          "tcp_position_m", [](const PyGrasp& g) { return g.tcp_position_m; },
          "(3,) tool-centre point (tcp_offset_mm= back along the approach)")
      .def_property_readonly(
          "pregrasp_position_m", [](const PyGrasp& g) { return g.pregrasp_position_m; },
          "(3,) pre-grasp point (pregrasp_mm= behind the TCP)")
      .def(
          "to_graspnet",
          [](const PyGrasp& g, int object_id) {
            const auto row = graspNetRowOf(g, object_id);
            py::array_t<float> a(static_cast<py::ssize_t>(kGraspNetRowLength));
            for (int j = 0; j < kGraspNetRowLength; ++j)
              a.mutable_at(j) = static_cast<float>(row[static_cast<std::size_t>(j)]);
            return a;
          },
          py::arg("object_id") = -1,
          "(17,) float32 graspnetAPI Grasp array: score, width, height, depth, "
          "rotation_matrix (9), translation (3), object_id (see Detection.to_graspnet)")
      .def(
          "to_graspnet_pose",
          [](const PyGrasp& g) {
            graspNetRowOf(g, -1);  // the same hand check as to_graspnet()
            return graspNetPose(g.grasp);
          },
          "(4, 4) GraspNet gripper pose: columns approach, closing, breadth; translation "
          "at the grasp level (position_m - insertion_depth_m * approach)")
      .def("__repr__", &graspRepr);
}

/// Detection's poses, image pixels and GraspNet arrays.
void bindDetectionExports(py::class_<Detection>& c) {
  c.def_property_readonly(
       "poses",
       [](const Detection& d) {
         return poseArray(d.grasps,
                          [](const Grasp& g) { return Eigen::Matrix4d(g.pose().matrix()); });
       },
       "(K, 4, 4) Grasp.pose of each grasp: rotation (closing, breadth, approach), position_m")
      .def_property_readonly(
          "image_pixels",
          [](const Detection& d) {
            return d.stack<2>([](const PyGrasp& g) {
              return g.image_pixel
                         ? *g.image_pixel
                         : Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
            });
          },
          "(K, 2) Grasp.image_pixel (u, v) of each grasp; NaN without an image")
      .def(
          "to_graspnet",
          [](const Detection& d, int object_id) { return graspNetArray(d.grasps, object_id); },
          py::arg("object_id") = -1,
          "(K, 17) float32 graspnetAPI GraspGroup array (GraspGroup().grasp_group_array = it):\n"
          "score, width (opening_width_m), height (the hand's finger breadth), depth\n"
          "(insertion_depth_m), rotation_matrix (9, row-major; columns approach, closing,\n"
          "breadth: GraspNet's gripper x, y, z), translation (3: position_m -\n"
          "insertion_depth_m * approach, the grasp level on the approach line), object_id;\n"
          "metres, in this detection's frame. Parallel hands only (ValueError otherwise).")
      .def(
          "to_graspnet_poses",
          [](const Detection& d) {
            if (!d.grasps.empty()) graspNetRowOf(d.grasps.front(), -1);  // parallel hands only
            return poseArray(d.grasps, &graspNetPose);
          },
          "(K, 4, 4) GraspNet gripper poses: to_graspnet()'s rotation_matrix and translation");
}

/// graspability.Detection.
void bindDetection(py::module_& m) {
  py::class_<Detection> c(m, "Detection",
                          "Result of detect(): grasps best first, as arrays (one row per grasp) "
                          "and as Grasp objects (iterate, index, len()).");
  c.def_property_readonly(
       "grasps", [](const Detection& d) { return d.grasps; }, "list of Grasp")
      .def_property_readonly(
          "positions",
          [](const Detection& d) {
            return d.stack<3>([](const PyGrasp& g) { return g.grasp.position_m; });
          },
          "(K, 3) metres")
      .def_property_readonly(
          "rotations",
          [](const Detection& d) {
            py::array_t<double> a(
                {static_cast<py::ssize_t>(d.grasps.size()), py::ssize_t{3}, py::ssize_t{3}});
            auto m3 = a.mutable_unchecked<3>();
            for (std::size_t i = 0; i < d.grasps.size(); ++i)
              for (int r = 0; r < 3; ++r)
                for (int k = 0; k < 3; ++k)
                  m3(static_cast<py::ssize_t>(i), r, k) = d.grasps[i].grasp.rotation(r, k);
            return a;
          },
          "(K, 3, 3) columns: closing, breadth, approach")
      .def_property_readonly(
          "widths",
          [](const Detection& d) {
            return d.scalars([](const PyGrasp& g) { return g.grasp.opening_width_m; });
          },
          "(K,) opening widths, metres")
      .def_property_readonly(
          "scores",
          [](const Detection& d) {
            return d.scalars([](const PyGrasp& g) { return g.grasp.score; });
          },
          "(K,) in [0, 1]")
      .def_property_readonly(
          "angles",
          [](const Detection& d) {
            return d.scalars([](const PyGrasp& g) { return g.grasp.angle_rad; });
          },
          "(K,) radians")
      .def_property_readonly(
          "approaches",
          [](const Detection& d) {
            return d.stack<3>([](const PyGrasp& g) { return Eigen::Vector3d(g.grasp.approach()); });
          },
          "(K, 3)")
      .def_property_readonly(
          "tcp_positions",
          [](const Detection& d) {
            return d.stack<3>([](const PyGrasp& g) { return g.tcp_position_m; });
          },
          "(K, 3) metres")
      .def_property_readonly(
          "pregrasp_positions",
          [](const Detection& d) {
            return d.stack<3>([](const PyGrasp& g) { return g.pregrasp_position_m; });
          },
          "(K, 3) metres")
      .def_property_readonly(
          "fingertips",
          [](const Detection& d) {
            const py::ssize_t f = static_cast<py::ssize_t>(d.hand.fingers().size());
            py::array_t<double> a({static_cast<py::ssize_t>(d.grasps.size()), f, py::ssize_t{3}});
            auto m3 = a.mutable_unchecked<3>();
            for (std::size_t i = 0; i < d.grasps.size(); ++i)
              for (py::ssize_t j = 0; j < f; ++j)
                for (int k = 0; k < 3; ++k)
                  m3(static_cast<py::ssize_t>(i), j, k) =
                      d.grasps[i].fingertips_m[static_cast<std::size_t>(j)][k];
            return a;
          },
          "(K, F, 3) fingertip centres, metres (F = 2 for a parallel hand)")
      .def_property_readonly("hand", [](const Detection& d) { return d.hand; })
      .def_property_readonly("frame", [](const Detection& d) { return d.frame.description; })
      .def_property_readonly(
          "diagnosis", [](const Detection& d) { return d.diagnosis; },
          "why no grasp was found, in keyword terms (empty when grasps were found)")
      .def_property_readonly(
          "stage_times", [](const Detection& d) { return d.stage_times; }, "seconds per stage")
      .def_property_readonly(
          "rejected", [](const Detection& d) { return d.rejected; },
          "grasps removed by the final 3D collision check")
      .def(
          "to_json",
          [](const Detection& d, const std::string& input_name) {
            return graspsToJson(d.plainGrasps(), d.hand, input_name, &d.container, &d.frame,
                                &d.record);
          },
          py::arg("input_name") = "<array>",
          "The JSON document `graspability detect --json` writes for this detection.")
      .def("__len__", [](const Detection& d) { return d.grasps.size(); })
      .def("__getitem__",
           [](const Detection& d, py::ssize_t i) {
             const py::ssize_t n = static_cast<py::ssize_t>(d.grasps.size());
             if (i < 0) i += n;
             if (i < 0 || i >= n) throw py::index_error("grasp index out of range");
             return d.grasps[static_cast<std::size_t>(i)];
           })
      .def("__iter__", [](const Detection& d) { return py::iter(py::cast(d.grasps)); })
      .def("__repr__", [](const Detection& d) {
        std::string s = "Detection(" + std::to_string(d.grasps.size()) + " grasp" +
                        (d.grasps.size() == 1 ? "" : "s");
        if (!d.grasps.empty()) s += ", best score " + shortNumber(d.grasps.front().grasp.score);
        return s + ")";
      });
  bindDetectionExports(c);
}

/// TypeError for a file name given where an array is expected, naming the loader.
void refuseFileName(const py::handle& value, const std::string& name, const std::string& loader) {
  if (py::isinstance<py::str>(value) ||
      py::isinstance(value, py::module_::import("os").attr("PathLike"))) {
    throw py::type_error(name + " must be an array, not a file name (" + valueText(value) +
                         "): " + loader);
  }
}

/// detect(), detect_depth(), detect_options(), load_pcd(), load_depth().
void bindFunctions(py::module_& m) {
  const std::string opts = optionsDoc();
  m.def(
      "detect",
      [](const py::object& points, const py::object& hand, const py::kwargs& kwargs) {
        const Request r = readOptions(kwargs);
        // py::object, not py::array: a value NumPy cannot convert is refused by asArray(),
        // which names its type and length (pybind11's own TypeError prints the whole value).
        refuseFileName(points, "points", "load_pcd(path) reads a PCD file");
        const Cloud::Ptr cloud = cloudFromArray(asArray(points, "points"), "points");
        return run(cloud, handFrom(hand), r, [](const py::handle& bg) {
          return cloudFromArray(asArray(bg, "background"), "background");
        });
      },
      py::arg("points"), py::arg("hand") = py::none(),
      ("Finds grasps on a point cloud: points is an (N, 3) or organized (H, W, 3) array of\n"
       "x, y, z in metres (float32 or float64; NaN = no point), as load_pcd() returns. hand\n"
       "is a Hand, a hand file name, a shipped hand's name as --hand takes it ('parallel_wide')\n"
       "or None (the default parallel hand). Returns a Detection.\n"
       "Raises ValueError/TypeError for a bad array or option value, RuntimeError (with the\n"
       "library's message) when the detection fails. The GIL is released during the search;\n"
       "Ctrl-C (KeyboardInterrupt) abandons it.\n\n"
       "Options (keyword only; the CLI flag in brackets, same units and defaults):\n" +
       opts)
          .c_str());
  m.def(
      "detect_depth",
      [](const py::object& depth, const py::object& k, const py::object& hand,
         const py::object& scale, const py::kwargs& kwargs) {
        const Request r = readOptions(kwargs);
        std::optional<double> depth_scale;
        if (!scale.is_none()) {
          if (py::isinstance<py::bool_>(scale) || !py::hasattr(scale, "__float__")) {
            throw py::type_error("depth_scale= must be a number (metres per unit) or None; got " +
                                 valueText(scale));
          }
          depth_scale = scale.cast<double>();
        }
        const Intrinsics intrinsics = intrinsicsFrom(k);
        refuseFileName(depth, "depth", "load_depth(path) reads a depth image file");
        const Cloud::Ptr cloud =
            cloudFromDepth(asArray(depth, "depth"), intrinsics, depth_scale, "depth");
        return run(cloud, handFrom(hand), r, [&](const py::handle& bg) {
          return cloudFromDepth(asArray(bg, "background"), intrinsics, depth_scale, "background");
        });
      },
      py::arg("depth"), py::arg("K"), py::arg("hand") = py::none(),
      py::arg("depth_scale") = py::none(),
      ("Finds grasps on a depth image: depth is (H, W) or (H, W, 1), float metres or integer\n"
       "units of depth_scale (metres per unit, default 0.001 = mm; like --depth-scale it\n"
       "applies to float images only when given); 0, negative and non-finite = no data.\n"
       "K is a 3x3 matrix, (fx, fy, cx, cy) in pixels, a dict with fx, fy, cx, cy (optional\n"
       "width, height) or a gqcnn .intr dict (_fx, ...), an object with attributes fx, fy, cx,\n"
       "cy (autolab CameraIntrinsics) or intrinsic_matrix (Open3D PinholeCameraIntrinsic), or\n"
       "an intrinsics file / text as --intrinsics takes (gqcnn .intr JSON, 3x3 text matrix,\n"
       "\"fx,fy,cx,cy\"). The image is back-projected as the CLI does for a depth file, then\n"
       "searched as detect() does.\n\n"
       "Options (keyword only; the CLI flag in brackets, same units and defaults):\n" +
       opts)
          .c_str());
  m.def("detect_options", &optionTable,
        "The keyword options of detect() and detect_depth(), one dict each: keyword, flag (the\n"
        "CLI's), type, unit, min, max, default (None: not set), choices, and the JSON\n"
        "\"parameters\" key that records it (record_key; record_scale: the option's unit to\n"
        "the record's; record_choices: the record's name of each choice; record_resolved: the\n"
        "record holds the value the search used, e.g. the threads started for threads=0).");
  m.def(
      "load_pcd",
      [](const std::string& path) {
        const Cloud::Ptr cloud = loadingFile(path, [&] { return loadPcd(path); });
        return cloudToArray(*cloud);
      },
      py::arg("path"),
      "Reads a PCD file: an (H, W, 3) float32 array for an organized cloud, else (N, 3); x, y, z\n"
      "in metres, NaN = no point. The file's VIEWPOINT is not kept: give sensor_origin= to\n"
      "detect() if it is not at the origin.");
  m.def(
      "load_depth",
      [](const std::string& path, double depth_scale) {
        return loadingFile(path, [&] {
          const cv::Mat d = loadDepthImage(path, depth_scale);
          py::array_t<float> a(
              {static_cast<py::ssize_t>(d.rows), static_cast<py::ssize_t>(d.cols)});
          for (int r = 0; r < d.rows; ++r) {
            std::copy(d.ptr<float>(r), d.ptr<float>(r) + d.cols, a.mutable_data(r, 0));
          }
          return a;
        });
      },
      py::arg("path"), py::arg("depth_scale") = 0.0,
      "Reads a depth image (16-bit or float PNG/TIFF, .npy) as the CLI does: an (H, W) float32\n"
      "array of metres, NaN = no data. depth_scale: metres per unit of integer images (0: the\n"
      "format's default, 0.001).");
}

}  // namespace
}  // namespace graspability::python

PYBIND11_MODULE(graspability, m) {
  using namespace graspability;
  using namespace graspability::python;
  m.doc() =
      "Fast Graspability Evaluation on point clouds and depth images.\n\n"
      "detect(points, hand, **options) and detect_depth(depth, K, hand, **options) run the\n"
      "library's GraspabilityEstimation exactly as `graspability detect` does; options are\n"
      "the CLI's flags as keyword arguments (--width-step-mm is width_step_mm=, in mm).\n"
      "Lengths in arrays are metres, in the camera frame (x right, y down, z forward)\n"
      "unless camera_pose= is given.";
  m.attr("__version__") = GRASPABILITY_VERSION;

  bindHand(m);
  bindGrasp(m);
  bindDetection(m);
  bindFunctions(m);
}
