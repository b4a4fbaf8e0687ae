// End-to-end tests of GraspabilityEstimation on synthetic scenes whose right
// answer is known, plus its error contract. Every returned grasp is checked
// against the input points by brute force (support/grasp_checks.h).
#include <graspability/graspability_estimation.h>
#include <graspability/synthetic/synthetic.h>

#include <gtest/gtest.h>
#include <pcl/common/io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <limits>

#include "support/grasp_checks.h"

namespace gr = graspability;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace {

constexpr double kDeg = M_PI / 180.0;

gr::SearchParams coarseSearch() {
  gr::SearchParams p;
  p.width_step_m = 0.005;
  p.angle_step_rad = 10 * kDeg;
  p.level_step_m = 0.005;
  p.max_levels = 12;
  return p;
}

std::vector<gr::Grasp> detect(const Cloud::ConstPtr& cloud, const gr::HandModel& hand,
                              gr::Method method = gr::Method::Exact,
                              const Cloud::ConstPtr& background = nullptr,
                              gr::ApproachMode mode = gr::ApproachMode::Fixed, int top_k = 5,
                              double min_contact_ratio = 0.0) {
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(cloud);
  est.setHand(hand);
  est.setResolution(0.002);
  gr::SearchParams search = coarseSearch();
  search.min_contact_ratio = min_contact_ratio;
  est.setSearchParams(search);
  gr::RankingParams ranking;
  ranking.top_k = top_k;
  est.setRankingParams(ranking);
  est.setMethod(method);
  est.setApproachMode(mode);
  if (background) est.setBackgroundCloud(background);
  std::vector<gr::Grasp> grasps;
  EXPECT_TRUE(est.compute(grasps));
  return grasps;
}

// Every grasp: no input point inside a finger volume, object points in the gap.
void expectCollisionFree(const Cloud& cloud, const std::vector<gr::Grasp>& grasps,
                         const gr::HandModel& hand) {
  for (const auto& g : grasps) {
    const auto check = gr::test::bruteForceCheck(cloud, g, hand);
    EXPECT_EQ(check.finger_points, 0) << "grasp rank " << g.rank;
    EXPECT_GT(check.gap_points, 0) << "grasp rank " << g.rank;
  }
}

// In-plane distance (orthogonal to the approach) between a grasp and a point.
double planeDistance(const gr::Grasp& g, const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = p - g.position_m;
  return (d - d.dot(g.approach()) * g.approach()).norm();
}

// Three fingers at 120° close on a box of width b only if 0.75·d > b (one
// finger on one side at d/2, two on the other at d/4) and the pair's spread
// clears the box: a 40 mm box needs a larger hand than hands/three_finger.yaml.
// Offset of a grasp centre from a box centre, in the plane orthogonal to the
// approach, split along the box's long (x) and short (y) axes.
Eigen::Vector2d boxOffset(const gr::Grasp& g, const gr::SceneBox& box) {
  const Eigen::Vector3d d = g.position_m - box.pose.translation();
  const Eigen::Vector3d in_plane = d - d.dot(g.approach()) * g.approach();
  return {std::abs(in_plane.dot(box.pose.linear().col(0))),
          std::abs(in_plane.dot(box.pose.linear().col(1)))};
}

gr::HandModel threeFinger() {
  return gr::HandModel::threeFinger(0.010, 0.015, 0.040, 0.100, 0.030);
}

}  // namespace

TEST(GraspabilityEstimation, BoxOnFloorParallelHand) {
  const gr::SyntheticScene scene = gr::makeNamedScene("box", 1);
  const Cloud::Ptr cloud = gr::renderScene(scene, 1);
  const gr::HandModel hand = gr::defaultParallelHand();
  const auto grasps = detect(cloud, hand);
  ASSERT_FALSE(grasps.empty());
  const gr::Grasp& best = grasps.front();
  const gr::SceneBox& box = scene.boxes.at(0);
  const Eigen::Vector3d centre = box.pose.translation();
  const Eigen::Matrix3d axes = box.pose.linear();
  // The short side is the box's y (0.04 m): the hand closes across it.
  ASSERT_LT(box.size_m.y(), box.size_m.x());
  EXPECT_GT(std::abs(best.closing().dot(axes.col(1))), std::cos(10 * kDeg));
  EXPECT_LT(planeDistance(best, centre), 0.006);
  EXPECT_GT(best.opening_width_m, box.size_m.y());
  EXPECT_LE(best.opening_width_m, hand.openingMax_m() + 1e-9);
  // Fingertips end w below a level at the box top (within one level step).
  const double top_z = centre.z() - box.size_m.z() / 2;
  EXPECT_NEAR(best.position_m.z(), top_z + hand.insertionDepth_m(), 0.0055);
  EXPECT_NEAR(best.approach().z(), 1.0, 1e-9);
  expectCollisionFree(*cloud, grasps, hand);
}

