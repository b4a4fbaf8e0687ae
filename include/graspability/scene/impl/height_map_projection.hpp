#pragma once
/// @file scene/impl/height_map_projection.hpp
/// @brief Template definitions of height_map_projection.h (PCL's impl/ pattern):
///        the cloud versions take the usable points of the cloud (and its
///        indices) and hand them to the non-template versions compiled in the
///        library. Included by src/scene/height_map_projection.cpp for the
///        precompiled point types, and by height_map_projection.h when
///        GRASPABILITY_NO_PRECOMPILE is set.

#include <graspability/detail/points.h>
#include <graspability/scene/height_map_projection.h>

#include <sstream>
#include <stdexcept>
#include <string>

namespace graspability {

namespace detail {
template <typename PointT>
std::vector<Eigen::Vector3f> usablePoints(const pcl::PointCloud<PointT>& cloud,
                                          const pcl::Indices* indices) {
  return usablePoints(cloud, indices, "usablePoints");
}
}  // namespace detail

template <typename PointT>
HeightMap projectHeightMap(const pcl::PointCloud<PointT>& cloud, const pcl::Indices* indices,
                           const HeightMapParams& params) {
  validateHeightMapParams(params, "projectHeightMap");
  const std::vector<Eigen::Vector3f> points =
      detail::usablePoints(cloud, indices, "projectHeightMap");
  if (points.empty()) {
    std::ostringstream msg;
    msg << "graspability::projectHeightMap: no usable point (finite, within 1e6 m) in the cloud ("
        << cloud.size() << " points"
        << (indices ? ", " + std::to_string(indices->size()) + " indices" : std::string()) << ")";
    throw std::invalid_argument(msg.str());
  }
  return projectHeightMap(points, params);
}

template <typename PointT>
HeightMap projectIntoFrame(const pcl::PointCloud<PointT>& cloud, const HeightMap& like,
                           const pcl::Indices* indices) {
  return projectIntoFrame(detail::usablePoints(cloud, indices, "projectIntoFrame"), like);
}

template <typename PointT>
Eigen::Vector3d estimateSupportApproach(const pcl::PointCloud<PointT>& cloud,
                                        const pcl::Indices* indices, double distance_threshold_m,
                                        double* inlier_fraction) {
  if (!(distance_threshold_m > 0.0) || !std::isfinite(distance_threshold_m)) {
    std::ostringstream msg;
    msg << "graspability::estimateSupportApproach: distance_threshold_m = " << distance_threshold_m
        << " must be a finite value > 0 (metres)";
    throw std::invalid_argument(msg.str());
  }
  return estimateSupportApproach(detail::usablePoints(cloud, indices, "estimateSupportApproach"),
                                 distance_threshold_m, inlier_fraction);
}

}  // namespace graspability
