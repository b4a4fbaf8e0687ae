// Tests of the graspability evaluation (state grid, masks, levels, FGE search).

#include "search/evaluator.h"
#include "search/response_engine.h"
#include <graspability/hand/hand_model.h>
#include <graspability/scene/height_map.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

namespace gr = graspability;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
const float kNaN = std::numeric_limits<float>::quiet_NaN();

gr::HandModel paperHand() { return gr::HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03); }

/// Floor at 0 with one box `box_cols` × `box_rows` cells, `height_m` high,
/// centred on the continuous cell coordinates (centre_col, centre_row).
gr::HeightMap boxMap(int rows, int cols, int box_cols, int box_rows, double height_m,
                     double res = 0.002) {
  gr::HeightMap map;
  map.frame.resolution_m = res;
  map.height_m = cv::Mat(rows, cols, CV_32F, cv::Scalar(0.0f));
  const int c0 = (cols - box_cols) / 2, r0 = (rows - box_rows) / 2;
  map.height_m(cv::Rect(c0, r0, box_cols, box_rows)).setTo(static_cast<float>(height_m));
  return map;
}

/// Angle distance modulo the period.
double angleDistance(double a, double b, double period) {
  double d = std::fmod(std::abs(a - b), period);
  return std::min(d, period - d);
}

void expectThrowsNaming(const std::function<void()>& f, const std::string& name) {
  try {
    f();
    ADD_FAILURE() << "no exception for " << name;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
  }
}

}  // namespace

// ---------------------------------------------------------------- state grid

TEST(StateGrid, PaperCounts) {
  const auto hand = paperHand();
  const auto coarse = gr::makeStateGrid(hand, 0.005, 5 * kDeg);
  EXPECT_EQ(coarse.size(), 9u * 36u);  // 324 states (paper)
  const auto fine = gr::makeStateGrid(hand, 0.001, 1 * kDeg);
  EXPECT_EQ(fine.size(), 41u * 180u);  // 7380 states
  // Order: width-major, index = a·n_angles + b.
  EXPECT_NEAR(coarse[0].opening_width_m, 0.02, 1e-12);
  EXPECT_NEAR(coarse[0].angle_rad, 0.0, 1e-12);
  EXPECT_NEAR(coarse[1].angle_rad, 5 * kDeg, 1e-12);
  EXPECT_NEAR(coarse[35].angle_rad, 175 * kDeg, 1e-9);
  EXPECT_NEAR(coarse[36].opening_width_m, 0.025, 1e-12);
  EXPECT_NEAR(coarse.back().opening_width_m, 0.06, 1e-12);
  for (const auto& s : fine) {
    EXPECT_GE(s.opening_width_m, 0.02 - 1e-12);
    EXPECT_LE(s.opening_width_m, 0.06 + 1e-12);
    EXPECT_GE(s.angle_rad, 0.0);
    EXPECT_LT(s.angle_rad, kPi);
  }
}

TEST(StateGrid, LastWidthClampedAndPeriodOfHand) {
  const auto hand = gr::HandModel::parallel(0.01, 0.02, 0.02, 0.062, 0.03);
  const auto states = gr::makeStateGrid(hand, 0.005, 30 * kDeg);
  // 20, 25, ..., 60, then 62 (clamped): 10 widths × 6 angles.
  ASSERT_EQ(states.size(), 60u);
  EXPECT_NEAR(states[48].opening_width_m, 0.060, 1e-12);
  EXPECT_NEAR(states[54].opening_width_m, 0.062, 1e-12);
  EXPECT_NEAR(states.back().opening_width_m, 0.062, 1e-12);
  const auto three = gr::HandModel::threeFinger(0.01, 0.02, 0.03, 0.03, 0.02);
  const auto s3 = gr::makeStateGrid(three, 0.005, 5 * kDeg);
  EXPECT_EQ(s3.size(), 24u);  // one width, 120° / 5°
  EXPECT_THROW(gr::makeStateGrid(hand, 0.0, 0.1), std::invalid_argument);
  EXPECT_THROW(gr::makeStateGrid(hand, -0.001, 0.1), std::invalid_argument);
  EXPECT_THROW(gr::makeStateGrid(hand, 0.005, 0.0), std::invalid_argument);
  EXPECT_THROW(gr::makeStateGrid(hand, std::nan(""), 0.1), std::invalid_argument);
  EXPECT_THROW(gr::makeStateGrid(hand, 0.005, std::numeric_limits<double>::infinity()),
               std::invalid_argument);
}

// ---------------------------------------------------------------- masks

