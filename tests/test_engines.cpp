// The checks every response engine must pass, run over each of them
// (TEST_P): the FFT engine (parallel and three-finger hands), the box-sum
// engine and the eigen engines. Their responses against the exact ones
// (within each engine's tolerance, where the engine is exact enough to be
// held to them), graspableBatch() and windowGraspable() against the
// binarised responses (bit for bit), the windows against their reference,
// thread independence, the checks of setLevels() and the traits.

#include <graspability/eigen/eigen_bank.h>
#include "eigen/eigen_engine.h"
#include <graspability/hand/hand_model.h>
#include "search/evaluator.h"
#include "search/exact_engine.h"
#include <graspability/templates/template_bank.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace g = graspability;

namespace {

constexpr double kRes = 0.004;

g::HandModel parallelHand() { return g::HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03); }
g::HandModel threeFingerHand() { return g::HandModel::threeFinger(0.01, 0.015, 0.02, 0.06, 0.03); }

/// Floor at 0 with random blocks (heights 2–7 cm) and `unknown` unknown cells; seed-determined.
g::HeightMap blocksMap(int rows, int cols, unsigned seed, int blocks = 10, int unknown = 0) {
  g::HeightMap map;
  map.frame.resolution_m = kRes;
  map.height_m = cv::Mat(rows, cols, CV_32F, cv::Scalar(0));
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> ur(0, rows - 1), uc(0, cols - 1), us(3, 14);
  std::uniform_real_distribution<float> uh(0.02f, 0.07f);
  for (int k = 0; k < blocks; ++k) {
    const cv::Rect r(uc(rng), ur(rng), us(rng), us(rng));
    map.height_m(r & cv::Rect(0, 0, cols, rows)).setTo(uh(rng));
  }
  for (int k = 0; k < unknown; ++k)
    map.height_m.at<float>(ur(rng), uc(rng)) = std::numeric_limits<float>::quiet_NaN();
  return map;
}

/// Σ_t H(t) O(p + t) at map cell (row, col) by direct summation, in double.
double bruteSum(const cv::Mat& padded_mask, const cv::Mat& tmpl, int row, int col) {
  double sum = 0;
  for (int i = 0; i < tmpl.rows; ++i) {
    for (int j = 0; j < tmpl.cols; ++j)
      sum += static_cast<double>(tmpl.at<float>(i, j)) * padded_mask.at<float>(row + i, col + j);
  }
  return sum;
}

enum class Kind { Fft, Box, EigenGrid, EigenLinear, EigenFit };

struct EngineParam {
  const char* label;
  Kind kind;
  bool three_finger;
};

std::string paramName(const testing::TestParamInfo<EngineParam>& info) { return info.param.label; }

/// The eigen bank of a hand at kRes: full rank (every component), or the
/// components holding 70 % of the templates' energy; built once per run.
std::shared_ptr<const g::EigenBank> bankFor(bool three_finger, bool full_rank) {
  static std::map<std::pair<bool, bool>, std::shared_ptr<const g::EigenBank>> banks;
  auto& bank = banks[{three_finger, full_rank}];
  if (!bank) {
    g::EigenBankOptions o;
    o.resolution_m = kRes;
    // 25 × 25 px templates of the parallel hand: full rank is 324 components.
    o.eigen_count = full_rank ? 324 : 0;
    o.contribution_ratio = full_rank ? 0 : 0.7;
    bank = std::make_shared<const g::EigenBank>(
        g::EigenBank::build(three_finger ? threeFingerHand() : parallelHand(), o));
  }
  return bank;
}

class EveryEngine : public testing::TestWithParam<EngineParam> {
 protected:
  g::HandModel hand() const { return GetParam().three_finger ? threeFingerHand() : parallelHand(); }
  bool exact() const { return GetParam().kind == Kind::Fft || GetParam().kind == Kind::Box; }

