/// @file io/npy.cpp
/// @brief NumPy .npy depth arrays by a bounded parser (io_detail::readNpy).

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
// NumPy .npy

struct NpyHeader {
  char kind = 0;      ///< 'f' or 'u'
  int item_size = 0;  ///< bytes
  bool swap = false;  ///< data byte order differs from the host's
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
    fail(
        "Fortran-ordered arrays are not supported (save a C-ordered array: "
        "np.save(f, np.ascontiguousarray(a)))");
  }
  const bool shape_ok = (shape.size() == 2) || (shape.size() == 3 && shape[2] == 1);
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

}  // namespace

namespace io_detail {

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

}  // namespace io_detail
}  // namespace graspability
