#pragma once
/// @file detail/point_types.h
/// @brief Internal: the one list of point types the library precompiles its
///        templates for (explicit instantiations and extern declarations).

#include <pcl/point_types.h>

/// Calls X(T) for every precompiled point type T.
#define GRASPABILITY_PRECOMPILED_POINT_TYPES(X) \
  X(pcl::PointXYZ)                              \
  X(pcl::PointXYZRGB)                           \
  X(pcl::PointXYZRGBA)                          \
  X(pcl::PointNormal)
