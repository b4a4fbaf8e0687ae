#pragma once
/// @file detail/points.h
/// @brief Internal (not part of the API): which input points the library
///        uses, and the checked walk over a cloud or its indices. One home for
///        the projection, the 3D check, the scene-scale check and the CLI.

#include <Eigen/Core>
#include <pcl/point_cloud.h>
#include <pcl/types.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace graspability::detail {

/// Coordinates beyond this magnitude (metres) are treated as sensor garbage.
constexpr double kMaxCoordinateM = 1e6;

/// A usable point: finite, and no coordinate beyond kMaxCoordinateM.
inline bool usableXYZ(double x, double y, double z) {
  return std::isfinite(x) && std::isfinite(y) && std::isfinite(z) &&
         std::abs(x) <= kMaxCoordinateM && std::abs(y) <= kMaxCoordinateM &&
         std::abs(z) <= kMaxCoordinateM;
}

/// usableXYZ() of a PCL point.
template <typename PointT>
inline bool usablePoint(const PointT& p) {
  return usableXYZ(p.x, p.y, p.z);
}

/// Position in `indices` of the first index outside [0, size), or −1.
inline std::ptrdiff_t firstIndexOutOfRange(const pcl::Indices& indices, std::size_t size) {
  const auto n = static_cast<std::int64_t>(size);
  for (std::size_t i = 0; i < indices.size(); ++i) {
    if (indices[i] < 0 || static_cast<std::int64_t>(indices[i]) >= n)
      return static_cast<std::ptrdiff_t>(i);
  }
  return -1;
}

/// Calls `fn(index, point)` for every usable point of the cloud, restricted
/// to `indices` when not null.
/// @throws std::invalid_argument naming `caller` for an out-of-range index.
template <typename PointT, typename Fn>
void forEachUsableIndex(const pcl::PointCloud<PointT>& cloud, const pcl::Indices* indices,
                        const char* caller, Fn&& fn) {
  if (indices) {
    const auto n = static_cast<std::int64_t>(cloud.size());
    for (const auto idx : *indices) {
      if (idx < 0 || static_cast<std::int64_t>(idx) >= n) {
        std::ostringstream msg;
        msg << "graspability::" << caller << ": index " << idx << " is out of range for a cloud of "
            << n << " points (valid: 0.." << n - 1 << ")";
        throw std::invalid_argument(msg.str());
      }
      const PointT& p = cloud[static_cast<std::size_t>(idx)];
      if (usablePoint(p)) fn(static_cast<pcl::index_t>(idx), p);
    }
  } else {
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const PointT& p = cloud[i];
      if (usablePoint(p)) fn(static_cast<pcl::index_t>(i), p);
    }
  }
}

/// forEachUsableIndex() without the index.
template <typename PointT, typename Fn>
void forEachUsablePoint(const pcl::PointCloud<PointT>& cloud, const pcl::Indices* indices,
                        const char* caller, Fn&& fn) {
  forEachUsableIndex(cloud, indices, caller, [&fn](pcl::index_t, const PointT& p) { fn(p); });
}

/// The usable points of `cloud` (restricted to `indices` when not null), in
/// order, as floats (camera frame, metres).
/// @throws std::invalid_argument naming `caller` for an out-of-range index.
template <typename PointT>
std::vector<Eigen::Vector3f> usablePoints(const pcl::PointCloud<PointT>& cloud,
                                          const pcl::Indices* indices, const char* caller) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(indices ? indices->size() : cloud.size());
  forEachUsablePoint(cloud, indices, caller,
                     [&](const PointT& p) { out.emplace_back(p.x, p.y, p.z); });
  return out;
}

/// The usable points of an organized `cloud` along its image border: the
/// outer `fraction` of its rows and of its columns (at least 2 pixels each;
/// SceneInput::view_edge_points). Empty for an unorganized cloud or fraction 0.
template <typename PointT>
std::vector<Eigen::Vector3f> viewEdgePoints(const pcl::PointCloud<PointT>& cloud, double fraction) {
  std::vector<Eigen::Vector3f> out;
  const long w = static_cast<long>(cloud.width), h = static_cast<long>(cloud.height);
  if (!(fraction > 0.0) || h < 2 || w < 2 || static_cast<std::size_t>(w * h) != cloud.size())
    return out;
  const auto band = [fraction](long n) {
    return std::max(2L, static_cast<long>(std::lround(fraction * static_cast<double>(n))));
  };
  const long band_c = band(w), band_r = band(h);
  for (long r = 0; r < h; ++r) {
    const bool edge_row = r < band_r || r >= h - band_r;
    for (long c = 0; c < w; ++c) {
      if (!edge_row && c >= band_c && c < w - band_c) c = w - band_c;  // skip the inside
      const PointT& p = cloud[static_cast<std::size_t>(r * w + c)];
      if (usablePoint(p)) out.emplace_back(p.x, p.y, p.z);
    }
  }
  return out;
}

}  // namespace graspability::detail
