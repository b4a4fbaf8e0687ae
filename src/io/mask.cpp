/// @file io/mask.cpp
/// @brief Object masks (segmentation images) aligned with organized clouds.

#include <graspability/io/io.h>
#include "io/image_codecs.h"
#include "io/io_util.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <sys/stat.h>

#include <cstdint>
#include <string>
#include <vector>

namespace graspability {
namespace {

/// 255 where `image` is non-zero (object), 0 elsewhere, for every bit depth:
/// 8- and 16-bit and float masks alike; in a colour mask a pixel with any
/// non-zero grey or colour channel (alpha aside) is an object pixel. Empty for an
/// empty image.
cv::Mat objectPixels(const cv::Mat& image) {
  if (image.empty()) return cv::Mat();
  std::vector<cv::Mat> channels;
  cv::split(image, channels);
  if (channels.size() == 2 || channels.size() == 4) channels.pop_back();  // alpha: no label
  cv::Mat object = channels[0] != 0;
  for (std::size_t i = 1; i < channels.size(); ++i) object |= channels[i] != 0;
  return object;
}

}  // namespace

pcl::IndicesPtr loadObjectMask(const std::string& path, const pcl::PointCloud<pcl::PointXYZ>& cloud,
                               const std::string& cloud_name) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw std::runtime_error("cannot open mask file '" + path + "' (no such file)");
  }
  if (!S_ISREG(st.st_mode)) {
    throw std::runtime_error("mask '" + path + "' is not a regular file");
  }
  constexpr long long kMaxMaskBytes = 256LL << 20;
  if (static_cast<long long>(st.st_size) > kMaxMaskBytes) {
    throw std::runtime_error("mask '" + path + "' is " + std::to_string(st.st_size) +
                             " bytes; at most 256 MiB are read");
  }
  if (cloud.height <= 1) {
    throw std::runtime_error(
        "--mask needs an organized input (a depth image or an organized "
        ".pcd); '" +
        cloud_name + "' is unorganized (" + std::to_string(cloud.width) + " x " +
        std::to_string(cloud.height) + " points)");
  }
  // The header first: an image the file cannot hold, or beyond the loaders'
  // limits, is refused before a decoder allocates anything.
  io_detail::checkImageHeader(path, static_cast<std::uintmax_t>(st.st_size), "mask");
  const cv::Mat mask = objectPixels(io_detail::imreadImage(path, cv::IMREAD_UNCHANGED));
  if (mask.empty()) {
    throw std::runtime_error("cannot read mask '" + path + "' as an image (PNG or TIFF expected)");
  }
  if (mask.cols != static_cast<int>(cloud.width) || mask.rows != static_cast<int>(cloud.height)) {
    throw std::runtime_error("mask '" + path + "' is " + std::to_string(mask.cols) + " x " +
                             std::to_string(mask.rows) + " pixels but '" + cloud_name + "' is " +
                             std::to_string(cloud.width) + " x " + std::to_string(cloud.height) +
                             "; the mask must be aligned with the depth image / organized cloud");
  }
  auto indices = pcl::make_shared<pcl::Indices>();
  for (int r = 0; r < mask.rows; ++r) {
    const unsigned char* m = mask.ptr<unsigned char>(r);
    for (int c = 0; c < mask.cols; ++c)
      if (m[c] != 0) indices->push_back(static_cast<pcl::index_t>(r * mask.cols + c));
  }
  if (indices->empty()) {
    throw std::runtime_error("mask '" + path + "' has no object pixel (all zero)");
  }
  return indices;
}

}  // namespace graspability
