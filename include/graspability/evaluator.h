#pragma once
/// @file evaluator.h
/// @brief Graspability evaluation (FGE, Domae et al. 2014; eqs. 1–3 of the
///        paper): per level masks, contact/collision responses from a
///        ResponseEngine (exact or eigen), binarisation, Gaussian smoothing
///        and per-state peaks.

#include <graspability/hand_model.h>
#include <graspability/height_map.h>
#include <graspability/progress.h>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace graspability {

/// Parameters of the search. Lengths in metres, angles in radians.
struct SearchParams {
  double width_step_m = 0.005;          ///< step of the opening widths, from openingMin to openingMax inclusive
  double angle_step_rad = 0.0872664626; ///< step of the angles over [0, symmetry period) (default 5°)
  double level_step_m = 0.005;          ///< Δh between levels, from the top of the pile down
  int max_levels = 100;                 ///< at most this many levels are searched (from the top of the pile to the support)
  /// Contact test (see contactBarCells()): the material above the level inside
  /// the gap between the fingers, T (its top-view area), must be at least this
  /// many square metres, and never less than half a cell. 0 is the paper's
  /// plain `T > 0` (any contact). The default, 50 mm² (a 2.5 mm wire seen over
  /// 20 mm of the finger breadth), was measured (issue 14): wires, rods and
  /// rims pass; the stray cells a noisy background capture leaves on bin
  /// walls (with a part beside the wall: a grasp across the wall) do not, as
  /// they do at 20 mm². Corners are not rejected by the bar: the Gaussian of G
  /// puts a box's best grasp at the centre of its feasible region.
  double min_contact_area_m2 = 50e-6;
  /// Optional second bar: T >= min_contact_ratio × (area of the state's own gap),
  /// i.e. the object fills at least this fraction of the gap. 0 = off (default);
  /// 0.5 was the former rule (bulky parts only: it rejects wires and rims).
  double min_contact_ratio = 0.0;
  /// Collision test: C <= collision_tolerance_cells (in cells of area; 0.5 = half a cell touched).
  double collision_tolerance_cells = 0.5;
  /// σ of the Gaussian g of eq. 3, metres. <= 0: automatic = half the finger breadth
  /// plus a quarter of the largest opening (see README). A wide σ makes the best
  /// grasp land at the centre of its feasible region rather than anywhere on a
  /// plateau of B; the kernel is truncated at 3σ and outside the map counts as 0.
  double smoothing_sigma_m = 0.0;
  /// Unknown cells (and outside the map) collide. Where the map carries a
  /// shadow ceiling (HeightMap::unknown_ceiling_m), unknown cells use it
  /// instead and this applies only outside the map.
  bool unknown_is_obstacle = true;
  /// The fingertips stop this far above the support surface (HeightMap::support_m,
  /// or the lowest known height), metres: near the floor they go less than w
  /// deep, down to HandModel::minGripDepth_m(). >= 0.
  double floor_clearance_m = 0.003;
  double min_score = 0.05;              ///< candidates need G >= min_score
  int max_peaks_per_map = 8;            ///< strongest local maxima kept per (state, level)
  /// Stop at the first level (from the top) that yields a candidate with G >= this; <= 0: search all levels.
  double stop_score = 0.0;
  int threads = 0;                      ///< worker threads; 0 = all hardware threads
};

