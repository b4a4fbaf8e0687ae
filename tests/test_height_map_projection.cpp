// Tests of the height map and its projection from PCL clouds: geometry of the
// frame, per-cell maxima against brute force on synthetic scenes of known
// shape, the size guard, bad points and hole filling.
#include <graspability/scene/height_map.h>
#include <graspability/scene/height_map_projection.h>
// The template definitions, for a point type the library does not precompile
// (PointXYZI); the precompiled types still link to the library (extern template).
#include <graspability/scene/impl/height_map_projection.hpp>
#include <graspability/synthetic/synthetic.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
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
