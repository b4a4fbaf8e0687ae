// Tests of eigen_engine.h: the eigen-template engine against the exact FGE
// engine (responses, contact area, best grasps) and the engine factory.

#include "eigen/eigen_engine.h"
#include <graspability/method.h>
#include "search/evaluator.h"
#include <graspability/hand/hand_model.h>
#include <graspability/ranking/metrics.h>

#include <gtest/gtest.h>
#include <unistd.h>

#include <opencv2/core.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace g = graspability;
namespace fs = std::filesystem;

namespace {

g::HandModel parallelHand() { return g::HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03); }
g::HandModel threeFingerHand() { return g::HandModel::threeFinger(0.01, 0.015, 0.02, 0.06, 0.03); }

/// Floor at height 0 with a few random blocks and a few unknown cells.
g::HeightMap blocksMap(double res, int rows, int cols, unsigned seed) {
  g::HeightMap map;
  map.frame.resolution_m = res;
  map.height_m = cv::Mat(rows, cols, CV_32F, cv::Scalar(0));
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> ur(0, rows - 1), uc(0, cols - 1), us(3, 12);
  std::uniform_real_distribution<float> uh(0.02f, 0.07f);
  for (int k = 0; k < 6; ++k) {
    const cv::Rect r(uc(rng), ur(rng), us(rng), us(rng));
    map.height_m(r & cv::Rect(0, 0, cols, rows)).setTo(uh(rng));
  }
  for (int k = 0; k < 10; ++k)
    map.height_m.at<float>(ur(rng), uc(rng)) = std::numeric_limits<float>::quiet_NaN();
  return map;
}

/// A box of lx × ly × hz metres rotated by angle_deg about its centre (cx, cy), on a floor at 0.
g::HeightMap boxMap(double res, double width_m, double height_m, double angle_deg, double cx,
                    double cy, double lx, double ly, double hz) {
  g::HeightMap map;
  map.frame.resolution_m = res;
  const int cols = static_cast<int>(std::lround(width_m / res));
  const int rows = static_cast<int>(std::lround(height_m / res));
  map.height_m = cv::Mat(rows, cols, CV_32F, cv::Scalar(0));
  const double a = angle_deg * M_PI / 180, ca = std::cos(a), sa = std::sin(a);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double x = (c + 0.5) * res - cx, y = (r + 0.5) * res - cy;
      const double u = ca * x + sa * y, v = -sa * x + ca * y;
      if (std::abs(u) <= lx / 2 && std::abs(v) <= ly / 2)
        map.height_m.at<float>(r, c) = static_cast<float>(hz);
    }
  }
  return map;
}

std::vector<g::LevelMasks> masksFor(const g::HeightMap& map, const g::HandModel& hand, int pad,
                                    std::initializer_list<double> levels) {
  std::vector<g::LevelMasks> out;
  for (double h : levels)
    out.push_back(g::makeLevelMasks(map, h, hand.insertionDepth_m(), pad, true));
  return out;
}

struct Maps {
  std::vector<cv::Mat> t, c;
};

Maps collect(const g::ResponseEngine& engine, const g::HandState& s) {
  Maps m;
  engine.responses(s, [&](int level, const cv::Mat& t, const cv::Mat& c) {
    EXPECT_EQ(level, static_cast<int>(m.t.size()));
    m.t.push_back(t.clone());
    m.c.push_back(c.clone());
  });
  return m;
}

double maxAbsDiff(const cv::Mat& a, const cv::Mat& b) { return cv::norm(a, b, cv::NORM_INF); }
double rmsDiff(const cv::Mat& a, const cv::Mat& b) {
  return cv::norm(a, b, cv::NORM_L2) / std::sqrt(static_cast<double>(a.total()));
}

std::vector<Eigen::Vector2d> fingertips(const g::HandModel& hand, const g::Candidate& c,
                                        double res) {
  std::vector<Eigen::Vector2d> tips = hand.fingertipPositions(c.state);
  for (auto& p : tips) p += Eigen::Vector2d(c.col * res, c.row * res);
  return tips;
}

