/// @file io/intrinsics.cpp
/// @brief Camera intrinsics: "fx,fy,cx,cy", gqcnn .intr JSON files and 3x3
///        camera-matrix text files (parseIntrinsics, checkIntrinsicsSize).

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
// Intrinsics

const char* const kIntrinsicsForms =
    "expected \"fx,fy,cx,cy\" (4 numbers, pixels), a gqcnn .intr JSON file "
    "(_fx _fy _cx _cy) or a text file with a 3x3 camera matrix";

}  // namespace

namespace io_detail {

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

}  // namespace io_detail

namespace {

using io_detail::parseNumberList;

void validateIntrinsics(const Intrinsics& k, const std::string& source) {
  auto bad = [&](const std::string& what, double v) {
    throw std::runtime_error("intrinsics " + source + ": " + what + " = " +
                             io_detail::formatNumber(v) +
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
    throw std::runtime_error("intrinsics file " + source +
                             ": _skew = " + io_detail::formatNumber(j["_skew"].get<double>()) +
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
      throw std::runtime_error("intrinsics " + source +
                               ": skew K[0][1] = " + io_detail::formatNumber(v[1]) +
                               " is not supported (only zero skew)");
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

}  // namespace

// ---------------------------------------------------------------------------

Intrinsics parseIntrinsics(const std::string& text_or_path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool is_file = !text_or_path.empty() && fs::is_regular_file(text_or_path, ec);
  Intrinsics k;
  if (!is_file && !text_or_path.empty() && fs::exists(text_or_path, ec)) {
    throw std::runtime_error(
        "intrinsics file " + quoted(text_or_path) +
        (fs::is_directory(text_or_path, ec) ? " is a directory" : " is not a regular file") + "; " +
        kIntrinsicsForms);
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
    const bool looks_like_path =
        text_or_path.find('/') != std::string::npos || text_or_path.find('.') != std::string::npos;
    if (looks_like_path && (numbers.empty() || numbers.size() == 1)) {
      throw std::runtime_error("intrinsics file " + quoted(text_or_path) + " does not exist; " +
                               kIntrinsicsForms);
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

}  // namespace graspability
