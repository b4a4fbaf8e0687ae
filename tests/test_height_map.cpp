// Tests of the height map and its projection from PCL clouds: geometry of the
// frame, per-cell maxima against brute force on synthetic scenes of known
// shape, the size guard, bad points, hole filling, background labelling and
// the RANSAC support-plane approach.
#include <graspability/height_map/height_map.h>
#include <graspability/height_map/height_map_projection.h>
// The template definitions, for a point type the library does not precompile
// (PointXYZI); the precompiled types still link to the library (extern template).
#include <graspability/height_map/impl/height_map_projection.hpp>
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
#include <map>
#include <random>
#include <string>
#include <thread>

namespace gr = graspability;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace {

constexpr double kPi = 3.14159265358979323846;
const float kNaN = std::numeric_limits<float>::quiet_NaN();

Cloud::Ptr renderNamed(const std::string& name, std::uint32_t seed = 0) {
  return gr::renderScene(gr::makeNamedScene(name, seed), 0);
}

gr::HeightMapParams paramsAt(double resolution_m) {
  gr::HeightMapParams p;
  p.resolution_m = resolution_m;
  return p;
}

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

bool finitePoint(const pcl::PointXYZ& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

// Bitwise equality of two height maps (NaN patterns included) and their frames.
void expectSameMap(const gr::HeightMap& a, const gr::HeightMap& b) {
  ASSERT_EQ(a.rows(), b.rows());
  ASSERT_EQ(a.cols(), b.cols());
  EXPECT_EQ(a.frame.u_min_m, b.frame.u_min_m);
  EXPECT_EQ(a.frame.v_min_m, b.frame.v_min_m);
  EXPECT_EQ(a.frame.height_offset_m, b.frame.height_offset_m);
  EXPECT_EQ(a.frame.resolution_m, b.frame.resolution_m);
  EXPECT_TRUE(a.frame.approach == b.frame.approach);
  for (int r = 0; r < a.rows(); ++r)
    ASSERT_EQ(std::memcmp(a.height_m.ptr<float>(r), b.height_m.ptr<float>(r),
                          sizeof(float) * static_cast<std::size_t>(a.cols())),
              0)
        << "row " << r;
}

// Brute-force height map: every cell the maximum of the heights of its points.
void expectCellMaxima(const Cloud& cloud, const gr::HeightMap& map) {
  const auto& f = map.frame;
  std::vector<float> best(static_cast<std::size_t>(map.rows() * map.cols()),
                          -std::numeric_limits<float>::infinity());
  for (const auto& pt : cloud.points) {
    if (!finitePoint(pt)) continue;
    const Eigen::Vector3d p(pt.x, pt.y, pt.z);
    const int col = static_cast<int>(std::floor((p.dot(f.axis_u) - f.u_min_m) / f.resolution_m));
    const int row = static_cast<int>(std::floor((p.dot(f.axis_v) - f.v_min_m) / f.resolution_m));
    ASSERT_GE(col, 0);
    ASSERT_LT(col, map.cols());
    ASSERT_GE(row, 0);
    ASSERT_LT(row, map.rows());
    float& b = best[static_cast<std::size_t>(row * map.cols() + col)];
    b = std::max(b, static_cast<float>(-p.dot(f.approach) - f.height_offset_m));
  }
  for (int r = 0; r < map.rows(); ++r) {
    for (int c = 0; c < map.cols(); ++c) {
      const float expected = best[static_cast<std::size_t>(r * map.cols() + c)];
      const float got = map.height_m.at<float>(r, c);
      if (std::isinf(expected)) {
        ASSERT_TRUE(std::isnan(got)) << r << "," << c;
      } else {
        ASSERT_FLOAT_EQ(got, expected) << r << "," << c;
      }
    }
  }
}

}  // namespace

// ---------------------------------------------------------------------------
// Frame geometry

TEST(MakePlaneAxes, CameraZGivesExactlyXAndY) {
  gr::HeightMapFrame f;
  gr::makePlaneAxes({0, 0, 3.0}, f);
  EXPECT_TRUE(f.approach == Eigen::Vector3d(0, 0, 1));
  EXPECT_TRUE(f.axis_u == Eigen::Vector3d(1, 0, 0));
  EXPECT_TRUE(f.axis_v == Eigen::Vector3d(0, 1, 0));
}

TEST(MakePlaneAxes, OrthonormalRightHandedWithUFromCameraX) {
  std::mt19937 rng(17);
  std::normal_distribution<double> g;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d a(g(rng), g(rng), g(rng));
    gr::HeightMapFrame f;
    gr::makePlaneAxes(a, f);
    EXPECT_NEAR(f.approach.norm(), 1.0, 1e-12);
    EXPECT_NEAR(f.axis_u.norm(), 1.0, 1e-12);
    EXPECT_NEAR(f.axis_v.norm(), 1.0, 1e-12);
    EXPECT_NEAR((f.approach - a.normalized()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(f.axis_u.dot(f.approach), 0.0, 1e-12);
    EXPECT_NEAR(f.axis_v.dot(f.approach), 0.0, 1e-12);
    EXPECT_NEAR((f.axis_u.cross(f.axis_v) - f.approach).norm(), 0.0, 1e-12);
    const Eigen::Vector3d x_proj = Eigen::Vector3d::UnitX() - f.approach.x() * f.approach;
    if (x_proj.norm() > 0.2) {
      EXPECT_NEAR((f.axis_u - x_proj.normalized()).norm(), 0.0, 1e-12);
    }
  }
  gr::HeightMapFrame f;
  gr::makePlaneAxes({-1, 0, 0}, f);  // x along the approach: u from camera y
  EXPECT_NEAR((f.axis_u - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((f.axis_u.cross(f.axis_v) - f.approach).norm(), 0.0, 1e-12);
}

TEST(MakePlaneAxes, DegenerateApproachThrowsAndLeavesTheFrame) {
  gr::HeightMapFrame f;
  f.axis_u = {0, 1, 0};
  EXPECT_THROW(gr::makePlaneAxes(Eigen::Vector3d::Zero(), f), std::invalid_argument);
  EXPECT_THROW(gr::makePlaneAxes({0, std::nan(""), 1}, f), std::invalid_argument);
  EXPECT_THROW(gr::makePlaneAxes({0, 0, std::numeric_limits<double>::infinity()}, f),
               std::invalid_argument);
  EXPECT_TRUE(f.axis_u == Eigen::Vector3d(0, 1, 0));
}

TEST(HeightMapFrame, PlaneDirectionAndRoundTrip) {
  gr::HeightMapFrame f;
  gr::makePlaneAxes(Eigen::Vector3d(0.2, -0.4, 1.0), f);
  f.u_min_m = -0.3;
  f.v_min_m = 0.1;
  f.height_offset_m = -0.9;
  f.resolution_m = 0.0015;
  EXPECT_NEAR((f.planeDirection(0.0) - f.axis_u).norm(), 0.0, 1e-15);
  EXPECT_NEAR((f.planeDirection(kPi / 2) - f.axis_v).norm(), 0.0, 1e-15);
  EXPECT_NEAR((f.planeDirection(kPi / 4) - (f.axis_u + f.axis_v) / std::sqrt(2.0)).norm(), 0.0,
              1e-15);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int i = 0; i < 100; ++i) {
    const double theta = uni(rng) * kPi;
    EXPECT_NEAR(f.planeDirection(theta).norm(), 1.0, 1e-12);
    EXPECT_NEAR(f.planeDirection(theta).dot(f.approach), 0.0, 1e-12);
    const Eigen::Vector3d p(uni(rng), uni(rng), 1.0 + uni(rng));
    double h = 0.0;
    const Eigen::Vector2d cell = f.pointToCell(p, &h);
    EXPECT_NEAR((f.cellToPoint(cell.x(), cell.y(), h) - p).norm(), 0.0, 1e-12);
    EXPECT_NEAR(h, -p.dot(f.approach) - f.height_offset_m, 1e-12);
    // Moving by one cell along u moves the point by one resolution along axis_u.
    const Eigen::Vector3d q = f.cellToPoint(cell.x() + 1.0, cell.y(), h);
    EXPECT_NEAR(((q - p) - f.resolution_m * f.axis_u).norm(), 0.0, 1e-12);
  }
}

TEST(HeightMap, KnownCellsAndHeightRange) {
  gr::HeightMap map;
  double lo = 0.0, hi = 0.0;
  EXPECT_EQ(map.knownCells(), 0);
  EXPECT_FALSE(map.heightRange(lo, hi));
  map.height_m = cv::Mat(4, 5, CV_32F, cv::Scalar(kNaN));
  EXPECT_EQ(map.knownCells(), 0);
  EXPECT_FALSE(map.heightRange(lo, hi));
  map.height_m.at<float>(1, 2) = 0.25f;
  map.height_m.at<float>(3, 4) = -0.5f;
  map.height_m.at<float>(0, 0) = std::numeric_limits<float>::infinity();  // not finite: unknown
  EXPECT_EQ(map.knownCells(), 2);
  ASSERT_TRUE(map.heightRange(lo, hi));
  EXPECT_DOUBLE_EQ(lo, -0.5);
  EXPECT_DOUBLE_EQ(hi, 0.25);
}

// ---------------------------------------------------------------------------
// Projection

TEST(ProjectHeightMap, BoxOnFloorHasKnownHeights) {
  const auto scene = gr::makeNamedScene("box", 0);
  const auto cloud = gr::renderScene(scene, 0);
  const double res = 0.002;
  const auto map = gr::projectHeightMap(*cloud, nullptr, paramsAt(res));
  EXPECT_EQ(map.frame.resolution_m, res);
  EXPECT_NEAR(map.frame.height_offset_m, -0.8, 1e-6);  // lowest point: the floor at z = 0.8

  // Size from the bounds of the points; the origin lies half a cell before
  // the lowest point (the projection's cell rule).
  double u_min = 1e9, u_max = -1e9, v_min = 1e9, v_max = -1e9;
  for (const auto& p : cloud->points) {
    u_min = std::min<double>(u_min, p.x);
    u_max = std::max<double>(u_max, p.x);
    v_min = std::min<double>(v_min, p.y);
    v_max = std::max<double>(v_max, p.y);
  }
  u_min -= res / 2;
  v_min -= res / 2;
  EXPECT_EQ(map.cols(), static_cast<int>(std::floor((u_max - u_min) / res)) + 1);
  EXPECT_EQ(map.rows(), static_cast<int>(std::floor((v_max - v_min) / res)) + 1);
  EXPECT_EQ(map.frame.u_min_m, u_min);
  EXPECT_EQ(map.frame.v_min_m, v_min);

  const auto& box = scene.boxes[0];
  const double half_x = 0.5 * box.size_m.x(), half_y = 0.5 * box.size_m.y();
  int top_cells = 0;
  for (int r = 0; r < map.rows(); ++r) {
    for (int c = 0; c < map.cols(); ++c) {
      const float h = map.height_m.at<float>(r, c);
      const Eigen::Vector3d centre = map.frame.cellToPoint(c + 0.5, r + 0.5, 0.0);
      const double ax = std::abs(centre.x()), ay = std::abs(centre.y());
      if (ax < half_x - res && ay < half_y - res) {  // well inside the top face
        ASSERT_TRUE(std::isfinite(h));
        EXPECT_NEAR(h, box.size_m.z(), 1e-5);
        ++top_cells;
      } else if (ax > half_x + res || ay > half_y + res) {  // floor, or unknown in the box's shadow
        if (std::isfinite(h)) {
          EXPECT_NEAR(h, 0.0, 1e-5);
        }
      }
      if (std::isfinite(h)) {
        EXPECT_GE(h, 0.0f);
      }
    }
  }
  EXPECT_GE(top_cells, (58 - 2) * (18 - 2));  // ≈ (0.12 − 2 res)/res × (0.04 − 2 res)/res
  double lo = 0, hi = 0;
  ASSERT_TRUE(map.heightRange(lo, hi));
  EXPECT_NEAR(lo, 0.0, 1e-6);
  EXPECT_NEAR(hi, box.size_m.z(), 1e-5);
  expectCellMaxima(*cloud, map);
}

TEST(ProjectHeightMap, EachCellHoldsItsHighestPointOnTheBinAndAnObliqueAxis) {
  const auto cloud = renderNamed("bin", 4);
  expectCellMaxima(*cloud, gr::projectHeightMap(*cloud, nullptr, paramsAt(0.003)));
  gr::HeightMapParams tilted = paramsAt(0.0025);
  tilted.approach = Eigen::Vector3d(0.3, -0.2, 1.0);
  const auto map = gr::projectHeightMap(*cloud, nullptr, tilted);
  EXPECT_NEAR((map.frame.approach - tilted.approach.normalized()).norm(), 0.0, 1e-12);
  expectCellMaxima(*cloud, map);
  double lo = -1, hi = -1;
  ASSERT_TRUE(map.heightRange(lo, hi));
  EXPECT_GE(lo, 0.0);  // the lowest point may share its cell with a higher one
  EXPECT_GT(hi, 0.1);
}

TEST(ProjectHeightMap, UnorganizedCloudGivesTheSameMap) {
  const auto organized = renderNamed("bin", 2);
  Cloud shuffled;
  for (const auto& p : organized->points)
    if (finitePoint(p)) shuffled.push_back(p);
  std::mt19937 rng(9);
  std::shuffle(shuffled.points.begin(), shuffled.points.end(), rng);
  shuffled.width = static_cast<std::uint32_t>(shuffled.size());
  shuffled.height = 1;
  const auto params = paramsAt(0.002);
  expectSameMap(gr::projectHeightMap(*organized, nullptr, params),
                gr::projectHeightMap(shuffled, nullptr, params));
}

TEST(ProjectHeightMap, OtherPointTypesGiveTheSameMap) {
  const auto cloud = renderNamed("box");
  pcl::PointCloud<pcl::PointXYZRGB> rgb;
  pcl::PointCloud<pcl::PointXYZRGBA> rgba;
  pcl::PointCloud<pcl::PointNormal> normal;
  for (const auto& p : cloud->points) {
    pcl::PointXYZRGB a;
    a.x = p.x, a.y = p.y, a.z = p.z;
    rgb.push_back(a);
    pcl::PointXYZRGBA b;
    b.x = p.x, b.y = p.y, b.z = p.z;
    rgba.push_back(b);
    pcl::PointNormal c;
    c.x = p.x, c.y = p.y, c.z = p.z;
    normal.push_back(c);
  }
  const auto params = paramsAt(0.002);
  const auto ref = gr::projectHeightMap(*cloud, nullptr, params);
  expectSameMap(ref, gr::projectHeightMap(rgb, nullptr, params));
  expectSameMap(ref, gr::projectHeightMap(rgba, nullptr, params));
  expectSameMap(ref, gr::projectHeightMap(normal, nullptr, params));
  pcl::PointCloud<pcl::PointXYZI> intensity;  // not precompiled: from impl/*.hpp
  for (const auto& p : cloud->points) {
    pcl::PointXYZI d;
    d.x = p.x, d.y = p.y, d.z = p.z, d.intensity = 1.f;
    intensity.push_back(d);
  }
  expectSameMap(ref, gr::projectHeightMap(intensity, nullptr, params));
}

TEST(ProjectHeightMap, IndicesRestrictThePoints) {
  const auto cloud = renderNamed("bin", 3);
  pcl::Indices indices;
  Cloud subset;
  for (std::size_t i = 0; i < cloud->size(); ++i) {
    const auto& p = (*cloud)[i];
    if (finitePoint(p) && p.x < 0.05f && p.y > -0.1f) {
      indices.push_back(static_cast<pcl::index_t>(i));
      subset.push_back(p);
    }
  }
  ASSERT_GT(indices.size(), 1000u);
  const auto params = paramsAt(0.002);
  const auto restricted = gr::projectHeightMap(*cloud, &indices, params);
  expectSameMap(restricted, gr::projectHeightMap(subset, nullptr, params));
  EXPECT_LT(restricted.cols(), gr::projectHeightMap(*cloud, nullptr, params).cols());
  // Indices of NaN points are skipped, not used.
  Cloud holes = *cloud;
  pcl::Indices with_nan = indices;
  for (std::size_t i = 0; i < holes.size(); i += 97) {
    if (holes[i].x < 0.05f && holes[i].y > -0.1f) continue;  // keep the subset intact
    holes[i] = pcl::PointXYZ(kNaN, kNaN, kNaN);
    with_nan.push_back(static_cast<pcl::index_t>(i));
  }
  ASSERT_GT(with_nan.size(), indices.size() + 1000);
  expectSameMap(restricted, gr::projectHeightMap(holes, &with_nan, params));
}

TEST(ProjectHeightMap, OutOfRangeIndicesThrow) {
  const auto cloud = renderNamed("box");
  const auto params = paramsAt(0.002);
  for (const pcl::index_t bad :
       {static_cast<pcl::index_t>(-1), static_cast<pcl::index_t>(cloud->size())}) {
    pcl::Indices indices{0, 1, bad};
    try {
      gr::projectHeightMap(*cloud, &indices, params);
      FAIL() << "no exception for index " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::to_string(bad)), std::string::npos) << e.what();
    }
    EXPECT_THROW(gr::estimateSupportApproach(*cloud, &indices), std::invalid_argument);
  }
  pcl::Indices none;
  EXPECT_THROW(gr::projectHeightMap(*cloud, &none, params), std::invalid_argument);
}

TEST(ProjectHeightMap, RefusesHugeMapsBeforeAllocating) {
  const auto cloud = renderNamed("box");  // ≈ 0.43 × 0.32 m
  // 1 µm cells would be ~1.4e11 cells (> 500 GB): must throw at once, not allocate.
  try {
    gr::projectHeightMap(*cloud, nullptr, paramsAt(1e-6));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cells"), std::string::npos) << msg;
    EXPECT_NE(msg.find(" m x "), std::string::npos) << msg;
    // Names the library parameter (the CLI maps it to --resolution-mm).
    EXPECT_NE(msg.find("HeightMapParams::resolution_m"), std::string::npos) << msg;
    EXPECT_NE(msg.find("region of interest"), std::string::npos) << msg;
  }
  // The limit is exact: the cell count itself passes, one fewer refuses.
  auto params = paramsAt(0.002);
  const auto map = gr::projectHeightMap(*cloud, nullptr, params);
  params.max_cells = static_cast<std::size_t>(map.rows()) * static_cast<std::size_t>(map.cols());
  EXPECT_NO_THROW(gr::projectHeightMap(*cloud, nullptr, params));
  params.max_cells -= 1;
  EXPECT_THROW(gr::projectHeightMap(*cloud, nullptr, params), std::invalid_argument);
  // Two points 1e5 m apart (below the garbage limit) at 1 mm: refused too.
  Cloud far;
  far.push_back({0.f, 0.f, 1.f});
  far.push_back({1e5f, 1e5f, 1.f});
  EXPECT_THROW(gr::projectHeightMap(far, nullptr, paramsAt(0.001)), std::invalid_argument);
}

TEST(ProjectHeightMap, NonFiniteAndHugePointsAreIgnored) {
  const auto cloud = renderNamed("box");
  Cloud dirty = *cloud;  // organized, same size: replace some points
  const float inf = std::numeric_limits<float>::infinity();
  const pcl::PointXYZ bad[] = {{kNaN, 0.f, 0.8f}, {0.f, kNaN, 0.8f},  {0.f, 0.f, kNaN},
                               {inf, 0.f, 0.8f},  {0.f, -inf, 0.8f},  {0.f, 0.f, inf},
                               {2e6f, 0.f, 0.8f}, {0.f, -3e7f, 0.8f}, {0.f, 0.f, 1e9f}};
  Cloud reference = *cloud;
  for (std::size_t k = 0; k < std::size(bad); ++k) {
    const std::size_t i = 1000 + 7919 * k;
    dirty[i] = bad[k];
    reference[i] = {kNaN, kNaN, kNaN};
  }
  const auto params = paramsAt(0.002);
  expectSameMap(gr::projectHeightMap(reference, nullptr, params),
                gr::projectHeightMap(dirty, nullptr, params));
}

TEST(ProjectHeightMap, EmptyOrAllInvalidCloudsAndBadParamsThrow) {
  Cloud empty;
  EXPECT_THROW(gr::projectHeightMap(empty, nullptr, paramsAt(0.002)), std::invalid_argument);
  Cloud nan(40, 30, pcl::PointXYZ(kNaN, kNaN, kNaN));
  EXPECT_THROW(gr::projectHeightMap(nan, nullptr, paramsAt(0.002)), std::invalid_argument);
  Cloud huge(4, 1, pcl::PointXYZ(5e6f, 0.f, 1.f));
  EXPECT_THROW(gr::projectHeightMap(huge, nullptr, paramsAt(0.002)), std::invalid_argument);

  const auto cloud = renderNamed("box");
  for (const double res : {0.0, -0.001, std::nan(""), std::numeric_limits<double>::infinity()})
    EXPECT_THROW(gr::projectHeightMap(*cloud, nullptr, paramsAt(res)), std::invalid_argument);
  auto params = paramsAt(0.002);
  params.approach = Eigen::Vector3d::Zero();
  EXPECT_THROW(gr::projectHeightMap(*cloud, nullptr, params), std::invalid_argument);
  params.approach = {0, std::nan(""), 1};
  EXPECT_THROW(gr::projectHeightMap(*cloud, nullptr, params), std::invalid_argument);
}

TEST(ProjectHeightMap, FillHolesParameterIsApplied) {
  auto scene = gr::makeNamedScene("box", 0);
  scene.camera.dropout_fraction = 0.3;
  const auto cloud = gr::renderScene(scene, 8);
  auto params = paramsAt(0.002);
  const auto raw = gr::projectHeightMap(*cloud, nullptr, params);
  params.fill_holes_px = 2;
  const auto filled = gr::projectHeightMap(*cloud, nullptr, params);
  gr::HeightMap expected = raw;
  expected.height_m = raw.height_m.clone();
  gr::fillSmallHoles(expected, 2);
  expectSameMap(expected, filled);
  EXPECT_GT(filled.knownCells(), raw.knownCells());
}

TEST(ProjectIntoFrame, SameGeometryAndPointsOutsideAreDropped) {
  const auto cloud = renderNamed("bin", 1);
  const auto params = paramsAt(0.002);
  const auto map = gr::projectHeightMap(*cloud, nullptr, params);
  expectSameMap(map, gr::projectIntoFrame(*cloud, map));

  // A cloud shifted by 5 cm: same frame and size, heights relative to the same offset.
  Cloud shifted = *cloud;
  for (auto& p : shifted.points) p.x += 0.05f, p.z -= 0.01f;
  const auto moved = gr::projectIntoFrame(shifted, map);
  ASSERT_EQ(moved.rows(), map.rows());
  ASSERT_EQ(moved.cols(), map.cols());
  EXPECT_EQ(moved.frame.height_offset_m, map.frame.height_offset_m);
  for (int r = 0; r < map.rows(); ++r) {
    for (int c = 0; c < map.cols(); ++c) {
      const float h = moved.height_m.at<float>(r, c);
      if (c < 25) {
        EXPECT_TRUE(std::isnan(h));  // nothing is left of u_min + 0.05 m
      }
      if (std::isfinite(h)) {
        EXPECT_GE(h, 0.01f - 1e-5f);  // everything rose by 1 cm
      }
    }
  }
  gr::HeightMap empty;
  EXPECT_THROW(gr::projectIntoFrame(*cloud, empty), std::invalid_argument);
}

// ---------------------------------------------------------------------------
// Hole filling

namespace {
// One pass of the documented rule, written directly.
cv::Mat bruteFillPass(const cv::Mat& h) {
  cv::Mat out = h.clone();
  for (int r = 0; r < h.rows; ++r) {
    for (int c = 0; c < h.cols; ++c) {
      if (std::isfinite(h.at<float>(r, c))) continue;
      int known = 0;
      float best = -std::numeric_limits<float>::infinity();
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) {
          const int rr = r + dr, cc = c + dc;
          if ((dr == 0 && dc == 0) || rr < 0 || cc < 0 || rr >= h.rows || cc >= h.cols) continue;
          const float v = h.at<float>(rr, cc);
          if (std::isfinite(v)) ++known, best = std::max(best, v);
        }
      if (known >= 3) out.at<float>(r, c) = best;
    }
  }
  return out;
}
}  // namespace

