/// @file search/refine.cpp
/// @brief Coarse-to-fine refinement of candidates in (x, y, d, θ) on the
///        engine's continuous model (see refine.h).
///
/// For one (d, θ) the engine gives T, C on a window around the centre
/// (ResponseEngine::windowGraspable(); the eigen engine reconstructs the window
/// only, Σ δ_i(d, θ) q_i), B is thresholded as in evaluateGraspability(), and
/// the best centre is found over nearby cell centres and then sub-cell
/// offsets (separable Gaussian sums). Over (d, θ) the search is a hill climb on
/// the 8-neighbourhood with steps halved from the initial to the final ones.

#include "search/exact_engine.h"
#include "ranking/candidates.h"
#include <graspability/ranking/grasp.h>
#include "search/refine.h"

#include "detail/thread_pool.h"
#include "search/engine_checks.h"
#include "search/scoring.h"
#include "detail/angles.h"
#include "detail/format.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace graspability {
namespace {

std::string num(double v) { return detail::formatNumber(v); }

[[noreturn]] void badRefine(const std::string& field, double value, const std::string& range) {
  throw std::invalid_argument("graspability::RefineParams::" + field + " = " + num(value) +
                              " is invalid: must be " + range);
}

void validateRefine(const RefineParams& p) {
  if (p.max_candidates < 0) badRefine("max_candidates", p.max_candidates, ">= 0 (0: auto)");
  auto positive = [](const char* field, double v) {
    if (!std::isfinite(v) || v <= 0.0) badRefine(field, v, "finite and > 0");
  };
  positive("initial_width_step_m", p.initial_width_step_m);
  positive("initial_angle_step_rad", p.initial_angle_step_rad);
  positive("final_width_step_m", p.final_width_step_m);
  positive("final_angle_step_rad", p.final_angle_step_rad);
  if (p.position_radius_cells < 0 || p.position_radius_cells > 64)
    badRefine("position_radius_cells", p.position_radius_cells, "in [0, 64]");
  if (!std::isfinite(p.subcell_step_cells) || p.subcell_step_cells <= 0.0 ||
      p.subcell_step_cells > 0.5)
    badRefine("subcell_step_cells", p.subcell_step_cells, "in (0, 0.5]");
  if (p.max_moves_per_step < 1) badRefine("max_moves_per_step", p.max_moves_per_step, ">= 1");
  if (p.threads < 0) badRefine("threads", p.threads, ">= 0 (0 = all hardware threads)");
}

using Gauss = detail::SmoothingKernel;

/// Best centre found for one state.
struct Scored {
  double score = -1;
  double col = 0, row = 0;  // cell coordinates (centre = integer + 0.5)
};

/// Evaluates states around a centre on one level; per-thread scratch inside.
class WindowScorer {
 public:
  WindowScorer(const HeightMap& map, const ResponseEngine& engine, const SearchParams& params,
               int level_in_batch, const Gauss& gauss)
      : map_(map),
        engine_(engine),
        params_(params),
        level_(level_in_batch),
        gauss_(gauss),
        cache_windows_(isExactEngine(engine)),
        table_half_((gauss.half + 2) * static_cast<int>(kTableScale)),
        table_(static_cast<std::size_t>(2 * table_half_ + 1), -1.0) {}

