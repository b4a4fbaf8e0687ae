#include "support/grasp_checks.h"

#include <cmath>
#include <fstream>

namespace graspability::test {

bool insidePolygon(const Polygon2d& polygon, const Eigen::Vector2d& point) {
  bool inside = false;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[j];
    if ((a.y() > point.y()) != (b.y() > point.y())) {
      const double x = a.x() + (point.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (point.x() < x) inside = !inside;
    }
  }
  return inside;
}

PointCheck bruteForceCheck(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Grasp& grasp,
                           const HandModel& hand) {
  const HandState state{grasp.opening_width_m, 0.0};  // grasp frame already holds θ
  const std::vector<Polygon2d> fingers = hand.fingerPolygons(state);
  const Polygon2d contact = hand.contactPolygon(state);
  PointCheck result;
  for (const auto& p : cloud) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    const Eigen::Vector3d rel = p.getVector3fMap().cast<double>() - grasp.position_m;
    const double z_up = -rel.dot(grasp.approach());
    if (z_up <= 0) continue;
    const Eigen::Vector2d q(rel.dot(grasp.closing()), rel.dot(grasp.breadth()));
    for (const auto& f : fingers)
      if (insidePolygon(f, q)) ++result.finger_points;
    if (insidePolygon(contact, q)) ++result.gap_points;
  }
  return result;
}

std::string sourcePath(const std::string& relative) {
  return std::string(GRASPABILITY_SOURCE_DIR) + "/" + relative;
}

std::string dataPath(const std::string& relative) {
  const std::string path = std::string(GRASPABILITY_DATA_DIR) + "/" + relative;
  std::ifstream f(path);
  return f.good() ? path : std::string();
}

}  // namespace graspability::test