TEST(LevelMasks, UnknownBackgroundAndPadding) {
  gr::HeightMap map;
  map.height_m = (cv::Mat_<float>(2, 3) << 0.05f, 0.02f, kNaN,  //
                  0.00f, 0.05f, 0.03f);
  map.background = (cv::Mat_<unsigned char>(2, 3) << 0, 0, 0,  //
                    0, 1, 0);
  const int pad = 2;
  const double h = 0.03, w = 0.015;  // O_t: O >= 0.03; O_c: O >= 0.015
  for (bool unknown_is_obstacle : {true, false}) {
    const gr::LevelMasks m = gr::makeLevelMasks(map, h, w, pad, unknown_is_obstacle);
    EXPECT_DOUBLE_EQ(m.level_m, h);
    ASSERT_EQ(m.contact.size(), cv::Size(3 + 2 * pad, 2 + 2 * pad));
    ASSERT_EQ(m.collision.size(), m.contact.size());
    ASSERT_EQ(m.contact.type(), CV_32F);
    const float unk = unknown_is_obstacle ? 1.0f : 0.0f;
    for (int r = 0; r < m.contact.rows; ++r) {
      for (int c = 0; c < m.contact.cols; ++c) {
        const int mr = r - pad, mc = c - pad;
        const bool inside = mr >= 0 && mr < 2 && mc >= 0 && mc < 3;
        if (!inside) {
          EXPECT_EQ(m.contact.at<float>(r, c), 0.0f);
          EXPECT_EQ(m.collision.at<float>(r, c), unk);
        }
      }
    }
    auto t = [&](int r, int c) { return m.contact.at<float>(r + pad, c + pad); };
    auto col = [&](int r, int c) { return m.collision.at<float>(r + pad, c + pad); };
    EXPECT_EQ(t(0, 0), 1.0f);
    EXPECT_EQ(col(0, 0), 1.0f);  // 0.05: above h
    EXPECT_EQ(t(0, 1), 0.0f);
    EXPECT_EQ(col(0, 1), 1.0f);  // 0.02: between h − w and h
    EXPECT_EQ(t(0, 2), 0.0f);
    EXPECT_EQ(col(0, 2), unk);  // unknown
    EXPECT_EQ(t(1, 0), 0.0f);
    EXPECT_EQ(col(1, 0), 0.0f);  // floor
    EXPECT_EQ(t(1, 1), 0.0f);
    EXPECT_EQ(col(1, 1), 1.0f);  // background: never contact
    EXPECT_EQ(t(1, 2), 1.0f);
    EXPECT_EQ(col(1, 2), 1.0f);  // exactly... >= h
  }
  EXPECT_THROW(gr::makeLevelMasks(map, h, w, -1, true), std::invalid_argument);
  EXPECT_THROW(gr::makeLevelMasks(map, std::nan(""), w, 1, true), std::invalid_argument);
  EXPECT_THROW(gr::makeLevelMasks(map, h, -0.01, 1, true), std::invalid_argument);
  gr::HeightMap bad = map;
  bad.background = cv::Mat::zeros(3, 3, CV_8U);
  EXPECT_THROW(gr::makeLevelMasks(bad, h, w, 1, true), std::invalid_argument);
  bad = map;
  bad.height_m = cv::Mat::zeros(2, 3, CV_64F);
  EXPECT_THROW(gr::makeLevelMasks(bad, h, w, 1, true), std::invalid_argument);
}