std::shared_ptr<const g::EigenBank> bankOf(const g::HandModel& hand, double res, int count,
                                           double ratio = 0) {
  g::EigenBankOptions o;
  o.resolution_m = res;
  o.eigen_count = count;
  o.contribution_ratio = ratio;
  return std::make_shared<const g::EigenBank>(g::EigenBank::build(hand, o));
}

}  // namespace

TEST(Method, NamesRoundTrip) {
  for (auto m :
       {g::Method::Exact, g::Method::EigenGrid, g::Method::EigenLinear, g::Method::EigenFit})
    EXPECT_EQ(g::methodFromString(g::toString(m)), m);
  EXPECT_EQ(g::toString(g::Method::EigenFit), "eigen-fit");
  try {
    g::methodFromString("eigen");
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'eigen'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("eigen-linear"), std::string::npos) << e.what();
  }
}

TEST(EigenEngine, FullRankMatchesTheExactEngine) {
  const g::HandModel hand = parallelHand();
  const double res = 0.004;  // 25 x 25 px templates: full rank is 324 components
  const auto bank = bankOf(hand, res, 324);
  const auto exact = g::makeExactEngine(hand, res);
  const g::HeightMap map = blocksMap(res, 36, 44, 5);
  const auto levels = masksFor(map, hand, exact->padPx(), {0.06, 0.045, 0.03});
  exact->setLevels(levels);
  for (auto kind : {g::EigenfunctionKind::Grid, g::EigenfunctionKind::Bilinear}) {
    const auto engine = g::makeEigenEngine(bank, kind);
    ASSERT_EQ(engine->padPx(), exact->padPx());
    EXPECT_EQ(engine->resolution_m(), res);
    engine->setLevels(levels);
    double worst = 0;
    for (int s = 0; s < bank->grid().states(); s += 23) {
      const int a = s / bank->grid().n_angles, b = s % bank->grid().n_angles;
      const g::HandState state{bank->grid().width_m(a), bank->grid().angle_rad(b)};
      const Maps e = collect(*exact, state), q = collect(*engine, state);
      ASSERT_EQ(q.t.size(), 3u);
      for (int l = 0; l < 3; ++l) {
        ASSERT_EQ(q.t[l].size(), map.height_m.size());
        worst = std::max({worst, maxAbsDiff(e.t[l], q.t[l]), maxAbsDiff(e.c[l], q.c[l])});
      }
      EXPECT_NEAR(engine->contactArea(state), exact->contactArea(state), 1e-3);
    }
    std::printf("[ report ] full rank (%s): max |T' - T|, |C' - C| = %.2e cells\n",
                engine->name().c_str(), worst);
    EXPECT_LT(worst, 2e-3);
  }
}

TEST(EigenEngine, ApproximationImprovesWithRank) {
  const g::HandModel hand = parallelHand();
  const double res = 0.004;
  const auto exact = g::makeExactEngine(hand, res);
  const g::HeightMap map = blocksMap(res, 36, 44, 6);
  const auto levels = masksFor(map, hand, exact->padPx(), {0.05, 0.035});
  exact->setLevels(levels);
  double previous_t = std::numeric_limits<double>::infinity(), previous_c = previous_t;
  for (double ratio : {0.4, 0.6, 0.8, 0.95}) {
    const auto bank = bankOf(hand, res, 0, ratio);
    const auto engine = g::makeEigenEngine(bank, g::EigenfunctionKind::Grid);
    engine->setLevels(levels);
    double sum_t = 0, sum_c = 0;
    int n = 0;
    for (int s = 0; s < bank->grid().states(); s += 11) {
      const int a = s / bank->grid().n_angles, b = s % bank->grid().n_angles;
      const g::HandState state{bank->grid().width_m(a), bank->grid().angle_rad(b)};
      const Maps e = collect(*exact, state), q = collect(*engine, state);
      for (std::size_t l = 0; l < e.t.size(); ++l, ++n) {
        sum_t += std::pow(rmsDiff(e.t[l], q.t[l]), 2);
        sum_c += std::pow(rmsDiff(e.c[l], q.c[l]), 2);
      }
    }
    const double rms_t = std::sqrt(sum_t / n), rms_c = std::sqrt(sum_c / n);
    std::printf("[ report ] ratio %.2f (N = %d / %d): RMS T' - T %.3f, C' - C %.3f cells\n", ratio,
                bank->contact().count(), bank->collision().count(), rms_t, rms_c);
    EXPECT_LT(rms_t, previous_t);
    EXPECT_LT(rms_c, previous_c);
    previous_t = rms_t;
    previous_c = rms_c;
  }
}

