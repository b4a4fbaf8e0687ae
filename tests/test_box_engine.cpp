// Tests of the box-sum exact engine (makeBoxEngine, search/exact_engine.h):
// which hands it takes, its responses off the axes against a brute-force
// integral of the masks over the hand's rectangles, its level batches, and
// the search it drives (method "exact"); and of what the two exact engines
// share (TemplateEngine: the template cache of windows and contact areas).
// The checks every engine passes (responses against the exact ones, B against
// the binarised responses, windows, threads) are test_engines.cpp's.

#include <graspability/method.h>
#include "search/evaluator.h"
#include "search/exact_engine.h"
#include <graspability/hand/hand_model.h>
#include <graspability/templates/template_bank.h>

#include "detail/thread_pool.h"
#include "search/scoring.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <system_error>
#include <vector>

namespace g = graspability;

namespace {

g::HandModel parallelHand() { return g::HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03); }

/// Floor at 0 with random blocks (heights 2–7 cm); seed-determined.
g::HeightMap blocksMap(double res, int rows, int cols, unsigned seed) {
  g::HeightMap map;
  map.frame.resolution_m = res;
  map.height_m = cv::Mat(rows, cols, CV_32F, cv::Scalar(0));
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> ur(0, rows - 1), uc(0, cols - 1), us(3, 14);
  std::uniform_real_distribution<float> uh(0.02f, 0.07f);
  for (int k = 0; k < 10; ++k) {
    const cv::Rect r(uc(rng), ur(rng), us(rng), us(rng));
    map.height_m(r & cv::Rect(0, 0, cols, rows)).setTo(uh(rng));
  }
  return map;
}

struct Maps {
  cv::Mat t, c;
};

/// T and C of one state on a one-level batch.
Maps responsesOf(g::ResponseEngine& engine, const g::HeightMap& map, double level_m,
                 const g::HandState& state) {
  const g::HandModel hand = parallelHand();
  engine.setLevels(
      {g::makeLevelMasks(map, level_m, hand.insertionDepth_m(), engine.padPx(), true)});
  Maps out;
  engine.responses(state, [&](int, const cv::Mat& t, const cv::Mat& c) {
    out.t = t.clone();
    out.c = c.clone();
  });
  return out;
}

/// Σ_t H(t) O(p + t) at map cell (row, col) by direct summation: the exact
/// integral of the piecewise-constant mask over the state's polygons, H being
/// their exact area coverage (TemplateBank).
double bruteSum(const cv::Mat& padded_mask, const cv::Mat& tmpl, int row, int col) {
  double sum = 0;
  for (int i = 0; i < tmpl.rows; ++i) {
    for (int j = 0; j < tmpl.cols; ++j)
      sum += static_cast<double>(tmpl.at<float>(i, j)) * padded_mask.at<float>(row + i, col + j);
  }
  return sum;
}

}  // namespace

TEST(BoxEngine, TakesTwoFacingRectangularFingersOnly) {
  EXPECT_TRUE(g::supportsBoxEngine(parallelHand()));
  EXPECT_TRUE(g::supportsBoxEngine(g::defaultParallelHand()));
  const g::HandModel three = g::HandModel::threeFinger(0.01, 0.015, 0.02, 0.06, 0.03);
  EXPECT_FALSE(g::supportsBoxEngine(three));
  EXPECT_THROW(g::makeBoxEngine(three, 0.004), std::invalid_argument);
  // Fingers of a non-rectangular cross-section: the FFT engine's job.
  g::Finger wedge;
  wedge.direction_rad = 0;
  wedge.polygon_m = {{0, -0.01}, {0.01, -0.005}, {0.01, 0.005}, {0, 0.01}};
  wedge.contact_breadth_m = 0.02;
  g::Finger other = wedge;
  other.direction_rad = M_PI;
  const g::HandModel wedges = g::HandModel::polygon({wedge, other}, 0.02, 0.06, 0.03, M_PI);
  EXPECT_FALSE(g::supportsBoxEngine(wedges));
  // Method "exact" picks the fastest exact engine for the hand; "exact-fft" always the FFT one.
  EXPECT_EQ(g::makeEngine(g::Method::Exact, parallelHand(), 0.004)->name(), "exact-box");
  EXPECT_EQ(g::makeEngine(g::Method::Exact, three, 0.004)->name(), "exact");
  EXPECT_EQ(g::makeEngine(g::Method::ExactFft, parallelHand(), 0.004)->name(), "exact");
  EXPECT_TRUE(g::isExactEngine(*g::makeBoxEngine(parallelHand(), 0.004)));
  EXPECT_EQ(g::methodFromString("exact-fft"), g::Method::ExactFft);
}

