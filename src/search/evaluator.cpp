/// @file search/evaluator.cpp
/// @brief Graspability evaluation (FGE, Domae et al. 2014; paper eqs. 1–3):
///        level masks, responses from a ResponseEngine, binarisation,
///        Gaussian smoothing (over the 1s of B) and per-state local maxima,
///        threaded over states.

#include "search/evaluator.h"

#include "detail/format.h"
#include "detail/simd.h"
#include "detail/thread_pool.h"
#include "search/engine_checks.h"
#include "search/scoring.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>  // cv::pointPolygonTest

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

namespace graspability {
namespace {

using detail::formatNumber;
std::string num(double v) { return formatNumber(v); }

[[noreturn]] void badParam(const std::string& field, double value, const std::string& range) {
  throw std::invalid_argument("graspability::SearchParams::" + field + " = " + num(value) +
                              " is invalid: must be " + range);
}

void validatePositive(const std::string& field, double value) {
  if (!std::isfinite(value) || value <= 0.0) badParam(field, value, "finite and > 0");
}

void validateLevelParams(const SearchParams& p) {
  validatePositive("level_step_m", p.level_step_m);
  if (p.max_levels < 1) badParam("max_levels", p.max_levels, ">= 1");
}

/// One peak of a G map (cell indices).
struct Peak {
  float score;
  int row, col;
};

/// Local maxima of G over 3×3 neighbourhoods with G >= min_score, the
/// strongest `max_peaks` of them (all of them, sorted, for max_peaks < 0). A cell must be >= its
/// later neighbours (raster order) and > its earlier ones, so a plateau yields its first cell only.
void findPeaks(const cv::Mat& g, float min_score, int max_peaks, std::vector<Peak>& peaks) {
  peaks.clear();
  const int rows = g.rows, cols = g.cols;
  for (int r = 0; r < rows; ++r) {
    const float* up = r > 0 ? g.ptr<float>(r - 1) : nullptr;
    const float* mid = g.ptr<float>(r);
    const float* down = r + 1 < rows ? g.ptr<float>(r + 1) : nullptr;
    for (int c = 0; c < cols; ++c) {
      const float v = mid[c];
      if (!(v >= min_score) || v <= 0.0f) continue;
      const int c0 = std::max(c - 1, 0), c1 = std::min(c + 1, cols - 1);
      bool is_peak = true;
      if (up) {
        for (int k = c0; k <= c1 && is_peak; ++k) is_peak = v > up[k];
      }
      if (is_peak && c > 0) is_peak = v > mid[c - 1];
      if (is_peak && c + 1 < cols) is_peak = v >= mid[c + 1];
      if (is_peak && down) {
        for (int k = c0; k <= c1 && is_peak; ++k) is_peak = v >= down[k];
      }
      if (is_peak) peaks.push_back({v, r, c});
    }
  }
  auto before = [](const Peak& a, const Peak& b) {
    if (a.score != b.score) return a.score > b.score;
    return std::tie(a.row, a.col) < std::tie(b.row, b.col);
  };
  if (max_peaks >= 0 && static_cast<int>(peaks.size()) > max_peaks) {
    std::partial_sort(peaks.begin(), peaks.begin() + max_peaks, peaks.end(), before);
    peaks.resize(max_peaks);
  } else {
    std::sort(peaks.begin(), peaks.end(), before);
  }
}

/// Scratch of smoothBinary().
struct SmoothScratch {
  detail::NonzeroCells b;    ///< B's nonzero cells
  std::vector<int> rows;     ///< rows of `b` with a nonzero cell, ascending
  std::vector<double> ring;  ///< horizontal sums of the rows within reach (a ring of rows)
  std::vector<double> sum;   ///< one output row
};

/// h[x] += v · w[x] for x < n (the terms of one nonzero cell of B, v, in
/// the order of the columns of B).
GRASPABILITY_SIMD_CLONES void addWeights(double* h, double v, const double* w, int n) {
  for (int x = 0; x < n; ++x) h[x] += v * w[x];
}

/// sum[x] += h[x] · w for x < n.
GRASPABILITY_SIMD_CLONES void addScaled(double* sum, const double* h, double w, int n) {
  for (int x = 0; x < n; ++x) sum[x] += h[x] * w;
}

/// G = Σ_{r, c} B(r, c) g(x − c) g(y − r) on the cells of `out_rect` (map
/// cells; g = `weights`, offsets −half..half, 0 beyond), from the map `b` (0/1
/// from the engines; other values are weighted as they are)
/// whose cell (0, 0) is map cell `b_origin` (B is 0 outside it), into `out`
/// (CV_32F, out_rect's size). B is sparse (a few per cent of its box on the
/// PhoXi bins), so the sums run over its nonzero cells: each row's horizontal
/// sums on out's columns (its cells in ascending columns; kept for the rows
/// within reach of the output row only, at most 2 · half + 1), then per
/// output cell the rows within reach (ascending), in double, rounded to
/// float at the end. These are the additions of the refinement's G at a cell
/// centre (refine.cpp, WindowScorer::gAt(): a row's terms in ascending
/// columns, the rows' sums times the row weight in ascending rows; the 0s it
/// also adds change nothing), so a grid peak's score is graspabilityAt() at
/// its cell centre rounded to float, for the same B. Returns false, leaving
/// `out` unset, when G < `min_score` on every cell for certain: each term is
/// at most B · g(0)², so with n 1s G <= n · g(0)² (with room for the roundings).
/// Likewise an output row whose G is below `min_score` for certain (at most
/// g(0) · Σ_rows g(Δrow) · the row's Σ max(B, 0)) is written as 0s, not summed:
/// for findPeaks() (min_score > 0) such a cell is no peak either way, and a
/// peak beside it is above both values. On the PhoXi bins 72 % of the rows.
bool smoothBinary(const cv::Mat& b, cv::Point b_origin, const cv::Rect& out_rect,
                  const std::vector<double>& weights, float min_score, SmoothScratch& s,
                  cv::Mat& out) {
  const int half = static_cast<int>(weights.size() / 2);
  s.b.build(b, b_origin.x);
  s.rows.clear();
  for (int r = 0; r < b.rows; ++r) {
    if (s.b.rowBegin(r) < s.b.row_end[static_cast<std::size_t>(r)]) s.rows.push_back(r);
  }
  const double mass = s.b.mass;
  const double w0 = weights[static_cast<std::size_t>(half)];
  if (min_score > 0.0f && mass * w0 * w0 * (1.0 + 1e-6) < static_cast<double>(min_score))
    return false;
  const int width = out_rect.width;
  const std::size_t w_sz = static_cast<std::size_t>(width);
  // Row k of `rows` has its sums in slot k % n_slots: the rows within reach
  // of an output row are consecutive entries, at most 2 · half + 1 of them.
  const std::size_t n_rows = s.rows.size();
  const std::size_t n_slots = std::min(n_rows, weights.size());
  s.ring.resize(n_slots * w_sz);
  auto slot = [&](std::size_t k) { return s.ring.data() + (k % n_slots) * w_sz; };
  std::size_t k_done = 0;  // rows [0, k_done) have their sums made
  auto makeRow = [&](std::size_t k) {
    double* h = slot(k);
    std::fill(h, h + w_sz, 0.0);
    const int r = s.rows[k];
    for (int i = s.b.rowBegin(r); i < s.b.row_end[static_cast<std::size_t>(r)]; ++i) {
      // Output column x (map column out_rect.x + x) takes g(out_rect.x + x − c).
      const detail::NonzeroCells::Cell& cell = s.b.cells[static_cast<std::size_t>(i)];
      const int c = cell.col;
      const int x0 = std::max(0, c - half - out_rect.x);
      const int x1 = std::min(width - 1, c + half - out_rect.x);
      if (x0 > x1) continue;
      addWeights(h + x0, static_cast<double>(cell.b), weights.data() + (out_rect.x + x0 - c + half),
                 x1 - x0 + 1);
    }
  };
  out.create(out_rect.size(), CV_32FC1);
  s.sum.resize(w_sz);
  std::size_t k_lo = 0;  // the first row with a cell within reach of the output row
  for (int y = 0; y < out_rect.height; ++y) {
    const int row = out_rect.y + y;
    while (k_lo < n_rows && b_origin.y + s.rows[k_lo] < row - half) ++k_lo;
    k_done = std::max(k_done, k_lo);  // rows left behind are never needed again
    float* o = out.ptr<float>(y);
    if (min_score > 0.0f) {
      double bound = 0;
      for (std::size_t k = k_lo; k < n_rows && b_origin.y + s.rows[k] <= row + half; ++k)
        bound += weights[static_cast<std::size_t>(b_origin.y + s.rows[k] - row + half)] *
                 s.b.row_mass[static_cast<std::size_t>(s.rows[k])];
      if (bound * w0 * (1.0 + 1e-6) < static_cast<double>(min_score)) {
        std::fill(o, o + width, 0.0f);
        continue;
      }
    }
    std::fill(s.sum.begin(), s.sum.end(), 0.0);
    for (std::size_t k = k_lo; k < n_rows && b_origin.y + s.rows[k] <= row + half; ++k) {
      for (; k_done <= k; ++k_done) makeRow(k_done);
      addScaled(s.sum.data(), slot(k),
                weights[static_cast<std::size_t>(b_origin.y + s.rows[k] - row + half)], width);
    }
    for (int x = 0; x < width; ++x) o[x] = static_cast<float>(s.sum[static_cast<std::size_t>(x)]);
  }
  return true;
}

/// Per-worker scratch of the (state, level) map processing.
struct MapScratch {
  SmoothScratch smoothing;
  cv::Mat smoothed;
  std::vector<Peak> peaks;
  std::vector<float> contact_bars;  ///< of the states of the current block
};

}  // namespace

void validateSearchParams(const SearchParams& p) {
  validatePositive("width_step_m", p.width_step_m);
  validatePositive("angle_step_rad", p.angle_step_rad);
  validateLevelParams(p);
  if (!std::isfinite(p.min_contact_area_m2) || p.min_contact_area_m2 < 0.0) {
    badParam("min_contact_area_m2", p.min_contact_area_m2, "finite and >= 0 (0: any contact)");
  }
  if (!std::isfinite(p.min_contact_ratio) || p.min_contact_ratio < 0.0 ||
      p.min_contact_ratio > 1.0) {
    badParam("min_contact_ratio", p.min_contact_ratio, "in [0, 1] (0: off)");
  }
  if (!std::isfinite(p.floor_clearance_m) || p.floor_clearance_m < 0.0) {
    badParam("floor_clearance_m", p.floor_clearance_m, "finite and >= 0");
  }
  if (!std::isfinite(p.collision_tolerance_cells) || p.collision_tolerance_cells < 0.0) {
    badParam("collision_tolerance_cells", p.collision_tolerance_cells, "finite and >= 0");
  }
  if (!std::isfinite(p.smoothing_sigma_m)) {
    badParam("smoothing_sigma_m", p.smoothing_sigma_m, "finite (<= 0 for automatic)");
  }
  if (!std::isfinite(p.min_score) || p.min_score < 0.0 || p.min_score > 1.0) {
    badParam("min_score", p.min_score, "in [0, 1]");
  }
  if (p.max_peaks_per_map < 1) badParam("max_peaks_per_map", p.max_peaks_per_map, ">= 1");
  if (!std::isfinite(p.stop_score)) badParam("stop_score", p.stop_score, "finite (<= 0: off)");
  if (p.threads < 0) badParam("threads", p.threads, ">= 0 (0 = all hardware threads)");
}

double contactBarCells(const SearchParams& params, double gap_area_cells, double resolution_m) {
  const double area_cells =
      resolution_m > 0.0 ? params.min_contact_area_m2 / (resolution_m * resolution_m) : 0.0;
  return std::max({0.5, area_cells, params.min_contact_ratio * gap_area_cells});
}

bool candidateBefore(const Candidate& a, const Candidate& b) {
  if (a.score != b.score) return a.score > b.score;
  return std::tie(a.level_index, a.row, a.col, a.state_index, a.state.opening_width_m,
                  a.state.angle_rad) < std::tie(b.level_index, b.row, b.col, b.state_index,
                                                b.state.opening_width_m, b.state.angle_rad);
}

std::vector<HandState> makeStateGrid(const HandModel& hand, double width_step_m,
                                     double angle_step_rad) {
  if (!std::isfinite(width_step_m) || width_step_m <= 0.0) {
    throw std::invalid_argument("graspability::makeStateGrid: width_step_m = " + num(width_step_m) +
                                " must be finite and > 0");
  }
  if (!std::isfinite(angle_step_rad) || angle_step_rad <= 0.0) {
    throw std::invalid_argument("graspability::makeStateGrid: angle_step_rad = " +
                                num(angle_step_rad) + " must be finite and > 0");
  }
  const double d_min = hand.openingMin_m(), d_max = hand.openingMax_m();
  const double period = hand.symmetryPeriod_rad();
  // Relative tolerance so that e.g. 20..60 mm by 5 mm gives exactly 9 widths.
  const double width_tol = 1e-9 * std::max(width_step_m, d_max);
  std::vector<double> widths;
  for (long k = 0;; ++k) {
    const double d = d_min + static_cast<double>(k) * width_step_m;
    if (d > d_max - width_tol) break;
    widths.push_back(d);
    if (widths.size() > 1'000'000) {
      throw std::invalid_argument("graspability::makeStateGrid: width_step_m = " +
                                  num(width_step_m) + " gives more than 10^6 widths");
    }
  }
  widths.push_back(d_max);  // the last width is always openingMax (clamped)
  const double angle_tol = 1e-9 * std::max(angle_step_rad, period);
  std::vector<double> angles;
  for (long k = 0;; ++k) {
    const double a = static_cast<double>(k) * angle_step_rad;
    if (a >= period - angle_tol) break;
    angles.push_back(a);
    if (angles.size() > 1'000'000) {
      throw std::invalid_argument("graspability::makeStateGrid: angle_step_rad = " +
                                  num(angle_step_rad) + " gives more than 10^6 angles");
    }
  }
  if (angles.empty()) angles.push_back(0.0);
  std::vector<HandState> states;
  states.reserve(widths.size() * angles.size());
  for (double d : widths) {
    for (double a : angles) states.push_back({d, a});
  }
  return states;
}

LevelMaskParams levelMaskParams(const HeightMap& /*map*/, const HandModel& hand,
                                const SearchParams& params) {
  LevelMaskParams p;
  p.insertion_depth_m = hand.insertionDepth_m();
  p.min_grip_depth_m = std::min(hand.minGripDepth_m(), p.insertion_depth_m);
  p.floor_clearance_m = params.floor_clearance_m;
  // Without a support surface the fingers always go w deep (the paper's masks).
  p.constant_support_m = -std::numeric_limits<double>::infinity();
  p.unknown_is_obstacle = params.unknown_is_obstacle;
  return p;
}

double fingertipInsertion(const HeightMap& map, const HandModel& hand, const HandState& state,
                          double col, double row, double level_m, const LevelMaskParams& p) {
  double support = p.constant_support_m;
  if (!map.support_m.empty() || !map.unknown_ceiling_m.empty()) {
    // The highest support under any finger (cells whose centre lies inside a
    // finger polygon, and the polygons' vertices).
    const double res = map.frame.resolution_m;
    support = -std::numeric_limits<double>::infinity();
    const bool has_ceiling = !map.unknown_ceiling_m.empty();
    auto sample = [&](int ci, int ri) {
      ci = std::clamp(ci, 0, map.cols() - 1);
      ri = std::clamp(ri, 0, map.rows() - 1);
      support = std::max(support, map.support_m.empty()
                                      ? p.constant_support_m
                                      : static_cast<double>(map.support_m.at<float>(ri, ci)));
      // Over an unknown cell the fingers stop above its shadow ceiling.
      if (has_ceiling && !std::isfinite(map.height_m.at<float>(ri, ci)))
        support = std::max(support, static_cast<double>(map.unknown_ceiling_m.at<float>(ri, ci)));
    };
    for (const auto& finger : hand.fingerPolygons(state)) {
      std::vector<cv::Point2f> poly;
      double c0 = 1e300, c1 = -1e300, r0 = 1e300, r1 = -1e300;
      for (const auto& v : finger) {
        // Hand frame at θ (metres) to cells, as the templates are rasterised.
        const double cc = col + v.x() / res, rr = row + v.y() / res;
        poly.emplace_back(static_cast<float>(cc), static_cast<float>(rr));
        c0 = std::min(c0, cc);
        c1 = std::max(c1, cc);
        r0 = std::min(r0, rr);
        r1 = std::max(r1, rr);
        sample(static_cast<int>(std::floor(cc)), static_cast<int>(std::floor(rr)));
      }
      for (int ri = static_cast<int>(std::floor(r0)); ri <= static_cast<int>(std::floor(r1));
           ++ri) {
        for (int ci = static_cast<int>(std::floor(c0)); ci <= static_cast<int>(std::floor(c1));
             ++ci) {
          if (cv::pointPolygonTest(poly, cv::Point2f(ci + 0.5f, ri + 0.5f), false) >= 0)
            sample(ci, ri);
        }
      }
    }
  }
  const double stop = std::max(level_m - p.insertion_depth_m, support + p.floor_clearance_m);
  return level_m - stop;
}

std::size_t assignFingertipInsertion(std::vector<Candidate>& candidates, const HeightMap& map,
                                     const HandModel& hand, const LevelMaskParams& params) {
  const double grip = params.min_grip_depth_m;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    Candidate c = candidates[i];
    c.insertion_m = fingertipInsertion(map, hand, c.state, c.col, c.row, c.level_m, params);
    if (!(c.insertion_m >= grip - 1e-6) || !(c.insertion_m > 0.0)) continue;
    candidates[kept++] = c;
  }
  const std::size_t dropped = candidates.size() - kept;
  candidates.resize(kept);
  return dropped;
}

