/// @file io_depth.cpp
/// @brief Depth images (PNG/TIFF via OpenCV, NumPy .npy by a bounded parser),
///        intrinsics, back-projection, bin height-map images and loadCloud().

#include <graspability/io.h>

#include "io_util.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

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

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::string formatNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// ---------------------------------------------------------------------------
// Intrinsics

const char* const kIntrinsicsForms =
    "expected \"fx,fy,cx,cy\" (4 numbers, pixels), a gqcnn .intr JSON file "
    "(_fx _fy _cx _cy) or a text file with a 3x3 camera matrix";

/// Splits text on commas and blanks and parses every token as a double;
/// false if a token is not a number.
bool parseNumberList(const std::string& text, std::vector<double>& out) {
  out.clear();
  std::string normalised = text;
  std::replace(normalised.begin(), normalised.end(), ',', ' ');
  std::istringstream in(normalised);
  in.imbue(std::locale::classic());
  for (std::string tok; in >> tok;) {
    std::istringstream t(tok);
    t.imbue(std::locale::classic());
    double v = 0;
    t >> v;
    if (t.fail() || !t.eof()) return false;
    out.push_back(v);
  }
  return true;
}

void validateIntrinsics(const Intrinsics& k, const std::string& source) {
  auto bad = [&](const std::string& what, double v) {
    throw std::runtime_error("intrinsics " + source + ": " + what + " = " + formatNumber(v) +
                             " is invalid (fx, fy must be finite and > 0, cx, cy finite)");
  };
  if (!std::isfinite(k.fx) || k.fx <= 0) bad("fx", k.fx);
  if (!std::isfinite(k.fy) || k.fy <= 0) bad("fy", k.fy);
  if (!std::isfinite(k.cx)) bad("cx", k.cx);
  if (!std::isfinite(k.cy)) bad("cy", k.cy);
  if (k.width < 0 || k.height < 0) {
    throw std::runtime_error("intrinsics " + source + ": negative image size " +
                             std::to_string(k.width) + "x" + std::to_string(k.height));
  }
}

Intrinsics intrinsicsFromJson(const std::string& text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error("intrinsics file " + source + " is not valid JSON: " + e.what());
  }
  if (!j.is_object()) {
    throw std::runtime_error("intrinsics file " + source + ": JSON is not an object; " +
                             kIntrinsicsForms);
  }
  auto number = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_number()) {
      throw std::runtime_error("intrinsics file " + source + ": key '" + key +
                               "' is missing or not a number (a gqcnn .intr file has "
                               "_fx, _fy, _cx, _cy, _width, _height)");
    }
    return j[key].get<double>();
  };
  Intrinsics k;
  k.fx = number("_fx");
  k.fy = number("_fy");
  k.cx = number("_cx");
  k.cy = number("_cy");
  if (j.contains("_skew") && j["_skew"].is_number() && j["_skew"].get<double>() != 0.0) {
    throw std::runtime_error("intrinsics file " + source + ": _skew = " +
                             formatNumber(j["_skew"].get<double>()) +
                             " is not supported (only zero skew)");
  }
  for (const char* key : {"_width", "_height"}) {
    if (!j.contains(key)) continue;
    const auto& v = j[key];
    if (!v.is_number_integer() || v.get<long long>() <= 0 || v.get<long long>() > 1 << 20) {
      throw std::runtime_error("intrinsics file " + source + ": '" + key +
                               "' must be a positive integer number of pixels");
    }
    (std::strcmp(key, "_width") == 0 ? k.width : k.height) = v.get<int>();
  }
  return k;
}

