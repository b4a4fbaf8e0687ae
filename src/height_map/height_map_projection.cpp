/// @file height_map/height_map_projection.cpp
/// @brief Explicit instantiations of the projection templates and the
///        non-template background labelling.

#include <graspability/height_map/height_map_projection.h>
#include <graspability/height_map/impl/height_map_projection.hpp>

#include <graspability/detail/point_types.h>

#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>

namespace graspability {

void markBackground(HeightMap& map, const HeightMap& background, double tolerance_m) {
  if (map.height_m.size() != background.height_m.size() || map.empty()) {
    std::ostringstream msg;
    msg << "graspability::markBackground: the map is " << map.cols() << " x " << map.rows()
        << " cells but the background is " << background.cols() << " x " << background.rows()
        << " (both must be non-empty and share one frame: use projectIntoFrame)";
    throw std::invalid_argument(msg.str());
  }
  if (!std::isfinite(tolerance_m) || tolerance_m < 0.0) {
    std::ostringstream msg;
    msg << "graspability::markBackground: tolerance_m = " << tolerance_m
        << " must be finite and >= 0 (metres)";
    throw std::invalid_argument(msg.str());
  }
  if (map.background.size() != map.height_m.size() || map.background.type() != CV_8U)
    map.background = cv::Mat::zeros(map.height_m.size(), CV_8U);
  for (int r = 0; r < map.rows(); ++r) {
    const float* h = map.height_m.ptr<float>(r);
    const float* b = background.height_m.ptr<float>(r);
    std::uint8_t* out = map.background.ptr<std::uint8_t>(r);
    for (int c = 0; c < map.cols(); ++c) {
      if (std::isfinite(h[c]) && std::isfinite(b[c]) &&
          static_cast<double>(h[c]) <= static_cast<double>(b[c]) + tolerance_m)
        out[c] = 255;
    }
  }
}

void markOutsideMask(HeightMap& map, const HeightMap& objects) {
  if (map.height_m.size() != objects.height_m.size() || map.empty()) {
    std::ostringstream msg;
    msg << "graspability::markOutsideMask: the map is " << map.cols() << " x " << map.rows()
        << " cells but the object map is " << objects.cols() << " x " << objects.rows()
        << " (both must be non-empty and share one frame: use projectIntoFrame)";
    throw std::invalid_argument(msg.str());
  }
  if (map.background.size() != map.height_m.size() || map.background.type() != CV_8U)
    map.background = cv::Mat::zeros(map.height_m.size(), CV_8U);
  for (int r = 0; r < map.rows(); ++r) {
    const float* h = map.height_m.ptr<float>(r);
    const float* o = objects.height_m.ptr<float>(r);
    std::uint8_t* out = map.background.ptr<std::uint8_t>(r);
    for (int c = 0; c < map.cols(); ++c) {
      if (!std::isfinite(h[c]) || out[c] != 0) continue;
      if (!(std::isfinite(o[c]) && o[c] >= h[c] - 1e-6f)) out[c] = kBackgroundMask;
    }
  }
}

#define GRASPABILITY_INSTANTIATE_PROJECTION(T)                                             \
  template HeightMap projectHeightMap<T>(const pcl::PointCloud<T>&, const pcl::Indices*,   \
                                         const HeightMapParams&);                          \
  template HeightMap projectIntoFrame<T>(const pcl::PointCloud<T>&, const HeightMap&,      \
                                         const pcl::Indices*);                             \
  template std::vector<Eigen::Vector3f> detail::usablePoints<T>(const pcl::PointCloud<T>&, \
                                                                const pcl::Indices*);      \
  template Eigen::Vector3d estimateSupportApproach<T>(const pcl::PointCloud<T>&,           \
                                                      const pcl::Indices*, double, double*);

GRASPABILITY_PRECOMPILED_POINT_TYPES(GRASPABILITY_INSTANTIATE_PROJECTION)

#undef GRASPABILITY_INSTANTIATE_PROJECTION

}  // namespace graspability
