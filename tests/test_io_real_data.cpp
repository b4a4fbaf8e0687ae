// Tests of io.h on the real sensor files of ../shared/data (skipped when
// absent): PCDs, depth images, intrinsics files and height-map images.

#include <graspability/io/io.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "support/io_files.h"

namespace fs = std::filesystem;
using graspability::Intrinsics;
using graspability::test::expectRuntimeError;
using graspability::test::finite;

namespace {

std::string dataFile(const std::string& relative) {
  return std::string(GRASPABILITY_DATA_DIR) + "/" + relative;
}

#define REQUIRE_DATA(path)                                                 \
  do {                                                                     \
    if (!fs::exists(path)) GTEST_SKIP() << "data file absent: " << (path); \
  } while (0)

double finiteFraction(const pcl::PointCloud<pcl::PointXYZ>& c) {
  std::size_t n = 0;
  for (const auto& p : c) n += finite(p) ? 1 : 0;
  return static_cast<double>(n) / static_cast<double>(c.size());
}

double nanFraction(const cv::Mat& m) {
  return 1.0 - static_cast<double>(cv::countNonZero(m == m)) / static_cast<double>(m.total());
}

void finiteRange(const cv::Mat& m, double& lo, double& hi) {
  lo = std::numeric_limits<double>::infinity();
  hi = -lo;
  for (int r = 0; r < m.rows; ++r) {
    for (int c = 0; c < m.cols; ++c) {
      const float v = m.at<float>(r, c);
      if (!std::isfinite(v)) continue;
      lo = std::min<double>(lo, v);
      hi = std::max<double>(hi, v);
    }
  }
}

}  // namespace

// ===========================================================================
// Real data

TEST(RealData, KinectPcdIsOrganized) {
  const std::string path = dataFile("pcl/frame_20121214T142255.814212.pcd");
  REQUIRE_DATA(path);
  const auto cloud = graspability::loadPcd(path);
  EXPECT_EQ(cloud->width, 640u);
  EXPECT_EQ(cloud->height, 480u);
  EXPECT_TRUE(cloud->isOrganized());
  EXPECT_NEAR(finiteFraction(*cloud), 0.884, 0.005);  // README: 88.4 % finite
  float lo = 1e9f, hi = -1e9f;
  for (const auto& p : *cloud) {
    if (!finite(p)) continue;
    lo = std::min(lo, p.z);
    hi = std::max(hi, p.z);
  }
  EXPECT_NEAR(lo, 0.671, 0.001);
  EXPECT_NEAR(hi, 1.713, 0.001);
}

TEST(RealData, StereoAndLabelledPcds) {
  struct Case {
    const char* file;
    double finite;
  };
  for (const Case& c :
       {Case{"pcl/table_scene_mug_stereo_textured.pcd", 0.681},
        Case{"pcl-data-mosd/learn20.pcd", 0.632}, Case{"pcl-data-mosd/test57.pcd", 0.558}}) {
    const std::string path = dataFile(c.file);
    REQUIRE_DATA(path);
    const auto cloud = graspability::loadPcd(path);
    EXPECT_EQ(cloud->width, 640u) << c.file;
    EXPECT_EQ(cloud->height, 480u) << c.file;
    EXPECT_NEAR(finiteFraction(*cloud), c.finite, 0.005) << c.file;
  }
}