Intrinsics intrinsicsFromNumbers(const std::vector<double>& v, const std::string& source) {
  Intrinsics k;
  if (v.size() == 4) {
    k.fx = v[0];
    k.fy = v[1];
    k.cx = v[2];
    k.cy = v[3];
    return k;
  }
  if (v.size() == 9) {
    // K = [fx s cx; 0 fy cy; 0 0 1], row-major.
    const double tol = 1e-6 * std::max(1.0, std::abs(v[0]));
    if (std::abs(v[3]) > tol || std::abs(v[6]) > tol || std::abs(v[7]) > tol ||
        std::abs(v[8] - 1.0) > 1e-6) {
      throw std::runtime_error("intrinsics " + source +
                               ": the 3x3 matrix is not a camera matrix "
                               "[fx 0 cx; 0 fy cy; 0 0 1] (check the row order)");
    }
    if (std::abs(v[1]) > tol) {
      throw std::runtime_error("intrinsics " + source + ": skew K[0][1] = " +
                               formatNumber(v[1]) + " is not supported (only zero skew)");
    }
    k.fx = v[0];
    k.fy = v[4];
    k.cx = v[2];
    k.cy = v[5];
    return k;
  }
  throw std::runtime_error("intrinsics " + source + ": found " + std::to_string(v.size()) +
                           " numbers; " + kIntrinsicsForms);
}

// ---------------------------------------------------------------------------
// NumPy .npy

struct NpyHeader {
  char kind = 0;          ///< 'f' or 'u'
  int item_size = 0;      ///< bytes
  bool swap = false;      ///< data byte order differs from the host's
  int rows = 0, cols = 0;
  std::uint64_t data_offset = 0;
};

bool hostIsLittleEndian() {
  const std::uint16_t one = 1;
  unsigned char first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

/// Minimal parser of the Python dict literal numpy writes in the header, e.g.
/// {'descr': '<f4', 'fortran_order': False, 'shape': (386, 516, 1), }
class NpyDictParser {
 public:
  NpyDictParser(const std::string& text, const std::string& path) : s_(text), path_(path) {}

  void parse(std::string& descr, bool& fortran, std::vector<std::uint64_t>& shape) {
    bool have_descr = false, have_fortran = false, have_shape = false;
    skipSpace();
    expect('{');
    while (true) {
      skipSpace();
      if (peek() == '}') break;
      const std::string key = parseString();
      skipSpace();
      expect(':');
      skipSpace();
      if (key == "descr") {
        if (peek() != '\'' && peek() != '"') {
          fail("'descr' is not a simple type string (structured arrays are not depth images)");
        }
        descr = parseString();
        have_descr = true;
      } else if (key == "fortran_order") {
        fortran = parseBool();
        have_fortran = true;
      } else if (key == "shape") {
        shape = parseTuple();
        have_shape = true;
      } else {
        fail("unknown header key '" + key + "'");
      }
      skipSpace();
      if (peek() == ',') {
        ++i_;
        continue;
      }
      if (peek() == '}') break;
      fail("expected ',' or '}' in the header dictionary");
    }
    if (!have_descr || !have_fortran || !have_shape) {
      fail("the header dictionary lacks 'descr', 'fortran_order' or 'shape'");
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("NumPy file " + quoted(path_) + ": " + what +
                             " (corrupted header or not written by numpy.save)");
  }
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void skipSpace() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "' in the header dictionary");
    ++i_;
  }
  std::string parseString() {
    const char q = peek();
    if (q != '\'' && q != '"') fail("expected a quoted key or string in the header");
    ++i_;
    const std::size_t end = s_.find(q, i_);
    if (end == std::string::npos || end - i_ > 64) fail("unterminated or overlong string");
    std::string out = s_.substr(i_, end - i_);
    i_ = end + 1;
    return out;
  }
  bool parseBool() {
    if (s_.compare(i_, 4, "True") == 0) {
      i_ += 4;
      return true;
    }
    if (s_.compare(i_, 5, "False") == 0) {
      i_ += 5;
      return false;
    }
    fail("'fortran_order' is not True or False");
  }
  std::vector<std::uint64_t> parseTuple() {
    expect('(');
    std::vector<std::uint64_t> out;
    while (true) {
      skipSpace();
      if (peek() == ')') {
        ++i_;
        break;
      }
      if (!std::isdigit(static_cast<unsigned char>(peek()))) fail("'shape' holds a non-integer");
      std::uint64_t v = 0;
      while (std::isdigit(static_cast<unsigned char>(peek()))) {
        if (v > (std::numeric_limits<std::uint64_t>::max() - 9) / 10) {
          fail("'shape' has an absurdly large dimension");
        }
        v = v * 10 + static_cast<std::uint64_t>(peek() - '0');
        ++i_;
      }
      if (peek() == 'L') ++i_;  // Python 2 long
      out.push_back(v);
      if (out.size() > 8) fail("'shape' has more than 8 dimensions");
      skipSpace();
      if (peek() == ',') {
        ++i_;
        continue;
      }
      if (peek() == ')') {
        ++i_;
        break;
      }
      fail("expected ',' or ')' in 'shape'");
    }
    return out;
  }

  const std::string& s_;
  const std::string& path_;
  std::size_t i_ = 0;
};