// At other angles the masks are resampled onto the turned grid (nearest cell):
// both engines are checked against a brute-force integral of the masks over
// the state's rectangles. The FFT engine's area-coverage templates are exact;
// the box sums differ by the resampling, a fraction of the rectangles'
// perimeter in cells.
TEST(BoxEngine, AgreesWithABruteForceIntegralWithinTheRasterisationDifference) {
  const double res = 0.004;
  const g::HandModel hand = parallelHand();
  const g::HeightMap map = blocksMap(res, 40, 56, 11);
  const auto box = g::makeBoxEngine(hand, res);
  const auto fft = g::makeExactEngine(hand, res);
  const int pad = box->padPx();
  const g::LevelMasks masks = g::makeLevelMasks(map, 0.05, hand.insertionDepth_m(), pad, true);
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> ur(0, map.height_m.rows - 1), uc(0, map.height_m.cols - 1);
  double worst_fft = 0, worst_box_t = 0, worst_box_c = 0, sum_box = 0;
  int n = 0;
  for (double angle : {0.3, 0.7854, 1.2, 2.5}) {
    for (double width : {0.025, 0.05}) {
      const g::HandState s{width, angle};
      const Maps a = responsesOf(*box, map, 0.05, s);
      const Maps b = responsesOf(*fft, map, 0.05, s);
      const g::TemplatePair tmpl = g::TemplateBank(hand, res).render(s);
      // Perimeter of the rectangles in cells: the bound of the resampling error.
      const double perim_t = 2 * (width + hand.fingerBreadth_m()) / res;
      const double perim_c = 4 * (hand.fingerWidth_m() + hand.fingerBreadth_m()) / res;
      for (int k = 0; k < 12; ++k) {
        const int r = ur(rng), c = uc(rng);
        const double t_true = bruteSum(masks.contact, tmpl.contact, r, c);
        const double c_true = bruteSum(masks.collision, tmpl.collision, r, c);
        worst_fft = std::max({worst_fft, std::abs(b.t.at<float>(r, c) - t_true),
                              std::abs(b.c.at<float>(r, c) - c_true)});
        worst_box_t = std::max(worst_box_t, std::abs(a.t.at<float>(r, c) - t_true) / perim_t);
        worst_box_c = std::max(worst_box_c, std::abs(a.c.at<float>(r, c) - c_true) / perim_c);
        sum_box += std::abs(a.t.at<float>(r, c) - t_true);
        ++n;
      }
    }
  }
  std::printf(
      "[ report ] |FFT - brute| max %.4f cells; |box - brute| max %.3f (T), %.3f (C) "
      "of the perimeter, mean %.3f cells (T)\n",
      worst_fft, worst_box_t, worst_box_c, sum_box / n);
  EXPECT_LT(worst_fft, 2e-3);  // float FFT rounding
  EXPECT_LT(worst_box_t, 0.15);
  EXPECT_LT(worst_box_c, 0.15);
  EXPECT_GT(n, 0);
}