TEST(RealData, TiffDepthEqualsPcdZAndBackProjects) {
  const std::string pcd = dataFile("pcl/frame_20121214T142255.814212.pcd");
  const std::string tiff = dataFile("pcl/frame_20121214T142255.814212_depth.tiff");
  REQUIRE_DATA(pcd);
  REQUIRE_DATA(tiff);
  const auto cloud = graspability::loadPcd(pcd);
  const cv::Mat depth = graspability::loadDepthImage(tiff);
  ASSERT_EQ(depth.type(), CV_32FC1);
  ASSERT_EQ(depth.cols, 640);
  ASSERT_EQ(depth.rows, 480);
  double max_diff = 0;
  int both = 0, mismatched_validity = 0;
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const pcl::PointXYZ& p = cloud->at(u, v);
      const float z = depth.at<float>(v, u);
      if (finite(p) != std::isfinite(z)) ++mismatched_validity;
      if (!finite(p) || !std::isfinite(z)) continue;
      ++both;
      max_diff = std::max(max_diff, std::abs(static_cast<double>(p.z) - z));
    }
  }
  EXPECT_GT(both, 250000);
  EXPECT_LT(max_diff, 1e-6);
  EXPECT_EQ(mismatched_validity, 0);  // README: the TIFF is 0 where the PCD has NaN

  // Back-projection with the exact intrinsics reproduces the PCD's x and y.
  const auto back =
      graspability::depthToCloud(depth, graspability::parseIntrinsics("525,525,320,240"));
  double max_xy = 0;
  for (std::size_t i = 0; i < cloud->size(); ++i) {
    if (!finite((*cloud)[i]) || !finite((*back)[i])) continue;
    max_xy = std::max<double>(max_xy, std::abs((*cloud)[i].x - (*back)[i].x));
    max_xy = std::max<double>(max_xy, std::abs((*cloud)[i].y - (*back)[i].y));
  }
  EXPECT_LT(max_xy, 1e-5);
}

TEST(RealData, NpyDepthShapesAndRanges) {
  struct Case {
    const char* file;
    int rows, cols;
    double zero, lo, hi;
  };
  for (const Case& c :
       {Case{"gqcnn/examples/clutter/phoxi/dex-net_4.0/depth_0.npy", 386, 516, 0.319, 0.48, 1.36},
        Case{"gqcnn/examples/clutter/phoxi/dex-net_4.0/depth_1.npy", 386, 516, 0.324, 0.31, 1.54},
        Case{"gqcnn/examples/clutter/phoxi/fcgqcnn/depth_0.npy", 386, 516, 0.316, 0.60, 1.40},
        Case{"gqcnn/examples/clutter/primesense/depth_0.npy", 480, 640, 0.0, 0.538, 0.817}}) {
    const std::string path = dataFile(c.file);
    REQUIRE_DATA(path);
    const cv::Mat depth = graspability::loadDepthImage(path);
    ASSERT_EQ(depth.rows, c.rows) << c.file;
    ASSERT_EQ(depth.cols, c.cols) << c.file;
    EXPECT_NEAR(nanFraction(depth), c.zero, 0.0051) << c.file;
    double lo, hi;
    finiteRange(depth, lo, hi);
    EXPECT_NEAR(lo, c.lo, 0.006) << c.file;
    EXPECT_NEAR(hi, c.hi, 0.006) << c.file;
  }
}

TEST(RealData, IntrinsicsFiles) {
  const std::string phoxi = dataFile("gqcnn/calib/phoxi.intr");
  const std::string prime = dataFile("gqcnn/calib/primesense.intr");
  const std::string arc =
      dataFile("arc-robot-vision/parallel-jaw-grasping/convnet/demo/camera-0.intrinsics.txt");
  REQUIRE_DATA(phoxi);
  REQUIRE_DATA(prime);
  REQUIRE_DATA(arc);
  const Intrinsics k = graspability::parseIntrinsics(phoxi);
  EXPECT_DOUBLE_EQ(k.fx, 552.5);
  EXPECT_DOUBLE_EQ(k.fy, 552.5);
  EXPECT_DOUBLE_EQ(k.cx, 255.5);
  EXPECT_DOUBLE_EQ(k.cy, 191.75);
  EXPECT_EQ(k.width, 516);
  EXPECT_EQ(k.height, 386);
  const Intrinsics p = graspability::parseIntrinsics(prime);
  EXPECT_DOUBLE_EQ(p.fx, 525.0);
  EXPECT_DOUBLE_EQ(p.cx, 319.5);
  EXPECT_EQ(p.width, 640);
  EXPECT_EQ(p.height, 480);
  const Intrinsics a = graspability::parseIntrinsics(arc);
  EXPECT_NEAR(a.fx, 619.871277, 1e-6);
  EXPECT_NEAR(a.fy, 619.871338, 1e-6);
  EXPECT_NEAR(a.cx, 314.241211, 1e-6);
  EXPECT_NEAR(a.cy, 238.906021, 1e-6);
  EXPECT_EQ(a.width, 0);  // unknown
}

