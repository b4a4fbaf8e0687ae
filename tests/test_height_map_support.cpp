// Tests of the height map's background labelling and of the RANSAC
// support-plane approach, on synthetic scenes of known shape.
#include <graspability/scene/height_map.h>
#include <graspability/scene/height_map_projection.h>
#include <graspability/synthetic/synthetic.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "support/height_map_scenes.h"

namespace gr = graspability;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using gr::test::finitePoint;
using gr::test::paramsAt;
using gr::test::renderNamed;

namespace {

constexpr double kPi = 3.14159265358979323846;
const float kNaN = std::numeric_limits<float>::quiet_NaN();

}  // namespace

// ---------------------------------------------------------------------------
// Background

namespace {
bool nearAnyPart(const gr::SyntheticScene& scene, const Eigen::Vector3d& p, double margin) {
  for (const auto& b : scene.boxes) {
    const Eigen::Vector3d q = (b.pose.inverse() * p).cwiseAbs() - 0.5 * b.size_m;
    if (q.maxCoeff() < margin) return true;
  }
  for (const auto& c : scene.cylinders) {
    const Eigen::Vector3d q = c.pose.inverse() * p;
    if (std::hypot(q.x(), q.y()) < c.radius_m + margin &&
        std::abs(q.z()) < 0.5 * c.length_m + margin)
      return true;
  }
  return false;
}
}  // namespace

TEST(MarkBackground, MarksFloorAndWallsButNotTheParts) {
  const auto scene = gr::makeNamedScene("bin", 6);
  const auto cloud = gr::renderScene(scene, 0);
  const auto empty_cloud = gr::renderScene(gr::makeNamedScene("bin-empty", 6), 0);
  const double res = 0.002;
  auto map = gr::projectHeightMap(*cloud, nullptr, paramsAt(res));
  const auto background = gr::projectIntoFrame(*empty_cloud, map);
  gr::markBackground(map, background, 0.003);
  ASSERT_EQ(map.background.size(), map.height_m.size());
  ASSERT_EQ(map.background.type(), CV_8U);

  int part_cells = 0, part_marked = 0, other_cells = 0, other_marked = 0, unknown_marked = 0;
  for (int r = 0; r < map.rows(); ++r) {
    for (int c = 0; c < map.cols(); ++c) {
      const float h = map.height_m.at<float>(r, c);
      const bool marked = map.background.at<std::uint8_t>(r, c) != 0;
      if (!std::isfinite(h) || !std::isfinite(background.height_m.at<float>(r, c))) {
        unknown_marked += marked;
        continue;
      }
      // Is the highest surface in this cell a part? Test the cell's top points
      // against the solids, generously (a cell spans 2 mm).
      bool on_part = false;
      for (const double dc : {0.05, 0.5, 0.95})
        for (const double dr : {0.05, 0.5, 0.95})
          on_part |= nearAnyPart(scene, map.frame.cellToPoint(c + dc, r + dr, h), 1e-3);
      // The bin floor is at height 0. Cells whose highest point is on a part but
      // within 5 mm of the floor (the foot of a part's side) are ambiguous at a
      // 3 mm tolerance: not counted either way.
      if (on_part && h < 0.005f) continue;
      if (on_part) {
        ++part_cells;
        part_marked += marked;
      } else {
        ++other_cells;
        other_marked += marked;
      }
    }
  }
  EXPECT_GT(part_cells, 2000);
  EXPECT_EQ(part_marked, 0);
  EXPECT_EQ(unknown_marked, 0);
  EXPECT_GT(other_cells, 10000);
  EXPECT_EQ(other_marked, other_cells);

  // Errors: size mismatch, empty maps, bad tolerance; the labels stay as they were.
  const cv::Mat before = map.background.clone();
  gr::HeightMap small;
  small.height_m = cv::Mat(3, 3, CV_32F, cv::Scalar(0.f));
  EXPECT_THROW(gr::markBackground(map, small, 0.003), std::invalid_argument);
  gr::HeightMap nothing;
  EXPECT_THROW(gr::markBackground(nothing, nothing, 0.003), std::invalid_argument);
  EXPECT_THROW(gr::markBackground(map, background, -0.001), std::invalid_argument);
  EXPECT_THROW(gr::markBackground(map, background, std::nan("")), std::invalid_argument);
  EXPECT_EQ(cv::countNonZero(map.background != before), 0);
}

// ---------------------------------------------------------------------------
// Support plane