double smoothingSigma_m(const SearchParams& params, const HandModel& hand) {
  if (!std::isfinite(params.smoothing_sigma_m)) {
    badParam("smoothing_sigma_m", params.smoothing_sigma_m, "finite (<= 0 for automatic)");
  }
  if (params.smoothing_sigma_m > 0.0) return params.smoothing_sigma_m;
  return 0.5 * hand.fingerBreadth_m() + 0.25 * hand.openingMax_m();
}

std::vector<double> makeLevels(const HeightMap& map, const HandModel& hand,
                               const SearchParams& params) {
  validateLevelParams(params);
  detail::checkHeightMap(map, "graspability::makeLevels");
  double floor = std::numeric_limits<double>::infinity();
  std::vector<float> graspable_heights;  // known, not background
  const bool has_background = !map.background.empty();
  const bool has_support = !map.support_m.empty() && map.support_m.size() == map.height_m.size() &&
                           map.support_m.type() == CV_32FC1;
  double lowest_support = std::numeric_limits<double>::infinity();  // under graspable cells
  for (int r = 0; r < map.rows(); ++r) {
    const float* o = map.height_m.ptr<float>(r);
    const unsigned char* bg = has_background ? map.background.ptr<unsigned char>(r) : nullptr;
    const float* sup = has_support ? map.support_m.ptr<float>(r) : nullptr;
    for (int c = 0; c < map.cols(); ++c) {
      if (!std::isfinite(o[c])) continue;
      floor = std::min(floor, static_cast<double>(o[c]));
      if (!(bg && bg[c] != 0)) {
        graspable_heights.push_back(o[c]);
        if (sup) lowest_support = std::min(lowest_support, static_cast<double>(sup[c]));
      }
    }
  }

  std::vector<double> levels;
  if (graspable_heights.empty()) return levels;  // nothing that could be grasped
  // The top level is the highest height that at least the contact bar's worth
  // of cells (contactBarCells() of the smallest state's gap) reach: a level
  // above it cannot fill any gap, and isolated spikes of sensor noise do not
  // push the whole search into empty air above the pile.
  const double res = map.frame.resolution_m;
  const double min_gap_cells =
      polygonArea(hand.contactPolygon(HandState{hand.openingMin_m(), 0.0})) / (res * res);
  const std::size_t k = std::min<std::size_t>(
      graspable_heights.size(),
      std::max<std::size_t>(1, static_cast<std::size_t>(
                                   std::ceil(contactBarCells(params, min_gap_cells, res) - 1e-9))));
  std::nth_element(graspable_heights.begin(), graspable_heights.begin() + (k - 1),
                   graspable_heights.end(), std::greater<float>());
  const double top = graspable_heights[k - 1];
  // The lowest level at which the fingers, stopped just above the support,
  // still reach the minimum grip depth; the top level is always kept.
  // Without a support surface (HeightMap::support_m) the fingers always go w
  // deep: the fingertips at h − w must stay above the lowest known height.
  const double tol = 1e-9;
  for (int level = 0; level < params.max_levels; ++level) {
    const double h = top - static_cast<double>(level) * params.level_step_m;
    const bool grips = has_support
                           ? h >= lowest_support + params.floor_clearance_m +
                                      std::min(hand.minGripDepth_m(), hand.insertionDepth_m()) - tol
                           : h - hand.insertionDepth_m() > floor + tol;
    if (level > 0 && !grips) break;
    levels.push_back(h);
  }
  return levels;
}

