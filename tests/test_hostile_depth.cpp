// Hostile depth images and bank files at the library level: forged headers
// and cut-off files (NumPy, PNG, TIFF, eigen banks) and the fuzz reproducers
// of the depth readers. Every case asserts the exact outcome: the exception
// type and a message naming the file and the problem, or the depth as stored.
#include <graspability/eigen/eigen_bank.h>
#include <graspability/hand/hand_model.h>
#include <graspability/io/io.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "support/hostile_files.h"

namespace gr = graspability;
namespace fs = std::filesystem;
using gr::test::messageOf;
using gr::test::pcdHeader;
using gr::test::readFile;
using gr::test::regression;
using gr::test::scratch;
using gr::test::writeFile;

namespace {

constexpr double kDeg = M_PI / 180.0;

// ---------------------------------------------------------------------------
// Depth images and bank files: forged headers and cut-off files.

std::string npy(const std::string& dict, const std::string& data) {
  std::string d = dict;
  while ((10 + d.size() + 1) % 64 != 0) d += ' ';
  d += '\n';
  std::string out = "\x93NUMPY\x01";
  out += '\0';
  out += static_cast<char>(d.size() & 0xff);
  out += static_cast<char>(d.size() >> 8);
  return out + d + data;
}

TEST(HostileDepth, ForgedAndCutOffNpy) {
  const std::string floats(4 * 6, '\x01');
  const auto depthError = [&](const std::string& name, const std::string& bytes) {
    const std::string path = writeFile(name, bytes);
    const std::string msg = messageOf<std::runtime_error>([&] { gr::loadDepthImage(path); });
    EXPECT_CONTAINS(msg, path);
    return msg;
  };
  EXPECT_CONTAINS(
      depthError(
          "huge.npy",
          npy("{'descr': '<f4', 'fortran_order': False, 'shape': (65536, 65536), }", floats)),
      "truncated");
  EXPECT_CONTAINS(
      depthError(
          "cut.npy",
          npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", floats).substr(0, 70)),
      "truncated");
  EXPECT_CONTAINS(
      depthError("dtype.npy",
                 npy("{'descr': '<i8', 'fortran_order': False, 'shape': (2, 3), }", floats)),
      "not a depth type");
  EXPECT_CONTAINS(
      depthError("shape.npy",
                 npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4), }", floats)),
      "is not an image");
  EXPECT_CONTAINS(depthError("not.npy", "P5\n2 3\n255\n"), "no \\x93NUMPY magic");
  EXPECT_CONTAINS(depthError("cut.png", "\x89PNG\r\n\x1a\n\0\0\0\rIHDR"), "cannot decode");
}

TEST(HostileBank, CutOffForeignAndCorruptedBankFiles) {
  gr::EigenBankOptions options;
  options.resolution_m = 0.004;
  options.width_step_m = 0.004;
  options.angle_step_rad = 30 * kDeg;
  options.eigen_count = 2;
  const std::string good = (scratch() / "tiny.bank").string();
  gr::EigenBank::build(gr::HandModel::parallel(0.004, 0.006, 0.004, 0.012, 0.01), options)
      .save(good);
  const std::string bytes = readFile(good);
  ASSERT_GT(bytes.size(), 64u);
  ASSERT_NO_THROW(gr::EigenBank::load(good));
  const auto bankError = [&](const std::string& name, const std::string& content) {
    const std::string path = writeFile(name, content);
    const std::string msg = messageOf<std::runtime_error>([&] { gr::EigenBank::load(path); });
    EXPECT_CONTAINS(msg, path);
    return msg;
  };
  EXPECT_CONTAINS(bankError("cut.bank", bytes.substr(0, bytes.size() - 1)), "truncated");
  EXPECT_CONTAINS(bankError("header.bank", bytes.substr(0, 12)), "truncated header");
  EXPECT_CONTAINS(bankError("foreign.bank", pcdHeader("1", "1", "1", "ascii") + "0 0 0\n"),
                  "bad magic");
  std::string flipped = bytes;
  flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x40);
  EXPECT_CONTAINS(bankError("flipped.bank", flipped), "checksum mismatch");
  EXPECT_CONTAINS(bankError("trailing.bank", bytes + "x"), "unexpected trailing bytes");
  EXPECT_CONTAINS(bankError("empty.bank", ""), "truncated header (0 bytes");
  const std::string missing = (scratch() / "missing.bank").string();
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::EigenBank::load(missing); }),
                  "does not exist");
}

