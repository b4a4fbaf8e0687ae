#pragma once
/// @file detail/point_types.h
/// @brief Internal: the one list of point types the library precompiles its
///        templates for (explicit instantiations and extern declarations).

#include <pcl/point_types.h>

#include <type_traits>

/// Calls X(T) for every precompiled point type T.
#define GRASPABILITY_PRECOMPILED_POINT_TYPES(X) \
  X(pcl::PointXYZ)                              \
  X(pcl::PointXYZRGB)                           \
  X(pcl::PointXYZRGBA)                          \
  X(pcl::PointNormal)

/// The same list as text, for the compile-time message of a missing instantiation.
#define GRASPABILITY_PRECOMPILED_POINT_TYPE_NAMES \
  "pcl::PointXYZ, pcl::PointXYZRGB, pcl::PointXYZRGBA, pcl::PointNormal"

namespace graspability::detail {
#define GRASPABILITY_DETAIL_IS_SAME(T) std::is_same_v<PointT, T> ||
/// True if the library holds the instantiations for PointT.
template <typename PointT>
inline constexpr bool kPrecompiledPoint =
    GRASPABILITY_PRECOMPILED_POINT_TYPES(GRASPABILITY_DETAIL_IS_SAME) false;
#undef GRASPABILITY_DETAIL_IS_SAME
}  // namespace graspability::detail
