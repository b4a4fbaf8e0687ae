// Coarse-to-fine refinement (refine.h): refined grasps are at least as good as
// their coarse start and are local maxima over the fine (d, θ) grid, checked
// against an independent full-map G (responses, threshold, cv::GaussianBlur);
// they pass the brute-force 3D check; results do not depend on the thread count.

#include <graspability/method.h>
#include "search/evaluator.h"
#include "ranking/candidates.h"
#include <graspability/ranking/grasp.h>
#include <graspability/scene/height_map_projection.h>
#include "search/refine.h"
#include <graspability/synthetic/synthetic.h>

#include "support/grasp_checks.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Scene {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;
  HeightMap map;
  HandModel hand = HandModel::parallel(0.010, 0.020, 0.020, 0.060, 0.030);
  std::unique_ptr<ResponseEngine> engine;
  SearchParams params;
  std::vector<Candidate> coarse;
};

/// A 0.18 × 0.14 m region of interest of a synthetic bin (small map, fast).
Scene& scene() {
  static Scene* s = [] {
    auto* sc = new Scene;
    sc->cloud = renderScene(makeNamedScene("bin", 3), 3);
    pcl::Indices roi;
    for (std::size_t i = 0; i < sc->cloud->size(); ++i) {
      const auto& p = (*sc->cloud)[i];
      if (std::isfinite(p.x) && std::abs(p.x) < 0.09 && std::abs(p.y) < 0.07)
        roi.push_back(static_cast<pcl::index_t>(i));
    }
    HeightMapParams mp;
    mp.resolution_m = 0.002;
    sc->map = projectHeightMap(*sc->cloud, &roi, mp);
    sc->engine = makeEngine(Method::EigenFit, sc->hand, 0.002);
    sc->params.width_step_m = 0.010;
    sc->params.angle_step_rad = 10 * kDeg;
    sc->params.max_levels = 4;
    sc->params.threads = 2;
    const auto states = makeStateGrid(sc->hand, 0.010, 10 * kDeg);
    sc->coarse = evaluateGraspability(sc->map, sc->hand, states, *sc->engine, sc->params);
    return sc;
  }();
  return *s;
}

RefineParams refineParams(int threads, bool rescore_exact = false) {
  RefineParams rp;
  rp.rescore_exact = rescore_exact;
  rp.max_candidates = 4;
  rp.initial_width_step_m = 0.005;
  rp.initial_angle_step_rad = 5 * kDeg;
  rp.final_width_step_m = 0.001;
  rp.final_angle_step_rad = 1 * kDeg;
  rp.threads = threads;
  return rp;
}

/// Independent full-map G of one state on level `level_m` (the evaluator's recipe).
/// `engine` defaults to the scene's eigen-fit engine.
cv::Mat bruteForceG(const Scene& s, const HandState& state, double level_m,
                    ResponseEngine* engine = nullptr) {
  ResponseEngine& e = engine ? *engine : *s.engine;
  std::vector<LevelMasks> masks{makeLevelMasks(s.map, level_m, s.hand.insertionDepth_m(), e.padPx(),
                                               s.params.unknown_is_obstacle)};
  e.setLevels(masks);
  // The contact bar of SearchParams, written out (half a cell, the area bar, the gap fraction).
  const double res = s.map.frame.resolution_m;
  const float bar =
      static_cast<float>(std::max({0.5, s.params.min_contact_area_m2 / (res * res),
                                   s.params.min_contact_ratio * e.contactArea(state)}));
  cv::Mat b;
  e.responses(state, [&](int, const cv::Mat& t, const cv::Mat& c) {
    b = (t >= bar) & (c <= static_cast<float>(s.params.collision_tolerance_cells));
  });
  cv::Mat bf, g;
  b.convertTo(bf, CV_32F, 1.0 / 255.0);
  const double sigma = smoothingSigma_m(s.params, s.hand) / s.map.frame.resolution_m;
  const int half = std::max(1, static_cast<int>(std::ceil(3.0 * sigma)));
  cv::GaussianBlur(bf, g, cv::Size(2 * half + 1, 2 * half + 1), sigma, sigma,
                   cv::BORDER_CONSTANT | cv::BORDER_ISOLATED);
  return g;
}