namespace {

/// The part of the map the search needs: the bounding box of the cells that
/// may hold a grasp centre (isGraspTarget()), widened by `margin` cells and
/// clipped to the map; the whole map without background labels, an empty
/// rectangle when no cell is a target.
cv::Rect searchWindow(const HeightMap& map, int margin) {
  const cv::Rect full(0, 0, map.cols(), map.rows());
  if (map.background.empty()) return full;
  int r_min = map.rows(), r_max = -1, c_min = map.cols(), c_max = -1;
  for (int r = 0; r < map.rows(); ++r) {
    const unsigned char* bg = map.background.ptr<unsigned char>(r);
    for (int c = 0; c < map.cols(); ++c) {
      if (!isGraspTarget(bg[c])) continue;
      r_min = std::min(r_min, r);
      r_max = r;
      c_min = std::min(c_min, c);
      c_max = std::max(c_max, c);
    }
  }
  if (r_max < 0) return cv::Rect();
  return cv::Rect(c_min - margin, r_min - margin, c_max - c_min + 1 + 2 * margin,
                  r_max - r_min + 1 + 2 * margin) &
         full;
}

/// The cells of `window` of every layer of `map` (views, no copy), for the
/// level masks only: the frame is `map`'s (its origin is not moved).
HeightMap windowView(const HeightMap& map, const cv::Rect& window) {
  HeightMap out;
  out.frame = map.frame;
  out.height_m = map.height_m(window);
  if (!map.background.empty()) out.background = map.background(window);
  if (!map.unknown_ceiling_m.empty()) out.unknown_ceiling_m = map.unknown_ceiling_m(window);
  if (!map.support_m.empty()) out.support_m = map.support_m(window);
  return out;
}

/// Throws std::invalid_argument for an empty state list or a state without a
/// finite opening > 0 and a finite angle.
void validateStates(const std::vector<HandState>& states) {
  if (states.empty()) {
    throw std::invalid_argument("graspability::evaluateGraspability: the state list is empty");
  }
  for (std::size_t i = 0; i < states.size(); ++i) {
    if (!std::isfinite(states[i].opening_width_m) || states[i].opening_width_m <= 0.0 ||
        !std::isfinite(states[i].angle_rad)) {
      throw std::invalid_argument("graspability::evaluateGraspability: state " + std::to_string(i) +
                                  " (opening_width_m = " + num(states[i].opening_width_m) +
                                  ", angle_rad = " + num(states[i].angle_rad) +
                                  ") needs a finite opening > 0 and a finite angle");
    }
  }
}

/// g at the integer offsets −half..half, as the refinement's weights (its
/// SmoothingKernel::weight()): G on the grid is graspabilityAt() at the cell centres.
std::vector<double> smoothingWeights(const detail::SmoothingKernel& gauss) {
  std::vector<double> gauss_weights(static_cast<std::size_t>(2 * gauss.half + 1));
  for (int k = -gauss.half; k <= gauss.half; ++k)
    gauss_weights[static_cast<std::size_t>(k + gauss.half)] = gauss.weight(k);
  return gauss_weights;
}

/// What the (state, level) maps of one evaluateGraspability() call share: its
/// inputs, the setup made once for all level batches, and the diagnostics.
struct SearchContext {
  SearchContext(const HeightMap& map_in, const std::vector<HandState>& states_in,
                const std::vector<double>& levels_in, ResponseEngine& engine_in,
                const SearchParams& params_in)
      : map(map_in),
        states(states_in),
        levels(levels_in),
        engine(engine_in),
        params(params_in),
        res(map_in.frame.resolution_m) {}

