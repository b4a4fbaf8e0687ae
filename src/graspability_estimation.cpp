/// @file graspability_estimation.cpp
/// @brief The explicit instantiations of GraspabilityEstimation for PCL's
///        common point types, and the setters' checks and the no-grasp
///        diagnosis of EstimationCore (estimation_checks.h).

#include <graspability/graspability_estimation.h>
#include <graspability/impl/graspability_estimation.hpp>
#include <graspability/detail/points.h>
#include <graspability/limits.h>

#include "estimation_checks.h"

#include <graspability/detail/point_types.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace graspability {

namespace detail {

void throwSetterError(const char* setter, const std::string& what) {
  throw std::invalid_argument(std::string("[graspability::GraspabilityEstimation::") + setter +
                              "] " + what);
}

namespace {
void requireRange(const char* setter, const char* field, double value, const ValueRange& range,
                  const char* unit) {
  const double lo = range.min, hi = range.max;
  if (!std::isfinite(value) || !range.contains(value)) {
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
  requireRange(setter, "width_step_m", p.width_step_m, limits::kWidthStep_m, "m");
  requireRange(setter, "angle_step_rad", p.angle_step_rad, limits::kAngleStep_rad, "rad");
  requireRange(setter, "level_step_m", p.level_step_m, limits::kLevelStep_m, "m");
  requireRange(setter, "max_levels", p.max_levels, limits::kMaxLevels, "levels");
  requireRange(setter, "min_contact_area_m2", p.min_contact_area_m2, limits::kMinContactArea_m2,
               "m^2");
  requireRange(setter, "min_contact_ratio", p.min_contact_ratio, limits::kMinContactRatio, "");
  requireRange(setter, "collision_tolerance_cells", p.collision_tolerance_cells,
               limits::kCollisionTolerance_cells, "cells");
  requireRange(setter, "smoothing_sigma_m", p.smoothing_sigma_m, limits::kSmoothingSigma_m, "m");
  requireRange(setter, "min_score", p.min_score, limits::kMinScore, "");
  requireRange(setter, "max_peaks_per_map", p.max_peaks_per_map, limits::kMaxPeaksPerMap, "peaks");
  requireRange(setter, "stop_score", p.stop_score, limits::kStopScore, "");
  requireRange(setter, "threads", p.threads, limits::kThreads, "threads");
}

void checkRankingParams(const RankingParams& p, const char* setter) {
  requireRange(setter, "top_k", p.top_k, limits::kTopK, "grasps");
  requireRange(setter, "nms_distance_m", p.nms_distance_m, limits::kNmsDistance_m, "m");
}

std::string diagnoseNoGrasp(const NoGraspReport& r, const HeightMap& map,
                            const ContainerInfo& container, const HandModel& hand,
                            const SearchParams& params, UnknownCells unknown) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  const double tilt_deg = container.tilt_rad * 180.0 / M_PI;
  const bool oblique = container.support_found && r.fixed_approach && tilt_deg > 30.0;
  if (r.search.levels == 0) {
    s << "no level to search: no known cell can be grasped (every cell is unknown, background, "
         "outside the object mask or on a container wall)";
  } else if (r.search.maps_with_contact == 0) {
    s << "no level fills the hand's gap (" << r.search.levels << " levels searched): the parts are "
      << "too small or too low for this hand (gap " << hand.openingMin_m() * 1000 << "-"
      << hand.openingMax_m() * 1000 << " mm, contact bar " << params.min_contact_area_m2 * 1e6
      << " mm²";
    if (params.min_contact_ratio > 0)
      s << " and " << params.min_contact_ratio * 100 << " % of the gap";
    s << ", fingers gripping at least " << hand.minGripDepth_m() * 1000
      << " mm above the support + " << params.floor_clearance_m * 1000
      << " mm clearance); try a smaller hand, a lower min_grip_depth_mm or contact bar "
         "(min_contact_area_m2), or a finer resolution";
  } else if (r.search.maps_graspable == 0) {
    s << "every place where a part fills the gap collides with the fingers ("
      << r.search.maps_with_contact << " of the (state, level) maps had contact): ";
    if (r.unknown_fraction > 0.01 && unknown == UnknownCells::Obstacle)
      s << (r.unknown_fraction * 100) << " % of the cells are unknown and count as obstacles "
        << "(the default unknown rule, the shadow ceiling, bounds them by the line of sight); ";
    else if (r.unknown_fraction > 0.2)
      s << (r.unknown_fraction * 100) << " % of the cells are unknown (shadows, dropouts); ";
    if (container.container_found) s << "container walls stay obstacles; ";
    s << "clutter around the parts or a hand too wide for the gaps between them";
  } else if (r.candidates == 0) {
    s.precision(3);
    s << "no graspability peak reached min_score = " << params.min_score
      << " (the feasible regions are too small for the smoothing: a smaller σ or min_score)";
  } else {
    s << r.candidates << " candidates, all rejected: " << r.dropped_grip
      << " whose fingers stop on the support before gripping min_grip_depth, " << r.dropped_centre
      << " centred off the object mask, on a container wall, outside the workspace, on unseen "
         "space or with contact on one side of the gap only, "
      << r.rejected_3d
      << " with input points inside the finger volumes or none at the grasp's centre (3D "
         "check: overhangs or points the height map hides, unseen space between the fingers)";
  }
  if (oblique) {
    s << "; the support plane is tilted " << tilt_deg
      << " deg from the approach axis (an oblique view): try the support normal as the approach "
         "(ApproachMode::SupportPlane, --approach auto)";
  }
  const int known = map.knownCells();
  if (known > 0 && known < 100) s << "; only " << known << " cells hold data";
  return s.str();
}

bool SceneBounds::add(double x, double y, double z) {
  if (!usableXYZ(x, y, z)) return false;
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
       << " mm, and the height map would need about " << cells << " cells at " << res * 1000.0
       << " mm per cell (limit " << params.max_cells
       << "): this looks like millimetres; scale by 0.001 (graspability works in metres)";
    return os.str();
  }
  return "";
}

}  // namespace detail
}  // namespace graspability

GRASPABILITY_PRECOMPILED_POINT_TYPES(GRASPABILITY_INSTANTIATE_GraspabilityEstimation)
