// Tests of the 3D finger-volume check (a grid over the input points' plane coordinates).

#include "ranking/candidates.h"
#include <graspability/ranking/grasp.h>
#include "ranking/grasp_verifier.h"
#include <graspability/hand/hand_model.h>
#include <graspability/scene/height_map.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <vector>

namespace gr = graspability;

namespace {

// Parallel hand: fingers 10 mm wide (closing axis) × 20 mm broad, w = 30 mm.
const gr::HandModel kHand = gr::HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
constexpr double kWidth = 0.04;  // opening of the checked grasp
constexpr double kTheta = 0.4;

gr::HeightMap mapWithApproach(const Eigen::Vector3d& approach) {
  gr::HeightMap map;
  gr::makePlaneAxes(approach.normalized(), map.frame);
  map.frame.u_min_m = -0.1;
  map.frame.v_min_m = -0.1;
  map.frame.height_offset_m = -0.8;
  map.frame.resolution_m = 0.002;
  map.height_m = cv::Mat(100, 100, CV_32F, cv::Scalar(0.0f));
  return map;
}

/// Point at hand-frame (x, y) (unrotated, metres) of a grasp centred on map cell
/// (col, row), `above_m` above the fingertips (h − w), through the map frame.
pcl::PointXYZ handPoint(const gr::HeightMap& map, const gr::Candidate& c, double x, double y,
                        double above_m) {
  const double res = map.frame.resolution_m;
  const double xr = std::cos(c.state.angle_rad) * x - std::sin(c.state.angle_rad) * y;
  const double yr = std::sin(c.state.angle_rad) * x + std::cos(c.state.angle_rad) * y;
  const Eigen::Vector3d p = map.frame.cellToPoint(c.col + xr / res, c.row + yr / res,
                                                  c.level_m - kHand.insertionDepth_m() + above_m);
  return pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()),
                       static_cast<float>(p.z()));
}

gr::Candidate candidate() {
  gr::Candidate c;
  c.col = 50.5;
  c.row = 40.5;
  c.state = {kWidth, kTheta};
  c.level_m = 0.05;
  c.score = 0.5;
  c.resolution_m = 0.002;
  return c;
}

}  // namespace

class GraspVerifierTest : public ::testing::TestWithParam<Eigen::Vector3d> {};

TEST_P(GraspVerifierTest, FingerAndGapPoints) {
  const gr::HeightMap map = mapWithApproach(GetParam());
  const gr::Candidate c = candidate();
  const gr::Grasp grasp = gr::backProject(c, map, kHand);
  const double d2 = kWidth / 2, fw = 0.01, fb2 = 0.01;
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->push_back(handPoint(map, c, d2 + fw / 2, 0.0, 0.010));           // 0: in finger 0
  cloud->push_back(handPoint(map, c, -d2 - fw / 2, fb2 / 2, 0.050));      // 1: in finger 1
  cloud->push_back(handPoint(map, c, d2 + fw + 0.0005, 0.0, 0.010));      // 2: just outside (x)
  cloud->push_back(handPoint(map, c, d2 + fw / 2, fb2 + 0.0005, 0.010));  // 3: just outside (y)
  cloud->push_back(handPoint(map, c, d2 + fw / 2, 0.0, -0.001));          // 4: below the fingertip
  cloud->push_back(handPoint(map, c, 0.0, 0.0, 0.005));                   // 5: gap
  cloud->push_back(handPoint(map, c, 0.005, -0.005, -0.002));             // 6: gap, below
  cloud->push_back(pcl::PointXYZ(std::nanf(""), 0.0f, 0.0f));             // 7: not finite
  cloud->push_back(
      handPoint(map, c, d2 + 0.001, 0.0, 0.010));  // 8: in finger 0, 1 mm from its contact face
  cloud->push_back(
      handPoint(map, c, -d2 - fw / 2, 0.0, 0.001));  // 9: in finger 1, 1 mm above the tip
  cloud->push_back(handPoint(map, c, 0.0, fb2 + 0.003, 0.02));  // 10: beside the gap

  gr::GraspVerifier verifier(cloud, nullptr, kHand);
  const gr::GraspCheck check = verifier.check(grasp);
  EXPECT_EQ(check.finger_points, 4);  // 0, 1, 8, 9
  EXPECT_EQ(check.gap_points, 1);     // 5
  EXPECT_FALSE(check.collisionFree());

  // A 2 mm margin: 8 (1 mm inside the polygon) and 9 (1 mm above the tip) drop out.
  gr::GraspVerifier with_margin(cloud, nullptr, kHand, 0.002);
  const gr::GraspCheck m = with_margin.check(grasp);
  EXPECT_EQ(m.finger_points, 2);
  EXPECT_EQ(m.gap_points, 1);

  // Region of interest: only the gap point and the one outside.
  const pcl::Indices roi = {2, 5, 7};
  gr::GraspVerifier roi_verifier(cloud, &roi, kHand);
  const gr::GraspCheck r = roi_verifier.check(grasp);
  EXPECT_EQ(r.finger_points, 0);
  EXPECT_EQ(r.gap_points, 1);
  EXPECT_TRUE(r.collisionFree());
}

