#pragma once
// Test-only helpers of the height-map tests (test_height_map_*.cpp): the
// synthetic scenes' clouds and the projection's parameters.
#include <graspability/scene/height_map_projection.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstdint>
#include <string>

namespace graspability::test {

/// makeNamedScene(name, seed) rendered by renderScene() with seed 0.
pcl::PointCloud<pcl::PointXYZ>::Ptr renderNamed(const std::string& name, std::uint32_t seed = 0);

/// The default projection parameters at `resolution_m` cells.
HeightMapParams paramsAt(double resolution_m);

bool finitePoint(const pcl::PointXYZ& p);

}  // namespace graspability::test