TEST(EigenEngine, WindowResponsesAreCropsOfTheFullMaps) {
  const g::HandModel hand = threeFingerHand();
  const double res = 0.004;
  const auto bank = bankOf(hand, res, 0, 0.7);
  const g::HeightMap map = blocksMap(res, 30, 40, 7);
  const auto engine = g::makeEigenEngine(bank, g::EigenfunctionKind::Continuous);
  engine->setLevels(masksFor(map, hand, engine->padPx(), {0.06, 0.04}));
  const g::HandState state{0.0333, 0.4};
  const Maps full = collect(*engine, state);
  cv::Mat t, c;
  for (const cv::Rect& w :
       {cv::Rect(0, 0, 40, 30), cv::Rect(5, 7, 11, 9), cv::Rect(39, 29, 1, 1)}) {
    engine->windowResponses(state, 1, w, t, c);
    ASSERT_EQ(t.size(), w.size());
    EXPECT_LT(maxAbsDiff(t, full.t[1](w)), 1e-4);
    EXPECT_LT(maxAbsDiff(c, full.c[1](w)), 1e-4);
  }
  EXPECT_THROW(engine->windowResponses(state, 2, cv::Rect(0, 0, 2, 2), t, c),
               std::invalid_argument);
  EXPECT_THROW(engine->windowResponses(state, -1, cv::Rect(0, 0, 2, 2), t, c),
               std::invalid_argument);
  EXPECT_THROW(engine->windowResponses(state, 0, cv::Rect(35, 0, 6, 2), t, c),
               std::invalid_argument);
  EXPECT_THROW(engine->windowResponses(state, 0, cv::Rect(0, 0, 0, 2), t, c),
               std::invalid_argument);
}

TEST(EigenEngine, ConcurrentResponsesEqualSequentialOnes) {
  const g::HandModel hand = parallelHand();
  const double res = 0.004;
  const auto bank = bankOf(hand, res, 0, 0.6);
  const auto engine = g::makeEigenEngine(bank, g::EigenfunctionKind::Continuous);
  const g::HeightMap map = blocksMap(res, 30, 30, 8);
  engine->setLevels(masksFor(map, hand, engine->padPx(), {0.05}));
  std::vector<g::HandState> states;
  for (int k = 0; k < 16; ++k) states.push_back({0.02 + 0.0025 * k, 0.19 * k});
  std::vector<Maps> sequential;
  for (const auto& s : states) sequential.push_back(collect(*engine, s));
  std::vector<Maps> parallel(states.size());
  std::vector<std::thread> pool;
  for (int w = 0; w < 4; ++w) {
    pool.emplace_back([&, w] {
      for (std::size_t k = w; k < states.size(); k += 4) parallel[k] = collect(*engine, states[k]);
    });
  }
  for (auto& t : pool) t.join();
  for (std::size_t k = 0; k < states.size(); ++k) {
    EXPECT_EQ(maxAbsDiff(sequential[k].t[0], parallel[k].t[0]), 0.0);
    EXPECT_EQ(maxAbsDiff(sequential[k].c[0], parallel[k].c[0]), 0.0);
  }
}

