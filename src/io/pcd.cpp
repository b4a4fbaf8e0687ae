/// @file io/pcd.cpp
/// @brief loadPcd(): PCD files validated before PCL reads them, plus the
///        shared file helpers of io_util.h.

#include <graspability/io/io.h>

#include <graspability/io/atomic_file.h>

#include "io/io_util.h"
#include "io/pcl_io_codecs.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <locale>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace graspability {
namespace io_detail {

std::uintmax_t checkInputFile(const std::string& path, const std::string& what) {
  namespace fs = std::filesystem;
  if (path.empty()) throw std::runtime_error("no " + what + " file name given");
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) {
    throw std::runtime_error(what + " file " + quoted(path) +
                             " does not exist (check the path and the working directory)");
  }
  if (fs::is_directory(status)) {
    throw std::runtime_error(what + " file " + quoted(path) + " is a directory, not a file");
  }
  if (!fs::is_regular_file(status)) {
    throw std::runtime_error(what + " file " + quoted(path) + " is not a regular file");
  }
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) {
    throw std::runtime_error("cannot read the size of " + what + " file " + quoted(path) + ": " +
                             ec.message());
  }
  if (size == 0) {
    throw std::runtime_error(what + " file " + quoted(path) +
                             " is empty (0 bytes); the capture or copy did not complete");
  }
  std::ifstream probe(path, std::ios::binary);
  if (!probe) {
    throw std::runtime_error("cannot open " + what + " file " + quoted(path) +
                             " for reading (check its permissions)");
  }
  return size;
}

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace io_detail

namespace {

using io_detail::quoted;

/// What the PCD header declares, as far as loadPcd() needs it.
struct PcdHeader {
  std::vector<std::string> fields;
  std::vector<int> sizes;
  std::vector<char> types;
  std::vector<int> counts;
  std::uint64_t width = 0, height = 0, points = 0;
  bool has_width = false, has_height = false, has_points = false;
  std::string data;                                  ///< "ascii", "binary" or "binary_compressed"
  std::uint64_t data_offset = 0;                     ///< byte offset of the body
  std::uint64_t point_step = 0;                      ///< bytes per point (binary)
  std::uint64_t elements = 0;                        ///< values per point (ascii)
  std::size_t xyz_index[3] = {0, 0, 0};              ///< index of the x, y and z field
  Eigen::Vector4f origin = Eigen::Vector4f::Zero();  ///< VIEWPOINT tx ty tz, 0
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();  ///< VIEWPOINT qw qx qy qz
};

[[noreturn]] void fail(const std::string& path, const std::string& problem) {
  throw std::runtime_error("PCD file " + quoted(path) + ": " + problem);
}

std::uint64_t parseUnsigned(const std::string& path, const std::string& key,
                            const std::string& token) {
  std::uint64_t value = 0;
  const char* first = token.data();
  const char* last = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec != std::errc() || ptr != last) {
    fail(path, "header " + key + " value '" + token +
                   "' is not a non-negative integer (the header is corrupted)");
  }
  return value;
}

/// A file that is not a PCD never makes scanHeader() read more than this.
constexpr std::uint64_t kMaxHeaderBytes = 1 << 20;

/// The first bytes of the file, where the header is: at most kMaxHeaderBytes.
std::string readHeaderBytes(const std::string& path, std::uintmax_t file_size) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open it for reading (check its permissions)");
  std::string text(static_cast<std::size_t>(std::min<std::uintmax_t>(file_size, kMaxHeaderBytes)),
                   '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
  return text;
}

/// The values of a SIZE line (tok[0] the key): 1, 2, 4 or 8 bytes each.
void parseSizes(const std::string& path, const std::vector<std::string>& tok, PcdHeader& h) {
  h.sizes.clear();
  for (std::size_t i = 1; i < tok.size(); ++i) {
    const std::uint64_t s = parseUnsigned(path, "SIZE", tok[i]);
    if (s != 1 && s != 2 && s != 4 && s != 8) {
      fail(path, "header SIZE value " + tok[i] + " is not 1, 2, 4 or 8 bytes");
    }
    h.sizes.push_back(static_cast<int>(s));
  }
}

