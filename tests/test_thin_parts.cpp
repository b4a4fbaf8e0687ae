// Thin parts (issue 14): bent wires, rods and rims are graspable with the
// contact rule of SearchParams::min_contact_area_m2, on the real wire bins of
// the FGE peer (../shared/data, skipped when absent) and on synthetic scenes;
// boxes still get their centred, short-side grasps. Every grasp is checked by
// brute force against the input points (support/grasp_checks.h), never
// against the height map.
#include "eigen/eigen_engine.h"
#include <graspability/method.h>
#include "search/evaluator.h"
#include <graspability/graspability_estimation.h>
#include <graspability/scene/height_map_projection.h>
#include <graspability/io/io.h>
#include "search/refine.h"
#include <graspability/synthetic/synthetic.h>

#include "support/grasp_checks.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace gr = graspability;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace {

constexpr double kDeg = M_PI / 180.0;

#define REQUIRE_DATA(path)                                          \
  do {                                                              \
    if ((path).empty()) GTEST_SKIP() << "../shared/data is absent"; \
  } while (0)

/// The upstream FGE's hand of its wire-bin demo, in millimetres.
gr::HandModel upstreamHand() { return gr::HandModel::parallel(0.016, 0.040, 0.080, 0.080, 0.0075); }
/// hands/parallel.yaml.
gr::HandModel defaultHand() { return gr::HandModel::parallel(0.010, 0.020, 0.020, 0.060, 0.030); }

/// Points of one grasp's gap that reach (nearly) its level h: the material the
/// contact test counted, seen in the points. `tol_m` absorbs the height steps.
int gapPointsAtLevel(const Cloud& cloud, const gr::Grasp& g, const gr::HandModel& hand,
                     double tol_m) {
  const gr::Polygon2d contact = hand.contactPolygon(gr::HandState{g.opening_width_m, 0.0});
  int n = 0;
  for (const auto& p : cloud) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    const Eigen::Vector3d rel = p.getVector3fMap().cast<double>() - g.position_m;
    const double z_up = -rel.dot(g.approach());
    if (z_up < g.insertion_depth_m - tol_m) continue;
    if (gr::test::insidePolygon(contact, {rel.dot(g.closing()), rel.dot(g.breadth())})) ++n;
  }
  return n;
}

/// The CLI's search for the upstream parameters of issue 14: 1 mm cells,
/// 45° angle steps, 6 mm levels, 11 levels (`--heightmap --pixel-mm 1
/// --height-step-mm 0.3 --zero-is-unknown --angle-step-deg 45 --level-step-mm 6
/// --max-levels 11`), default contact rule, unknown cells bounded as in a
/// top-down view (SensorView::Orthographic, as the CLI's --heightmap).
std::vector<gr::Grasp> detectWires(const Cloud::ConstPtr& cloud, const gr::HandModel& hand,
                                   int top_k) {
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(cloud);
  est.setContainerMode(gr::ContainerMode::None);    // a height image, as the CLI's --heightmap
  est.setSensorView(gr::SensorView::Orthographic);  // seen straight down, as --heightmap
  est.setHand(hand);
  est.setResolution(0.001);
  gr::SearchParams p;
  p.angle_step_rad = 45 * kDeg;
  p.level_step_m = 0.006;
  p.max_levels = 11;
  p.threads = 2;
  est.setSearchParams(p);
  gr::RankingParams r;
  r.top_k = top_k;
  est.setRankingParams(r);
  std::vector<gr::Grasp> grasps;
  EXPECT_TRUE(est.compute(grasps));
  return grasps;
}

/// Number of grasps that pass the brute-force check (no point in a finger
/// volume, part material at the grasp level between the fingers).
int validGrasps(const Cloud& cloud, const std::vector<gr::Grasp>& grasps,
                const gr::HandModel& hand) {
  int valid = 0;
  for (const auto& g : grasps) {
    const auto check = gr::test::bruteForceCheck(cloud, g, hand);
    const int held = gapPointsAtLevel(cloud, g, hand, 0.001);
    EXPECT_EQ(check.finger_points, 0) << "rank " << g.rank;
    EXPECT_GT(held, 0) << "rank " << g.rank << ": nothing between the fingers at the level";
    if (check.finger_points == 0 && held > 0) ++valid;
  }
  return valid;
}

struct WireCase {
  const char* file;
  bool upstream_hand;
  int min_grasps;
};

class WireBins : public ::testing::TestWithParam<WireCase> {};