  const HeightMap& map;
  const std::vector<HandState>& states;
  const std::vector<double>& levels;
  ResponseEngine& engine;
  const SearchParams& params;
  const double res;
  std::vector<double> gauss_weights;  ///< smoothingWeights()
  float collision_tol_f = 0.0f;
  float min_score_f = 0.0f;
  int pad = 0;  ///< engine.padPx()
  LevelMaskParams mask_params;
  cv::Rect window;           ///< searchWindow(): the cells searched, in the whole map
  HeightMap search_map;      ///< windowView(map, window)
  bool has_targets = false;  ///< map.background is set (isGraspTarget() cells only)
  /// The order in which the workers' blocks take the states (indices into
  /// `states`), and the states in that order.
  std::vector<std::size_t> order;
  std::vector<HandState> ordered;
  /// Diagnostics: (state, level) maps with contact / with a graspable cell.
  std::atomic<std::size_t> maps_with_contact{0}, maps_graspable{0};
};

/// The "search" progress of one evaluateGraspability() call: (state, level)
/// maps done of all of them, reported by the workers under a lock.
struct SearchProgress {
  SearchProgress(const ProgressCallback& callback, std::size_t total)
      : progress(callback), total_units(total) {
    if (progress) progress("search", 0, total_units);
  }
  void add(std::size_t units) {
    if (!progress) return;
    std::lock_guard<std::mutex> lock(progress_mutex);
    done_units += units;
    progress("search", done_units, total_units);
  }
  /// The levels left are skipped.
  void finish() {
    if (progress) progress("search", total_units, total_units);
  }