/// The values of a TYPE line: I, U or F each.
void parseTypes(const std::string& path, const std::vector<std::string>& tok, PcdHeader& h) {
  h.types.clear();
  for (std::size_t i = 1; i < tok.size(); ++i) {
    if (tok[i].size() != 1 || std::string("IUF").find(tok[i][0]) == std::string::npos) {
      fail(path, "header TYPE value '" + tok[i] + "' is not I, U or F");
    }
    h.types.push_back(tok[i][0]);
  }
}

/// The values of a COUNT line: 1 to 2^20 each.
void parseCounts(const std::string& path, const std::vector<std::string>& tok, PcdHeader& h) {
  h.counts.clear();
  for (std::size_t i = 1; i < tok.size(); ++i) {
    const std::uint64_t c = parseUnsigned(path, "COUNT", tok[i]);
    if (c < 1 || c > (1u << 20)) {
      fail(path, "header COUNT value " + tok[i] + " is outside [1, 1048576]");
    }
    h.counts.push_back(static_cast<int>(c));
  }
}

/// A WIDTH, HEIGHT or POINTS line (tok[0] the key, line `line_no`): one value
/// below 2^32.
void parseDimension(const std::string& path, const std::vector<std::string>& tok, int line_no,
                    PcdHeader& h) {
  const std::string& key = tok[0];
  if (tok.size() - 1 != 1) {
    fail(path, "header " + key + " needs exactly one value (line " + std::to_string(line_no) + ")");
  }
  const std::uint64_t v = parseUnsigned(path, key, tok[1]);
  if (v > std::numeric_limits<std::uint32_t>::max()) {
    fail(path, "header " + key + " " + tok[1] + " is larger than a PCD can hold (2^32 - 1)");
  }
  if (key == "WIDTH") {
    h.width = v;
    h.has_width = true;
  }
  if (key == "HEIGHT") {
    h.height = v;
    h.has_height = true;
  }
  if (key == "POINTS") {
    h.points = v;
    h.has_points = true;
  }
}

/// A VIEWPOINT line: tx ty tz qw qx qy qz, finite numbers within float range.
void parseViewpoint(const std::string& path, const std::vector<std::string>& tok, PcdHeader& h) {
  if (tok.size() - 1 != 7) fail(path, "header VIEWPOINT needs 7 values (tx ty tz qw qx qy qz)");
  float v[7];
  for (std::size_t i = 0; i < 7; ++i) {
    // As PCL reads it (classic locale), but the whole token must be a
    // finite number (an underflow reads as 0, an overflow is refused).
    std::istringstream value(tok[i + 1]);
    value.imbue(std::locale::classic());
    double d = 0;
    value >> d;
    if (value.fail() || value.peek() != std::char_traits<char>::eof() || !std::isfinite(d) ||
        std::abs(d) > std::numeric_limits<float>::max()) {
      fail(path, "header VIEWPOINT value '" + tok[i + 1] +
                     "' is not a finite number (VIEWPOINT tx ty tz qw qx qy qz)");
    }
    v[i] = static_cast<float>(d);
  }
  h.origin = Eigen::Vector4f(v[0], v[1], v[2], 0.0f);
  h.orientation = Eigen::Quaternionf(v[3], v[4], v[5], v[6]);
}

/// A DATA line: ascii, binary or binary_compressed.
void parseData(const std::string& path, const std::vector<std::string>& tok, PcdHeader& h) {
  if (tok.size() - 1 != 1) {
    fail(path, "header DATA needs one value (ascii, binary or binary_compressed)");
  }
  h.data = tok[1];
  if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed") {
    fail(path, "header DATA '" + h.data + "' is not ascii, binary or binary_compressed");
  }
}

/// One header line `line` (number `line_no`, its tokens `tok`, tok[0] the key)
/// into `h`. Returns true for the DATA line, the header's last.
bool parseHeaderLine(const std::string& path, const std::string& line, int line_no,
                     const std::vector<std::string>& tok, PcdHeader& h) {
  const std::string& key = tok[0];
  if (key == "VERSION") {
    return false;
  } else if (key == "FIELDS" || key == "COLUMNS") {
    h.fields.assign(tok.begin() + 1, tok.end());
  } else if (key == "SIZE") {
    parseSizes(path, tok, h);
  } else if (key == "TYPE") {
    parseTypes(path, tok, h);
  } else if (key == "COUNT") {
    parseCounts(path, tok, h);
  } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
    parseDimension(path, tok, line_no, h);
  } else if (key == "VIEWPOINT") {
    parseViewpoint(path, tok, h);
  } else if (key == "DATA") {
    parseData(path, tok, h);
    return true;
  } else {
    std::string shown = line.substr(0, 40);
    for (char& c : shown) {
      if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
    }
    fail(path, "unexpected header line " + std::to_string(line_no) + " '" + shown +
                   "': this is not a PCD file (expected VERSION, FIELDS, SIZE, TYPE, COUNT, "
                   "WIDTH, HEIGHT, VIEWPOINT, POINTS, DATA)");
  }
  return false;
}