// The variable-insertion masks (support, clearance, minimum grip, shadow
// ceiling, background) on every cell of a random map with unknown and
// infinite heights and heights on the rule's bounds, against the rule of
// level_masks.h written out per cell in the map's float precision.
TEST(LevelMasks, VariableInsertionFollowsTheRuleOnEveryCell) {
  std::mt19937 rng(7);
  const int rows = 23, cols = 37, pad = 3;
  const float level = 0.04f;
  std::vector<float> special{kNaN,
                             std::numeric_limits<float>::infinity(),
                             -std::numeric_limits<float>::infinity(),
                             level,
                             level - 0.015f,
                             0.0f,
                             -0.0f};
  std::uniform_real_distribution<float> height(-0.01f, 0.08f);
  gr::HeightMap map;
  map.height_m.create(rows, cols, CV_32F);
  map.background = cv::Mat::zeros(rows, cols, CV_8U);
  map.support_m.create(rows, cols, CV_32F);
  map.unknown_ceiling_m.create(rows, cols, CV_32F);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int pick = static_cast<int>(rng() % 12);
      map.height_m.at<float>(r, c) = pick < static_cast<int>(special.size())
                                         ? special[static_cast<std::size_t>(pick)]
                                         : height(rng);
      map.background.at<unsigned char>(r, c) = rng() % 5 == 0 ? 1 : 0;
      map.support_m.at<float>(r, c) = height(rng) * 0.5f;
      map.unknown_ceiling_m.at<float>(r, c) = height(rng);
    }
  }
  gr::LevelMaskParams p;
  p.insertion_depth_m = 0.015;
  p.min_grip_depth_m = 0.006;
  p.floor_clearance_m = 0.002;
  p.constant_support_m = 0.01;
  int contact = 0, collision = 0, cells = 0;
  for (const bool use_support : {true, false}) {
    for (const bool use_ceiling : {true, false}) {
      for (const bool use_background : {true, false}) {
        for (const bool unknown_is_obstacle : {true, false}) {
          gr::HeightMap m = map;
          if (!use_support) m.support_m = cv::Mat();
          if (!use_ceiling) m.unknown_ceiling_m = cv::Mat();
          if (!use_background) m.background = cv::Mat();
          p.unknown_is_obstacle = unknown_is_obstacle;
          const gr::LevelMasks masks = gr::makeLevelMasks(m, level, pad, p);
          const float deepest = static_cast<float>(level - p.insertion_depth_m);
          const float grip = static_cast<float>(p.min_grip_depth_m);
          const float clearance = static_cast<float>(p.floor_clearance_m);
          for (int r = 0; r < rows; ++r) {
            for (int c = 0; c < cols; ++c) {
              const float support = use_support ? m.support_m.at<float>(r, c)
                                                : static_cast<float>(p.constant_support_m);
              const float stop = std::max(deepest, support + clearance);
              const bool grips = level - stop >= grip - 1e-6f;
              const float h = m.height_m.at<float>(r, c);
              float want_t = 0.0f, want_c = 0.0f;
              if (!std::isfinite(h)) {
                if (use_ceiling) {
                  const float unknown_stop =
                      std::max(stop, m.unknown_ceiling_m.at<float>(r, c) + clearance);
                  want_c = level - unknown_stop >= grip - 1e-6f ? 0.0f : 1.0f;
                } else {
                  want_c = unknown_is_obstacle ? 1.0f : 0.0f;
                }
              } else {
                const bool background = use_background && m.background.at<unsigned char>(r, c) != 0;
                want_t = !background && grips && h >= level ? 1.0f : 0.0f;
                want_c = h >= stop ? 1.0f : 0.0f;
              }
              ASSERT_EQ(masks.contact.at<float>(r + pad, c + pad), want_t)
                  << r << " " << c << " h " << h;
              ASSERT_EQ(masks.collision.at<float>(r + pad, c + pad), want_c)
                  << r << " " << c << " h " << h;
              contact += want_t > 0;
              collision += want_c > 0;
              ++cells;
            }
          }
        }
      }
    }
  }
  // Not vacuous: both masks take both values.
  EXPECT_GT(contact, 0);
  EXPECT_LT(collision, cells);
  EXPECT_GT(collision, contact);
}

// ---------------------------------------------------------------- levels, sigma

TEST(Levels, FromTopDownWhileFingertipsStayAboveTheFloor) {
  const auto hand = paperHand();  // w = 30 mm
  gr::SearchParams p;             // Δh = 5 mm
  const auto map = boxMap(40, 40, 10, 10, 0.05);
  const auto levels = gr::makeLevels(map, hand, p);
  // 50, 45, 40, 35 mm; at 30 mm the fingertips would reach the floor.
  ASSERT_EQ(levels.size(), 4u);
  for (std::size_t k = 0; k < levels.size(); ++k) EXPECT_NEAR(levels[k], 0.05 - 0.005 * k, 1e-6);
  p.max_levels = 2;
  EXPECT_EQ(gr::makeLevels(map, hand, p).size(), 2u);
  p.max_levels = 12;
  // A low object: still one level.
  EXPECT_EQ(gr::makeLevels(boxMap(40, 40, 10, 10, 0.01), hand, p).size(), 1u);
  // The top ignores background cells (a high wall marked as background).
  gr::HeightMap walled = map;
  walled.height_m.at<float>(0, 0) = 0.2f;
  walled.background = cv::Mat::zeros(40, 40, CV_8U);
  walled.background.at<unsigned char>(0, 0) = 1;
  const auto wl = gr::makeLevels(walled, hand, p);
  ASSERT_FALSE(wl.empty());
  EXPECT_NEAR(wl[0], 0.05, 1e-6);
  // Nothing known, or only background: no level.
  gr::HeightMap unknown = map;
  unknown.height_m.setTo(kNaN);
  EXPECT_TRUE(gr::makeLevels(unknown, hand, p).empty());
  gr::HeightMap all_bg = map;
  all_bg.background = cv::Mat(40, 40, CV_8U, cv::Scalar(1));
  EXPECT_TRUE(gr::makeLevels(all_bg, hand, p).empty());
  p.level_step_m = 0;
  EXPECT_THROW(gr::makeLevels(map, hand, p), std::invalid_argument);
  p.level_step_m = 0.005;
  p.max_levels = 0;
  EXPECT_THROW(gr::makeLevels(map, hand, p), std::invalid_argument);
}

TEST(SmoothingSigma, DefaultAndExplicit) {
  const auto hand = paperHand();
  gr::SearchParams p;
  EXPECT_NEAR(gr::smoothingSigma_m(p, hand), 0.5 * 0.02 + 0.25 * 0.06, 1e-12);
  p.smoothing_sigma_m = 0.007;
  EXPECT_DOUBLE_EQ(gr::smoothingSigma_m(p, hand), 0.007);
  p.smoothing_sigma_m = std::nan("");
  EXPECT_THROW(gr::smoothingSigma_m(p, hand), std::invalid_argument);
}