  const ProgressCallback& progress;
  std::mutex progress_mutex;
  std::size_t done_units = 0;
  std::size_t total_units;
};

/// G and the peaks of one (state, level) from its B: appended to `out`.
void processMap(SearchContext& ctx, const ResponseEngine::GraspableMap& gm, std::size_t s,
                int level_index, MapScratch& scratch, std::vector<Candidate>& out) {
  const HeightMap& map = ctx.map;
  const SearchParams& params = ctx.params;
  const cv::Rect& window = ctx.window;
  const cv::Size map_size = ctx.search_map.height_m.size();
  const cv::Rect map_rect(0, 0, map_size.width, map_size.height);
  const bool box_ok = gm.box.empty() || ((gm.box & map_rect) == gm.box &&
                                         gm.b.size() == gm.box.size() && gm.b.type() == CV_32FC1);
  if (gm.size != map_size || !box_ok) {
    throw std::runtime_error("graspability::evaluateGraspability: engine '" + ctx.engine.name() +
                             "' returned a graspable map of the wrong size");
  }
  if (gm.any_contact) ctx.maps_with_contact.fetch_add(1, std::memory_order_relaxed);
  if (gm.box.empty()) return;  // B empty: G = 0
  ctx.maps_graspable.fetch_add(1, std::memory_order_relaxed);
  const int r_min = gm.box.y, r_max = gm.box.y + gm.box.height - 1;
  const int c_min = gm.box.x, c_max = gm.box.x + gm.box.width - 1;
  // Every local maximum of G lies inside the bounding box of B: left of the
  // box (say) every source is to the right, so the kernel, decreasing in
  // distance, makes G(x+1, y) > G(x, y) wherever G(x, y) > 0; likewise on the
  // other sides. So G is computed on the box plus a one-cell ring (the
  // neighbours of the 3×3 maximum test) only, and peaks on that ring (never
  // maxima, but the window cuts their outer neighbours off) are dropped. B is
  // 0 outside the box, so a constant-0 border gives the exact G there.
  const cv::Rect b_box =
      cv::Rect(c_min - 1, r_min - 1, c_max - c_min + 3, r_max - r_min + 3) & map_rect;
  if (!smoothBinary(gm.b, gm.box.tl(), b_box, ctx.gauss_weights, ctx.min_score_f, scratch.smoothing,
                    scratch.smoothed))
    return;  // G < min_score everywhere: no peak
  // All peaks: those on non-target cells are skipped below before counting.
  findPeaks(scratch.smoothed, ctx.min_score_f, ctx.has_targets ? -1 : params.max_peaks_per_map,
            scratch.peaks);
  int kept = 0;
  for (const Peak& p : scratch.peaks) {
    const int row = p.row + b_box.y, col = p.col + b_box.x;
    if (row < r_min || row > r_max || col < c_min || col > c_max) continue;  // on the ring
    const int map_row = row + window.y, map_col = col + window.x;            // whole-map cell
    if (ctx.has_targets && !isGraspTarget(map.background.at<unsigned char>(map_row, map_col)))
      continue;  // never a grasp centre
    if (kept++ == params.max_peaks_per_map) break;
    Candidate cand;
    cand.col = map_col + 0.5;
    cand.row = map_row + 0.5;
    cand.state = ctx.states[s];
    cand.state_index = static_cast<int>(s);
    cand.level_index = level_index;
    cand.level_m = ctx.levels[level_index];
    cand.score = p.score;
    cand.resolution_m = ctx.res;
    out.push_back(cand);
  }
}

/// The order in which the workers' blocks take the states: as given, or by
/// angle for an engine that shares work between one angle's states (the
/// candidates keep their own state index either way). Sets ctx.order and ctx.ordered.
void orderStates(SearchContext& ctx) {
  const std::vector<HandState>& states = ctx.states;
  std::vector<std::size_t>& order = ctx.order;
  order.resize(states.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  if (ctx.engine.groupsStatesByAngle()) {
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return states[a].angle_rad < states[b].angle_rad;
    });
  }
  ctx.ordered.resize(states.size());
  for (std::size_t i = 0; i < order.size(); ++i) ctx.ordered[i] = states[order[i]];
}