/// The field table: one SIZE, TYPE and COUNT (COUNT 1 when the header has no
/// COUNT line) per field, each name once, x, y and z single floats; sets
/// h.xyz_index, h.point_step and h.elements.
void checkFieldTable(const std::string& path, PcdHeader& h) {
  if (h.fields.empty()) fail(path, "header has no FIELDS line");
  if (h.sizes.size() != h.fields.size()) {
    fail(path, "header SIZE has " + std::to_string(h.sizes.size()) + " entries for " +
                   std::to_string(h.fields.size()) + " FIELDS");
  }
  if (h.types.size() != h.fields.size()) {
    fail(path, "header TYPE has " + std::to_string(h.types.size()) + " entries for " +
                   std::to_string(h.fields.size()) + " FIELDS");
  }
  if (h.counts.empty()) h.counts.assign(h.fields.size(), 1);
  if (h.counts.size() != h.fields.size()) {
    fail(path, "header COUNT has " + std::to_string(h.counts.size()) + " entries for " +
                   std::to_string(h.fields.size()) + " FIELDS");
  }
  // A repeated field name would be ambiguous (which 'x' holds the coordinate?);
  // "_" is PCL's padding name and may repeat.
  {
    std::map<std::string, std::size_t> first_of;
    for (std::size_t i = 0; i < h.fields.size(); ++i) {
      if (h.fields[i] == "_") continue;
      const auto [it, inserted] = first_of.emplace(h.fields[i], i);
      if (!inserted) {
        fail(path, "header FIELDS names '" + h.fields[i] + "' twice (fields " +
                       std::to_string(it->second + 1) + " and " + std::to_string(i + 1) +
                       "); each field must be named once");
      }
    }
  }
  for (const char* name : {"x", "y", "z"}) {
    const auto it = std::find(h.fields.begin(), h.fields.end(), name);
    if (it == h.fields.end()) {
      fail(
          path, std::string("has no '") + name + "' field (FIELDS: " + [&] {
            std::string all;
            for (const auto& f : h.fields) all += (all.empty() ? "" : " ") + f;
            return all;
          }() + "); a point cloud with x y z coordinates is needed");
    }
    const std::size_t i = static_cast<std::size_t>(it - h.fields.begin());
    h.xyz_index[name[0] - 'x'] = i;
    if (h.types[i] != 'F' || (h.sizes[i] != 4 && h.sizes[i] != 8) || h.counts[i] != 1) {
      fail(path, std::string("field '") + name +
                     "' must be a single float32 or float64 (TYPE F, SIZE 4 or 8, COUNT 1)");
    }
  }
  for (std::size_t i = 0; i < h.fields.size(); ++i) {
    h.point_step +=
        static_cast<std::uint64_t>(h.sizes[i]) * static_cast<std::uint64_t>(h.counts[i]);
    h.elements += static_cast<std::uint64_t>(h.counts[i]);
  }
  // Bounded so that POINTS × point_step (POINTS < 2^32) cannot overflow 64 bits.
  if (h.point_step > (1u << 20)) {
    fail(path, "header declares " + std::to_string(h.point_step) +
                   " bytes per point (more than 1 MiB: corrupted header)");
  }
}