  /// The engine of the parameter; eigen engines on the full-rank bank when `full_rank`.
  std::unique_ptr<g::ResponseEngine> make(bool full_rank = false) const {
    const EngineParam& p = GetParam();
    switch (p.kind) {
      case Kind::Fft:
        return g::makeExactEngine(hand(), kRes);
      case Kind::Box:
        return g::makeBoxEngine(hand(), kRes);
      case Kind::EigenGrid:
        return g::makeEigenEngine(bankFor(p.three_finger, full_rank), g::EigenfunctionKind::Grid);
      case Kind::EigenLinear:
        return g::makeEigenEngine(bankFor(p.three_finger, full_rank),
                                  g::EigenfunctionKind::Bilinear);
      case Kind::EigenFit:
        return g::makeEigenEngine(bankFor(p.three_finger, full_rank),
                                  g::EigenfunctionKind::Continuous);
    }
    return nullptr;
  }

  std::vector<g::LevelMasks> masksFor(const g::HeightMap& map, int pad,
                                      const std::vector<double>& levels) const {
    std::vector<g::LevelMasks> out;
    for (double h : levels)
      out.push_back(g::makeLevelMasks(map, h, hand().insertionDepth_m(), pad, true));
    return out;
  }
};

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

}  // namespace

// What an engine is: its name, the template radius and resolution of its
// hand (TemplateBank's), and its level batches.
TEST_P(EveryEngine, TraitsAreTheHandsAndTheKinds) {
  const auto engine = make();
  const g::TemplateBank bank(hand(), kRes);
  EXPECT_EQ(engine->padPx(), bank.radius_px());
  EXPECT_EQ(engine->resolution_m(), kRes);
  EXPECT_EQ(engine->name(), engine->traits().name);
  const char* names[] = {"exact", "exact-box", "eigen-grid", "eigen-linear", "eigen-fit"};
  EXPECT_EQ(engine->name(), names[static_cast<int>(GetParam().kind)]);
  EXPECT_EQ(g::isExactEngine(*engine), exact());
  const bool box = GetParam().kind == Kind::Box;
  EXPECT_EQ(engine->groupsStatesByAngle(), box);
  EXPECT_EQ(engine->levelBatchSize(), box ? 32 : 6);
  EXPECT_EQ(engine->levelBatchSizeFor(0.15e6), box ? 32 : 6);
  EXPECT_EQ(engine->levelBatchSizeFor(1e6), box ? 12 : 6);
}

/// The engines held to the exact responses: all but eigen-fit, whose fitted
/// eigenfunctions are not exact on the training states even at full rank.
class ExactEnoughEngine : public EveryEngine {};

// T and C against the exact responses, Σ_t H(t) O(p + t) with the rendered
// templates, on every cell: the FFT engine within its float rounding; the
// box engine at multiples of 90° (elsewhere it resamples the masks, see
// test_box_engine); the eigen grid and bilinear models at full rank on the
// states of their training grid. And the contact area, the rendered
// template's (the eigen engines': its reconstruction).
TEST_P(ExactEnoughEngine, ResponsesMatchTheExactOnes) {
  const g::HeightMap map = blocksMap(36, 44, 5, 6, 10);
  const auto engine = make(true);
  const std::vector<double> level_m{0.06, 0.045, 0.03};
  const auto levels = masksFor(map, engine->padPx(), level_m);
  engine->setLevels(levels);
  std::vector<g::HandState> states;
  if (exact()) {
    for (double angle : {0.0, M_PI / 2, M_PI, 3 * M_PI / 2}) {
      for (double width : {0.02, 0.033, 0.047, 0.06}) states.push_back({width, angle});
    }
    if (GetParam().kind == Kind::Fft) {
      for (const g::HandState s : {g::HandState{0.037, 0.3}, g::HandState{0.06, 2.0}})
        states.push_back(s);
    }
  } else {
    const g::TrainingGrid& grid = bankFor(GetParam().three_finger, true)->grid();
    for (int s = 0; s < grid.states(); s += 23)
      states.push_back({grid.width_m(s / grid.n_angles), grid.angle_rad(s % grid.n_angles)});
  }
  const g::TemplateBank bank(hand(), kRes);
  double worst = 0;
  for (const g::HandState& state : states) {
    const g::TemplatePair tmpl = bank.render(state);
    const Maps m = collect(*engine, state);
    ASSERT_EQ(m.t.size(), level_m.size());
    for (std::size_t l = 0; l < level_m.size(); ++l) {
      ASSERT_EQ(m.t[l].size(), map.height_m.size());
      for (int r = 0; r < map.rows(); ++r) {
        for (int c = 0; c < map.cols(); ++c) {
          worst = std::max(
              {worst,
               std::abs(m.t[l].at<float>(r, c) - bruteSum(levels[l].contact, tmpl.contact, r, c)),
               std::abs(m.c[l].at<float>(r, c) -
                        bruteSum(levels[l].collision, tmpl.collision, r, c))});
        }
      }
    }
    if (exact()) {
      EXPECT_EQ(engine->contactArea(state), cv::sum(tmpl.contact)[0]);
    } else {
      EXPECT_NEAR(engine->contactArea(state), cv::sum(tmpl.contact)[0], 1e-3);
    }
  }
  std::printf("[ report ] %s: max |T - exact|, |C - exact| = %.2e cells on %zu states\n",
              GetParam().label, worst, states.size());
  EXPECT_LT(worst, 2e-3);
}

