// Tests of io.h: real sensor files of ../shared/data (skipped when absent),
// round trips through files written here, hostile files, JSON and overlay.

#include <graspability/hand/hand_model.h>
#include <graspability/io/io.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using graspability::Intrinsics;

namespace {

constexpr double kPi = 3.14159265358979323846;
const float kNaN = std::numeric_limits<float>::quiet_NaN();

std::string dataFile(const std::string& relative) {
  return std::string(GRASPABILITY_DATA_DIR) + "/" + relative;
}

#define REQUIRE_DATA(path)                                                 \
  do {                                                                     \
    if (!fs::exists(path)) GTEST_SKIP() << "data file absent: " << (path); \
  } while (0)

bool finite(const pcl::PointXYZ& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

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

/// A fresh temporary folder per test.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            (std::string("graspability_test_io_") + info->test_suite_name() + "_" + info->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// Expects `fn` to throw std::runtime_error whose message names `path` and
/// contains `needle` (if not empty).
void expectRuntimeError(const std::function<void()>& fn, const std::string& path,
                        const std::string& needle = "") {
  try {
    fn();
    ADD_FAILURE() << "no exception for " << path;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << "message does not name the file: " << what;
    if (!needle.empty()) {
      EXPECT_NE(what.find(needle), std::string::npos)
          << "message lacks '" << needle << "': " << what;
    }
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type for " << path << ": " << e.what();
  }
}

/// A small organized cloud with a NaN pattern, fixed seed.
pcl::PointCloud<pcl::PointXYZ> smallCloud(int w, int h) {
  pcl::PointCloud<pcl::PointXYZ> c(static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h));
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (i % 7 == 3) {
      c[i].x = c[i].y = c[i].z = kNaN;
    } else {
      c[i].x = u(rng);
      c[i].y = u(rng);
      c[i].z = 1.f + u(rng);
    }
  }
  c.is_dense = false;
  return c;
}

void expectSameCloud(const pcl::PointCloud<pcl::PointXYZ>& a,
                     const pcl::PointCloud<pcl::PointXYZ>& b, float tol) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(finite(a[i]), finite(b[i])) << "point " << i;
    if (!finite(a[i])) continue;
    EXPECT_NEAR(a[i].x, b[i].x, tol);
    EXPECT_NEAR(a[i].y, b[i].y, tol);
    EXPECT_NEAR(a[i].z, b[i].z, tol);
  }
}

std::string pcdHeader(const std::string& fields_lines, std::uint64_t width, std::uint64_t height,
                      std::uint64_t points, const std::string& data) {
  return "# .PCD v0.7\nVERSION 0.7\n" + fields_lines + "WIDTH " + std::to_string(width) +
         "\nHEIGHT " + std::to_string(height) + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
         std::to_string(points) + "\nDATA " + data + "\n";
}
const char* const kXyzFields = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";

