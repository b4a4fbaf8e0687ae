// Hostile PCD files at the library level: cut-off, forged and inconsistent
// headers and bodies, and the fuzz reproducers of the PCD reader. Every case
// asserts the exact outcome: the exception type and a message naming the
// file and the problem, or the points as stored.
#include <graspability/io/io.h>

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "support/hostile_files.h"

namespace gr = graspability;
namespace fs = std::filesystem;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using gr::test::messageOf;
using gr::test::pcdHeader;
using gr::test::readFile;
using gr::test::regression;
using gr::test::scratch;
using gr::test::writeFile;

namespace {

// ---------------------------------------------------------------------------
// PCD files.
std::string binaryPoints(int n) {
  std::vector<float> xyz;
  for (int i = 0; i < n; ++i) {
    xyz.push_back(0.01f * static_cast<float>(i));
    xyz.push_back(0.02f);
    xyz.push_back(0.8f);
  }
  std::string out(xyz.size() * sizeof(float), '\0');
  std::memcpy(out.data(), xyz.data(), out.size());
  return out;
}

std::string asciiPoints(int n) {
  std::string out;
  for (int i = 0; i < n; ++i) out += std::to_string(0.01 * i) + " 0.02 0.8\n";
  return out;
}

std::string pcdError(const std::string& name, const std::string& bytes) {
  const std::string path = writeFile(name, bytes);
  const std::string msg = messageOf<std::runtime_error>([&] { gr::loadPcd(path); });
  EXPECT_CONTAINS(msg, path);
  return msg;
}

TEST(HostilePcd, WidthTimesHeightDiffersFromPoints) {
  const std::string msg =
      pcdError("wh.pcd", pcdHeader("4", "3", "10", "binary") + binaryPoints(12));
  EXPECT_CONTAINS(msg, "WIDTH × HEIGHT = 4 × 3 = 12 differs from POINTS 10");
}

TEST(HostilePcd, PointsLargerThanTheBinaryBody) {
  const std::string msg =
      pcdError("points.pcd", pcdHeader("1000", "1", "1000", "binary") + binaryPoints(10));
  EXPECT_CONTAINS(msg, "truncated");
  EXPECT_CONTAINS(msg, "1000 points × 12 bytes");
}

TEST(HostilePcd, ForgedPointCountNeverAllocates) {
  // 2^32 − 1 points × 12 bytes = 48 GiB declared in a 200-byte file.
  const std::string msg = pcdError(
      "forged.pcd", pcdHeader("4294967295", "1", "4294967295", "binary") + binaryPoints(4));
  EXPECT_CONTAINS(msg, "truncated");
  const std::string ascii = pcdError(
      "forged_ascii.pcd", pcdHeader("4294967295", "1", "4294967295", "ascii") + asciiPoints(4));
  EXPECT_CONTAINS(ascii, "truncated");
}

TEST(HostilePcd, HeaderOnly) {
  for (const char* data : {"binary", "ascii", "binary_compressed"}) {
    const std::string msg =
        pcdError(std::string("header_") + data + ".pcd", pcdHeader("4", "3", "12", data));
    EXPECT_CONTAINS(msg, "truncated");
  }
}

TEST(HostilePcd, HeaderCutBeforeData) {
  const std::string full = pcdHeader("4", "3", "12", "binary");
  const std::string msg = pcdError("cut.pcd", full.substr(0, full.find("POINTS")));
  EXPECT_CONTAINS(msg, "no DATA line");
}

TEST(HostilePcd, HalfTheBinaryData) {
  const std::string msg =
      pcdError("half.pcd", pcdHeader("4", "3", "12", "binary") + binaryPoints(6));
  EXPECT_CONTAINS(msg, "truncated");
  EXPECT_CONTAINS(msg, "only 72 follow the header");
}

TEST(HostilePcd, HalfTheAsciiData) {
  // 6 of 12 lines: enough bytes to pass the size pre-check, so PCL's reader
  // is the one that finds the missing points.
  const std::string msg =
      pcdError("half_ascii.pcd", pcdHeader("4", "3", "12", "ascii") + asciiPoints(6));
  EXPECT_CONTAINS(msg, "could not read the point data (corrupted ascii body");
}

TEST(HostilePcd, CorruptedCompressedSizes) {
  std::string body(8, '\0');
  const std::uint32_t sizes[2] = {4, 12 * 12};  // 4 compressed bytes cannot hold 144
  std::memcpy(body.data(), sizes, 8);
  body += "abcd";
  const std::string msg =
      pcdError("lzf.pcd", pcdHeader("4", "3", "12", "binary_compressed") + body);
  EXPECT_CONTAINS(msg, "could not read the point data (corrupted binary_compressed body");
  const std::uint32_t lying[2] = {1000000, 144};  // compressed size beyond the file
  std::memcpy(body.data(), lying, 8);
  EXPECT_CONTAINS(pcdError("lzf2.pcd", pcdHeader("4", "3", "12", "binary_compressed") + body),
                  "truncated");
}

TEST(HostilePcd, EmptyMissingDirectoryAndGarbage) {
  EXPECT_CONTAINS(pcdError("empty.pcd", ""), "empty (0 bytes)");
  const std::string missing = (scratch() / "missing.pcd").string();
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::loadPcd(missing); }), "does not exist");
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::loadPcd(scratch().string()); }),
                  "is a directory");
  std::mt19937 rng(7);
  std::string garbage(4096, '\0');
  for (char& c : garbage) c = static_cast<char>(rng() & 0xff);
  EXPECT_CONTAINS(pcdError("garbage.pcd", garbage), "not a PCD file");
}