  /// Best G of `state` over the cell centres within `radius` cells of cell
  /// (cc, rr) and then sub-cell offsets down to `subcell` cells. radius = 0
  /// and subcell = 0 evaluate at (col, row) exactly (see scoreAt()).
  Scored best(const HandState& state, int cc, int rr, int radius, double subcell) {
    if (!prepare(state, cc, rr, radius)) return {0.0, cc + 0.5, rr + 0.5};
    Scored best{-1, 0, 0};
    for (int dr = -radius; dr <= radius; ++dr) {
      for (int dc = -radius; dc <= radius; ++dc) {
        const double col = cc + dc + 0.5, row = rr + dr + 0.5;
        const double g = gAt(col, row);
        if (g > best.score) best = {g, col, row};
      }
    }
    // Sub-cell: hill climb on the 8 neighbours, steps 1/2, 1/4, ... cells.
    for (double step = 0.5; step >= subcell - 1e-12; step *= 0.5) {
      for (int moves = 0; moves < 8; ++moves) {
        Scored next = best;
        for (int k = 0; k < 9; ++k) {
          if (k == 4) continue;
          const double col = best.col + (k % 3 - 1) * step, row = best.row + (k / 3 - 1) * step;
          if (std::abs(col - (cc + 0.5)) > radius + 0.5 ||
              std::abs(row - (rr + 0.5)) > radius + 0.5)
            continue;
          const double g = gAt(col, row);
          if (g > next.score) next = {g, col, row};
        }
        if (!(next.score > best.score)) break;
        best = next;
      }
    }
    return best;
  }

  double at(const HandState& state, double col, double row) {
    const int cc = static_cast<int>(std::floor(col)), rr = static_cast<int>(std::floor(row));
    if (!prepare(state, cc, rr, 0)) return 0.0;
    return gAt(col, row);
  }

 private:
  /// Computes B on the window around cell (cc, rr); false if the window is empty.
  bool prepare(const HandState& state, int cc, int rr, int radius) {
    const int half = radius + gauss_.half + 1;
    const cv::Rect full(cc - half, rr - half, 2 * half + 1, 2 * half + 1);
    const cv::Rect map_rect(0, 0, map_.cols(), map_.rows());
    window_ = full & map_rect;
    if (window_.empty()) return false;
    b_.build(graspableWindow(state, map_rect), window_.x);
    any_ = !b_.cells.empty();
    for (ColumnSums& e : column_sums_) e.valid = false;
    return true;
  }

  /// B of `state` on window_ (a view). For the exact engines B of a cell does
  /// not depend on the window it is computed in (each cell is the same sum of
  /// the same runs; the eigen engines' window products are only promised to
  /// agree with the full map's to rounding, so they are not cached), and the climb comes back to a
  /// state around a centre a cell or two away (each state is searched about twice on the PhoXi
  /// bins), so B is computed on the window grown by kWindowMargin cells and kept for the scorer's
  /// last kCachedWindows states: a later window inside it is a crop.
  cv::Mat graspableWindow(const HandState& state, const cv::Rect& map_rect) {
    if (cache_windows_) {
      for (const CachedWindow& e : windows_) {
        if (!e.b.empty() && e.state.opening_width_m == state.opening_width_m &&
            e.state.angle_rad == state.angle_rad && (e.rect & window_) == window_)
          return e.b(window_ - e.rect.tl());
      }
    }
    const float bar = detail::contactBar(params_, engine_, state, map_.frame.resolution_m);
    const float tol = static_cast<float>(params_.collision_tolerance_cells);
    if (!cache_windows_) {
      engine_.windowGraspable(state, level_, window_, bar, tol, scratch_b_);
      return scratch_b_;
    }
    if (windows_.size() < kCachedWindows) {
      windows_.emplace_back();
      next_window_ = windows_.size() - 1;
    }
    CachedWindow& e = windows_[next_window_];
    next_window_ = (next_window_ + 1) % kCachedWindows;  // then the oldest, once full
    e.state = state;
    e.rect = cv::Rect(window_.x - kWindowMargin, window_.y - kWindowMargin,
                      window_.width + 2 * kWindowMargin, window_.height + 2 * kWindowMargin) &
             map_rect;
    e.b.release();  // never matched if windowGraspable() throws
    cv::Mat b;
    engine_.windowGraspable(state, level_, e.rect, bar, tol, b);
    e.b = b;
    return e.b(window_ - e.rect.tl());
  }

