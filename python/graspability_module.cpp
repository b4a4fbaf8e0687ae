// The `graspability` Python module: hands, point clouds and depth images as
// NumPy arrays in, ranked grasps as NumPy arrays and Grasp objects out.
//
// detect() and detect_depth() run GraspabilityEstimation<pcl::PointXYZ>, set
// up by configureEstimation() (detect/detect_settings.h) exactly as
// `graspability detect` sets it up, so the same input and options give the
// same grasps as the CLI. Options are keyword arguments named and measured
// like the CLI's flags (--width-step-mm is width_step_mm=, in mm).

#include <graspability/graspability_estimation.h>
#include <graspability/hand/hand_model.h>
#include <graspability/io/io.h>
#include <graspability/limits.h>
#include <graspability/method.h>
#include <graspability/version.h>

#include <graspability/detail/points.h>

#include "detail/angles.h"
#include "detect/detect_settings.h"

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
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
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

using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using detail::kPi;

/// "%.17g": the shortest text that reads back to the same double.
std::string exactNumber(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

/// Short number for messages and repr ("%g").
std::string shortNumber(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

std::string shapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    s += (i ? ", " : "") + std::to_string(a.shape(i));
  }
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string dtypeText(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

/// Calls `load` on `path`; a path that does not exist raises FileNotFoundError
/// (an OSError) with the library's message, other failures stay RuntimeError.
template <typename Fn>
auto loadingFile(const std::string& path, Fn&& load) -> decltype(load()) {
  try {
    return load();
  } catch (const std::runtime_error& e) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
      PyErr_SetObject(PyExc_FileNotFoundError, py::make_tuple(ENOENT, e.what(), path).ptr());
      throw py::error_already_set();
    }
    throw;
  }
}

// ---------------------------------------------------------------------------
// Arrays in.

/// `value` as a NumPy array (lists and other sequences converted), else TypeError.
py::array asArray(const py::handle& value, const std::string& name) {
  py::array a = py::array::ensure(value);
  if (!a) throw py::type_error(name + " must be a NumPy array (or a nested sequence of numbers)");
  return a;
}

/// An (N, 3) or (H, W, 3) array of x, y, z in metres as a PointXYZ cloud (H, W:
/// organized, one point per pixel, row-major). NaN marks missing points.
Cloud::Ptr cloudFromArray(const py::array& points, const std::string& name) {
  if (!(points.ndim() == 2 && points.shape(1) == 3) &&
      !(points.ndim() == 3 && points.shape(2) == 3)) {
    throw py::value_error(name +
                          " must be an (N, 3) or an organized (H, W, 3) array of x, y, z "
                          "in metres; got shape " +
                          shapeText(points));
  }
  const char kind = points.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::type_error(name + " must hold numbers (float32 or float64 metres); got dtype " +
                         dtypeText(points));
  }
  const auto xyz = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(points);
  auto cloud = pcl::make_shared<Cloud>();
  const std::size_t n = static_cast<std::size_t>(xyz.size() / 3);
  if (points.ndim() == 3) {
    cloud->width = static_cast<std::uint32_t>(points.shape(1));
    cloud->height = static_cast<std::uint32_t>(points.shape(0));
  } else {
    cloud->width = static_cast<std::uint32_t>(n);
    cloud->height = 1;
  }
  cloud->points.resize(n);
  const float* src = xyz.data();
  bool dense = true;
  for (std::size_t i = 0; i < n; ++i) {
    pcl::PointXYZ& p = cloud->points[i];
    p.x = src[3 * i];
    p.y = src[3 * i + 1];
    p.z = src[3 * i + 2];
    dense = dense && std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  }
  cloud->is_dense = dense;
  return cloud;
}