namespace {

/// The levels of GraspableBatchEqualsTheBinarisedResponses on `map`: contact
/// on much of the map, on a few blocks, on the highest block's top only, and
/// on none (the blocks are lower than 7 cm); contact on the padding's corner
/// and edge only (beyond the cells the map samples) plus one block inside; a
/// collision mask that is not 0/1 (the box engine then sums its collision
/// side on the whole turned grid, not near contact only); and a contact mask
/// that is not 0/1 (half a cell of contact on a block edge: the box engine
/// gathers it as floats, not as the bytes of a 0/1 mask).
std::vector<g::LevelMasks> graspableBatchMasks(const g::HeightMap& map, const g::HandModel& hand,
                                               int pad) {
  std::vector<g::LevelMasks> masks;
  for (double level : {0.02, 0.045, 0.066, 0.0695, 0.08})
    masks.push_back(g::makeLevelMasks(map, level, hand.insertionDepth_m(), pad, true));
  g::LevelMasks edge = masks[1];
  edge.contact = cv::Mat::zeros(edge.contact.size(), CV_32F);
  edge.contact(cv::Rect(0, 0, pad, pad / 2)).setTo(1.0f);
  edge.contact(cv::Rect(edge.contact.cols - 3, pad, 3, 9)).setTo(1.0f);
  edge.contact(cv::Rect(pad + 20, pad + 25, 6, 4)).setTo(1.0f);
  masks.push_back(edge);
  g::LevelMasks partial = masks[1];
  partial.collision = masks[1].collision.clone();  // its own data: masks[1] and `edge` stay 0/1
  partial.collision(cv::Rect(pad + 10, pad + 12, 9, 7)).setTo(0.375f);
  partial.collision(cv::Rect(pad + 40, pad + 30, 5, 11)).setTo(0.6f);
  masks.push_back(partial);
  g::LevelMasks half = masks[2];
  half.contact = masks[2].contact.clone();
  half.contact(cv::Rect(pad + 20, pad + 25, 3, 2)).setTo(0.5f);
  masks.push_back(half);
  return masks;
}

struct GraspableOut {
  cv::Mat b;
  cv::Rect box;
  cv::Size size;
  bool any_contact = false;
  bool seen = false;
};

/// B of every state on every level of the batch set on `engine`: by the
/// engine's graspableBatch() (`own`) or by ResponseEngine's default, which
/// binarises responsesBatch()'s full maps.
std::vector<GraspableOut> graspableMaps(const g::ResponseEngine& engine, bool own,
                                        const std::vector<g::HandState>& states,
                                        std::size_t n_levels, float bar, float tol) {
  const std::vector<float> bars(states.size(), bar);
  std::vector<GraspableOut> out(n_levels * states.size());
  auto sink = [&](int s, int level, const g::ResponseEngine::GraspableMap& m) {
    GraspableOut& o = out[n_levels * static_cast<std::size_t>(s) + static_cast<std::size_t>(level)];
    o.b = m.b.clone();
    o.box = m.box;
    o.size = m.size;
    o.any_contact = m.any_contact;
    o.seen = true;
  };
  const int n = static_cast<int>(states.size());
  if (own) {
    engine.graspableBatch(states.data(), n, bars.data(), tol, sink);
  } else {
    engine.ResponseEngine::graspableBatch(states.data(), n, bars.data(), tol, sink);
  }
  return out;
}

struct GraspableCounts {
  int graspable_maps = 0, contact_maps = 0, maps = 0;
};

/// graspableMaps() by the engine and by the default, equal bit for bit, at
/// every bar and tolerance.
void expectTheDefaultsMaps(const g::ResponseEngine& engine, const std::vector<g::HandState>& states,
                           std::size_t n_levels, const std::vector<float>& bars,
                           const std::vector<float>& tols, GraspableCounts& counts) {
  for (float bar : bars) {
    for (float tol : tols) {
      const std::vector<GraspableOut> own = graspableMaps(engine, true, states, n_levels, bar, tol);
      const std::vector<GraspableOut> ref =
          graspableMaps(engine, false, states, n_levels, bar, tol);
      for (std::size_t i = 0; i < own.size(); ++i) {
        SCOPED_TRACE("bar " + std::to_string(bar) + ", tolerance " + std::to_string(tol) +
                     ", map " + std::to_string(i));
        ASSERT_TRUE(own[i].seen && ref[i].seen);
        EXPECT_EQ(own[i].size, ref[i].size);
        EXPECT_EQ(own[i].any_contact, ref[i].any_contact);
        ASSERT_EQ(own[i].box, ref[i].box);
        if (!ref[i].box.empty()) {
          EXPECT_EQ(cv::norm(own[i].b, ref[i].b, cv::NORM_INF), 0.0);
        }
        ++counts.maps;
        counts.contact_maps += ref[i].any_contact;
        counts.graspable_maps += !ref[i].box.empty();
      }
    }
  }
}

}  // namespace

