#pragma once
/// @file scene/height_map_projection.h
/// @brief Projection of PCL clouds (organized or not) into a HeightMap; the
///        only stage besides the PCL class that is templated on PointT.

#include <graspability/detail/precompile.h>
#include <graspability/scene/height_map.h>
#include <graspability/scene/scene_params.h>

#include <pcl/point_cloud.h>
#include <pcl/types.h>

#include <cstddef>
#include <vector>

namespace graspability {

/// Projects the finite points of `cloud` (restricted to `indices` when not
/// null) into a height map: each cell holds the highest point (largest
/// −p·a). The map spans the bounding box of the points in (u, v), grown by
/// half a cell on every side: its origin (u_min_m, v_min_m) lies half a cell
/// before the lowest point, so a point lattice with the cell's spacing (a
/// height-map image at --resolution-mm = --pixel-mm, or any multiple of the
/// cell) lies on cell centres, exactly one point per cell, never on cell
/// borders where float rounding would alias two points into one cell and
/// leave the next empty. A point p lies in cell floor((p·axis_u − u_min_m)/res).
/// Points with a
/// non-finite coordinate or one beyond 1e6 m (sensor garbage; the 3D check in
/// GraspVerifier ignores the same points) are skipped. Camera frame, metres.
/// @throws std::invalid_argument if there is no finite point, the resolution is
///         not positive, the approach is degenerate, or the map would have more
///         than params.max_cells cells (the message gives the size and the fix).
template <typename PointT>
HeightMap projectHeightMap(const pcl::PointCloud<PointT>& cloud, const pcl::Indices* indices,
                           const HeightMapParams& params);

/// Projects `cloud` into the existing frame and size of `like` (same cells),
/// producing a map of the same geometry (used for the background capture);
/// points outside its cells are dropped, unusable points skipped as in
/// projectHeightMap().
/// @throws std::invalid_argument if `like` is empty or has no positive resolution.
template <typename PointT>
HeightMap projectIntoFrame(const pcl::PointCloud<PointT>& cloud, const HeightMap& like,
                           const pcl::Indices* indices = nullptr);

/// Marks as background the known cells of `map` whose height is at most the
/// height of the same cell in `background` (same geometry) plus `tolerance_m`
/// (metres): walls, ledges and the floor of an empty-bin capture. Cells
/// unknown in the background are left alone.
/// @throws std::invalid_argument if the sizes differ, a map is empty, or the
///         tolerance is negative or not finite.
void markBackground(HeightMap& map, const HeightMap& background, double tolerance_m);

/// Labels kBackgroundMask every known cell of `map` whose top point is not on
/// the object mask: `objects` is the projection of the mask's points into the
/// same frame (projectIntoFrame() with the mask's indices); a cell is on the
/// mask when `objects` reaches the map's height there (within 1e-6 m).
/// Labelled cells are obstacles, never contact.
/// @throws std::invalid_argument if the sizes differ or a map is empty.
void markOutsideMask(HeightMap& map, const HeightMap& objects);

/// projectHeightMap() of points in the camera frame (metres), e.g. the
/// usable points of a cloud (detail::usablePoints()); unusable points are
/// skipped. The same map as the cloud version for the same points.
/// @throws std::invalid_argument as the cloud version.
HeightMap projectHeightMap(const std::vector<Eigen::Vector3f>& points,
                           const HeightMapParams& params);

/// projectIntoFrame() of points in the camera frame (metres).
/// @throws std::invalid_argument as the cloud version.
HeightMap projectIntoFrame(const std::vector<Eigen::Vector3f>& points, const HeightMap& like);

/// estimateSupportApproach() of points in the camera frame (metres); unusable
/// points are skipped. The same axis as the cloud version for the same points.
/// @throws as the cloud version.
Eigen::Vector3d estimateSupportApproach(const std::vector<Eigen::Vector3f>& points,
                                        double distance_threshold_m = 0.01,
                                        double* inlier_fraction = nullptr);

/// Checks the projection parameters: a finite resolution > 0 and a finite,
/// non-zero approach axis.
/// @throws std::invalid_argument naming `caller`, the value and the rule.
void validateHeightMapParams(const HeightMapParams& params, const char* caller);

namespace detail {
/// The usable points (finite, within 1e6 m) of `cloud`, restricted to `indices`
/// when not null, as floats (camera frame, metres).
template <typename PointT>
std::vector<Eigen::Vector3f> usablePoints(const pcl::PointCloud<PointT>& cloud,
                                          const pcl::Indices* indices);
}  // namespace detail

/// Dominant support plane (table, bin floor) by PCL's RANSAC plane
/// segmentation; returns the unit approach axis along the plane normal,
/// pointing away from the camera (into the plane). `distance_threshold_m` is
/// RANSAC's inlier distance, metres. `inlier_fraction` (if not null) receives
/// the fraction of usable points that are inliers.
/// @throws std::runtime_error if fewer than 3 finite points or no plane is found.
template <typename PointT>
Eigen::Vector3d estimateSupportApproach(const pcl::PointCloud<PointT>& cloud,
                                        const pcl::Indices* indices,
                                        double distance_threshold_m = 0.01,
                                        double* inlier_fraction = nullptr);

}  // namespace graspability

#if GRASPABILITY_DETAIL_HEADER_ONLY  // PCL_NO_PRECOMPILE or GRASPABILITY_NO_PRECOMPILE
#include <graspability/scene/impl/height_map_projection.hpp>
#else
#include <graspability/detail/point_types.h>
namespace graspability {
// Precompiled in the library (src/scene/height_map_projection.cpp). For another point
// type, define PCL_NO_PRECOMPILE or GRASPABILITY_NO_PRECOMPILE, or include
// impl/height_map_projection.hpp.
#define GRASPABILITY_DECLARE_PROJECTION(T)                                                        \
  extern template HeightMap projectHeightMap<T>(const pcl::PointCloud<T>&, const pcl::Indices*,   \
                                                const HeightMapParams&);                          \
  extern template HeightMap projectIntoFrame<T>(const pcl::PointCloud<T>&, const HeightMap&,      \
                                                const pcl::Indices*);                             \
  extern template std::vector<Eigen::Vector3f> detail::usablePoints<T>(const pcl::PointCloud<T>&, \
                                                                       const pcl::Indices*);      \
  extern template Eigen::Vector3d estimateSupportApproach<T>(                                     \
      const pcl::PointCloud<T>&, const pcl::Indices*, double, double*);
GRASPABILITY_PRECOMPILED_POINT_TYPES(GRASPABILITY_DECLARE_PROJECTION)
#undef GRASPABILITY_DECLARE_PROJECTION
}  // namespace graspability
#endif