/// A depth image (H, W) or (H, W, 1) as CV_32F metres, converted like
/// loadDepthImage() converts a .npy file: float arrays are metres (the scale
/// applies only when given), integer arrays are units of `depth_scale`
/// (default 0.001: millimetres); 0, negative and non-finite values are no data (NaN).
cv::Mat depthFromArray(const py::array& depth, std::optional<double> depth_scale,
                       const std::string& name) {
  if (!(depth.ndim() == 2 || (depth.ndim() == 3 && depth.shape(2) == 1))) {
    throw py::value_error(name + " must be an (H, W) or (H, W, 1) depth image; got shape " +
                          shapeText(depth));
  }
  const char kind = depth.dtype().kind();
  if ((kind != 'f' && kind != 'u' && kind != 'i') ||
      ((kind == 'u' || kind == 'i') && depth.itemsize() == 1)) {
    throw py::type_error(name + " has dtype " + dtypeText(depth) +
                         ": a depth image holds float metres or integer units of depth_scale "
                         "(e.g. uint16 millimetres); 8-bit images are not depth images");
  }
  if (depth_scale &&
      !(std::isfinite(*depth_scale) && *depth_scale >= 1e-9 && *depth_scale <= 1.0)) {
    throw py::value_error("depth_scale=" + shortNumber(*depth_scale) +
                          " is outside [1e-09, 1] metres per unit (0.001: millimetres)");
  }
  const double scale = depth_scale ? *depth_scale : (kind == 'f' ? 1.0 : 0.001);
  const auto raw = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(depth);
  const int rows = static_cast<int>(depth.shape(0));
  const int cols = static_cast<int>(depth.shape(1));
  if (rows == 0 || cols == 0)
    throw py::value_error(name + " is empty (shape " + shapeText(depth) + ")");
  cv::Mat out(rows, cols, CV_32F);
  const float* src = raw.data();
  bool any = false;
  for (int r = 0; r < rows; ++r) {
    float* row = out.ptr<float>(r);
    for (int c = 0; c < cols; ++c) {
      const double v = static_cast<double>(src[static_cast<std::size_t>(r) * cols + c]) * scale;
      const bool ok = std::isfinite(v) && v > 0;
      row[c] = ok ? static_cast<float>(v) : std::numeric_limits<float>::quiet_NaN();
      any = any || ok;
    }
  }
  if (!any) throw py::value_error(name + " has no valid depth pixel (all 0 or non-finite)");
  return out;
}

/// Intrinsics from a 3x3 matrix K, a sequence (fx, fy, cx, cy) or a string
/// parseIntrinsics() reads (a file: gqcnn .intr JSON, 3x3 text matrix; or "fx,fy,cx,cy").
Intrinsics intrinsicsFrom(const py::handle& k) {
  if (py::isinstance<py::str>(k)) {
    const std::string text = k.cast<std::string>();
    std::error_code ec;
    const bool inline_values = !std::filesystem::exists(text, ec) &&
                               (text.find(',') != std::string::npos ||
                                text.find_first_not_of("0123456789.+-eE \t") == std::string::npos);
    if (inline_values) {  // "fx,fy,cx,cy": bad numbers are a bad value, not a missing file
      try {
        return parseIntrinsics(text);
      } catch (const std::runtime_error& e) {
        throw py::value_error(std::string("K: ") + e.what());
      }
    }
    return loadingFile(text, [&] { return parseIntrinsics(text); });
  }
  const py::array a = py::array::ensure(k);
  if (!a || (a.dtype().kind() != 'f' && a.dtype().kind() != 'i' && a.dtype().kind() != 'u')) {
    throw py::type_error(
        "K must be a 3x3 matrix, a sequence fx, fy, cx, cy (pixels) or an "
        "intrinsics file name");
  }
  const auto m = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  Intrinsics in;
  const double* v = m.data();
  if (m.ndim() == 2 && m.shape(0) == 3 && m.shape(1) == 3) {
    if (v[1] != 0 || v[3] != 0 || v[6] != 0 || v[7] != 0 || v[8] != 1) {
      throw py::value_error("K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (pixels, zero skew)");
    }
    in.fx = v[0];
    in.fy = v[4];
    in.cx = v[2];
    in.cy = v[5];
  } else if (m.ndim() == 1 && m.shape(0) == 4) {
    in.fx = v[0];
    in.fy = v[1];
    in.cx = v[2];
    in.cy = v[3];
  } else {
    throw py::value_error(
        "K must be a 3x3 matrix or 4 numbers fx, fy, cx, cy (pixels); got shape " + shapeText(m));
  }
  if (!(std::isfinite(in.fx) && in.fx > 0 && std::isfinite(in.fy) && in.fy > 0 &&
        std::isfinite(in.cx) && std::isfinite(in.cy))) {
    throw py::value_error("K: fx = " + shortNumber(in.fx) + ", fy = " + shortNumber(in.fy) +
                          ", cx = " + shortNumber(in.cx) + ", cy = " + shortNumber(in.cy) +
                          " (fx, fy must be finite and > 0, cx, cy finite)");
  }
  return in;
}

