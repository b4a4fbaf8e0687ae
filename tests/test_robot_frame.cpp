// Grasps in the robot's base frame: loadPose() (4x4 / 3x4 text matrices),
// transformGrasp() checked by hand, and a real capture (the ARC tote with its
// camera-0.pose.txt) whose base-frame grasps land inside the tote, each
// checked against the capture's points.
#include <graspability/graspability_estimation.h>
#include <graspability/io/io.h>
#include <graspability/scene/scene.h>

#include <gtest/gtest.h>
#include <pcl/point_types.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <unistd.h>

#include "support/grasp_checks.h"

namespace gr = graspability;
namespace fs = std::filesystem;

namespace {

const char* const kArc = "arc-robot-vision/parallel-jaw-grasping/convnet/demo/";

/// A file in a per-process temporary folder.
std::string tempFile(const std::string& name, const std::string& text) {
  const fs::path dir =
      fs::temp_directory_path() / ("graspability_test_robot_frame_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

void expectPoseError(const std::string& name, const std::string& text, const std::string& phrase) {
  const std::string path = tempFile(name, text);
  try {
    (void)gr::loadPose(path);
    ADD_FAILURE() << name << " was accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find(phrase), std::string::npos) << what;
  }
}

}  // namespace

TEST(RobotFrame, LoadsTheArcCameraPoseAndItsTop3x4Rows) {
  const std::string path = gr::test::dataPath(std::string(kArc) + "camera-0.pose.txt");
  if (path.empty()) GTEST_SKIP() << "../shared/data is absent";
  const Eigen::Isometry3d pose = gr::loadPose(path);
  // The first and last entries of the file's top rows.
  EXPECT_DOUBLE_EQ(pose.matrix()(0, 0), 1.98836029e-02);
  EXPECT_DOUBLE_EQ(pose.matrix()(0, 3), 1.31785858e+00);
  EXPECT_DOUBLE_EQ(pose.matrix()(2, 3), 4.53302950e-01);
  const std::string rows3 =
      tempFile("pose3x4.txt",
               "1.98836029e-02, 8.61323118e-01, -5.07668376e-01, 1.31785858e+00\n"
               "9.99724865e-01, -2.34479140e-02, -6.26587193e-04, 1.95855036e-01\n"
               "-1.24434587e-02, -5.07516205e-01, -8.61552358e-01, 4.53302950e-01\n");
  EXPECT_TRUE(gr::loadPose(rows3).matrix().isApprox(pose.matrix(), 1e-12));
}

TEST(RobotFrame, RefusesFilesThatAreNotAPoseInMetres) {
  expectPoseError("nine.txt", "1 0 0\n0 1 0\n0 0 1\n", "holds 9 numbers");
  expectPoseError("text.txt", "1 0 0 0 0 1 0 0 0 0 1 0 zero 0 0 1\n", "not a number");
  expectPoseError("scaled.txt", "2 0 0 0\n0 2 0 0\n0 0 2 0\n0 0 0 1\n", "not orthonormal");
  expectPoseError("mirror.txt", "-1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n", "reflection");
  expectPoseError("mm.txt", "1 0 0 1317.9\n0 1 0 195.9\n0 0 1 453.3\n0 0 0 1\n", "in mm?");
  expectPoseError("row.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 1 1\n", "last row");
  try {
    (void)gr::loadPose("/nonexistent/camera.pose.txt");
    ADD_FAILURE() << "a missing file was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/camera.pose.txt"), std::string::npos);
  }
}

// A grasp moved by a quarter turn about z and a translation, by hand.
TEST(RobotFrame, TransformGraspMovesPositionRotationAndFingertips) {
  gr::Grasp g;
  g.position_m = Eigen::Vector3d(0.1, 0.2, 0.7);
  g.rotation = Eigen::Matrix3d::Identity();  // closing x, breadth y, approach z (camera)
  g.opening_width_m = 0.04;
  g.level_m = 0.05;
  g.angle_rad = 0.3;
  g.pixel = Eigen::Vector2d(12.5, 7.5);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // x -> y, y -> -x
  t.translation() = Eigen::Vector3d(1.0, 2.0, 3.0);
  const gr::Grasp b = gr::transformGrasp(g, t);
  EXPECT_TRUE(b.position_m.isApprox(Eigen::Vector3d(1.0 - 0.2, 2.0 + 0.1, 3.7), 1e-12));
  EXPECT_TRUE(b.closing().isApprox(Eigen::Vector3d(0, 1, 0), 1e-12));
  EXPECT_TRUE(b.breadth().isApprox(Eigen::Vector3d(-1, 0, 0), 1e-12));
  EXPECT_TRUE(b.approach().isApprox(Eigen::Vector3d(0, 0, 1), 1e-12));
  // Height-map quantities stay.
  EXPECT_EQ(b.level_m, g.level_m);
  EXPECT_EQ(b.angle_rad, g.angle_rad);
  EXPECT_EQ(b.pixel, g.pixel);
  const gr::HandModel hand = gr::defaultParallelHand();
  const auto tips_cam = g.fingertips(hand);
  const auto tips_base = b.fingertips(hand);
  ASSERT_EQ(tips_cam.size(), tips_base.size());
  for (std::size_t i = 0; i < tips_cam.size(); ++i)
    EXPECT_TRUE(tips_base[i].isApprox(t * tips_cam[i], 1e-12));
  // TCP 20 mm and pre-grasp 100 mm further back along the approach.
  EXPECT_TRUE(b.tcpPosition_m(0.02).isApprox(Eigen::Vector3d(0.8, 2.1, 3.68), 1e-12));
  EXPECT_TRUE(b.pregraspPosition_m(0.02, 0.1).isApprox(Eigen::Vector3d(0.8, 2.1, 3.58), 1e-12));
  EXPECT_TRUE(b.pose().matrix().isApprox((t * g.pose()).matrix(), 1e-12));
  Eigen::Isometry3d scaled = t;
  scaled.linear() *= 1.01;
  EXPECT_THROW(gr::transformGrasp(g, scaled), std::invalid_argument);
}