TEST_P(WireBins, ValidGraspsOnThePeersOwnScenes) {
  const WireCase& c = GetParam();
  const std::string path = gr::test::dataPath(c.file);
  REQUIRE_DATA(path);
  const auto cloud = gr::loadHeightMapImage(path, 1.0, 0.3, true);
  const gr::HandModel hand = c.upstream_hand ? upstreamHand() : defaultHand();
  const auto grasps = detectWires(cloud, hand, 10);
  std::printf("[ report ] %s, %s hand: %zu grasps\n", c.file,
              c.upstream_hand ? "upstream" : "default", grasps.size());
  EXPECT_GE(validGrasps(*cloud, grasps, hand), c.min_grasps);
}

// depth.png with the upstream hand: the peer's result.png shows 5 grasps.
INSTANTIATE_TEST_SUITE_P(
    Issue14, WireBins,
    // Issue 14 asks for >= 5 on depth.png with the upstream hand (as its
    // result.png) and >= 3 on each wire bin with either hand. Measured with the
    // straight-down view (SensorView::Orthographic): 8, 10, 10, 10, 10, 10.
    ::testing::Values(WireCase{"fast-graspability-baseline/depth.png", true, 5},
                      WireCase{"fast-graspability-baseline/depth.png", false, 3},
                      WireCase{"bin-picking-robot/depth6.png", true, 3},
                      WireCase{"bin-picking-robot/depth6.png", false, 3},
                      WireCase{"bin-picking-robot/depth10.png", true, 3},
                      WireCase{"bin-picking-robot/depth10.png", false, 3}),
    [](const ::testing::TestParamInfo<WireCase>& param_info) {
      std::string name = param_info.param.file;
      name = name.substr(name.rfind('/') + 1);
      name = name.substr(0, name.find('.'));
      return name + (param_info.param.upstream_hand ? "_upstream_hand" : "_default_hand");
    });

// The paper's plain T > 0 (min_contact_area_m2 = 0) stays selectable and finds
// at least what the default finds; the half-gap bar (min_contact_ratio 0.5)
// finds nothing on the wires.
TEST(WireBins, PaperRuleIsSelectableAndTheHalfGapBarFailsOnWires) {
  const std::string path = gr::test::dataPath("fast-graspability-baseline/depth.png");
  REQUIRE_DATA(path);
  const auto cloud = gr::loadHeightMapImage(path, 1.0, 0.3, true);
  const gr::HandModel hand = upstreamHand();
  auto run = [&](double area_m2, double ratio) {
    gr::GraspabilityEstimation<pcl::PointXYZ> est;
    est.setInputCloud(cloud);
    est.setContainerMode(gr::ContainerMode::None);  // a height image, as the CLI's --heightmap
    est.setSensorView(gr::SensorView::Orthographic);
    est.setHand(hand);
    est.setResolution(0.001);
    gr::SearchParams p;
    p.angle_step_rad = 45 * kDeg;
    p.level_step_m = 0.006;
    p.max_levels = 11;
    p.threads = 2;
    p.min_contact_area_m2 = area_m2;
    p.min_contact_ratio = ratio;
    est.setSearchParams(p);
    std::vector<gr::Grasp> grasps;
    EXPECT_TRUE(est.compute(grasps));
    return grasps;
  };
  const auto paper = run(0.0, 0.0);
  EXPECT_GE(validGrasps(*cloud, paper, hand), 5);
  EXPECT_TRUE(run(0.0, 0.5).empty());
}