// ---------------------------------------------------------------------------
// Fuzz reproducers (fuzz/regressions/<target>/): each file that once crashed
// or exhausted memory now gives an exact outcome.
// The floats stored right after the first "DATA binary" line of `bytes`.
std::vector<float> floatsAfterData(const std::string& bytes, std::size_t count) {
  const std::size_t at = bytes.find("\nDATA binary\n");
  EXPECT_NE(at, std::string::npos);
  std::vector<float> out(count);
  const std::size_t body = at + std::strlen("\nDATA binary\n");
  EXPECT_LE(body + count * sizeof(float), bytes.size());
  std::memcpy(out.data(), bytes.data() + body, count * sizeof(float));
  return out;
}

void expectCloudIs(const Cloud& cloud, const std::vector<float>& xyz) {
  ASSERT_EQ(cloud.size() * 3, xyz.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    // Bitwise: NaNs and garbage must come through as stored.
    EXPECT_EQ(std::memcmp(&cloud[i].x, &xyz[3 * i], 4), 0) << "point " << i << " x";
    EXPECT_EQ(std::memcmp(&cloud[i].y, &xyz[3 * i + 1], 4), 0) << "point " << i << " y";
    EXPECT_EQ(std::memcmp(&cloud[i].z, &xyz[3 * i + 2], 4), 0) << "point " << i << " z";
  }
}

TEST(FuzzRegressionPcd, HeaderKeywordsInABinaryBodyAreData) {
  // PCL's own header parser read these bodies as more header (a 100 TB
  // allocation, a 3.7 GB one, a segfault); the body is plain point data.
  for (const char* name :
       {"crash-pcl-rereads-header-after-data-100tb-alloc.pcd",
        "oom-pcl-rereads-header-after-data.pcd", "crash-segv-pcl-fields-after-data.pcd"}) {
    SCOPED_TRACE(name);
    const std::string path = regression("fuzz_pcd", name);
    ASSERT_TRUE(fs::exists(path)) << path;
    const Cloud::Ptr cloud = gr::loadPcd(path);
    EXPECT_EQ(cloud->width, 8u);
    EXPECT_EQ(cloud->height, 6u);
    expectCloudIs(*cloud, floatsAfterData(readFile(path), 48 * 3));
  }
}

TEST(FuzzRegressionPcd, SecondDataLineInAnAsciiBody) {
  const std::string path = regression("fuzz_pcd", "crash-null-deref-pcl-second-data-line.pcd");
  const std::string msg = messageOf<std::runtime_error>([&] { gr::loadPcd(path); });
  EXPECT_CONTAINS(msg, "PCD file '" + path + "'");
  EXPECT_CONTAINS(msg,
                  "corrupted ascii body: ascii point 2 (line 2 after DATA, '-0.25 -') has 2 "
                  "values, the header declares 3 per point");
}

TEST(FuzzRegressionPcd, ColumnsAfterDataWithABadViewpoint) {
  const std::string path =
      regression("fuzz_pcd", "crash-use-after-free-pcl-columns-after-data.pcd");
  const std::string msg = messageOf<std::runtime_error>([&] { gr::loadPcd(path); });
  EXPECT_CONTAINS(msg, "PCD file '" + path + "'");
  EXPECT_CONTAINS(msg, "header VIEWPOINT value '=0' is not a finite number");
}

TEST(HostilePcd, HeaderKeywordsInAnAsciiBodyAreRefusedByLine) {
  EXPECT_CONTAINS(pcdError("kw1.pcd", pcdHeader("2", "1", "2", "ascii") + "FIELDS a b c\n0 0 0\n"),
                  "ascii point 1 (line 1 after DATA, 'FIELDS a b c') has 4 values, the header "
                  "declares 3 per point");
  EXPECT_CONTAINS(pcdError("kw2.pcd", pcdHeader("2", "1", "2", "ascii") + "0 0 0\n\nCOLUMNS x y\n"),
                  "value 1 of ascii point 2 (line 3 after DATA, 'COLUMNS x y') is not a number");
  EXPECT_CONTAINS(pcdError("kw3.pcd", pcdHeader("2", "1", "2", "ascii") + "0 0 0\nDATA binary\n"),
                  "ascii point 2 (line 2 after DATA, 'DATA binary') has 2 values");
  // A blank-looking line is not an empty one: PCL would count it as a point.
  EXPECT_CONTAINS(pcdError("blank.pcd", pcdHeader("2", "1", "2", "ascii") + "0 0 0\n \t\n1 1 1\n"),
                  "ascii point 2 (line 2 after DATA, ' ?') has 0 values");
  EXPECT_CONTAINS(
      pcdError("short.pcd", pcdHeader("3", "1", "3", "ascii") + "0 0 0\n\n\n\n\n\n1 1 1\n"),
      "it holds 2 of the 3 points the header declares");
}

