#pragma once
/// @file search/scoring.h
/// @brief Private: the pieces of G (eq. 3) that the grid search
///        (evaluator.cpp) and the refinement (refine.cpp) must compute the
///        same way: the level masks set on the engine, the contact bar, the
///        graspable test B and the truncated Gaussian g.

#include <graspability/hand/hand_model.h>
#include "search/evaluator.h"
#include "search/level_masks.h"
#include "search/response_engine.h"

#include "detail/thread_pool.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace graspability::detail {

/// The box-sum engine's memory per level and padded mask cell: the masks
/// (float) and their 0/1 bytes, 2 · (4 + 1) bytes; per batch it keeps their
/// bits too, 8 bytes per padded cell (exact_engine.cpp, BoxEngine::packed_).
constexpr double kBoxBytesPerLevelCell = 10.0;
constexpr double kBoxPackedBytesPerCell = 8.0;

/// Levels the box-sum engine takes in one batch for masks of `padded_cells`
/// cells: as many as the 32 bits of a side of its packed masks hold while the
/// batch's masks take at most 64 MB, and never fewer than 12 (the batch it
/// took before, whatever the memory). On the PhoXi bins at 2 mm (about 0.15 M
/// padded cells) 32; at 1 mm and finer, 12. The memory model
/// (work_budget.cpp) counts the same.
inline int boxLevelBatch(double padded_cells) {
  constexpr int kMost = 32, kLeast = 12;
  constexpr double kBatchBytes = 64.0 * 1024 * 1024;
  const double fit = kBatchBytes / (kBoxBytesPerLevelCell * std::max(1.0, padded_cells));
  return fit >= kMost ? kMost : std::max(kLeast, static_cast<int>(fit));
}

/// The levels of each batch when `levels` are set in batches of at most
/// `max_batch`: as many batches as that takes, of sizes as equal as can be
/// (41 levels by at most 32: 21 and 20, not 32 and 9), so that the batch held
/// is no larger than it needs to be. The evaluator's batches are this size
/// (the last one the rest).
inline int levelsPerBatch(int levels, int max_batch) {
  const long long batch = std::max(1, max_batch);
  if (levels <= batch) return std::max(1, levels);
  const long long batches = (levels + batch - 1) / batch;  // in 64 bits: no overflow near INT_MAX
  return static_cast<int>((levels + batches - 1) / batches);
}

/// Sets the masks of `map` at the levels `heights_m` (padded by the engine's
/// padPx()) on `engine` as one batch, made in parallel on `threads`, with
/// the engine's thread count set to it. The engine's last batch is released
/// first, so that one batch is held at a time.
inline void setLevelBatch(ResponseEngine& engine, const HeightMap& map,
                          const std::vector<double>& heights_m, const LevelMaskParams& mask_params,
                          int threads) {
  engine.setLevels({});
  std::vector<LevelMasks> masks(heights_m.size());
  parallelFor(static_cast<int>(heights_m.size()), threads, [&](int k) {
    const std::size_t i = static_cast<std::size_t>(k);
    masks[i] = makeLevelMasks(map, heights_m[i], engine.padPx(), mask_params);
  });
  engine.setThreads(threads);
  engine.setLevels(masks);
}

/// The contact bar of `state` in cells of area (contactBarCells(): the
/// minimum contact area, and optionally a fraction of the engine's gap area),
/// in the float precision of the responses.
inline float contactBar(const SearchParams& params, const ResponseEngine& engine,
                        const HandState& state, double resolution_m) {
  return static_cast<float>(contactBarCells(params, engine.contactArea(state), resolution_m));
}

/// B of one cell: T >= the contact bar and C <= the collision tolerance.
inline bool graspableCell(float t, float c, float contact_bar, float collision_tolerance) {
  return t >= contact_bar && c <= collision_tolerance;
}

