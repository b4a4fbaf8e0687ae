/// @file io/depth_image.cpp
/// @brief Depth images (PNG/TIFF via OpenCV, NumPy .npy), back-projection
///        with intrinsics and bin height-map images.

#include <graspability/io/io.h>

#include "io/io_util.h"
#include "io/image_codecs.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability {
namespace {

using io_detail::quoted;

using io_detail::checkImageHeader;
using io_detail::readNpy;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/// checkImageHeader(), then cv::imread (through io_detail::imreadImage()).
cv::Mat readImage(const std::string& path, std::uintmax_t file_size, const std::string& what) {
  checkImageHeader(path, file_size, what);
  cv::Mat image;
  try {
    image = io_detail::imreadImage(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(what + " " + quoted(path) + ": OpenCV cannot read it: " + e.what());
  }
  if (image.empty()) {
    throw std::runtime_error(what + " " + quoted(path) +
                             ": cannot decode it (not a PNG/TIFF image, or a truncated or "
                             "corrupted file)");
  }
  return image;
}

/// Scales raw values to metres and turns 0, negative and non-finite into NaN.
void toMetres(cv::Mat& depth, double scale) {
  for (int r = 0; r < depth.rows; ++r) {
    float* row = depth.ptr<float>(r);
    for (int c = 0; c < depth.cols; ++c) {
      const double v = static_cast<double>(row[c]) * scale;
      row[c] = (std::isfinite(v) && v > 0) ? static_cast<float>(v) : kNaN;
    }
  }
}

std::string typeName(const cv::Mat& m) {
  const char* depth = "unknown";
  switch (m.depth()) {
    case CV_8U:
      depth = "8-bit unsigned";
      break;
    case CV_8S:
      depth = "8-bit signed";
      break;
    case CV_16U:
      depth = "16-bit unsigned";
      break;
    case CV_16S:
      depth = "16-bit signed";
      break;
    case CV_32S:
      depth = "32-bit integer";
      break;
    case CV_32F:
      depth = "32-bit float";
      break;
    case CV_64F:
      depth = "64-bit float";
      break;
    default:
      break;
  }
  return std::string(depth) + ", " + std::to_string(m.channels()) + " channel" +
         (m.channels() == 1 ? "" : "s");
}

void checkPositiveMm(const char* name, double value) {
  if (!std::isfinite(value) || value <= 0 || value > 1000) {
    throw std::invalid_argument(std::string("loadHeightMapImage: ") + name + " = " +
                                io_detail::formatNumber(value) +
                                " is invalid (must be finite, in (0, 1000] mm)");
  }
}

}  // namespace

cv::Mat loadDepthImage(const std::string& path, double depth_scale_m_per_unit) {
  const std::uintmax_t file_size = io_detail::checkInputFile(path, "depth image");
  const bool scale_given = std::isfinite(depth_scale_m_per_unit) && depth_scale_m_per_unit > 0;
  if (!std::isfinite(depth_scale_m_per_unit)) {
    throw std::runtime_error("depth image " + quoted(path) + ": depth scale " +
                             io_detail::formatNumber(depth_scale_m_per_unit) +
                             " m per unit is not finite");
  }
  cv::Mat depth;
  double scale = 1.0;
  if (io_detail::lowerExtension(path) == ".npy") {
    char kind = 0;
    depth = readNpy(path, file_size, kind);
    scale = scale_given ? depth_scale_m_per_unit : (kind == 'u' ? 0.001 : 1.0);
  } else {
    const cv::Mat image = readImage(path, file_size, "depth image");
    if (image.channels() != 1) {
      throw std::runtime_error("depth image " + quoted(path) + " is a " + typeName(image) +
                               " image: a colour image, not a depth image (depth images have "
                               "one 16-bit or float channel)");
    }
    switch (image.depth()) {
      case CV_16U:
        image.convertTo(depth, CV_32F);
        scale = scale_given ? depth_scale_m_per_unit : 0.001;
        break;
      case CV_32F:
      case CV_64F:
        image.convertTo(depth, CV_32F);
        scale = scale_given ? depth_scale_m_per_unit : 1.0;
        break;
      case CV_8U:
        throw std::runtime_error(
            "depth image " + quoted(path) +
            " is an 8-bit image, not a depth image (depth images are 16-bit or float). If it is "
            "a bin height-map image, give --heightmap --pixel-mm P --height-step-mm H");
      default:
        throw std::runtime_error("depth image " + quoted(path) + " has pixel type " +
                                 typeName(image) +
                                 ", which is not a depth format (16-bit unsigned or float)");
    }
  }
  toMetres(depth, scale);
  if (cv::countNonZero(depth == depth) == 0) {  // NaN != NaN
    throw std::runtime_error("depth image " + quoted(path) +
                             " has no valid depth pixel (all 0 or non-finite)");
  }
  return depth;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr depthToCloud(const cv::Mat& depth_m,
                                                 const Intrinsics& intrinsics) {
  const Intrinsics& k = intrinsics;
  auto bad = [](const std::string& what, double v) {
    throw std::invalid_argument("depthToCloud: " + what + " = " + io_detail::formatNumber(v) +
                                " is invalid (fx, fy must be finite and > 0, cx, cy finite)");
  };
  if (!std::isfinite(k.fx) || k.fx <= 0) bad("fx", k.fx);
  if (!std::isfinite(k.fy) || k.fy <= 0) bad("fy", k.fy);
  if (!std::isfinite(k.cx)) bad("cx", k.cx);
  if (!std::isfinite(k.cy)) bad("cy", k.cy);
  if (depth_m.empty() || depth_m.type() != CV_32FC1) {
    throw std::invalid_argument(
        "depthToCloud: the depth image must be a non-empty CV_32FC1 "
        "image in metres");
  }
  if ((k.width > 0 && k.width != depth_m.cols) || (k.height > 0 && k.height != depth_m.rows)) {
    throw std::invalid_argument("depthToCloud: the depth image is " + std::to_string(depth_m.cols) +
                                "x" + std::to_string(depth_m.rows) +
                                " but the intrinsics are for " + std::to_string(k.width) + "x" +
                                std::to_string(k.height));
  }
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(
      static_cast<std::uint32_t>(depth_m.cols), static_cast<std::uint32_t>(depth_m.rows));
  bool dense = true;
  for (int v = 0; v < depth_m.rows; ++v) {
    const float* row = depth_m.ptr<float>(v);
    for (int u = 0; u < depth_m.cols; ++u) {
      // Row-major index: at(u, v) refuses 1-row clouds (PCL calls them unorganized).
      pcl::PointXYZ& p =
          (*cloud)[static_cast<std::size_t>(v) * static_cast<std::size_t>(depth_m.cols) +
                   static_cast<std::size_t>(u)];
      const float z = row[u];
      if (!std::isfinite(z) || z <= 0) {
        p.x = p.y = p.z = kNaN;
        dense = false;
        continue;
      }
      p.x = static_cast<float>((u - k.cx) * z / k.fx);
      p.y = static_cast<float>((v - k.cy) * z / k.fy);
      p.z = z;
    }
  }
  cloud->is_dense = dense;
  return cloud;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr loadHeightMapImage(const std::string& path, double pixel_mm,
                                                       double height_step_mm,
                                                       bool zero_is_unknown) {
  checkPositiveMm("pixel_mm", pixel_mm);
  checkPositiveMm("height_step_mm", height_step_mm);
  const std::uintmax_t file_size = io_detail::checkInputFile(path, "height-map image");
  const cv::Mat image = readImage(path, file_size, "height-map image");
  if (image.depth() != CV_8U && image.depth() != CV_16U) {
    throw std::runtime_error("height-map image " + quoted(path) + " is a " + typeName(image) +
                             " image; height-map images are 8- or 16-bit (for a depth image "
                             "give --intrinsics instead of --heightmap)");
  }
  cv::Mat grey;
  if (image.channels() == 1) {
    grey = image;
  } else if (image.channels() == 3) {
    std::vector<cv::Mat> ch;
    cv::split(image, ch);
    if (cv::countNonZero(ch[0] != ch[1]) != 0 || cv::countNonZero(ch[0] != ch[2]) != 0) {
      throw std::runtime_error("height-map image " + quoted(path) +
                               " is a colour image (its 3 channels differ), not a grey height "
                               "map (convert it to one grey channel first)");
    }
    grey = ch[0];
  } else {
    throw std::runtime_error("height-map image " + quoted(path) + " has " +
                             std::to_string(image.channels()) +
                             " channels; height-map images have 1 (or 3 identical) channels");
  }
  const double max_value = image.depth() == CV_8U ? 255.0 : 65535.0;
  cv::Mat values;
  grey.convertTo(values, CV_64F);

  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(
      static_cast<std::uint32_t>(values.cols), static_cast<std::uint32_t>(values.rows));
  bool dense = true;
  int known = 0;
  for (int r = 0; r < values.rows; ++r) {
    const double* row = values.ptr<double>(r);
    for (int c = 0; c < values.cols; ++c) {
      pcl::PointXYZ& p =
          (*cloud)[static_cast<std::size_t>(r) * static_cast<std::size_t>(values.cols) +
                   static_cast<std::size_t>(c)];
      if (zero_is_unknown && row[c] == 0.0) {
        p.x = p.y = p.z = kNaN;
        dense = false;
        continue;
      }
      const double height_mm = row[c] * height_step_mm;
      p.x = static_cast<float>(c * pixel_mm / 1000.0);
      p.y = static_cast<float>(r * pixel_mm / 1000.0);
      p.z = static_cast<float>((max_value * height_step_mm - height_mm) / 1000.0 +
                               kHeightMapStandoff_m);
      ++known;
    }
  }
  if (known == 0) {
    throw std::runtime_error("height-map image " + quoted(path) +
                             " has no known pixel (all 0 with zero-is-unknown)");
  }
  cloud->is_dense = dense;
  return cloud;
}

}  // namespace graspability