std::uint32_t crc32(const std::string& bytes) {
  std::uint32_t crc = 0xffffffffu;
  for (unsigned char c : bytes) {
    crc ^= c;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

std::string be32(std::uint32_t v) {
  return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
          static_cast<char>(v)};
}

// A PNG signature and IHDR chunk (valid CRC); no image data.
std::string pngIhdr(std::uint32_t width, std::uint32_t height, int bit_depth, int colour_type) {
  std::string chunk = "IHDR" + be32(width) + be32(height);
  chunk += static_cast<char>(bit_depth);
  chunk += static_cast<char>(colour_type);
  chunk += std::string(3, '\0');
  return std::string("\x89PNG\r\n\x1a\n", 8) + be32(13) + chunk + be32(crc32(chunk));
}

// A little- or big-endian TIFF (classic or BigTIFF) whose first directory
// holds `entries` {tag, type (3 SHORT, 4 LONG), value} after the 8- or
// 16-byte header, followed by `data`.
std::string tiff(bool little, bool big, const std::vector<std::array<std::uint32_t, 3>>& entries,
                 const std::string& data = "") {
  auto put = [&](std::string& out, std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) {
      const int shift = 8 * (little ? i : n - 1 - i);
      out += static_cast<char>((v >> shift) & 0xff);
    }
  };
  std::string out = little ? "II" : "MM";
  put(out, big ? 43 : 42, 2);
  if (big) {
    put(out, 8, 2);
    put(out, 0, 2);
    put(out, 16, 8);
  } else {
    put(out, 8, 4);
  }
  const int off = big ? 8 : 4;
  put(out, entries.size(), big ? 8 : 2);
  for (const auto& [tag, type, value] : entries) {
    put(out, tag, 2);
    put(out, type, 2);
    put(out, 1, off);
    std::string v;
    put(v, value, type == 3 ? 2 : 4);
    v.resize(static_cast<std::size_t>(off), '\0');
    out += v;
  }
  put(out, 0, off);  // no next directory
  return out + data;
}

std::string depthError(const std::string& name, const std::string& bytes) {
  const std::string path = writeFile(name, bytes);
  const std::string msg = messageOf<std::runtime_error>([&] { gr::loadDepthImage(path); });
  EXPECT_CONTAINS(msg, "depth image '" + path + "'");
  return msg;
}

TEST(FuzzRegressionDepthPng, SixtyNineBytesDeclaring32768Squared) {
  const std::string path = regression("fuzz_depth_png", "oom-69-byte-png-declares-32768x32768.png");
  ASSERT_EQ(fs::file_size(path), 69u);
  const std::string msg = messageOf<std::runtime_error>([&] { gr::loadDepthImage(path); });
  EXPECT_CONTAINS(msg, "depth image '" + path + "'");
  EXPECT_CONTAINS(msg,
                  "its PNG header declares 32768 × 32768 pixels (16-bit grey) = 2147483648 "
                  "bytes of samples, but a 69-byte file holds at most 71208 (deflate expands "
                  "at most 1032:1)");
  // The height-map loader reads images through the same check.
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::loadHeightMapImage(path, 1, 1); }),
                  "height-map image '" + path + "': its PNG header declares 32768 × 32768");
}

