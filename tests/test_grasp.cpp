// Tests of back-projection (docs/method.md, "Frames and grasps") and
// non-maximum suppression.

#include "ranking/candidates.h"
#include <graspability/ranking/grasp.h>
#include <graspability/hand/hand_model.h>
#include <graspability/scene/height_map.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace gr = graspability;

namespace {

constexpr double kPi = 3.14159265358979323846;

gr::HeightMap tiltedMap() {
  gr::HeightMap map;
  gr::makePlaneAxes(Eigen::Vector3d(0.2, -0.3, 1.0).normalized(), map.frame);
  map.frame.u_min_m = -0.1;
  map.frame.v_min_m = 0.05;
  map.frame.height_offset_m = -0.7;
  map.frame.resolution_m = 0.002;
  map.height_m = cv::Mat(40, 50, CV_32F, cv::Scalar(0.0f));
  return map;
}

gr::Candidate candidateAt(double col, double row, double width, double angle, double level,
                          double score = 0.5) {
  gr::Candidate c;
  c.col = col;
  c.row = row;
  c.state = {width, angle};
  c.state_index = 3;
  c.level_index = 1;
  c.level_m = level;
  c.score = score;
  c.resolution_m = 0.002;
  return c;
}

/// Fingertips by the map convention: hand-frame x → columns, y → rows.
std::vector<Eigen::Vector3d> tipsThroughMap(const gr::HandModel& hand, const gr::HeightMap& map,
                                            const gr::Candidate& c) {
  std::vector<Eigen::Vector3d> out;
  const double res = map.frame.resolution_m;
  for (const auto& t : hand.fingertipPositions(c.state)) {
    out.push_back(map.frame.cellToPoint(c.col + t.x() / res, c.row + t.y() / res,
                                        c.level_m - hand.insertionDepth_m()));
  }
  return out;
}

}  // namespace