/// The sizes: POINTS given, WIDTH × HEIGHT = POINTS > 0 (WIDTH = POINTS and
/// HEIGHT = 1 when the header has neither, HEIGHT = 1 when it has no HEIGHT).
void checkDimensions(const std::string& path, PcdHeader& h) {
  if (!h.has_points) fail(path, "header has no POINTS line");
  if (!h.has_width && !h.has_height) {
    h.width = h.points;
    h.height = 1;
  } else if (!h.has_height) {
    h.height = 1;
  } else if (!h.has_width) {
    fail(path, "header has HEIGHT but no WIDTH");
  }
  if (h.width * h.height != h.points) {  // both < 2^32: no overflow in 64 bits
    fail(path, "header WIDTH × HEIGHT = " + std::to_string(h.width) + " × " +
                   std::to_string(h.height) + " = " + std::to_string(h.width * h.height) +
                   " differs from POINTS " + std::to_string(h.points) +
                   " (inconsistent header; fix WIDTH/HEIGHT or re-save the cloud)");
  }
  if (h.points == 0) fail(path, "contains no points (POINTS 0)");
}

/// Reads the text header line by line up to DATA, then checks its field table
/// and sizes. Bounded: a file that is not a PCD never makes it read more than
/// kMaxHeaderBytes.
PcdHeader scanHeader(const std::string& path, std::uintmax_t file_size) {
  const std::string text = readHeaderBytes(path, file_size);
  PcdHeader h;
  bool have_data = false;
  int line_no = 0;
  std::size_t pos = 0;
  while (!have_data && pos < text.size()) {
    const std::size_t eol = text.find('\n', pos);
    const std::size_t end = eol == std::string::npos ? text.size() : eol;
    const std::string line = text.substr(pos, end - pos);
    pos = eol == std::string::npos ? text.size() : eol + 1;
    ++line_no;
    std::istringstream tokens(line);
    std::vector<std::string> tok;
    for (std::string t; tokens >> t;) tok.push_back(t);
    if (tok.empty() || tok[0][0] == '#') continue;
    have_data = parseHeaderLine(path, line, line_no, tok, h);
  }
  if (!have_data) {
    fail(path, "no DATA line in the header: not a PCD file, or the header is cut off");
  }
  h.data_offset = pos;
  checkFieldTable(path, h);
  checkDimensions(path, h);
  return h;
}

/// Checks that the body can hold what the header declares, before PCL
/// allocates POINTS × point_step bytes and reads it.
void checkBody(const std::string& path, const PcdHeader& h, std::uintmax_t file_size) {
  const std::uint64_t available = file_size > h.data_offset ? file_size - h.data_offset : 0;
  const std::uint64_t needed = h.points * h.point_step;  // < 2^32 · 2^23: fits in 64 bits
  const std::string declared =
      std::to_string(h.points) + " points × " + std::to_string(h.point_step) + " bytes";
  if (h.data == "binary") {
    if (available < needed) {
      fail(path, "truncated: the header declares " + declared + " = " + std::to_string(needed) +
                     " bytes of binary data but only " + std::to_string(available) +
                     " follow the header (the file was cut off; copy or save it again)");
    }
  } else if (h.data == "binary_compressed") {
    if (available < 8) {
      fail(path, "truncated: binary_compressed data needs an 8-byte size prefix but only " +
                     std::to_string(available) +
                     " bytes follow the header (the file was cut off; copy or save it again)");
    }
    std::ifstream in(path, std::ios::binary);
    in.seekg(static_cast<std::streamoff>(h.data_offset));
    std::uint32_t sizes[2] = {0, 0};
    in.read(reinterpret_cast<char*>(sizes), sizeof(sizes));
    if (!in) fail(path, "cannot read the compressed-data sizes");
    const std::uint64_t compressed = sizes[0], uncompressed = sizes[1];
    if (uncompressed != needed) {
      fail(path, "corrupted: the compressed block holds " + std::to_string(uncompressed) +
                     " bytes but the header declares " + declared + " = " + std::to_string(needed));
    }
    if (compressed + 8 > available) {
      fail(path, "truncated: the compressed block has " + std::to_string(compressed) +
                     " bytes but only " + std::to_string(available - 8) +
                     " follow its size prefix (the file was cut off; copy or save it again)");
    }
    // LZF expands at most 264 bytes from a 3-byte back-reference (< 100×).
    if (uncompressed > 100 * compressed + 4096) {
      fail(path, "corrupted: " + std::to_string(compressed) +
                     " compressed bytes cannot expand to " + std::to_string(uncompressed));
    }
  } else {  // ascii: every value takes at least one character and one separator
    const std::uint64_t min_bytes = h.points * h.elements * 2 - 1;
    if (available < min_bytes) {
      fail(path, "truncated: the header declares " + std::to_string(h.points) + " points of " +
                     std::to_string(h.elements) + " values but only " + std::to_string(available) +
                     " bytes of ascii data follow (the file was cut off; copy or save it again)");
    }
  }
  // PCL's readers index the point data with 32-bit offsets.
  if (needed >= (std::uint64_t{1} << 32)) {
    fail(path, "the header declares " + declared + " = " + std::to_string(needed) +
                   " bytes of point data, more than PCL's reader supports (4 GiB)");
  }
}

