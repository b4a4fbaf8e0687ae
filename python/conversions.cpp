// Conversions of the `graspability` Python module (conversions.h).

#include "conversions.h"

#include <graspability/limits.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

namespace graspability::python {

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

// ---------------------------------------------------------------------------
// Arrays in.

/// `value` as a NumPy array (lists and other sequences converted), else TypeError.
py::array asArray(const py::handle& value, const std::string& name) {
  if (py::isinstance<py::array>(value)) return py::reinterpret_borrow<py::array>(value);
  try {
    return py::module_::import("numpy").attr("asarray")(value);
  } catch (py::error_already_set& e) {
    if (!e.matches(PyExc_ValueError) && !e.matches(PyExc_TypeError)) throw;
    // NumPy's reason (e.g. rows of different lengths), without the value itself.
    std::string reason = py::str(e.value()).cast<std::string>();
    if (reason.size() > 200) reason = reason.substr(0, 200) + "...";
    throw py::type_error(name + " must be a NumPy array (or a nested sequence of numbers); got " +
                         valueText(value) + " (NumPy: " + reason + ")");
  }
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
  const auto xyz = numericArray<float>(points, name);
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
  const ValueRange& scales = limits::kDepthScale_m_per_unit;  // as --depth-scale
  if (depth_scale && !(std::isfinite(*depth_scale) && scales.contains(*depth_scale))) {
    throw py::value_error("depth_scale=" + shortNumber(*depth_scale) + " is outside [" +
                          shortNumber(scales.min) + ", " + shortNumber(scales.max) +
                          "] metres per unit (0.001: millimetres)");
  }
  const double scale = depth_scale ? *depth_scale : (kind == 'f' ? 1.0 : 0.001);
  const auto raw = numericArray<float>(depth, name);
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

namespace {

/// What K= accepts, for its TypeError.
constexpr const char* kIntrinsicsForms =
    "K must be a 3x3 matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], 4 numbers (fx, fy, cx, cy) "
    "in pixels, a dict with fx, fy, cx, cy (or a gqcnn .intr dict: _fx, _fy, _cx, _cy), an "
    "object with attributes fx, fy, cx, cy (autolab CameraIntrinsics) or intrinsic_matrix "
    "(Open3D PinholeCameraIntrinsic), or an intrinsics file name or \"fx,fy,cx,cy\" text";

/// `in` when fx, fy are finite and > 0 and cx, cy finite, else ValueError.
Intrinsics checkedIntrinsics(const Intrinsics& in) {
  if (!(std::isfinite(in.fx) && in.fx > 0 && std::isfinite(in.fy) && in.fy > 0 &&
        std::isfinite(in.cx) && std::isfinite(in.cy))) {
    throw py::value_error("K: fx = " + shortNumber(in.fx) + ", fy = " + shortNumber(in.fy) +
                          ", cx = " + shortNumber(in.cx) + ", cy = " + shortNumber(in.cy) +
                          " (fx, fy must be finite and > 0, cx, cy finite)");
  }
  return in;
}

/// A number of K (`what`: "K['fx']", "K.fx"), else TypeError.
double intrinsicsNumber(const py::handle& v, const std::string& what) {
  if (py::isinstance<py::bool_>(v) || !py::hasattr(v, "__float__")) {
    throw py::type_error(what + " must be a number (pixels); got " + valueText(v));
  }
  try {
    return v.cast<double>();
  } catch (const py::cast_error&) {  // a __float__ that fails (e.g. an array of 2 numbers)
    throw py::type_error(what + " must be a number (pixels); got " + valueText(v));
  }
}

/// An image size of K (`what`: "K['_width']"), None: unknown (0).
int intrinsicsSize(const py::handle& v, const std::string& what) {
  if (v.is_none()) return 0;
  const double x = intrinsicsNumber(v, what);
  if (!(x >= 1 && x <= 1e6 && x == std::floor(x))) {
    throw py::value_error(what + " = " + shortNumber(x) + " must be a whole number of pixels");
  }
  return static_cast<int>(x);
}

/// K from a dict: fx, fy, cx, cy (width, height optional) or gqcnn's .intr
/// form of the same keys with a leading '_' (_skew must be 0).
Intrinsics intrinsicsFromDict(const py::dict& d) {
  const auto find = [&d](const std::string& key) -> py::object {
    if (d.contains(key)) return d[py::str(key)];
    if (d.contains("_" + key)) return d[py::str("_" + key)];
    return py::none();
  };
  const auto name = [&d](const std::string& key) {
    return "K['" + (d.contains(key) ? key : "_" + key) + "']";
  };
  Intrinsics in;
  double* fields[] = {&in.fx, &in.fy, &in.cx, &in.cy};
  const char* keys[] = {"fx", "fy", "cx", "cy"};
  for (int i = 0; i < 4; ++i) {
    const py::object v = find(keys[i]);
    if (v.is_none()) {
      std::string given;
      for (const auto& item : d)
        given += (given.empty() ? "" : ", ") + py::repr(item.first).cast<std::string>();
      if (given.size() > 200) given = given.substr(0, 200) + "...";
      throw py::value_error(std::string("K: the dict has no '") + keys[i] + "' (nor '_" + keys[i] +
                            "'); it needs fx, fy, cx, cy in pixels (optional width, height), or "
                            "the .intr keys _fx, _fy, _cx, _cy; keys given: " +
                            (given.empty() ? "none" : given));
    }
    *fields[i] = intrinsicsNumber(v, name(keys[i]));
  }
  const py::object skew = find("skew");
  if (!skew.is_none() && intrinsicsNumber(skew, name("skew")) != 0) {
    throw py::value_error(name("skew") + " = " + shortNumber(skew.cast<double>()) +
                          " is not supported (only zero skew)");
  }
  in.width = intrinsicsSize(find("width"), name("width"));
  in.height = intrinsicsSize(find("height"), name("height"));
  return in;
}

/// K from an (3, 3) matrix or 4 numbers; `what` names it in messages.
Intrinsics intrinsicsFromArray(const py::array& a, const std::string& what) {
  const auto m = numericArray<double>(a, what);
  Intrinsics in;
  const double* v = m.data();
  if (m.ndim() == 2 && m.shape(0) == 3 && m.shape(1) == 3) {
    if (v[1] != 0 || v[3] != 0 || v[6] != 0 || v[7] != 0 || v[8] != 1) {
      throw py::value_error(what +
                            " must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (pixels, zero skew)");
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
    throw py::value_error(what +
                          " must be a 3x3 matrix or 4 numbers fx, fy, cx, cy (pixels); got shape " +
                          shapeText(m));
  }
  return in;
}

/// K from a string: a file or "fx,fy,cx,cy" text (parseIntrinsics()).
Intrinsics intrinsicsFromText(const std::string& text) {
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

}  // namespace

std::string valueText(const py::handle& v) {
  const std::string type = py::str(py::type::of(v).attr("__name__")).cast<std::string>();
  if (py::isinstance<py::str>(v)) {
    const std::string s = v.cast<std::string>();
    return "str '" + (s.size() > 60 ? s.substr(0, 60) + "...'" : s + "'");
  }
  if (py::isinstance<py::array>(v)) {
    const py::array a = py::reinterpret_borrow<py::array>(v);
    return "array of shape " + shapeText(a) + " and dtype " + dtypeText(a);
  }
  if (py::hasattr(v, "__len__") && !py::isinstance<py::dict>(v)) {
    const py::ssize_t n = PyObject_Length(v.ptr());
    if (n >= 0) return type + " of length " + std::to_string(n);
    PyErr_Clear();
  }
  if (py::isinstance<py::int_>(v) || py::isinstance<py::float_>(v)) {
    return type + " " + py::repr(v).cast<std::string>();
  }
  return type;
}

/// Intrinsics from a 3x3 matrix K, 4 numbers, a dict, an intrinsics object or
/// a string parseIntrinsics() reads (conversions.h).
Intrinsics intrinsicsFrom(const py::handle& k) {
  const py::module_ os = py::module_::import("os");
  if (py::isinstance<py::str>(k) || py::isinstance(k, os.attr("PathLike"))) {
    return intrinsicsFromText(py::str(os.attr("fspath")(k)).cast<std::string>());
  }
  if (py::isinstance<py::dict>(k)) {
    return checkedIntrinsics(intrinsicsFromDict(py::reinterpret_borrow<py::dict>(k)));
  }
  const std::string type = py::str(py::type::of(k).attr("__name__")).cast<std::string>();
  const auto optionalSize = [&](const char* attr) {
    return py::hasattr(k, attr) ? intrinsicsSize(k.attr(attr), "K." + std::string(attr)) : 0;
  };
  if (py::hasattr(k, "fx") && py::hasattr(k, "fy") && py::hasattr(k, "cx") &&
      py::hasattr(k, "cy")) {  // autolab's CameraIntrinsics and the like
    Intrinsics in;
    in.fx = intrinsicsNumber(k.attr("fx"), "K.fx (" + type + ")");
    in.fy = intrinsicsNumber(k.attr("fy"), "K.fy (" + type + ")");
    in.cx = intrinsicsNumber(k.attr("cx"), "K.cx (" + type + ")");
    in.cy = intrinsicsNumber(k.attr("cy"), "K.cy (" + type + ")");
    if (py::hasattr(k, "skew") && !k.attr("skew").is_none() &&
        intrinsicsNumber(k.attr("skew"), "K.skew") != 0) {
      throw py::value_error("K.skew (" + type +
                            ") = " + shortNumber(k.attr("skew").cast<double>()) +
                            " is not supported (only zero skew)");
    }
    in.width = optionalSize("width");
    in.height = optionalSize("height");
    return checkedIntrinsics(in);
  }
  if (py::hasattr(k, "intrinsic_matrix")) {  // Open3D's PinholeCameraIntrinsic
    const std::string what = "K.intrinsic_matrix (" + type + ")";
    const py::array a = py::array::ensure(k.attr("intrinsic_matrix"));
    if (!a) throw py::type_error(what + " must be a 3x3 matrix");
    Intrinsics in = intrinsicsFromArray(a, what);
    in.width = optionalSize("width");
    in.height = optionalSize("height");
    return checkedIntrinsics(in);
  }
  const py::array a = py::array::ensure(k);
  if (!a || (a.dtype().kind() != 'f' && a.dtype().kind() != 'i' && a.dtype().kind() != 'u')) {
    throw py::type_error(std::string(kIntrinsicsForms) + "; got " + valueText(k));
  }
  return checkedIntrinsics(intrinsicsFromArray(a, "K"));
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
}  // namespace graspability::python