/// A .npy file: version 1 or 2 preamble, the given dict, padded to 64 bytes.
std::string npyBytes(const std::string& dict, const std::string& data, int major = 1) {
  std::string header = dict;
  const std::size_t preamble = major == 1 ? 10 : 12;
  while ((preamble + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string out = "\x93NUMPY";
  out += static_cast<char>(major);
  out += '\0';
  const std::uint32_t len = static_cast<std::uint32_t>(header.size());
  out += static_cast<char>(len & 0xff);
  out += static_cast<char>((len >> 8) & 0xff);
  if (major != 1) {
    out += static_cast<char>((len >> 16) & 0xff);
    out += static_cast<char>((len >> 24) & 0xff);
  }
  return out + header + data;
}

template <typename T>
std::string rawBytes(const std::vector<T>& values) {
  std::string s(values.size() * sizeof(T), '\0');
  std::memcpy(s.data(), values.data(), s.size());
  return s;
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

// ===========================================================================
// PCD round trips and hostile PCDs

TEST(Pcd, RoundTripAllEncodings) {
  TempDir dir;
  const auto cloud = smallCloud(9, 5);
  const std::string a = dir.file("a.pcd"), b = dir.file("b.pcd"), c = dir.file("c.pcd");
  ASSERT_EQ(pcl::io::savePCDFileASCII(a, cloud), 0);
  ASSERT_EQ(pcl::io::savePCDFileBinary(b, cloud), 0);
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(c, cloud), 0);
  expectSameCloud(*graspability::loadPcd(a), cloud, 1e-5f);
  expectSameCloud(*graspability::loadPcd(b), cloud, 0.f);
  expectSameCloud(*graspability::loadPcd(c), cloud, 0.f);
  EXPECT_FALSE(graspability::loadPcd(b)->is_dense);
}

// savePcd(): binary_compressed through PCL's writer, read back point for
// point with the viewpoint; a write that cannot happen names the file and
// leaves the target as it was.
TEST(Pcd, SavePcdRoundTripAndFailure) {
  TempDir dir;
  auto cloud = smallCloud(9, 5);
  cloud.sensor_origin_ = Eigen::Vector4f(0.1f, -0.2f, 0.3f, 0.0f);
  cloud.sensor_orientation_ = Eigen::Quaternionf(Eigen::AngleAxisf(0.5f, Eigen::Vector3f(0, 0, 1)));
  const std::string path = dir.file("saved.pcd");
  graspability::savePcd(path, cloud);
  const auto back = graspability::loadPcd(path);
  expectSameCloud(*back, cloud, 0.f);
  EXPECT_FALSE(back->is_dense);
  EXPECT_TRUE(back->sensor_origin_.head<3>().isApprox(cloud.sensor_origin_.head<3>(), 1e-6f));
  EXPECT_TRUE(back->sensor_orientation_.isApprox(cloud.sensor_orientation_, 1e-6f));
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("DATA binary_compressed"), std::string::npos);

  const std::string missing_folder = dir.file("no/such/folder/x.pcd");
  try {
    graspability::savePcd(missing_folder, cloud);
    ADD_FAILURE() << "savePcd into a missing folder did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing_folder), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(missing_folder));
}

TEST(Pcd, DoubleCoordinatesAndExtraFields) {
  TempDir dir;
  const std::string path = dir.file("double.pcd");
  const std::string fields = "FIELDS intensity x y z\nSIZE 2 8 8 8\nTYPE U F F F\nCOUNT 1 1 1 1\n";
  std::string body;
  for (int i = 0; i < 6; ++i) {
    const std::uint16_t intensity = static_cast<std::uint16_t>(i);
    const double xyz[3] = {0.5 * i, -0.25 * i, 1.0 + i};
    body.append(reinterpret_cast<const char*>(&intensity), 2);
    body.append(reinterpret_cast<const char*>(xyz), sizeof(xyz));
  }
  writeBytes(path, pcdHeader(fields, 3, 2, 6, "binary") + body);
  const auto cloud = graspability::loadPcd(path);
  ASSERT_EQ(cloud->width, 3u);
  ASSERT_EQ(cloud->height, 2u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_FLOAT_EQ((*cloud)[i].x, 0.5f * i);
    EXPECT_FLOAT_EQ((*cloud)[i].y, -0.25f * i);
    EXPECT_FLOAT_EQ((*cloud)[i].z, 1.0f + i);
  }
}

TEST(Pcd, MissingEmptyAndDirectory) {
  TempDir dir;
  const std::string missing = dir.file("missing.pcd");
  expectRuntimeError([&] { graspability::loadPcd(missing); }, missing, "does not exist");
  const std::string empty = dir.file("empty.pcd");
  writeBytes(empty, "");
  expectRuntimeError([&] { graspability::loadPcd(empty); }, empty, "empty");
  const std::string folder = dir.file("folder.pcd");
  fs::create_directories(folder);
  expectRuntimeError([&] { graspability::loadPcd(folder); }, folder, "directory");
}

TEST(Pcd, HeaderOnlyAndTruncatedBodies) {
  TempDir dir;
  const auto cloud = smallCloud(16, 12);
  for (const std::string kind : {"binary", "binary_compressed", "ascii"}) {
    const std::string full = dir.file("full_" + kind + ".pcd");
    int rc = -1;
    if (kind == "binary") rc = pcl::io::savePCDFileBinary(full, cloud);
    if (kind == "binary_compressed") rc = pcl::io::savePCDFileBinaryCompressed(full, cloud);
    if (kind == "ascii") rc = pcl::io::savePCDFileASCII(full, cloud);
    ASSERT_EQ(rc, 0);
    const std::string bytes = readBytes(full);
    const std::size_t body = bytes.find("DATA " + kind + "\n") + 6 + kind.size();
    ASSERT_LT(body, bytes.size());

    const std::string header_only = dir.file("header_only_" + kind + ".pcd");
    writeBytes(header_only, bytes.substr(0, body));
    expectRuntimeError([&] { graspability::loadPcd(header_only); }, header_only, "truncated");

    const std::string half = dir.file("half_" + kind + ".pcd");
    writeBytes(half, bytes.substr(0, body + (bytes.size() - body) / 2));
    expectRuntimeError([&] { graspability::loadPcd(half); }, half);
  }
}

TEST(Pcd, InconsistentHeaders) {
  TempDir dir;
  const std::string body(6 * 12, '\0');
  struct Case {
    std::string name, content, needle;
  };
  const std::vector<Case> cases = {
      {"points_mismatch.pcd", pcdHeader(kXyzFields, 3, 2, 5, "binary") + body,
       "differs from POINTS"},
      {"no_z.pcd",
       pcdHeader("FIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\n", 3, 2, 6, "binary") + body,
       "no 'z' field"},
      {"int_x.pcd",
       pcdHeader("FIELDS x y z\nSIZE 4 4 4\nTYPE I F F\nCOUNT 1 1 1\n", 3, 2, 6, "binary") + body,
       "float32 or float64"},
      {"size_count.pcd",
       pcdHeader("FIELDS x y z\nSIZE 4 4\nTYPE F F F\nCOUNT 1 1 1\n", 3, 2, 6, "binary") + body,
       "SIZE has 2 entries"},
      {"bad_width.pcd", pcdHeader(kXyzFields, 0, 2, 6, "binary") + body, "differs from POINTS"},
      {"zero_points.pcd", pcdHeader(kXyzFields, 0, 0, 0, "binary"), "no points"},
      {"bad_data.pcd", pcdHeader(kXyzFields, 3, 2, 6, "lzma") + body, "DATA 'lzma'"},
      {"no_data.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 3\n", "no DATA"},
      {"garbage.pcd", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16), "not a PCD file"},
  };
  for (const Case& c : cases) {
    const std::string path = dir.file(c.name);
    writeBytes(path, c.content);
    expectRuntimeError([&] { graspability::loadPcd(path); }, path, c.needle);
  }
  // WIDTH written as a negative number.
  const std::string negative = dir.file("negative_width.pcd");
  std::string text = pcdHeader(kXyzFields, 3, 2, 6, "binary") + body;
  text.replace(text.find("WIDTH 3"), 7, "WIDTH -3");
  writeBytes(negative, text);
  expectRuntimeError([&] { graspability::loadPcd(negative); }, negative, "WIDTH");
}

TEST(Pcd, ForgedHugePointCountDoesNotAllocate) {
  // PCL's readHeader resizes its buffer to POINTS × point_step before looking
  // at the file size; loadPcd must refuse first (4e9 points = 48 GB).
  TempDir dir;
  for (const std::string kind : {"binary", "binary_compressed", "ascii"}) {
    const std::string path = dir.file("huge_" + kind + ".pcd");
    std::string body(64, '\0');
    if (kind == "binary_compressed") {
      const std::uint32_t sizes[2] = {40, 0xC0000000u};
      std::memcpy(body.data(), sizes, 8);
    }
    writeBytes(path, pcdHeader(kXyzFields, 2000000000, 2, 4000000000ull, kind) + body);
    expectRuntimeError([&] { graspability::loadPcd(path); }, path);
  }
}

TEST(Pcd, CorruptedCompressedSizes) {
  TempDir dir;
  const auto cloud = smallCloud(8, 4);
  const std::string full = dir.file("c.pcd");
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(full, cloud), 0);
  std::string bytes = readBytes(full);
  const std::size_t body = bytes.find("DATA binary_compressed\n") + 23;
  // Uncompressed size that disagrees with the header.
  std::string wrong = bytes;
  const std::uint32_t bogus = 12345;
  std::memcpy(&wrong[body + 4], &bogus, 4);
  const std::string a = dir.file("wrong_uncompressed.pcd");
  writeBytes(a, wrong);
  expectRuntimeError([&] { graspability::loadPcd(a); }, a, "corrupted");
  // Compressed size past the end of the file.
  std::string past = bytes;
  const std::uint32_t big = 1u << 30;
  std::memcpy(&past[body], &big, 4);
  const std::string b = dir.file("past_end.pcd");
  writeBytes(b, past);
  expectRuntimeError([&] { graspability::loadPcd(b); }, b, "truncated");
  // Garbage in the compressed stream itself: PCL's LZF decoder refuses it.
  std::string noise = bytes;
  for (std::size_t i = body + 8; i < noise.size(); ++i)
    noise[i] = static_cast<char>(0xE0 | (i & 7));
  const std::string c = dir.file("noise.pcd");
  writeBytes(c, noise);
  expectRuntimeError([&] { graspability::loadPcd(c); }, c);
}

