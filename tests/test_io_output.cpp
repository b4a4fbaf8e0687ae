// Tests of io.h's outputs: the grasps' JSON, the overlay and image writing.

#include <graspability/hand/hand_model.h>
#include <graspability/io/io.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "support/io_files.h"

using graspability::test::expectRuntimeError;
using graspability::test::TempDir;

namespace {

constexpr double kPi = 3.14159265358979323846;
const float kNaN = std::numeric_limits<float>::quiet_NaN();

}  // namespace

// ===========================================================================
// JSON and overlay

namespace {

graspability::Grasp knownGrasp() {
  graspability::Grasp g;
  g.position_m = Eigen::Vector3d(0.01, -0.02, 0.75);
  // Columns closing, breadth, approach: a rotation about z by 30° (not symmetric).
  const double a = 30 * kPi / 180;
  g.rotation << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  g.opening_width_m = 0.04;
  g.insertion_depth_m = 0.03;
  g.level_m = 0.045;
  g.score = 0.875;
  g.angle_rad = a;
  g.pixel = Eigen::Vector2d(12.5, 7.5);
  g.rank = 1;
  return g;
}

graspability::HandModel testHand() {
  return graspability::HandModel::parallel(0.010, 0.020, 0.020, 0.060, 0.030);
}

}  // namespace

TEST(Json, KnownGraspRoundTrip) {
  const graspability::HandModel hand = testHand();
  graspability::Grasp second = knownGrasp();
  second.rank = 2;
  second.score = std::nan("");
  const std::string text = graspability::graspsToJson({knownGrasp(), second}, hand, "scene.pcd");
  const nlohmann::json doc = nlohmann::json::parse(text);
  EXPECT_EQ(doc["input"], "scene.pcd");
  EXPECT_EQ(doc["grasp_count"], 2);
  const auto& h = doc["hand"];
  EXPECT_EQ(h["type"], hand.typeName());
  EXPECT_DOUBLE_EQ(h["finger_width_m"].get<double>(), 0.010);
  EXPECT_DOUBLE_EQ(h["finger_breadth_m"].get<double>(), 0.020);
  EXPECT_DOUBLE_EQ(h["opening_min_m"].get<double>(), 0.020);
  EXPECT_DOUBLE_EQ(h["opening_max_m"].get<double>(), 0.060);
  EXPECT_DOUBLE_EQ(h["insertion_depth_m"].get<double>(), 0.030);
  EXPECT_NEAR(h["symmetry_period_rad"].get<double>(), kPi, 1e-12);
  ASSERT_EQ(h["fingers"].size(), hand.fingers().size());
  EXPECT_EQ(h["fingers"][0]["polygon_m"].size(), hand.fingers()[0].polygon_m.size());

  ASSERT_EQ(doc["grasps"].size(), 2u);
  const auto& g = doc["grasps"][0];
  const graspability::Grasp ref = knownGrasp();
  EXPECT_EQ(g["rank"], 1);
  EXPECT_DOUBLE_EQ(g["score"].get<double>(), 0.875);
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(g["position_m"][i].get<double>(), ref.position_m[i]);
    EXPECT_DOUBLE_EQ(g["closing"][i].get<double>(), ref.rotation(i, 0));
    EXPECT_DOUBLE_EQ(g["breadth"][i].get<double>(), ref.rotation(i, 1));
    EXPECT_DOUBLE_EQ(g["approach"][i].get<double>(), ref.rotation(i, 2));
    for (int j = 0; j < 3; ++j) {
      EXPECT_DOUBLE_EQ(g["rotation"][i][j].get<double>(), ref.rotation(i, j)) << "row-major";
    }
  }
  // quaternion_xyzw of a 30° turn about z.
  EXPECT_NEAR(g["quaternion_xyzw"][0].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(g["quaternion_xyzw"][1].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(g["quaternion_xyzw"][2].get<double>()), std::sin(15 * kPi / 180), 1e-12);
  EXPECT_NEAR(std::abs(g["quaternion_xyzw"][3].get<double>()), std::cos(15 * kPi / 180), 1e-12);
  EXPECT_DOUBLE_EQ(g["opening_width_m"].get<double>(), 0.04);
  EXPECT_DOUBLE_EQ(g["insertion_depth_m"].get<double>(), 0.03);
  EXPECT_DOUBLE_EQ(g["level_m"].get<double>(), 0.045);
  EXPECT_NEAR(g["angle_deg"].get<double>(), 30.0, 1e-9);
  EXPECT_NEAR(g["angle_rad"].get<double>(), 30 * kPi / 180, 1e-12);
  EXPECT_DOUBLE_EQ(g["pixel"][0].get<double>(), 12.5);
  EXPECT_DOUBLE_EQ(g["pixel"][1].get<double>(), 7.5);
  ASSERT_EQ(g["fingertips_m"].size(), 2u);
  // The fingertips are the opening width apart.
  Eigen::Vector3d t0, t1;
  for (int i = 0; i < 3; ++i) {
    t0[i] = g["fingertips_m"][0][i].get<double>();
    t1[i] = g["fingertips_m"][1][i].get<double>();
  }
  EXPECT_NEAR((t0 - t1).norm(), 0.04, 1e-9);
  EXPECT_TRUE(doc["grasps"][1]["score"].is_null());  // NaN → null

  const nlohmann::json empty = nlohmann::json::parse(graspability::graspsToJson({}, hand, "x"));
  EXPECT_TRUE(empty["grasps"].is_array());
  EXPECT_TRUE(empty["grasps"].empty());
  EXPECT_EQ(empty["grasp_count"], 0);
}