// graspableBatch() must give the B (and the any-contact flag) of the default,
// which binarises responsesBatch()'s full maps, bit for bit. The exact
// engines override it (the box engine works near contact only; the FFT engine
// skips C where no T reaches the bar and T on levels without contact): for
// contact bars from none (0, where even the cells off the box engine's
// turned grid pass) to unreachable, with and without a collision tolerance,
// at angles on and off the axes.
TEST_P(EveryEngine, GraspableBatchEqualsTheBinarisedResponses) {
  const g::HeightMap map = blocksMap(60, 80, 7);
  const auto engine = make();
  const std::vector<g::LevelMasks> masks = graspableBatchMasks(map, hand(), engine->padPx());
  GraspableCounts counts;
  // Once as they are; four times (32 levels: the box engine's one 64-bit word
  // per cell holds them all, the last contact and collision masks in the top
  // bits of its halves); and five times, more levels than the word holds (it
  // then gathers each level's masks on their own).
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
    engine->setLevels(batch);
    std::vector<g::HandState> states = g::makeStateGrid(hand(), 0.01, 0.35);
    // Angles a hair off the axes (cos or sin about 1e-12: cells whose node
    // coordinates fall a rounding step below an integer) and openings whose
    // half is no whole number of cells (fractional rectangle edges).
    for (double angle : {1e-12, M_PI / 2 - 1e-12, M_PI / 4}) {
      for (double width : {0.0213, 0.0351, 0.0599}) states.push_back({width, angle});
    }
    // (The large batches at two bars and one tolerance: they test the gather, not the bars.)
    const std::vector<float> bars = copies == 1 ? std::vector<float>{0.0f, 0.5f, 4.0f, 30.0f, 1e9f}
                                                : std::vector<float>{0.5f, 4.0f};
    const std::vector<float> tols =
        copies == 1 ? std::vector<float>{0.0f, 0.25f, 3.0f} : std::vector<float>{0.25f};
    expectTheDefaultsMaps(*engine, states, batch.size(), bars, tols, counts);
  }
  // The cases are not vacuous: some maps have contact without B, some have B.
  EXPECT_GT(counts.graspable_maps, 0);
  EXPECT_GT(counts.contact_maps, counts.graspable_maps);
  EXPECT_LT(counts.graspable_maps, counts.maps);
}