TEST(Pcd, EveryTruncationOfABinaryFileThrows) {
  TempDir dir;
  const auto cloud = smallCloud(10, 6);
  for (const std::string kind : {"binary", "binary_compressed", "ascii"}) {
    const std::string full = dir.file("full.pcd");
    int rc = -1;
    if (kind == "binary") rc = pcl::io::savePCDFileBinary(full, cloud);
    if (kind == "binary_compressed") rc = pcl::io::savePCDFileBinaryCompressed(full, cloud);
    if (kind == "ascii") rc = pcl::io::savePCDFileASCII(full, cloud);
    ASSERT_EQ(rc, 0);
    const std::string bytes = readBytes(full);
    const std::string cut = dir.file("cut.pcd");
    for (std::size_t len = 1; len < bytes.size(); len += 13) {
      writeBytes(cut, bytes.substr(0, len));
      if (kind == "ascii") {
        // Cutting inside the last number still leaves a well-formed file; the
        // loader must either refuse or return the declared size, never crash.
        try {
          EXPECT_EQ(graspability::loadPcd(cut)->size(), cloud.size());
        } catch (const std::runtime_error&) {
        }
      } else {
        EXPECT_THROW(graspability::loadPcd(cut), std::runtime_error) << kind << " cut at " << len;
      }
    }
  }
}