// ---------------------------------------------------------------- FGE search

class BoxSearch : public ::testing::Test {
 protected:
  // 200 × 260 mm at 2 mm; box 40 mm along x (columns) × 120 mm along y, 50 mm high,
  // centred on the cell corner (50, 65).
  gr::HandModel hand = paperHand();
  gr::HeightMap map = boxMap(130, 100, 20, 60, 0.05);
  std::unique_ptr<gr::ResponseEngine> engine = gr::makeExactEngine(hand, 0.002);
};

TEST_F(BoxSearch, BestGraspIsAcrossTheShortSideAtTheCentre) {
  const auto states = gr::makeStateGrid(hand, 0.005, 5 * kDeg);
  gr::SearchParams p;
  p.threads = 2;
  const auto cands = gr::evaluateGraspability(map, hand, states, *engine, p);
  ASSERT_FALSE(cands.empty());
  const gr::Candidate& best = cands.front();
  EXPECT_NEAR(best.col, 50.0, 2.0);
  EXPECT_NEAR(best.row, 65.0, 2.0);
  // Closing axis along x, across the 40 mm side.
  EXPECT_LE(angleDistance(best.state.angle_rad, 0.0, kPi), 10 * kDeg) << best.state.angle_rad;
  EXPECT_GT(best.state.opening_width_m, 0.04);
  EXPECT_EQ(best.level_index, 0);
  EXPECT_NEAR(best.level_m, 0.05, 1e-6);
  EXPECT_DOUBLE_EQ(best.resolution_m, 0.002);
  ASSERT_GE(best.state_index, 0);
  EXPECT_EQ(states[best.state_index].opening_width_m, best.state.opening_width_m);
  EXPECT_EQ(states[best.state_index].angle_rad, best.state.angle_rad);
  // Sorted, above min_score, at cell centres, at most max_peaks_per_map per (state, level).
  std::map<std::pair<int, int>, int> per_map;
  for (std::size_t i = 0; i < cands.size(); ++i) {
    EXPECT_GE(cands[i].score, p.min_score);
    EXPECT_LE(cands[i].score, 1.0 + 1e-6);
    EXPECT_DOUBLE_EQ(cands[i].col - std::floor(cands[i].col), 0.5);
    if (i > 0) {
      EXPECT_GE(cands[i - 1].score, cands[i].score);
    }
    ++per_map[{cands[i].state_index, cands[i].level_index}];
  }
  for (const auto& [key, n] : per_map) EXPECT_LE(n, p.max_peaks_per_map);
  // No grasp with an opening narrower than the box can be collision-free on it:
  // every candidate at the box centre region grasps across and is wider than 40 mm.
  for (const auto& c : cands) {
    if (std::abs(c.col - 50) < 3 && std::abs(c.row - 65) < 3) {
      EXPECT_GT(c.state.opening_width_m, 0.04) << c.state.angle_rad;
    }
  }
}

TEST_F(BoxSearch, IdenticalForOneAndTwoThreads) {
  const auto states = gr::makeStateGrid(hand, 0.01, 15 * kDeg);
  gr::SearchParams p;
  p.threads = 1;
  const auto a = gr::evaluateGraspability(map, hand, states, *engine, p);
  p.threads = 2;
  const auto b = gr::evaluateGraspability(map, hand, states, *engine, p);
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].col, b[i].col);
    EXPECT_EQ(a[i].row, b[i].row);
    EXPECT_EQ(a[i].state_index, b[i].state_index);
    EXPECT_EQ(a[i].level_index, b[i].level_index);
    EXPECT_EQ(a[i].score, b[i].score);
  }
}

TEST_F(BoxSearch, EarlyStopKeepsOnlyTheFirstSuccessfulLevel) {
  const auto states = gr::makeStateGrid(hand, 0.01, 15 * kDeg);
  gr::SearchParams p;
  p.threads = 2;
  const auto all = gr::evaluateGraspability(map, hand, states, *engine, p);
  std::set<int> levels_all;
  for (const auto& c : all) levels_all.insert(c.level_index);
  EXPECT_EQ(levels_all.size(), 4u);  // every level of the box yields grasps
  p.stop_score = p.min_score;
  const auto stopped = gr::evaluateGraspability(map, hand, states, *engine, p);
  ASSERT_FALSE(stopped.empty());
  std::vector<gr::Candidate> level0;
  for (const auto& c : all) {
    if (c.level_index == 0) level0.push_back(c);
  }
  ASSERT_EQ(stopped.size(), level0.size());
  for (std::size_t i = 0; i < stopped.size(); ++i) {
    EXPECT_EQ(stopped[i].level_index, 0);
    EXPECT_EQ(stopped[i].score, level0[i].score);
    EXPECT_EQ(stopped[i].col, level0[i].col);
    EXPECT_EQ(stopped[i].row, level0[i].row);
    EXPECT_EQ(stopped[i].state_index, level0[i].state_index);
  }
  // A bar never reached: all levels are searched.
  p.stop_score = 1.5;
  EXPECT_EQ(gr::evaluateGraspability(map, hand, states, *engine, p).size(), all.size());
}