TEST(HostileDepth, PngHeadersAreCheckedBeforeDecoding) {
  // Enough bytes for the deflate bound, but more pixels than the limit.
  std::string many = pngIhdr(9000, 9000, 8, 0);
  many.resize(80000, '\0');
  EXPECT_CONTAINS(depthError("many.png", many),
                  "its PNG header declares 9000 × 9000 pixels (8-bit grey) = 81000000 pixels, more "
                  "than the limit of 67108864 pixels");
  // An 8-bit RGBA image of 2000 × 1000 needs 8 MB of samples: 7751 bytes can't.
  std::string rgba = pngIhdr(2000, 1000, 8, 6);
  rgba.resize(7751, '\0');
  EXPECT_CONTAINS(
      depthError("rgba.png", rgba),
      "2000 × 1000 pixels (8-bit RGBA) = 8000000 bytes of samples, but a 7751-byte file "
      "holds at most 7999032");
  EXPECT_CONTAINS(depthError("palette16.png", pngIhdr(4, 4, 16, 3)),
                  "bit depth 16 with colour type 3, a combination PNG does not have");
  EXPECT_CONTAINS(depthError("zero.png", pngIhdr(0, 4, 16, 0)), "declares 0 × 4 pixels");
  EXPECT_CONTAINS(depthError("pgm.png", "P5 32768 32768 65535\n" + std::string(16, '\0')),
                  "cannot decode it (not a PNG/TIFF image");
  // A valid header of a small image passes on to the decoder, which refuses
  // the missing data.
  EXPECT_CONTAINS(depthError("small.png", pngIhdr(4, 4, 16, 0)), "cannot decode it");
}

TEST(HostileDepth, TiffHeadersAreCheckedBeforeDecoding) {
  using E = std::array<std::uint32_t, 3>;
  const auto image = [](std::uint32_t w, std::uint32_t h, std::uint32_t bits, std::uint32_t samples,
                        std::uint32_t compression, std::uint32_t data_offset,
                        std::uint32_t data_bytes) {
    return std::vector<E>{{256, 4, w},           {257, 4, h}, {258, 3, bits},
                          {259, 3, compression}, {262, 3, 1}, {273, 4, data_offset},
                          {277, 3, samples},     {278, 4, h}, {279, 4, data_bytes}};
  };
  // 9 entries × 12 + 2 + 4 + 8 = 122 bytes of header before the data.
  EXPECT_CONTAINS(
      depthError("huge.tiff", tiff(true, false, image(32768, 32768, 16, 1, 1, 122, 1u << 31))),
      "its TIFF header declares 32768 × 32768 pixels (16-bit, 1 sample) = 2147483648 bytes "
      "of samples, but a 122-byte file holds at most 122 (it is uncompressed)");
  EXPECT_CONTAINS(
      depthError("huge_be.tiff", tiff(false, false, image(40000, 20, 16, 1, 8, 122, 10))),
      "40000 × 20 pixels (16-bit, 1 sample) = 1600000 bytes of samples, but a 122-byte "
      "file holds at most 125904 (deflate expands at most 1032:1)");
  // ZSTD (50000) has no expansion bound here: only the limits apply.
  EXPECT_CONTAINS(
      depthError("zstd.tiff", tiff(true, false, image(8192, 8192, 64, 2, 50000, 122, 10))),
      "8192 × 8192 pixels (64-bit, 2 samples), which decode to 1073741824 bytes, more than "
      "the limit of 536870912 bytes");
  EXPECT_CONTAINS(
      depthError("zstd2.tiff", tiff(true, false, image(10000, 10000, 16, 1, 50000, 122, 10))),
      "= 100000000 pixels, more than the limit of 67108864 pixels");
  std::vector<E> tiled = image(8, 8, 16, 1, 1, 146, 128);
  tiled.push_back({322, 4, 65536});
  tiled.push_back({323, 4, 65536});
  EXPECT_CONTAINS(depthError("tiles.tiff", tiff(true, false, tiled, std::string(128, '\0'))),
                  "declares tiles of 65536 × 65536 pixels for a 8 × 8 image");
  std::string far = tiff(true, false, image(8, 8, 16, 1, 1, 122, 128));
  far[4] = '\x7f';  // first directory offset past the end
  EXPECT_CONTAINS(depthError("far.tiff", far), "TIFF header: a field at byte 127");
  std::string counts = tiff(true, false, image(8, 8, 16, 1, 1, 122, 128), std::string(128, '\0'));
  counts[8 + 2 + 5 * 12 + 4] = '\xff';  // StripOffsets count 255 (LONG): 1020 bytes > file
  counts[8 + 2 + 5 * 12 + 5] = '\xff';
  EXPECT_CONTAINS(depthError("counts.tiff", counts),
                  "directory entry 6 (tag 273) declares 65535 values");
}