TEST(EstimateSupportApproach, RecoversTheTiltedFloorAndTheBoxTopIsFlat) {
  const auto scene = gr::makeNamedScene("oblique-box", 0);
  const auto cloud = gr::renderScene(scene, 0);
  double fraction = 0.0;
  const Eigen::Vector3d a = gr::estimateSupportApproach(*cloud, nullptr, 0.005, &fraction);
  const Eigen::Vector3d truth = -scene.floor_normal.normalized();  // into the floor
  EXPECT_LT(std::acos(std::min(1.0, a.dot(truth))) * 180.0 / kPi, 1.0);
  EXPECT_NEAR(a.norm(), 1.0, 1e-9);
  EXPECT_GT(fraction, 0.8);
  EXPECT_LE(fraction, 1.0);

  gr::HeightMapParams params = paramsAt(0.002);
  params.approach = a;
  const auto map = gr::projectHeightMap(*cloud, nullptr, params);
  const double box_height = scene.boxes[0].size_m.z();
  // Interior of the box top: cells whose 3 × 3 neighbourhood is all above half
  // the box height (cells on the outline may hold only side points).
  double lo = 1e9, hi = -1e9;
  int top_cells = 0;
  auto high = [&](int r, int c) {
    const float h = map.height_m.at<float>(r, c);
    return std::isfinite(h) && h > 0.5 * box_height;
  };
  for (int r = 1; r + 1 < map.rows(); ++r)
    for (int c = 1; c + 1 < map.cols(); ++c) {
      bool interior = true;
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) interior = interior && high(r + dr, c + dc);
      if (interior) {
        const float h = map.height_m.at<float>(r, c);
        ++top_cells;
        lo = std::min<double>(lo, h);
        hi = std::max<double>(hi, h);
      }
    }
  EXPECT_GT(top_cells, 800);
  EXPECT_LT(hi - lo, 0.002);  // flat top (sides are seen obliquely, cells keep the top)
  EXPECT_NEAR(hi, box_height, 0.001);

  // The camera-z height map of the same cloud is not flat on the box top.
  const auto straight = gr::projectHeightMap(*cloud, nullptr, paramsAt(0.002));
  double s_lo = 0, s_hi = 0;
  ASSERT_TRUE(straight.heightRange(s_lo, s_hi));
  EXPECT_GT(s_hi - s_lo, 0.1);
}

TEST(EstimateSupportApproach, TopDownFloorAndDeterminism) {
  const auto cloud = renderNamed("bin", 3);
  double f1 = 0.0, f2 = 0.0;
  const Eigen::Vector3d a1 = gr::estimateSupportApproach(*cloud, nullptr, 0.005, &f1);
  const Eigen::Vector3d a2 = gr::estimateSupportApproach(*cloud, nullptr, 0.005, &f2);
  EXPECT_TRUE(a1 == a2);
  EXPECT_EQ(f1, f2);
  EXPECT_LT(std::acos(std::min(1.0, a1.z())) * 180.0 / kPi, 1.0);  // +z, away from the camera
  EXPECT_GT(f1, 0.3);
  // Indices restrict the points: only the left third of the floor (x < −0.25 m).
  pcl::Indices left;
  for (std::size_t i = 0; i < cloud->size(); ++i)
    if (finitePoint((*cloud)[i]) && (*cloud)[i].x < -0.25f)
      left.push_back(static_cast<pcl::index_t>(i));
  double f3 = 0.0;
  const Eigen::Vector3d a3 = gr::estimateSupportApproach(*cloud, &left, 0.005, &f3);
  EXPECT_LT(std::acos(std::min(1.0, a3.z())) * 180.0 / kPi, 1.0);
  EXPECT_GT(f3, 0.99);  // only floor there
}

TEST(EstimateSupportApproach, ErrorsAreClear) {
  Cloud nan(20, 10, pcl::PointXYZ(kNaN, kNaN, kNaN));
  EXPECT_THROW(gr::estimateSupportApproach(nan, nullptr), std::runtime_error);
  Cloud two;
  two.push_back({0.f, 0.f, 1.f});
  two.push_back({0.1f, 0.f, 1.f});
  EXPECT_THROW(gr::estimateSupportApproach(two, nullptr), std::runtime_error);
  // Collinear points define no plane.
  Cloud line;
  for (int i = 0; i < 50; ++i) line.push_back({0.01f * static_cast<float>(i), 0.f, 1.f});
  EXPECT_THROW(gr::estimateSupportApproach(line, nullptr), std::runtime_error);
  const auto cloud = renderNamed("box");
  EXPECT_THROW(gr::estimateSupportApproach(*cloud, nullptr, 0.0), std::invalid_argument);
  EXPECT_THROW(gr::estimateSupportApproach(*cloud, nullptr, std::nan("")), std::invalid_argument);
}
