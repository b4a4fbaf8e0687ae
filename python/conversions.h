#pragma once
// Conversions of the `graspability` Python module: NumPy arrays and Python
// values to clouds, depth images and intrinsics and back, and the text of
// numbers, shapes and dtypes in its messages.

#include <graspability/io/io.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <opencv2/core/mat.hpp>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cerrno>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

namespace graspability::python {

namespace py = pybind11;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

/// "%.17g": the shortest text that reads back to the same double.
std::string exactNumber(double v);
/// Short number for messages and repr ("%g").
std::string shortNumber(double v);
/// "(2, 3)": the shape of `a` as Python writes it.
std::string shapeText(const py::array& a);
/// "float32": the dtype of `a`.
std::string dtypeText(const py::array& a);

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

/// What `v` is, for messages, without its contents: "list of length 1000",
/// "array of shape (3,) and dtype float64", "str 'abc'", "float 2.5", "dict".
std::string valueText(const py::handle& v);

/// `value` as a NumPy array (lists and other sequences converted), else
/// TypeError naming `name`, the value's type and length and NumPy's reason.
py::array asArray(const py::handle& value, const std::string& name);

/// `a` as a C-contiguous array of T, converted only from a numeric dtype
/// (bool, integer or float): strings, objects, datetimes and the like raise
/// TypeError naming `name` and the dtype, as does a conversion NumPy refuses,
/// so no caller ever holds a null array.
template <typename T>
py::array_t<T, py::array::c_style | py::array::forcecast> numericArray(const py::array& a,
                                                                       const std::string& name) {
  const char kind = a.dtype().kind();
  if (kind != 'b' && kind != 'i' && kind != 'u' && kind != 'f') {
    throw py::type_error(name + " must hold numbers; got dtype " + dtypeText(a));
  }
  auto converted = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!converted) {
    PyErr_Clear();
    throw py::type_error(name + ": an array of dtype " + dtypeText(a) + " cannot be converted to " +
                         py::str(py::dtype::of<T>()).cast<std::string>());
  }
  return converted;
}

/// An (N, 3) or (H, W, 3) array of x, y, z in metres as a PointXYZ cloud (H, W:
/// organized, one point per pixel, row-major). NaN marks missing points.
Cloud::Ptr cloudFromArray(const py::array& points, const std::string& name);

/// A depth image (H, W) or (H, W, 1) as CV_32F metres, converted like
/// loadDepthImage() converts a .npy file: float arrays are metres (the scale
/// applies only when given), integer arrays are units of `depth_scale`
/// (default 0.001: millimetres); 0, negative and non-finite values are no data (NaN).
cv::Mat depthFromArray(const py::array& depth, std::optional<double> depth_scale,
                       const std::string& name);

/// Intrinsics from a 3x3 matrix K, a sequence (fx, fy, cx, cy), a dict with
/// fx, fy, cx, cy (width, height optional) or gqcnn's .intr dict (_fx, ...,
/// _skew 0), an object with attributes fx, fy, cx, cy (autolab's
/// CameraIntrinsics) or intrinsic_matrix (Open3D's PinholeCameraIntrinsic;
/// width and height attributes are kept for the image-size check), or a
/// string parseIntrinsics() reads (a file: gqcnn .intr JSON, 3x3 text
/// matrix; or "fx,fy,cx,cy"). TypeError for another kind of value, naming it
/// and the accepted ones; ValueError for bad numbers.
Intrinsics intrinsicsFrom(const py::handle& k);

/// The back-projected cloud of a depth image (the CLI's loadCloud() for a depth file).
Cloud::Ptr cloudFromDepth(const py::array& depth, const Intrinsics& k,
                          std::optional<double> depth_scale, const std::string& name);

/// A cloud as an (H, W, 3) float32 array when organized, else (N, 3).
py::array cloudToArray(const Cloud& cloud);

}  // namespace graspability::python