TEST(RealData, NpyWithIntrinsicsFileThroughLoadCloud) {
  const std::string npy = dataFile("gqcnn/examples/clutter/phoxi/dex-net_4.0/depth_0.npy");
  const std::string phoxi = dataFile("gqcnn/calib/phoxi.intr");
  const std::string prime = dataFile("gqcnn/calib/primesense.intr");
  REQUIRE_DATA(npy);
  REQUIRE_DATA(phoxi);
  graspability::InputOptions opts;
  opts.intrinsics = graspability::parseIntrinsics(phoxi);
  const auto cloud = graspability::loadCloud(npy, opts);
  EXPECT_EQ(cloud->width, 516u);
  EXPECT_EQ(cloud->height, 386u);
  EXPECT_NEAR(finiteFraction(*cloud), 1.0 - 0.319, 0.006);
  // Every finite point projects back onto its own pixel.
  for (std::uint32_t v = 0; v < cloud->height; v += 17) {
    for (std::uint32_t u = 0; u < cloud->width; u += 13) {
      const pcl::PointXYZ& p = cloud->at(u, v);
      if (!finite(p)) continue;
      EXPECT_NEAR(552.5 * p.x / p.z + 255.5, u, 1e-3);
      EXPECT_NEAR(552.5 * p.y / p.z + 191.75, v, 1e-3);
    }
  }
  // Intrinsics of another camera: the size check names the file.
  REQUIRE_DATA(prime);
  opts.intrinsics = graspability::parseIntrinsics(prime);
  expectRuntimeError([&] { graspability::loadCloud(npy, opts); }, npy, "640x480");
}

TEST(RealData, SixteenBitDepthPngWithScale) {
  const std::string png =
      dataFile("arc-robot-vision/parallel-jaw-grasping/convnet/demo/input-0.depth.png");
  const std::string intr =
      dataFile("arc-robot-vision/parallel-jaw-grasping/convnet/demo/camera-0.intrinsics.txt");
  REQUIRE_DATA(png);
  REQUIRE_DATA(intr);
  const cv::Mat raw = cv::imread(png, cv::IMREAD_ANYDEPTH);
  ASSERT_EQ(raw.type(), CV_16UC1);
  const cv::Mat depth = graspability::loadDepthImage(png, 1e-4);  // deci-millimetres
  EXPECT_NEAR(nanFraction(depth), 0.375, 0.005);
  for (int v = 0; v < raw.rows; v += 11) {
    for (int u = 0; u < raw.cols; u += 7) {
      const std::uint16_t r = raw.at<std::uint16_t>(v, u);
      if (r == 0) {
        EXPECT_TRUE(std::isnan(depth.at<float>(v, u)));
      } else {
        EXPECT_NEAR(depth.at<float>(v, u), r * 1e-4, 1e-7);
      }
    }
  }
  graspability::InputOptions opts;
  opts.intrinsics = graspability::parseIntrinsics(intr);
  opts.depth_scale_m_per_unit = 1e-4;
  const auto cloud = graspability::loadCloud(png, opts);
  EXPECT_EQ(cloud->width, 640u);
  EXPECT_EQ(cloud->height, 480u);
  // Default scale is mm: ten times the depth.
  const cv::Mat mm = graspability::loadDepthImage(png);
  const cv::Point probe(320, 240);
  if (std::isfinite(depth.at<float>(probe))) {
    EXPECT_NEAR(mm.at<float>(probe), 10 * depth.at<float>(probe), 1e-5);
  }
}