TEST(HostileDepth, HandMadeTiffsOfEveryHeaderKindStillLoad) {
  using E = std::array<std::uint32_t, 3>;
  // 3 × 2 uint16, row-major, values 100..600 (mm).
  std::string le_data, be_data;
  for (int i = 0; i < 6; ++i) {
    const int v = 100 * (i + 1);
    le_data += static_cast<char>(v & 0xff);
    le_data += static_cast<char>(v >> 8);
    be_data += static_cast<char>(v >> 8);
    be_data += static_cast<char>(v & 0xff);
  }
  for (const bool little : {true, false}) {
    for (const bool big : {false, true}) {
      SCOPED_TRACE(std::string(little ? "II" : "MM") + (big ? " BigTIFF" : " TIFF"));
      const std::uint32_t header = big ? 16 + 8 + 9 * 20 + 8 : 8 + 2 + 9 * 12 + 4;
      const std::vector<E> entries = {{256, 3, 3}, {257, 3, 2}, {258, 3, 16},
                                      {259, 3, 1}, {262, 3, 1}, {273, 4, header},
                                      {277, 3, 1}, {278, 3, 2}, {279, 4, 12}};
      const std::string path =
          writeFile("hand.tiff", tiff(little, big, entries, little ? le_data : be_data));
      const cv::Mat depth = gr::loadDepthImage(path);
      ASSERT_EQ(depth.cols, 3);
      ASSERT_EQ(depth.rows, 2);
      for (int i = 0; i < 6; ++i)
        EXPECT_FLOAT_EQ(depth.at<float>(i / 3, i % 3), 0.1f * (i + 1)) << i;
    }
  }
}

}  // namespace

// Masks: non-zero is an object pixel whatever the bit depth (a 16-bit mask of
// values below 256 was read as 8-bit grey, i.e. all zero), and the header is
// checked before decoding, as for depth images.
TEST(HostileDepth, MasksOfEveryBitDepthAndTheirHeaders) {
  pcl::PointCloud<pcl::PointXYZ> cloud(4, 3);
  for (auto& p : cloud) p = pcl::PointXYZ(0.0f, 0.0f, 1.0f);
  const auto indicesOf = [&](const cv::Mat& image, const std::string& name) {
    const std::string path = (scratch() / name).string();
    EXPECT_TRUE(cv::imwrite(path, image)) << path;
    return *gr::loadObjectMask(path, cloud, "the cloud");
  };
  cv::Mat m16(3, 4, CV_16U, cv::Scalar(0));
  m16.at<std::uint16_t>(0, 1) = 200;
  m16.at<std::uint16_t>(2, 3) = 65535;
  EXPECT_EQ(indicesOf(m16, "mask16.png"), (pcl::Indices{1, 11}));
  cv::Mat m8(3, 4, CV_8U, cv::Scalar(0));
  m8.at<std::uint8_t>(1, 2) = 1;
  EXPECT_EQ(indicesOf(m8, "mask8.png"), (pcl::Indices{6}));
  cv::Mat mf(3, 4, CV_32F, cv::Scalar(0));
  mf.at<float>(2, 0) = 0.25f;
  EXPECT_EQ(indicesOf(mf, "maskf.tiff"), (pcl::Indices{8}));
  cv::Mat rgb(3, 4, CV_8UC3, cv::Scalar(0, 0, 0));
  rgb.at<cv::Vec3b>(0, 0) = cv::Vec3b(1, 0, 0);  // grey 0 after conversion, yet not zero
  EXPECT_EQ(indicesOf(rgb, "maskrgb.png"), (pcl::Indices{0}));
  const std::string zero = (scratch() / "mask16zero.png").string();
  ASSERT_TRUE(cv::imwrite(zero, cv::Mat(3, 4, CV_16U, cv::Scalar(0))));
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::loadObjectMask(zero, cloud, "c"); }),
                  "no object pixel");

  std::string huge = pngIhdr(32000, 32000, 8, 0);
  huge.resize(4096, '\0');
  const std::string path = writeFile("hugemask.png", huge);
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::loadObjectMask(path, cloud, "c"); }),
                  "32000 × 32000 pixels");
}