INSTANTIATE_TEST_SUITE_P(Approaches, GraspVerifierTest,
                         ::testing::Values(Eigen::Vector3d(0, 0, 1),
                                           Eigen::Vector3d(0.3, -0.2, 1.0),
                                           Eigen::Vector3d(1.0, 0.1, 0.2)));

TEST(GraspVerifier, MatchesBruteForceOnRandomPoints) {
  // Random points around the grasp; brute force: in-plane position in the rotated
  // finger rectangles (hand frame), and height above the tip.
  const gr::HeightMap map = mapWithApproach(Eigen::Vector3d(0.1, 0.2, 1.0));
  const gr::Candidate c = candidate();
  const gr::Grasp grasp = gr::backProject(c, map, kHand);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> xy(-0.05, 0.05), up(-0.02, 0.05);
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  int fingers = 0, gap = 0;
  for (int i = 0; i < 4000; ++i) {
    const double x = xy(rng), y = xy(rng), h = up(rng);
    // Keep away from the boundaries by 0.1 mm so float rounding cannot decide.
    const double ax = std::abs(x), ay = std::abs(y);
    const bool near_edge = std::abs(ax - 0.02) < 1e-4 || std::abs(ax - 0.03) < 1e-4 ||
                           std::abs(ay - 0.01) < 1e-4 || std::abs(h) < 1e-4;
    if (near_edge) continue;
    cloud->push_back(handPoint(map, c, x, y, h));
    if (h <= 0 || ay >= 0.01) continue;
    if (ax > 0.02 && ax < 0.03) ++fingers;
    if (ax < 0.02) ++gap;
  }
  gr::GraspVerifier verifier(cloud, nullptr, kHand);
  const gr::GraspCheck check = verifier.check(grasp);
  EXPECT_GT(fingers, 50);
  EXPECT_GT(gap, 50);
  EXPECT_EQ(check.finger_points, fingers);
  EXPECT_EQ(check.gap_points, gap);
  // Another approach axis (the projection is rebuilt), then the first again.
  const gr::HeightMap other = mapWithApproach(Eigen::Vector3d(0, 0, 1));
  (void)verifier.check(gr::backProject(c, other, kHand));
  EXPECT_EQ(verifier.check(grasp).finger_points, fingers);

  // Far points (sensor garbage within the usable 1e6 m) far along both plane
  // axes of the approach, a few of them: the point grid spans the bulk of the
  // points and keeps these in its border cells; the counts stay the same, and
  // a grasp at a far point counts it.
  const Eigen::Vector3d a = grasp.approach().normalized();
  const Eigen::Vector3d u = a.unitOrthogonal(), v = a.cross(u);
  for (const double s : {-8e5, 8e5}) {
    for (const Eigen::Vector3d& axis : {u, v}) {
      const Eigen::Vector3d p = s * axis;
      cloud->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                     static_cast<float>(p.z())));
    }
  }
  gr::GraspVerifier with_outliers(cloud, nullptr, kHand);
  const gr::GraspCheck far = with_outliers.check(grasp);
  EXPECT_EQ(far.finger_points, fingers);
  EXPECT_EQ(far.gap_points, gap);
  // The same grasp moved onto the last far point (beyond the grid's span, in a
  // border cell), its fingertips 1 cm below it: the point lies in the gap.
  const pcl::PointXYZ& q = cloud->back();
  gr::Grasp moved = grasp;
  moved.position_m = Eigen::Vector3d(q.x, q.y, q.z) + 0.01 * a;
  const gr::GraspCheck at_far = with_outliers.check(moved);
  EXPECT_EQ(at_far.gap_points, 1);
  EXPECT_EQ(at_far.finger_points, 0);
}

TEST(GraspVerifier, EmptyCloudsAndBadInput) {
  const gr::HeightMap map = mapWithApproach(Eigen::Vector3d(0, 0, 1));
  const gr::Grasp grasp = gr::backProject(candidate(), map, kHand);
  auto empty = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  gr::GraspVerifier v0(empty, nullptr, kHand);
  EXPECT_EQ(v0.check(grasp).finger_points, 0);
  EXPECT_EQ(v0.check(grasp).gap_points, 0);
  gr::GraspVerifier v_null(nullptr, nullptr, kHand);
  EXPECT_TRUE(v_null.check(grasp).collisionFree());
  auto nan_only = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  nan_only->push_back(pcl::PointXYZ(std::nanf(""), std::nanf(""), std::nanf("")));
  gr::GraspVerifier v_nan(nan_only, nullptr, kHand);
  EXPECT_EQ(v_nan.check(grasp).finger_points, 0);
  const pcl::Indices bad = {0, 5};
  EXPECT_THROW(gr::GraspVerifier(nan_only, &bad, kHand), std::invalid_argument);
  EXPECT_THROW(gr::GraspVerifier(nan_only, nullptr, kHand, -0.001), std::invalid_argument);
  EXPECT_THROW(gr::GraspVerifier(nan_only, nullptr, kHand, std::nan("")), std::invalid_argument);
  auto one = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  one->push_back(pcl::PointXYZ(0, 0, 0.8f));
  gr::GraspVerifier v1(one, nullptr, kHand);
  gr::Grasp broken = grasp;
  broken.position_m.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(v1.check(broken), std::invalid_argument);
}
