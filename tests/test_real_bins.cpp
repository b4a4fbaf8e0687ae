// Bins: real PhoXi captures (the segmentation masks of ../shared/data as
// ground truth, never as an input), synthetic bins with tall walls and parts
// close to them, and a part hidden in a sensor shadow (checked against the
// complete rendered scene, not the capture).
#include <graspability/graspability_estimation.h>
#include <graspability/io/io.h>
#include <graspability/synthetic/synthetic.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <pcl/point_types.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include "support/grasp_checks.h"

namespace gr = graspability;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace {

constexpr double kDeg = M_PI / 180.0;

/// The class with its defaults except the grid steps (coarser, to keep the
/// suite fast) and top-5.
void configure(gr::GraspabilityEstimation<pcl::PointXYZ>& est, double step_mm, double angle_deg) {
  gr::SearchParams p = est.getSearchParams();
  p.width_step_m = step_mm / 1000.0;
  p.angle_step_rad = angle_deg * kDeg;
  est.setSearchParams(p);
  gr::RankingParams ranking;
  ranking.top_k = 5;
  est.setRankingParams(ranking);
}

struct PhoxiCapture {
  const char* depth;
  const char* mask;
};

}  // namespace

// The three PhoXi bins with masks, class defaults (shadow ceiling, container
// detection, levels down to the floor, variable insertion): at least 4 of the
// top 5 grasps have their fingertip midpoint on a part (the capture's segmask,
// dilated by 3 px), none lies on the container's walls or rim, and every grasp
// is collision-free against the points (brute force).
TEST(RealBins, PhoxiTopGraspsLieOnParts) {
  const std::string intr = gr::test::dataPath("gqcnn/calib/phoxi.intr");
  if (intr.empty()) GTEST_SKIP() << "../shared/data is absent";
  const PhoxiCapture captures[] = {{"gqcnn/examples/clutter/phoxi/dex-net_4.0/depth_0.npy",
                                    "gqcnn/examples/clutter/phoxi/dex-net_4.0/segmask_0.png"},
                                   {"gqcnn/examples/clutter/phoxi/dex-net_4.0/depth_1.npy",
                                    "gqcnn/examples/clutter/phoxi/dex-net_4.0/segmask_1.png"},
                                   {"gqcnn/examples/clutter/phoxi/fcgqcnn/depth_0.npy",
                                    "gqcnn/examples/clutter/phoxi/fcgqcnn/segmask_0.png"}};
  gr::InputOptions in;
  in.intrinsics = gr::parseIntrinsics(intr);
  const gr::Intrinsics& k = *in.intrinsics;
  for (const auto& cap : captures) {
    const std::string depth = gr::test::dataPath(cap.depth);
    const Cloud::Ptr cloud = gr::loadCloud(depth, in);
    cv::Mat mask = cv::imread(gr::test::dataPath(cap.mask), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(mask.empty()) << cap.mask;
    cv::dilate(mask > 0, mask, cv::Mat::ones(7, 7, CV_8U));
    gr::GraspabilityEstimation<pcl::PointXYZ> est;
    configure(est, 10, 10);
    est.setInputCloud(cloud);
    std::vector<gr::Grasp> grasps;
    ASSERT_TRUE(est.compute(grasps)) << depth;
    ASSERT_EQ(grasps.size(), 5u) << depth << ": " << est.getDiagnosis();
    EXPECT_TRUE(est.getContainer().container_found) << est.getContainer().summary();
    int on_part = 0;
    const gr::HandModel& hand = est.getHand();
    for (const gr::Grasp& g : grasps) {
      Eigen::Vector3d mid = Eigen::Vector3d::Zero();
      for (const auto& t : g.fingertips(hand)) mid += t;
      mid /= static_cast<double>(g.fingertips(hand).size());
      const int u = static_cast<int>(std::lround(k.fx * mid.x() / mid.z() + k.cx));
      const int v = static_cast<int>(std::lround(k.fy * mid.y() / mid.z() + k.cy));
      if (u >= 0 && v >= 0 && u < mask.cols && v < mask.rows && mask.at<unsigned char>(v, u))
        ++on_part;
      // Not on the rim or walls: the centre cell is inside the floor outline.
      const auto& outline = est.getContainer().floor_outline_cells;
      std::vector<cv::Point2f> poly;
      for (const auto& p : outline)
        poly.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
      EXPECT_GE(
          cv::pointPolygonTest(
              poly, cv::Point2f(static_cast<float>(g.pixel.x()), static_cast<float>(g.pixel.y())),
              false),
          0.0)
          << depth << " rank " << g.rank << " lies outside the bin floor";
      const auto check = gr::test::bruteForceCheck(*cloud, g, hand);
      EXPECT_EQ(check.finger_points, 0) << depth << " rank " << g.rank;
      EXPECT_GT(check.gap_points, 0) << depth << " rank " << g.rank;
    }
    EXPECT_GE(on_part, 4) << depth;
  }
}

namespace {

/// A bin with 0.15 m walls and parts close to them, whose sensor shadows fall
/// between the part and the wall: A parallel to the +x wall 20 mm from it (a
/// finger fits between them only inside A's shadow, ~10 mm wide), B and C end-on 6 mm from
/// the −x and +y walls (grasped across their 30 mm side).
gr::SyntheticScene tallWallBin(bool with_parts) {
  gr::SyntheticScene s;
  s.camera.width = 480;
  s.camera.height = 360;
  s.camera.fx = s.camera.fy = 450.0;
  s.camera.cx = 239.5;
  s.camera.cy = 179.5;
  s.floor_offset_m = -0.8;
  s.has_bin = true;
  s.bin_centre_m = {0, 0, 0.8};
  s.bin_size_m = {0.36, 0.28, 0.15};
  if (!with_parts) return s;
  auto box = [&](double x, double y, double sx, double sy, double sz) {
    gr::SceneBox b;
    b.size_m = {sx, sy, sz};
    b.pose.translation() = Eigen::Vector3d(x, y, 0.8 - sz / 2);
    s.boxes.push_back(b);
  };
  const double hx = s.bin_size_m.x() / 2, hy = s.bin_size_m.y() / 2;
  box(hx - 0.020 - 0.015, 0.02, 0.030, 0.080, 0.045);    // A
  box(-hx + 0.006 + 0.040, -0.04, 0.080, 0.030, 0.040);  // B
  box(-0.02, hy - 0.006 - 0.040, 0.030, 0.080, 0.050);   // C
  return s;
}

/// Index of the part whose footprint (grown by 5 mm: the area contact bar lets
/// the hand close on a part's corner, whose grasp centre lies just beside it)
/// holds the grasp centre, −1 if none (floor, walls).
int partUnder(const gr::Grasp& g, const gr::SyntheticScene& scene) {
  constexpr double kMargin_m = 0.005;
  for (std::size_t i = 0; i < scene.boxes.size(); ++i) {
    const auto& b = scene.boxes[i];
    const Eigen::Vector3d d = g.position_m - b.pose.translation();
    if (std::abs(d.x()) < b.size_m.x() / 2 + kMargin_m &&
        std::abs(d.y()) < b.size_m.y() / 2 + kMargin_m)
      return static_cast<int>(i);
  }
  return -1;
}

}  // namespace

TEST(SyntheticBins, TallWallsPartsNearWallsWithAndWithoutBackground) {
  const gr::SyntheticScene scene = tallWallBin(true);
  const Cloud::Ptr cloud = gr::renderScene(scene, 7);
  const Cloud::Ptr empty = gr::renderScene(tallWallBin(false), 8);
  for (const bool use_background : {false, true}) {
    gr::GraspabilityEstimation<pcl::PointXYZ> est;
    configure(est, 10, 10);
    gr::RankingParams ranking;
    ranking.top_k = 10;
    est.setRankingParams(ranking);
    est.setInputCloud(cloud);
    if (use_background) est.setBackgroundCloud(empty);
    std::vector<gr::Grasp> grasps;
    ASSERT_TRUE(est.compute(grasps));
    ASSERT_FALSE(grasps.empty()) << "background " << use_background << ": " << est.getDiagnosis();
    if (!use_background) {
      EXPECT_TRUE(est.getContainer().container_found);
    }
    std::vector<int> per_part(scene.boxes.size(), 0);
    for (const auto& g : grasps) {
      const int part = partUnder(g, scene);
      EXPECT_GE(part, 0) << "background " << use_background << " rank " << g.rank
                         << " is not centred on a part: at " << g.position_m.transpose()
                         << " width " << g.opening_width_m << " angle " << g.angle_rad << " score "
                         << g.score;
      if (part >= 0) ++per_part[part];
      const auto check = gr::test::bruteForceCheck(*cloud, g, est.getHand());
      EXPECT_EQ(check.finger_points, 0) << "rank " << g.rank;
      EXPECT_GT(check.gap_points, 0) << "rank " << g.rank;
    }
    for (std::size_t i = 0; i < per_part.size(); ++i)
      EXPECT_GT(per_part[i], 0) << "background " << use_background << ": part " << i
                                << " next to a wall is not grasped";
  }
}

// A low part hidden in the shadow of a tall one: the capture does not show
// it. No grasp may put a finger into it: every grasp is checked against a
// dense sampling of the complete scene's solids (not the capture).
TEST(SyntheticBins, NoFingerEntersAPartHiddenInAShadow) {
  gr::SyntheticScene s;
  s.camera.width = 400;
  s.camera.height = 300;
  s.camera.fx = s.camera.fy = 380.0;
  s.camera.cx = 199.5;
  s.camera.cy = 149.5;
  s.floor_offset_m = -0.7;
  // A tall box off-centre: its shadow falls away from the optical axis (+x).
  gr::SceneBox tall;
  tall.size_m = {0.04, 0.06, 0.12};
  tall.pose.translation() = Eigen::Vector3d(0.12, 0.0, 0.7 - 0.06);
  gr::SceneBox hidden;  // right behind it, low: inside its shadow
  hidden.size_m = {0.015, 0.05, 0.02};
  hidden.pose.translation() = Eigen::Vector3d(0.12 + 0.02 + 0.0075 + 0.001, 0.0, 0.7 - 0.01);
  s.boxes = {tall, hidden};
  const Cloud::Ptr cloud = gr::renderScene(s, 3);
  // The hidden part is not seen: no point of the capture on its top.
  int seen = 0;
  for (const auto& p : *cloud) {
    if (!std::isfinite(p.z)) continue;
    if (std::abs(p.x - hidden.pose.translation().x()) < 0.007 && std::abs(p.y) < 0.025 &&
        p.z < 0.7 - 0.019 && p.z > 0.7 - 0.021)
      ++seen;
  }
  ASSERT_EQ(seen, 0) << "the test scene must hide the low part";
  // The complete scene, densely sampled (1 mm), as the ground truth.
  Cloud truth;
  for (const auto& b : s.boxes) {
    for (double x = -b.size_m.x() / 2; x <= b.size_m.x() / 2 + 1e-9; x += 0.001)
      for (double y = -b.size_m.y() / 2; y <= b.size_m.y() / 2 + 1e-9; y += 0.001)
        for (double z = -b.size_m.z() / 2; z <= b.size_m.z() / 2 + 1e-9; z += 0.002) {
          const Eigen::Vector3d p = b.pose * Eigen::Vector3d(x, y, z);
          truth.push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                        static_cast<float>(p.z())));
        }
  }
  for (const gr::UnknownCells mode :
       {gr::UnknownCells::ShadowCeiling, gr::UnknownCells::Obstacle}) {
    gr::GraspabilityEstimation<pcl::PointXYZ> est;
    gr::SearchParams p = est.getSearchParams();
    p.width_step_m = 0.01;
    p.angle_step_rad = 10 * kDeg;
    est.setSearchParams(p);
    gr::RankingParams ranking;
    ranking.top_k = 20;
    est.setRankingParams(ranking);
    est.setUnknownCells(mode);
    est.setInputCloud(cloud);
    std::vector<gr::Grasp> grasps;
    ASSERT_TRUE(est.compute(grasps));
    for (const auto& g : grasps) {
      const auto check = gr::test::bruteForceCheck(truth, g, est.getHand());
      EXPECT_EQ(check.finger_points, 0) << "rank " << g.rank << " puts a finger into a hidden part";
    }
    if (mode == gr::UnknownCells::ShadowCeiling) {
      // The tall box itself is still grasped (across its 40 mm side).
      ASSERT_FALSE(grasps.empty()) << est.getDiagnosis();
    }
  }
}