TEST(GraspabilityEstimation, BoxOnFloorThreeFingerHand) {
  const gr::SyntheticScene scene = gr::makeNamedScene("box", 1);
  const Cloud::Ptr cloud = gr::renderScene(scene, 1);
  const gr::HandModel hand = threeFinger();
  // The bulky-part bar (the box fills half the hexagonal gap): with the default
  // area bar any 50 mm² of contact passes and the three-finger hand's best
  // grasp may turn by up to ~20° on the box (measured; see docs/method.md, "Contact").
  const auto grasps =
      detect(cloud, hand, gr::Method::Exact, nullptr, gr::ApproachMode::Fixed, 5, 0.5);
  ASSERT_FALSE(grasps.empty());
  const gr::Grasp& best = grasps.front();
  const gr::SceneBox& box = scene.boxes.at(0);
  // Finger 0 closes across the short side from one side, fingers 1 and 2 from
  // the other, their faces at +d/2 and −d/4 along the closing axis: the box
  // centre lies midway, d/8 from the hand centre towards finger 0. Along the
  // long side the grasp may be anywhere on the box (a feasible strip).
  EXPECT_GT(std::abs(best.closing().dot(box.pose.linear().col(1))), std::cos(10 * kDeg));
  gr::Grasp centred = best;
  centred.position_m += best.opening_width_m / 8 * best.closing();
  const Eigen::Vector2d off = boxOffset(centred, box);
  EXPECT_LT(off.y(), 0.004);
  EXPECT_LT(off.x(), box.size_m.x() / 2 - hand.fingerBreadth_m() / 2);
  EXPECT_GT(best.opening_width_m, box.size_m.y());
  const double top_z = box.pose.translation().z() - box.size_m.z() / 2;
  EXPECT_NEAR(best.position_m.z(), top_z + hand.insertionDepth_m(), 0.0055);
  expectCollisionFree(*cloud, grasps, hand);
}

TEST(GraspabilityEstimation, LyingCylinderIsGraspedAcrossItsDiameter) {
  const gr::SyntheticScene scene = gr::makeNamedScene("cylinder", 2);
  const Cloud::Ptr cloud = gr::renderScene(scene, 2);
  const gr::HandModel hand = gr::defaultParallelHand();
  const auto grasps = detect(cloud, hand);
  ASSERT_FALSE(grasps.empty());
  const gr::Grasp& best = grasps.front();
  const gr::SceneCylinder& cyl = scene.cylinders.at(0);
  const Eigen::Vector3d axis = cyl.pose.linear().col(2);
  EXPECT_LT(std::abs(best.closing().dot(axis)), std::sin(10 * kDeg));
  // Centre on the axis line (in the plane orthogonal to the approach).
  const Eigen::Vector3d rel = best.position_m - cyl.pose.translation();
  const Eigen::Vector3d off_axis = rel - rel.dot(axis) * axis;
  const Eigen::Vector3d off_plane = off_axis - off_axis.dot(best.approach()) * best.approach();
  EXPECT_LT(off_plane.norm(), 0.004);
  EXPECT_GT(best.opening_width_m, 2 * cyl.radius_m);
  expectCollisionFree(*cloud, grasps, hand);
}