/// A peak of the graspability map G of one state at one level.
struct Candidate {
  double col = 0, row = 0;  ///< height-map cell coordinates of the hand centre (cell centre = integer + 0.5)
  HandState state;          ///< opening width and angle
  int state_index = -1;     ///< index into the state list evaluated (−1 if refined off-grid)
  int level_index = 0;      ///< 0 = top level
  double level_m = 0;       ///< h, height-map heights (metres)
  double score = 0;         ///< G in [0, 1]
  double resolution_m = 0;  ///< cell size of the map it came from, metres (set by evaluateGraspability; used by suppressNonMaxima)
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

/// Masks of one level, padded by the template radius R on every side
/// (CV_32F, (rows + 2R) × (cols + 2R)). Outside the map contact is 0 and
/// collision follows unknown_is_obstacle.
struct LevelMasks {
  double level_m = 0;
  cv::Mat contact;    ///< O_t = [O >= h], background and unknown excluded
  cv::Mat collision;  ///< O_c = [O >= h − w] (background cells too), unknown (and outside) per unknown_is_obstacle
};

/// How the masks of a level treat depth: the fingers go w below the level h,
/// but stop `floor_clearance_m` above the support surface; a level is usable
/// above a cell only if the fingers still reach min_grip_depth_m below h
/// there. With min_grip_depth_m = insertion_depth_m these are the paper's
/// masks for a fixed insertion (eq. 1). Metres.
struct LevelMaskParams {
  double insertion_depth_m = 0;  ///< w
  double min_grip_depth_m = 0;   ///< in (0, w]
  double floor_clearance_m = 0;  ///< >= 0
  /// Support height used where map.support_m is empty (the lowest known height).
  double constant_support_m = 0;
  bool unknown_is_obstacle = true;  ///< see SearchParams::unknown_is_obstacle
};

/// The LevelMaskParams of a search (hand's w and grip depth, the params'
/// clearance and unknown rule, the map's lowest known height).
LevelMaskParams levelMaskParams(const HeightMap& map, const HandModel& hand,
                                const SearchParams& params);

/// Masks of eq. 1 with variable insertion: per cell x with support s(x), the
/// fingertips stop at max(h − w, s(x) + clearance); O_c(x) = [O(x) >= stop],
/// O_t(x) = [O(x) >= h] ∧ [h − stop >= min grip]. Unknown cells never give
/// contact; they collide when their shadow ceiling (if the map has one) reaches
/// the stop, else per unknown_is_obstacle. Padded as makeLevelMasks() below.
/// @throws std::invalid_argument as makeLevelMasks() below.
LevelMasks makeLevelMasks(const HeightMap& map, double level_m, int pad_px,
                          const LevelMaskParams& params);

/// The insertion of a hand at (col, row) (cell coordinates), state and level:
/// h minus the stop height of its fingertips, max(h − w, s + clearance) over the
/// finger polygons' vertices (the fingers are rigid: the highest support under
/// any of them stops them all). Metres.
double fingertipInsertion(const HeightMap& map, const HandModel& hand, const HandState& state,
                          double col, double row, double level_m, const LevelMaskParams& params);

/// Sets Candidate::insertion_m of every candidate (fingertipInsertion()) and
/// drops, in order, those whose fingers would not reach the hand's minimum grip
/// depth. Returns how many were dropped.
std::size_t assignFingertipInsertion(std::vector<Candidate>& candidates, const HeightMap& map,
                                     const HandModel& hand, const LevelMaskParams& params);

/// Builds the masks of eq. 1 for level `level_m` (heights compared in the
/// map's float precision). Background cells follow the height rule for
/// collision and never give contact.
/// @throws std::invalid_argument for a non-finite level, a negative depth or
///         pad, or a map whose height/background matrices are malformed.
LevelMasks makeLevelMasks(const HeightMap& map, double level_m, double insertion_depth_m,
                          int pad_px, bool unknown_is_obstacle);

/// @brief Computes the contact and collision responses T = H_t ⋆ O_t and
/// C = H_c ⋆ O_c of many states on a batch of levels.
///
/// "⋆" is correlation: T(p) = Σ_t H_t(t) O_t(p + t), so the template is laid
/// on the map as the hand stands, for any (also non point-symmetric) hand.
/// Implementations: ExactEngine (FFT of every template; Domae et al.) and the
/// eigen-template engines of eigen_engine.h.
class ResponseEngine {
 public:
  virtual ~ResponseEngine() = default;
  virtual std::string name() const = 0;
  /// Template radius R in cells; masks must be padded by it.
  virtual int padPx() const = 0;
  /// Sets the masks of a batch of levels (all of the same size). Not thread-safe.
  virtual void setLevels(const std::vector<LevelMasks>& levels) = 0;
  /// Calls `sink(level_index_in_batch, T, C)` for every level of the batch,
  /// with T and C of the map's size (rows × cols, CV_32F, in cells of area).
  /// Thread-safe: may be called concurrently for different states.
  virtual void responses(const HandState& state,
                         const std::function<void(int, const cv::Mat&, const cv::Mat&)>& sink) const = 0;
  /// Number of states responsesBatch() is fastest with for the current level
  /// batch (1: no gain from batching).
  virtual int batchSize() const { return 1; }
  /// responses() for `count` states at once: calls `sink(state_in_batch,
  /// level_in_batch, T, C)` for every state and level, in any order. Engines
  /// whose responses are a matrix product (eigen templates, T' = Q·δ) evaluate
  /// the whole batch as one matrix-matrix product, which reads Q once for all
  /// states instead of once per state. The default calls responses() per state.
  /// Thread-safe like responses(); T and C are valid during the sink call only.
  virtual void responsesBatch(
      const HandState* states, int count,
      const std::function<void(int, int, const cv::Mat&, const cv::Mat&)>& sink) const;
  /// Contact-region area of `state` in cells, as the engine models it.
  virtual double contactArea(const HandState& state) const = 0;
  /// Cell size the engine's templates were made for, metres; 0 if unknown.
  /// evaluateGraspability() rejects a map of another resolution when this is > 0.
  virtual double resolution_m() const { return 0.0; }
  /// T and C of `state` for level `level_in_batch` of the current batch, on
  /// `window` (map cells; clipped to the map by the caller) only: `t` and `c`
  /// receive window.height × window.width CV_32F responses equal to the
  /// window of responses()' maps. Used by the coarse-to-fine refinement
  /// (refine.h), which evaluates single states on small windows. The default
  /// runs responses() and crops; engines override it with something cheaper.
  /// Thread-safe like responses().
  /// @throws std::invalid_argument for a level index outside the batch or a
  ///         window outside the map.
  virtual void windowResponses(const HandState& state, int level_in_batch, const cv::Rect& window,
                               cv::Mat& t, cv::Mat& c) const;
};

/// Exact FGE engine: every template rendered and transformed by FFT
/// (real-to-complex, FFTW), multiplied with the shared transform of each mask.
std::unique_ptr<ResponseEngine> makeExactEngine(const HandModel& hand, double resolution_m);

/// σ actually used (metres) for `params.smoothing_sigma_m` and `hand`.
double smoothingSigma_m(const SearchParams& params, const HandModel& hand);

/// Levels searched, from the top of the pile down: h_k = h_max − k·Δh while
/// the fingers still reach the minimum grip depth above the support's lowest
/// point (h_k >= min s + clearance + min grip, see LevelMaskParams), at most
/// max_levels. h_max is
/// the highest height reached by at least contactBarCells() of the smallest
/// state's gap (rounded up) known non-background cells — no level above it can fill a
/// gap, and isolated noise spikes do not lift the search into empty air. The
/// top level is always kept.
/// Empty if the map has no known non-background cell.
/// @throws std::invalid_argument for level_step_m <= 0 or max_levels < 1.
std::vector<double> makeLevels(const HeightMap& map, const HandModel& hand,
                               const SearchParams& params);

/// Runs FGE on a height map: for each level (top down) and each state, B =
/// [T >= contact bar] ∧ [C <= collision tolerance], G = B ⊗ g, and the local
/// maxima of G. Returns all candidates, sorted by score (descending; ties
/// broken by level, row, col, state index so that the result does not
/// depend on the thread count). Contact bar: T >= contactBarCells(params,
/// engine.contactArea(state), map resolution). Local maxima over 3×3 (a plateau gives
/// its first cell in raster order), at cell centres. Levels go through
/// engine.setLevels() in small batches; with stop_score > 0 the levels after the
/// first one whose best candidate reaches it are dropped (independent of batching).
/// An empty map or one without known cells gives no candidates.
/// States go to the engine in blocks of min(engine.batchSize(), ⌈states/8⌉)
/// consecutive states (fixed by the state count, so the result does not depend
/// on the thread count either).
/// `progress`, if set, is called with stage "search" and (done, total) in
/// (state, level) pairs evaluated.
/// @throws std::invalid_argument for bad parameters (message names the field).
std::vector<Candidate> evaluateGraspability(const HeightMap& map, const HandModel& hand,
                                            const std::vector<HandState>& states,
                                            ResponseEngine& engine, const SearchParams& params,
                                            const ProgressCallback& progress = {});

}  // namespace graspability
