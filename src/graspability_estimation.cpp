/// @file graspability_estimation.cpp
/// @brief Non-template parts of GraspabilityEstimation and its explicit
///        instantiations for PCL's common point types.

#include <graspability/graspability_estimation.h>
#include <graspability/impl/graspability_estimation.hpp>
#include <graspability/impl/height_map_projection.hpp>  // detail::kMaxCoordinateM

#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace graspability {

HandModel defaultParallelHand() { return HandModel::parallel(0.010, 0.020, 0.020, 0.060, 0.030); }

namespace detail {

void throwSetterError(const char* setter, const std::string& what) {
  throw std::invalid_argument(std::string("[graspability::GraspabilityEstimation::") + setter +
                              "] " + what);
}

namespace {
void requireRange(const char* setter, const char* field, double value, double lo, double hi,
                  const char* unit) {
  if (!std::isfinite(value) || value < lo || value > hi) {
    std::ostringstream os;
    os << field << " = " << value << " " << unit << " is outside [" << lo << ", " << hi << "] "
       << unit;
    throwSetterError(setter, os.str());
  }
}
}  // namespace

void checkSearchParams(const SearchParams& p, const char* setter) {
  // What evaluateGraspability() itself requires, so that a value the setter
  // accepts never makes compute() fail...
  try {
    validateSearchParams(p);
  } catch (const std::invalid_argument& e) {
    throwSetterError(setter, e.what());
  }
  // ...and the caps of the PCL-facing class (grids and thread counts a
  // mistyped unit would make absurd).
  requireRange(setter, "width_step_m", p.width_step_m, 1e-5, 1.0, "m");
  requireRange(setter, "angle_step_rad", p.angle_step_rad, 1e-4, 2 * M_PI, "rad");
  requireRange(setter, "level_step_m", p.level_step_m, 1e-5, 1.0, "m");
  requireRange(setter, "max_levels", p.max_levels, 1, 1000, "levels");
  requireRange(setter, "min_contact_area_m2", p.min_contact_area_m2, 0.0, 0.01, "m^2");
  requireRange(setter, "min_contact_ratio", p.min_contact_ratio, 0.0, 1.0, "");
  requireRange(setter, "collision_tolerance_cells", p.collision_tolerance_cells, 0.0, 1e6, "cells");
  requireRange(setter, "smoothing_sigma_m", p.smoothing_sigma_m, -1.0, 1.0, "m");
  requireRange(setter, "min_score", p.min_score, 0.0, 1.0, "");
  requireRange(setter, "max_peaks_per_map", p.max_peaks_per_map, 1, 100000, "peaks");
  requireRange(setter, "stop_score", p.stop_score, -1.0, 1.0, "");
  requireRange(setter, "threads", p.threads, 0, 1024, "threads");
}

void checkRankingParams(const RankingParams& p, const char* setter) {
  requireRange(setter, "top_k", p.top_k, 1, 100000, "grasps");
  requireRange(setter, "nms_distance_m", p.nms_distance_m, -1.0, 10.0, "m");
}

void dropCentresOffTargets(std::vector<Candidate>& candidates, const HeightMap& map) {
  if (map.background.empty()) return;
  std::size_t kept = 0;
  for (const Candidate& c : candidates) {
    const int col = static_cast<int>(std::floor(c.col)), row = static_cast<int>(std::floor(c.row));
    if (col >= 0 && col < map.cols() && row >= 0 && row < map.rows()) {
      const unsigned char label = map.background.at<unsigned char>(row, col);
      if (label == kBackgroundMask || label == kBackgroundContainer) continue;
    }
    candidates[kept++] = c;
  }
  candidates.resize(kept);
}

bool SceneBounds::add(double x, double y, double z) {
  if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z)) ||
      std::abs(x) > kMaxCoordinateM || std::abs(y) > kMaxCoordinateM ||
      std::abs(z) > kMaxCoordinateM)
    return false;
  const Eigen::Vector3d p(x, y, z);
  min_m = min_m.cwiseMin(p);
  max_m = max_m.cwiseMax(p);
  ++points;
  return true;
}

