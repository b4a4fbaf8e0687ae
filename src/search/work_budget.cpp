/// @file search/work_budget.cpp
/// @brief estimateSearchWork(), checkWorkBudget(), budgetedSearchParams().

#include "search/work_budget.h"

#include "search/fft_correlator.h"
#include "search/scoring.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

namespace graspability {
namespace {

// Memory model of the exact engine (src/search/exact_engine.cpp,
// src/search/evaluator.cpp) per padded cell P and map cell M, bytes. A
// real-to-complex spectrum holds P/2 complex floats = 4 bytes per padded cell.
//  shared, per level of a batch (6 levels, 2 with stop_score): contact and
//          collision masks 8 / P + their spectra 8 / F (F: the FFT's cells,
//          fftFriendlySize() of each padded side); the map 4 / M. The
//          box-sum engine keeps the masks and their 0/1 byte copies, 10 / P,
//          for detail::boxLevelBatch() levels per batch (up to 32 while they
//          take at most 64 MB, at least 12; in batches as equal as their
//          count allows, detail::levelsPerBatch()), and the batch's 0/1 masks
//          packed as bits, 8 / P. One batch is held at a time; the model
//          takes the larger of the two engines'.
//  worker: 2 template spectra 8 + correlation buffers 8 + FFT scratch 4 = 20 / F,
//          thread-local T and C maps 8 / M, two templates; the evaluator's G
//          4 / M and B's nonzero cells (column and value) up to 8 / M, and the
//          horizontal sums of the rows within the Gaussian's reach (double,
//          at most 2 · half + 1 rows of the map's width).
// Measured (clouds/bin_01.pcd at 0.4 mm: 3.43 M cells, 4.25 M padded cells,
// 1 level, 54 states): peak RSS 318 / 435 / 656 / 1098 MB with 1 / 2 / 4 / 8
// threads, i.e. 111 MB per extra thread; the model gave 112 MB with the FFT
// sides of that time (2,3,5,7-smooth, about the padded sides).
constexpr double kMaskBytesPerPaddedCell = 8.0;
constexpr double kSpectrumBytesPerFftCell = 8.0;
constexpr double kBoxLevelBytesPerPaddedCell = detail::kBoxBytesPerLevelCell;
constexpr double kBoxPackedBytesPerPaddedCell = detail::kBoxPackedBytesPerCell;
constexpr double kThreadBytesPerFftCell = 20.0;
constexpr double kThreadBytesPerCell = 20.0;
// TemplateBank's limit (src/template_bank.cpp, kMaxTemplateSide_px).
constexpr double kMaxTemplateSideForBudget_px = 4097;
// Throughput used in the message only: cell-evaluations per core-second of the
// exact engine on large maps (measured 2.6e7 on clouds/bin_01.pcd at 0.4 mm,
// 1.1e8 at 2 mm where the FFTs fit in cache).
constexpr double kCellEvaluationsPerCoreSecond = 3.0e7;

std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2g", v);
  return buf;
}

std::string gib(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f GiB", bytes / (1024.0 * 1024.0 * 1024.0));
  return buf;
}

std::string duration(double seconds) {
  char buf[48];
  if (seconds < 120)
    std::snprintf(buf, sizeof(buf), "%.0f s", seconds);
  else if (seconds < 7200)
    std::snprintf(buf, sizeof(buf), "%.0f min", seconds / 60);
  else
    std::snprintf(buf, sizeof(buf), "%.1f h", seconds / 3600);
  return buf;
}

}  // namespace

