#pragma once
/// @file ranking/rank.h
/// @brief Private: the final ranking of the pipeline (pipeline.cpp).

#include <graspability/hand/hand_model.h>
#include <graspability/scene/height_map.h>
#include "ranking/candidates.h"
#include <graspability/ranking/grasp.h>
#include "ranking/grasp_verifier.h"
#include "search/evaluator.h"

#include <vector>

namespace graspability::detail {

/// Ranks candidates: NMS among the candidates the 3D check keeps, top-K,
/// back-projection. `verifier` may be null (no 3D check). `rejected`
/// receives the number of candidates the 3D check removed.
std::vector<Grasp> rankAndVerify(const std::vector<Candidate>& sorted_candidates,
                                 const HeightMap& map, const HandModel& hand,
                                 const RankingParams& ranking, const GraspVerifier* verifier,
                                 int& rejected);

}  // namespace graspability::detail