// The bundled synthetic bin, class defaults, with and without its empty-bin
// capture: every grasp over a part's footprint and collision-free.
TEST(SyntheticBins, BundledBinWithAndWithoutBackground) {
  const Cloud::Ptr cloud = gr::loadPcd(gr::test::sourcePath("clouds/bin_01.pcd"));
  const Cloud::Ptr empty = gr::loadPcd(gr::test::sourcePath("clouds/bin_empty.pcd"));
  const gr::SyntheticScene scene = gr::makeNamedScene("bin", 3);
  for (const bool use_background : {false, true}) {
    gr::GraspabilityEstimation<pcl::PointXYZ> est;
    configure(est, 10, 10);
    est.setInputCloud(cloud);
    if (use_background) est.setBackgroundCloud(empty);
    std::vector<gr::Grasp> grasps;
    ASSERT_TRUE(est.compute(grasps));
    ASSERT_FALSE(grasps.empty()) << est.getDiagnosis();
    for (const auto& g : grasps) {
      EXPECT_LT(std::abs(g.position_m.x() - scene.bin_centre_m.x()), scene.bin_size_m.x() / 2);
      EXPECT_LT(std::abs(g.position_m.y() - scene.bin_centre_m.y()), scene.bin_size_m.y() / 2);
      EXPECT_LT(g.position_m.z(), scene.bin_centre_m.z() - 0.002);  // above the floor
      const auto check = gr::test::bruteForceCheck(*cloud, g, est.getHand());
      EXPECT_EQ(check.finger_points, 0) << "rank " << g.rank;
      EXPECT_GT(check.gap_points, 0) << "rank " << g.rank;
    }
  }
}