/// The back-projected cloud of a depth image (the CLI's loadCloud() for a depth file).
Cloud::Ptr cloudFromDepth(const py::array& depth, const Intrinsics& k,
                          std::optional<double> depth_scale, const std::string& name) {
  const cv::Mat metres = depthFromArray(depth, depth_scale, name);
  checkIntrinsicsSize(k, metres.cols, metres.rows, name);
  try {
    return depthToCloud(metres, k);
  } catch (const std::invalid_argument& e) {
    throw py::value_error(name + ": " + e.what());
  }
}

// ---------------------------------------------------------------------------
// Options.

/// What detect() and detect_depth() set up besides the estimator settings.
struct Request {
  DetectSettings settings;
  std::optional<std::array<double, 6>> roi;  ///< camera-frame box, metres
  py::object mask = py::none();              ///< (H, W) array or PNG file name
  py::object background = py::none();        ///< same kind as the input
  py::object camera_pose = py::none();       ///< 4x4 / 3x4 array or text file name
  double tcp_offset_mm = 0.0;
  double pregrasp_mm = JsonFrame{}.pregrasp_distance_m * 1000.0;
  std::optional<int> fit_order_j, fit_order_k;
};

double toNumber(const std::string& key, const py::handle& v) {
  if (py::isinstance<py::bool_>(v) ||
      !(py::isinstance<py::int_>(v) || py::isinstance<py::float_>(v) ||
        py::hasattr(v, "__float__"))) {
    throw py::type_error(key + "= must be a number; got " +
                         py::str(py::type::of(v).attr("__name__")).cast<std::string>());
  }
  try {
    return v.cast<double>();
  } catch (const py::cast_error&) {
    throw py::type_error(key + "= must be a number");
  } catch (const py::error_already_set&) {
    throw py::type_error(key + "= must be a number");
  }
}

double number(const std::string& key, const py::handle& v, double min, double max,
              const std::string& unit) {
  const double x = toNumber(key, v);
  if (!(x >= min && x <= max)) {
    throw py::value_error(key + "=" + shortNumber(x) + " is outside [" + shortNumber(min) + ", " +
                          shortNumber(max) + "]" + (unit.empty() ? "" : " " + unit));
  }
  return x;
}

int integer(const std::string& key, const py::handle& v, double min, double max) {
  const double x = toNumber(key, v);
  if (x != std::floor(x)) throw py::value_error(key + "=" + shortNumber(x) + " is not an integer");
  return static_cast<int>(number(key, v, min, max, ""));
}

bool boolean(const std::string& key, const py::handle& v) {
  if (!py::isinstance<py::bool_>(v)) throw py::type_error(key + "= must be True or False");
  return v.cast<bool>();
}

std::string choice(const std::string& key, const py::handle& v,
                   const std::vector<std::string>& names) {
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "'" : ", '") + n + "'";
  if (!py::isinstance<py::str>(v)) throw py::type_error(key + "= must be one of " + list);
  const std::string s = v.cast<std::string>();
  for (const std::string& n : names) {
    if (s == n) return s;
  }
  throw py::value_error(key + "='" + s + "' is not one of " + list);
}

std::vector<double> numbers(const std::string& key, const py::handle& v, std::size_t count,
                            const std::string& form) {
  const py::array a = py::array::ensure(v);
  if (py::isinstance<py::str>(v) || !a ||
      (a.dtype().kind() != 'f' && a.dtype().kind() != 'i' && a.dtype().kind() != 'u')) {
    throw py::type_error(key + "= must be " + form);
  }
  const auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  if (d.ndim() != 1 || static_cast<std::size_t>(d.size()) != count) {
    throw py::value_error(key + "= must be " + form + " (" + std::to_string(count) +
                          " numbers); got shape " + shapeText(d));
  }
  std::vector<double> out(d.data(), d.data() + count);
  for (double x : out) {
    if (!std::isfinite(x)) throw py::value_error(key + "= must be " + form + " (finite numbers)");
  }
  return out;
}