TEST(Pcd, CorruptedCompressedBytesNeverCrash) {
  TempDir dir;
  const auto cloud = smallCloud(12, 8);
  const std::string full = dir.file("full.pcd");
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(full, cloud), 0);
  const std::string bytes = readBytes(full);
  const std::size_t body = bytes.find("DATA binary_compressed\n") + 23 + 8;
  std::mt19937 rng(11);
  const std::string path = dir.file("flipped.pcd");
  int refused = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::string b = bytes;
    std::uniform_int_distribution<std::size_t> pos(body, b.size() - 1);
    for (int k = 0; k < 3; ++k) b[pos(rng)] = static_cast<char>(rng() & 0xff);
    writeBytes(path, b);
    try {
      EXPECT_EQ(graspability::loadPcd(path)->size(), cloud.size());  // values may differ
    } catch (const std::runtime_error& e) {
      ++refused;
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
    }
  }
  EXPECT_GT(refused, 0);  // LZF notices most corruptions
}

// ===========================================================================
// NumPy

TEST(Npy, ReadsFloatDoubleAndUint16) {
  TempDir dir;
  const std::vector<float> f = {1.0f, 0.0f, 2.5f, -1.0f, std::nanf(""), 0.75f};
  const std::string pf = dir.file("f.npy");
  writeBytes(pf,
             npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", rawBytes(f)));
  const cv::Mat mf = graspability::loadDepthImage(pf);
  ASSERT_EQ(mf.rows, 2);
  ASSERT_EQ(mf.cols, 3);
  EXPECT_FLOAT_EQ(mf.at<float>(0, 0), 1.0f);
  EXPECT_TRUE(std::isnan(mf.at<float>(0, 1)));  // 0 = no data
  EXPECT_FLOAT_EQ(mf.at<float>(0, 2), 2.5f);
  EXPECT_TRUE(std::isnan(mf.at<float>(1, 0)));  // negative = no data
  EXPECT_TRUE(std::isnan(mf.at<float>(1, 1)));
  EXPECT_FLOAT_EQ(mf.at<float>(1, 2), 0.75f);

  const std::vector<double> d = {0.5, 1.5, 2.5, 3.5};
  const std::string pd = dir.file("d.npy");
  writeBytes(pd, npyBytes("{\"descr\": \"<f8\", \"fortran_order\": False, \"shape\": (2, 2, 1)}",
                          rawBytes(d), 2));
  const cv::Mat md = graspability::loadDepthImage(pd);
  ASSERT_EQ(md.rows, 2);
  ASSERT_EQ(md.cols, 2);
  EXPECT_FLOAT_EQ(md.at<float>(1, 1), 3.5f);
  // An explicit scale applies to float arrays too.
  EXPECT_FLOAT_EQ(graspability::loadDepthImage(pd, 0.5).at<float>(1, 1), 1.75f);

  const std::vector<std::uint16_t> u = {1000, 0, 65535, 2};
  const std::string pu = dir.file("u.npy");
  writeBytes(pu, npyBytes("{'descr': '<u2', 'fortran_order': False, 'shape': (1L, 4L), }",
                          rawBytes(u), 3));
  const cv::Mat mu = graspability::loadDepthImage(pu);
  EXPECT_FLOAT_EQ(mu.at<float>(0, 0), 1.0f);  // mm by default
  EXPECT_TRUE(std::isnan(mu.at<float>(0, 1)));
  EXPECT_FLOAT_EQ(mu.at<float>(0, 2), 65.535f);
  EXPECT_FLOAT_EQ(graspability::loadDepthImage(pu, 1e-4).at<float>(0, 0), 0.1f);

  // Big-endian data is byte-swapped.
  std::vector<float> be = {2.0f, 4.0f};
  std::string raw = rawBytes(be);
  for (std::size_t i = 0; i < raw.size(); i += 4)
    std::reverse(raw.begin() + i, raw.begin() + i + 4);
  const std::string pb = dir.file("be.npy");
  writeBytes(pb, npyBytes("{'descr': '>f4', 'fortran_order': False, 'shape': (1, 2), }", raw));
  EXPECT_FLOAT_EQ(graspability::loadDepthImage(pb).at<float>(0, 1), 4.0f);
}

TEST(Npy, HostileFiles) {
  TempDir dir;
  const std::string data6 = rawBytes(std::vector<float>(6, 1.0f));
  struct Case {
    std::string name, bytes, needle;
  };
  std::string huge_len =
      npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", data6);
  huge_len[8] = '\xff';
  huge_len[9] = '\xff';  // 65535-byte header in a small file
  std::string v2_huge =
      npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", data6, 2);
  v2_huge[11] = '\x7f';  // header length ~2 GB
  const std::vector<Case> cases = {
      {"magic.npy", "NOTNUMPY" + data6, "magic"},
      {"version.npy",
       [&] {
         auto s = npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", data6);
         s[6] = 9;
         return s;
       }(),
       "version 9"},
      {"header_len.npy", huge_len, "truncated"},
      {"v2_header_len.npy", v2_huge, "header length"},
      {"huge_shape.npy",
       npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (100000, 100000), }", data6),
       "65536"},
      {"big_shape.npy",
       npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (60000, 60000), }", data6),
       "truncated"},
      {"overflow_shape.npy",
       npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (99999999999999999999999, 1), }",
                data6),
       "large"},
      {"bad_descr.npy",
       npyBytes("{'descr': '<i8', 'fortran_order': False, 'shape': (2, 3), }", data6),
       "dtype '<i8'"},
      {"struct_descr.npy",
       npyBytes("{'descr': [('a', '<f4')], 'fortran_order': False, 'shape': (2, 3), }", data6),
       "structured"},
      {"fortran.npy", npyBytes("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }", data6),
       "Fortran"},
      {"shape3.npy",
       npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (1, 2, 3), }", data6),
       "(1, 2, 3)"},
      {"shape1.npy", npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (6,), }", data6),
       "(6)"},
      {"truncated.npy",
       npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", data6.substr(0, 10)),
       "truncated"},
      {"extra.npy",
       npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", data6 + "xx"),
       "after the array"},
      {"no_shape.npy", npyBytes("{'descr': '<f4', 'fortran_order': False, }", data6), "lacks"},
      {"unknown_key.npy",
       npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), 'x': 1}", data6),
       "unknown header key"},
      {"not_dict.npy", npyBytes("['descr', '<f4']", data6), "expected '{'"},
      {"unterminated.npy", npyBytes("{'descr: <f4, fortran_order: False, shape: (2, 3)}", data6),
       "unterminated"},
      {"short.npy", std::string("\x93NUMPY\x01", 7), "magic"},
      {"zero_dim.npy", npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (0, 3), }", ""),
       "outside"},
  };
  for (const Case& c : cases) {
    const std::string path = dir.file(c.name);
    writeBytes(path, c.bytes);
    expectRuntimeError([&] { graspability::loadDepthImage(path); }, path, c.needle);
  }
  // All pixels without data.
  const std::string zeros = dir.file("zeros.npy");
  writeBytes(zeros, npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }",
                             rawBytes(std::vector<float>(6, 0.0f))));
  expectRuntimeError([&] { graspability::loadDepthImage(zeros); }, zeros, "no valid depth");
}