/// Levels per batch. Several levels share one template transform; early
/// stopping wants few per batch. The batches are as equal as their count
/// allows (levelsPerBatch()), and their size is taken for the whole map's
/// masks, as the memory model (estimateSearchWork()) takes it, though the
/// search window may be smaller.
int levelBatchSize(const SearchContext& ctx) {
  const double padded_cells =
      static_cast<double>(ctx.map.cols() + 2 * ctx.pad) * (ctx.map.rows() + 2 * ctx.pad);
  return ctx.params.stop_score > 0.0
             ? 2
             : detail::levelsPerBatch(static_cast<int>(ctx.levels.size()),
                                      ctx.engine.levelBatchSizeFor(padded_cells));
}

/// The states per worker block. Workers take fixed blocks of states:
/// engine.batchSize(), but no more than ⌈states / 8⌉ so that the threads share
/// the work, or for an engine that groups states by angle one angle's states
/// (the blocks depend on the state count only, never on the thread count).
std::size_t stateBlock(const SearchContext& ctx) {
  const std::vector<HandState>& states = ctx.states;
  const std::vector<HandState>& ordered = ctx.ordered;
  std::size_t block = std::min<std::size_t>(
      static_cast<std::size_t>(std::max(1, ctx.engine.batchSize())), (states.size() + 7) / 8);
  if (ctx.engine.groupsStatesByAngle() && !states.empty()) {
    // One angle per block: its states share the turned masks, and angles
    // share nothing, so smaller blocks only balance the threads better.
    std::size_t per_angle = 1;
    while (per_angle < ordered.size() && ordered[per_angle].angle_rad == ordered[0].angle_rad)
      ++per_angle;
    block = per_angle;
  }
  return block;
}