TEST(GraspabilityEstimation, BinGraspsAreOnTopPartsNeverOnWalls) {
  for (const std::uint32_t seed : {3u, 4u}) {
    // With sensor noise (0.5 mm) and 1 % dropouts, as the bundled clouds/.
    gr::SyntheticScene scene = gr::makeNamedScene("bin", seed);
    scene.camera.noise_sigma_m = 0.0005;
    scene.camera.dropout_fraction = 0.01;
    gr::SyntheticScene empty = gr::makeNamedScene("bin-empty", seed);
    empty.camera = scene.camera;
    const Cloud::Ptr cloud = gr::renderScene(scene, seed);
    const Cloud::Ptr background = gr::renderScene(empty, seed + 100);
    const gr::HandModel hand = gr::defaultParallelHand();
    const auto grasps = detect(cloud, hand, gr::Method::Exact, background);
    ASSERT_FALSE(grasps.empty()) << "seed " << seed;
    const Eigen::Vector3d bin = scene.bin_centre_m;
    for (const auto& g : grasps) {
      // Inside the bin's inner area, away from the walls by at least the gap half-width.
      EXPECT_LT(std::abs(g.position_m.x() - bin.x()), scene.bin_size_m.x() / 2) << "seed " << seed;
      EXPECT_LT(std::abs(g.position_m.y() - bin.y()), scene.bin_size_m.y() / 2) << "seed " << seed;
      // The fingertips are above the bin floor: a level on a part, not on the floor.
      EXPECT_LT(g.position_m.z(), bin.z() - 0.002) << "seed " << seed;
      // The grasp centre lies over some part.
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& b : scene.boxes)
        nearest = std::min(nearest, planeDistance(g, b.pose.translation()) - b.size_m.x() / 2);
      for (const auto& c : scene.cylinders)
        nearest = std::min(nearest, planeDistance(g, c.pose.translation()) - c.length_m / 2);
      EXPECT_LT(nearest, 0.0) << "seed " << seed << " rank " << g.rank;
    }
    expectCollisionFree(*cloud, grasps, hand);
  }
}

TEST(GraspabilityEstimation, ObliqueViewUsesTheSupportPlane) {
  const gr::SyntheticScene scene = gr::makeNamedScene("oblique-box", 5);
  const Cloud::Ptr cloud = gr::renderScene(scene, 5);
  const gr::HandModel hand = gr::defaultParallelHand();
  const auto grasps =
      detect(cloud, hand, gr::Method::Exact, nullptr, gr::ApproachMode::SupportPlane);
  ASSERT_FALSE(grasps.empty());
  const gr::Grasp& best = grasps.front();
  // Approach along the floor normal, pointing into the floor (away from the camera).
  EXPECT_GT(best.approach().dot(-scene.floor_normal), std::cos(2 * kDeg));
  const gr::SceneBox& box = scene.boxes.at(0);
  // The box's far end is in the sensor shadow (unknown = obstacle), which
  // shortens the feasible strip at that end: centred across, not along.
  const Eigen::Vector2d off = boxOffset(best, box);
  EXPECT_LT(off.y(), 0.004);
  EXPECT_LT(off.x(), box.size_m.x() / 2 - hand.fingerBreadth_m() / 2);
  EXPECT_GT(std::abs(best.closing().dot(box.pose.linear().col(1))), std::cos(10 * kDeg));
  expectCollisionFree(*cloud, grasps, hand);
}

TEST(GraspabilityEstimation, SetIndicesRestrictsTheSearch) {
  const gr::SyntheticScene scene = gr::makeNamedScene("bin", 3);
  const Cloud::Ptr cloud = gr::renderScene(scene, 3);
  // Region of interest: the half of the bin with x > centre.
  pcl::IndicesPtr roi(new pcl::Indices);
  for (std::size_t i = 0; i < cloud->size(); ++i)
    if (std::isfinite((*cloud)[i].x) && (*cloud)[i].x > scene.bin_centre_m.x() + 0.03)
      roi->push_back(static_cast<int>(i));
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(cloud);
  est.setIndices(roi);
  est.setSearchParams(coarseSearch());
  std::vector<gr::Grasp> grasps;
  ASSERT_TRUE(est.compute(grasps));
  for (const auto& g : grasps) EXPECT_GT(g.position_m.x(), scene.bin_centre_m.x() + 0.03);
  expectCollisionFree(*cloud, grasps, est.getHand());
}