/// PCL datatype of a field of TYPE `type` and SIZE `size` (validated in
/// scanHeader). Float fields of 1 or 2 bytes have no PCL type: they are kept
/// as opaque unsigned values of the same size (only x/y/z are used, and those
/// must be float32/float64).
std::uint8_t pclDatatype(char type, int size) {
  using F = pcl::PCLPointField;
  if (type == 'F' && size == 4) return F::FLOAT32;
  if (type == 'F' && size == 8) return F::FLOAT64;
  if (type == 'I') {
    if (size == 1) return F::INT8;
    if (size == 2) return F::INT16;
    if (size == 4) return F::INT32;
    return F::INT64;
  }
  if (size == 1) return F::UINT8;
  if (size == 2) return F::UINT16;
  if (size == 4) return F::UINT32;
  return F::UINT64;
}

/// The PCLPointCloud2 PCL's readBody*() fill, built from our validated header
/// (PCL never parses the header itself: see loadPcd()).
pcl::PCLPointCloud2 emptyBlob(const PcdHeader& h) {
  pcl::PCLPointCloud2 blob;
  blob.width = static_cast<pcl::uindex_t>(h.width);
  blob.height = static_cast<pcl::uindex_t>(h.height);
  blob.point_step = static_cast<pcl::uindex_t>(h.point_step);
  blob.row_step = static_cast<pcl::uindex_t>(h.point_step * h.width);
  blob.is_bigendian = false;
  std::uint64_t offset = 0;
  for (std::size_t i = 0; i < h.fields.size(); ++i) {
    pcl::PCLPointField f;
    f.name = h.fields[i];
    f.offset = static_cast<pcl::uindex_t>(offset);
    f.datatype = pclDatatype(h.types[i], h.sizes[i]);
    f.count = static_cast<pcl::uindex_t>(h.counts[i]);
    blob.fields.push_back(f);
    offset += static_cast<std::uint64_t>(h.sizes[i]) * static_cast<std::uint64_t>(h.counts[i]);
  }
  blob.data.assign(static_cast<std::size_t>(h.points * h.point_step), 0);
  return blob;
}

/// Reads `count` bytes at `offset` (checkBody() made sure that they exist).
std::vector<unsigned char> readBytes(const std::string& path, std::uint64_t offset,
                                     std::uint64_t count) {
  std::ifstream in(path, std::ios::binary);
  std::vector<unsigned char> bytes(static_cast<std::size_t>(count));
  in.seekg(static_cast<std::streamoff>(offset));
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(count));
  if (!in || static_cast<std::uint64_t>(in.gcount()) != count) {
    fail(path, "cannot read " + std::to_string(count) + " bytes of point data at byte " +
                   std::to_string(offset) + " (the file changed or is unreadable)");
  }
  return bytes;
}

/// True if `token` is a number as PCL's ascii reader understands it
/// (decimal, optional sign and exponent, nan/inf in any case).
bool isNumber(const std::string& token) {
  const char* first = token.data();
  const char* last = first + token.size();
  if (first != last && *first == '+') ++first;
  if (first == last || *first == '+') return false;
  double value = 0;
  const auto [ptr, ec] = std::from_chars(first, last, value);
  // An out-of-range value (1e400) is still a number: PCL stores ±inf or 0.
  return ptr == last && (ec == std::errc() || ec == std::errc::result_out_of_range);
}

/// What is shown of a body line in a message: at most 40 characters,
/// non-printable ones as '?'.
std::string shownLine(const std::string& line) {
  std::string shown = line.substr(0, 40);
  for (char& c : shown) {
    if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
  }
  return line.size() > 40 ? shown + "..." : shown;
}