namespace {

/// 50 × 40 map, 2 mm cells: a height ramp along the columns, an unknown block
/// at the bottom-left and a background strip on the right.
graspability::HeightMap testMap() {
  graspability::HeightMap map;
  map.frame.resolution_m = 0.002;
  map.height_m = cv::Mat(40, 50, CV_32FC1);
  for (int r = 0; r < 40; ++r) {
    for (int c = 0; c < 50; ++c) map.height_m.at<float>(r, c) = 0.001f * static_cast<float>(c);
  }
  map.height_m(cv::Rect(0, 30, 10, 10)).setTo(kNaN);
  map.background = cv::Mat::zeros(40, 50, CV_8UC1);
  map.background(cv::Rect(45, 0, 5, 40)).setTo(255);
  return map;
}

bool greenish(const cv::Vec3b& p) { return p[1] > p[0] + 20 && p[1] > p[2] + 20; }

}  // namespace

TEST(Overlay, SizeColoursAndFingerPlacement) {
  const graspability::HeightMap map = testMap();
  const graspability::HandModel hand = testHand();
  graspability::Grasp g = knownGrasp();
  g.pixel = Eigen::Vector2d(25.0, 20.0);
  g.angle_rad = kPi / 2;  // fingers along the rows
  g.opening_width_m = 0.03;
  const cv::Mat image = graspability::renderOverlay(map, {g}, hand, 640);
  const int s = 13;  // smallest integer scale with 50·s >= 640
  ASSERT_EQ(image.type(), CV_8UC3);
  ASSERT_EQ(image.cols, 50 * s);
  ASSERT_EQ(image.rows, 40 * s);
  auto at = [&](double col, double row) {
    return image.at<cv::Vec3b>(static_cast<int>(row * s), static_cast<int>(col * s));
  };
  EXPECT_EQ(at(2.5, 35.5), cv::Vec3b(0, 0, 0));  // unknown is black
  const cv::Vec3b bg = at(47.5, 2.5);
  EXPECT_GT(bg[0], bg[1] + 20);  // background tinted blue
  const cv::Vec3b lo = at(12.5, 2.5), hi = at(40.5, 2.5);
  EXPECT_EQ(lo[0], lo[1]);
  EXPECT_EQ(lo[1], lo[2]);  // grey
  EXPECT_GT(hi[0], lo[0]);  // higher = brighter

  // Finger centres at θ = 90°: (0, ±(d/2 + w/2)) in the hand frame → rows.
  const double offset_cells = (0.015 + 0.005) / 0.002;
  EXPECT_TRUE(greenish(at(25.0, 20.0 + offset_cells)));
  EXPECT_TRUE(greenish(at(25.0, 20.0 - offset_cells)));
  EXPECT_FALSE(greenish(at(25.0 + offset_cells, 20.0)));  // not along the columns
  // Each finger polygon from the hand model covers tinted pixels.
  for (const auto& poly : hand.fingerPolygons({g.opening_width_m, g.angle_rad})) {
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (const auto& p : poly) centre += p;
    centre /= static_cast<double>(poly.size());
    EXPECT_TRUE(greenish(at(25.0 + centre.x() / 0.002, 20.0 + centre.y() / 0.002)));
  }

  // Rank 2 in a different colour; a small min size keeps scale 1.
  g.rank = 2;
  const cv::Mat other = graspability::renderOverlay(map, {g}, hand, 10);
  EXPECT_EQ(other.cols, 50);
  const cv::Vec3b finger = other.at<cv::Vec3b>(static_cast<int>(20 + offset_cells), 25);
  EXPECT_FALSE(greenish(finger));
  EXPECT_GT(finger[2], finger[0] + 20);  // orange: red above blue

  EXPECT_THROW(graspability::renderOverlay(graspability::HeightMap{}, {}, hand),
               std::invalid_argument);
  EXPECT_THROW(graspability::renderOverlay(map, {}, hand, 0), std::invalid_argument);
}

TEST(WriteImage, WritesAndReportsErrors) {
  TempDir dir;
  const cv::Mat image(7, 9, CV_8UC3, cv::Scalar(1, 2, 3));
  const std::string ok = dir.file("ok.png");
  graspability::writeImage(ok, image);
  const cv::Mat back = cv::imread(ok, cv::IMREAD_COLOR);
  EXPECT_EQ(back.cols, 9);
  EXPECT_EQ(back.rows, 7);
  const std::string no_folder = dir.file("no/such/folder/x.png");
  expectRuntimeError([&] { graspability::writeImage(no_folder, image); }, no_folder,
                     "does not exist");
  const std::string no_ext = dir.file("x.unknown_extension");
  expectRuntimeError([&] { graspability::writeImage(no_ext, image); }, no_ext);
  expectRuntimeError([&] { graspability::writeImage(ok, cv::Mat()); }, ok, "empty");
}