NpyHeader readNpyHeader(std::ifstream& in, const std::string& path, std::uintmax_t file_size) {
  auto fail = [&](const std::string& what) -> void {
    throw std::runtime_error("NumPy file " + quoted(path) + ": " + what);
  };
  unsigned char pre[12] = {};
  const std::size_t pre_len = static_cast<std::size_t>(std::min<std::uintmax_t>(file_size, 12));
  in.read(reinterpret_cast<char*>(pre), static_cast<std::streamsize>(pre_len));
  static const unsigned char kMagic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};
  if (pre_len < 10 || std::memcmp(pre, kMagic, 6) != 0) {
    fail("not a .npy file (no \\x93NUMPY magic at the start)");
  }
  const int major = pre[6];
  std::uint64_t header_len = 0, preamble = 0;
  if (major == 1) {
    header_len = static_cast<std::uint64_t>(pre[8]) | (static_cast<std::uint64_t>(pre[9]) << 8);
    preamble = 10;
  } else if (major == 2 || major == 3) {
    if (pre_len < 12) fail("truncated: the file ends inside the header length");
    header_len = static_cast<std::uint64_t>(pre[8]) | (static_cast<std::uint64_t>(pre[9]) << 8) |
                 (static_cast<std::uint64_t>(pre[10]) << 16) |
                 (static_cast<std::uint64_t>(pre[11]) << 24);
    preamble = 12;
  } else {
    fail("unsupported format version " + std::to_string(major) + "." + std::to_string(pre[7]) +
         " (versions 1, 2 and 3 are read)");
  }
  constexpr std::uint64_t kMaxHeader = 1 << 16;
  if (header_len == 0 || header_len > kMaxHeader) {
    fail("header length " + std::to_string(header_len) + " is outside [1, 65536] (corrupted file)");
  }
  if (preamble + header_len > file_size) {
    fail("truncated: the header needs " + std::to_string(preamble + header_len) +
         " bytes but the file has " + std::to_string(file_size));
  }
  std::string dict(static_cast<std::size_t>(header_len), '\0');
  in.seekg(static_cast<std::streamoff>(preamble));
  in.read(dict.data(), static_cast<std::streamsize>(header_len));
  if (!in) fail("cannot read the header");

  std::string descr;
  bool fortran = false;
  std::vector<std::uint64_t> shape;
  NpyDictParser(dict, path).parse(descr, fortran, shape);

  NpyHeader h;
  h.data_offset = preamble + header_len;
  // descr: byte order ('<', '>', '=', '|') + kind + size.
  std::string code = descr;
  char order = '=';
  if (!code.empty() && std::string("<>=|").find(code[0]) != std::string::npos) {
    order = code[0];
    code = code.substr(1);
  }
  if (code == "f4" || code == "f8" || code == "u2") {
    h.kind = code[0];
    h.item_size = code[1] - '0';
  } else {
    fail("dtype '" + descr +
         "' is not a depth type (float32 '<f4', float64 '<f8' or uint16 '<u2' are read)");
  }
  const bool data_little = order == '<' || ((order == '=' || order == '|') && hostIsLittleEndian());
  h.swap = data_little != hostIsLittleEndian();
  if (fortran) {
    fail("Fortran-ordered arrays are not supported (save a C-ordered array: "
         "np.save(f, np.ascontiguousarray(a)))");
  }
  const bool shape_ok =
      (shape.size() == 2) || (shape.size() == 3 && shape[2] == 1);
  if (!shape_ok) {
    std::string s = "(";
    for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
    s += ")";
    fail("shape " + s + " is not an image: a depth image has shape (H, W) or (H, W, 1)");
  }
  constexpr std::uint64_t kMaxSide = 1 << 16;
  if (shape[0] == 0 || shape[1] == 0 || shape[0] > kMaxSide || shape[1] > kMaxSide) {
    fail("image size " + std::to_string(shape[0]) + " x " + std::to_string(shape[1]) +
         " is outside [1, 65536] per side");
  }
  h.rows = static_cast<int>(shape[0]);
  h.cols = static_cast<int>(shape[1]);
  const std::uint64_t needed = shape[0] * shape[1] * static_cast<std::uint64_t>(h.item_size);
  const std::uint64_t available = file_size - h.data_offset;
  if (available < needed) {
    fail("truncated: shape " + std::to_string(h.rows) + " x " + std::to_string(h.cols) + " of '" +
         descr + "' needs " + std::to_string(needed) + " bytes of data but only " +
         std::to_string(available) + " follow the header (the file was cut off)");
  }
  if (available > needed) {
    fail("has " + std::to_string(available - needed) +
         " bytes after the array data (not a single array written by numpy.save)");
  }
  return h;
}