std::vector<Candidate> refinedOnly(const std::vector<Candidate>& all) {
  std::vector<Candidate> out;
  for (const auto& c : all)
    if (c.state_index == -1) out.push_back(c);
  return out;
}

TEST(Refine, CoarsePassFindsCandidates) {
  ASSERT_FALSE(scene().coarse.empty());
  EXPECT_GT(scene().coarse.front().score, 0.05);
}

TEST(Refine, RefinedAreAtLeastAsGoodAsTheirStartAndLocallyOptimal) {
  Scene& s = scene();
  ASSERT_FALSE(s.coarse.empty());
  const auto all = refineCandidates(s.map, s.hand, s.coarse, *s.engine, s.params, refineParams(2));
  const auto refined = refinedOnly(all);
  ASSERT_FALSE(refined.empty());
  const double period = s.hand.symmetryPeriod_rad();
  const double nms_cells = 0.5 * s.hand.openingMin_m() / s.map.frame.resolution_m;
  for (const Candidate& r : refined) {
    // The strongest coarse candidate of that level near it was its start (or weaker).
    double best_coarse = 0;
    for (const Candidate& c : s.coarse) {
      if (c.level_index == r.level_index &&
          std::hypot(c.col - r.col, c.row - r.row) < 0.5 * nms_cells)
        best_coarse = std::max(best_coarse, c.score);
    }
    EXPECT_GE(r.score, best_coarse - 1e-5);
    // Local optimality on the 1 mm / 1° grid, against the independent full-map G:
    // no neighbouring state beats it at the cell centres around the refined centre.
    for (int dd = -1; dd <= 1; ++dd) {
      for (int da = -1; da <= 1; ++da) {
        HandState n{std::clamp(r.state.opening_width_m + dd * 0.001, s.hand.openingMin_m(),
                               s.hand.openingMax_m()),
                    std::fmod(r.state.angle_rad + da * kDeg + period, period)};
        const cv::Mat g = bruteForceG(s, n, r.level_m);
        const int cc = static_cast<int>(std::floor(r.col)),
                  rr = static_cast<int>(std::floor(r.row));
        for (int y = rr - 1; y <= rr + 1; ++y) {
          for (int x = cc - 1; x <= cc + 1; ++x) {
            if (x < 0 || y < 0 || x >= g.cols || y >= g.rows) continue;
            EXPECT_LE(g.at<float>(y, x), r.score + 1e-4)
                << "state (" << n.opening_width_m << ", " << n.angle_rad << ") at cell " << x << ","
                << y;
          }
        }
      }
    }
  }
}

TEST(Refine, GraspabilityAtCellCentreMatchesFullMapG) {
  Scene& s = scene();
  ASSERT_FALSE(s.coarse.empty());
  const Candidate& c = s.coarse.front();
  const cv::Mat g = bruteForceG(s, c.state, c.level_m);  // leaves that level in the engine
  const int cc = static_cast<int>(std::floor(c.col)), rr = static_cast<int>(std::floor(c.row));
  EXPECT_NEAR(graspabilityAt(s.map, s.hand, *s.engine, s.params, 0, c.state, c.col, c.row),
              g.at<float>(rr, cc), 1e-5);
  EXPECT_NEAR(g.at<float>(rr, cc), c.score, 1e-5);
  // A few cells away too.
  EXPECT_NEAR(graspabilityAt(s.map, s.hand, *s.engine, s.params, 0, c.state, c.col + 3, c.row - 2),
              g.at<float>(rr - 2, cc + 3), 1e-5);
}

TEST(Refine, BestRefinedGraspIsCollisionFreeAgainstThePoints) {
  Scene& s = scene();
  const auto all = refineCandidates(s.map, s.hand, s.coarse, *s.engine, s.params, refineParams(2));
  const auto refined = refinedOnly(all);
  ASSERT_FALSE(refined.empty());
  int free_count = 0;
  for (const Candidate& r : refined) {
    const Grasp g = backProject(r, s.map, s.hand);
    const test::PointCheck check = test::bruteForceCheck(*s.cloud, g, s.hand);
    free_count += check.finger_points == 0 ? 1 : 0;
    if (&r == &refined.front()) {
      EXPECT_EQ(check.finger_points, 0) << "best refined grasp hits points";
      EXPECT_GT(check.gap_points, 0) << "best refined grasp holds nothing";
    }
  }
  EXPECT_GE(free_count, static_cast<int>(refined.size()) / 2);
}