// The batched product (a BLAS sgemm per level and matrix) runs on every worker
// of the search at once. Debian 12's serial OpenBLAS is built without locking,
// and concurrent calls into it give wrong maps now and then (a grasp list that
// changes from run to run; hence BLIS): the batches of 4 threads must equal
// one thread's.
TEST(EigenEngine, ConcurrentBatchesEqualSequentialOnes) {
  const g::HandModel hand = parallelHand();
  const double res = 0.004;
  const auto bank = bankOf(hand, res, 0, 0.8);
  const auto engine = g::makeEigenEngine(bank, g::EigenfunctionKind::Continuous);
  const g::HeightMap map = blocksMap(res, 40, 60, 9);
  engine->setLevels(masksFor(map, hand, engine->padPx(), {0.05, 0.03}));
  const int batch = 16, batches = 4;
  std::vector<g::HandState> states;
  for (int k = 0; k < batch * batches; ++k) states.push_back({0.02 + 0.0006 * k, 0.05 * k});
  // maps[b]: the batch's maps in sink order (state, level), T and C side by side.
  auto run = [&](int b) {
    std::vector<cv::Mat> maps;
    engine->responsesBatch(&states[static_cast<std::size_t>(b) * batch], batch,
                           [&](int, int, const cv::Mat& t, const cv::Mat& c) {
                             cv::Mat both;
                             cv::hconcat(t, c, both);
                             maps.push_back(both);
                           });
    return maps;
  };
  std::vector<std::vector<cv::Mat>> sequential;
  for (int b = 0; b < batches; ++b) sequential.push_back(run(b));
  std::atomic<int> mismatches{0};
  std::vector<std::thread> pool;
  for (int w = 0; w < 4; ++w) {
    pool.emplace_back([&, w] {
      for (int round = 0; round < 1500; ++round) {
        const int b = (w + round) % batches;
        const std::vector<cv::Mat> maps = run(b);
        for (std::size_t i = 0; i < maps.size(); ++i)
          if (cv::norm(maps[i], sequential[b][i], cv::NORM_INF) != 0.0) ++mismatches;
      }
    });
  }
  for (auto& t : pool) t.join();
  EXPECT_EQ(mismatches.load(), 0) << "maps that differ from the one-thread batch (of "
                                  << 4 * 1500 * 2 * batch << ")";
}

TEST(EigenEngine, RejectsBadLevels) {
  const g::HandModel hand = parallelHand();
  const auto bank = bankOf(hand, 0.004, 10);
  const auto engine = g::makeEigenEngine(bank, g::EigenfunctionKind::Grid);
  int calls = 0;
  engine->responses({0.03, 0}, [&](int, const cv::Mat&, const cv::Mat&) { ++calls; });
  EXPECT_EQ(calls, 0);  // no levels yet
  const g::HeightMap map = blocksMap(0.004, 20, 20, 9);
  auto good = masksFor(map, hand, engine->padPx(), {0.05, 0.04});

  auto wrong_size = good;
  wrong_size[1].contact =
      cv::Mat(good[1].contact.rows + 1, good[1].contact.cols, CV_32F, cv::Scalar(0));
  wrong_size[1].collision = wrong_size[1].contact.clone();
  EXPECT_THROW(engine->setLevels(wrong_size), std::invalid_argument);
  auto mismatched = good;
  mismatched[0].collision = cv::Mat(3, 3, CV_32F, cv::Scalar(0));
  EXPECT_THROW(engine->setLevels(mismatched), std::invalid_argument);
  auto wrong_type = good;
  good[0].contact.convertTo(wrong_type[0].contact, CV_64F);
  EXPECT_THROW(engine->setLevels(wrong_type), std::invalid_argument);
  auto with_nan = good;
  with_nan[0].collision = good[0].collision.clone();
  with_nan[0].collision.at<float>(3, 4) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(engine->setLevels(with_nan), std::invalid_argument);
  // Infinities, in the last cell of a mask that is a view (rows apart).
  for (float bad :
       {std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity()}) {
    auto with_inf = good;
    cv::Mat wide(good[0].contact.rows, good[0].contact.cols + 3, CV_32F, cv::Scalar(0));
    good[0].contact.copyTo(wide(cv::Rect(0, 0, good[0].contact.cols, good[0].contact.rows)));
    with_inf[0].contact = wide(cv::Rect(0, 0, good[0].contact.cols, good[0].contact.rows));
    ASSERT_FALSE(with_inf[0].contact.isContinuous());
    engine->setLevels(with_inf);  // finite: taken
    with_inf[0].contact.at<float>(with_inf[0].contact.rows - 1, with_inf[0].contact.cols - 1) = bad;
    EXPECT_THROW(engine->setLevels(with_inf), std::invalid_argument) << bad;
  }
  std::vector<g::LevelMasks> too_small(1);
  too_small[0].contact = cv::Mat(10, 10, CV_32F, cv::Scalar(0));
  too_small[0].collision = too_small[0].contact.clone();
  EXPECT_THROW(engine->setLevels(too_small), std::invalid_argument);

  engine->setLevels(good);
  engine->responses({0.03, 0}, [&](int, const cv::Mat&, const cv::Mat&) { ++calls; });
  EXPECT_EQ(calls, 2);
  engine->setLevels({});
  engine->responses({0.03, 0}, [&](int, const cv::Mat&, const cv::Mat&) { ++calls; });
  EXPECT_EQ(calls, 2);
  EXPECT_THROW(g::makeEigenEngine(nullptr, g::EigenfunctionKind::Grid), std::invalid_argument);
}

