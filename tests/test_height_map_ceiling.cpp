// Tests of the unknown cells' ceilings: the shadow ceiling under the camera's
// lines of sight and the orthographic ceiling of top-down height images.
#include <graspability/scene/height_map.h>
#include <graspability/scene/height_map_projection.h>
#include <graspability/synthetic/synthetic.h>

#include "detail/thread_pool.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <pcl/point_types.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <thread>

#include "support/height_map_scenes.h"

namespace gr = graspability;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using gr::test::finitePoint;
using gr::test::paramsAt;
using gr::test::renderNamed;

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

// A floor at z = 1 m (camera frame) sampled every millimetre on x in
// [x0, x0 + 0.25] m, |y| <= 0.05 m, with no points (unknown cells) where
// hole_x0 < x < hole_x1 and |y| < 0.02 m.
Cloud floorWithHole(double x0, double hole_x0, double hole_x1) {
  Cloud cloud;
  const int i0 = static_cast<int>(std::lround(x0 * 1000.0));
  for (int i = i0; i <= i0 + 250; ++i) {
    for (int j = -50; j <= 50; ++j) {
      const double x = 0.001 * i, y = 0.001 * j;
      if (x > hole_x0 && x < hole_x1 && std::abs(y) < 0.02) continue;  // the hole
      cloud.push_back({static_cast<float>(x), static_cast<float>(y), 1.0f});
    }
  }
  return cloud;
}

// Whether two matrices hold the same bits (sizes and types included).
bool sameBits(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

}  // namespace