TEST(HostilePcd, AsciiBodyWithEmptyLinesAndSpellingsOfNumbers) {
  const std::string path =
      writeFile("spellings.pcd", pcdHeader("4", "1", "4", "ascii") +
                                     "\n0.5 -0.25 +1e-1\r\n\nnan NaN inf\n1e400 -0 7\n\t3\t4 5 \n");
  const Cloud::Ptr cloud = gr::loadPcd(path);
  ASSERT_EQ(cloud->size(), 4u);
  EXPECT_FLOAT_EQ((*cloud)[0].x, 0.5f);
  EXPECT_FLOAT_EQ((*cloud)[0].y, -0.25f);
  EXPECT_FLOAT_EQ((*cloud)[0].z, 0.1f);
  EXPECT_TRUE(std::isnan((*cloud)[1].x));
  EXPECT_TRUE(std::isnan((*cloud)[1].y));
  EXPECT_TRUE(std::isinf((*cloud)[1].z));
  EXPECT_TRUE(std::isinf((*cloud)[2].x));  // out of float range: stored as inf
  EXPECT_FLOAT_EQ((*cloud)[2].z, 7.f);
  EXPECT_FLOAT_EQ((*cloud)[3].x, 3.f);
  EXPECT_FLOAT_EQ((*cloud)[3].z, 5.f);
  EXPECT_FALSE(cloud->is_dense);
}

TEST(HostilePcd, HeaderKeywordsInABinaryBodyAreData) {
  std::string body = "POINTS 99999999\nDATA ascii\nFIELDS q\n";
  body.resize(4 * 12, '#');
  const std::string path = writeFile("kw_binary.pcd", pcdHeader("4", "1", "4", "binary") + body);
  const Cloud::Ptr cloud = gr::loadPcd(path);
  ASSERT_EQ(cloud->size(), 4u);
  std::vector<float> xyz(12);
  std::memcpy(xyz.data(), body.data(), body.size());
  expectCloudIs(*cloud, xyz);
}

TEST(HostilePcd, ViewpointIsReadFromOurHeader) {
  std::string text = pcdHeader("2", "1", "2", "ascii") + "0 0 1\n0 0 2\n";
  text.replace(text.find("VIEWPOINT 0 0 0 1 0 0 0"), 23, "VIEWPOINT 0.5 -1 2 0 1 0 0");
  const Cloud::Ptr cloud = gr::loadPcd(writeFile("viewpoint.pcd", text));
  EXPECT_EQ(cloud->sensor_origin_, Eigen::Vector4f(0.5f, -1.f, 2.f, 0.f));
  EXPECT_EQ(cloud->sensor_orientation_.coeffs(), Eigen::Vector4f(1.f, 0.f, 0.f, 0.f));  // x y z w
  // An underflow reads as 0 (as in PCL); overflow, NaN and text are refused.
  std::string tiny = text;
  tiny.replace(tiny.find("VIEWPOINT 0.5"), 13, "VIEWPOINT 1e-60");
  EXPECT_EQ(gr::loadPcd(writeFile("viewpoint_tiny.pcd", tiny))->sensor_origin_.x(), 0.f);
  for (const char* bad : {"nan", "1e60", "0.5x", "inf"}) {
    std::string forged = text;
    forged.replace(forged.find("VIEWPOINT 0.5"), 13, std::string("VIEWPOINT ") + bad);
    EXPECT_CONTAINS(pcdError("viewpoint_bad.pcd", forged),
                    std::string("header VIEWPOINT value '") + bad + "' is not a finite number");
  }
}

TEST(HostilePcd, MoreThanFourGibibytesOfPointDataIsRefused) {
  // 357913942 points × 12 bytes = 2^32 + 8 bytes, all in the (sparse) file:
  // PCL's readers index the data with 32-bit offsets.
  const std::string path =
      writeFile("4gib.pcd", pcdHeader("357913942", "1", "357913942", "binary"));
  fs::resize_file(path, fs::file_size(path) + 4294967304ull);
  const std::string msg = messageOf<std::runtime_error>([&] { gr::loadPcd(path); });
  fs::remove(path);
  EXPECT_CONTAINS(msg, "PCD file '" + path + "'");
  EXPECT_CONTAINS(msg,
                  "357913942 points × 12 bytes = 4294967304 bytes of point data, more than "
                  "PCL's reader supports (4 GiB)");
}

}  // namespace