// The refinement's windows: for the exact engines (their windows are
// TemplateEngine's, shared) the direct sum Σ_t H(t) O(p + t) with the rendered
// templates on every cell, also for the three-finger hand, whose templates
// are no rectangles; for the eigen engines (one small product per window
// row) the crops of their own full maps. Levels and windows outside the batch
// and the map are refused.
TEST_P(EveryEngine, WindowResponsesMatchTheirReference) {
  const g::HeightMap map = blocksMap(40, 52, 5);
  const auto engine = make();
  const auto levels = masksFor(map, engine->padPx(), {0.06, 0.03});
  engine->setLevels(levels);
  const g::TemplateBank bank(hand(), kRes);
  for (const g::HandState st :
       {g::HandState{0.037, 0.3}, g::HandState{0.06, 2.0}, g::HandState{0.02, 0.0}}) {
    const g::TemplatePair tmpl = bank.render(st);
    const Maps full = collect(*engine, st);
    double t_max = 0;
    for (const cv::Rect win :
         {cv::Rect(3, 5, 17, 9), cv::Rect(0, 0, 52, 40), cv::Rect(51, 39, 1, 1)}) {
      for (int li = 0; li < 2; ++li) {
        cv::Mat t, c;
        engine->windowResponses(st, li, win, t, c);
        ASSERT_EQ(t.size(), win.size());
        ASSERT_EQ(c.size(), win.size());
        if (!exact()) {
          EXPECT_LT(cv::norm(t, full.t[li](win), cv::NORM_INF), 1e-4);
          EXPECT_LT(cv::norm(c, full.c[li](win), cv::NORM_INF), 1e-4);
          continue;
        }
        const g::LevelMasks& level = levels[static_cast<std::size_t>(li)];
        for (int i = 0; i < win.height; ++i) {
          for (int j = 0; j < win.width; ++j) {
            const double bt = bruteSum(level.contact, tmpl.contact, win.y + i, win.x + j);
            const double bc = bruteSum(level.collision, tmpl.collision, win.y + i, win.x + j);
            ASSERT_NEAR(t.at<float>(i, j), bt, 1e-4 * std::max(1.0, bt)) << i << " " << j;
            ASSERT_NEAR(c.at<float>(i, j), bc, 1e-4 * std::max(1.0, bc)) << i << " " << j;
            t_max = std::max(t_max, bt);
          }
        }
      }
    }
    if (exact()) {
      EXPECT_GT(t_max, 1.0);  // the windows see contact
    }
  }
  const g::HandState state{0.0333, 0.4};
  cv::Mat t, c;
  EXPECT_THROW(engine->windowResponses(state, 2, cv::Rect(0, 0, 2, 2), t, c),
               std::invalid_argument);
  EXPECT_THROW(engine->windowResponses(state, -1, cv::Rect(0, 0, 2, 2), t, c),
               std::invalid_argument);
  EXPECT_THROW(engine->windowResponses(state, 0, cv::Rect(47, 0, 6, 2), t, c),
               std::invalid_argument);
  EXPECT_THROW(engine->windowResponses(state, 0, cv::Rect(0, 0, 0, 2), t, c),
               std::invalid_argument);
}