// Known geometry: one point P 5 cm above a floor, at the near edge of a hole
// in it (no points: unknown cells), seen from the origin 0.5 m to its side (a
// line of sight that falls 3.8 mm per 2 mm cell). It continues over the hole
// down to 5 cm below the floor. Each unknown
// cell it passes must get a ceiling at least the ray's highest height over
// the cell, and (3 x 3 dilation, away from the small-hole bound near known
// cells) no more than the highest over the cell's neighbours: taken from a
// fine sampling of the ray here, independent of the ray march.
TEST(ShadowCeiling, BoundsTheCellsUnderALineOfSight) {
  const double res = 0.002;
  Cloud cloud = floorWithHole(0.40, 0.5005, 0.6);
  const Eigen::Vector3d p(0.5, 0.0, 0.95);
  cloud.push_back(
      {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
  gr::HeightMap map = gr::projectHeightMap(cloud, nullptr, paramsAt(res));
  std::vector<Eigen::Vector3f> points;
  for (const auto& q : cloud) points.emplace_back(q.x, q.y, q.z);
  const int hole_passes = 2;
  gr::computeShadowCeiling(map, points, Eigen::Vector3d::Zero(), hole_passes, 2);
  ASSERT_EQ(map.unknown_ceiling_m.size(), map.height_m.size());
  // The ray's highest height over each cell it passes, from P to 5 cm below the floor.
  const float neg_inf = -std::numeric_limits<float>::infinity();
  cv::Mat highest(map.height_m.size(), CV_32F, cv::Scalar(neg_inf));
  const Eigen::Vector3d dir = p.normalized();
  double floor_h = 0;
  map.frame.pointToCell(Eigen::Vector3d(0.0, 0.0, 1.0), &floor_h);
  for (double t = p.norm();; t += 1e-5) {
    double h = 0;
    const Eigen::Vector2d cell = map.frame.pointToCell(t * dir, &h);
    if (h < floor_h - 0.05 + 1e-4) break;
    const int c = static_cast<int>(std::floor(cell.x())),
              r = static_cast<int>(std::floor(cell.y()));
    ASSERT_TRUE(c >= 0 && c < map.cols() && r >= 0 && r < map.rows());
    float& v = highest.at<float>(r, c);
    v = std::max(v, static_cast<float>(h));
  }
  const Eigen::Vector2d p_cell = map.frame.pointToCell(p);
  const int p_col = static_cast<int>(std::floor(p_cell.x()));
  int checked_low = 0, checked_high = 0;
  for (int r = 0; r < map.rows(); ++r) {
    for (int c = 0; c < map.cols(); ++c) {
      const float top = highest.at<float>(r, c);
      if (top == neg_inf || std::isfinite(map.height_m.at<float>(r, c))) continue;
      const float ceiling = map.unknown_ceiling_m.at<float>(r, c);
      EXPECT_GE(ceiling, top - 1e-5f) << "cell (" << c << ", " << r << ")";
      ++checked_low;
      if (std::abs(c - p_col) <= hole_passes + 1) continue;  // the small-hole bound: P's own height
      float reach = neg_inf;
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) reach = std::max(reach, highest.at<float>(r + dr, c + dc));
      EXPECT_LE(ceiling, reach + 1e-5f) << "cell (" << c << ", " << r << ")";
      EXPECT_LT(ceiling,
                static_cast<float>(-p.dot(map.frame.approach) - map.frame.height_offset_m));
      ++checked_high;
    }
  }
  EXPECT_GE(checked_low, 20);  // the shadow is about 53 mm long: 26 cells
  EXPECT_GE(checked_high, 15);
}

// Points beyond the map (computeShadowCeiling() takes any points): a ray
// that starts off the map stops there, so they change nothing, beyond any
// side, and also when the line of sight runs into the map over unknown cells
// (the untested steps of the ray march must not start off the map).
TEST(ShadowCeiling, PointsOffTheMapChangeNothing) {
  const auto cloud = renderNamed("bin", 3);
  const gr::HeightMap base = gr::projectHeightMap(*cloud, nullptr, paramsAt(0.002));
  std::vector<Eigen::Vector3f> points;
  for (const auto& p : *cloud)
    if (finitePoint(p)) points.emplace_back(p.x, p.y, p.z);
  gr::HeightMap plain = base;
  gr::computeShadowCeiling(plain, points, Eigen::Vector3d::Zero(), 2, 2);
  // Camera-frame points 5 to 20 cells beyond each side of the map, at the
  // map's middle and off its corners, some straight along a map axis.
  const gr::HeightMapFrame& f = base.frame;
  const double res = f.resolution_m, h_mid = 0.05;
  auto cameraPoint = [&](double col, double row) {
    const Eigen::Vector3d p = f.axis_u * (f.u_min_m + col * res) +
                              f.axis_v * (f.v_min_m + row * res) -
                              f.approach * (h_mid + f.height_offset_m);
    return Eigen::Vector3f(p.cast<float>());
  };
  std::vector<Eigen::Vector3f> with_off = points;
  const double cols = base.cols(), rows = base.rows();
  for (double d : {5.0, 20.0}) {
    with_off.push_back(cameraPoint(-d, rows / 2));
    with_off.push_back(cameraPoint(cols + d, rows / 2));
    with_off.push_back(cameraPoint(cols / 2, -d));
    with_off.push_back(cameraPoint(cols / 2, rows + d));
    with_off.push_back(cameraPoint(-d, -d));
    with_off.push_back(cameraPoint(cols + d, rows + d));
  }
  gr::HeightMap off = base;
  gr::computeShadowCeiling(off, with_off, Eigen::Vector3d::Zero(), 2, 2);
  EXPECT_TRUE(sameBits(off.unknown_ceiling_m, plain.unknown_ceiling_m));
  // A point beyond the left edge whose line of sight runs into the map, over
  // a hole (unknown cells) at that edge, 11 cm above the floor there: it
  // starts off the map, so it bounds nothing.
  const Cloud floor = floorWithHole(0.40, 0.4005, 0.45);
  const gr::HeightMap floor_map = gr::projectHeightMap(floor, nullptr, paramsAt(0.002));
  std::vector<Eigen::Vector3f> floor_points;
  for (const auto& q : floor) floor_points.emplace_back(q.x, q.y, q.z);
  gr::HeightMap without = floor_map, with = floor_map;
  gr::computeShadowCeiling(without, floor_points, Eigen::Vector3d::Zero(), 2, 1);
  floor_points.emplace_back(0.36f, 0.0f, 0.80f);
  ASSERT_LT(floor_map.frame.pointToCell(Eigen::Vector3d(0.36, 0.0, 0.80)).x(), -10.0);
  gr::computeShadowCeiling(with, floor_points, Eigen::Vector3d::Zero(), 2, 1);
  EXPECT_TRUE(sameBits(with.unknown_ceiling_m, without.unknown_ceiling_m));
}

// A line of sight that passes one row beside an unknown cell, never over it,
// still bounds it (the 3×3 maximum of the rays closes the gaps between them).
TEST(ShadowCeiling, ARayBesideAnUnknownCellBoundsIt) {
  const double res = 0.002;
  const Cloud full = floorWithHole(0.40, 1.0, 1.0);  // no hole yet
  const gr::HeightMapFrame f = gr::projectHeightMap(full, nullptr, paramsAt(res)).frame;
  // The unknown cell: the floor's points in one cell near the map's middle
  // are left out (so the frame stays the same).
  const Eigen::Vector2d mid = f.pointToCell(Eigen::Vector3d(0.52, 0.0, 1.0));
  const int hole_col = static_cast<int>(std::floor(mid.x())),
            hole_row = static_cast<int>(std::floor(mid.y()));
  Cloud cloud;
  for (const auto& q : full) {
    const Eigen::Vector2d cell = f.pointToCell(Eigen::Vector3d(q.x, q.y, q.z));
    if (static_cast<int>(std::floor(cell.x())) == hole_col &&
        static_cast<int>(std::floor(cell.y())) == hole_row)
      continue;
    cloud.push_back(q);
  }
  const gr::HeightMap base = gr::projectHeightMap(cloud, nullptr, paramsAt(res));
  ASSERT_EQ(base.frame.u_min_m, f.u_min_m);
  ASSERT_EQ(base.frame.v_min_m, f.v_min_m);
  ASSERT_FALSE(std::isfinite(base.height_m.at<float>(hole_row, hole_col)));
  // Q: 2 cm above the floor over the centre of the cell one row beside the
  // hole; P: on the line of sight through Q, 10 cm above the floor. The ray
  // beyond P stays in that row (it drifts by < 0.3 mm across it).
  double floor_h = 0, q_h = 0;
  f.pointToCell(Eigen::Vector3d(0.52, 0.0, 1.0), &floor_h);
  const Eigen::Vector3d q_point = f.cellToPoint(hole_col + 0.5, hole_row + 1.5, floor_h + 0.02);
  f.pointToCell(q_point, &q_h);
  ASSERT_NEAR(q_h, floor_h + 0.02, 1e-12);
  const Eigen::Vector3d p = q_point * (0.90 / q_point.z());
  std::vector<Eigen::Vector3f> points;
  for (const auto& c : cloud) points.emplace_back(c.x, c.y, c.z);
  gr::HeightMap without = base;
  gr::computeShadowCeiling(without, points, Eigen::Vector3d::Zero(), 0, 2);
  const float floor_only = without.unknown_ceiling_m.at<float>(hole_row, hole_col);
  ASSERT_LT(floor_only, q_h - 0.01);  // the floor's own rays stay below the floor
  points.push_back(p.cast<float>());
  gr::HeightMap with = base;
  gr::computeShadowCeiling(with, points, Eigen::Vector3d::Zero(), 0, 2);
  const float ceiling = with.unknown_ceiling_m.at<float>(hole_row, hole_col);
  // The ray's height over the neighbour cell is within a half-cell step of
  // Q's; over the hole's 3×3 it is highest entering column hole_col − 1,
  // 1.5 cells (3 mm) before Q, where it is 3 mm × dz/dx (< 1.9) above Q.
  EXPECT_GE(ceiling, q_h - 0.005);
  EXPECT_LE(ceiling, q_h + 0.007);
}

// The rays are split over the workers and their maps combined by maximum:
// the same ceiling for any thread count, bit for bit, and one that bounds
// some unknown cells (the shadows beside the parts of a bin).
TEST(ShadowCeiling, SameForEveryThreadCount) {
  const auto cloud = renderNamed("bin", 3);
  const gr::HeightMap base = gr::projectHeightMap(*cloud, nullptr, paramsAt(0.002));
  std::vector<Eigen::Vector3f> points;
  for (const auto& p : *cloud)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
      points.emplace_back(p.x, p.y, p.z);
  ASSERT_GT(points.size(), 1000u);
  // Workers wait for each other before they take rays, so that with several
  // threads more than one map is filled and the maps are merged.
  int expected_workers = 1;
  std::atomic<int> started{0};
  gr::detail::ThreadPoolHooks hooks;
  hooks.on_worker = [&] {
    ++started;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (started.load() < expected_workers && std::chrono::steady_clock::now() < until)
      std::this_thread::yield();
  };
  const gr::detail::ThreadPoolHooks previous = gr::detail::setThreadPoolHooks(hooks);
  cv::Mat one;
  for (int threads : {1, 2, 3, 0}) {
    gr::HeightMap map = base;
    started = 0;
    expected_workers = threads == 0 ? 1 : threads;
    gr::computeShadowCeiling(map, points, Eigen::Vector3d::Zero(), 2, threads);
    if (threads > 1) {
      EXPECT_EQ(started.load(), threads);
    }
    ASSERT_EQ(map.unknown_ceiling_m.size(), map.height_m.size());
    if (threads == 1) {
      one = map.unknown_ceiling_m.clone();
      int bounded = 0;
      for (int r = 0; r < one.rows; ++r)
        for (int c = 0; c < one.cols; ++c)
          bounded +=
              !std::isfinite(map.height_m.at<float>(r, c)) && std::isfinite(one.at<float>(r, c));
      EXPECT_GT(bounded, 0) << "no unknown cell lies under a line of sight";
      continue;
    }
    EXPECT_TRUE(sameBits(one, map.unknown_ceiling_m)) << threads << " threads";
  }
  gr::detail::setThreadPoolHooks(previous);
  gr::HeightMap map = base;
  EXPECT_THROW(gr::computeShadowCeiling(map, points, Eigen::Vector3d::Zero(), 2, -1),
               std::invalid_argument);
  // No points: no ray bounds anything (the holes' and the unbounded rule only).
  gr::HeightMap no_rays = base;
  gr::computeShadowCeiling(no_rays, {}, Eigen::Vector3d::Zero(), 2, 2);
  ASSERT_EQ(no_rays.unknown_ceiling_m.size(), base.height_m.size());
}

// A top-down height image has no shadows: a one-cell dropout on a surface
// takes its highest known neighbour, a wide dropout the lowest known height,
// and a map with nothing known is an obstacle everywhere.
TEST(OrthographicCeiling, SmallHolesTakeTheirNeighboursLargeOnesTheFloor) {
  gr::HeightMap map;
  map.frame.resolution_m = 0.001;
  map.height_m = cv::Mat(40, 40, CV_32F, cv::Scalar(0.010f));  // floor at 10 mm
  map.height_m(cv::Rect(5, 5, 6, 6)).setTo(0.050f);            // a 50 mm block
  map.height_m.at<float>(7, 7) = kNaN;                         // a dropout on the block
  map.height_m(cv::Rect(20, 20, 15, 15)).setTo(kNaN);          // a wide dropout
  map.height_m.at<float>(3, 30) = 0.004f;                      // the lowest known cell
  gr::computeOrthographicCeiling(map, 2);
  ASSERT_EQ(map.unknown_ceiling_m.size(), map.height_m.size());
  EXPECT_FLOAT_EQ(map.unknown_ceiling_m.at<float>(7, 7), 0.050f);
  EXPECT_FLOAT_EQ(map.unknown_ceiling_m.at<float>(27, 27), 0.004f);  // far from any data
  EXPECT_FLOAT_EQ(map.unknown_ceiling_m.at<float>(20, 20), 0.010f);  // a corner: its neighbours
  EXPECT_FLOAT_EQ(map.unknown_ceiling_m.at<float>(0, 0), 0.010f);    // known: its own height

  gr::HeightMap none;
  none.frame.resolution_m = 0.001;
  none.height_m = cv::Mat(8, 8, CV_32F, cv::Scalar(kNaN));
  gr::computeOrthographicCeiling(none, 2);
  EXPECT_TRUE(std::isinf(none.unknown_ceiling_m.at<float>(4, 4)));
  gr::HeightMap empty;
  EXPECT_THROW(gr::computeOrthographicCeiling(empty, 2), std::invalid_argument);
}