// The search with the box engine finds the FFT engine's grasp on a box on a
// floor (the rasterisation difference moves the best cell by at most one),
// and its candidates do not depend on the thread count.
TEST(BoxEngine, SearchFindsTheFftEnginesGraspOnABox) {
  const double res = 0.002;
  const g::HandModel hand = parallelHand();
  g::HeightMap map;
  map.frame.resolution_m = res;
  map.height_m = cv::Mat(90, 110, CV_32F, cv::Scalar(0));
  map.height_m(cv::Rect(40, 30, 20, 30)).setTo(0.05);  // 40 × 60 mm box, 50 mm high
  const std::vector<g::HandState> states = g::makeStateGrid(hand, 0.005, M_PI / 18);
  g::SearchParams params;
  params.level_step_m = 0.01;
  const auto box = g::makeEngine(g::Method::Exact, hand, res);
  const auto fft = g::makeEngine(g::Method::ExactFft, hand, res);
  params.threads = 1;
  const auto a = g::evaluateGraspability(map, hand, states, *box, params);
  const auto b = g::evaluateGraspability(map, hand, states, *fft, params);
  params.threads = 2;
  const auto a2 = g::evaluateGraspability(map, hand, states, *box, params);
  ASSERT_FALSE(a.empty());
  ASSERT_FALSE(b.empty());
  EXPECT_NEAR(a.front().score, b.front().score, 0.05);
  EXPECT_LE(std::hypot(a.front().col - b.front().col, a.front().row - b.front().row), 1.5);
  EXPECT_NEAR(a.front().state.opening_width_m, b.front().state.opening_width_m, 0.0051);
  EXPECT_NEAR(std::remainder(a.front().state.angle_rad - b.front().state.angle_rad, M_PI), 0.0,
              0.18);
  ASSERT_EQ(a.size(), a2.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].score, a2[i].score);
    EXPECT_EQ(a[i].col, a2[i].col);
    EXPECT_EQ(a[i].state_index, a2[i].state_index);
  }
}

// The box engine's level batches: up to 32 levels while their masks take
// 64 MB (10 bytes per level and padded cell), never fewer than 12, and the
// levels split into batches as equal as their count allows.
TEST(LevelBatches, BoxBatchesFollowTheMemoryAndAreEven) {
  namespace d = g::detail;
  EXPECT_EQ(d::boxLevelBatch(0.15e6), 32);  // a PhoXi bin at 2 mm
  EXPECT_EQ(d::boxLevelBatch(0.25e6), 26);  // 64 MiB / 2.5 MB
  EXPECT_EQ(d::boxLevelBatch(1e6), 12);
  EXPECT_EQ(d::boxLevelBatch(1e12), 12);
  EXPECT_EQ(d::boxLevelBatch(0.0), 32);
  EXPECT_EQ(d::levelsPerBatch(41, 32), 21);  // 21 + 20, not 32 + 9
  EXPECT_EQ(d::levelsPerBatch(32, 32), 32);
  EXPECT_EQ(d::levelsPerBatch(33, 32), 17);
  EXPECT_EQ(d::levelsPerBatch(65, 32), 22);
  EXPECT_EQ(d::levelsPerBatch(5, 32), 5);
  EXPECT_EQ(d::levelsPerBatch(0, 32), 1);
  EXPECT_EQ(d::levelsPerBatch(7, 0), 1);
  const g::HandModel hand = g::defaultParallelHand();
  const auto box = g::makeBoxEngine(hand, 0.002);
  EXPECT_EQ(box->levelBatchSizeFor(0.15e6), 32);
  EXPECT_EQ(box->levelBatchSizeFor(1e6), 12);
  const auto fft = g::makeExactEngine(hand, 0.002);
  EXPECT_EQ(fft->levelBatchSizeFor(0.15e6), fft->levelBatchSize());
}

