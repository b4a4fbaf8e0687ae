// The bench harness (bench.h): eq. 13 on known geometry, hand names, option
// errors, and one tiny run whose table, CSV and reference are consistent.

#include <graspability/bench/bench.h>
#include <graspability/graspability_estimation.h>
#include <graspability/scene/container.h>
#include <graspability/scene/height_map.h>
#include <graspability/scene/height_map_projection.h>
#include <graspability/synthetic/synthetic.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability {
namespace {

Grasp someGrasp(double angle_rad) {
  Grasp g;
  g.position_m = {0.01, -0.02, 0.75};
  g.opening_width_m = 0.04;
  g.insertion_depth_m = 0.03;
  g.angle_rad = angle_rad;
  const Eigen::Vector3d closing(std::cos(angle_rad), std::sin(angle_rad), 0.0);
  const Eigen::Vector3d approach(0, 0, 1);
  g.rotation.col(0) = closing;
  g.rotation.col(1) = approach.cross(closing);
  g.rotation.col(2) = approach;
  return g;
}

// The synthetic box scene, with a small region of interest around the box
// that keeps a 1 mm/1° reference cheap.
BenchCapture boxCapture() {
  BenchCapture c;
  c.name = "box";
  c.cloud = renderScene(makeNamedScene("box", 1), 1);
  pcl::Indices roi;
  for (std::size_t i = 0; i < c.cloud->size(); ++i) {
    const auto& p = (*c.cloud)[i];
    if (std::isfinite(p.x) && std::abs(p.x) < 0.09 && std::abs(p.y) < 0.05)
      roi.push_back(static_cast<pcl::index_t>(i));
  }
  c.roi = roi;
  return c;
}

// Bitwise equality of two matrices (NaN equals NaN): the same type, size and bytes.
bool sameBits(const cv::Mat& a, const cv::Mat& b) {
  if (a.empty() || b.empty()) return a.empty() && b.empty();
  if (a.type() != b.type() || a.size() != b.size()) return false;
  for (int r = 0; r < a.rows; ++r) {
    if (std::memcmp(a.ptr(r), b.ptr(r), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

void expectSameScene(const HeightMap& bench, const HeightMap& estimation) {
  ASSERT_FALSE(bench.empty());
  EXPECT_EQ(bench.frame.approach, estimation.frame.approach);
  EXPECT_EQ(bench.frame.u_min_m, estimation.frame.u_min_m);
  EXPECT_EQ(bench.frame.v_min_m, estimation.frame.v_min_m);
  EXPECT_EQ(bench.frame.height_offset_m, estimation.frame.height_offset_m);
  EXPECT_TRUE(sameBits(bench.height_m, estimation.height_m));
  EXPECT_TRUE(sameBits(bench.background, estimation.background));
  EXPECT_TRUE(sameBits(bench.unknown_ceiling_m, estimation.unknown_ceiling_m));
  EXPECT_TRUE(sameBits(bench.support_m, estimation.support_m));
}

// The bench's default scene is the plain projection its published figures
// were measured on: no shadow ceiling, no support surface, no labels.
TEST(Bench, DefaultSceneIsThePlainProjection) {
  const BenchCapture capture = boxCapture();
  BenchOptions o;
  o.threads = 1;
  const HeightMap map = benchScene(capture, o).map;
  HeightMapParams params;
  params.resolution_m = o.cell_m;
  const HeightMap plain = projectHeightMap(*capture.cloud, &*capture.roi, params);
  expectSameScene(map, plain);
  EXPECT_TRUE(map.support_m.empty());
  EXPECT_TRUE(map.unknown_ceiling_m.empty());
  EXPECT_TRUE(map.background.empty());
}

// With detect's scene settings the bench searches the scene
// GraspabilityEstimation searches, bit for bit: both come from buildScene().
TEST(Bench, SearchesTheSceneTheEstimatorSearches) {
  BenchCapture capture;
  capture.name = "bin";
  capture.cloud = renderScene(makeNamedScene("bin", 3), 3);
  BenchOptions o;
  o.threads = 1;
  o.scene = SceneParams();  // detect's defaults: shadow ceiling, support, container walls
  GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(capture.cloud);
  est.setResolution(o.cell_m);
  SearchParams search;
  search.max_levels = 2;
  est.setSearchParams(search);
  std::vector<Grasp> grasps;
  ASSERT_TRUE(est.compute(grasps)) << est.getError();
  const Scene scene = benchScene(capture, o);
  ASSERT_TRUE(scene.container.container_found) << "the synthetic bin's walls are found";
  EXPECT_GT(scene.container.container_cells, 0);
  EXPECT_EQ(scene.container.container_cells, est.getContainer().container_cells);
  EXPECT_FALSE(scene.map.support_m.empty());
  EXPECT_FALSE(scene.map.unknown_ceiling_m.empty());
  expectSameScene(scene.map, est.getHeightMap());
}

TEST(Bench, DetectionErrorOfEq13) {
  const HandModel hand = benchHand("parallel");
  const Grasp a = someGrasp(0.3);
  EXPECT_NEAR(detectionError_m(a, a, hand), 0.0, 1e-12);
  Grasp b = a;
  b.position_m += Eigen::Vector3d(0.003, 0.004, 0.0);  // both fingers move by 5 mm
  EXPECT_NEAR(detectionError_m(a, b, hand), 0.005 * std::sqrt(2.0), 1e-9);
  // The same grasp turned by π (fingers swapped) is the same grasp.
  const Grasp c = someGrasp(0.3 + M_PI);
  EXPECT_NEAR(detectionError_m(a, c, hand), 0.0, 1e-9);
  // Width 40 → 50 mm: each fingertip moves by 5 mm along the closing axis.
  Grasp d = a;
  d.opening_width_m = 0.05;
  EXPECT_NEAR(detectionError_m(a, d, hand), 0.005 * std::sqrt(2.0), 1e-9);
}

TEST(Bench, ThreeFingerErrorIgnoresCyclicRelabelling) {
  const HandModel hand = benchHand("three-finger");
  const Grasp a = someGrasp(0.2);
  const Grasp b = someGrasp(0.2 + 2.0 * M_PI / 3.0);
  EXPECT_NEAR(detectionError_m(a, b, hand), 0.0, 1e-9);
  EXPECT_GT(detectionError_m(a, someGrasp(0.2 + M_PI / 3.0), hand), 0.01);
}

// The tie-aware error counts any reference grasp within the tie ratio of the
// best score as right: a swap of two near-ties is no error, a third-best grasp
// far below the best still is.
TEST(Bench, TieAwareErrorTakesTheNearestNearTie) {
  const HandModel hand = benchHand("parallel");
  Grasp best = someGrasp(0.3), tie = someGrasp(0.3), weak = someGrasp(0.3);
  best.score = 0.50;
  tie.score = 0.48;  // within 5 % of the best
  weak.score = 0.30;
  tie.position_m += Eigen::Vector3d(0.10, 0.0, 0.0);  // another part, 100 mm away
  weak.position_m += Eigen::Vector3d(0.0, 0.10, 0.0);
  const std::vector<Grasp> ranked{best, tie, weak};
  Grasp near_tie = tie;
  near_tie.position_m += Eigen::Vector3d(0.003, 0.004, 0.0);
  EXPECT_NEAR(tieAwareError_m(ranked, near_tie, hand, 0.05), 0.005 * std::sqrt(2.0), 1e-9);
  EXPECT_GT(detectionError_m(best, near_tie, hand), 0.09);  // eq. 13 alone: a part's spacing
  // Ratio 0: only the best counts, as in eq. 13.
  EXPECT_NEAR(tieAwareError_m(ranked, near_tie, hand, 0.0), detectionError_m(best, near_tie, hand),
              1e-12);
  // A grasp on the weak part is far from every near-tie.
  EXPECT_NEAR(tieAwareError_m(ranked, weak, hand, 0.05),
              std::min(detectionError_m(best, weak, hand), detectionError_m(tie, weak, hand)),
              1e-12);
  EXPECT_THROW(tieAwareError_m({}, best, hand, 0.05), std::invalid_argument);
  EXPECT_THROW(tieAwareError_m(ranked, best, hand, 1.5), std::invalid_argument);
}

TEST(Bench, HandsAndOptionErrors) {
  EXPECT_EQ(benchHand("parallel").type(), HandType::Parallel);
  EXPECT_THROW(benchHand("four-finger"), std::invalid_argument);
  BenchCapture none;
  none.name = "empty";
  EXPECT_THROW(runBench({none}, BenchOptions{}), std::invalid_argument);
  BenchCapture c;
  c.name = "box";
  c.cloud = renderScene(makeNamedScene("box", 1), 1);
  BenchOptions o;
  o.repeats = 0;
  EXPECT_THROW(runBench({c}, o), std::invalid_argument);
  o = BenchOptions{};
  o.methods = {"magic"};
  EXPECT_THROW(runBench({c}, o), std::invalid_argument);
  o = BenchOptions{};
  o.resolutions = {0};
  EXPECT_THROW(runBench({c}, o), std::invalid_argument);
  o = BenchOptions{};
  o.hands = {"nope"};
  EXPECT_THROW(runBench({c}, o), std::invalid_argument);
  o = BenchOptions{};
  o.reference_method = "eigen-fit";  // not an exhaustive exact search
  EXPECT_THROW(runBench({c}, o), std::invalid_argument);
}

TEST(Bench, TinyRunIsConsistent) {
  const BenchCapture c = boxCapture();
  BenchOptions o;
  o.hands = {"parallel"};
  o.resolutions = {10};
  o.methods = {"eigen-fit", "coarse-to-fine", "exact-box", "coarse-to-fine-exact"};
  o.repeats = 1;
  o.cell_m = 0.004;
  o.max_levels = 2;
  o.coarse_step = 20;
  const BenchReport r = runBench({c}, o);
  ASSERT_EQ(r.rows.size(), 4u);
  EXPECT_FALSE(r.cpu.empty());
  for (const auto& row : r.rows) {
    EXPECT_EQ(row.capture, "box");
    EXPECT_GT(row.map_cols, 0);
    EXPECT_GE(row.total_ms, row.search_ms);
    EXPECT_EQ(std::isfinite(row.score_vs_reference_pct), row.found);
    if (row.found) {
      EXPECT_GE(row.error_mm, 0.0);
      // The reference's best is one of its near-ties: never above eq. 13.
      EXPECT_GE(row.tie_error_mm, 0.0);
      EXPECT_LE(row.tie_error_mm, row.error_mm + 1e-9);
    }
  }
  EXPECT_EQ(r.rows[0].states, 5 * 18);  // 10 mm / 10°
  EXPECT_EQ(r.rows[2].states, 5 * 18);
  EXPECT_EQ(r.rows[1].states, r.rows[3].states);  // both coarse-to-fine: the 20 mm / 20° grid
  EXPECT_LT(r.rows[3].states, r.rows[2].states);
  const std::string csv = benchCsv(r);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  {
    // Every CSV row has the header's fields.
    std::istringstream in(csv);
    std::string header, line;
    std::getline(in, header);
    const auto fields = std::count(header.begin(), header.end(), ',');
    while (std::getline(in, line))
      EXPECT_EQ(std::count(line.begin(), line.end(), ','), fields) << line;
  }
  const std::string md = benchMarkdown(r);
  {
    // Every Markdown table row has its header's columns.
    std::istringstream in(md);
    std::string line;
    long columns = -1;
    int tables = 0;
    while (std::getline(in, line)) {
      if (line.rfind("|", 0) != 0) {
        columns = -1;
        continue;
      }
      const long bars = std::count(line.begin(), line.end(), '|');
      if (columns < 0) {
        columns = bars;
        ++tables;
      }
      EXPECT_EQ(bars, columns) << line;
    }
    EXPECT_EQ(tables, 2);
  }
  EXPECT_NE(md.find(r.cpu), std::string::npos);
  EXPECT_NE(md.find("coarse-to-fine"), std::string::npos);
  EXPECT_NE(md.find("coarse-to-fine-exact"), std::string::npos);
  EXPECT_NE(md.find("tie-aware"), std::string::npos);
}

// With the box engine as the reference, its own 1 mm/1° row is the reference
// (error 0), the default's row is measured against it, and the table names it.
TEST(Bench, BoxEngineReference) {
  const BenchCapture c = boxCapture();
  BenchOptions o;
  o.hands = {"parallel"};
  o.resolutions = {1};
  o.methods = {"exact-box", "coarse-to-fine-exact"};
  o.reference_method = "exact-box";
  o.repeats = 1;
  o.cell_m = 0.004;
  o.max_levels = 1;
  const BenchReport r = runBench({c}, o);
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.reference_method, "exact-box");
  ASSERT_TRUE(r.rows[0].found);  // the box on the floor has a grasp
  EXPECT_EQ(r.rows[0].error_mm, 0.0);
  EXPECT_EQ(r.rows[0].tie_error_mm, 0.0);
  EXPECT_EQ(r.rows[0].score_vs_reference_pct, 0.0);  // its own G
  ASSERT_TRUE(r.rows[1].found);
  EXPECT_GE(r.rows[1].error_mm, 0.0);
  // G vs the reference is the ratio of the two detections' scores.
  EXPECT_NEAR(r.rows[1].score_vs_reference_pct, 100.0 * (r.rows[1].score / r.rows[0].score - 1.0),
              1e-9);
  // The reference ranks its grasps without suppression: more than a run's top-K.
  EXPECT_GT(r.rows[0].reference_ranked, o.ranked_grasps);
  EXPECT_GE(r.rows[0].reference_near_ties, 1);
  EXPECT_LE(r.rows[0].reference_near_ties, r.rows[0].reference_ranked);
  const std::string md = benchMarkdown(r);
  EXPECT_NE(md.find("against the reference, exact-box at 1 mm"), std::string::npos);
  // Without the reference's own row, the reference is computed apart, with
  // the same engine: the same errors and G ratio.
  BenchOptions apart = o;
  apart.methods = {"coarse-to-fine-exact"};
  const BenchReport r2 = runBench({c}, apart);
  ASSERT_EQ(r2.rows.size(), 1u);
  EXPECT_EQ(r2.rows[0].error_mm, r.rows[1].error_mm);
  EXPECT_EQ(r2.rows[0].tie_error_mm, r.rows[1].tie_error_mm);
  EXPECT_EQ(r2.rows[0].score_vs_reference_pct, r.rows[1].score_vs_reference_pct);
  EXPECT_EQ(r2.rows[0].reference_ranked, r.rows[0].reference_ranked);
}

}  // namespace
}  // namespace graspability
