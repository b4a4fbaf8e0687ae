#include "support/height_map_scenes.h"

#include <graspability/synthetic/synthetic.h>

#include <cmath>

namespace graspability::test {

pcl::PointCloud<pcl::PointXYZ>::Ptr renderNamed(const std::string& name, std::uint32_t seed) {
  return renderScene(makeNamedScene(name, seed), 0);
}

HeightMapParams paramsAt(double resolution_m) {
  HeightMapParams p;
  p.resolution_m = resolution_m;
  return p;
}

bool finitePoint(const pcl::PointXYZ& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

}  // namespace graspability::test