// ===========================================================================
// Images

TEST(DepthImage, SixteenBitPngFloatTiffAndHostileImages) {
  TempDir dir;
  cv::Mat u16(3, 4, CV_16UC1);
  for (int i = 0; i < 12; ++i)
    u16.at<std::uint16_t>(i / 4, i % 4) = static_cast<std::uint16_t>(i * 100);
  const std::string png = dir.file("d16.png");
  ASSERT_TRUE(cv::imwrite(png, u16));
  const cv::Mat d = graspability::loadDepthImage(png);
  EXPECT_TRUE(std::isnan(d.at<float>(0, 0)));
  EXPECT_FLOAT_EQ(d.at<float>(2, 3), 1.1f);

  cv::Mat f32(2, 2, CV_32FC1);
  f32.at<float>(0, 0) = 0.5f;
  f32.at<float>(0, 1) = std::numeric_limits<float>::infinity();
  f32.at<float>(1, 0) = 0.0f;
  f32.at<float>(1, 1) = 1.25f;
  const std::string tif = dir.file("f.tiff");
  ASSERT_TRUE(cv::imwrite(tif, f32));
  const cv::Mat t = graspability::loadDepthImage(tif);
  EXPECT_FLOAT_EQ(t.at<float>(0, 0), 0.5f);
  EXPECT_TRUE(std::isnan(t.at<float>(0, 1)));
  EXPECT_TRUE(std::isnan(t.at<float>(1, 0)));
  EXPECT_FLOAT_EQ(t.at<float>(1, 1), 1.25f);

  const std::string u8 = dir.file("u8.png");
  ASSERT_TRUE(cv::imwrite(u8, cv::Mat(4, 4, CV_8UC1, cv::Scalar(9))));
  expectRuntimeError([&] { graspability::loadDepthImage(u8); }, u8, "8-bit");
  const std::string rgb16 = dir.file("rgb16.png");
  ASSERT_TRUE(cv::imwrite(rgb16, cv::Mat(4, 4, CV_16UC3, cv::Scalar(1, 2, 3))));
  expectRuntimeError([&] { graspability::loadDepthImage(rgb16); }, rgb16, "colour");

  const std::string garbage = dir.file("garbage.png");
  writeBytes(garbage, "this is not an image at all");
  expectRuntimeError([&] { graspability::loadDepthImage(garbage); }, garbage, "decode");
  const std::string cut = dir.file("cut.png");
  cv::Mat big(200, 300, CV_16UC1);
  cv::randu(big, 1, 60000);
  ASSERT_TRUE(cv::imwrite(cut, big));
  const std::string bytes = readBytes(cut);
  writeBytes(cut, bytes.substr(0, bytes.size() / 2));
  expectRuntimeError([&] { graspability::loadDepthImage(cut); }, cut, "decode");
  const std::string empty = dir.file("empty.png");
  writeBytes(empty, "");
  expectRuntimeError([&] { graspability::loadDepthImage(empty); }, empty, "empty");
  const std::string missing = dir.file("missing.tiff");
  expectRuntimeError([&] { graspability::loadDepthImage(missing); }, missing, "does not exist");
}