TEST(Refine, ResultDoesNotDependOnThreadCount) {
  Scene& s = scene();
  const auto one = refineCandidates(s.map, s.hand, s.coarse, *s.engine, s.params, refineParams(1));
  const auto two = refineCandidates(s.map, s.hand, s.coarse, *s.engine, s.params, refineParams(2));
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].col, two[i].col);
    EXPECT_EQ(one[i].row, two[i].row);
    EXPECT_EQ(one[i].score, two[i].score);
    EXPECT_EQ(one[i].state.opening_width_m, two[i].state.opening_width_m);
    EXPECT_EQ(one[i].state.angle_rad, two[i].state.angle_rad);
  }
}

/// An engine that forwards to another but takes `levels` levels per batch.
class SmallBatchEngine final : public ResponseEngine {
 public:
  SmallBatchEngine(ResponseEngine& inner, int levels) : inner_(inner), levels_(levels) {}
  std::string name() const override { return "small-batch(" + inner_.name() + ")"; }
  int padPx() const override { return inner_.padPx(); }
  int levelBatchSize() const override { return levels_; }
  void setLevels(const std::vector<LevelMasks>& levels) override {
    if (static_cast<int>(levels.size()) > levels_)
      throw std::logic_error("batch larger than asked for");
    inner_.setLevels(levels);
  }
  void responses(
      const HandState& state,
      const std::function<void(int, const cv::Mat&, const cv::Mat&)>& sink) const override {
    inner_.responses(state, sink);
  }
  void windowGraspable(const HandState& state, int level_in_batch, const cv::Rect& window,
                       float contact_bar, float collision_tolerance, cv::Mat& b) const override {
    inner_.windowGraspable(state, level_in_batch, window, contact_bar, collision_tolerance, b);
  }
  double contactArea(const HandState& state) const override { return inner_.contactArea(state); }
  double resolution_m() const override { return inner_.resolution_m(); }

 private:
  ResponseEngine& inner_;
  int levels_;
};

bool sameCandidate(const Candidate& a, const Candidate& b) {
  return a.level_index == b.level_index && a.col == b.col && a.row == b.row && a.score == b.score &&
         a.state.opening_width_m == b.state.opening_width_m &&
         a.state.angle_rad == b.state.angle_rad;
}

// The refinement sets its candidates' levels in batches (levelBatchSize()) and
// refines a batch's candidates side by side: each comes out as if it had been
// refined alone (one level set), whatever the batches and the thread count,
// for the eigen engine with the exact polish and for the box-sum engine, with
// their own batch sizes and with batches of 2 levels.
TEST(Refine, CandidatesOfSeveralLevelsRefineAsEachAlone) {
  Scene& s = scene();
  // Coarse candidates on 12 levels; the best of each level that lies apart
  // from those picked before (20 mm: suppressNonMaxima() keeps them all).
  SearchParams deep = s.params;
  deep.max_levels = 12;
  const auto coarse =
      evaluateGraspability(s.map, s.hand, makeStateGrid(s.hand, 0.010, 10 * kDeg), *s.engine, deep);
  std::vector<Candidate> picked;
  for (const Candidate& c : coarse) {
    if (std::none_of(picked.begin(), picked.end(), [&](const Candidate& p) {
          return p.level_index == c.level_index ||
                 std::hypot(p.col - c.col, p.row - c.row) * c.resolution_m < 0.020;
        }))
      picked.push_back(c);
  }
  ASSERT_GE(picked.size(), 3u);
  auto box = makeEngine(Method::Exact, s.hand, 0.002);
  ASSERT_EQ(box->name(), "exact-box");
  SmallBatchEngine eigen_by_2(*s.engine, 2), box_by_2(*box, 2);
  for (ResponseEngine* engine :
       {static_cast<ResponseEngine*>(s.engine.get()), box.get(),
        static_cast<ResponseEngine*>(&eigen_by_2), static_cast<ResponseEngine*>(&box_by_2)}) {
    RefineParams rp = refineParams(2, true);
    rp.max_candidates = static_cast<int>(picked.size());
    const auto together = refinedOnly(refineCandidates(s.map, s.hand, picked, *engine, deep, rp));
    rp.threads = 1;
    const auto one_thread = refinedOnly(refineCandidates(s.map, s.hand, picked, *engine, deep, rp));
    std::vector<Candidate> alone;
    for (const Candidate& c : picked) {
      for (const Candidate& r :
           refinedOnly(refineCandidates(s.map, s.hand, {c}, *engine, deep, rp)))
        alone.push_back(r);
    }
    ASSERT_EQ(together.size(), alone.size()) << engine->name();
    ASSERT_EQ(together.size(), one_thread.size()) << engine->name();
    std::vector<int> levels;
    std::vector<char> matched(alone.size(), 0);
    for (std::size_t i = 0; i < together.size(); ++i) {
      const Candidate& r = together[i];
      EXPECT_TRUE(sameCandidate(r, one_thread[i]))
          << engine->name() << ": candidate " << i << " differs between 2 threads and 1";
      if (std::find(levels.begin(), levels.end(), r.level_index) == levels.end())
        levels.push_back(r.level_index);
      bool found = false;
      for (std::size_t k = 0; k < alone.size() && !found; ++k) {
        if (matched[k] || !sameCandidate(alone[k], r)) continue;
        matched[k] = 1;
        found = true;
      }
      EXPECT_TRUE(found) << engine->name() << ": refined candidate at level " << r.level_index
                         << " (" << r.col << ", " << r.row << "), score " << r.score
                         << " differs from the same candidate refined alone";
    }
    EXPECT_GE(levels.size(), 3u) << engine->name();  // so batches of 2 levels are crossed
  }
}