/// Checks the ascii body line by line exactly as pcl::PCDReader::readBodyASCII()
/// walks it (empty lines skipped, tokens split at ' ', '\t', '\r', one point per
/// other line, stops after POINTS points), but refuses what PCL would only warn
/// about: a line with the wrong number of values (PCL counts it as a point and
/// leaves it at 0, 0, 0) or a value that is not a number (PCL stores 0).
void checkAsciiBody(const std::string& path, const PcdHeader& h) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(h.data_offset));
  // Which values of a line PCL converts ("_" padding fields are skipped).
  std::vector<bool> checked;
  for (std::size_t i = 0; i < h.fields.size(); ++i) {
    checked.insert(checked.end(), static_cast<std::size_t>(h.counts[i]), h.fields[i] != "_");
  }
  std::uint64_t point = 0, line_no = 0;
  std::string line;
  std::vector<std::string> tokens;
  while (point < h.points && std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    tokens.clear();
    std::size_t pos = 0;
    while ((pos = line.find_first_not_of(" \t\r", pos)) != std::string::npos) {
      const std::size_t end = std::min(line.find_first_of(" \t\r", pos), line.size());
      tokens.push_back(line.substr(pos, end - pos));
      pos = end;
    }
    const std::string where = "ascii point " + std::to_string(point + 1) + " (line " +
                              std::to_string(line_no) + " after DATA, '" + shownLine(line) + "')";
    if (tokens.size() != h.elements) {
      fail(path, "could not read the point data (corrupted ascii body: " + where + " has " +
                     std::to_string(tokens.size()) + " values, the header declares " +
                     std::to_string(h.elements) + " per point)");
    }
    for (std::size_t k = 0; k < tokens.size(); ++k) {
      if (checked[k] && !isNumber(tokens[k])) {
        fail(path, "could not read the point data (corrupted ascii body: value " +
                       std::to_string(k + 1) + " of " + where + " is not a number)");
      }
    }
    ++point;
  }
  if (point < h.points) {
    fail(path, "could not read the point data (corrupted ascii body: it holds " +
                   std::to_string(point) + " of the " + std::to_string(h.points) +
                   " points the header declares; the file was cut off or POINTS is wrong)");
  }
}

/// Reads one x/y/z value of point `i`.
double fieldValue(const pcl::PCLPointCloud2& blob, const pcl::PCLPointField& field, std::size_t i) {
  const std::size_t at = i * blob.point_step + field.offset;
  if (field.datatype == pcl::PCLPointField::FLOAT64) {
    double v;
    std::memcpy(&v, &blob.data[at], sizeof(v));
    return v;
  }
  float v;
  std::memcpy(&v, &blob.data[at], sizeof(v));
  return v;
}

/// The header and the decoded point data of the PCD file `path`, with every
/// check of loadPcd().
pcl::PCLPointCloud2 readPcdBlob(const std::string& path, PcdHeader& header) {
  const std::uintmax_t file_size = io_detail::checkInputFile(path, "point cloud");
  header = scanHeader(path, file_size);
  checkBody(path, header, file_size);

  // PCL reads only the body, into a PCLPointCloud2 laid out from our own
  // header: pcl::PCDReader::read() would parse the header again, and its
  // parser does not stop at the DATA line (header keywords in the body
  // redefine the fields and sizes after our checks: crashes, use after free,
  // terabyte allocations; see fuzz/regressions/fuzz_pcd/).
  pcl::PCLPointCloud2 blob = emptyBlob(header);
  int rc = -1;
  try {
    if (header.data == "ascii") {
      checkAsciiBody(path, header);
      std::ifstream in(path, std::ios::binary);
      in.seekg(static_cast<std::streamoff>(header.data_offset));
      rc = io_detail::readPcdBodyAscii(in, blob);
    } else {
      const bool compressed = header.data == "binary_compressed";
      // checkBody() bounded both sizes by the file (and the compressed block's
      // expansion by LZF's ratio), so these allocations are bounded too.
      std::uint64_t bytes = header.points * header.point_step;
      if (compressed) {
        std::uint32_t compressed_size = 0;
        const std::vector<unsigned char> prefix = readBytes(path, header.data_offset, 4);
        std::memcpy(&compressed_size, prefix.data(), 4);
        bytes = 8 + static_cast<std::uint64_t>(compressed_size);
      }
      const std::vector<unsigned char> body = readBytes(path, header.data_offset, bytes);
      rc = io_detail::readPcdBodyBinary(body.data(), blob, compressed);
    }
  } catch (const std::runtime_error&) {
    throw;
  } catch (const std::exception& e) {
    fail(path, std::string("PCL could not read it: ") + e.what());
  }
  if (rc < 0) {
    fail(path, "could not read the point data (corrupted " + header.data +
                   " body; see the PCL error above)");
  }
  const std::size_t n = static_cast<std::size_t>(header.points);
  if (blob.data.size() != n * header.point_step) {
    fail(path, "PCL read " + std::to_string(blob.data.size()) +
                   " bytes of point data instead of the " + std::to_string(n * header.point_step) +
                   " the header declares (corrupted file)");
  }
  return blob;
}