TEST(FgeSearch, BoxWiderThanTheHandIsOnlyGraspedAtItsCorners) {
  const auto hand = paperHand();
  const auto map = boxMap(120, 120, 40, 40, 0.05);  // 80 × 80 mm > 60 mm opening, corners at 40/80
  auto engine = gr::makeExactEngine(hand, 0.002);
  gr::SearchParams p;
  p.threads = 2;
  const auto states = gr::makeStateGrid(hand, 0.01, 15 * kDeg);
  // With the half-gap bar (the object fills half of the gap,
  // min_contact_ratio = 0.5) a corner pinch does not count: no grasp at all.
  p.min_contact_ratio = 0.5;
  EXPECT_TRUE(gr::evaluateGraspability(map, hand, states, *engine, p).empty());
  // With the default area bar (thin parts, issue 14), as with any low bar,
  // FGE can only pinch a corner: both fingers off the box, the closing axis
  // across the corner's bisector.
  p.min_contact_ratio = gr::SearchParams{}.min_contact_ratio;
  const auto cands = gr::evaluateGraspability(map, hand, states, *engine, p);
  ASSERT_FALSE(cands.empty());
  for (const auto& c : cands) {
    const double cx = c.col < 60 ? 40 : 80, cy = c.row < 60 ? 40 : 80;
    EXPECT_LT(std::hypot(c.col - cx, c.row - cy), 8.0) << c.col << "," << c.row;
    const double bisector = std::atan2(60 - cy, 60 - cx);
    EXPECT_LE(angleDistance(c.state.angle_rad, bisector + kPi / 2, kPi), 30 * kDeg + 1e-9)
        << c.col << "," << c.row << " " << c.state.angle_rad / kDeg;
  }
}

// Only the neighbourhood of the cells that may hold a grasp centre is searched
// (isGraspTarget()): the same scene with 60 cells of a container's floor
// (labelled, never a target) added around it gives the same best grasps (the
// search window's margin covers the template and the Gaussian), every
// candidate lies on a target cell, and a map without targets gives none.
TEST(FgeSearch, LabelledBorderIsNotSearchedAndDoesNotChangeTheGrasps) {
  const gr::HandModel hand = paperHand();
  // The box with floor far enough around it that no hand near it reaches
  // the map's edge (outside the map is an obstacle).
  const gr::HeightMap plain = boxMap(120, 110, 20, 30, 0.05);
  gr::HeightMap bordered = boxMap(120 + 120, 110 + 120, 20, 30, 0.05);
  bordered.background =
      cv::Mat(bordered.height_m.size(), CV_8UC1, cv::Scalar(gr::kBackgroundContainer));
  bordered.background(cv::Rect(60, 60, 110, 120)).setTo(0);
  auto engine = gr::makeExactEngine(hand, 0.002);
  const auto states = gr::makeStateGrid(hand, 0.010, 15 * kDeg);
  gr::SearchParams p;
  p.threads = 2;
  p.max_levels = 3;
  p.max_peaks_per_map = 1;
  const auto a = gr::evaluateGraspability(plain, hand, states, *engine, p);
  const auto b = gr::evaluateGraspability(bordered, hand, states, *engine, p);
  ASSERT_FALSE(a.empty());
  ASSERT_FALSE(b.empty());
  for (const gr::Candidate& c : b) {
    const int col = static_cast<int>(std::floor(c.col)), row = static_cast<int>(std::floor(c.row));
    EXPECT_TRUE(gr::isGraspTarget(bordered.background.at<unsigned char>(row, col)))
        << "candidate at (" << c.col << ", " << c.row << ")";
  }
  // The best grasps agree (FFT sizes differ, so scores within float rounding).
  const std::size_t n = std::min<std::size_t>(5, std::min(a.size(), b.size()));
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_NEAR(b[i].col - 60.0, a[i].col, 1e-9) << i;
    EXPECT_NEAR(b[i].row - 60.0, a[i].row, 1e-9) << i;
    EXPECT_EQ(b[i].state_index, a[i].state_index) << i;
    EXPECT_EQ(b[i].level_index, a[i].level_index) << i;
    EXPECT_NEAR(b[i].score, a[i].score, 1e-4) << i;
  }
  // Everything labelled: nothing to search.
  gr::HeightMap none = bordered;
  none.background = cv::Mat(none.height_m.size(), CV_8UC1, cv::Scalar(gr::kBackgroundMask));
  EXPECT_TRUE(gr::evaluateGraspability(none, hand, states, *engine, p).empty());
}