TEST(FillSmallHoles, MatchesTheRuleOnRandomMaps) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> uni(0.f, 1.f);
  for (int trial = 0; trial < 5; ++trial) {
    gr::HeightMap map;
    map.height_m = cv::Mat(37, 41, CV_32F);
    for (int r = 0; r < 37; ++r)
      for (int c = 0; c < 41; ++c) map.height_m.at<float>(r, c) = uni(rng) < 0.6f ? kNaN : uni(rng);
    cv::Mat expected = map.height_m.clone();
    const int passes = 1 + trial % 3;
    for (int k = 0; k < passes; ++k) expected = bruteFillPass(expected);
    gr::fillSmallHoles(map, passes);
    for (int r = 0; r < 37; ++r)
      for (int c = 0; c < 41; ++c) {
        const float e = expected.at<float>(r, c), g = map.height_m.at<float>(r, c);
        if (std::isnan(e)) {
          ASSERT_TRUE(std::isnan(g)) << r << "," << c;
        } else {
          ASSERT_EQ(g, e) << r << "," << c;
        }
      }
  }
}

TEST(FillSmallHoles, ClosesASmallHoleButNotALargeRegion) {
  gr::HeightMap map;
  map.height_m = cv::Mat(30, 30, CV_32F);
  for (int r = 0; r < 30; ++r)
    for (int c = 0; c < 30; ++c) map.height_m.at<float>(r, c) = 0.001f * static_cast<float>(r + c);
  map.background = cv::Mat::zeros(30, 30, CV_8U);
  map.background.at<std::uint8_t>(5, 5) = 255;
  const cv::Mat background_before = map.background.clone();
  // A 3-cell hole and a 6 × 5 = 30-cell region.
  for (int c = 5; c < 8; ++c) map.height_m.at<float>(5, c) = kNaN;
  for (int r = 15; r < 20; ++r)
    for (int c = 15; c < 21; ++c) map.height_m.at<float>(r, c) = kNaN;

  gr::HeightMap untouched = map;
  untouched.height_m = map.height_m.clone();
  gr::fillSmallHoles(untouched, 0);
  EXPECT_EQ(untouched.knownCells(), 30 * 30 - 33);

  gr::fillSmallHoles(map, 1);
  for (int c = 5; c < 8; ++c) {
    ASSERT_TRUE(std::isfinite(map.height_m.at<float>(5, c)));
    // The highest of the known neighbours: row 6, column c + 1.
    EXPECT_FLOAT_EQ(map.height_m.at<float>(5, c), 0.001f * static_cast<float>(6 + c + 1));
  }
  int still_unknown = 0;
  for (int r = 15; r < 20; ++r)
    for (int c = 15; c < 21; ++c) still_unknown += std::isnan(map.height_m.at<float>(r, c));
  EXPECT_EQ(still_unknown, 4 * 3);  // one pass peels only the rim of the region
  EXPECT_EQ(cv::countNonZero(map.background != background_before), 0);
}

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
