#pragma once
/// @file estimation_checks.h
/// @brief Internal (not installed): the checks and the no-grasp diagnosis of
///        EstimationCore (src/graspability_estimation.cpp defines them).

#include <graspability/hand/hand_model.h>
#include <graspability/scene/container.h>
#include <graspability/scene/height_map.h>
#include <graspability/ranking/grasp.h>
#include <graspability/scene/scene_params.h>
#include "search/evaluator.h"

#include <Eigen/Core>

#include <cstddef>
#include <limits>
#include <string>

namespace graspability::detail {

/// Throws std::invalid_argument "[graspability::GraspabilityEstimation::<setter>] <what>".
[[noreturn]] void throwSetterError(const char* setter, const std::string& what);
/// Validates every field of SearchParams (validateSearchParams() of the
/// evaluator, plus the ranges of limits.h) / RankingParams; names the field on error.
void checkSearchParams(const SearchParams& params, const char* setter);
void checkRankingParams(const RankingParams& params, const char* setter);

/// Axis-aligned bounding box (camera frame, metres) of the points the height
/// map will use: finite and within the projection's garbage limit (1e6 m).
struct SceneBounds {
  Eigen::Vector3d min_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d max_m = -min_m;
  std::size_t points = 0;  ///< usable points counted
  /// Counts the point if it is usable; returns whether it was.
  bool add(double x, double y, double z);
};
/// Refuses clouds whose scale does not fit metres: "" if plausible, else the
/// reason (the cloud is most likely in millimetres: scale by 0.001). See the
/// definition for the two rules.
std::string checkSceneScale(const SceneBounds& bounds, const HandModel& hand,
                            const HeightMapParams& params);

/// Counts of one compute() for the diagnosis when no grasp is found.
struct NoGraspReport {
  EvaluationStats search;
  std::size_t candidates = 0;      ///< peaks of the search (after refinement)
  std::size_t dropped_grip = 0;    ///< fingers would not reach the minimum grip depth
  std::size_t dropped_centre = 0;  ///< centre off the targets or on unseen space
  int rejected_3d = 0;             ///< removed by the 3D check
  double unknown_fraction = 0;     ///< unknown cells / all cells of the map
  bool fixed_approach = true;      ///< approach given (not the support normal)
};
/// One paragraph: which stage removed the candidates and the likely fix.
std::string diagnoseNoGrasp(const NoGraspReport& report, const HeightMap& map,
                            const ContainerInfo& container, const HandModel& hand,
                            const SearchParams& params, UnknownCells unknown);

}  // namespace graspability::detail
