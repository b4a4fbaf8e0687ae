// Tests of io.h's PCD reader and writer: round trips through files written
// here, and hostile PCDs (truncated, inconsistent, forged, corrupted).

#include <graspability/io/io.h>

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "support/io_files.h"

namespace fs = std::filesystem;
using graspability::test::expectRuntimeError;
using graspability::test::finite;
using graspability::test::readBytes;
using graspability::test::smallCloud;
using graspability::test::TempDir;
using graspability::test::writeBytes;

namespace {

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

}  // namespace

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
