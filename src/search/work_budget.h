#pragma once
/// @file search/work_budget.h
/// @brief Estimate of a search's work and memory before it starts, and the
///        budget that refuses runaway searches (a fine resolution, tiny steps,
///        a huge hand, a huge map) in milliseconds instead of running for hours.
///        No PCL.

#include "search/evaluator.h"
#include <graspability/search/work_estimate.h>
#include <graspability/hand/hand_model.h>
#include <graspability/scene/height_map.h>

#include <cstddef>
#include <string>

namespace graspability {

/// Estimates the work and memory of evaluateGraspability() on `map` with the
/// exact engine's memory layout (the eigen engines need at most a small
/// multiple of it): the levels come from makeLevels(), the states from
/// makeStateGrid(), the template radius from hand.maxRadius_m(). Costs
/// O(map cells), no allocation beyond the level list. Runs before the
/// response engine is set up, so a hand too large for the map is refused
/// before its templates are rendered.
/// @throws std::invalid_argument for bad search parameters or an empty map.
WorkEstimate estimateSearchWork(const HeightMap& map, const HandModel& hand,
                                const SearchParams& params);

/// The estimate, checked against the budget: throws if the work exceeds
/// `max_work` (cell-evaluations) or if even one worker would exceed
/// `max_memory_bytes`; otherwise lowers `threads` so that shared +
/// threads × per-thread memory stays within `max_memory_bytes` (peak memory
/// does not grow with a large --threads). `knob` names the way to raise the
/// budget in the message ("--max-work" for the CLI, "setMaxWork()" for the
/// PCL class).
/// @throws std::runtime_error "the search would need ~W cell-evaluations
///         (S states × L levels × C cells, ~T min on 2 cores) and M GB, over the
///         budget of ...; use a coarser resolution/steps ... or raise <knob>".
WorkEstimate checkWorkBudget(const HeightMap& map, const HandModel& hand,
                             const SearchParams& params, double max_work, double max_memory_bytes,
                             const std::string& knob);

/// A copy of `params` whose thread count is the one checkWorkBudget() allows:
/// the one-line call of GraspabilityEstimation::compute(). `estimate`
/// receives the estimate when not null.
SearchParams budgetedSearchParams(const HeightMap& map, const HandModel& hand,
                                  const SearchParams& params, double max_work,
                                  double max_memory_bytes, const std::string& knob,
                                  WorkEstimate* estimate = nullptr);

}  // namespace graspability
