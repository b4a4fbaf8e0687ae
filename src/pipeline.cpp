/// @file pipeline.cpp
/// @brief The detection pipeline on a height map (pipeline.h).

#include "pipeline.h"

#include "ranking/grasp_verifier.h"

#include "detail/clock.h"
#include "ranking/rank.h"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <utility>

namespace graspability {
namespace {

using detail::Clock;
using detail::secondsSince;

bool sameBankOptions(const EigenBankOptions& a, const EigenBankOptions& b) {
  return a.resolution_m == b.resolution_m && a.width_step_m == b.width_step_m &&
         a.angle_step_rad == b.angle_step_rad && a.contribution_ratio == b.contribution_ratio &&
         a.eigen_count == b.eigen_count;
}

bool sameEigenOptions(const EigenEngineOptions& a, const EigenEngineOptions& b) {
  return sameBankOptions(a.bank, b.bank) && a.bank_path == b.bank_path &&
         a.fit_order_j == b.fit_order_j && a.fit_order_k == b.fit_order_k;
}

/// Whether the contact between the two fingers of a parallel hand lies on both
/// sides of its centre: the cells of the gap (the contact polygon's bounding
/// box, closing along the hand's x) that may hold contact and reach the level,
/// at least kMinContactSide of them on each side (cells within one cell of the
/// centre line count for both). A grasp whose contact hugs one finger pushes
/// the part into the other instead of pinching it, and is centred off it.
constexpr double kMinContactSide = 0.2;

bool contactOnBothSides(const Candidate& cand, const HeightMap& map, const HandModel& hand) {
  // The gap's half-extents in the hand's own frame (the polygon at angle 0:
  // contactPolygon() turns it by the state's angle).
  const HandState unrotated{cand.state.opening_width_m, 0.0};
  double x_max = 0, y_max = 0;
  for (const Eigen::Vector2d& p : hand.contactPolygon(unrotated)) {
    x_max = std::max(x_max, std::abs(p.x()));
    y_max = std::max(y_max, std::abs(p.y()));
  }
  const double res = map.frame.resolution_m;
  const double cs = std::cos(cand.state.angle_rad), sn = std::sin(cand.state.angle_rad);
  const int reach = static_cast<int>(std::ceil(std::hypot(x_max, y_max) / res)) + 1;
  const int c0 = static_cast<int>(std::floor(cand.col)),
            r0 = static_cast<int>(std::floor(cand.row));
  const bool labelled = !map.background.empty();
  const float level = static_cast<float>(cand.level_m);
  int left = 0, right = 0, total = 0;
  for (int r = std::max(0, r0 - reach); r <= std::min(map.rows() - 1, r0 + reach); ++r) {
    const float* h = map.height_m.ptr<float>(r);
    for (int c = std::max(0, c0 - reach); c <= std::min(map.cols() - 1, c0 + reach); ++c) {
      if (!(h[c] >= level)) continue;  // also skips unknown (NaN) cells
      if (labelled && map.background.at<unsigned char>(r, c) != 0) continue;
      const double dx = (c + 0.5 - cand.col) * res, dy = (r + 0.5 - cand.row) * res;
      const double x = dx * cs + dy * sn, y = -dx * sn + dy * cs;
      if (std::abs(x) > x_max || std::abs(y) > y_max) continue;
      ++total;
      if (x < res) ++left;
      if (x > -res) ++right;
    }
  }
  return total > 0 && std::min(left, right) >= kMinContactSide * total;
}

/// Drops the candidates of a parallel hand whose contact is one-sided
/// (contactOnBothSides()); other hands close on every side.
std::size_t dropOneSidedContact(std::vector<Candidate>& candidates, const HeightMap& map,
                                const HandModel& hand) {
  if (hand.type() != HandType::Parallel) return 0;
  std::size_t kept = 0;
  for (const Candidate& c : candidates)
    if (contactOnBothSides(c, map, hand)) candidates[kept++] = c;
  const std::size_t dropped = candidates.size() - kept;
  candidates.resize(kept);
  return dropped;
}

/// Whether a cell of the 3 × 3 block around (row, col) holds data.
bool seenAround(const HeightMap& map, int row, int col) {
  for (int r = std::max(0, row - 1); r <= std::min(map.rows() - 1, row + 1); ++r)
    for (int c = std::max(0, col - 1); c <= std::min(map.cols() - 1, col + 1); ++c)
      if (std::isfinite(map.height_m.at<float>(r, c))) return true;
  return false;
}

/// Drops candidates whose centre cell is no grasp target (isGraspTarget():
/// off the object mask, on a container's walls, outside the workspace) or
/// lies in unseen space (no data in its 3 × 3 block: the fingers would close
/// on what the sensor did not see, such as the gap between two parts).
std::size_t dropCentresOffTargets(std::vector<Candidate>& candidates, const HeightMap& map) {
  std::size_t kept = 0;
  const bool labelled = !map.background.empty();
  for (const Candidate& c : candidates) {
    const int col = static_cast<int>(std::floor(c.col)), row = static_cast<int>(std::floor(c.row));
    if (col >= 0 && col < map.cols() && row >= 0 && row < map.rows()) {
      if (labelled && !isGraspTarget(map.background.at<unsigned char>(row, col))) continue;
      if (!seenAround(map, row, col)) continue;
    }
    candidates[kept++] = c;
  }
  const std::size_t dropped = candidates.size() - kept;
  candidates.resize(kept);
  return dropped;
}

}  // namespace

RefineParams refineParamsFor(const SearchParams& search, const RefineParams& refine,
                             const RankingParams& ranking) {
  RefineParams r = refine;
  if (r.max_candidates == 0) r.max_candidates = std::max(6, 2 * ranking.top_k);
  r.initial_width_step_m = search.width_step_m / 2;
  r.initial_angle_step_rad = search.angle_step_rad / 2;
  r.final_width_step_m = std::min(r.final_width_step_m, r.initial_width_step_m);
  r.final_angle_step_rad = std::min(r.final_angle_step_rad, r.initial_angle_step_rad);
  r.threads = search.threads;
  return r;
}

ResponseEngine& EngineCache::get(Method method, const HandModel& hand, double resolution_m,
                                 const EigenEngineOptions& eigen, const ProgressCallback& progress,
                                 bool* built) {
  const bool hit = engine_ && method_ == method && hand_ && *hand_ == hand &&
                   resolution_m_ == resolution_m && sameEigenOptions(eigen_, eigen);
  if (built) *built = !hit;
  if (hit) return *engine_;
  clear();
  engine_ = makeEngine(method, hand, resolution_m, eigen, progress);
  method_ = method;
  hand_ = hand;
  resolution_m_ = resolution_m;
  eigen_ = eigen;
  return *engine_;
}

void EngineCache::clear() {
  engine_.reset();
  hand_.reset();
}

PipelineResult runPipeline(const HeightMap& map, const HandModel& hand,
                           const PipelineParams& params, ResponseEngine& engine) {
  PipelineResult result;
  auto t0 = Clock::now();

  // Grid search.
  const std::vector<HandState> states =
      makeStateGrid(hand, params.search.width_step_m, params.search.angle_step_rad);
  EvaluationStats stats;
  std::vector<Candidate> candidates =
      evaluateGraspability(map, hand, states, engine, params.search, params.progress, &stats);
  result.levels_searched = stats.levels_searched;
  result.stats = stats;
  result.times.evaluate_s = secondsSince(t0);

  // Coarse-to-fine.
  if (params.refine && !candidates.empty()) {
    candidates =
        refineCandidates(map, hand, candidates, engine, params.search,
                         refineParamsFor(params.search, params.refine_params, params.ranking));
    result.refined = true;
    result.times.refine_s = secondsSince(t0);
  }

  // Fingertips: how deep each grasp goes (they stop above the support and
  // shadow ceilings); centres must lie on a target.
  result.candidates = candidates.size();
  result.dropped_grip =
      assignFingertipInsertion(candidates, map, hand, levelMaskParams(map, hand, params.search));
  result.dropped_centre = dropCentresOffTargets(candidates, map);
  result.dropped_centre += dropOneSidedContact(candidates, map, hand);

  // Ranking with the 3D check.
  result.grasps = detail::rankAndVerify(candidates, map, hand, params.ranking, params.verifier,
                                        result.rejected);
  if (result.refined) {
    // refineCandidates() lists the refined candidates before the coarse ones
    // (the fallback of the 3D check); a coarse grasp that survived the
    // suppression may score higher than a refined one, and ranks say "best
    // first": by score (stable: ties keep the refined-first order).
    std::stable_sort(result.grasps.begin(), result.grasps.end(),
                     [](const Grasp& a, const Grasp& b) { return a.score > b.score; });
    for (std::size_t i = 0; i < result.grasps.size(); ++i)
      result.grasps[i].rank = static_cast<int>(i) + 1;
  }
  result.times.rank_verify_s = secondsSince(t0);
  return result;
}

PipelineResult runPipeline(const HeightMap& map, const HandModel& hand,
                           const PipelineParams& params, EngineCache& engines) {
  auto t0 = Clock::now();
  ResponseEngine& engine =
      engines.get(params.method, hand, map.frame.resolution_m, params.eigen, params.progress);
  const double setup_s = secondsSince(t0);
  PipelineResult result = runPipeline(map, hand, params, engine);
  result.times.engine_setup_s = setup_s;
  return result;
}

}  // namespace graspability
