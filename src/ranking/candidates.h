#pragma once
/// @file ranking/candidates.h
/// @brief From the search's candidates to grasps: back-projection into 3D and
///        non-maximum suppression (used by the pipeline's ranking stage).

#include <graspability/hand/hand_model.h>
#include <graspability/scene/height_map.h>
#include <graspability/ranking/grasp.h>
#include "search/evaluator.h"

#include <vector>

namespace graspability {

/// Turns a candidate into a camera-frame grasp: position = frame.cellToPoint(col,
/// row, level − w); closing = frame.planeDirection(θ + φ0) with φ0 finger 0's
/// direction (0 for the built-in hands); approach = frame.approach; breadth =
/// approach × closing. rank is left 0.
Grasp backProject(const Candidate& candidate, const HeightMap& map, const HandModel& hand);

/// Non-maximum suppression over all states and levels on candidates sorted by
/// score; returns at most `max_count` survivors in order (`max_count` < 0: all).
/// Distances are in the map plane, cells × Candidate::resolution_m.
/// @throws std::invalid_argument for a non-finite nms_distance_m or a candidate
///         without a positive resolution_m.
std::vector<Candidate> suppressNonMaxima(const std::vector<Candidate>& sorted_candidates,
                                         const HandModel& hand, const RankingParams& params,
                                         int max_count);

}  // namespace graspability
