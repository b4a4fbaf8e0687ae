#pragma once
/// @file pipeline.h
/// @brief The detection pipeline on a projected height map: states →
///        evaluateGraspability() → (refineCandidates()) → ranking with the
///        optional 3D check. GraspabilityEstimation::compute(), `graspability
///        detect` and `graspability bench` all run it.

#include <graspability/hand/hand_model.h>
#include <graspability/scene/height_map.h>
#include <graspability/method.h>
#include <graspability/progress.h>
#include <graspability/ranking/grasp.h>
#include "search/evaluator.h"
#include "search/refine.h"
#include "search/response_engine.h"

#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

namespace graspability {

class GraspVerifier;

/// Everything one run of the pipeline needs besides the map and the hand.
struct PipelineParams {
  SearchParams search;    ///< the grid search (steps, levels, thresholds, threads)
  RankingParams ranking;  ///< top-K and non-maximum suppression
  /// The engine, when runPipeline() gets an EngineCache (ignored with an engine).
  Method method = Method::Exact;
  EigenEngineOptions eigen;  ///< options of the eigen engines (with an EngineCache)
  /// Coarse-to-fine (the default): refine the grid's best candidates to
  /// refine_params' final steps (1 mm / 1°). false: the grid's own candidates.
  bool refine = true;
  /// The refinement; its initial steps and thread count are derived from
  /// `search` (see refineParamsFor()), its final steps are capped by them.
  RefineParams refine_params;
  /// The 3D check against the input points; null: none.
  const GraspVerifier* verifier = nullptr;
  ProgressCallback progress;  ///< stages "bank" (engine set-up) and "search"; may be empty
};

/// Seconds spent in each stage of one run.
struct PipelineTimes {
  double engine_setup_s = 0;  ///< building or loading the engine (EngineCache miss only)
  double evaluate_s = 0;      ///< evaluateGraspability()
  double refine_s = 0;        ///< refineCandidates() (0 without refinement)
  double rank_verify_s = 0;   ///< NMS, top-K, back-projection and the 3D check
};

/// What one run found. New diagnostics go here as fields with defaults.
struct PipelineResult {
  std::vector<Grasp>
      grasps;  ///< ranked best first (rank 1, 2, ...), 3D-checked if a verifier was given
  std::size_t candidates = 0;  ///< candidates handed to the ranking (after refinement)
  int rejected = 0;            ///< candidates the 3D check removed
  int levels_searched = 0;     ///< levels evaluated (EvaluationStats::levels_searched)
  EvaluationStats stats;       ///< what the grid search saw (for diagnostics)
  /// Candidates dropped before ranking: fingers stopped on the support before
  /// the minimum grip depth (assignFingertipInsertion()) ...
  std::size_t dropped_grip = 0;
  /// ... and centres off the object mask or on a container's walls.
  std::size_t dropped_centre = 0;
  bool refined = false;  ///< the refinement ran (refine was set and there were candidates)
  PipelineTimes times;   ///< per-stage seconds
};

/// The refinement parameters a run uses: `refine` with its first steps half
/// the grid's steps (search.width_step_m / 2, search.angle_step_rad / 2), its
/// final steps at most those, search.threads threads, and max_candidates 0
/// (auto) resolved to max(6, 2 × ranking.top_k) so that the refinement keeps
/// enough candidates for the top-K after suppression and the 3D check.
RefineParams refineParamsFor(const SearchParams& search, const RefineParams& refine,
                             const RankingParams& ranking);

/// @brief Keeps the engine of the last run: a run with the same method, hand,
/// resolution and eigen options reuses it (an eigen engine's bank is built
/// once); anything else builds a new one with makeEngine().
class EngineCache {
 public:
  /// The cached engine, or a new one for these arguments. `progress` goes to
  /// makeEngine() (bank build) on a miss. `built`, if not null, says which.
  /// @throws what makeEngine() throws (the cache is then empty).
  ResponseEngine& get(Method method, const HandModel& hand, double resolution_m,
                      const EigenEngineOptions& eigen, const ProgressCallback& progress = {},
                      bool* built = nullptr);
  /// Drops the cached engine (e.g. after the bank file on disk changed).
  void clear();
  /// Whether no engine is cached.
  bool empty() const { return !engine_; }

 private:
  std::unique_ptr<ResponseEngine> engine_;
  Method method_ = Method::Exact;
  std::optional<HandModel> hand_;
  double resolution_m_ = 0;
  EigenEngineOptions eigen_;
};

/// Runs the pipeline with `engine` (made for the map's resolution): the state
/// grid of params.search, evaluateGraspability(), refineCandidates() with
/// refineParamsFor() when params.refine and there are candidates, then NMS
/// among candidates the 3D check keeps, top-K and back-projection.
/// times.engine_setup_s is 0.
/// @throws std::invalid_argument for bad parameters (the message names the
///         library field), what the stages throw otherwise.
PipelineResult runPipeline(const HeightMap& map, const HandModel& hand,
                           const PipelineParams& params, ResponseEngine& engine);

/// The same with the engine of `engines` for (params.method, hand, the map's
/// resolution, params.eigen); times.engine_setup_s is the time get() took.
PipelineResult runPipeline(const HeightMap& map, const HandModel& hand,
                           const PipelineParams& params, EngineCache& engines);

}  // namespace graspability