// The mug of the PCL table scene, wide hand, approach along the table normal:
// the rim is the only part the fingers can close on.
TEST(ThinParts, MugRimIsGraspedWithTheWideHand) {
  const std::string path = gr::test::dataPath("pcl/table_scene_mug_stereo_textured.pcd");
  REQUIRE_DATA(path);
  const auto cloud = gr::loadPcd(path);
  const gr::HandModel hand = gr::HandModel::parallel(0.015, 0.025, 0.030, 0.120, 0.040);
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(cloud);
  est.setHand(hand);
  est.setResolution(0.002);
  est.setApproachMode(gr::ApproachMode::SupportPlane);
  gr::SearchParams p;
  p.width_step_m = 0.010;
  p.angle_step_rad = 15 * kDeg;
  p.max_levels = 12;
  p.threads = 2;
  est.setSearchParams(p);
  gr::RankingParams r;
  r.top_k = 5;
  est.setRankingParams(r);
  std::vector<gr::Grasp> grasps;
  ASSERT_TRUE(est.compute(grasps));
  ASSERT_FALSE(grasps.empty());
  // The table: most points of the scene are on it, so its height along the
  // approach is about the median height of the points.
  const gr::Grasp& best = grasps.front();
  const auto check = gr::test::bruteForceCheck(*cloud, best, hand);
  EXPECT_EQ(check.finger_points, 0);
  EXPECT_GT(gapPointsAtLevel(*cloud, best, hand, 0.002), 0);
  std::vector<double> heights;  // along −approach, camera frame
  for (const auto& q : *cloud) {
    if (!std::isfinite(q.x) || !std::isfinite(q.z)) continue;
    heights.push_back(-q.getVector3fMap().cast<double>().dot(best.approach()));
  }
  std::nth_element(heights.begin(), heights.begin() + heights.size() / 2, heights.end());
  const double table = heights[heights.size() / 2];
  const double level_up = -best.position_m.dot(best.approach()) + best.insertion_depth_m;
  std::printf("[ report ] mug: %zu grasps, best d %.0f mm, level %.1f mm above the median height\n",
              grasps.size(), best.opening_width_m * 1e3, (level_up - table) * 1e3);
  // The grasp level is on something standing on the table (the mug is ~9 cm
  // tall), not on the table itself.
  EXPECT_GT(level_up - table, 0.04);
}

// A box whose corner fits the gap (120 × 40 mm: a 45° corner of 20 mm fits
// the 60 mm opening) still gets a centred grasp across its short side, with the
// default rule and with the paper's T > 0.
TEST(ThinParts, BoxCornerFitsTheGapButTheGraspIsCentredOnTheShortSide) {
  const gr::SyntheticScene scene = gr::makeNamedScene("box", 0);
  const auto cloud = gr::renderScene(scene, 0);
  const gr::SceneBox& box = scene.boxes.front();
  const gr::HandModel hand = defaultHand();
  for (double area_m2 : {gr::SearchParams{}.min_contact_area_m2, 0.0}) {
    SCOPED_TRACE(area_m2);
    gr::GraspabilityEstimation<pcl::PointXYZ> est;
    est.setInputCloud(cloud);
    est.setHand(hand);
    est.setResolution(0.002);
    gr::SearchParams p;
    p.angle_step_rad = 15 * kDeg;
    p.max_levels = 6;
    p.threads = 2;
    p.min_contact_area_m2 = area_m2;
    est.setSearchParams(p);
    std::vector<gr::Grasp> grasps;
    ASSERT_TRUE(est.compute(grasps));
    ASSERT_FALSE(grasps.empty());
    const gr::Grasp& g = grasps.front();
    const Eigen::Vector3d d = g.position_m - box.pose.translation();
    const Eigen::Vector3d in_plane = d - d.dot(g.approach()) * g.approach();
    EXPECT_LT(std::abs(in_plane.dot(box.pose.linear().col(0))), 0.006);  // along the long side
    EXPECT_LT(std::abs(in_plane.dot(box.pose.linear().col(1))), 0.004);  // along the short side
    // Closing across the short side (box y).
    EXPECT_GT(std::abs(g.closing().dot(box.pose.linear().col(1))), std::cos(10 * kDeg));
    EXPECT_GT(g.opening_width_m, 0.040);
    const auto check = gr::test::bruteForceCheck(*cloud, g, hand);
    EXPECT_EQ(check.finger_points, 0);
    EXPECT_GT(check.gap_points, 0);
  }
}

// ---------------------------------------------------------------------------
// Engines and coarse-to-fine on a thin part: a ring (a tube 50 mm across, a
// 3 mm wall, 30 mm tall) on a floor, seen from above. Contact is the wall only,
// far below half of any gap.

gr::HeightMap ringMap(double res) {
  gr::HeightMap map;
  map.frame.resolution_m = res;
  const int n = static_cast<int>(std::lround(0.16 / res));
  map.height_m = cv::Mat(n, n, CV_32F, cv::Scalar(0));
  const double c = 0.08, r_out = 0.025, r_in = 0.022;
  for (int r = 0; r < n; ++r) {
    for (int k = 0; k < n; ++k) {
      const double rho = std::hypot((k + 0.5) * res - c, (r + 0.5) * res - c);
      if (rho <= r_out && rho >= r_in) map.height_m.at<float>(r, k) = 0.030f;
    }
  }
  // The floor is the support surface (as detectSupportAndContainer() finds it):
  // the fingertips stop just above it.
  map.support_m = cv::Mat(n, n, CV_32F, cv::Scalar(0));
  return map;
}