TEST(FgeSearch, UnknownCellsBlockWhenObstacle) {
  // The box is ringed by unknown cells where the fingers would go.
  const auto hand = paperHand();
  auto map = boxMap(130, 100, 20, 60, 0.05);
  for (int r = 0; r < 130; ++r) {
    for (int c = 0; c < 100; ++c) {
      const bool in_box = c >= 40 && c < 60 && r >= 35 && r < 95;
      if (!in_box) map.height_m.at<float>(r, c) = kNaN;
    }
  }
  auto engine = gr::makeExactEngine(hand, 0.002);
  gr::SearchParams p;
  p.threads = 2;
  const auto states = gr::makeStateGrid(hand, 0.01, 15 * kDeg);
  EXPECT_TRUE(gr::evaluateGraspability(map, hand, states, *engine, p).empty());
  p.unknown_is_obstacle = false;
  const auto cands = gr::evaluateGraspability(map, hand, states, *engine, p);
  ASSERT_FALSE(cands.empty());
  EXPECT_NEAR(cands.front().col, 50.0, 2.0);
  EXPECT_NEAR(cands.front().row, 65.0, 2.0);
}

TEST(FgeSearch, MatchesBruteForcePipelineOnRandomMap) {
  // Independent pipeline from the engine's responses: B over the whole map, a
  // whole-map Gaussian (cv::GaussianBlur in float, constant-0 border), peaks =
  // cells >= their 8 neighbours. The search sums G over B's 1s in double, so
  // the two agree up to float rounding, and where G ties exactly (symmetric
  // patterns of B, often on these blocks) the rounding picks the peak: each
  // candidate is a peak of this G up to that rounding.
  const auto hand = gr::HandModel::parallel(0.006, 0.01, 0.012, 0.024, 0.012);
  gr::HeightMap map;
  map.frame.resolution_m = 0.002;
  map.height_m = cv::Mat(48, 44, CV_32F, cv::Scalar(0.0f));
  std::mt19937 rng(77);
  for (int b = 0; b < 6; ++b) {
    const int r = rng() % 40, c = rng() % 36, h = 3 + rng() % 8, w = 3 + rng() % 8;
    map.height_m(cv::Rect(c, r, std::min(w, 44 - c), std::min(h, 48 - r)))
        .setTo(0.015f + 0.001f * static_cast<float>(rng() % 15));
  }
  auto engine = gr::makeExactEngine(hand, 0.002);
  const auto states = gr::makeStateGrid(hand, 0.006, 30 * kDeg);
  gr::SearchParams p;
  p.threads = 2;
  p.max_peaks_per_map = 3;
  p.smoothing_sigma_m = 0.006;
  const auto cands = gr::evaluateGraspability(map, hand, states, *engine, p);
  ASSERT_FALSE(cands.empty());

  const auto levels = gr::makeLevels(map, hand, p);
  ASSERT_GE(levels.size(), 2u);
  const double sigma = p.smoothing_sigma_m / 0.002;
  const int half = static_cast<int>(std::ceil(3 * sigma));
  int checked_maps = 0;
  for (std::size_t k = 0; k < levels.size(); ++k) {
    engine->setLevels({gr::makeLevelMasks(map, levels[k], hand.insertionDepth_m(), engine->padPx(),
                                          p.unknown_is_obstacle)});
    for (std::size_t s = 0; s < states.size(); ++s) {
      // The contact bar of SearchParams, written out: at least half a cell,
      // min_contact_area_m2 and min_contact_ratio of the gap.
      const double bar = std::max({0.5, p.min_contact_area_m2 / (0.002 * 0.002),
                                   p.min_contact_ratio * engine->contactArea(states[s])});
      std::vector<std::tuple<double, int, int>> peaks;  // score, row, col
      cv::Mat g;
      engine->responses(states[s], [&](int, const cv::Mat& t, const cv::Mat& c) {
        cv::Mat b(t.size(), CV_32F);
        for (int r = 0; r < t.rows; ++r) {
          for (int q = 0; q < t.cols; ++q) {
            b.at<float>(r, q) = (t.at<float>(r, q) >= bar && c.at<float>(r, q) <= 0.5) ? 1.f : 0.f;
          }
        }
        cv::GaussianBlur(b, g, cv::Size(2 * half + 1, 2 * half + 1), sigma, sigma,
                         cv::BORDER_CONSTANT);
        for (int r = 0; r < g.rows; ++r) {
          for (int q = 0; q < g.cols; ++q) {
            const float v = g.at<float>(r, q);
            if (v < p.min_score) continue;
            bool max = true;
            for (int dr = -1; dr <= 1; ++dr) {
              for (int dq = -1; dq <= 1; ++dq) {
                const int rr = r + dr, qq = q + dq;
                if (rr >= 0 && rr < g.rows && qq >= 0 && qq < g.cols && g.at<float>(rr, qq) > v)
                  max = false;
              }
            }
            if (max) peaks.emplace_back(v, r, q);
          }
        }
      });
      std::vector<gr::Candidate> mine;
      for (const auto& c : cands) {
        if (c.level_index == static_cast<int>(k) && c.state_index == static_cast<int>(s))
          mine.push_back(c);
      }
      ASSERT_EQ(mine.empty(), peaks.empty()) << "level " << k << " state " << s;
      if (peaks.empty()) continue;
      ++checked_maps;
      EXPECT_LE(mine.size(), 3u);
      std::sort(peaks.rbegin(), peaks.rend());
      EXPECT_NEAR(mine.front().score, std::get<0>(peaks.front()), 1e-5);
      for (const auto& c : mine) {  // every candidate is a brute-force peak, up to rounding
        const int r = static_cast<int>(c.row), q = static_cast<int>(c.col);
        ASSERT_EQ(r + 0.5, c.row);
        ASSERT_EQ(q + 0.5, c.col);
        EXPECT_NEAR(g.at<float>(r, q), c.score, 1e-6) << c.col << "," << c.row;
        for (int dr = -1; dr <= 1; ++dr) {
          for (int dq = -1; dq <= 1; ++dq) {
            const int rr = r + dr, qq = q + dq;
            if (rr < 0 || rr >= g.rows || qq < 0 || qq >= g.cols) continue;
            EXPECT_LE(g.at<float>(rr, qq), c.score + 1e-6)
                << c.col << "," << c.row << " neighbour " << dq << "," << dr;
          }
        }
      }
    }
  }
  EXPECT_GT(checked_maps, 5);
}