// Two rules, both for clouds given in millimetres where metres are expected:
//  1. A scene wider than kMaxSceneExtent_m = 100 m along any axis: no bin or
//     table scene is, while the same scene in millimetres (0.3–2 m → 300–2000
//     "m") always is. Refused before any allocation.
//  2. A smaller cloud whose extent exceeds 1000 hand radii *and* whose height
//     map would exceed params.max_cells at the chosen resolution: a crop in
//     millimetres (a 60 mm patch is "60 m"). The projection would refuse such
//     a map anyway; this rule only gives the likely cause instead of "use a
//     coarser resolution". The map size is estimated from the two largest
//     sides of the bounding box.
std::string checkSceneScale(const SceneBounds& b, const HandModel& hand,
                            const HeightMapParams& params) {
  constexpr double kMaxSceneExtent_m = 100.0;
  if (b.points == 0) return "";
  const Eigen::Vector3d size = b.max_m - b.min_m;
  const double extent = size.maxCoeff();
  std::ostringstream os;
  os.precision(4);
  const auto describe = [&] {
    os << "the usable points span " << size.x() << " x " << size.y() << " x " << size.z()
       << " m (x, y, z; " << b.points << " points)";
  };
  if (extent > kMaxSceneExtent_m) {
    describe();
    os << ", more than " << kMaxSceneExtent_m
       << " m: this looks like millimetres; scale by 0.001 (graspability works in metres, "
          "e.g. pcl::transformPointCloud with Eigen::Affine3f(Eigen::Scaling(0.001f)))";
    return os.str();
  }
  double sides[3] = {size.x(), size.y(), size.z()};
  std::sort(sides, sides + 3);
  const double res = params.resolution_m;
  const double cells = (std::floor(sides[2] / res) + 1.0) * (std::floor(sides[1] / res) + 1.0);
  const double hand_radius = hand.maxRadius_m();
  if (extent > 1000.0 * hand_radius && cells > static_cast<double>(params.max_cells)) {
    describe();
    os << ", more than 1000 times the hand's radius of " << hand_radius * 1000.0
       << " mm, and the height map would need about " << cells << " cells at "
       << res * 1000.0 << " mm per cell (limit " << params.max_cells
       << "): this looks like millimetres; scale by 0.001 (graspability works in metres)";
    return os.str();
  }
  return "";
}

namespace {
bool sameCandidate(const Candidate& a, const Candidate& b) {
  return a.state_index == b.state_index && a.level_index == b.level_index && a.row == b.row &&
         a.col == b.col && a.state.opening_width_m == b.state.opening_width_m &&
         a.state.angle_rad == b.state.angle_rad;
}
}  // namespace

std::vector<Grasp> rankAndVerify(const std::vector<Candidate>& sorted_candidates,
                                 const HeightMap& map, const HandModel& hand,
                                 const RankingParams& ranking, const GraspVerifier* verifier,
                                 int& rejected) {
  rejected = 0;
  // NMS runs among the candidates not (yet) rejected by the 3D check, so a
  // colliding candidate never suppresses a valid neighbour. Each pass rejects
  // at least one candidate or ends, and a verified survivor stays a survivor
  // (removing a candidate only removes suppressors).
  std::vector<Candidate> remaining = sorted_candidates;
  for (;;) {
    const std::vector<Candidate> survivors =
        suppressNonMaxima(remaining, hand, ranking, ranking.top_k);
    std::vector<Grasp> grasps;
    std::vector<Candidate> colliding;
    for (const Candidate& c : survivors) {
      Grasp g = backProject(c, map, hand);
      if (verifier && !verifier->check(g).collisionFree()) {
        colliding.push_back(c);
        continue;
      }
      g.rank = static_cast<int>(grasps.size()) + 1;
      grasps.push_back(g);
    }
    if (colliding.empty()) return grasps;
    rejected += static_cast<int>(colliding.size());
    remaining.erase(std::remove_if(remaining.begin(), remaining.end(),
                                   [&](const Candidate& c) {
                                     return std::any_of(colliding.begin(), colliding.end(),
                                                        [&](const Candidate& x) {
                                                          return sameCandidate(c, x);
                                                        });
                                   }),
                    remaining.end());
  }
}

}  // namespace detail
}  // namespace graspability

GRASPABILITY_INSTANTIATE_GraspabilityEstimation(pcl::PointXYZ)
GRASPABILITY_INSTANTIATE_GraspabilityEstimation(pcl::PointXYZRGB)
GRASPABILITY_INSTANTIATE_GraspabilityEstimation(pcl::PointXYZRGBA)
GRASPABILITY_INSTANTIATE_GraspabilityEstimation(pcl::PointNormal)