TEST(GraspabilityEstimation, BadInputGivesEmptyResultNotACrash) {
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  std::vector<gr::Grasp> grasps(3);
  EXPECT_FALSE(est.compute(grasps));  // no input
  EXPECT_TRUE(grasps.empty());

  Cloud::Ptr empty(new Cloud);
  est.setInputCloud(empty);
  EXPECT_FALSE(est.compute(grasps));
  EXPECT_TRUE(grasps.empty());

  Cloud::Ptr nan_cloud(new Cloud(40, 30));
  for (auto& p : *nan_cloud) p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
  est.setInputCloud(nan_cloud);
  EXPECT_TRUE(est.compute(grasps));  // no finite point: warning, no grasp
  EXPECT_TRUE(grasps.empty());

  const Cloud::Ptr cloud = gr::renderScene(gr::makeNamedScene("box", 1), 1);
  est.setInputCloud(cloud);
  pcl::IndicesPtr bad(new pcl::Indices{0, static_cast<int>(cloud->size()) + 5});
  est.setIndices(bad);
  EXPECT_FALSE(est.compute(grasps));
  EXPECT_TRUE(grasps.empty());
}

TEST(GraspabilityEstimation, SettersRejectBadValuesAndKeepTheOldOne) {
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  est.setResolution(0.003);
  EXPECT_THROW(est.setResolution(-1.0), std::invalid_argument);
  EXPECT_THROW(est.setResolution(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_DOUBLE_EQ(est.getResolution(), 0.003);
  EXPECT_THROW(est.setApproachAxis(Eigen::Vector3d::Zero()), std::invalid_argument);
  EXPECT_NEAR(est.getApproachAxis().z(), 1.0, 1e-12);
  gr::SearchParams bad;
  bad.width_step_m = 0.0;
  EXPECT_THROW(est.setSearchParams(bad), std::invalid_argument);
  EXPECT_DOUBLE_EQ(est.getSearchParams().width_step_m, gr::SearchParams().width_step_m);
  gr::RankingParams bad_rank;
  bad_rank.top_k = 0;
  EXPECT_THROW(est.setRankingParams(bad_rank), std::invalid_argument);
  EXPECT_EQ(est.getRankingParams().top_k, gr::RankingParams().top_k);
  EXPECT_THROW(est.setFillHoles(-2), std::invalid_argument);
  try {
    est.setResolution(5.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("setResolution"), std::string::npos);
  }
}

TEST(GraspabilityEstimation, OtherPointTypesGiveTheSameGrasps) {
  const Cloud::Ptr cloud = gr::renderScene(gr::makeNamedScene("box", 1), 1);
  pcl::PointCloud<pcl::PointXYZRGB>::Ptr rgb(new pcl::PointCloud<pcl::PointXYZRGB>);
  pcl::copyPointCloud(*cloud, *rgb);
  gr::GraspabilityEstimation<pcl::PointXYZRGB> est;
  est.setInputCloud(rgb);
  est.setSearchParams(coarseSearch());
  std::vector<gr::Grasp> a;
  ASSERT_TRUE(est.compute(a));
  const auto b = detect(cloud, gr::defaultParallelHand(), gr::Method::Exact, nullptr,
                        gr::ApproachMode::Fixed, gr::RankingParams().top_k);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR((a[i].position_m - b[i].position_m).norm(), 0.0, 1e-9);
    EXPECT_DOUBLE_EQ(a[i].score, b[i].score);
  }
}

TEST(GraspabilityEstimation, EigenFitWithRefinementIsCollisionFreeAndOnTheBox) {
  const gr::SyntheticScene scene = gr::makeNamedScene("box", 1);
  const Cloud::Ptr cloud = gr::renderScene(scene, 1);
  const gr::HandModel hand = gr::defaultParallelHand();
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(cloud);
  est.setSearchParams(coarseSearch());
  est.setMethod(gr::Method::EigenFit);
  est.setRefine(true);
  std::vector<gr::Grasp> grasps;
  ASSERT_TRUE(est.compute(grasps));
  ASSERT_FALSE(grasps.empty());
  const gr::SceneBox& box = scene.boxes.at(0);
  const Eigen::Vector2d off = boxOffset(grasps.front(), box);
  EXPECT_LT(off.y(), 0.004);
  EXPECT_LT(off.x(), box.size_m.x() / 2);
  EXPECT_GT(grasps.front().opening_width_m, box.size_m.y());
  expectCollisionFree(*cloud, grasps, hand);
}
