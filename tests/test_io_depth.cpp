// Tests of io.h's depth inputs: NumPy files, depth and height-map images,
// intrinsics and back-projection to clouds, and loadCloud()'s dispatch.

#include <graspability/io/io.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <pcl/io/pcd_io.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "support/io_files.h"

using graspability::Intrinsics;
using graspability::test::expectRuntimeError;
using graspability::test::finite;
using graspability::test::readBytes;
using graspability::test::smallCloud;
using graspability::test::TempDir;
using graspability::test::writeBytes;

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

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