  /// G at a continuous centre: Σ_cells w(Δcol) w(Δrow) B over |Δ| <= half + 1/2,
  /// as Σ_rows w(Δrow) · (Σ_columns w(Δcol) B) in ascending rows and columns
  /// (B's 0s left out: they add +0). A row's inner sum depends on `col` only,
  /// so the sums of all rows are kept for the last few columns: the centres
  /// of the searches share their columns (5 of 25 on the cell grid, 3 of 8
  /// per sub-cell move). The evaluator's grid G sums the same way
  /// (evaluator.cpp, smoothBinary()).
  double gAt(double col, double row) {
    if (!any_) return 0.0;
    const double reach = gauss_.half + 0.5 + 1e-9;
    const int r0 = std::max(window_.y, static_cast<int>(std::ceil(row - 0.5 - reach)));
    const int r1 =
        std::min(window_.y + window_.height - 1, static_cast<int>(std::floor(row - 0.5 + reach)));
    if (r0 > r1) return 0.0;
    const std::vector<double>* row_sums = columnSums(col);
    if (!row_sums) return 0.0;
    double sum = 0;
    for (int r = r0; r <= r1; ++r) {
      const double row_sum = (*row_sums)[static_cast<std::size_t>(r - window_.y)];
      if (row_sum != 0.0) sum += row_sum * weight(r + 0.5 - row);
    }
    return sum;
  }

  /// Σ_columns w(Δcol) B of every window row for centre column `col` (cells
  /// whose centre lies within reach of it, ascending); nullptr when no cell
  /// of the window is within reach.
  const std::vector<double>* columnSums(double col) {
    for (ColumnSums& e : column_sums_) {
      if (e.valid && e.col == col) return e.empty ? nullptr : &e.sums;
    }
    ColumnSums& e = column_sums_[next_column_];
    next_column_ = (next_column_ + 1) % kColumnSums;
    e.valid = true;
    e.col = col;
    const double reach = gauss_.half + 0.5 + 1e-9;
    // Cells whose centre i + 0.5 lies within reach of col.
    const int c0 = std::max(window_.x, static_cast<int>(std::ceil(col - 0.5 - reach)));
    const int c1 =
        std::min(window_.x + window_.width - 1, static_cast<int>(std::floor(col - 0.5 + reach)));
    e.empty = c0 > c1;
    if (e.empty) return nullptr;
    e.sums.assign(static_cast<std::size_t>(window_.height), 0.0);
    // The weights of the columns within reach, once each (the same values).
    column_weights_.resize(static_cast<std::size_t>(c1 - c0 + 1));
    for (int c = c0; c <= c1; ++c)
      column_weights_[static_cast<std::size_t>(c - c0)] = weight(c + 0.5 - col);
    for (int r = 0; r < window_.height; ++r) {
      double row_sum = 0;
      for (int k = b_.rowBegin(r); k < b_.row_end[static_cast<std::size_t>(r)]; ++k) {
        const detail::NonzeroCells::Cell& cell = b_.cells[static_cast<std::size_t>(k)];
        if (cell.col >= c0 && cell.col <= c1)
          row_sum += cell.b * column_weights_[static_cast<std::size_t>(cell.col - c0)];
      }
      e.sums[static_cast<std::size_t>(r)] = row_sum;
    }
    return &e.sums;
  }

  /// g's weight at `offset` (cells). Offsets on the 1/16-cell grid (all of
  /// them with the default sub-cell steps: the cells' centres and the
  /// searched centres are multiples of 1/16 there, and so is their
  /// difference, exactly) are computed once each and then read from a
  /// table; others directly. The same value either way.
  double weight(double offset) {
    const double k = offset * kTableScale;  // exact: a power of two
    if (std::abs(k) <= table_half_) {
      const int ki = static_cast<int>(k);
      if (static_cast<double>(ki) == k) {
        double& w = table_[static_cast<std::size_t>(ki + table_half_)];
        if (w < 0.0) w = gauss_.weight(offset);
        return w;
      }
    }
    return gauss_.weight(offset);
  }