TEST(BackProject, PositionRotationAndFields) {
  const auto hand = gr::HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
  const auto map = tiltedMap();
  const double theta = 30.0 * kPi / 180.0;
  const gr::Candidate c = candidateAt(12.5, 7.5, 0.04, theta, 0.05, 0.42);
  const gr::Grasp g = gr::backProject(c, map, hand);

  // Midway between the fingertips at their deepest point: height h − w at the cell centre.
  double height = 0;
  const Eigen::Vector2d cell = map.frame.pointToCell(g.position_m, &height);
  EXPECT_NEAR(cell.x(), 12.5, 1e-9);
  EXPECT_NEAR(cell.y(), 7.5, 1e-9);
  EXPECT_NEAR(height, 0.05 - 0.03, 1e-12);

  const Eigen::Matrix3d& r = g.rotation;
  EXPECT_TRUE((r.transpose() * r).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_TRUE(g.approach().isApprox(map.frame.approach, 1e-12));
  const Eigen::Vector3d closing =
      std::cos(theta) * map.frame.axis_u + std::sin(theta) * map.frame.axis_v;
  const Eigen::Vector3d breadth =
      -std::sin(theta) * map.frame.axis_u + std::cos(theta) * map.frame.axis_v;
  EXPECT_TRUE(g.closing().isApprox(closing, 1e-12));
  EXPECT_TRUE(g.breadth().isApprox(breadth, 1e-12));
  EXPECT_TRUE(g.quaternion().toRotationMatrix().isApprox(r, 1e-12));

  EXPECT_DOUBLE_EQ(g.opening_width_m, 0.04);
  EXPECT_DOUBLE_EQ(g.insertion_depth_m, 0.03);
  EXPECT_DOUBLE_EQ(g.level_m, 0.05);
  EXPECT_DOUBLE_EQ(g.score, 0.42);
  EXPECT_DOUBLE_EQ(g.angle_rad, theta);
  EXPECT_EQ(g.pixel, Eigen::Vector2d(12.5, 7.5));
}

TEST(BackProject, FingertipsOfParallelHand) {
  const auto hand = gr::HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
  const auto map = tiltedMap();
  const gr::Candidate c = candidateAt(20.5, 11.5, 0.05, 2.0, 0.04);
  const gr::Grasp g = gr::backProject(c, map, hand);
  const auto tips = g.fingertips(hand);
  ASSERT_EQ(tips.size(), 2u);
  EXPECT_TRUE(tips[0].isApprox(g.position_m + 0.025 * g.closing(), 1e-12));
  EXPECT_TRUE(tips[1].isApprox(g.position_m - 0.025 * g.closing(), 1e-12));
  EXPECT_NEAR((tips[0] - tips[1]).norm(), 0.05, 1e-12);
  EXPECT_NEAR((0.5 * (tips[0] + tips[1]) - g.position_m).norm(), 0.0, 1e-12);
  const auto ref = tipsThroughMap(hand, map, c);
  for (int i = 0; i < 2; ++i) EXPECT_TRUE(tips[i].isApprox(ref[i], 1e-9)) << i;
}

TEST(BackProject, FingertipsOfThreeFingerAndRotatedPolygonHands) {
  const auto map = tiltedMap();
  const auto three = gr::HandModel::threeFinger(0.01, 0.015, 0.03, 0.07, 0.02);
  const gr::Candidate c3 = candidateAt(25.5, 20.5, 0.05, 0.7, 0.03);
  const gr::Grasp g3 = gr::backProject(c3, map, three);
  const auto tips3 = g3.fingertips(three);
  const auto ref3 = tipsThroughMap(three, map, c3);
  ASSERT_EQ(tips3.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(tips3[i].isApprox(ref3[i], 1e-9)) << i;
    EXPECT_NEAR((tips3[i] - g3.position_m).norm(), 0.025, 1e-12);
    EXPECT_NEAR((tips3[i] - g3.position_m).dot(g3.approach()), 0.0, 1e-12);
  }
  // A user hand whose finger 0 moves along 0.3 rad: the closing axis follows finger 0.
  const gr::Polygon2d rect = {{0, -0.01}, {0.01, -0.01}, {0.01, 0.01}, {0, 0.01}};
  const auto poly = gr::HandModel::polygon(
      {gr::Finger{0.3, rect, 0.02}, gr::Finger{0.3 + kPi, rect, 0.02}}, 0.02, 0.06, 0.03, kPi);
  const gr::Candidate cp = candidateAt(22.5, 17.5, 0.04, 0.5, 0.05);
  const gr::Grasp gp = gr::backProject(cp, map, poly);
  EXPECT_TRUE(gp.closing().isApprox(map.frame.planeDirection(0.8), 1e-12));
  EXPECT_NEAR(gp.rotation.determinant(), 1.0, 1e-12);
  const auto tips = gp.fingertips(poly);
  const auto ref = tipsThroughMap(poly, map, cp);
  ASSERT_EQ(tips.size(), 2u);
  for (int i = 0; i < 2; ++i) EXPECT_TRUE(tips[i].isApprox(ref[i], 1e-9)) << i;
  EXPECT_TRUE(tips[0].isApprox(gp.position_m + 0.02 * gp.closing(), 1e-12));
}

TEST(SuppressNonMaxima, GreedyOnCentreDistance) {
  const auto hand = gr::HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);  // auto: 10 mm
  const std::vector<gr::Candidate> sorted = {
      candidateAt(10.5, 10.5, 0.04, 0.0, 0.05, 0.9),   // A
      candidateAt(14.5, 10.5, 0.05, 1.0, 0.05, 0.8),   // B: 8 mm from A
      candidateAt(16.5, 10.5, 0.04, 0.0, 0.05, 0.7),   // C: 12 mm from A, 4 mm from B
      candidateAt(10.5, 10.5, 0.06, 2.0, 0.03, 0.6),   // D: on A, another state and level
      candidateAt(30.5, 30.5, 0.04, 0.0, 0.05, 0.5)};  // E: far away
  gr::RankingParams p;
  auto kept = gr::suppressNonMaxima(sorted, hand, p, -1);
  ASSERT_EQ(kept.size(), 3u);
  EXPECT_DOUBLE_EQ(kept[0].score, 0.9);
  EXPECT_DOUBLE_EQ(kept[1].score, 0.7);
  EXPECT_DOUBLE_EQ(kept[2].score, 0.5);
  EXPECT_EQ(gr::suppressNonMaxima(sorted, hand, p, 2).size(), 2u);
  EXPECT_TRUE(gr::suppressNonMaxima(sorted, hand, p, 0).empty());
  p.nms_distance_m = 0.005;  // B survives (8 mm from A), C falls to B
  kept = gr::suppressNonMaxima(sorted, hand, p, -1);
  ASSERT_EQ(kept.size(), 3u);
  EXPECT_DOUBLE_EQ(kept[1].score, 0.8);
  EXPECT_DOUBLE_EQ(kept[2].score, 0.5);
  p.nms_distance_m = 1.0;
  EXPECT_EQ(gr::suppressNonMaxima(sorted, hand, p, -1).size(), 1u);
  p.suppress = false;  // every candidate, in order, D on A's cell too
  kept = gr::suppressNonMaxima(sorted, hand, p, -1);
  ASSERT_EQ(kept.size(), sorted.size());
  for (std::size_t i = 0; i < kept.size(); ++i) EXPECT_DOUBLE_EQ(kept[i].score, sorted[i].score);
  EXPECT_EQ(gr::suppressNonMaxima(sorted, hand, p, 4).size(), 4u);
  EXPECT_TRUE(gr::suppressNonMaxima({}, hand, p, 5).empty());
}

TEST(SuppressNonMaxima, RejectsBadInput) {
  const auto hand = gr::HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
  gr::RankingParams p;
  p.nms_distance_m = std::numeric_limits<double>::quiet_NaN();
  std::vector<gr::Candidate> one = {candidateAt(1.5, 1.5, 0.04, 0.0, 0.05)};
  EXPECT_THROW(gr::suppressNonMaxima(one, hand, p, -1), std::invalid_argument);
  p.nms_distance_m = 0.0;
  one[0].resolution_m = 0.0;  // not from a map
  EXPECT_THROW(gr::suppressNonMaxima(one, hand, p, -1), std::invalid_argument);
}
