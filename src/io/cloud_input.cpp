/// @file io/cloud_input.cpp
/// @brief loadCloud(): a PCD cloud, a depth image with intrinsics or a bin
///        height-map image, by file type.

#include <graspability/io/io.h>

#include "io/io_util.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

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

using io_detail::quoted;

pcl::PointCloud<pcl::PointXYZ>::Ptr loadCloud(const std::string& path, const InputOptions& opts) {
  io_detail::checkInputFile(path, "input");
  const std::string ext = io_detail::lowerExtension(path);
  if (ext == ".pcd") {
    if (opts.heightmap) {
      throw std::runtime_error("input " + quoted(path) +
                               " is a PCD point cloud: --heightmap applies to height-map images "
                               "(.png, .tif) only; drop --heightmap");
    }
    return loadPcd(path);
  }
  const bool image = ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".npy";
  if (!image) {
    throw std::runtime_error("input " + quoted(path) + ": unsupported file type '" + ext +
                             "' (give a .pcd point cloud, a depth image .png/.tif/.tiff/.npy "
                             "with --intrinsics, or a height-map image with --heightmap)");
  }
  if (opts.heightmap) {
    if (ext == ".npy") {
      throw std::runtime_error("input " + quoted(path) +
                               ": --heightmap reads 8/16-bit .png/.tif images, not .npy arrays "
                               "(for a depth array drop --heightmap and give --intrinsics)");
    }
    if (!(opts.pixel_mm > 0) || !(opts.height_step_mm > 0)) {
      throw std::runtime_error("height-map image " + quoted(path) +
                               " needs --pixel-mm P and --height-step-mm H (both > 0)");
    }
    try {
      return loadHeightMapImage(path, opts.pixel_mm, opts.height_step_mm, opts.zero_is_unknown);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error("height-map image " + quoted(path) + ": " + e.what());
    }
  }
  const cv::Mat depth = loadDepthImage(path, opts.depth_scale_m_per_unit);
  if (!opts.intrinsics) {
    throw std::runtime_error("depth image " + quoted(path) +
                             " needs --intrinsics fx,fy,cx,cy (or an intrinsics file: gqcnn "
                             ".intr JSON or a 3x3 matrix)");
  }
  checkIntrinsicsSize(*opts.intrinsics, depth.cols, depth.rows, path);
  try {
    return depthToCloud(depth, *opts.intrinsics);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("depth image " + quoted(path) + ": " + e.what());
  }
}

}  // namespace graspability