/// T high on one cell of the first level of each batch, 0 elsewhere, C = 0:
/// B has a single 1 there.
class OneCellEngine final : public gr::ResponseEngine {
 public:
  OneCellEngine(int row, int col) : row_(row), col_(col) {}
  std::string name() const override { return "one-cell"; }
  int padPx() const override { return 0; }
  double resolution_m() const override { return 0.002; }
  void setLevels(const std::vector<gr::LevelMasks>& levels) override {
    levels_ = static_cast<int>(levels.size());
    if (!levels.empty()) size_ = levels.front().contact.size();
  }
  void responses(
      const gr::HandState&,
      const std::function<void(int, const cv::Mat&, const cv::Mat&)>& sink) const override {
    for (int k = 0; k < levels_; ++k) {
      cv::Mat t = cv::Mat::zeros(size_, CV_32F), c = cv::Mat::zeros(size_, CV_32F);
      if (k == 0) t.at<float>(row_, col_) = 1e6f;
      sink(k, t, c);
    }
  }
  double contactArea(const gr::HandState&) const override { return 1.0; }

 private:
  int row_, col_;
  int levels_ = 0;
  cv::Size size_;
};

// A map whose B has n 1s cannot reach more than n · g(0)², and maps below
// min_score by that bound are not smoothed: the bound must never drop a peak.
// A single 1 gives G = g(0)² exactly at its cell: found at min_score = g(0)²
// (rounded to float), not one float step above it.
TEST(FgeSearch, SingleCellPeakAtTheMinScoreBound) {
  const auto hand = gr::HandModel::parallel(0.006, 0.01, 0.012, 0.024, 0.012);
  gr::HeightMap map;
  map.frame.resolution_m = 0.002;
  map.height_m = cv::Mat(40, 44, CV_32F, cv::Scalar(0.02f));
  OneCellEngine engine(17, 23);
  gr::SearchParams p;
  p.threads = 1;
  p.max_levels = 1;
  p.smoothing_sigma_m = 0.006;
  // g(0) as the search's kernel: σ in cells, truncated at ⌈3σ⌉, normalised.
  const double sigma = gr::smoothingSigma_m(p, hand) / 0.002;
  const int half = std::max(1, static_cast<int>(std::ceil(3.0 * sigma)));
  double norm = 0;
  for (int k = -half; k <= half; ++k) norm += std::exp(-k * k / (2.0 * sigma * sigma));
  const double w0 = std::exp(-0.0 / (2.0 * sigma * sigma)) / norm;
  const float peak = static_cast<float>(w0 * w0);
  const std::vector<gr::HandState> states{{0.02, 0.0}};
  p.min_score = peak;
  const auto found = gr::evaluateGraspability(map, hand, states, engine, p);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found.front().score, peak);
  EXPECT_EQ(found.front().col, 23.5);
  EXPECT_EQ(found.front().row, 17.5);
  p.min_score = std::nextafter(peak, 1.0f);
  EXPECT_TRUE(gr::evaluateGraspability(map, hand, states, engine, p).empty());
}

TEST(FgeSearch, EmptyOrUnknownMapGivesNoCandidates) {
  const auto hand = paperHand();
  auto engine = gr::makeExactEngine(hand, 0.002);
  const auto states = gr::makeStateGrid(hand, 0.02, 45 * kDeg);
  gr::HeightMap empty;
  EXPECT_TRUE(gr::evaluateGraspability(empty, hand, states, *engine, {}).empty());
  gr::HeightMap unknown = boxMap(30, 30, 4, 4, 0.05);
  unknown.height_m.setTo(kNaN);
  EXPECT_TRUE(gr::evaluateGraspability(unknown, hand, states, *engine, {}).empty());
}