WorkEstimate estimateSearchWork(const HeightMap& map, const HandModel& hand,
                                const SearchParams& params) {
  validateSearchParams(params);
  if (map.empty() || !(map.frame.resolution_m > 0)) {
    throw std::invalid_argument("graspability::estimateSearchWork: the height map is empty");
  }
  WorkEstimate e;
  const double res = map.frame.resolution_m;
  // Same radius as TemplateBank (template_bank.cpp); capped so that the
  // arithmetic below stays finite for absurd hands (they are refused anyway).
  const double radius = std::min(std::ceil(hand.maxRadius_m() / res) + 1.0, 1e7);
  e.radius_px = static_cast<int>(radius);
  e.cells = static_cast<std::size_t>(map.rows()) * static_cast<std::size_t>(map.cols());
  const double padded = (map.rows() + 2.0 * radius) * (map.cols() + 2.0 * radius);
  e.padded_cells = static_cast<std::size_t>(std::min(padded, 1e18));
  // The FFT engine's transforms are fftFriendlySize() a side (larger sides
  // than FftCorrelator allows are refused before any is made).
  auto fftSide = [](double side) {
    return side <= 1e8 ? static_cast<double>(detail::fftFriendlySize(static_cast<int>(side)))
                       : side;
  };
  const double fft_cells = fftSide(map.rows() + 2.0 * radius) * fftSide(map.cols() + 2.0 * radius);
  // State count as makeStateGrid() (same tolerances) without building the list.
  const double d_min = hand.openingMin_m(), d_max = hand.openingMax_m();
  const double width_tol = 1e-9 * std::max(params.width_step_m, d_max);
  const double widths = (d_min <= d_max - width_tol
                             ? std::floor((d_max - width_tol - d_min) / params.width_step_m) + 1.0
                             : 0.0) +
                        1.0;
  const double period = hand.symmetryPeriod_rad();
  const double angle_tol = 1e-9 * std::max(params.angle_step_rad, period);
  const double angles = std::max(1.0, std::ceil((period - angle_tol) / params.angle_step_rad));
  e.states = static_cast<std::size_t>(std::min(widths * angles, 1e15));
  e.levels = makeLevels(map, hand, params).size();
  e.work = static_cast<double>(e.states) * static_cast<double>(e.levels) * padded;
  // Rows of horizontal sums the evaluator's G keeps (smoothBinary()), in double
  // (not smoothingKernel(): an absurd σ must not overflow its int).
  const double gauss_rows =
      std::min(2.0 * std::max(1.0, std::ceil(3.0 * smoothingSigma_m(params, hand) / res)) + 1.0,
               static_cast<double>(map.rows()));
  const double levels = static_cast<double>(e.levels);
  const double fft_batch = std::min(levels, params.stop_score > 0.0 ? 2.0 : 6.0);
  const double box_batch = params.stop_score > 0.0 || levels == 0.0
                               ? std::min(levels, 2.0)
                               : detail::levelsPerBatch(static_cast<int>(std::min(levels, 1e9)),
                                                        detail::boxLevelBatch(padded));
  const double fft_level_bytes =
      kMaskBytesPerPaddedCell * padded + kSpectrumBytesPerFftCell * fft_cells;
  const double level_bytes =
      std::max(fft_level_bytes * fft_batch, kBoxLevelBytesPerPaddedCell * padded * box_batch +
                                                kBoxPackedBytesPerPaddedCell * padded);
  e.shared_bytes = level_bytes + 4.0 * static_cast<double>(e.cells);
  e.per_thread_bytes = kThreadBytesPerFftCell * fft_cells +
                       kThreadBytesPerCell * static_cast<double>(e.cells) +
                       8.0 * gauss_rows * static_cast<double>(map.cols()) +
                       8.0 * (2 * radius + 1) * (2 * radius + 1);
  const unsigned hw = std::thread::hardware_concurrency();
  int threads = params.threads > 0 ? params.threads : static_cast<int>(hw > 0 ? hw : 1);
  threads =
      std::max(1, std::min<int>(threads, static_cast<int>(std::max<std::size_t>(1, e.states))));
  e.threads_requested = threads;
  e.threads = threads;
  return e;
}

WorkEstimate checkWorkBudget(const HeightMap& map, const HandModel& hand,
                             const SearchParams& params, double max_work, double max_memory_bytes,
                             const std::string& knob) {
  WorkEstimate e = estimateSearchWork(map, hand, params);
  // Templates beyond the template bank's side limit (2R + 1 > 4097 cells):
  // the bank refuses them before rendering anything, with a message about the
  // hand's size that is more useful than a work estimate.
  if (2.0 * e.radius_px + 1.0 > kMaxTemplateSideForBudget_px) return e;
  const auto describe = [&] {
    std::ostringstream s;
    s << e.states << " states x " << e.levels << " levels x " << e.padded_cells << " padded cells ("
      << map.cols() << " x " << map.rows() << " cells at " << map.frame.resolution_m * 1000.0
      << " mm, template radius " << e.radius_px << " cells)";
    return s.str();
  };
  if (e.levels > 0 && !(e.work <= max_work)) {
    const double seconds = e.work / (kCellEvaluationsPerCoreSecond * std::max(1, e.threads));
    throw std::runtime_error(
        "the search would need ~" + sci(e.work) + " cell-evaluations (" + describe() + "; ~" +
        duration(seconds) + " on " + std::to_string(e.threads) + " thread" +
        (e.threads == 1 ? "" : "s") + "), over the work budget of " + sci(max_work) +
        ": use a coarser resolution (--resolution-mm), larger width/angle/level steps, fewer "
        "levels (--max-levels) or a region of interest, or raise the budget with " +
        knob);
  }
  if (e.levels > 0 && !(e.shared_bytes + e.per_thread_bytes <= max_memory_bytes)) {
    throw std::runtime_error("the search would need ~" + gib(e.shared_bytes + e.per_thread_bytes) +
                             " of memory with one thread (" + describe() +
                             "), over the memory budget of " + gib(max_memory_bytes) +
                             ": use a coarser resolution or a region of interest, or raise the "
                             "memory budget with " +
                             knob);
  }
  const double fit = std::floor((max_memory_bytes - e.shared_bytes) / e.per_thread_bytes);
  e.threads = static_cast<int>(std::max(1.0, std::min<double>(e.threads_requested, fit)));
  return e;
}

SearchParams budgetedSearchParams(const HeightMap& map, const HandModel& hand,
                                  const SearchParams& params, double max_work,
                                  double max_memory_bytes, const std::string& knob,
                                  WorkEstimate* estimate) {
  const WorkEstimate e = checkWorkBudget(map, hand, params, max_work, max_memory_bytes, knob);
  if (estimate) *estimate = e;
  SearchParams out = params;
  out.threads = e.threads;
  return out;
}

}  // namespace graspability