TEST(HeightMapImage, SixteenBitFormulaAndErrors) {
  TempDir dir;
  cv::Mat img(3, 5, CV_16UC1);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 5; ++c)
      img.at<std::uint16_t>(r, c) = static_cast<std::uint16_t>(r * 1000 + c * 7);
  }
  const std::string path = dir.file("h16.png");
  ASSERT_TRUE(cv::imwrite(path, img));
  const double P = 2.0, H = 0.01;
  const auto cloud = graspability::loadHeightMapImage(path, P, H, true);
  ASSERT_EQ(cloud->width, 5u);
  ASSERT_EQ(cloud->height, 3u);
  EXPECT_FALSE(finite(cloud->at(0, 0)));  // value 0, zero_is_unknown
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 5; ++c) {
      if (r == 0 && c == 0) continue;
      const pcl::PointXYZ& p = cloud->at(static_cast<unsigned>(c), static_cast<unsigned>(r));
      const double value = img.at<std::uint16_t>(r, c);
      EXPECT_NEAR(p.x, c * 0.002, 1e-7);
      EXPECT_NEAR(p.y, r * 0.002, 1e-7);
      EXPECT_NEAR(p.z, (65535 * H - value * H) / 1000 + graspability::kHeightMapStandoff_m, 1e-6);
    }
  }
  // Higher value = closer to the virtual camera above.
  EXPECT_LT(cloud->at(4, 2).z, cloud->at(4, 0).z);

  for (double bad : {0.0, -1.0, 2000.0, std::nan("")}) {
    EXPECT_THROW(graspability::loadHeightMapImage(path, bad, 1.0), std::invalid_argument);
    EXPECT_THROW(graspability::loadHeightMapImage(path, 1.0, bad), std::invalid_argument);
  }
  cv::Mat colour(4, 4, CV_8UC3, cv::Scalar(10, 10, 10));
  colour.at<cv::Vec3b>(2, 2) = cv::Vec3b(10, 20, 10);
  const std::string cpath = dir.file("colour.png");
  ASSERT_TRUE(cv::imwrite(cpath, colour));
  expectRuntimeError([&] { graspability::loadHeightMapImage(cpath, 1, 1); }, cpath, "colour");
  const std::string fpath = dir.file("float.tiff");
  ASSERT_TRUE(cv::imwrite(fpath, cv::Mat(3, 3, CV_32FC1, cv::Scalar(1.0))));
  expectRuntimeError([&] { graspability::loadHeightMapImage(fpath, 1, 1); }, fpath, "--intrinsics");
  const std::string black = dir.file("black.png");
  ASSERT_TRUE(cv::imwrite(black, cv::Mat(3, 3, CV_8UC1, cv::Scalar(0))));
  expectRuntimeError([&] { graspability::loadHeightMapImage(black, 1, 1, true); }, black,
                     "no known");
  const std::string missing = dir.file("nope.png");
  expectRuntimeError([&] { graspability::loadHeightMapImage(missing, 1, 1); }, missing);
}