/// B of a whole (state, level) map from its T and C, as graspableBatch()
/// reports it: `binary` receives B, `map` its box, size and any_contact (a
/// cell whose T reaches the bar, graspable or not).
inline void binariseMap(const cv::Mat& t_map, const cv::Mat& c_map, float contact_bar,
                        float collision_tolerance, cv::Mat& binary,
                        ResponseEngine::GraspableMap& map) {
  binary.create(t_map.size(), CV_32FC1);
  int r_min = t_map.rows, r_max = -1, c_min = t_map.cols, c_max = -1;
  bool any_contact = false;
  for (int r = 0; r < t_map.rows; ++r) {
    const float* t = t_map.ptr<float>(r);
    const float* c = c_map.ptr<float>(r);
    float* b = binary.ptr<float>(r);
    for (int k = 0; k < t_map.cols; ++k) {
      any_contact |= t[k] >= contact_bar;
      const bool graspable = graspableCell(t[k], c[k], contact_bar, collision_tolerance);
      b[k] = graspable ? 1.0f : 0.0f;
      if (graspable) {
        r_min = std::min(r_min, r);
        r_max = r;
        c_min = std::min(c_min, k);
        c_max = std::max(c_max, k);
      }
    }
  }
  map.size = t_map.size();
  map.any_contact = any_contact;
  map.box = r_max < 0 ? cv::Rect() : cv::Rect(c_min, r_min, c_max - c_min + 1, r_max - r_min + 1);
  map.b = r_max < 0 ? cv::Mat() : binary(map.box);
}

/// B's nonzero cells row by row, in ascending columns: what G sums over (B is
/// sparse, a few per cent of its box on the PhoXi bins), the same way in the
/// grid search (evaluator.cpp, smoothBinary()) and the refinement
/// (refine.cpp, WindowScorer::gAt()).
struct NonzeroCells {
  struct Cell {
    int col;  ///< map column
    float b;  ///< B there (1 from the engines)
  };
  std::vector<Cell> cells;
  std::vector<int> row_end;      ///< per row of B: the end of its cells in `cells`
  std::vector<double> row_mass;  ///< per row of B: Σ max(B, 0) on it
  double mass = 0;               ///< Σ max(B, 0): n for n 1s

  /// From `b` (CV_32F) whose column 0 is map column `col0`.
  void build(const cv::Mat& b, int col0) {
    cells.clear();
    row_end.resize(static_cast<std::size_t>(b.rows));
    row_mass.resize(static_cast<std::size_t>(b.rows));
    mass = 0;
    for (int r = 0; r < b.rows; ++r) {
      const float* br = b.ptr<float>(r);
      double row = 0;
      for (int c = 0; c < b.cols; ++c) {
        if (br[c] == 0.0f) continue;
        cells.push_back({col0 + c, br[c]});
        const double m = std::max(static_cast<double>(br[c]), 0.0);
        mass += m;
        row += m;
      }
      row_end[static_cast<std::size_t>(r)] = static_cast<int>(cells.size());
      row_mass[static_cast<std::size_t>(r)] = row;
    }
  }
  /// The first of row r's cells in `cells`.
  int rowBegin(int r) const { return r == 0 ? 0 : row_end[static_cast<std::size_t>(r) - 1]; }
};

/// The Gaussian g of eq. 3 on the cell grid: σ in cells, truncated at
/// `half` = max(1, ⌈3σ⌉) cells, normalised over the integer offsets
/// −half..half of one axis (as cv::GaussianBlur normalises its kernel).
struct SmoothingKernel {
  double sigma_cells = 1;
  int half = 1;
  double norm = 1;
  /// Weight of an offset (cells, any real) along one axis.
  double weight(double offset) const {
    return std::exp(-offset * offset / (2.0 * sigma_cells * sigma_cells)) / norm;
  }
};

/// The kernel for smoothingSigma_m(params, hand) on a map of `resolution_m`.
inline SmoothingKernel smoothingKernel(const SearchParams& params, const HandModel& hand,
                                       double resolution_m) {
  SmoothingKernel g;
  g.sigma_cells = smoothingSigma_m(params, hand) / resolution_m;
  g.half = std::max(1, static_cast<int>(std::ceil(3.0 * g.sigma_cells)));
  double sum = 0;
  for (int k = -g.half; k <= g.half; ++k)
    sum += std::exp(-k * k / (2.0 * g.sigma_cells * g.sigma_cells));
  g.norm = sum;
  return g;
}

}  // namespace graspability::detail