/// The candidates of levels [first, last) per state (all levels of the
/// batch; indexed as ctx.states), filled by the workers in parallel.
std::vector<std::vector<Candidate>> searchLevelBatch(SearchContext& ctx, std::size_t first,
                                                     std::size_t last,
                                                     SearchProgress& search_progress) {
  ResponseEngine& engine = ctx.engine;
  const SearchParams& params = ctx.params;
  const std::vector<double>& levels = ctx.levels;
  const std::vector<HandState>& states = ctx.states;
  const std::vector<HandState>& ordered = ctx.ordered;
  const std::vector<std::size_t>& order = ctx.order;
  // One batch of masks held at a time (the memory estimateSearchWork() models).
  detail::setLevelBatch(engine, ctx.search_map,
                        std::vector<double>(levels.begin() + static_cast<std::ptrdiff_t>(first),
                                            levels.begin() + static_cast<std::ptrdiff_t>(last)),
                        ctx.mask_params, params.threads);

  std::vector<std::vector<Candidate>> per_state(states.size());
  const std::size_t block = stateBlock(ctx);
  const std::size_t n_blocks = (states.size() + block - 1) / block;
  // One scratch per worker of the pool (worker w uses scratch[w] only).
  std::vector<MapScratch> scratch(
      static_cast<std::size_t>(detail::workerCount(static_cast<int>(n_blocks), params.threads)));
  detail::parallelFor(static_cast<int>(n_blocks), params.threads, [&](int b, int worker) {
    MapScratch& ws = scratch[static_cast<std::size_t>(worker)];
    const std::size_t s0 = static_cast<std::size_t>(b) * block;
    const int count = static_cast<int>(std::min(block, states.size() - s0));
    // The contact bar of each state (contactBarCells()).
    ws.contact_bars.resize(count);
    for (int i = 0; i < count; ++i)
      ws.contact_bars[i] = detail::contactBar(params, engine, ordered[s0 + i], ctx.res);
    engine.graspableBatch(
        &ordered[s0], count, ws.contact_bars.data(), ctx.collision_tol_f,
        [&](int state_in_batch, int level_in_batch, const ResponseEngine::GraspableMap& gm) {
          if (state_in_batch < 0 || state_in_batch >= count || level_in_batch < 0 ||
              static_cast<std::size_t>(level_in_batch) >= last - first) {
            throw std::runtime_error("graspability::evaluateGraspability: engine '" +
                                     engine.name() +
                                     "' reported a state or level outside the batch");
          }
          const std::size_t s = order[s0 + static_cast<std::size_t>(state_in_batch)];
          processMap(ctx, gm, s, static_cast<int>(first) + level_in_batch, ws, per_state[s]);
        });
    search_progress.add(static_cast<std::size_t>(count) * (last - first));
  });
  return per_state;
}