/// One keyword option: its default as shown in the docs, its help and how it is read.
struct Option {
  const char* name;
  std::string default_text;
  const char* help;
  std::function<void(const py::handle&, Request&)> read;
};

std::string mm(double m) { return shortNumber(m * 1000.0); }

const std::vector<Option>& options() {
  static const std::vector<Option> table = [] {
    const DetectSettings d;
    using limits::kAngleStep_rad;
    std::vector<Option> t = {
        {"top", std::to_string(d.top), "grasps reported at most (--top)",
         [](const py::handle& v, Request& r) {
           r.settings.top = integer("top", v, limits::kTopK.min, limits::kTopK.max);
         }},
        {"method", "'exact'",
         "'exact', 'exact-fft', 'eigen-grid', 'eigen-linear' or 'eigen-fit' (--method)",
         [](const py::handle& v, Request& r) {
           r.settings.method = methodFromString(choice("method", v, methodNames()));
         }},
        {"resolution_mm", shortNumber(d.resolution_mm),
         "height-map cell size, mm (--resolution-mm)",
         [](const py::handle& v, Request& r) {
           r.settings.resolution_mm = number("resolution_mm", v, limits::kResolution_m.min * 1000,
                                             limits::kResolution_m.max * 1000, "mm");
         }},
        {"width_step_mm", shortNumber(d.width_step_mm),
         "opening-width step of the grid, mm (--width-step-mm)",
         [](const py::handle& v, Request& r) {
           r.settings.width_step_mm = number("width_step_mm", v, limits::kWidthStep_m.min * 1000,
                                             limits::kWidthStep_m.max * 1000, "mm");
         }},
        {"angle_step_deg", shortNumber(d.angle_step_deg),
         "angle step of the grid, degrees (--angle-step-deg)",
         [](const py::handle& v, Request& r) {
           r.settings.angle_step_deg = number("angle_step_deg", v, kAngleStep_rad.min * 180 / kPi,
                                              kAngleStep_rad.max * 180 / kPi, "degrees");
         }},
        {"level_step_mm", shortNumber(d.level_step_mm),
         "step between grasp levels, mm (--level-step-mm)",
         [](const py::handle& v, Request& r) {
           r.settings.level_step_mm = number("level_step_mm", v, limits::kLevelStep_m.min * 1000,
                                             limits::kLevelStep_m.max * 1000, "mm");
         }},
        {"max_levels", std::to_string(d.max_levels), "levels searched at most (--max-levels)",
         [](const py::handle& v, Request& r) {
           r.settings.max_levels =
               integer("max_levels", v, limits::kMaxLevels.min, limits::kMaxLevels.max);
         }},
        {"nms_distance_mm", "0",
         "grasps closer than this are one grasp; 0 = half the smallest opening (--nms-distance-mm)",
         [](const py::handle& v, Request& r) {
           r.settings.nms_distance_mm =
               number("nms_distance_mm", v, 0.0, limits::kNmsDistance_m.max * 1000, "mm");
         }},
        {"approach", "'camera'",
         "'camera' (+z), 'auto' (normal of the dominant plane) or an (x, y, z) axis (--approach)",
         [](const py::handle& v, Request& r) {
           if (py::isinstance<py::str>(v)) {
             const std::string s = choice("approach", v, {"camera", "auto"});
             r.settings.approach_mode =
                 s == "auto" ? ApproachMode::SupportPlane : ApproachMode::Fixed;
             r.settings.approach = Eigen::Vector3d(0, 0, 1);
             return;
           }
           const std::vector<double> a =
               numbers("approach", v, 3, "'camera', 'auto' or an (x, y, z) axis");
           const Eigen::Vector3d axis(a[0], a[1], a[2]);
           if (!(axis.norm() > 1e-9)) throw py::value_error("approach= is the zero vector");
           r.settings.approach_mode = ApproachMode::Fixed;
           r.settings.approach = axis;
         }},
        {"unknown", "'ceiling'", "cells without data: 'ceiling', 'obstacle' or 'free' (--unknown)",
         [](const py::handle& v, Request& r) {
           const std::string s = choice("unknown", v, {"ceiling", "obstacle", "free"});
           r.settings.unknown = s == "ceiling"    ? UnknownCells::ShadowCeiling
                                : s == "obstacle" ? UnknownCells::Obstacle
                                                  : UnknownCells::Free;
         }},
        {"container", "'auto'",
         "'auto' (find the bin, never grasp its walls) or 'none' (--container)",
         [](const py::handle& v, Request& r) {
           r.settings.container = choice("container", v, {"auto", "none"}) == "auto";
         }},
        {"sensor_origin", "None",
         "sensor position (x, y, z) in the cloud's frame, metres, for the shadow ceiling "
         "(--sensor-origin)",
         [](const py::handle& v, Request& r) {
           if (v.is_none()) {
             r.settings.sensor_origin_m.reset();
             return;
           }
           const std::vector<double> o =
               numbers("sensor_origin", v, 3, "an (x, y, z) position in metres");
           r.settings.sensor_origin_m = Eigen::Vector3d(o[0], o[1], o[2]);
         }},
        {"min_contact_mm2", shortNumber(d.min_contact_mm2),
         "contact test: material between the fingers, mm^2 (--min-contact-mm2)",
         [](const py::handle& v, Request& r) {
           r.settings.min_contact_mm2 = number("min_contact_mm2", v, 0.0, 1e4, "mm^2");
         }},
        {"min_contact_ratio", shortNumber(d.min_contact_ratio),
         "contact test: fraction of the gap filled, 0 = off (--min-contact-ratio)",
         [](const py::handle& v, Request& r) {
           r.settings.min_contact_ratio = number("min_contact_ratio", v, 0.0, 1.0, "");
         }},
        {"fill_holes", std::to_string(d.fill_holes),
         "fill unknown holes up to ~2*N cells wide (--fill-holes)",
         [](const py::handle& v, Request& r) {
           r.settings.fill_holes =
               integer("fill_holes", v, limits::kFillHoles_px.min, limits::kFillHoles_px.max);
         }},
        {"refine", d.refine ? "True" : "False",
         "coarse-to-fine refinement of the best 2 x top grasps (--refine / --no-refine)",
         [](const py::handle& v, Request& r) { r.settings.refine = boolean("refine", v); }},
        {"refine_width_mm", shortNumber(d.refine_width_mm),
         "final width step of refine, mm (--refine-width-mm)",
         [](const py::handle& v, Request& r) {
           r.settings.refine_width_mm = number("refine_width_mm", v, 0.01, 100.0, "mm");
         }},
        {"refine_angle_deg", shortNumber(d.refine_angle_deg),
         "final angle step of refine, degrees (--refine-angle-deg)",
         [](const py::handle& v, Request& r) {
           r.settings.refine_angle_deg = number("refine_angle_deg", v, 0.01, 90.0, "degrees");
         }},
        {"threads", std::to_string(d.threads), "worker threads, 0 = all cores (--threads)",
         [](const py::handle& v, Request& r) {
           r.settings.threads = integer("threads", v, limits::kThreads.min, limits::kThreads.max);
         }},
        {"max_work", shortNumber(d.max_work), "work budget, cell-evaluations (--max-work)",
         [](const py::handle& v, Request& r) {
           r.settings.max_work =
               number("max_work", v, limits::kMaxWork.min, limits::kMaxWork.max, "");
         }},
        {"max_memory_mb", shortNumber(d.max_memory_mb),
         "memory budget of the search, MiB (--max-memory-mb)",
         [](const py::handle& v, Request& r) {
           r.settings.max_memory_mb =
               number("max_memory_mb", v, limits::kMaxMemory_bytes.min / 1048576.0,
                      limits::kMaxMemory_bytes.max, "MiB");
         }},
        {"bank", "None", "eigen bank file for the eigen methods (--bank)",
         [](const py::handle& v, Request& r) {
           if (v.is_none()) {
             r.settings.bank.clear();
             return;
           }
           if (!py::isinstance<py::str>(v)) throw py::type_error("bank= must be a file name");
           r.settings.bank = v.cast<std::string>();
         }},
        {"contribution_ratio", "None",
         "eigen templates kept by cumulative contribution ratio (0, 1] (--contribution-ratio)",
         [](const py::handle& v, Request& r) {
           r.settings.contribution_ratio =
               v.is_none() ? 0.0 : number("contribution_ratio", v, 1e-6, 1.0, "");
         }},
        {"eigen_count", "None",
         "eigen templates kept, instead of contribution_ratio (--eigen-count)",
         [](const py::handle& v, Request& r) {
           r.settings.eigen_count = v.is_none() ? 0 : integer("eigen_count", v, 1, 10000);
         }},
        {"fit_order", "None", "orders (J, K) of the eigen-fit model (--fit-order)",
         [](const py::handle& v, Request& r) {
           if (v.is_none()) {
             r.fit_order_j.reset();
             r.fit_order_k.reset();
             return;
           }
           const std::vector<double> jk = numbers("fit_order", v, 2, "(J, K)");
           if (jk[0] != std::floor(jk[0]) || jk[1] != std::floor(jk[1]) || jk[0] < 0 ||
               jk[0] > 20 || jk[1] < 0 || jk[1] > 60) {
             throw py::value_error(
                 "fit_order=: J must be an integer in [0, 20] and K an integer in [0, 60]");
           }
           r.fit_order_j = static_cast<int>(jk[0]);
           r.fit_order_k = static_cast<int>(jk[1]);
         }},
        {"roi", "None",
         "region of interest (x0, y0, z0, x1, y1, z1): camera-frame box, metres (--roi)",
         [](const py::handle& v, Request& r) {
           if (v.is_none()) {
             r.roi.reset();
             return;
           }
           const std::vector<double> b = numbers("roi", v, 6, "(x0, y0, z0, x1, y1, z1) in metres");
           for (int i = 0; i < 3; ++i) {
             if (!(b[i] < b[i + 3])) {
               const char axis = static_cast<char>('x' + i);
               throw py::value_error(std::string("roi=: ") + axis + "0 = " + shortNumber(b[i]) +
                                     " must be smaller than " + axis +
                                     "1 = " + shortNumber(b[i + 3]));
             }
           }
           r.roi = std::array<double, 6>{b[0], b[1], b[2], b[3], b[4], b[5]};
         }},
        {"mask", "None",
         "object mask (H, W) aligned with the organized input (non-zero = object) or a PNG file "
         "(--mask)",
         [](const py::handle& v, Request& r) { r.mask = py::reinterpret_borrow<py::object>(v); }},
        {"background", "None", "empty-bin capture of the same kind as the input (--background)",
         [](const py::handle& v, Request& r) {
           r.background = py::reinterpret_borrow<py::object>(v);
         }},
        {"camera_pose", "None",
         "camera-to-robot-base pose: 4x4 (or 3x4) array or text file, metres; grasps are then in "
         "the base frame (--camera-pose)",
         [](const py::handle& v, Request& r) {
           r.camera_pose = py::reinterpret_borrow<py::object>(v);
         }},
        {"tcp_offset_mm", "0",
         "tool-centre point this far back from the fingertip midpoint, mm (--tcp-offset-mm)",
         [](const py::handle& v, Request& r) {
           r.tcp_offset_mm = number("tcp_offset_mm", v, 0.0, 2000.0, "mm");
         }},
        {"pregrasp_mm", mm(JsonFrame{}.pregrasp_distance_m),
         "pre-grasp point this far back from the TCP, mm (--pregrasp-mm)",
         [](const py::handle& v, Request& r) {
           r.pregrasp_mm = number("pregrasp_mm", v, 0.0, 2000.0, "mm");
         }},
    };
    return t;
  }();
  return table;
}