TEST(RealData, CornellFloatTiffIsMetres) {
  const std::string tiff = dataFile("cornell/pcd0100d.tiff");
  REQUIRE_DATA(tiff);
  const cv::Mat raw = cv::imread(tiff, cv::IMREAD_ANYDEPTH);
  ASSERT_EQ(raw.type(), CV_32FC1);
  const cv::Mat depth = graspability::loadDepthImage(tiff);
  ASSERT_EQ(depth.cols, 640);
  ASSERT_EQ(depth.rows, 480);
  EXPECT_EQ(nanFraction(depth), 0.0);  // inpainted upstream: no holes
  // Float TIFFs are metres: values pass through unscaled.
  EXPECT_EQ(cv::norm(depth, raw, cv::NORM_INF), 0.0);
  std::vector<float> values(depth.begin<float>(), depth.end<float>());
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  const float median = values[values.size() / 2];
  EXPECT_GT(median, 0.3f);  // a table about a metre away, not millimetres
  EXPECT_LT(median, 2.0f);
}

TEST(RealData, HeightMapImages) {
  const std::string rgb = dataFile("fast-graspability-baseline/depth.png");
  const std::string grey = dataFile("bin-picking-robot/depth6.png");
  REQUIRE_DATA(rgb);
  REQUIRE_DATA(grey);
  struct Case {
    std::string path;
    std::uint32_t w, h;
  };
  for (const Case& c : {Case{rgb, 534, 582}, Case{grey, 581, 605}}) {
    const double P = 0.5, H = 0.2;
    const auto cloud = graspability::loadHeightMapImage(c.path, P, H, true);
    ASSERT_EQ(cloud->width, c.w) << c.path;
    ASSERT_EQ(cloud->height, c.h) << c.path;
    const cv::Mat image = cv::imread(c.path, cv::IMREAD_GRAYSCALE);
    std::size_t zeros = 0;
    for (std::uint32_t r = 0; r < c.h; ++r) {
      for (std::uint32_t col = 0; col < c.w; ++col) {
        const int value = image.at<unsigned char>(static_cast<int>(r), static_cast<int>(col));
        const pcl::PointXYZ& p = cloud->at(col, r);
        if (value == 0) {
          ++zeros;
          EXPECT_FALSE(finite(p));
          continue;
        }
        ASSERT_TRUE(finite(p));
        EXPECT_NEAR(p.x, col * P / 1000, 1e-6);
        EXPECT_NEAR(p.y, r * P / 1000, 1e-6);
        EXPECT_NEAR(p.z, (255 * H - value * H) / 1000 + graspability::kHeightMapStandoff_m, 1e-6);
      }
    }
    EXPECT_GT(zeros, 0u) << "README: these images have dropouts";
    // Without zero_is_unknown every pixel is a point.
    EXPECT_EQ(finiteFraction(*graspability::loadHeightMapImage(c.path, P, H)), 1.0);
  }
}

TEST(RealData, EightBitAndColourImagesAreNotDepth) {
  const std::string mask = dataFile("gqcnn/examples/clutter/phoxi/dex-net_4.0/segmask_0.png");
  const std::string colour = dataFile("gqcnn/examples/clutter/phoxi/dex-net_4.0/color_0.png");
  REQUIRE_DATA(mask);
  REQUIRE_DATA(colour);
  expectRuntimeError([&] { graspability::loadDepthImage(mask); }, mask, "--heightmap");
  expectRuntimeError([&] { graspability::loadDepthImage(colour); }, colour, "colour");
  // A colour photo is no height map either (its channels differ).
  expectRuntimeError([&] { graspability::loadHeightMapImage(colour, 1, 1); }, colour, "colour");
}