TEST(MakeEngine, BuildsOrLoadsAndChecksTheBank) {
  const g::HandModel hand = parallelHand();
  const double res = 0.004;
  const auto exact = g::makeEngine(g::Method::ExactFft, hand, res);
  EXPECT_EQ(exact->name(), "exact");
  EXPECT_EQ(g::makeEngine(g::Method::Exact, hand, res)->name(), "exact-box");  // a parallel hand
  for (auto m : {g::Method::EigenGrid, g::Method::EigenLinear, g::Method::EigenFit}) {
    const auto e = g::makeEngine(m, hand, res);
    EXPECT_EQ(e->name(), g::toString(m));
    EXPECT_EQ(e->padPx(), exact->padPx());
    EXPECT_EQ(e->resolution_m(), res);
  }

  const std::string path =
      (fs::temp_directory_path() / ("graspability_test_eigen_engine_" +
                                    std::to_string(static_cast<long>(::getpid())) + ".bank"))
          .string();
  g::EigenBank::build(hand,
                      [] {
                        g::EigenBankOptions o;
                        o.resolution_m = 0.004;
                        o.eigen_count = 12;
                        return o;
                      }())
      .save(path);
  g::EigenEngineOptions options;
  options.bank_path = path;
  const auto loaded = g::makeEngine(g::Method::EigenFit, hand, res, options);
  EXPECT_EQ(loaded->name(), "eigen-fit");
  // The loaded bank has 12 components: compare with an engine built the same way.
  g::EigenEngineOptions built;
  built.bank.eigen_count = 12;
  built.use_cache = false;  // built here, not a cached bank from another build
  const auto rebuilt = g::makeEngine(g::Method::EigenFit, hand, res, built);
  const g::HeightMap map = blocksMap(res, 20, 24, 10);
  const auto levels = masksFor(map, hand, loaded->padPx(), {0.05});
  loaded->setLevels(levels);
  rebuilt->setLevels(levels);
  EXPECT_EQ(maxAbsDiff(collect(*loaded, {0.031, 0.2}).t[0], collect(*rebuilt, {0.031, 0.2}).t[0]),
            0.0);

  try {
    g::makeEngine(g::Method::EigenFit, threeFingerHand(), res, options);
    ADD_FAILURE() << "hand mismatch not detected";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("parallel hand"), std::string::npos) << msg;
    EXPECT_NE(msg.find("three_finger hand"), std::string::npos) << msg;
  }
  try {
    g::makeEngine(g::Method::EigenGrid, hand, 0.002, options);
    ADD_FAILURE() << "resolution mismatch not detected";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("4 mm/cell"), std::string::npos) << msg;
    EXPECT_NE(msg.find("2 mm/cell"), std::string::npos) << msg;
  }
  // Exact ignores the bank path.
  EXPECT_EQ(g::makeEngine(g::Method::Exact, threeFingerHand(), res, options)->name(), "exact");
  options.bank_path = path + ".missing";
  EXPECT_THROW(g::makeEngine(g::Method::EigenFit, hand, res, options), std::runtime_error);
  fs::remove(path);
}