TEST(Refine, RefinedFirstThenAllCoarseCandidatesEachSortedByScore) {
  Scene& s = scene();
  for (bool rescore : {false, true}) {
    const auto all =
        refineCandidates(s.map, s.hand, s.coarse, *s.engine, s.params, refineParams(2, rescore));
    const std::size_t n_refined = refinedOnly(all).size();
    ASSERT_GT(n_refined, 0u);
    EXPECT_EQ(all.size(), s.coarse.size() + n_refined);
    for (std::size_t i = 0; i < all.size(); ++i) {
      EXPECT_EQ(all[i].state_index == -1, i < n_refined) << "candidate " << i;
      if (i > 0 && i != n_refined) {
        EXPECT_GE(all[i - 1].score, all[i].score);
      }
    }
  }
}

// With the exact polish the refined scores are the exact engine's G at the
// refined state and centre, that centre is the best cell centre within the
// search radius, and no 1 mm / 1° neighbour state beats it, all on an
// independent full-map exact G.
TEST(Refine, ExactRescoringGivesTheExactEnginesG) {
  Scene& s = scene();
  const auto all =
      refineCandidates(s.map, s.hand, s.coarse, *s.engine, s.params, refineParams(2, true));
  const auto refined = refinedOnly(all);
  ASSERT_FALSE(refined.empty());
  auto exact = makeExactEngine(s.hand, s.map.frame.resolution_m);
  const int radius = refineParams(2).position_radius_cells;
  for (const Candidate& r : refined) {
    EXPECT_GE(r.score, s.params.min_score);
    const cv::Mat g = bruteForceG(s, r.state, r.level_m, exact.get());  // leaves the level set
    EXPECT_NEAR(graspabilityAt(s.map, s.hand, *exact, s.params, 0, r.state, r.col, r.row), r.score,
                1e-9);
    const int cc = static_cast<int>(std::floor(r.col)), rr = static_cast<int>(std::floor(r.row));
    for (int y = rr - radius + 1; y <= rr + radius - 1; ++y) {
      for (int x = cc - radius + 1; x <= cc + radius - 1; ++x) {
        if (x < 0 || y < 0 || x >= g.cols || y >= g.rows) continue;
        EXPECT_LE(g.at<float>(y, x), r.score + 1e-5) << "cell " << x << "," << y;
      }
    }
  }
  // Local optimality of the exact polish on the 1 mm / 1° steps.
  const double period = s.hand.symmetryPeriod_rad();
  for (const Candidate& r : refined) {
    const int cc = static_cast<int>(std::floor(r.col)), rr = static_cast<int>(std::floor(r.row));
    for (int dd = -1; dd <= 1; ++dd) {
      for (int da = -1; da <= 1; ++da) {
        const HandState n{std::clamp(r.state.opening_width_m + dd * 0.001, s.hand.openingMin_m(),
                                     s.hand.openingMax_m()),
                          std::fmod(r.state.angle_rad + da * kDeg + period, period)};
        const cv::Mat g = bruteForceG(s, n, r.level_m, exact.get());
        for (int y = rr - 1; y <= rr + 1; ++y) {
          for (int x = cc - 1; x <= cc + 1; ++x) {
            if (x < 0 || y < 0 || x >= g.cols || y >= g.rows) continue;
            EXPECT_LE(g.at<float>(y, x), r.score + 1e-5)
                << "state (" << n.opening_width_m << ", " << n.angle_rad << ") at cell " << x << ","
                << y;
          }
        }
      }
    }
  }
  // Thread count does not matter for the re-scored result either.
  const auto one =
      refineCandidates(s.map, s.hand, s.coarse, *s.engine, s.params, refineParams(1, true));
  ASSERT_EQ(one.size(), all.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].score, all[i].score);
    EXPECT_EQ(one[i].col, all[i].col);
    EXPECT_EQ(one[i].row, all[i].row);
  }
}