/// True if no finger cell of candidate `c` covers a cell at or above its
/// fingertips (they stop `clearance_m` above the floor at 0) and some gap cell
/// reaches h.
bool holdsTheWall(const gr::HeightMap& map, const gr::HandModel& hand, const gr::Candidate& c,
                  double clearance_m) {
  const double res = map.frame.resolution_m;
  const double stop = std::max(c.level_m - hand.insertionDepth_m(), clearance_m);
  const auto fingers = hand.fingerPolygons(c.state);
  const auto gap = hand.contactPolygon(c.state);
  bool held = false;
  for (int r = 0; r < map.rows(); ++r) {
    for (int k = 0; k < map.cols(); ++k) {
      const Eigen::Vector2d q((k + 0.5 - c.col) * res, (r + 0.5 - c.row) * res);
      const double h = map.height_m.at<float>(r, k);
      for (const auto& f : fingers)
        if (gr::test::insidePolygon(f, q) && h >= stop + 1e-6) return false;
      if (gr::test::insidePolygon(gap, q) && h >= c.level_m - 1e-6) held = true;
    }
  }
  return held;
}

TEST(ThinParts, EveryEngineAndTheRefinementGraspARing) {
  const double res = 0.002;
  const gr::HeightMap map = ringMap(res);
  const gr::HandModel hand = defaultHand();
  gr::SearchParams p;
  p.width_step_m = 0.010;
  p.angle_step_rad = 15 * kDeg;
  p.max_levels = 3;
  p.threads = 2;
  const auto states = gr::makeStateGrid(hand, p.width_step_m, p.angle_step_rad);
  // The half-gap bar (min_contact_ratio 0.5) finds nothing on the ring.
  {
    gr::SearchParams half = p;
    half.min_contact_ratio = 0.5;
    const auto exact = gr::makeEngine(gr::Method::Exact, hand, res);
    EXPECT_TRUE(gr::evaluateGraspability(map, hand, states, *exact, half).empty());
  }
  for (gr::Method m :
       {gr::Method::Exact, gr::Method::EigenGrid, gr::Method::EigenLinear, gr::Method::EigenFit}) {
    SCOPED_TRACE(gr::toString(m));
    const auto engine = gr::makeEngine(m, hand, res);
    const auto cands = gr::evaluateGraspability(map, hand, states, *engine, p);
    ASSERT_FALSE(cands.empty());
    EXPECT_TRUE(holdsTheWall(map, hand, cands.front(), p.floor_clearance_m))
        << "best at " << cands.front().col << "," << cands.front().row;
    if (m == gr::Method::EigenFit) {
      gr::RefineParams rp;
      rp.max_candidates = 3;
      rp.initial_width_step_m = 0.005;
      rp.initial_angle_step_rad = 7.5 * kDeg;
      rp.final_width_step_m = 0.002;
      rp.final_angle_step_rad = 2 * kDeg;
      rp.threads = 2;
      const auto refined = gr::refineCandidates(map, hand, cands, *engine, p, rp);
      ASSERT_FALSE(refined.empty());
      const gr::Candidate& best = refined.front();
      EXPECT_EQ(best.state_index, -1) << "the best is a refined candidate";
      EXPECT_GE(best.score, cands.front().score - 1e-6);
      EXPECT_TRUE(holdsTheWall(map, hand, best, p.floor_clearance_m))
          << "refined best at " << best.col << "," << best.row;
    }
  }
}

}  // namespace

namespace {

// The one contact bar (evaluator, levels, refinement), in cells of area.
TEST(ContactBar, AreaRatioAndHalfACell) {
  gr::SearchParams p;
  p.min_contact_area_m2 = 20e-6;
  p.min_contact_ratio = 0.0;
  EXPECT_DOUBLE_EQ(gr::contactBarCells(p, 300.0, 0.002), 5.0);   // 20 mm² / 4 mm²
  EXPECT_DOUBLE_EQ(gr::contactBarCells(p, 300.0, 0.001), 20.0);  // the same area at 1 mm cells
  p.min_contact_ratio = 0.5;
  EXPECT_DOUBLE_EQ(gr::contactBarCells(p, 300.0, 0.002), 150.0);  // the larger of the two
  p.min_contact_area_m2 = 0.0;
  p.min_contact_ratio = 0.0;
  EXPECT_DOUBLE_EQ(gr::contactBarCells(p, 300.0, 0.002), 0.5);  // the paper's T > 0
}

}  // namespace