// The ARC tote seen obliquely by camera 0: the grasps of the same run with
// and without setSensorPose() differ by exactly the pose (entry by entry),
// and in the base frame they lie in the tote (bin-position.txt: the middle of
// its bottom at 0.9745, 0.1828, -0.22 m), approaching downwards.
TEST(RobotFrame, ArcToteGraspsComeOutInTheBaseFrameInsideTheTote) {
  const std::string depth = gr::test::dataPath(std::string(kArc) + "input-0.depth.png");
  if (depth.empty()) GTEST_SKIP() << "../shared/data is absent";
  gr::InputOptions in;
  in.intrinsics =
      gr::parseIntrinsics(gr::test::dataPath(std::string(kArc) + "camera-0.intrinsics.txt"));
  in.depth_scale_m_per_unit = 1e-4;
  const auto cloud = gr::loadCloud(depth, in);
  const Eigen::Isometry3d pose =
      gr::loadPose(gr::test::dataPath(std::string(kArc) + "camera-0.pose.txt"));

  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(cloud);
  est.setResolution(0.004);  // coarse cells keep the test fast
  gr::RankingParams ranking;
  ranking.top_k = 3;
  est.setRankingParams(ranking);
  std::vector<gr::Grasp> camera_grasps, base_grasps;
  // With the pose the approach is the world's down; the camera-frame grasps
  // are searched along that same axis, given.
  est.setSensorPose(pose);
  ASSERT_TRUE(est.compute(base_grasps));
  EXPECT_EQ(est.getApproachChoice().source, "gravity");
  const Eigen::Vector3d down = est.getApproachChoice().axis;
  EXPECT_LT((pose.linear() * down - Eigen::Vector3d(0, 0, -1)).norm(), 1e-6);
  est.clearSensorPose();
  est.setApproachMode(gr::ApproachMode::Fixed);
  est.setApproachAxis(down);
  ASSERT_TRUE(est.compute(camera_grasps));
  ASSERT_FALSE(camera_grasps.empty()) << est.getDiagnosis();
  // Each camera-frame grasp is collision-free against the capture's points,
  // with material between the fingers (brute force, not the height map).
  for (const gr::Grasp& g : camera_grasps) {
    const auto check = gr::test::bruteForceCheck(*cloud, g, est.getHand());
    EXPECT_EQ(check.finger_points, 0) << "rank " << g.rank;
    EXPECT_GT(check.gap_points, 0) << "rank " << g.rank;
  }
  ASSERT_EQ(base_grasps.size(), camera_grasps.size());
  const Eigen::Matrix4d m = pose.matrix();
  for (std::size_t k = 0; k < base_grasps.size(); ++k) {
    const gr::Grasp& c = camera_grasps[k];
    const gr::Grasp& b = base_grasps[k];
    for (int i = 0; i < 3; ++i) {
      double p = m(i, 3);
      for (int j = 0; j < 3; ++j) p += m(i, j) * c.position_m[j];
      EXPECT_NEAR(b.position_m[i], p, 1e-9);
      for (int col = 0; col < 3; ++col) {
        double r = 0;
        for (int j = 0; j < 3; ++j) r += m(i, j) * c.rotation(j, col);
        EXPECT_NEAR(b.rotation(i, col), r, 1e-9);
      }
    }
    const Eigen::Vector2d bin_xy(0.9745, 0.1828);
    EXPECT_LT((b.position_m.head<2>() - bin_xy).norm(), 0.45) << "grasp " << k;
    EXPECT_GT(b.position_m.z(), -0.25) << "grasp " << k;  // not below the tote's bottom
    EXPECT_LT(b.position_m.z(), 0.15) << "grasp " << k;
    EXPECT_LT(b.approach().z(), -0.5) << "grasp " << k << " does not approach from above";
  }
  est.clearSensorPose();
  Eigen::Isometry3d bad = pose;
  bad.translation() *= 1000.0;  // millimetres
  EXPECT_THROW(est.setSensorPose(bad), std::invalid_argument);
  EXPECT_FALSE(est.getSensorPose().has_value());
}