/// Reads a .npy depth array as CV_32F (raw values, not yet scaled).
cv::Mat readNpy(const std::string& path, std::uintmax_t file_size, char& kind) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open NumPy file " + quoted(path));
  const NpyHeader h = readNpyHeader(in, path, file_size);
  kind = h.kind;
  const std::size_t count = static_cast<std::size_t>(h.rows) * static_cast<std::size_t>(h.cols);
  std::vector<unsigned char> raw(count * static_cast<std::size_t>(h.item_size));
  in.seekg(static_cast<std::streamoff>(h.data_offset));
  in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(raw.size()));
  if (!in) throw std::runtime_error("NumPy file " + quoted(path) + ": cannot read the array data");
  if (h.swap) {
    for (std::size_t i = 0; i < count; ++i) {
      std::reverse(raw.begin() + static_cast<std::ptrdiff_t>(i * h.item_size),
                   raw.begin() + static_cast<std::ptrdiff_t>((i + 1) * h.item_size));
    }
  }
  cv::Mat out(h.rows, h.cols, CV_32F);
  float* dst = out.ptr<float>();
  for (std::size_t i = 0; i < count; ++i) {
    const unsigned char* src = raw.data() + i * static_cast<std::size_t>(h.item_size);
    if (h.kind == 'f' && h.item_size == 4) {
      float v;
      std::memcpy(&v, src, 4);
      dst[i] = v;
    } else if (h.kind == 'f') {
      double v;
      std::memcpy(&v, src, 8);
      dst[i] = static_cast<float>(v);
    } else {
      std::uint16_t v;
      std::memcpy(&v, src, 2);
      dst[i] = static_cast<float>(v);
    }
  }
  return out;
}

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
  std::string format;            ///< "PNG" or "TIFF"
  std::uint64_t width = 0, height = 0;
  std::uint64_t samples = 1;     ///< samples per pixel in the file
  std::uint64_t bits = 8;        ///< bits per sample in the file
  std::uint64_t decoded_bytes_per_pixel = 1;  ///< what OpenCV allocates per pixel
  std::uint64_t tile_w = 0, tile_h = 0;       ///< TIFF tile size, 0 = strips
  std::string layout;            ///< e.g. "16-bit grey"
  std::uint64_t max_ratio = 0;   ///< most bytes of samples per byte of file; 0 = unknown
  std::string coding;            ///< the compression that bounds the ratio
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
    case 0: name = "grey"; h.samples = 1; depth_ok = b8 || b16 || low; break;
    case 2: name = "RGB"; h.samples = 3; depth_ok = b8 || b16; break;
    case 3: name = "palette"; h.samples = 1; depth_ok = b8 || low; break;
    case 4: name = "grey+alpha"; h.samples = 2; depth_ok = b8 || b16; break;
    case 6: name = "RGBA"; h.samples = 4; depth_ok = b8 || b16; break;
    default: break;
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
    case 1: h.max_ratio = 1; h.coding = "it is uncompressed"; break;
    case 32773: h.max_ratio = 64; h.coding = "PackBits expands at most 64:1"; break;
    case 5: h.max_ratio = 4096; h.coding = "LZW expands at most 4096:1"; break;
    case 8:
    case 32946: h.max_ratio = kDeflateMaxRatio; h.coding = "deflate expands at most 1032:1"; break;
    default: h.max_ratio = 0; break;
  }
}

