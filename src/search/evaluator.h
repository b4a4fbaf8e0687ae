#pragma once
/// @file search/evaluator.h
/// @brief Graspability evaluation (FGE, Domae et al. 2014; eqs. 1–3 of the
///        paper): the search parameters, the state grid and the levels, and
///        evaluateGraspability(): per level masks (level_masks.h),
///        contact/collision responses from a ResponseEngine
///        (response_engine.h), binarisation, Gaussian smoothing and per-state peaks.

#include <graspability/hand/hand_model.h>
#include <graspability/scene/height_map.h>
#include <graspability/progress.h>
#include "search/exact_engine.h"
#include "search/level_masks.h"
#include "search/response_engine.h"
#include <graspability/search/search_params.h>

#include <vector>

namespace graspability {

/// A peak of the graspability map G of one state at one level.
struct Candidate {
  double col = 0,
         row = 0;  ///< height-map cell coordinates of the hand centre (cell centre = integer + 0.5)
  HandState state;          ///< opening width and angle
  int state_index = -1;     ///< index into the state list evaluated (−1 if refined off-grid)
  int level_index = 0;      ///< 0 = top level
  double level_m = 0;       ///< h, height-map heights (metres)
  double score = 0;         ///< G in [0, 1]
  double resolution_m = 0;  ///< cell size of the map it came from, metres (set by
                            ///< evaluateGraspability; used by suppressNonMaxima)
  /// How deep the fingertips go below level_m, metres: the hand's w, or less
  /// where they stop above the support (see fingertipInsertion()). 0 = w.
  double insertion_m = 0;
};

/// Checks every field of `params` (steps and level step finite and > 0,
/// max_levels >= 1, min_contact_area_m2 finite and >= 0, min_contact_ratio in
/// [0, 1], floor clearance finite and >= 0, collision tolerance finite and
/// >= 0, smoothing σ finite, min_score in [0, 1], max_peaks_per_map >= 1,
/// stop_score finite, threads >= 0). evaluateGraspability() calls it.
/// @throws std::invalid_argument naming the field, its value and the valid range.
void validateSearchParams(const SearchParams& params);

/// The deterministic total order of candidates used by every search: score
/// descending, ties by level, row, col, state index, width, angle.
bool candidateBefore(const Candidate& a, const Candidate& b);

/// The contact bar of FGE's contact test, in cells of area (the unit of T):
/// B requires T >= this. max(0.5 cell, params.min_contact_area_m2 / res²,
/// params.min_contact_ratio × gap_area_cells), where gap_area_cells is the
/// state's contact-region area as the engine models it
/// (ResponseEngine::contactArea()). Half a cell is the raster form of the
/// paper's `T > 0`: at least one cell of contact, robust to the round-off of
/// FFT and eigen-template responses. The one bar of evaluateGraspability(),
/// makeLevels() and the refinement (refine.h), so they agree.
double contactBarCells(const SearchParams& params, double gap_area_cells, double resolution_m);

/// The states of a search: widths openingMin..openingMax by `width_step_m`
/// (the last one clamped to openingMax), angles 0, step, ... < symmetry period.
/// @throws std::invalid_argument for non-positive steps.
std::vector<HandState> makeStateGrid(const HandModel& hand, double width_step_m,
                                     double angle_step_rad);

/// The LevelMaskParams of a search (hand's w and grip depth, the params'
/// clearance and unknown rule; without map.support_m no support: fixed insertion).
LevelMaskParams levelMaskParams(const HeightMap& map, const HandModel& hand,
                                const SearchParams& params);

/// The insertion of a hand at (col, row) (cell coordinates), state and level:
/// h minus the stop height of its fingertips, max(h − w, s + clearance) with s
/// the highest support (or shadow ceiling over unknown cells) under any finger
/// (cells inside the finger polygons and their vertices: the fingers are rigid,
/// the highest point under any of them stops them all). Metres.
double fingertipInsertion(const HeightMap& map, const HandModel& hand, const HandState& state,
                          double col, double row, double level_m, const LevelMaskParams& params);

/// Sets Candidate::insertion_m of every candidate (fingertipInsertion()) and
/// drops, in order, those whose fingers would not reach the hand's minimum grip
/// depth. Returns how many were dropped.
std::size_t assignFingertipInsertion(std::vector<Candidate>& candidates, const HeightMap& map,
                                     const HandModel& hand, const LevelMaskParams& params);

/// σ actually used (metres) for `params.smoothing_sigma_m` and `hand`.
double smoothingSigma_m(const SearchParams& params, const HandModel& hand);

/// Levels searched, from the top of the pile down: h_k = h_max − k·Δh while
/// the fingers still reach the minimum grip depth above the support's lowest
/// point (h_k >= min s + clearance + min grip, see LevelMaskParams; without a
/// support surface: while h_k − w stays above the lowest known height), at most
/// max_levels. h_max is
/// the highest height reached by at least contactBarCells() of the smallest
/// state's gap (rounded up) known non-background cells — no level above it can fill a
/// gap, and isolated noise spikes do not lift the search into empty air. The
/// top level is always kept.
/// Empty if the map has no known non-background cell.
/// @throws std::invalid_argument for level_step_m <= 0 or max_levels < 1.
std::vector<double> makeLevels(const HeightMap& map, const HandModel& hand,
                               const SearchParams& params);

/// What one evaluateGraspability() searched (also for diagnostics when it finds nothing).
struct EvaluationStats {
  int levels = 0;  ///< levels makeLevels() gives for the map
  /// Levels whose candidates were kept: all of them, or with stop_score > 0 the
  /// levels down to the first one whose best candidate reached it.
  int levels_searched = 0;
  std::size_t maps_with_contact =
      0;  ///< (state, level) maps where some cell passes the contact bar
  std::size_t maps_graspable =
      0;  ///< ... where some such cell is also collision-free (B not empty)
};

/// Runs FGE on a height map: for each level (top down) and each state, B =
/// [T >= contact bar] ∧ [C <= collision tolerance], G = B ⊗ g, and the local
/// maxima of G. G is summed over B's 1s in double and rounded to float (a
/// candidate's score is graspabilityAt() at its cell centre, rounded to
/// float, for the same B); a map whose 1s cannot reach min_score
/// (n · g(0)² < min_score) is not smoothed. Returns all candidates, sorted by score (descending;
/// ties broken by level, row, col, state index so that the result does not depend on the thread
/// count). Contact bar: T >= contactBarCells(params, engine.contactArea(state), map resolution).
/// Local maxima over 3×3 (a plateau gives its first cell in raster order), at cell centres. Levels
/// go through engine.setLevels() in batches of at most engine.levelBatchSizeFor() the whole map's
/// padded cells, as equal as their count allows (2 with stop_score > 0; the engine holds one batch
/// at a time); with stop_score > 0 the levels after the first one whose best candidate reaches it
/// are dropped (independent of batching). An empty map or one without known cells gives no
/// candidates. States go to the engine in blocks of min(engine.batchSize(), ⌈states/8⌉) consecutive
/// states, or of one angle's states (in order of angle) for an engine that groupsStatesByAngle()
/// (fixed by the states, so the result does not depend on the thread count either). `progress`, if
/// set, is called with stage "search" and (done, total) in (state, level) pairs evaluated.
/// @throws std::invalid_argument for bad parameters (message names the field).
/// `stats`, if not null, receives what was searched (EvaluationStats).
/// The engine's thread count is set to params.threads (ResponseEngine::setThreads()).
std::vector<Candidate> evaluateGraspability(const HeightMap& map, const HandModel& hand,
                                            const std::vector<HandState>& states,
                                            ResponseEngine& engine, const SearchParams& params,
                                            const ProgressCallback& progress = {},
                                            EvaluationStats* stats = nullptr);

}  // namespace graspability