// ===========================================================================
// Intrinsics and back-projection

TEST(Intrinsics, StringsAndFiles) {
  const Intrinsics k = graspability::parseIntrinsics("600,601.5,159.5,119.5");
  EXPECT_DOUBLE_EQ(k.fx, 600);
  EXPECT_DOUBLE_EQ(k.fy, 601.5);
  EXPECT_DOUBLE_EQ(k.cx, 159.5);
  EXPECT_DOUBLE_EQ(k.cy, 119.5);
  EXPECT_EQ(k.width, 0);
  for (const std::string bad : {"1,2,3", "0,1,2,3", "-5,5,1,1", "a,b,c,d", "1,2,3,4,5", "",
                                "nan,1,1,1", "525,525,320,240x"}) {
    EXPECT_THROW(graspability::parseIntrinsics(bad), std::runtime_error) << bad;
  }
  expectRuntimeError([] { graspability::parseIntrinsics("/no/such/camera.intr"); },
                     "/no/such/camera.intr", "does not exist");

  TempDir dir;
  const std::string json = dir.file("cam.intr");
  writeBytes(
      json,
      R"({"_fx": 500, "_fy": 510, "_cx": 100.5, "_cy": 80.5, "_width": 200, "_height": 160})");
  const Intrinsics j = graspability::parseIntrinsics(json);
  EXPECT_DOUBLE_EQ(j.fy, 510);
  EXPECT_EQ(j.width, 200);
  EXPECT_EQ(j.height, 160);
  const std::string matrix = dir.file("K.txt");
  writeBytes(matrix, "500 0 100\n0 510 80\n0 0 1\n");
  const Intrinsics m = graspability::parseIntrinsics(matrix);
  EXPECT_DOUBLE_EQ(m.fx, 500);
  EXPECT_DOUBLE_EQ(m.fy, 510);
  EXPECT_DOUBLE_EQ(m.cx, 100);
  EXPECT_DOUBLE_EQ(m.cy, 80);

  struct Case {
    std::string name, content, needle;
  };
  for (const Case& c :
       {Case{"no_fx.intr", R"({"_fy": 1, "_cx": 1, "_cy": 1})", "_fx"},
        Case{"bad_json.intr", "{\"_fx\": ", "JSON"},
        Case{"skew.intr", R"({"_fx": 1, "_fy": 1, "_cx": 1, "_cy": 1, "_skew": 0.5})", "skew"},
        Case{"bad_size.intr", R"({"_fx": 1, "_fy": 1, "_cx": 1, "_cy": 1, "_width": -4})",
             "_width"},
        Case{"transposed.txt", "500 0 0\n0 510 0\n100 80 1\n", "camera matrix"},
        Case{"eight.txt", "1 2 3 4 5 6 7 8\n", "8 numbers"},
        Case{"words.txt", "fx = 500\n", "not a number"},
        Case{"zero_fx.txt", "0 0 100\n0 510 80\n0 0 1\n", "fx"}}) {
    const std::string path = dir.file(c.name);
    writeBytes(path, c.content);
    expectRuntimeError([&] { graspability::parseIntrinsics(path); }, path, c.needle);
  }
}