// A setLevels() that fails part way (here: its worker thread cannot start)
// leaves the engine holding no batch, not half of one; the same call then
// succeeds.
TEST(ExactEngines, BoxSetLevelsThatFailsHoldsNoBatch) {
  const double res = 0.004;
  const g::HeightMap map = blocksMap(res, 60, 80, 7);
  const g::HandModel hand = g::defaultParallelHand();
  const auto box = g::makeBoxEngine(hand, res);
  std::vector<g::LevelMasks> masks;
  for (double level : {0.02, 0.045, 0.066})
    masks.push_back(g::makeLevelMasks(map, level, hand.insertionDepth_m(), box->padPx(), true));
  box->setThreads(2);
  const g::HandState state{0.04, 0.3};
  const cv::Rect window(10, 10, 5, 5);
  cv::Mat t, c;
  {
    g::detail::ThreadPoolHooks hooks;
    hooks.before_start = [](int) {
      throw std::system_error(std::make_error_code(std::errc::resource_unavailable_try_again),
                              "simulated");
    };
    const g::detail::ThreadPoolHooks previous = g::detail::setThreadPoolHooks(hooks);
    EXPECT_THROW(box->setLevels(masks), std::runtime_error);
    g::detail::setThreadPoolHooks(previous);
  }
  EXPECT_THROW(box->windowResponses(state, 0, window, t, c), std::invalid_argument);
  box->setLevels(masks);
  EXPECT_NO_THROW(box->windowResponses(state, 0, window, t, c));
  EXPECT_EQ(t.size(), window.size());
}

// The exact engines keep each thread's last rendered templates (the
// refinement asks for a state's contact area, then its windows): engines of
// other hands used in turn on the same state, and an engine made where a
// destroyed one was, each get their own hand's templates.
TEST(ExactEngines, WindowsAndContactAreasUseTheirOwnEnginesTemplates) {
  const double res = 0.004;
  const g::HeightMap map = blocksMap(res, 40, 52, 5);
  const g::HandModel narrow = parallelHand();
  const g::HandModel wide = g::HandModel::parallel(0.016, 0.03, 0.02, 0.06, 0.03);
  const g::HandState st{0.037, 0.3};
  const cv::Rect win(3, 5, 17, 9);
  auto check = [&](g::ResponseEngine& engine, const g::HandModel& hand) {
    const g::LevelMasks level =
        g::makeLevelMasks(map, 0.03, hand.insertionDepth_m(), engine.padPx(), true);
    engine.setLevels({level});
    const g::TemplatePair tmpl = g::TemplateBank(hand, res).render(st);
    EXPECT_EQ(engine.contactArea(st), cv::sum(tmpl.contact)[0]);
    cv::Mat t, c;
    engine.windowResponses(st, 0, win, t, c);
    double worst = 0;
    for (int i = 0; i < win.height; ++i) {
      for (int j = 0; j < win.width; ++j) {
        worst = std::max(worst, std::abs(t.at<float>(i, j) - bruteSum(level.contact, tmpl.contact,
                                                                      win.y + i, win.x + j)));
        worst =
            std::max(worst, std::abs(c.at<float>(i, j) - bruteSum(level.collision, tmpl.collision,
                                                                  win.y + i, win.x + j)));
      }
    }
    EXPECT_LT(worst, 1e-3);
  };
  // The two hands' templates differ on this state: a mix-up would show.
  ASSERT_NE(cv::sum(g::TemplateBank(narrow, res).render(st).contact)[0],
            cv::sum(g::TemplateBank(wide, res).render(st).contact)[0]);
  for (bool box : {true, false}) {
    SCOPED_TRACE(box ? "box" : "fft");
    auto make = [&](const g::HandModel& h) {
      return box ? g::makeBoxEngine(h, res) : g::makeExactEngine(h, res);
    };
    auto a = make(narrow);
    auto b = make(wide);
    for (int round = 0; round < 2; ++round) {
      check(*a, narrow);
      check(*b, wide);
    }
    for (int round = 0; round < 3; ++round) {  // made and destroyed in turn: addresses reused
      a.reset();
      a = make(round % 2 ? narrow : wide);
      check(*a, round % 2 ? narrow : wide);
    }
  }
}