  static constexpr double kTableScale = 16.0;

  const HeightMap& map_;
  const ResponseEngine& engine_;
  const SearchParams& params_;
  int level_;
  Gauss gauss_;
  cv::Rect window_;
  struct CachedWindow {
    HandState state;
    cv::Rect rect;  ///< map cells
    cv::Mat b;      ///< B on rect
  };
  static constexpr std::size_t kCachedWindows = 48;
  static constexpr int kWindowMargin = 2;
  std::vector<CachedWindow> windows_;
  bool cache_windows_;           ///< isExactEngine(engine_)
  cv::Mat scratch_b_;            ///< B when windows are not cached
  std::size_t next_window_ = 0;  ///< the entry replaced next once windows_ is full
  detail::NonzeroCells b_;       ///< B's nonzero cells on window_
  bool any_ = false;
  struct ColumnSums {
    bool valid = false, empty = false;
    double col = 0;
    std::vector<double> sums;  ///< per window row
  };
  static constexpr int kColumnSums = 6;
  std::vector<double> column_weights_;  ///< columnSums()' weight per column within reach
  ColumnSums column_sums_[kColumnSums];
  int next_column_ = 0;
  int table_half_;             ///< the table's offsets: −table_half_ .. table_half_ sixteenths
  std::vector<double> table_;  ///< weight(k / 16) (> 0), −1 until computed
};

/// Refines one candidate, whose level is level `level_in_batch` of the engine's batch.
Candidate refineOne(const Candidate& start, const HeightMap& map, const HandModel& hand,
                    const ResponseEngine& engine, int level_in_batch, const SearchParams& params,
                    const RefineParams& rp, const Gauss& gauss) {
  WindowScorer scorer(map, engine, params, level_in_batch, gauss);
  const double d_min = hand.openingMin_m(), d_max = hand.openingMax_m();
  const double period = hand.symmetryPeriod_rad();
  HandState cur = start.state;
  int cc = static_cast<int>(std::floor(start.col)), rr = static_cast<int>(std::floor(start.row));
  const int radius = rp.position_radius_cells;
  // The searches done so far: the hill climb meets the same state around the
  // same cell again (a move's neighbours overlap the last ones), and a search
  // is a function of (state, cell), so its result is reused, not recomputed.
  struct Searched {
    HandState state;
    int cc, rr;
    Scored result;
  };
  std::vector<Searched> searched;
  auto search = [&](const HandState& s, int c, int r) {
    for (const Searched& e : searched) {
      if (e.cc == c && e.rr == r && e.state.opening_width_m == s.opening_width_m &&
          e.state.angle_rad == s.angle_rad)
        return e.result;
    }
    const Scored result = scorer.best(s, c, r, radius, rp.subcell_step_cells);
    searched.push_back({s, c, r, result});
    return result;
  };
  Scored best = search(cur, cc, rr);
  // Where `cur` was last searched around: searching it again around the same
  // cell gives the same result, so it is skipped (identical output, less work).
  int searched_cc = cc, searched_rr = rr;

  double sd = std::max(rp.initial_width_step_m, rp.final_width_step_m);
  double sa = std::max(rp.initial_angle_step_rad, rp.final_angle_step_rad);
  for (;;) {
    for (int moves = 0; moves < rp.max_moves_per_step; ++moves) {
      // The current state around the current centre first (the centre moves
      // with the best position), so the result is optimal around its own centre.
      if (cc != searched_cc || rr != searched_rr) {
        const Scored self = search(cur, cc, rr);
        searched_cc = cc;
        searched_rr = rr;
        if (self.score > best.score) {
          best = self;
          cc = static_cast<int>(std::floor(best.col));
          rr = static_cast<int>(std::floor(best.row));
          continue;
        }
      }
      HandState next_state = cur;
      Scored next = best;
      bool improved = false;
      HandState tried[8];
      int n_tried = 0;
      for (int k = 0; k < 9; ++k) {
        if (k == 4) continue;
        HandState s{std::clamp(cur.opening_width_m + (k % 3 - 1) * sd, d_min, d_max),
                    detail::wrapAngle(cur.angle_rad + (k / 3 - 1) * sa, period)};
        if (s.opening_width_m == cur.opening_width_m && (k / 3 - 1) == 0) continue;  // clamped
        // Widths clamped at openingMin/Max (a hand of one width: always) make
        // neighbours coincide; each distinct state is searched once.
        bool seen = false;
        for (int i = 0; i < n_tried; ++i)
          seen = seen || (tried[i].opening_width_m == s.opening_width_m &&
                          tried[i].angle_rad == s.angle_rad);
        if (seen) continue;
        tried[n_tried++] = s;
        const Scored sc = search(s, cc, rr);
        if (sc.score > next.score) {
          next = sc;
          next_state = s;
          improved = true;
        }
      }
      if (!improved) break;
      cur = next_state;
      best = next;
      searched_cc = cc;  // next_state was searched around the old centre
      searched_rr = rr;
      cc = static_cast<int>(std::floor(best.col));
      rr = static_cast<int>(std::floor(best.row));
    }
    const bool final_steps = sd <= rp.final_width_step_m && sa <= rp.final_angle_step_rad;
    if (final_steps) break;
    sd = std::max(0.5 * sd, rp.final_width_step_m);
    sa = std::max(0.5 * sa, rp.final_angle_step_rad);
  }
  Candidate out = start;
  out.state = cur;
  out.state_index = -1;
  out.col = best.col;
  out.row = best.row;
  out.score = std::max(best.score, 0.0);
  return out;
}

/// Moves of the exact polish at the final steps (each costs 9 exact responses).
constexpr int kMaxExactPolishMoves = 8;

}  // namespace