ImageHeader tiffHeader(std::ifstream& in, std::uintmax_t file_size, const std::string& what,
                       const std::string& path) {
  auto corrupted = [&](const std::string& why) {
    imageFail(what, path, "cannot decode it (TIFF header: " + why + "; a truncated or corrupted file)");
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
  static const std::uint64_t kTypeSize[] = {0, 1, 1, 2, 4, 8, 1, 1, 2, 4, 8, 4, 8, 4, 0, 0, 8, 8, 8};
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
      case 256: width = value(); break;
      case 257: height = value(); break;
      case 258: bits = value(); break;
      case 259: compression = value(); break;
      case 277: samples = value(); break;
      case 322: tile_w = value(); break;
      case 323: tile_h = value(); break;
      default: break;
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
  } else if (b.size() >= 8 && ((b[0] == 'I' && b[1] == 'I' && (b[2] == 42 || b[2] == 43) && b[3] == 0) ||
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

/// checkImageHeader(), then cv::imread.
cv::Mat readImage(const std::string& path, std::uintmax_t file_size, const std::string& what) {
  checkImageHeader(path, file_size, what);
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(what + " " + quoted(path) + ": OpenCV cannot read it: " + e.what());
  }
  if (image.empty()) {
    throw std::runtime_error(what + " " + quoted(path) +
                             ": cannot decode it (not a PNG/TIFF image, or a truncated or "
                             "corrupted file)");
  }
  return image;
}

/// Scales raw values to metres and turns 0, negative and non-finite into NaN.
void toMetres(cv::Mat& depth, double scale) {
  for (int r = 0; r < depth.rows; ++r) {
    float* row = depth.ptr<float>(r);
    for (int c = 0; c < depth.cols; ++c) {
      const double v = static_cast<double>(row[c]) * scale;
      row[c] = (std::isfinite(v) && v > 0) ? static_cast<float>(v) : kNaN;
    }
  }
}

std::string typeName(const cv::Mat& m) {
  const char* depth = "unknown";
  switch (m.depth()) {
    case CV_8U: depth = "8-bit unsigned"; break;
    case CV_8S: depth = "8-bit signed"; break;
    case CV_16U: depth = "16-bit unsigned"; break;
    case CV_16S: depth = "16-bit signed"; break;
    case CV_32S: depth = "32-bit integer"; break;
    case CV_32F: depth = "32-bit float"; break;
    case CV_64F: depth = "64-bit float"; break;
    default: break;
  }
  return std::string(depth) + ", " + std::to_string(m.channels()) + " channel" +
         (m.channels() == 1 ? "" : "s");
}

void checkPositiveMm(const char* name, double value) {
  if (!std::isfinite(value) || value <= 0 || value > 1000) {
    throw std::invalid_argument(std::string("loadHeightMapImage: ") + name + " = " +
                                formatNumber(value) + " is invalid (must be finite, in (0, 1000] mm)");
  }
}

}  // namespace

// ---------------------------------------------------------------------------

Intrinsics parseIntrinsics(const std::string& text_or_path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool is_file = !text_or_path.empty() && fs::is_regular_file(text_or_path, ec);
  Intrinsics k;
  if (!is_file && !text_or_path.empty() && fs::exists(text_or_path, ec)) {
    throw std::runtime_error("intrinsics file " + quoted(text_or_path) +
                             (fs::is_directory(text_or_path, ec) ? " is a directory"
                                                                 : " is not a regular file") +
                             "; " + kIntrinsicsForms);
  }
  if (is_file) {
    const std::uintmax_t size = io_detail::checkInputFile(text_or_path, "intrinsics");
    const std::string source = "file " + quoted(text_or_path);
    if (size > (1 << 20)) {
      throw std::runtime_error("intrinsics " + source + " is " + std::to_string(size) +
                               " bytes, more than the 1 MiB an intrinsics file may have; " +
                               kIntrinsicsForms);
    }
    std::ifstream in(text_or_path, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t first = text.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && text[first] == '{') {
      k = intrinsicsFromJson(text, quoted(text_or_path));
    } else {
      std::vector<double> numbers;
      if (!parseNumberList(text, numbers)) {
        throw std::runtime_error("intrinsics " + source + " holds text that is not a number; " +
                                 kIntrinsicsForms);
      }
      k = intrinsicsFromNumbers(numbers, source);
    }
    validateIntrinsics(k, source);
    return k;
  }
  std::vector<double> numbers;
  if (!parseNumberList(text_or_path, numbers) || numbers.size() != 4) {
    const bool looks_like_path = text_or_path.find('/') != std::string::npos ||
                                 text_or_path.find('.') != std::string::npos;
    if (looks_like_path && (numbers.empty() || numbers.size() == 1)) {
      throw std::runtime_error("intrinsics file " + quoted(text_or_path) +
                               " does not exist; " + kIntrinsicsForms);
    }
    throw std::runtime_error("intrinsics " + quoted(text_or_path) + ": " + kIntrinsicsForms);
  }
  k = intrinsicsFromNumbers(numbers, quoted(text_or_path));
  validateIntrinsics(k, quoted(text_or_path));
  return k;
}

void checkIntrinsicsSize(const Intrinsics& intrinsics, int cols, int rows,
                         const std::string& source) {
  if ((intrinsics.width > 0 && intrinsics.width != cols) ||
      (intrinsics.height > 0 && intrinsics.height != rows)) {
    throw std::runtime_error(
        "depth image " + quoted(source) + " is " + std::to_string(cols) + "x" +
        std::to_string(rows) + " pixels but the intrinsics are for " +
        std::to_string(intrinsics.width) + "x" + std::to_string(intrinsics.height) +
        " (use the intrinsics of this camera and resolution, or scale fx, fy, cx, cy)");
  }
}

cv::Mat loadDepthImage(const std::string& path, double depth_scale_m_per_unit) {
  const std::uintmax_t file_size = io_detail::checkInputFile(path, "depth image");
  const bool scale_given = std::isfinite(depth_scale_m_per_unit) && depth_scale_m_per_unit > 0;
  if (!std::isfinite(depth_scale_m_per_unit)) {
    throw std::runtime_error("depth image " + quoted(path) + ": depth scale " +
                             formatNumber(depth_scale_m_per_unit) + " m per unit is not finite");
  }
  cv::Mat depth;
  double scale = 1.0;
  if (io_detail::lowerExtension(path) == ".npy") {
    char kind = 0;
    depth = readNpy(path, file_size, kind);
    scale = scale_given ? depth_scale_m_per_unit : (kind == 'u' ? 0.001 : 1.0);
  } else {
    const cv::Mat image = readImage(path, file_size, "depth image");
    if (image.channels() != 1) {
      throw std::runtime_error("depth image " + quoted(path) + " is a " + typeName(image) +
                               " image: a colour image, not a depth image (depth images have "
                               "one 16-bit or float channel)");
    }
    switch (image.depth()) {
      case CV_16U:
        image.convertTo(depth, CV_32F);
        scale = scale_given ? depth_scale_m_per_unit : 0.001;
        break;
      case CV_32F:
      case CV_64F:
        image.convertTo(depth, CV_32F);
        scale = scale_given ? depth_scale_m_per_unit : 1.0;
        break;
      case CV_8U:
        throw std::runtime_error(
            "depth image " + quoted(path) +
            " is an 8-bit image, not a depth image (depth images are 16-bit or float). If it is "
            "a bin height-map image, give --heightmap --pixel-mm P --height-step-mm H");
      default:
        throw std::runtime_error("depth image " + quoted(path) + " has pixel type " +
                                 typeName(image) +
                                 ", which is not a depth format (16-bit unsigned or float)");
    }
  }
  toMetres(depth, scale);
  if (cv::countNonZero(depth == depth) == 0) {  // NaN != NaN
    throw std::runtime_error("depth image " + quoted(path) +
                             " has no valid depth pixel (all 0 or non-finite)");
  }
  return depth;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr depthToCloud(const cv::Mat& depth_m,
                                                 const Intrinsics& intrinsics) {
  const Intrinsics& k = intrinsics;
  auto bad = [](const std::string& what, double v) {
    throw std::invalid_argument("depthToCloud: " + what + " = " + formatNumber(v) +
                                " is invalid (fx, fy must be finite and > 0, cx, cy finite)");
  };
  if (!std::isfinite(k.fx) || k.fx <= 0) bad("fx", k.fx);
  if (!std::isfinite(k.fy) || k.fy <= 0) bad("fy", k.fy);
  if (!std::isfinite(k.cx)) bad("cx", k.cx);
  if (!std::isfinite(k.cy)) bad("cy", k.cy);
  if (depth_m.empty() || depth_m.type() != CV_32FC1) {
    throw std::invalid_argument("depthToCloud: the depth image must be a non-empty CV_32FC1 "
                                "image in metres");
  }
  if ((k.width > 0 && k.width != depth_m.cols) || (k.height > 0 && k.height != depth_m.rows)) {
    throw std::invalid_argument("depthToCloud: the depth image is " +
                                std::to_string(depth_m.cols) + "x" + std::to_string(depth_m.rows) +
                                " but the intrinsics are for " + std::to_string(k.width) + "x" +
                                std::to_string(k.height));
  }
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(
      static_cast<std::uint32_t>(depth_m.cols), static_cast<std::uint32_t>(depth_m.rows));
  bool dense = true;
  for (int v = 0; v < depth_m.rows; ++v) {
    const float* row = depth_m.ptr<float>(v);
    for (int u = 0; u < depth_m.cols; ++u) {
      // Row-major index: at(u, v) refuses 1-row clouds (PCL calls them unorganized).
      pcl::PointXYZ& p = (*cloud)[static_cast<std::size_t>(v) * static_cast<std::size_t>(depth_m.cols) +
                                  static_cast<std::size_t>(u)];
      const float z = row[u];
      if (!std::isfinite(z) || z <= 0) {
        p.x = p.y = p.z = kNaN;
        dense = false;
        continue;
      }
      p.x = static_cast<float>((u - k.cx) * z / k.fx);
      p.y = static_cast<float>((v - k.cy) * z / k.fy);
      p.z = z;
    }
  }
  cloud->is_dense = dense;
  return cloud;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr loadHeightMapImage(const std::string& path, double pixel_mm,
                                                       double height_step_mm,
                                                       bool zero_is_unknown) {
  checkPositiveMm("pixel_mm", pixel_mm);
  checkPositiveMm("height_step_mm", height_step_mm);
  const std::uintmax_t file_size = io_detail::checkInputFile(path, "height-map image");
  const cv::Mat image = readImage(path, file_size, "height-map image");
  if (image.depth() != CV_8U && image.depth() != CV_16U) {
    throw std::runtime_error("height-map image " + quoted(path) + " is a " + typeName(image) +
                             " image; height-map images are 8- or 16-bit (for a depth image "
                             "give --intrinsics instead of --heightmap)");
  }
  cv::Mat grey;
  if (image.channels() == 1) {
    grey = image;
  } else if (image.channels() == 3) {
    std::vector<cv::Mat> ch;
    cv::split(image, ch);
    if (cv::countNonZero(ch[0] != ch[1]) != 0 || cv::countNonZero(ch[0] != ch[2]) != 0) {
      throw std::runtime_error("height-map image " + quoted(path) +
                               " is a colour image (its 3 channels differ), not a grey height "
                               "map (convert it to one grey channel first)");
    }
    grey = ch[0];
  } else {
    throw std::runtime_error("height-map image " + quoted(path) + " has " +
                             std::to_string(image.channels()) +
                             " channels; height-map images have 1 (or 3 identical) channels");
  }
  const double max_value = image.depth() == CV_8U ? 255.0 : 65535.0;
  cv::Mat values;
  grey.convertTo(values, CV_64F);

  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(
      static_cast<std::uint32_t>(values.cols), static_cast<std::uint32_t>(values.rows));
  bool dense = true;
  int known = 0;
  for (int r = 0; r < values.rows; ++r) {
    const double* row = values.ptr<double>(r);
    for (int c = 0; c < values.cols; ++c) {
      pcl::PointXYZ& p = (*cloud)[static_cast<std::size_t>(r) * static_cast<std::size_t>(values.cols) +
                                  static_cast<std::size_t>(c)];
      if (zero_is_unknown && row[c] == 0.0) {
        p.x = p.y = p.z = kNaN;
        dense = false;
        continue;
      }
      const double height_mm = row[c] * height_step_mm;
      p.x = static_cast<float>(c * pixel_mm / 1000.0);
      p.y = static_cast<float>(r * pixel_mm / 1000.0);
      p.z = static_cast<float>((max_value * height_step_mm - height_mm) / 1000.0 +
                               kHeightMapStandoff_m);
      ++known;
    }
  }
  if (known == 0) {
    throw std::runtime_error("height-map image " + quoted(path) +
                             " has no known pixel (all 0 with zero-is-unknown)");
  }
  cloud->is_dense = dense;
  return cloud;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr loadCloud(const std::string& path, const InputOptions& opts) {
  io_detail::checkInputFile(path, "input");
  const std::string ext = io_detail::lowerExtension(path);
  if (ext == ".pcd") {
    if (opts.heightmap) {
      throw std::runtime_error("input " + quoted(path) +
                               " is a PCD point cloud: --heightmap applies to height-map images "
                               "(.png, .tif) only; drop --heightmap");
    }
    return loadPcd(path);
  }
  const bool image = ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".npy";
  if (!image) {
    throw std::runtime_error("input " + quoted(path) + ": unsupported file type '" + ext +
                             "' (give a .pcd point cloud, a depth image .png/.tif/.tiff/.npy "
                             "with --intrinsics, or a height-map image with --heightmap)");
  }
  if (opts.heightmap) {
    if (ext == ".npy") {
      throw std::runtime_error("input " + quoted(path) +
                               ": --heightmap reads 8/16-bit .png/.tif images, not .npy arrays "
                               "(for a depth array drop --heightmap and give --intrinsics)");
    }
    if (!(opts.pixel_mm > 0) || !(opts.height_step_mm > 0)) {
      throw std::runtime_error("height-map image " + quoted(path) +
                               " needs --pixel-mm P and --height-step-mm H (both > 0)");
    }
    try {
      return loadHeightMapImage(path, opts.pixel_mm, opts.height_step_mm, opts.zero_is_unknown);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error("height-map image " + quoted(path) + ": " + e.what());
    }
  }
  const cv::Mat depth = loadDepthImage(path, opts.depth_scale_m_per_unit);
  if (!opts.intrinsics) {
    throw std::runtime_error("depth image " + quoted(path) +
                             " needs --intrinsics fx,fy,cx,cy (or an intrinsics file: gqcnn "
                             ".intr JSON or a 3x3 matrix)");
  }
  checkIntrinsicsSize(*opts.intrinsics, depth.cols, depth.rows, path);
  try {
    return depthToCloud(depth, *opts.intrinsics);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("depth image " + quoted(path) + ": " + e.what());
  }
}

}  // namespace graspability