std::string optionsDoc() {
  std::string doc;
  for (const Option& o : options()) {
    doc += "    " + std::string(o.name) + "=" + o.default_text + ": " + o.help + "\n";
  }
  return doc;
}

Request readOptions(const py::kwargs& kwargs) {
  Request r;
  for (const auto& [key, value] : kwargs) {
    const std::string name = py::str(key).cast<std::string>();
    const Option* found = nullptr;
    for (const Option& o : options()) {
      if (name == o.name) found = &o;
    }
    if (!found) {
      std::string list;
      for (const Option& o : options()) list += (list.empty() ? "" : ", ") + std::string(o.name);
      throw py::type_error("unknown option " + name + "= (options: " + list + ")");
    }
    found->read(value, r);
  }
  const DetectSettings& s = r.settings;
  if (!isEigenMethod(s.method)) {
    for (const auto& [given, key] : {std::pair{!s.bank.empty(), "bank"},
                                     std::pair{s.contribution_ratio > 0, "contribution_ratio"},
                                     std::pair{s.eigen_count > 0, "eigen_count"},
                                     std::pair{r.fit_order_j.has_value(), "fit_order"}}) {
      if (given) {
        throw py::value_error(std::string(key) +
                              "= applies to the eigen methods only (add "
                              "method='eigen-grid', 'eigen-linear' or 'eigen-fit')");
      }
    }
  }
  if (r.fit_order_j && s.method != Method::EigenFit) {
    throw py::value_error("fit_order= applies to method='eigen-fit' only");
  }
  if (s.contribution_ratio > 0 && s.eigen_count > 0) {
    throw py::value_error("give either contribution_ratio= or eigen_count=, not both");
  }
  if (r.fit_order_j) {
    r.settings.eigen.fit_order_j = *r.fit_order_j;
    r.settings.eigen.fit_order_k = *r.fit_order_k;
  }
  return r;
}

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