TEST(Refine, EmptyInputGivesEmptyOutput) {
  Scene& s = scene();
  EXPECT_TRUE(refineCandidates(s.map, s.hand, {}, *s.engine, s.params, refineParams(1)).empty());
}

TEST(Refine, BadParametersThrow) {
  Scene& s = scene();
  auto expectThrow = [&](RefineParams rp, const char* field) {
    try {
      refineCandidates(s.map, s.hand, s.coarse, *s.engine, s.params, rp);
      ADD_FAILURE() << "no exception for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  RefineParams rp = refineParams(1);
  rp.max_candidates = -1;
  expectThrow(rp, "max_candidates");
  rp = refineParams(1);
  rp.final_width_step_m = 0;
  expectThrow(rp, "final_width_step_m");
  rp = refineParams(1);
  rp.initial_angle_step_rad = NAN;
  expectThrow(rp, "initial_angle_step_rad");
  rp = refineParams(1);
  rp.subcell_step_cells = 0.75;
  expectThrow(rp, "subcell_step_cells");
  rp = refineParams(1);
  rp.position_radius_cells = -1;
  expectThrow(rp, "position_radius_cells");
  rp = refineParams(1);
  rp.threads = -2;
  expectThrow(rp, "threads");
  rp = refineParams(1);
  rp.max_moves_per_step = 0;
  expectThrow(rp, "max_moves_per_step");
}

TEST(Refine, EngineOfAnotherResolutionThrows) {
  Scene& s = scene();
  auto other = makeExactEngine(s.hand, 0.004);
  EXPECT_THROW(refineCandidates(s.map, s.hand, s.coarse, *other, s.params, refineParams(1)),
               std::invalid_argument);
  EXPECT_THROW(graspabilityAt(s.map, s.hand, *other, s.params, 0, HandState{0.03, 0}, 10, 10),
               std::invalid_argument);
}

TEST(Refine, NonFiniteCentreThrows) {
  Scene& s = scene();
  EXPECT_THROW(graspabilityAt(s.map, s.hand, *s.engine, s.params, 0, HandState{0.03, 0}, NAN, 10),
               std::invalid_argument);
}

/// Forwards to another engine but keeps ResponseEngine's default windowResponses().
class DefaultWindowEngine final : public ResponseEngine {
 public:
  explicit DefaultWindowEngine(ResponseEngine& inner) : inner_(inner) {}
  std::string name() const override { return "default-window(" + inner_.name() + ")"; }
  int padPx() const override { return inner_.padPx(); }
  void setLevels(const std::vector<LevelMasks>& levels) override { inner_.setLevels(levels); }
  void responses(
      const HandState& state,
      const std::function<void(int, const cv::Mat&, const cv::Mat&)>& sink) const override {
    inner_.responses(state, sink);
  }
  double contactArea(const HandState& state) const override { return inner_.contactArea(state); }
  double resolution_m() const override { return inner_.resolution_m(); }

 private:
  ResponseEngine& inner_;
};

// The grid's G and the refinement's are the same sums: with the same B (an
// engine whose windows crop its full-map responses, so both see the same T
// and C), every grid candidate's score is graspabilityAt() at its cell centre
// rounded to float, bit for bit, on every level and state that has a peak.
TEST(Refine, GridScoresAreGraspabilityAtTheirCellCentres) {
  Scene& s = scene();
  auto exact = makeExactEngine(s.hand, 0.002);
  DefaultWindowEngine engine(*exact);
  SearchParams p = s.params;
  p.max_peaks_per_map = 3;
  const auto states = makeStateGrid(s.hand, 0.010, 20 * kDeg);
  const std::vector<Candidate> grid = evaluateGraspability(s.map, s.hand, states, engine, p);
  ASSERT_GT(grid.size(), 10u);
  const LevelMaskParams mask_params = levelMaskParams(s.map, s.hand, p);
  std::size_t checked = 0;
  std::vector<int> levels_seen;
  for (const Candidate& c : grid) {
    engine.setLevels({makeLevelMasks(s.map, c.level_m, engine.padPx(), mask_params)});
    const double at = graspabilityAt(s.map, s.hand, engine, p, 0, c.state, c.col, c.row);
    EXPECT_EQ(c.score, static_cast<float>(at)) << "state " << c.state_index << " level "
                                               << c.level_index << " at " << c.col << ", " << c.row;
    ++checked;
    if (std::find(levels_seen.begin(), levels_seen.end(), c.level_index) == levels_seen.end())
      levels_seen.push_back(c.level_index);
  }
  EXPECT_GE(levels_seen.size(), 2u);  // several levels' maps, not one
  EXPECT_EQ(checked, grid.size());
}

// The default windowResponses() crops responses(); the exact engine's own
// (filter2D on the window) agrees with the full-map FFT up to float rounding.
TEST(Refine, WindowResponsesMatchFullResponses) {
  Scene& s = scene();
  auto exact = makeExactEngine(s.hand, 0.002);
  DefaultWindowEngine by_default(*exact);
  std::vector<LevelMasks> masks{makeLevelMasks(s.map, s.coarse.front().level_m,
                                               s.hand.insertionDepth_m(), exact->padPx(), true)};
  exact->setLevels(masks);
  for (const HandState st : {HandState{0.037, 0.3}, HandState{0.06, 2.0}}) {
    cv::Mat t_full, c_full;
    exact->responses(st, [&](int, const cv::Mat& t, const cv::Mat& c) {
      t.copyTo(t_full);
      c.copyTo(c_full);
    });
    ASSERT_GT(cv::norm(t_full, cv::NORM_INF), 1.0);  // the level touches the parts
    for (const cv::Rect win : {cv::Rect(5, 7, 20, 11), cv::Rect(0, 0, t_full.cols, t_full.rows),
                               cv::Rect(t_full.cols - 9, t_full.rows - 4, 9, 4)}) {
      cv::Mat t, c;
      by_default.windowResponses(st, 0, win, t, c);
      EXPECT_EQ(cv::norm(t, t_full(win), cv::NORM_INF), 0.0);
      EXPECT_EQ(cv::norm(c, c_full(win), cv::NORM_INF), 0.0);
      exact->windowResponses(st, 0, win, t, c);
      ASSERT_EQ(t.size(), win.size());
      EXPECT_LT(cv::norm(t, t_full(win), cv::NORM_INF), 1e-3);
      EXPECT_LT(cv::norm(c, c_full(win), cv::NORM_INF), 1e-3);
    }
  }
  const HandState st{0.037, 0.3};
  const cv::Rect win(5, 7, 20, 11);
  cv::Mat t, c;
  for (const ResponseEngine* e : {static_cast<const ResponseEngine*>(exact.get()),
                                  static_cast<const ResponseEngine*>(&by_default)}) {
    EXPECT_THROW(e->windowResponses(st, 1, win, t, c), std::invalid_argument) << e->name();
    EXPECT_THROW(e->windowResponses(st, 0, cv::Rect(0, 0, 100000, 5), t, c), std::invalid_argument)
        << e->name();
    EXPECT_THROW(e->windowResponses(st, 0, cv::Rect(-1, 0, 5, 5), t, c), std::invalid_argument)
        << e->name();
  }
}

}  // namespace
}  // namespace graspability