/// Value of a scalar field of point `i`, any PCL datatype.
double scalarValue(const pcl::PCLPointCloud2& blob, const pcl::PCLPointField& field,
                   std::size_t i) {
  const unsigned char* at = &blob.data[i * blob.point_step + field.offset];
  auto read = [at](auto v) {
    std::memcpy(&v, at, sizeof(v));
    return static_cast<double>(v);
  };
  using F = pcl::PCLPointField;
  switch (field.datatype) {
    case F::FLOAT32:
      return read(float{});
    case F::FLOAT64:
      return read(double{});
    case F::INT8:
      return read(std::int8_t{});
    case F::INT16:
      return read(std::int16_t{});
    case F::INT32:
      return read(std::int32_t{});
    case F::INT64:
      return read(std::int64_t{});
    case F::UINT8:
      return read(std::uint8_t{});
    case F::UINT16:
      return read(std::uint16_t{});
    case F::UINT32:
      return read(std::uint32_t{});
    default:
      return read(std::uint64_t{});
  }
}

}  // namespace

pcl::PointCloud<pcl::PointXYZ>::Ptr loadPcd(const std::string& path) {
  PcdHeader header;
  const pcl::PCLPointCloud2 blob = readPcdBlob(path, header);
  const std::size_t n = static_cast<std::size_t>(header.points);
  const pcl::PCLPointField* xyz[3] = {nullptr, nullptr, nullptr};
  for (int k = 0; k < 3; ++k) xyz[k] = &blob.fields[header.xyz_index[k]];

  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->resize(n);
  cloud->width = blob.width;
  cloud->height = blob.height;
  bool dense = true;
  for (std::size_t i = 0; i < n; ++i) {
    pcl::PointXYZ& p = (*cloud)[i];
    p.x = static_cast<float>(fieldValue(blob, *xyz[0], i));
    p.y = static_cast<float>(fieldValue(blob, *xyz[1], i));
    p.z = static_cast<float>(fieldValue(blob, *xyz[2], i));
    dense = dense && std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  }
  cloud->is_dense = dense;
  cloud->sensor_origin_ = header.origin;
  cloud->sensor_orientation_ = header.orientation;
  return cloud;
}

std::vector<double> loadPcdField(const std::string& path, const std::string& field) {
  PcdHeader header;
  const pcl::PCLPointCloud2 blob = readPcdBlob(path, header);
  std::string names;
  for (std::size_t k = 0; k < header.fields.size(); ++k) {
    if (header.fields[k] != field) {
      names += (names.empty() ? "" : " ") + header.fields[k];
      continue;
    }
    if (header.counts[k] != 1) {
      fail(path, "field '" + field + "' has COUNT " + std::to_string(header.counts[k]) +
                     " (a scalar field, COUNT 1, is needed)");
    }
    const std::size_t n = static_cast<std::size_t>(header.points);
    std::vector<double> values(n);
    for (std::size_t i = 0; i < n; ++i) values[i] = scalarValue(blob, blob.fields[k], i);
    return values;
  }
  fail(path, "has no field '" + field + "' (its fields: " + names + ")");
}

void savePcd(const std::string& path, const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  // Encoded in memory, then replaced atomically: a failed write leaves no 0-byte or partial PCD.
  pcl::PCLPointCloud2 blob;
  pcl::toPCLPointCloud2(cloud, blob);
  std::ostringstream pcd;
  if (io_detail::writePcdBinaryCompressed(pcd, blob, cloud.sensor_origin_,
                                          cloud.sensor_orientation_) != 0) {
    throw std::runtime_error("cannot encode the PCD file '" + path + "' (PCL's PCD writer failed)");
  }
  writeFileAtomic(path, pcd.str(), "PCD file");
}

}  // namespace graspability