/// Early stop: the first level of the batch [first, last) whose best candidate
/// reaches stop_score, -1 if none does.
int stopLevel(const std::vector<std::vector<Candidate>>& per_state, std::size_t first,
              std::size_t last, double stop_score) {
  std::vector<double> best(last - first, -1.0);
  for (const auto& cands : per_state) {
    for (const Candidate& c : cands) {
      double& b = best[c.level_index - first];
      b = std::max(b, c.score);
    }
  }
  for (std::size_t k = 0; k < best.size(); ++k) {
    if (best[k] >= stop_score) return static_cast<int>(first + k);
  }
  return -1;
}

}  // namespace

std::vector<Candidate> evaluateGraspability(const HeightMap& map, const HandModel& hand,
                                            const std::vector<HandState>& states,
                                            ResponseEngine& engine, const SearchParams& params,
                                            const ProgressCallback& progress,
                                            EvaluationStats* stats) {
  if (stats) *stats = EvaluationStats{};
  validateSearchParams(params);
  detail::checkHeightMap(map, "graspability::evaluateGraspability");
  validateStates(states);
  detail::checkEngineResolution(map, engine, "graspability::evaluateGraspability");
  const double res = map.frame.resolution_m;
  std::vector<Candidate> result;
  if (map.empty()) return result;
  const std::vector<double> levels = makeLevels(map, hand, params);
  if (levels.empty()) return result;
  if (stats) stats->levels = stats->levels_searched = static_cast<int>(levels.size());
  SearchContext ctx(map, states, levels, engine, params);
  // The diagnostics go to *stats on every way out from here.
  struct StatsOut {
    EvaluationStats* stats;
    const SearchContext& ctx;
    ~StatsOut() {
      if (!stats) return;
      stats->maps_with_contact = ctx.maps_with_contact.load();
      stats->maps_graspable = ctx.maps_graspable.load();
    }
  } stats_out{stats, ctx};

  const detail::SmoothingKernel gauss = detail::smoothingKernel(params, hand, res);
  ctx.gauss_weights = smoothingWeights(gauss);
  ctx.collision_tol_f = static_cast<float>(params.collision_tolerance_cells);
  ctx.min_score_f = static_cast<float>(params.min_score);
  ctx.pad = engine.padPx();
  ctx.mask_params = levelMaskParams(map, hand, params);
  // Only cells that may hold a grasp centre are searched: a peak elsewhere
  // (a container's rim, outside the object mask) is never a grasp, so it does
  // not take one of the max_peaks_per_map places either. The responses are
  // computed on their bounding box plus the template radius and the
  // Gaussian's reach (+1 for the 3x3 peak test), which gives those cells the
  // responses, G and peaks of the whole map (the masks are per cell).
  ctx.window = searchWindow(map, ctx.pad + gauss.half + 1);
  if (ctx.window.empty()) return result;  // no cell may hold a grasp centre
  ctx.search_map = windowView(map, ctx.window);
  ctx.has_targets = !map.background.empty();

  SearchProgress search_progress(progress, states.size() * levels.size());
  orderStates(ctx);
  const int batch_size = levelBatchSize(ctx);
  for (std::size_t first = 0; first < levels.size(); first += batch_size) {
    const std::size_t last = std::min(levels.size(), first + batch_size);
    const std::vector<std::vector<Candidate>> per_state =
        searchLevelBatch(ctx, first, last, search_progress);
    const int stop_level =
        params.stop_score > 0.0 ? stopLevel(per_state, first, last, params.stop_score) : -1;
    for (const auto& cands : per_state) {
      for (const Candidate& c : cands) {
        if (stop_level < 0 || c.level_index <= stop_level) result.push_back(c);
      }
    }
    if (stop_level >= 0) {
      if (stats) stats->levels_searched = stop_level + 1;
      search_progress.finish();
      break;
    }
  }
  std::sort(result.begin(), result.end(), candidateBefore);
  return result;
}

}  // namespace graspability