/// A Hand argument: a Hand, a hand file name, or None (the default parallel hand).
HandModel handFrom(const py::handle& h) {
  if (h.is_none()) return defaultParallelHand();
  if (py::isinstance<py::str>(h)) {
    const std::string path = h.cast<std::string>();
    return loadingFile(path, [&] { return HandModel::fromFile(path); });
  }
  try {
    return h.cast<HandModel>();
  } catch (const py::cast_error&) {
    throw py::type_error("hand= must be a graspability.Hand, a hand file name or None");
  }
}

// ---------------------------------------------------------------------------
// Results.

/// One grasp with the values the JSON output holds for it.
struct PyGrasp {
  Grasp grasp;
  std::vector<Eigen::Vector3d> fingertips_m;
  Eigen::Vector3d tcp_position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d pregrasp_position_m = Eigen::Vector3d::Zero();
};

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
  const auto m = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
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
  const auto m = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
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
  configureEstimation(est, r.settings);  // std::invalid_argument: ValueError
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
  out.frame.tcp_offset_m = r.tcp_offset_mm / 1000.0;
  out.frame.pregrasp_distance_m = r.pregrasp_mm / 1000.0;

  std::vector<Grasp> grasps;
  const bool ok = computeInterruptibly(est, grasps);
  if (!ok) {
    // The library's message names its parameters; their keyword arguments:
    throw std::runtime_error(
        "detection failed: " + est.getError() +
        " (resolution_m is resolution_mm=, SearchParams::threads is threads=)");
  }
  for (const Grasp& g : grasps) {
    PyGrasp p;
    p.grasp = g;
    p.fingertips_m = g.fingertips(hand);
    p.tcp_position_m = g.tcpPosition_m(out.frame.tcp_offset_m);
    p.pregrasp_position_m =
        g.pregraspPosition_m(out.frame.tcp_offset_m, out.frame.pregrasp_distance_m);
    out.grasps.push_back(std::move(p));
  }
  out.record = describeDetection(est, GRASPABILITY_VERSION);
  out.container = est.getContainer();
  out.diagnosis = est.getDiagnosis();
  out.stage_times = est.getStageTimes();
  out.rejected = est.getRejectedCount();
  return out;
}

