/// @file io/image_header.cpp
/// @brief PNG and TIFF headers checked before a decoder allocates the image
///        (io_detail::checkImageHeader).

#include <graspability/io/io.h>

#include "io/io_util.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability {
namespace {

using io_detail::quoted;

// ---------------------------------------------------------------------------
// Image headers, checked before cv::imread allocates the decoded image: a
// decoder allocates width × height × channels before it finds out that the
// data is missing, so a 69-byte PNG declaring 32768 × 32768 costs 2 GiB.

/// Most pixels an image given to loadDepthImage()/loadHeightMapImage() may
/// have (e.g. 8192 × 8192; io.h documents it).
constexpr std::uint64_t kMaxImagePixels = std::uint64_t{1} << 26;
/// Most bytes of decoded samples (width × height × samples × bytes per sample).
constexpr std::uint64_t kMaxImageBytes = std::uint64_t{1} << 29;
/// Deflate (zlib) expands at most about 1032:1.
constexpr std::uint64_t kDeflateMaxRatio = 1032;

/// What an image header declares, for the checks and the messages.
struct ImageHeader {
  std::string format;  ///< "PNG" or "TIFF"
  std::uint64_t width = 0, height = 0;
  std::uint64_t samples = 1;                  ///< samples per pixel in the file
  std::uint64_t bits = 8;                     ///< bits per sample in the file
  std::uint64_t decoded_bytes_per_pixel = 1;  ///< what OpenCV allocates per pixel
  std::uint64_t tile_w = 0, tile_h = 0;       ///< TIFF tile size, 0 = strips
  std::string layout;                         ///< e.g. "16-bit grey"
  std::uint64_t max_ratio = 0;  ///< most bytes of samples per byte of file; 0 = unknown
  std::string coding;           ///< the compression that bounds the ratio
};

[[noreturn]] void imageFail(const std::string& what, const std::string& path,
                            const std::string& problem) {
  throw std::runtime_error(what + " " + quoted(path) + ": " + problem);
}

std::uint64_t readBE(const unsigned char* p, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v = (v << 8) | p[i];
  return v;
}

std::uint64_t readLE(const unsigned char* p, int n) {
  std::uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

ImageHeader pngHeader(const std::vector<unsigned char>& b, const std::string& what,
                      const std::string& path) {
  // Signature (8), IHDR length (4) = 13, "IHDR", width, height, bit depth,
  // colour type, compression, filter, interlace, CRC.
  if (b.size() < 33 || readBE(&b[8], 4) != 13 || std::memcmp(&b[12], "IHDR", 4) != 0) {
    imageFail(what, path,
              "cannot decode it (a PNG signature, but no IHDR header chunk follows: a truncated "
              "or corrupted file)");
  }
  ImageHeader h;
  h.format = "PNG";
  h.width = readBE(&b[16], 4);
  h.height = readBE(&b[20], 4);
  h.bits = b[24];
  const int colour = b[25];
  if (h.width == 0 || h.height == 0 || h.width > 0x7fffffffu || h.height > 0x7fffffffu) {
    imageFail(what, path,
              "cannot decode it (its PNG header declares " + std::to_string(h.width) + " × " +
                  std::to_string(h.height) +
                  " pixels; PNG sides are 1 to 2^31 - 1: a corrupted file)");
  }
  const char* name = nullptr;
  bool depth_ok = false;
  const auto b8 = h.bits == 8, b16 = h.bits == 16, low = h.bits == 1 || h.bits == 2 || h.bits == 4;
  switch (colour) {
    case 0:
      name = "grey";
      h.samples = 1;
      depth_ok = b8 || b16 || low;
      break;
    case 2:
      name = "RGB";
      h.samples = 3;
      depth_ok = b8 || b16;
      break;
    case 3:
      name = "palette";
      h.samples = 1;
      depth_ok = b8 || low;
      break;
    case 4:
      name = "grey+alpha";
      h.samples = 2;
      depth_ok = b8 || b16;
      break;
    case 6:
      name = "RGBA";
      h.samples = 4;
      depth_ok = b8 || b16;
      break;
    default:
      break;
  }
  if (name == nullptr || !depth_ok) {
    imageFail(what, path,
              "cannot decode it (its PNG header declares bit depth " + std::to_string(h.bits) +
                  " with colour type " + std::to_string(colour) +
                  ", a combination PNG does not have: a corrupted file)");
  }
  h.layout = std::to_string(h.bits) + "-bit " + name;
  // OpenCV decodes to 8 or 16 bits per channel; a palette becomes 3 channels.
  h.decoded_bytes_per_pixel = (colour == 3 ? 3 : h.samples) * (h.bits == 16 ? 2 : 1);
  h.max_ratio = kDeflateMaxRatio;
  h.coding = "deflate expands at most 1032:1";
  return h;
}

/// TIFF compression schemes whose expansion is bounded (bytes of samples per
/// byte of file); others (JPEG, ZSTD, LZMA, ...) are only held to the limits.
void tiffRatio(std::uint64_t compression, ImageHeader& h) {
  switch (compression) {
    case 1:
      h.max_ratio = 1;
      h.coding = "it is uncompressed";
      break;
    case 32773:
      h.max_ratio = 64;
      h.coding = "PackBits expands at most 64:1";
      break;
    case 5:
      h.max_ratio = 4096;
      h.coding = "LZW expands at most 4096:1";
      break;
    case 8:
    case 32946:
      h.max_ratio = kDeflateMaxRatio;
      h.coding = "deflate expands at most 1032:1";
      break;
    default:
      h.max_ratio = 0;
      break;
  }
}

ImageHeader tiffHeader(std::ifstream& in, std::uintmax_t file_size, const std::string& what,
                       const std::string& path) {
  auto corrupted = [&](const std::string& why) {
    imageFail(what, path,
              "cannot decode it (TIFF header: " + why + "; a truncated or corrupted file)");
  };
  unsigned char buf[8];
  bool le = true;
  // Reads an n-byte integer (n <= 8) at byte `at` of the file (the directory
  // is often written after the image data, at the end of the file).
  auto rd = [&](std::uint64_t at, int n) -> std::uint64_t {
    if (at > file_size || static_cast<std::uint64_t>(n) > file_size - at) {
      corrupted("a field at byte " + std::to_string(at) + " lies past the end of the " +
                std::to_string(file_size) + "-byte file");
    }
    in.clear();
    in.seekg(static_cast<std::streamoff>(at));
    in.read(reinterpret_cast<char*>(buf), n);
    if (!in) corrupted("cannot read byte " + std::to_string(at));
    return le ? readLE(buf, n) : readBE(buf, n);
  };
  le = rd(0, 1) == 'I';
  const bool big = rd(2, 2) == 43;  // BigTIFF: 8-byte offsets and counts
  const int off_size = big ? 8 : 4;
  const int count_size = big ? 8 : 2;
  const int entry_size = big ? 20 : 12;
  if (big && rd(4, 2) != 8) corrupted("BigTIFF header without 8-byte offsets");
  const std::uint64_t ifd = rd(big ? 8 : 4, off_size);
  if (ifd < 8) corrupted("the first directory offset is " + std::to_string(ifd));
  const std::uint64_t entries = rd(ifd, count_size);
  const std::uint64_t first = ifd + static_cast<std::uint64_t>(count_size);
  if (entries == 0 || entries > 4096 ||
      first + entries * static_cast<std::uint64_t>(entry_size) > file_size) {
    corrupted("the first directory declares " + std::to_string(entries) +
              " entries, which do not fit in the file");
  }
  static const std::uint64_t kTypeSize[] = {0, 1, 1, 2, 4, 8, 1, 1, 2, 4,
                                            8, 4, 8, 4, 0, 0, 8, 8, 8};
  std::uint64_t width = 0, height = 0, samples = 1, bits = 1, compression = 1;
  std::uint64_t tile_w = 0, tile_h = 0;
  for (std::uint64_t e = 0; e < entries; ++e) {
    const std::uint64_t at = first + e * static_cast<std::uint64_t>(entry_size);
    const std::uint64_t tag = rd(at, 2), type = rd(at + 2, 2);
    const std::uint64_t count = rd(at + 4, off_size);
    const std::uint64_t value_at = at + 4 + static_cast<std::uint64_t>(off_size);
    const std::uint64_t type_size = type < std::size(kTypeSize) ? kTypeSize[type] : 0;
    // An array stored outside the entry must lie inside the file (libtiff
    // allocates count × size bytes for it).
    if (type_size != 0 && count > file_size / type_size) {
      corrupted("directory entry " + std::to_string(e + 1) + " (tag " + std::to_string(tag) +
                ") declares " + std::to_string(count) + " values, more than the file holds");
    }
    const bool inline_value = type_size * count <= static_cast<std::uint64_t>(off_size);
    if (!inline_value) {
      const std::uint64_t offset = rd(value_at, off_size);
      if (offset > file_size || type_size * count > file_size - offset) {
        corrupted("directory entry " + std::to_string(e + 1) + " (tag " + std::to_string(tag) +
                  ") points past the end of the file");
      }
    }
    // First value of a SHORT, LONG or LONG8 entry, inline or not.
    auto value = [&]() -> std::uint64_t {
      if (count == 0 || (type != 3 && type != 4 && type != 16)) {
        corrupted("tag " + std::to_string(tag) + " is not an integer");
      }
      const std::uint64_t where = inline_value ? value_at : rd(value_at, off_size);
      return rd(where, static_cast<int>(type_size));
    };
    switch (tag) {
      case 256:
        width = value();
        break;
      case 257:
        height = value();
        break;
      case 258:
        bits = value();
        break;
      case 259:
        compression = value();
        break;
      case 277:
        samples = value();
        break;
      case 322:
        tile_w = value();
        break;
      case 323:
        tile_h = value();
        break;
      default:
        break;
    }
  }
  if (width == 0 || height == 0 || width > 0xffffffffu || height > 0xffffffffu) {
    corrupted("image size " + std::to_string(width) + " × " + std::to_string(height));
  }
  if (samples == 0 || samples > 4 || bits == 0 || bits > 64) {
    corrupted(std::to_string(samples) + " samples of " + std::to_string(bits) +
              " bits per pixel (OpenCV reads 1 to 4 samples of at most 64 bits)");
  }
  ImageHeader h;
  h.format = "TIFF";
  h.width = width;
  h.height = height;
  h.samples = samples;
  h.bits = bits;
  h.layout = std::to_string(bits) + "-bit, " + std::to_string(samples) + " sample" +
             (samples == 1 ? "" : "s");
  h.decoded_bytes_per_pixel = samples * ((bits + 7) / 8);
  tiffRatio(compression, h);
  if (tile_w > (1u << 16) || tile_h > (1u << 16)) {
    corrupted("tiles of " + std::to_string(tile_w) + " × " + std::to_string(tile_h) +
              " pixels (at most 65536 per side)");
  }
  h.tile_w = tile_w;
  h.tile_h = tile_h;
  return h;
}

}  // namespace

namespace io_detail {

/// Reads the header of a PNG or TIFF file (the formats loadDepthImage() and
/// loadHeightMapImage() accept; anything else is refused before a decoder
/// sees it) and refuses images the file cannot hold or that exceed the limits.
void checkImageHeader(const std::string& path, std::uintmax_t file_size, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) imageFail(what, path, "cannot open it for reading (check its permissions)");
  std::vector<unsigned char> b(static_cast<std::size_t>(std::min<std::uintmax_t>(file_size, 33)));
  in.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(b.size()));
  b.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));

  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  ImageHeader h;
  if (b.size() >= 8 && std::memcmp(b.data(), kPng, 8) == 0) {
    h = pngHeader(b, what, path);
  } else if (b.size() >= 8 &&
             ((b[0] == 'I' && b[1] == 'I' && (b[2] == 42 || b[2] == 43) && b[3] == 0) ||
              (b[0] == 'M' && b[1] == 'M' && b[2] == 0 && (b[3] == 42 || b[3] == 43)))) {
    h = tiffHeader(in, file_size, what, path);
  } else {
    imageFail(what, path,
              "cannot decode it (not a PNG/TIFF image: the file does not start with the PNG or "
              "TIFF signature)");
  }
  // Sides < 2^32, samples <= 4, bits <= 64: pixels < 2^64, a row < 2^41 bytes.
  const std::uint64_t pixels = h.width * h.height;
  const std::uint64_t row_bytes = (h.width * h.samples * h.bits + 7) / 8;
  const std::string declared = "its " + h.format + " header declares " + std::to_string(h.width) +
                               " × " + std::to_string(h.height) + " pixels (" + h.layout + ")";
  // Bytes of samples the (compressed) data in the file must expand to.
  if (h.max_ratio != 0) {
    const std::uint64_t capacity = static_cast<std::uint64_t>(file_size) * h.max_ratio;
    if (row_bytes > capacity / h.height) {
      const bool fits = row_bytes <= std::numeric_limits<std::uint64_t>::max() / h.height;
      imageFail(what, path,
                declared + " = " +
                    (fits ? std::to_string(row_bytes * h.height) : std::string("more than 2^64")) +
                    " bytes of samples, but a " + std::to_string(file_size) +
                    "-byte file holds at most " + std::to_string(capacity) + " (" + h.coding +
                    "): a corrupted header or a truncated file");
    }
  }
  if (pixels > kMaxImagePixels) {
    imageFail(what, path,
              declared + " = " + std::to_string(pixels) + " pixels, more than the limit of " +
                  std::to_string(kMaxImagePixels) + " pixels (8192 × 8192) of this loader");
  }
  // pixels <= 2^26 from here on: no overflow below.
  const std::uint64_t decoded = pixels * h.decoded_bytes_per_pixel;
  if (decoded > kMaxImageBytes) {
    imageFail(what, path,
              declared + ", which decode to " + std::to_string(decoded) +
                  " bytes, more than the limit of " + std::to_string(kMaxImageBytes) +
                  " bytes (512 MiB) of this loader");
  }
  // A tile is decoded into a buffer of its own: bound it like the image.
  const std::uint64_t tile_bytes = h.tile_w * h.tile_h * h.decoded_bytes_per_pixel;
  if (tile_bytes > std::max<std::uint64_t>(decoded, std::uint64_t{1} << 24)) {
    imageFail(what, path,
              "cannot decode it (its TIFF header declares tiles of " + std::to_string(h.tile_w) +
                  " × " + std::to_string(h.tile_h) + " pixels for a " + std::to_string(h.width) +
                  " × " + std::to_string(h.height) + " image: a corrupted file)");
  }
}

}  // namespace io_detail
}  // namespace graspability
