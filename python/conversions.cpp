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
  const auto m = numericArray<double>(a, "K");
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