double graspabilityAt(const HeightMap& map, const HandModel& hand, const ResponseEngine& engine,
                      const SearchParams& params, int level_in_batch, const HandState& state,
                      double col, double row) {
  detail::checkEngineResolution(map, engine, "graspability::graspabilityAt");
  if (!std::isfinite(col) || !std::isfinite(row) || !std::isfinite(state.opening_width_m) ||
      !std::isfinite(state.angle_rad) || state.opening_width_m <= 0.0) {
    throw std::invalid_argument("graspability::graspabilityAt: centre (" + num(col) + ", " +
                                num(row) + ") and state (" + num(state.opening_width_m) + " m, " +
                                num(state.angle_rad) + " rad) must be finite, opening > 0");
  }
  const Gauss gauss = detail::smoothingKernel(params, hand, map.frame.resolution_m);
  WindowScorer scorer(map, engine, params, level_in_batch, gauss);
  return scorer.at(state, col, row);
}

std::vector<Candidate> refineCandidates(const HeightMap& map, const HandModel& hand,
                                        const std::vector<Candidate>& coarse,
                                        ResponseEngine& engine, const SearchParams& params,
                                        const RefineParams& refine) {
  validateRefine(refine);
  detail::checkEngineResolution(map, engine, "graspability::refineCandidates");
  validateSearchParams(params);
  if (coarse.empty() || map.empty()) return coarse;

  RankingParams nms;
  const std::vector<Candidate> selected =
      suppressNonMaxima(coarse, hand, nms, refine.max_candidates > 0 ? refine.max_candidates : 6);
  const Gauss gauss = detail::smoothingKernel(params, hand, map.frame.resolution_m);
  const LevelMaskParams mask_params = levelMaskParams(map, hand, params);

  // Exact re-scoring engine (renders the templates of any state).
  std::unique_ptr<ResponseEngine> exact;
  if (refine.rescore_exact && !isExactEngine(engine)) {
    exact = makeExactEngine(hand, map.frame.resolution_m);
  }

  // The candidates' levels, in batches of levelBatchSizeFor() (as the grid
  // search sets them): all candidates of a batch are refined in parallel,
  // whatever their level. Each candidate's result depends on its own level's
  // masks only, so neither the batches nor the thread count change it.
  std::map<int, std::vector<std::size_t>> by_level;
  for (std::size_t i = 0; i < selected.size(); ++i) by_level[selected[i].level_index].push_back(i);
  struct Member {
    std::size_t candidate;
    int level_in_batch;
  };
  std::vector<std::vector<double>> batch_levels;  // level heights per batch
  std::vector<std::vector<Member>> batch_members;
  // Batches that both engines take, for masks of the whole map.
  auto batchFor = [&](const ResponseEngine& e) {
    return e.levelBatchSizeFor(static_cast<double>(map.cols() + 2 * e.padPx()) *
                               (map.rows() + 2 * e.padPx()));
  };
  const int batch_levels_max =
      exact ? std::min(batchFor(engine), batchFor(*exact)) : batchFor(engine);
  const std::size_t per_batch = static_cast<std::size_t>(std::max(1, batch_levels_max));
  for (const auto& level_entry : by_level) {
    if (batch_levels.empty() || batch_levels.back().size() == per_batch) {
      batch_levels.emplace_back();
      batch_members.emplace_back();
    }
    const int level_in_batch = static_cast<int>(batch_levels.back().size());
    batch_levels.back().push_back(selected[level_entry.second.front()].level_m);
    for (std::size_t i : level_entry.second) batch_members.back().push_back({i, level_in_batch});
  }
  std::vector<Candidate> refined(selected.size());
  std::vector<char> keep(selected.size(), 1);
  // Exact polish: the same local search at the final steps only, on exact
  // responses, from the refined candidate (centre re-searched first).
  RefineParams polish = refine;
  polish.initial_width_step_m = refine.final_width_step_m;
  polish.initial_angle_step_rad = refine.final_angle_step_rad;
  polish.max_moves_per_step = std::min(refine.max_moves_per_step, kMaxExactPolishMoves);
  for (std::size_t b = 0; b < batch_levels.size(); ++b) {
    const std::vector<Member>& members = batch_members[b];
    const int n_members = static_cast<int>(members.size());
    detail::setLevelBatch(engine, map, batch_levels[b], mask_params, refine.threads);
    const ResponseEngine& const_engine = engine;
    detail::parallelFor(n_members, refine.threads, [&](int j) {
      const Member& m = members[static_cast<std::size_t>(j)];
      refined[m.candidate] = refineOne(selected[m.candidate], map, hand, const_engine,
                                       m.level_in_batch, params, refine, gauss);
    });
    engine.setLevels({});  // one engine's batch held at a time
    if (!exact) continue;

    // The same levels for the exact engine; each candidate's centre searched
    // again around the refined one, on exact responses of its refined state.
    detail::setLevelBatch(*exact, map, batch_levels[b], mask_params, refine.threads);
    const ResponseEngine& const_exact = *exact;
    detail::parallelFor(n_members, refine.threads, [&](int j) {
      const Member& m = members[static_cast<std::size_t>(j)];
      Candidate& c = refined[m.candidate];
      c = refineOne(c, map, hand, const_exact, m.level_in_batch, params, polish, gauss);
      keep[m.candidate] = c.score >= params.min_score && c.score > 0.0;
    });
    exact->setLevels({});
  }
  std::vector<Candidate> out;
  for (std::size_t i = 0; i < refined.size(); ++i) {
    if (keep[i]) out.push_back(refined[i]);
  }
  std::sort(out.begin(), out.end(), candidateBefore);
  const std::size_t n_refined = out.size();
  out.insert(out.end(), coarse.begin(), coarse.end());
  std::sort(out.begin() + static_cast<std::ptrdiff_t>(n_refined), out.end(), candidateBefore);
  return out;
}

}  // namespace graspability