py::array cloudToArray(const Cloud& cloud) {
  std::vector<py::ssize_t> shape;
  if (cloud.height > 1) {
    shape = {static_cast<py::ssize_t>(cloud.height), static_cast<py::ssize_t>(cloud.width), 3};
  } else {
    shape = {static_cast<py::ssize_t>(cloud.size()), 3};
  }
  py::array_t<float> a(shape);
  float* dst = a.mutable_data();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    dst[3 * i] = cloud.points[i].x;
    dst[3 * i + 1] = cloud.points[i].y;
    dst[3 * i + 2] = cloud.points[i].z;
  }
  return a;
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

  py::class_<HandModel>(m, "Hand",
                        "A hand model (metres inside). Build it with Hand.from_file(), "
                        "Hand.from_yaml(), Hand.parallel() or Hand.three_finger().")
      .def_static(
          "from_file",
          [](const std::string& path) {
            return loadingFile(path, [&] { return HandModel::fromFile(path); });
          },
          py::arg("path"),
          "Loads a hand YAML file (see README \"Hand files\"). Raises FileNotFoundError for a "
          "missing file, RuntimeError naming the file and key for a bad one.")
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
      .def_property_readonly(
          "fingertips_m", [](const PyGrasp& g) { return Eigen::MatrixX3d(rowsOf(g.fingertips_m)); },
          "(F, 3) fingertip centres")
      .def_property_readonly(
          "tcp_position_m", [](const PyGrasp& g) { return g.tcp_position_m; },
          "(3,) tool-centre point (tcp_offset_mm= back along the approach)")
      .def_property_readonly(
          "pregrasp_position_m", [](const PyGrasp& g) { return g.pregrasp_position_m; },
          "(3,) pre-grasp point (pregrasp_mm= behind the TCP)")
      .def("__repr__", &graspRepr);

  py::class_<Detection>(m, "Detection",
                        "Result of detect(): grasps best first, as arrays (one row per grasp) "
                        "and as Grasp objects (iterate, index, len()).")
      .def_property_readonly(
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
                for (int c = 0; c < 3; ++c)
                  m3(static_cast<py::ssize_t>(i), r, c) = d.grasps[i].grasp.rotation(r, c);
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
                for (int c = 0; c < 3; ++c)
                  m3(static_cast<py::ssize_t>(i), j, c) =
                      d.grasps[i].fingertips_m[static_cast<std::size_t>(j)][c];
            return a;
          },
          "(K, F, 3) fingertip centres, metres (F = 2 for a parallel hand)")
      .def_property_readonly("hand", [](const Detection& d) { return d.hand; })
      .def_property_readonly("frame", [](const Detection& d) { return d.frame.description; })
      .def_property_readonly(
          "diagnosis", [](const Detection& d) { return d.diagnosis; },
          "why no grasp was found (empty when grasps were found)")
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

  const std::string opts = optionsDoc();
  m.def(
      "detect",
      [](const py::array& points, const py::object& hand, const py::kwargs& kwargs) {
        const Request r = readOptions(kwargs);
        const Cloud::Ptr cloud = cloudFromArray(points, "points");
        return run(cloud, handFrom(hand), r, [](const py::handle& bg) {
          return cloudFromArray(asArray(bg, "background"), "background");
        });
      },
      py::arg("points"), py::arg("hand") = py::none(),
      ("Finds grasps on a point cloud: points is an (N, 3) or organized (H, W, 3) array of\n"
       "x, y, z in metres (float32 or float64; NaN = no point), as load_pcd() returns. hand\n"
       "is a Hand, a hand file name or None (the default parallel hand). Returns a Detection.\n"
       "Raises ValueError/TypeError for a bad array or option value, RuntimeError (with the\n"
       "library's message) when the detection fails. The GIL is released during the search;\n"
       "Ctrl-C (KeyboardInterrupt) abandons it.\n\n"
       "Options (keyword only; the CLI flag in brackets, same units and defaults):\n" +
       opts)
          .c_str());
  m.def(
      "detect_depth",
      [](const py::array& depth, const py::object& k, const py::object& hand,
         std::optional<double> depth_scale, const py::kwargs& kwargs) {
        const Request r = readOptions(kwargs);
        const Intrinsics intrinsics = intrinsicsFrom(k);
        const Cloud::Ptr cloud = cloudFromDepth(depth, intrinsics, depth_scale, "depth");
        return run(cloud, handFrom(hand), r, [&](const py::handle& bg) {
          return cloudFromDepth(asArray(bg, "background"), intrinsics, depth_scale, "background");
        });
      },
      py::arg("depth"), py::arg("K"), py::arg("hand") = py::none(),
      py::arg("depth_scale") = py::none(),
      ("Finds grasps on a depth image: depth is (H, W) or (H, W, 1), float metres or integer\n"
       "units of depth_scale (metres per unit, default 0.001 = mm; like --depth-scale it\n"
       "applies to float images only when given); 0, negative and non-finite = no data.\n"
       "K is a 3x3 matrix, (fx, fy, cx, cy) in pixels, or an intrinsics file / text as\n"
       "--intrinsics takes (gqcnn .intr JSON, 3x3 text matrix, \"fx,fy,cx,cy\"). The image is\n"
       "back-projected as the CLI does for a depth file, then searched as detect() does.\n\n"
       "Options (keyword only; the CLI flag in brackets, same units and defaults):\n" +
       opts)
          .c_str());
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
