// Tests of the box-sum exact engine (makeBoxEngine, search/exact_engine.h):
// which hands it takes, its responses against the FFT engine and against a
// brute-force integral of the masks over the hand's rectangles, thread
// independence, and the search it drives (method "exact").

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
#include <limits>
#include <memory>
#include <random>
#include <system_error>
#include <thread>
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

/// The exact engines on which the window and graspable-batch tests run: the
/// box engine and the FFT engine for the parallel hand, the FFT engine for the
/// three-finger hand (whose templates are no rectangles).
struct EngineCase {
  g::HandModel hand;
  std::unique_ptr<g::ResponseEngine> engine;
};
std::vector<EngineCase> exactEngineCases(double res) {
  const g::HandModel three = g::HandModel::threeFinger(0.01, 0.015, 0.02, 0.06, 0.03);
  std::vector<EngineCase> cases;
  cases.push_back({parallelHand(), g::makeBoxEngine(parallelHand(), res)});
  cases.push_back({parallelHand(), g::makeExactEngine(parallelHand(), res)});
  cases.push_back({three, g::makeExactEngine(three, res)});
  return cases;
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

// At multiples of 90° the turned grid is the map's grid: no resampling, so the
// box sums equal the FFT engine's correlation (float rounding only).
TEST(BoxEngine, EqualsTheFftEngineAtRightAngles) {
  const double res = 0.004;
  const g::HandModel hand = parallelHand();
  const g::HeightMap map = blocksMap(res, 50, 70, 3);
  const auto box = g::makeBoxEngine(hand, res);
  const auto fft = g::makeExactEngine(hand, res);
  for (double angle : {0.0, M_PI / 2, M_PI, 3 * M_PI / 2}) {
    for (double width : {0.02, 0.033, 0.047, 0.06}) {
      const g::HandState s{width, angle};
      const Maps a = responsesOf(*box, map, 0.03, s);
      const Maps b = responsesOf(*fft, map, 0.03, s);
      EXPECT_LT(cv::norm(a.t, b.t, cv::NORM_INF), 2e-3) << "d = " << width << ", θ = " << angle;
      EXPECT_LT(cv::norm(a.c, b.c, cv::NORM_INF), 2e-3) << "d = " << width << ", θ = " << angle;
    }
  }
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

TEST(BoxEngine, BatchesFromSeveralThreadsEqualOneThreads) {
  const double res = 0.004;
  const g::HandModel hand = parallelHand();
  const g::HeightMap map = blocksMap(res, 60, 80, 21);
  const auto box = g::makeBoxEngine(hand, res);
  box->setLevels({g::makeLevelMasks(map, 0.03, hand.insertionDepth_m(), box->padPx(), true),
                  g::makeLevelMasks(map, 0.05, hand.insertionDepth_m(), box->padPx(), true)});
  const std::vector<g::HandState> states = g::makeStateGrid(hand, 0.01, 0.35);
  auto run = [&](std::size_t first, std::size_t count) {
    std::vector<cv::Mat> out(2 * count);
    box->responsesBatch(&states[first], static_cast<int>(count),
                        [&](int s, int level, const cv::Mat& t, const cv::Mat& c) {
                          cv::hconcat(t, c, out[2 * static_cast<std::size_t>(s) + level]);
                        });
    return out;
  };
  const std::vector<cv::Mat> one = run(0, states.size());
  std::vector<std::vector<cv::Mat>> parts(4);
  const std::size_t per = (states.size() + 3) / 4;
  std::vector<std::thread> pool;
  for (std::size_t w = 0; w < 4; ++w) {
    pool.emplace_back([&, w] {
      const std::size_t first = std::min(states.size(), w * per);
      parts[w] = run(first, std::min(per, states.size() - first));
    });
  }
  for (auto& t : pool) t.join();
  std::size_t at = 0;
  for (const auto& part : parts) {
    for (const cv::Mat& m : part) {
      ASSERT_LT(at, one.size());
      EXPECT_EQ(cv::norm(m, one[at], cv::NORM_INF), 0.0) << "map " << at;
      ++at;
    }
  }
  EXPECT_EQ(at, one.size());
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

// graspableBatch() skips T and C where B cannot be 1; it must give the B (and
// the any-contact flag) of the default, which binarises responsesBatch()'s
// full maps, bit for bit: for contact bars from none (0, where even the cells
// off the turned grid pass) to unreachable, with and without a collision
// tolerance, at angles on and off the axes.
// Both exact engines override graspableBatch() (the box engine works near
// contact only; the FFT engine skips C where no T reaches the bar and T on
// levels without contact): B must be the default's, the binarised responses.
TEST(ExactEngines, GraspableBatchEqualsTheBinarisedResponses) {
  const double res = 0.004;
  const g::HeightMap map = blocksMap(res, 60, 80, 7);
  std::vector<EngineCase> cases = exactEngineCases(res);
  for (EngineCase& k : cases) {
    SCOPED_TRACE(k.engine->name() + " " + k.hand.typeName());
    const g::HandModel& hand = k.hand;
    g::ResponseEngine* box = k.engine.get();
    // Levels with contact on much of the map, on a few blocks, on the highest
    // block's top only, and on none (the blocks are lower than 7 cm).
    const std::vector<double> levels{0.02, 0.045, 0.066, 0.0695, 0.08};
    std::vector<g::LevelMasks> masks;
    for (double level : levels)
      masks.push_back(g::makeLevelMasks(map, level, hand.insertionDepth_m(), box->padPx(), true));
    // And masks no level gives: contact on the padding's corner and edge only
    // (beyond the cells the map samples) plus one block inside.
    g::LevelMasks edge = masks[1];
    edge.contact = cv::Mat::zeros(edge.contact.size(), CV_32F);
    const int pad = box->padPx();
    edge.contact(cv::Rect(0, 0, pad, pad / 2)).setTo(1.0f);
    edge.contact(cv::Rect(edge.contact.cols - 3, pad, 3, 9)).setTo(1.0f);
    edge.contact(cv::Rect(pad + 20, pad + 25, 6, 4)).setTo(1.0f);
    masks.push_back(edge);
    // And a collision mask that is not 0/1 (the box engine then sums its
    // collision side on the whole turned grid, not near contact only).
    g::LevelMasks partial = masks[1];
    partial.collision = masks[1].collision.clone();  // its own data: masks[1] and `edge` stay 0/1
    partial.collision(cv::Rect(pad + 10, pad + 12, 9, 7)).setTo(0.375f);
    partial.collision(cv::Rect(pad + 40, pad + 30, 5, 11)).setTo(0.6f);
    masks.push_back(partial);
    // And a contact mask that is not 0/1 (half a cell of contact on a block
    // edge): the box engine gathers it as floats, not as the bytes of a 0/1 mask.
    g::LevelMasks half = masks[2];
    half.contact = masks[2].contact.clone();
    half.contact(cv::Rect(pad + 20, pad + 25, 3, 2)).setTo(0.5f);
    masks.push_back(half);
    int graspable_maps = 0, contact_maps = 0, maps = 0;
    // Once as they are; four times (32 levels: the box engine's one 64-bit
    // word per cell holds them all, the last contact and collision masks in
    // the top bits of its halves); and five
    // times, more levels than the word holds (it then gathers each level's
    // masks on their own).
    for (const int copies : {1, 4, 5}) {
      SCOPED_TRACE("the levels " + std::to_string(copies) + " times");
      std::vector<g::LevelMasks> batch;
      // Each copy rotated by its number, so that a level's bit is not its index
      // modulo the 8 masks, and the low half's top bit (level 31) holds a 0/1
      // contact mask.
      for (int copy = 0; copy < copies; ++copy) {
        for (std::size_t m = 0; m < masks.size(); ++m)
          batch.push_back(masks[(m + static_cast<std::size_t>(copy)) % masks.size()]);
      }
      if (copies == 4) {
        ASSERT_EQ(batch.size(), 32u);
      }
      if (copies == 5) {
        ASSERT_GT(batch.size(), 32u);
      }
      box->setLevels(batch);
      const std::size_t n_levels = batch.size();
      std::vector<g::HandState> states = g::makeStateGrid(hand, 0.01, 0.35);
      // Angles a hair off the axes (cos or sin about 1e-12: cells whose node
      // coordinates fall a rounding step below an integer) and openings whose
      // half is no whole number of cells (fractional rectangle edges).
      for (double angle : {1e-12, M_PI / 2 - 1e-12, M_PI / 4}) {
        for (double width : {0.0213, 0.0351, 0.0599}) states.push_back({width, angle});
      }
      struct Out {
        cv::Mat b;
        cv::Rect box;
        cv::Size size;
        bool any_contact = false;
        bool seen = false;
      };
      // (The large batch at two bars and one tolerance: it tests the gather, not the bars.)
      const std::vector<float> bar_values = copies == 1
                                                ? std::vector<float>{0.0f, 0.5f, 4.0f, 30.0f, 1e9f}
                                                : std::vector<float>{0.5f, 4.0f};
      const std::vector<float> tol_values =
          copies == 1 ? std::vector<float>{0.0f, 0.25f, 3.0f} : std::vector<float>{0.25f};
      for (float bar : bar_values) {
        for (float tol : tol_values) {
          const std::vector<float> bars(states.size(), bar);
          auto run = [&](bool fast) {
            std::vector<Out> out(n_levels * states.size());
            auto sink = [&](int s, int level, const g::ResponseEngine::GraspableMap& m) {
              Out& o =
                  out[n_levels * static_cast<std::size_t>(s) + static_cast<std::size_t>(level)];
              o.b = m.b.clone();
              o.box = m.box;
              o.size = m.size;
              o.any_contact = m.any_contact;
              o.seen = true;
            };
            const int n = static_cast<int>(states.size());
            if (fast) {
              box->graspableBatch(states.data(), n, bars.data(), tol, sink);
            } else {
              box->ResponseEngine::graspableBatch(states.data(), n, bars.data(), tol, sink);
            }
            return out;
          };
          const std::vector<Out> fast = run(true), slow = run(false);
          for (std::size_t i = 0; i < fast.size(); ++i) {
            SCOPED_TRACE("bar " + std::to_string(bar) + ", tolerance " + std::to_string(tol) +
                         ", map " + std::to_string(i));
            ASSERT_TRUE(fast[i].seen && slow[i].seen);
            EXPECT_EQ(fast[i].size, slow[i].size);
            EXPECT_EQ(fast[i].any_contact, slow[i].any_contact);
            ASSERT_EQ(fast[i].box, slow[i].box);
            if (!slow[i].box.empty()) {
              EXPECT_EQ(cv::norm(fast[i].b, slow[i].b, cv::NORM_INF), 0.0);
            }
            ++maps;
            contact_maps += slow[i].any_contact;
            graspable_maps += !slow[i].box.empty();
          }
        }
      }
    }
    // The cases are not vacuous: some maps have contact without B, some have B.
    EXPECT_GT(graspable_maps, 0);
    EXPECT_GT(contact_maps, graspable_maps);
    EXPECT_LT(graspable_maps, maps);
  }
}

// The refinement's windows (windowResponses(), shared by both exact engines)
// are the direct sum Σ_t H(t) O(p + t) with the rendered templates, on every
// cell of the window, for the parallel hand and for the three-finger hand
// (whose templates are no rectangles).
TEST(ExactEngines, WindowResponsesAreTheDirectSum) {
  const double res = 0.004;
  const g::HeightMap map = blocksMap(res, 40, 52, 5);
  std::vector<EngineCase> cases = exactEngineCases(res);
  for (EngineCase& k : cases) {
    SCOPED_TRACE(k.engine->name() + " " + k.hand.typeName());
    const g::LevelMasks level =
        g::makeLevelMasks(map, 0.03, k.hand.insertionDepth_m(), k.engine->padPx(), true);
    k.engine->setLevels({level});
    const g::TemplateBank bank(k.hand, res);
    for (const g::HandState st :
         {g::HandState{0.037, 0.3}, g::HandState{0.06, 2.0}, g::HandState{0.02, 0.0}}) {
      const g::TemplatePair tmpl = bank.render(st);
      const cv::Rect win(3, 5, 17, 9);
      cv::Mat t, c;
      k.engine->windowResponses(st, 0, win, t, c);
      ASSERT_EQ(t.size(), win.size());
      ASSERT_EQ(c.size(), win.size());
      double t_max = 0;
      for (int i = 0; i < win.height; ++i) {
        for (int j = 0; j < win.width; ++j) {
          const double bt = bruteSum(level.contact, tmpl.contact, win.y + i, win.x + j);
          const double bc = bruteSum(level.collision, tmpl.collision, win.y + i, win.x + j);
          EXPECT_NEAR(t.at<float>(i, j), bt, 1e-4 * std::max(1.0, bt)) << i << " " << j;
          EXPECT_NEAR(c.at<float>(i, j), bc, 1e-4 * std::max(1.0, bc)) << i << " " << j;
          t_max = std::max(t_max, bt);
        }
      }
      EXPECT_GT(t_max, 1.0);  // the window sees contact
    }
  }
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

// windowGraspable() (the refinement's B) computes C only where T reaches the
// bar; it must be bit for bit the binarised windowResponses(), also where the
// bar leaves whole rows or the whole window without contact.
TEST(ExactEngines, WindowGraspableIsTheBinarisedWindow) {
  const double res = 0.004;
  const g::HeightMap map = blocksMap(res, 40, 52, 5);
  std::vector<EngineCase> cases = exactEngineCases(res);
  int graspable_cells = 0, contact_cut_cells = 0;
  for (EngineCase& k : cases) {
    SCOPED_TRACE(k.engine->name() + " " + k.hand.typeName());
    std::vector<g::LevelMasks> levels;
    for (const double level_m : {0.03, 0.05, 0.065})
      levels.push_back(
          g::makeLevelMasks(map, level_m, k.hand.insertionDepth_m(), k.engine->padPx(), true));
    k.engine->setLevels(levels);
    for (int li = 0; li < 3; ++li) {
      for (const g::HandState st :
           {g::HandState{0.037, 0.3}, g::HandState{0.06, 2.0}, g::HandState{0.02, 0.0}}) {
        for (const cv::Rect win :
             {cv::Rect(3, 5, 17, 9), cv::Rect(0, 0, 52, 40), cv::Rect(30, 20, 1, 20)}) {
          cv::Mat t, c;
          k.engine->windowResponses(st, li, win, t, c);
          double t_max = 0;
          cv::minMaxLoc(t, nullptr, &t_max);
          // A tiny bar and a huge tolerance make B = [T > 0]: every cell the
          // template reaches counts, also at the edge of the contact's reach.
          // And bars of 0 (every cell reaches it: T on the whole window) and NaN (none).
          for (const float bar :
               {1e-3f, 0.5f, 12.0f, static_cast<float>(0.7 * t_max), static_cast<float>(t_max + 1),
                0.0f, std::numeric_limits<float>::quiet_NaN()}) {
            for (const float tol : {0.0f, 1.5f, 1e9f}) {
              cv::Mat b;
              k.engine->windowGraspable(st, li, win, bar, tol, b);
              ASSERT_EQ(b.size(), win.size());
              ASSERT_EQ(b.type(), CV_32FC1);
              for (int i = 0; i < win.height; ++i) {
                for (int j = 0; j < win.width; ++j) {
                  const bool want = t.at<float>(i, j) >= bar && c.at<float>(i, j) <= tol;
                  ASSERT_EQ(b.at<float>(i, j), want ? 1.0f : 0.0f)
                      << "cell " << i << " " << j << " bar " << bar << " tol " << tol;
                  graspable_cells += want;
                  contact_cut_cells += t.at<float>(i, j) >= bar && !want;
                }
              }
            }
          }
        }
      }
    }
    cv::Mat b;
    EXPECT_THROW(
        k.engine->windowGraspable(g::HandState{0.04, 0.0}, 3, cv::Rect(0, 0, 4, 4), 0.5f, 0.0f, b),
        std::invalid_argument);
    EXPECT_THROW(
        k.engine->windowGraspable(g::HandState{0.04, 0.0}, 0, cv::Rect(50, 0, 4, 4), 0.5f, 0.0f, b),
        std::invalid_argument);
  }
  // Both outcomes occur where T reaches the bar, so a C summed wrongly shows.
  EXPECT_GT(graspable_cells, 100);
  EXPECT_GT(contact_cut_cells, 100);

  // One block inside the window: the cells T reaches end inside it on every
  // side, so the reach of the contact is checked at all four edges.
  g::HeightMap block;
  block.frame.resolution_m = res;
  block.height_m = cv::Mat(40, 52, CV_32F, cv::Scalar(0));
  block.height_m(cv::Rect(22, 17, 6, 4)).setTo(0.05f);
  for (EngineCase& k : cases) {
    SCOPED_TRACE(k.engine->name() + " " + k.hand.typeName() + " one block");
    k.engine->setLevels(
        {g::makeLevelMasks(block, 0.04, k.hand.insertionDepth_m(), k.engine->padPx(), true)});
    const cv::Rect win(0, 0, 52, 40);
    for (const g::HandState st :
         {g::HandState{0.037, 0.3}, g::HandState{0.06, 2.0}, g::HandState{0.02, 0.0}}) {
      cv::Mat t, c, b;
      k.engine->windowResponses(st, 0, win, t, c);
      k.engine->windowGraspable(st, 0, win, 1e-3f, 1e9f, b);
      int reached = 0, row_min = win.height, row_max = -1, col_min = win.width, col_max = -1;
      for (int i = 0; i < win.height; ++i) {
        for (int j = 0; j < win.width; ++j) {
          const bool want = t.at<float>(i, j) >= 1e-3f;
          ASSERT_EQ(b.at<float>(i, j), want ? 1.0f : 0.0f) << "cell " << i << " " << j;
          if (!want) continue;
          ++reached;
          row_min = std::min(row_min, i);
          row_max = std::max(row_max, i);
          col_min = std::min(col_min, j);
          col_max = std::max(col_max, j);
        }
      }
      EXPECT_GT(reached, 10);
      EXPECT_TRUE(row_min > 0 && col_min > 0 && row_max < win.height - 1 && col_max < win.width - 1)
          << "T reaches the window's edge: rows " << row_min << ".." << row_max << ", cols "
          << col_min << ".." << col_max;
    }
  }
}
