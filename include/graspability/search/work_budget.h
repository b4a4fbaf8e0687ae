#pragma once
/// @file search/work_budget.h
/// @brief Estimate of a search's work and memory before it starts, and the
///        budget that refuses runaway searches (a fine resolution, tiny steps,
///        a huge hand, a huge map) in milliseconds instead of running for hours.
///        No PCL.

#include <graspability/search/evaluator.h>
#include <graspability/hand/hand_model.h>
#include <graspability/height_map/height_map.h>

#include <cstddef>
#include <string>

namespace graspability {

/// Default work budget, cell-evaluations (states × levels × padded cells):
/// 2e10, about 6 min of the exact engine on 2 cores on large maps (measured
/// 2.6e7 cell-evaluations per core-second on clouds/bin_01.pcd at 0.4 mm,
/// 1.1e8 at 2 mm). The default detection of clouds/bin_01.pcd (2 mm cells)
/// needs 6.7e8; at 0.2 mm it would need 6.3e10 (refused).
constexpr double kDefaultMaxWork = 2e10;
/// Default memory budget of the search, bytes (2 GiB): threads beyond it are
/// not started, so peak memory does not grow with --threads.
constexpr double kDefaultMaxMemory_bytes = 2.0 * 1024 * 1024 * 1024;

/// What a search on a map will cost, from the map size, the state grid, the
/// levels and the threads (estimateSearchWork()).
struct WorkEstimate {
  std::size_t states = 0;        ///< hand states (widths × angles)
  std::size_t levels = 0;        ///< levels searched at most
  std::size_t cells = 0;         ///< map cells (rows × cols)
  std::size_t padded_cells = 0;  ///< cells of the masks padded by the template radius
  int radius_px = 0;             ///< template radius R, cells
  double work = 0;               ///< states × levels × padded cells (cell-evaluations)
  double shared_bytes = 0;       ///< memory shared by the workers (masks, level spectra), bytes
  double per_thread_bytes = 0;   ///< memory of one worker (template spectra, responses), bytes
  int threads_requested = 1;     ///< workers asked for (0 resolved to the hardware threads)
  int threads = 1;               ///< workers the memory budget allows (<= threads_requested)
  /// shared + threads × per-thread, bytes.
  double memoryBytes() const { return shared_bytes + threads * per_thread_bytes; }
};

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