TEST(FgeSearch, BadParametersThrowNamingTheField) {
  const auto hand = paperHand();
  const auto map = boxMap(30, 30, 4, 4, 0.05);
  auto engine = gr::makeExactEngine(hand, 0.002);
  const auto states = gr::makeStateGrid(hand, 0.02, 45 * kDeg);
  auto run = [&](const gr::SearchParams& p) {
    return [&, p]() { gr::evaluateGraspability(map, hand, states, *engine, p); };
  };
  const std::vector<std::pair<std::string, std::function<void(gr::SearchParams&)>>> cases = {
      {"width_step_m", [](gr::SearchParams& p) { p.width_step_m = 0; }},
      {"angle_step_rad", [](gr::SearchParams& p) { p.angle_step_rad = -1; }},
      {"level_step_m", [](gr::SearchParams& p) { p.level_step_m = std::nan(""); }},
      {"max_levels", [](gr::SearchParams& p) { p.max_levels = 0; }},
      {"min_contact_ratio", [](gr::SearchParams& p) { p.min_contact_ratio = -0.1; }},
      {"min_contact_ratio", [](gr::SearchParams& p) { p.min_contact_ratio = 1.5; }},
      {"min_contact_area_m2", [](gr::SearchParams& p) { p.min_contact_area_m2 = -1e-6; }},
      {"min_contact_area_m2", [](gr::SearchParams& p) { p.min_contact_area_m2 = std::nan(""); }},
      {"collision_tolerance_cells", [](gr::SearchParams& p) { p.collision_tolerance_cells = -1; }},
      {"smoothing_sigma_m",
       [](gr::SearchParams& p) { p.smoothing_sigma_m = std::numeric_limits<double>::infinity(); }},
      {"min_score", [](gr::SearchParams& p) { p.min_score = 2; }},
      {"max_peaks_per_map", [](gr::SearchParams& p) { p.max_peaks_per_map = 0; }},
      {"stop_score", [](gr::SearchParams& p) { p.stop_score = std::nan(""); }},
      {"threads", [](gr::SearchParams& p) { p.threads = -2; }},
  };
  for (const auto& [field, mutate] : cases) {
    gr::SearchParams p;
    mutate(p);
    expectThrowsNaming(run(p), field);
    // The public check gives the same message.
    expectThrowsNaming([p]() { gr::validateSearchParams(p); }, "SearchParams::" + field);
  }
  gr::SearchParams ok;
  EXPECT_NO_THROW(gr::validateSearchParams(ok));
  expectThrowsNaming([&]() { gr::evaluateGraspability(map, hand, {}, *engine, ok); }, "state");
  expectThrowsNaming(
      [&]() {
        gr::evaluateGraspability(map, hand, {gr::HandState{-0.01, 0}}, *engine, ok);
      },
      "state 0");
  gr::HeightMap other_res = map;
  other_res.frame.resolution_m = 0.001;
  expectThrowsNaming([&]() { gr::evaluateGraspability(other_res, hand, states, *engine, ok); },
                     "resolution");
}

// A part lower than the insertion depth on a floor: with the floor as the
// support surface the fingers stop just above it (variable insertion) and the
// part is grasped across its short side; without a support (the paper's fixed
// insertion) the fingertips would reach into the floor and nothing is found.
TEST(FgeSearch, ShallowPartIsGraspedWhenTheFingersStopAboveTheSupport) {
  const auto hand = paperHand();              // w = 30 mm, min grip 10 mm
  auto map = boxMap(100, 100, 15, 50, 0.02);  // 30 × 100 mm, 20 mm tall
  auto engine = gr::makeExactEngine(hand, 0.002);
  gr::SearchParams p;
  p.threads = 2;
  const auto states = gr::makeStateGrid(hand, 0.01, 15 * kDeg);
  EXPECT_TRUE(gr::evaluateGraspability(map, hand, states, *engine, p).empty());
  map.support_m = cv::Mat(100, 100, CV_32F, cv::Scalar(0.0f));  // the floor
  auto cands = gr::evaluateGraspability(map, hand, states, *engine, p);
  ASSERT_FALSE(cands.empty());
  EXPECT_NEAR(cands.front().col, 50.0, 2.0);
  EXPECT_NEAR(cands.front().row, 50.0, 6.0);
  // Across the 30 mm side (closing along the map's columns: angle 0 or π).
  EXPECT_LT(angleDistance(cands.front().state.angle_rad, 0.0, M_PI), 16 * kDeg);
  const gr::LevelMaskParams mp = gr::levelMaskParams(map, hand, p);
  EXPECT_EQ(gr::assignFingertipInsertion(cands, map, hand, mp), 0u);
  // The fingertips stop 3 mm above the floor: less than w below the level, at least the grip.
  EXPECT_LT(cands.front().insertion_m, hand.insertionDepth_m());
  EXPECT_GE(cands.front().insertion_m, hand.minGripDepth_m() - 1e-9);
  EXPECT_NEAR(cands.front().level_m - cands.front().insertion_m, p.floor_clearance_m, 1e-6);
}
