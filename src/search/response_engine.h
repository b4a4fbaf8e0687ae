#pragma once
/// @file search/response_engine.h
/// @brief The interface of the response engines: T = H_t ⋆ O_t and
///        C = H_c ⋆ O_c of hand states on a batch of level masks.

#include <graspability/hand/hand_model.h>
#include "search/level_masks.h"

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include <functional>
#include <string>
#include <vector>

namespace graspability {

/// @brief Computes the contact and collision responses T = H_t ⋆ O_t and
/// C = H_c ⋆ O_c of many states on a batch of levels.
///
/// "⋆" is correlation: T(p) = Σ_t H_t(t) O_t(p + t), so the template is laid
/// on the map as the hand stands, for any (also non point-symmetric) hand.
/// Implementations: ExactEngine (FFT of every template; Domae et al.) and the
/// eigen-template engines of eigen/eigen_engine.h. Which one
/// to build is chosen by Method (search/method.h).
class ResponseEngine {
 public:
  virtual ~ResponseEngine() = default;
  virtual std::string name() const = 0;
  /// Template radius R in cells; masks must be padded by it.
  virtual int padPx() const = 0;
  /// Sets the masks of a batch of levels (all of the same size); an empty
  /// batch releases the last one. Not thread-safe.
  virtual void setLevels(const std::vector<LevelMasks>& levels) = 0;
  /// Calls `sink(level_index_in_batch, T, C)` for every level of the batch,
  /// with T and C of the map's size (rows × cols, CV_32F, in cells of area).
  /// Thread-safe: may be called concurrently for different states.
  virtual void responses(
      const HandState& state,
      const std::function<void(int, const cv::Mat&, const cv::Mat&)>& sink) const = 0;
  /// Number of states responsesBatch() is fastest with for the current level
  /// batch (1: no gain from batching).
  virtual int batchSize() const { return 1; }
  /// The most levels the engine takes in one setLevels(). Work that a
  /// batch's levels share (a template's transform, the box-sum engine's
  /// turned grid per angle) is done once per batch, and the engine's memory
  /// grows with it: 6 by default (masks and their spectra, or the eigen
  /// engines' maps, per level); the box-sum engine keeps the masks only and
  /// takes up to 32. evaluateGraspability() and refineCandidates() ask
  /// levelBatchSizeFor() instead.
  virtual int levelBatchSize() const { return 6; }
  /// The levels evaluateGraspability() and refineCandidates() set at once
  /// when each level's masks have `padded_cells` cells (the whole map plus
  /// padPx() on every side): levelBatchSize() by default. The box-sum engine
  /// takes 32 while those masks (10 bytes per level and cell; its packed
  /// bits, 8 bytes per cell, come on top) fit in 64 MB, and no fewer than 12.
  /// (A virtual added in 0.1's development: this 0.x library promises no ABI
  /// between versions.)
  virtual int levelBatchSizeFor(double padded_cells) const {
    (void)padded_cells;
    return levelBatchSize();
  }
  /// responses() for `count` states at once: calls `sink(state_in_batch,
  /// level_in_batch, T, C)` for every state and level, in any order. Engines
  /// whose responses are a matrix product (eigen templates, T' = Q·δ) evaluate
  /// the whole batch as one matrix-matrix product, which reads Q once for all
  /// states instead of once per state. The default calls responses() per state.
  /// Thread-safe like responses(); T and C are valid during the sink call only.
  virtual void responsesBatch(
      const HandState* states, int count,
      const std::function<void(int, int, const cv::Mat&, const cv::Mat&)>& sink) const;
  /// B of eq. 2 of one (state, level), as graspableBatch() reports it.
  struct GraspableMap {
    /// B on `box` only (box.height × box.width, CV_32F, 1 = graspable, 0
    /// not); B is 0 everywhere outside `box`. Valid during the sink call only.
    cv::Mat b;
    /// Map cells of the bounding box of B's 1s; empty when no cell is graspable.
    cv::Rect box;
    /// The size of the whole map (that of responses()' T and C).
    cv::Size size;
    /// Whether some cell's T reaches its contact bar (graspable or not).
    bool any_contact = false;
  };
  /// The graspable maps B of `count` states on every level of the batch
  /// (paper eq. 2: T >= contact_bars[i] and C <= collision_tolerance, as
  /// detail::graspableCell()): calls `sink(state_in_batch, level_in_batch,
  /// map)` for every state and level, in any order. The default binarises
  /// responsesBatch()'s T and C; an engine that can tell where B is 0 without
  /// turning T and C into full maps (the box-sum engine), or without C where no
  /// T reaches the bar (the FFT engine), overrides it. It must give the same B
  /// and any_contact as the default. Thread-safe like responses().
  virtual void graspableBatch(const HandState* states, int count, const float* contact_bars,
                              float collision_tolerance,
                              const std::function<void(int, int, const GraspableMap&)>& sink) const;
  /// Whether responsesBatch() shares work between the states of one angle
  /// (the box-sum engine turns the masks once per angle): the evaluator then
  /// fills its blocks in order of angle. Results do not depend on it.
  virtual bool groupsStatesByAngle() const { return false; }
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
  /// B of `state` on `window` for level `level_in_batch` (T >= `contact_bar`
  /// and C <= `collision_tolerance`, as detail::graspableCell()): `b`
  /// receives window.height × window.width CV_32F, 1 = graspable, 0 not,
  /// equal to binarising windowResponses()' T and C. The default does just
  /// that; the exact engines compute C only in each row's span of cells whose
  /// T reaches the bar (elsewhere B is 0 whatever C is). The refinement calls
  /// it for every window. Thread-safe and throws like windowResponses().
  virtual void windowGraspable(const HandState& state, int level_in_batch, const cv::Rect& window,
                               float contact_bar, float collision_tolerance, cv::Mat& b) const;

  /// Threads the engine's own parallel work (the transforms of setLevels())
  /// may use; 0 = all hardware threads (default). evaluateGraspability() and
  /// refineCandidates() set it to their thread count before setLevels().
  void setThreads(int threads) { threads_ = threads; }
  /// The count set by setThreads().
  int threads() const { return threads_; }

 private:
  int threads_ = 0;
};

}  // namespace graspability