TEST(DepthToCloud, PinholeGeometryAndErrors) {
  cv::Mat depth(4, 6, CV_32FC1, cv::Scalar(2.0f));
  depth.at<float>(1, 2) = kNaN;
  depth.at<float>(3, 5) = 0.0f;
  Intrinsics k;
  k.fx = 100;
  k.fy = 50;
  k.cx = 2.5;
  k.cy = 1.5;
  const auto cloud = graspability::depthToCloud(depth, k);
  ASSERT_EQ(cloud->width, 6u);
  ASSERT_EQ(cloud->height, 4u);
  EXPECT_FALSE(cloud->is_dense);
  for (int v = 0; v < 4; ++v) {
    for (int u = 0; u < 6; ++u) {
      const pcl::PointXYZ& p = cloud->at(static_cast<unsigned>(u), static_cast<unsigned>(v));
      if ((v == 1 && u == 2) || (v == 3 && u == 5)) {
        EXPECT_FALSE(finite(p));
        continue;
      }
      EXPECT_FLOAT_EQ(p.x, static_cast<float>((u - 2.5) * 2.0 / 100));
      EXPECT_FLOAT_EQ(p.y, static_cast<float>((v - 1.5) * 2.0 / 50));
      EXPECT_FLOAT_EQ(p.z, 2.0f);
    }
  }
  Intrinsics bad = k;
  bad.fx = 0;
  EXPECT_THROW(graspability::depthToCloud(depth, bad), std::invalid_argument);
  bad = k;
  bad.cy = std::nan("");
  EXPECT_THROW(graspability::depthToCloud(depth, bad), std::invalid_argument);
  bad = k;
  bad.width = 7;
  EXPECT_THROW(graspability::depthToCloud(depth, bad), std::invalid_argument);
  EXPECT_THROW(graspability::depthToCloud(cv::Mat(), k), std::invalid_argument);
  EXPECT_THROW(graspability::depthToCloud(cv::Mat(2, 2, CV_16UC1), k), std::invalid_argument);
  EXPECT_THROW(graspability::checkIntrinsicsSize(bad, 6, 4, "x.png"), std::runtime_error);
  EXPECT_NO_THROW(graspability::checkIntrinsicsSize(k, 6, 4, "x.png"));
}

TEST(LoadCloud, DispatchAndMessagesNameTheFlag) {
  TempDir dir;
  const std::string pcd = dir.file("c.pcd");
  ASSERT_EQ(pcl::io::savePCDFileBinary(pcd, smallCloud(4, 3)), 0);
  graspability::InputOptions none;
  EXPECT_EQ(graspability::loadCloud(pcd, none)->width, 4u);
  graspability::InputOptions hm;
  hm.heightmap = true;
  hm.pixel_mm = 1;
  hm.height_step_mm = 1;
  expectRuntimeError([&] { graspability::loadCloud(pcd, hm); }, pcd, "--heightmap");

  const std::string png = dir.file("d.png");
  ASSERT_TRUE(cv::imwrite(png, cv::Mat(3, 4, CV_16UC1, cv::Scalar(800))));
  expectRuntimeError([&] { graspability::loadCloud(png, none); }, png, "--intrinsics fx,fy,cx,cy");
  graspability::InputOptions with_k;
  with_k.intrinsics = graspability::parseIntrinsics("100,100,1.5,1");
  const auto cloud = graspability::loadCloud(png, with_k);
  EXPECT_EQ(cloud->width, 4u);
  EXPECT_FLOAT_EQ(cloud->at(0, 0).z, 0.8f);
  with_k.intrinsics->width = 640;
  with_k.intrinsics->height = 480;
  expectRuntimeError([&] { graspability::loadCloud(png, with_k); }, png, "640x480");

  graspability::InputOptions no_pixel;
  no_pixel.heightmap = true;
  expectRuntimeError([&] { graspability::loadCloud(png, no_pixel); }, png, "--pixel-mm");
  EXPECT_EQ(graspability::loadCloud(png, hm)->height, 3u);
  const std::string npy = dir.file("d.npy");
  writeBytes(npy, npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (1, 1), }",
                           rawBytes(std::vector<float>{1.0f})));
  expectRuntimeError([&] { graspability::loadCloud(npy, hm); }, npy, "--heightmap");

  const std::string ply = dir.file("c.ply");
  writeBytes(ply, "ply\n");
  expectRuntimeError([&] { graspability::loadCloud(ply, none); }, ply, "unsupported");
  const std::string missing = dir.file("missing.png");
  expectRuntimeError([&] { graspability::loadCloud(missing, with_k); }, missing, "does not exist");
}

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