// windowGraspable() (the refinement's B; the exact engines compute C only
// where T reaches the bar) must be bit for bit the binarised
// windowResponses(), also where the bar leaves whole rows or the whole window
// without contact.
TEST_P(EveryEngine, WindowGraspableIsTheBinarisedWindow) {
  const g::HeightMap map = blocksMap(40, 52, 5);
  const auto engine = make();
  engine->setLevels(masksFor(map, engine->padPx(), {0.03, 0.05, 0.065}));
  int graspable_cells = 0, contact_cut_cells = 0;
  for (int li = 0; li < 3; ++li) {
    for (const g::HandState st :
         {g::HandState{0.037, 0.3}, g::HandState{0.06, 2.0}, g::HandState{0.02, 0.0}}) {
      for (const cv::Rect win :
           {cv::Rect(3, 5, 17, 9), cv::Rect(0, 0, 52, 40), cv::Rect(30, 20, 1, 20)}) {
        cv::Mat t, c;
        engine->windowResponses(st, li, win, t, c);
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
            engine->windowGraspable(st, li, win, bar, tol, b);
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
  // Both outcomes occur where T reaches the bar, so a C summed wrongly shows.
  EXPECT_GT(graspable_cells, 100);
  EXPECT_GT(contact_cut_cells, 100);
  cv::Mat b;
  EXPECT_THROW(
      engine->windowGraspable(g::HandState{0.04, 0.0}, 3, cv::Rect(0, 0, 4, 4), 0.5f, 0.0f, b),
      std::invalid_argument);
  EXPECT_THROW(
      engine->windowGraspable(g::HandState{0.04, 0.0}, 0, cv::Rect(50, 0, 4, 4), 0.5f, 0.0f, b),
      std::invalid_argument);
}

// One block inside the window: B = [T > 0] ends inside it on every side, so
// the reach of the contact is checked at all four edges.
TEST_P(EveryEngine, WindowGraspableReachesAsFarAsTheContact) {
  g::HeightMap block;
  block.frame.resolution_m = kRes;
  block.height_m = cv::Mat(40, 52, CV_32F, cv::Scalar(0));
  block.height_m(cv::Rect(22, 17, 6, 4)).setTo(0.05f);
  const auto engine = make();
  engine->setLevels(masksFor(block, engine->padPx(), {0.04}));
  const cv::Rect win(0, 0, 52, 40);
  for (const g::HandState st :
       {g::HandState{0.037, 0.3}, g::HandState{0.06, 2.0}, g::HandState{0.02, 0.0}}) {
    cv::Mat t, c, b;
    engine->windowResponses(st, 0, win, t, c);
    engine->windowGraspable(st, 0, win, 1e-3f, 1e9f, b);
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

// responses() of single states and responsesBatch() of blocks of states,
// called from several threads at once, equal one thread's bit for bit.
TEST_P(EveryEngine, ResponsesFromSeveralThreadsEqualOneThreads) {
  const g::HeightMap map = blocksMap(60, 80, 21);
  const auto engine = make();
  engine->setLevels(masksFor(map, engine->padPx(), {0.03, 0.05}));
  const std::vector<g::HandState> states = g::makeStateGrid(hand(), 0.01, 0.35);
  // Maps of states[first, first + count) by responsesBatch(), or one by one by responses().
  auto run = [&](std::size_t first, std::size_t count, bool batch) {
    std::vector<cv::Mat> out(2 * count);
    if (batch) {
      engine->responsesBatch(&states[first], static_cast<int>(count),
                             [&](int s, int level, const cv::Mat& t, const cv::Mat& c) {
                               cv::hconcat(t, c, out[2 * static_cast<std::size_t>(s) + level]);
                             });
      return out;
    }
    for (std::size_t s = 0; s < count; ++s) {
      engine->responses(states[first + s], [&](int level, const cv::Mat& t, const cv::Mat& c) {
        cv::hconcat(t, c, out[2 * s + static_cast<std::size_t>(level)]);
      });
    }
    return out;
  };
  for (bool batch : {true, false}) {
    SCOPED_TRACE(batch ? "responsesBatch()" : "responses()");
    const std::vector<cv::Mat> one = run(0, states.size(), batch);
    std::vector<std::vector<cv::Mat>> parts(4);
    const std::size_t per = (states.size() + 3) / 4;
    std::vector<std::thread> pool;
    for (std::size_t w = 0; w < 4; ++w) {
      pool.emplace_back([&, w] {
        const std::size_t first = std::min(states.size(), w * per);
        parts[w] = run(first, std::min(per, states.size() - first), batch);
      });
    }
    for (auto& t : pool) t.join();
    std::size_t at = 0;
    for (const auto& part : parts) {
      for (const cv::Mat& m : part) {
        ASSERT_LT(at, one.size());
        ASSERT_FALSE(m.empty());
        EXPECT_EQ(cv::norm(m, one[at], cv::NORM_INF), 0.0) << "map " << at;
        ++at;
      }
    }
    EXPECT_EQ(at, one.size());
  }
}

// setLevels() refuses masks of sizes that differ within the batch or
// between contact and collision, of another type than CV_32F, with NaN or
// infinite values (also in the last cell of a view whose rows are apart),
// or smaller than the template; it takes a good batch, and an empty one
// releases it (no responses).
TEST_P(EveryEngine, SetLevelsRefusesBadMasks) {
  const auto engine = make();
  int calls = 0;
  auto count = [&] {
    engine->responses({0.03, 0}, [&](int, const cv::Mat&, const cv::Mat&) { ++calls; });
  };
  count();
  EXPECT_EQ(calls, 0);  // no levels yet
  const g::HeightMap map = blocksMap(20, 20, 9, 6, 10);
  auto good = masksFor(map, engine->padPx(), {0.05, 0.04});
  auto wrong_size = good;
  wrong_size[1].contact =
      cv::Mat(good[1].contact.rows + 1, good[1].contact.cols, CV_32F, cv::Scalar(0));
  wrong_size[1].collision = wrong_size[1].contact.clone();
  EXPECT_THROW(engine->setLevels(wrong_size), std::invalid_argument);
  auto mismatched = good;
  mismatched[0].collision =
      cv::Mat(good[0].contact.rows + 1, good[0].contact.cols, CV_32F, cv::Scalar(0));
  EXPECT_THROW(engine->setLevels(mismatched), std::invalid_argument);
  for (int type : {CV_64F, CV_8U}) {
    auto wrong_type = good;
    good[0].contact.convertTo(wrong_type[0].contact, type);
    good[0].collision.convertTo(wrong_type[0].collision, type);
    EXPECT_THROW(engine->setLevels(wrong_type), std::invalid_argument) << type;
  }
  auto with_nan = good;
  with_nan[0].collision = good[0].collision.clone();
  with_nan[0].collision.at<float>(3, 4) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(engine->setLevels(with_nan), std::invalid_argument);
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
  const int side = 2 * engine->padPx() + 1;
  std::vector<g::LevelMasks> too_small(1);
  too_small[0].contact = cv::Mat(side - 1, side + 4, CV_32F, cv::Scalar(0));
  too_small[0].collision = too_small[0].contact.clone();
  EXPECT_THROW(engine->setLevels(too_small), std::invalid_argument);
  // The smallest masks taken: one map cell per extra padded cell.
  std::vector<g::LevelMasks> smallest(1);
  smallest[0].contact = cv::Mat::zeros(side + 3, side + 4, CV_32F);
  smallest[0].collision = smallest[0].contact.clone();
  engine->setLevels(smallest);
  engine->responses({0.03, 0}, [&](int, const cv::Mat& t, const cv::Mat& c) {
    EXPECT_EQ(t.size(), cv::Size(4 + 1, 3 + 1));
    EXPECT_EQ(cv::norm(t, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(c, cv::NORM_INF), 0.0);
  });
  engine->setLevels(good);
  count();
  EXPECT_EQ(calls, 2);
  engine->setLevels({});
  count();
  EXPECT_EQ(calls, 2);
}

INSTANTIATE_TEST_SUITE_P(Engines, EveryEngine,
                         testing::Values(EngineParam{"Fft", Kind::Fft, false},
                                         EngineParam{"FftThreeFinger", Kind::Fft, true},
                                         EngineParam{"Box", Kind::Box, false},
                                         EngineParam{"EigenGrid", Kind::EigenGrid, false},
                                         EngineParam{"EigenLinear", Kind::EigenLinear, false},
                                         EngineParam{"EigenFit", Kind::EigenFit, false},
                                         EngineParam{"EigenFitThreeFinger", Kind::EigenFit, true}),
                         paramName);
INSTANTIATE_TEST_SUITE_P(Engines, ExactEnoughEngine,
                         testing::Values(EngineParam{"Fft", Kind::Fft, false},
                                         EngineParam{"FftThreeFinger", Kind::Fft, true},
                                         EngineParam{"Box", Kind::Box, false},
                                         EngineParam{"EigenGrid", Kind::EigenGrid, false},
                                         EngineParam{"EigenLinear", Kind::EigenLinear, false}),
                         paramName);