// Detection on a synthetic box with the default bank (2 mm cells, 5 mm / 5°
// training grid, default contribution ratio) and the default search: the
// eigen-fit engine's best grasp against the exact engine's (eq. 13 on the
// fingertips). Exact ties (candidates within 0.1 % of the best score, e.g. the
// same grasp found on two levels) count as the same best grasp. Bound: one
// angle step of the search grid, i.e. the detection error between the exact
// best grasp and the same grasp turned by 5° (3.7 mm for the parallel hand at
// d = 60 mm, 4.5 mm for the three-finger hand).
TEST(EigenEngine, BestGraspOnABoxAgreesWithTheExactEngine) {
  const double res = 0.002;
  struct Case {
    g::HandModel hand;
    g::HeightMap map;
  };
  const std::vector<Case> cases = {
      {parallelHand(), boxMap(res, 0.24, 0.18, 0.0, 0.12, 0.09, 0.12, 0.04, 0.05)},
      {parallelHand(), boxMap(res, 0.24, 0.18, 17.0, 0.115, 0.095, 0.10, 0.035, 0.04)},
      {threeFingerHand(), boxMap(res, 0.24, 0.18, 10.0, 0.121, 0.089, 0.04, 0.04, 0.05)}};
  for (const Case& c : cases) {
    g::SearchParams params;
    params.threads = 2;
    // Three fingers on a box: with the default area bar (any 50 mm² of contact)
    // the feasible set spans many angles and the engines may pick different
    // near-equal peaks; the bulky-part bar (half the gap filled) makes the box's
    // centre the one answer, which is what this compares.
    if (c.hand.type() == g::HandType::ThreeFinger) params.min_contact_ratio = 0.5;
    const auto states = g::makeStateGrid(c.hand, params.width_step_m, params.angle_step_rad);
    // The FFT engine: the eigen templates approximate its templates.
    const auto exact = g::makeEngine(g::Method::ExactFft, c.hand, res);
    const auto fit = g::makeEngine(g::Method::EigenFit, c.hand, res);
    const auto reference = g::evaluateGraspability(c.map, c.hand, states, *exact, params);
    const auto detected = g::evaluateGraspability(c.map, c.hand, states, *fit, params);
    ASSERT_FALSE(reference.empty());
    ASSERT_FALSE(detected.empty());
    double error = std::numeric_limits<double>::infinity();
    for (const auto& r : reference) {
      if (r.score < 0.999 * reference[0].score) break;
      error = std::min(error, g::detectionError(fingertips(c.hand, r, res),
                                                fingertips(c.hand, detected[0], res)));
    }
    std::printf(
        "[ report ] %s hand: exact best d %.0f mm θ %.0f° G %.3f; eigen-fit best d %.0f mm θ %.0f° "
        "G %.3f; detection error %.2f mm\n",
        c.hand.typeName().c_str(), reference[0].state.opening_width_m * 1e3,
        reference[0].state.angle_rad * 180 / M_PI, reference[0].score,
        detected[0].state.opening_width_m * 1e3, detected[0].state.angle_rad * 180 / M_PI,
        detected[0].score, error * 1e3);
    g::HandState turned = reference[0].state;
    turned.angle_rad += params.angle_step_rad;
    const double bound = g::detectionError(c.hand.fingertipPositions(reference[0].state),
                                           c.hand.fingertipPositions(turned)) +
                         1e-4;
    EXPECT_LE(error, bound) << "bound " << bound * 1e3 << " mm";
  }
}
