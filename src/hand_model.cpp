/// @file hand_model.cpp
/// @brief Metric hand models (parallel, three-finger, polygon), their YAML
///        files, and the detection error of eq. 13 (Mano et al. 2019).

#include <graspability/hand_model.h>

#include "input_file.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace graspability {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
/// Limits that keep the quadratic simplicity and symmetry checks (and every
/// later rasterisation) bounded for any input: far above any real gripper.
constexpr std::size_t kMaxFingers = 64;
// Vertex caps bound the O(n^2) simplicity check (at most ~5e5 segment pairs
// per finger) and the template rendering cost of a hostile hand file (YAML
// aliases can repeat one large finger many times).
constexpr std::size_t kMaxPolygonVertices = 1000;
constexpr std::size_t kMaxTotalVertices = 4096;

/// Shortest decimal text that reads back to exactly `v`.
std::string formatNumber(double v) {
  char buf[64];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof(buf), "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

[[noreturn]] void throwArg(const std::string& where, const std::string& what) {
  throw std::invalid_argument("graspability::HandModel::" + where + ": " + what);
}

void requirePositive(const std::string& where, const char* name, double value, const char* unit) {
  if (!std::isfinite(value) || value <= 0.0) {
    throwArg(where, std::string(name) + " must be a positive finite number of " + unit + ", got " +
                        formatNumber(value));
  }
}

void checkRanges(const std::string& where, double opening_min_m, double opening_max_m,
                 double insertion_depth_m) {
  requirePositive(where, "opening_min_m", opening_min_m, "metres");
  requirePositive(where, "opening_max_m", opening_max_m, "metres");
  requirePositive(where, "insertion_depth_m", insertion_depth_m, "metres");
  if (opening_min_m > opening_max_m) {
    throwArg(where, "opening_min_m (" + formatNumber(opening_min_m) +
                        ") must not exceed opening_max_m (" + formatNumber(opening_max_m) + ")");
  }
}

/// Cross product z of (b − a) × (c − a).
double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

/// Convex hull, counter-clockwise, no collinear points (Andrew's monotone chain).
/// Hand-written because cv::convexHull works in float/int and this is a dozen lines.
Polygon2d convexHull(Polygon2d points) {
  std::sort(points.begin(), points.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  Polygon2d hull(2 * points.size());
  std::size_t k = 0;
  for (const auto& p : points) {  // lower hull
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0) --k;
    hull[k++] = p;
  }
  for (std::size_t i = points.size() - 1, t = k + 1; i-- > 0;) {  // upper hull
    while (k >= t && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

/// Do the closed segments p1p2 and q1q2 intersect properly (cross at interior points)?
bool segmentsCross(const Eigen::Vector2d& p1, const Eigen::Vector2d& p2, const Eigen::Vector2d& q1,
                   const Eigen::Vector2d& q2) {
  const double d1 = cross(q1, q2, p1), d2 = cross(q1, q2, p2);
  const double d3 = cross(p1, p2, q1), d4 = cross(p1, p2, q2);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

/// Validates one finger; `label` names it in messages ("finger 1").
void checkFinger(const std::string& where, const Finger& f, const std::string& label) {
  if (!std::isfinite(f.direction_rad)) {
    throwArg(where, label + ": direction_rad must be finite, got " + formatNumber(f.direction_rad));
  }
  if (!std::isfinite(f.contact_breadth_m) || f.contact_breadth_m <= 0) {
    throwArg(where, label + ": contact_breadth_m must be a positive finite number of metres, got " +
                        formatNumber(f.contact_breadth_m));
  }
  const Polygon2d& poly = f.polygon_m;
  if (poly.size() < 3) {
    throwArg(where, label + ": polygon needs at least 3 vertices, got " + std::to_string(poly.size()));
  }
  if (poly.size() > kMaxPolygonVertices) {
    throwArg(where, label + ": polygon has " + std::to_string(poly.size()) + " vertices; at most " +
                        std::to_string(kMaxPolygonVertices) + " are supported (simplify the outline)");
  }
  for (std::size_t i = 0; i < poly.size(); ++i) {
    if (!poly[i].allFinite()) {
      throwArg(where, label + ": polygon vertex " + std::to_string(i) + " is not finite");
    }
    if (poly[i].x() < 0.0) {
      throwArg(where, label + ": polygon vertex " + std::to_string(i) + " has x = " +
                          formatNumber(poly[i].x()) +
                          " m < 0; finger polygons must lie at x >= 0 in the finger frame "
                          "(outside the gap; x = 0 is the contact face)");
    }
  }
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // adjacent through the closing edge
      if (segmentsCross(poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n])) {
        throwArg(where, label + ": polygon is not simple (edge " + std::to_string(i) +
                            " crosses edge " + std::to_string(j) + ")");
      }
    }
  }
  double extent = 0;
  for (const auto& p : poly) extent = std::max(extent, p.norm());
  if (std::abs(polygonArea(poly)) <= 1e-12 * extent * extent) {
    throwArg(where, label + ": polygon has zero area");
  }
}

/// Angle difference wrapped to (−π, π].
double wrapAngle(double a) {
  a = std::remainder(a, kTwoPi);
  return a;
}

/// Same polygon up to a cyclic shift or reversal of the vertex order?
bool samePolygon(const Polygon2d& a, const Polygon2d& b, double tol) {
  if (a.size() != b.size()) return false;
  const std::size_t n = a.size();
  for (int dir : {1, -1}) {
    for (std::size_t shift = 0; shift < n; ++shift) {
      bool ok = true;
      for (std::size_t i = 0; i < n && ok; ++i) {
        const std::size_t j = dir == 1 ? (shift + i) % n : (shift + n - i) % n;
        ok = (a[i] - b[j]).norm() <= tol;
      }
      if (ok) return true;
    }
  }
  return false;
}

bool nearlyEqual(double a, double b) {
  if (a == b) return true;
  return std::abs(a - b) <= 1e-12 * std::max({std::abs(a), std::abs(b), 1e-3});
}

Eigen::Vector2d unit(double angle_rad) { return {std::cos(angle_rad), std::sin(angle_rad)}; }

// ---------------------------------------------------------------------------
// YAML reading helpers. Every error names the source, the key and the value.

class YamlReader {
 public:
  explicit YamlReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(source_ + ": " + what);
  }

  static std::string describe(const YAML::Node& node) {
    if (!node.IsDefined() || node.IsNull()) return "nothing (null)";
    if (node.IsScalar()) return "'" + node.Scalar() + "'";
    if (node.IsSequence()) return "a sequence";
    if (node.IsMap()) return "a map";
    return "an unknown node";
  }

  /// Reads a number; `key` is the full key path for messages.
  double number(const YAML::Node& node, const std::string& key, const std::string& expected) const {
    if (!node.IsScalar()) {
      fail("key '" + key + "' must be " + expected + ", got " + describe(node));
    }
    double v = 0;
    try {
      v = node.as<double>();
    } catch (const YAML::Exception&) {
      fail("key '" + key + "' must be " + expected + ", got " + describe(node));
    }
    if (!std::isfinite(v)) {
      fail("key '" + key + "' must be " + expected + " (finite), got " + describe(node));
    }
    return v;
  }

  double positive(const YAML::Node& map, const std::string& key, const std::string& prefix = "") const {
    const std::string full = prefix + key;
    const YAML::Node node = map[key];
    const std::string expected = "a positive number of " + unitOf(key);
    if (!node.IsDefined()) fail("missing key '" + full + "' (" + expected + ")");
    const double v = number(node, full, expected);
    if (v <= 0) fail("key '" + full + "' must be " + expected + ", got " + describe(node));
    return v;
  }

  double finiteNumber(const YAML::Node& map, const std::string& key, const std::string& prefix = "") const {
    const std::string full = prefix + key;
    const YAML::Node node = map[key];
    const std::string expected = "a number of " + unitOf(key);
    if (!node.IsDefined()) fail("missing key '" + full + "' (" + expected + ")");
    return number(node, full, expected);
  }

  void checkKeys(const YAML::Node& map, const std::vector<std::string>& valid, const std::string& prefix,
                 const std::string& what) const {
    std::set<std::string> seen;
    for (const auto& kv : map) {
      std::string key;
      try {
        key = kv.first.as<std::string>();
      } catch (const YAML::Exception&) {
        fail(prefix + "keys must be plain names, got " + describe(kv.first));
      }
      // yaml-cpp keeps the first of two equal keys without a word: refuse
      // instead of silently ignoring the value the user edited last.
      if (!seen.insert(key).second) fail("duplicate key '" + prefix + key + "'");
      if (std::find(valid.begin(), valid.end(), key) == valid.end()) {
        std::string list;
        for (const auto& k : valid) list += (list.empty() ? "" : ", ") + k;
        fail("unknown key '" + prefix + key + "' (valid keys for " + what + ": " + list + ")");
      }
    }
  }

  const std::string& source() const { return source_; }

 private:
  static std::string unitOf(const std::string& key) {
    if (key.size() > 4 && key.compare(key.size() - 4, 4, "_deg") == 0) return "degrees";
    return "millimetres";
  }
  std::string source_;
};

const std::vector<std::string> kBuiltinKeys = {"type",           "finger_width_mm", "finger_breadth_mm",
                                               "opening_min_mm", "opening_max_mm",  "insertion_depth_mm"};
const std::vector<std::string> kPolygonKeys = {"type",           "opening_min_mm",     "opening_max_mm",
                                               "insertion_depth_mm", "symmetry_deg", "fingers"};
const std::vector<std::string> kFingerKeys = {"direction_deg", "contact_breadth_mm", "polygon_mm"};

void readOpenings(const YamlReader& r, const YAML::Node& root, double& min_mm, double& max_mm,
                  double& depth_mm) {
  min_mm = r.positive(root, "opening_min_mm");
  max_mm = r.positive(root, "opening_max_mm");
  depth_mm = r.positive(root, "insertion_depth_mm");
  if (min_mm > max_mm) {
    r.fail("key 'opening_min_mm' (" + formatNumber(min_mm) + ") must not exceed 'opening_max_mm' (" +
           formatNumber(max_mm) + ")");
  }
}

Finger readFinger(const YamlReader& r, const YAML::Node& node, std::size_t index) {
  const std::string prefix = "fingers[" + std::to_string(index) + "].";
  if (!node.IsMap()) {
    r.fail("'fingers[" + std::to_string(index) + "]' must be a map with keys direction_deg, "
           "contact_breadth_mm, polygon_mm, got " + YamlReader::describe(node));
  }
  r.checkKeys(node, kFingerKeys, prefix, "a finger");
  Finger f;
  f.direction_rad = r.finiteNumber(node, "direction_deg", prefix) * kPi / 180.0;
  f.contact_breadth_m = r.positive(node, "contact_breadth_mm", prefix) / 1000.0;
  const YAML::Node poly = node["polygon_mm"];
  const std::string pkey = prefix + "polygon_mm";
  const std::string expected = "a list of at least 3 [x, y] vertices in millimetres";
  if (!poly.IsDefined()) r.fail("missing key '" + pkey + "' (" + expected + ")");
  if (!poly.IsSequence() || poly.size() < 3) {
    r.fail("key '" + pkey + "' must be " + expected + ", got " +
           (poly.IsSequence() ? std::to_string(poly.size()) + " vertices" : YamlReader::describe(poly)));
  }
  if (poly.size() > kMaxPolygonVertices) {
    r.fail("key '" + pkey + "' has " + std::to_string(poly.size()) + " vertices; at most " +
           std::to_string(kMaxPolygonVertices) + " are supported (simplify the outline)");
  }
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const std::string vkey = pkey + "[" + std::to_string(i) + "]";
    const YAML::Node v = poly[i];
    if (!v.IsSequence() || v.size() != 2) {
      r.fail("key '" + vkey + "' must be a vertex [x, y] in millimetres, got " +
             (v.IsSequence() ? "a list of " + std::to_string(v.size()) + " numbers" : YamlReader::describe(v)));
    }
    const double x = r.number(v[0], vkey + "[0]", "a number of millimetres");
    const double y = r.number(v[1], vkey + "[1]", "a number of millimetres");
    if (x < 0) {
      r.fail("key '" + vkey + "' has x = " + formatNumber(x) +
             " mm < 0; finger polygons must lie at x >= 0 in the finger frame "
             "(outside the gap; x = 0 is the contact face)");
    }
    f.polygon_m.emplace_back(x / 1000.0, y / 1000.0);
  }
  return f;
}

void writeFinger(std::ostream& os, const Finger& f) {
  os << "  - direction_deg: " << formatNumber(f.direction_rad * 180.0 / kPi) << "\n";
  os << "    contact_breadth_mm: " << formatNumber(f.contact_breadth_m * 1000.0) << "\n";
  os << "    polygon_mm: [";
  for (std::size_t i = 0; i < f.polygon_m.size(); ++i) {
    os << (i ? ", " : "") << "[" << formatNumber(f.polygon_m[i].x() * 1000.0) << ", "
       << formatNumber(f.polygon_m[i].y() * 1000.0) << "]";
  }
  os << "]\n";
}

HandModel fromYamlNode(const YAML::Node& root, const YamlReader& r) {
  if (!root.IsMap()) {
    r.fail("a hand file must be a YAML map of keys (type, finger_width_mm, ...), got " +
           YamlReader::describe(root));
  }
  const YAML::Node type_node = root["type"];
  const std::string valid_types = "parallel, three_finger, polygon";
  if (!type_node.IsDefined()) r.fail("missing key 'type' (one of " + valid_types + ")");
  if (!type_node.IsScalar()) {
    r.fail("key 'type' must be one of " + valid_types + ", got " + YamlReader::describe(type_node));
  }
  const std::string type = type_node.Scalar();
  try {
    if (type == "parallel" || type == "three_finger") {
      r.checkKeys(root, kBuiltinKeys, "", "a " + type + " hand");
      const double width_mm = r.positive(root, "finger_width_mm");
      const double breadth_mm = r.positive(root, "finger_breadth_mm");
      double min_mm, max_mm, depth_mm;
      readOpenings(r, root, min_mm, max_mm, depth_mm);
      if (type == "parallel") {
        return HandModel::parallel(width_mm / 1000.0, breadth_mm / 1000.0, min_mm / 1000.0,
                                   max_mm / 1000.0, depth_mm / 1000.0);
      }
      return HandModel::threeFinger(width_mm / 1000.0, breadth_mm / 1000.0, min_mm / 1000.0,
                                    max_mm / 1000.0, depth_mm / 1000.0);
    }
    if (type == "polygon") {
      r.checkKeys(root, kPolygonKeys, "", "a polygon hand");
      double min_mm, max_mm, depth_mm;
      readOpenings(r, root, min_mm, max_mm, depth_mm);
      double symmetry_deg = 360.0;
      if (root["symmetry_deg"].IsDefined()) {
        symmetry_deg = r.positive(root, "symmetry_deg");
        if (symmetry_deg > 360.0) {
          r.fail("key 'symmetry_deg' must be in (0, 360] degrees, got " + formatNumber(symmetry_deg));
        }
      }
      const YAML::Node fingers = root["fingers"];
      if (!fingers.IsDefined()) r.fail("missing key 'fingers' (a list of at least one finger)");
      if (!fingers.IsSequence() || fingers.size() == 0) {
        r.fail("key 'fingers' must be a list of at least one finger, got " +
               (fingers.IsSequence() ? std::string("an empty list") : YamlReader::describe(fingers)));
      }
      if (fingers.size() > kMaxFingers) {
        r.fail("key 'fingers' has " + std::to_string(fingers.size()) + " fingers; at most " +
               std::to_string(kMaxFingers) + " are supported");
      }
      std::size_t total_vertices = 0;
      for (const YAML::Node& finger : fingers) {
        if (!finger.IsMap()) continue;
        const YAML::Node poly = finger["polygon_mm"];  // invalid when missing: check IsDefined first
        if (poly.IsDefined() && poly.IsSequence()) total_vertices += poly.size();
      }
      if (total_vertices > kMaxTotalVertices) {
        r.fail("the fingers have " + std::to_string(total_vertices) + " vertices in all (keys polygon_mm); at most " +
               std::to_string(kMaxTotalVertices) + " in all and " + std::to_string(kMaxPolygonVertices) +
               " per finger are supported (simplify the outlines)");
      }
      std::vector<Finger> list;
      for (std::size_t i = 0; i < fingers.size(); ++i) list.push_back(readFinger(r, fingers[i], i));
      return HandModel::polygon(std::move(list), min_mm / 1000.0, max_mm / 1000.0, depth_mm / 1000.0,
                                symmetry_deg * kPi / 180.0);
    }
  } catch (const std::invalid_argument& e) {
    r.fail(std::string("invalid hand: ") + e.what());
  }
  r.fail("key 'type' must be one of " + valid_types + ", got '" + type + "'");
}

}  // namespace

// ---------------------------------------------------------------------------

double polygonArea(const Polygon2d& polygon) {
  const std::size_t n = polygon.size();
  if (n < 3) return 0.0;
  double twice = 0.0;
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    twice += polygon[j].x() * polygon[i].y() - polygon[i].x() * polygon[j].y();
  }
  return 0.5 * twice;
}

HandModel HandModel::parallel(double finger_width_m, double finger_breadth_m, double opening_min_m,
                              double opening_max_m, double insertion_depth_m) {
  const std::string where = "parallel";
  requirePositive(where, "finger_width_m", finger_width_m, "metres");
  requirePositive(where, "finger_breadth_m", finger_breadth_m, "metres");
  checkRanges(where, opening_min_m, opening_max_m, insertion_depth_m);
  HandModel h;
  h.type_ = HandType::Parallel;
  const double b2 = finger_breadth_m / 2;
  const Polygon2d rect = {{0, -b2}, {finger_width_m, -b2}, {finger_width_m, b2}, {0, b2}};
  h.fingers_ = {Finger{0.0, rect, finger_breadth_m}, Finger{kPi, rect, finger_breadth_m}};
  h.opening_min_m_ = opening_min_m;
  h.opening_max_m_ = opening_max_m;
  h.insertion_depth_m_ = insertion_depth_m;
  h.symmetry_period_rad_ = kPi;
  h.finger_width_m_ = finger_width_m;
  h.finger_breadth_m_ = finger_breadth_m;
  return h;
}

HandModel HandModel::threeFinger(double finger_width_m, double finger_breadth_m, double opening_min_m,
                                 double opening_max_m, double insertion_depth_m) {
  const std::string where = "threeFinger";
  requirePositive(where, "finger_width_m", finger_width_m, "metres");
  requirePositive(where, "finger_breadth_m", finger_breadth_m, "metres");
  checkRanges(where, opening_min_m, opening_max_m, insertion_depth_m);
  HandModel h;
  h.type_ = HandType::ThreeFinger;
  const double b2 = finger_breadth_m / 2;
  const Polygon2d rect = {{0, -b2}, {finger_width_m, -b2}, {finger_width_m, b2}, {0, b2}};
  for (int i = 0; i < 3; ++i) h.fingers_.push_back(Finger{i * kTwoPi / 3.0, rect, finger_breadth_m});
  h.opening_min_m_ = opening_min_m;
  h.opening_max_m_ = opening_max_m;
  h.insertion_depth_m_ = insertion_depth_m;
  h.symmetry_period_rad_ = kTwoPi / 3.0;
  h.finger_width_m_ = finger_width_m;
  h.finger_breadth_m_ = finger_breadth_m;
  return h;
}

HandModel HandModel::polygon(std::vector<Finger> fingers, double opening_min_m, double opening_max_m,
                             double insertion_depth_m, double symmetry_period_rad) {
  const std::string where = "polygon";
  if (fingers.empty()) throwArg(where, "the finger list is empty (need at least one finger)");
  if (fingers.size() > kMaxFingers) {
    throwArg(where, "the hand has " + std::to_string(fingers.size()) + " fingers; at most " +
                        std::to_string(kMaxFingers) + " are supported");
  }
  std::size_t total_vertices = 0;
  for (const Finger& f : fingers) total_vertices += f.polygon_m.size();
  if (total_vertices > kMaxTotalVertices) {
    throwArg(where, "the fingers have " + std::to_string(total_vertices) + " vertices in total; at most " +
                        std::to_string(kMaxTotalVertices) + " are supported (simplify the outlines)");
  }
  for (std::size_t i = 0; i < fingers.size(); ++i) {
    checkFinger(where, fingers[i], "finger " + std::to_string(i));
  }
  checkRanges(where, opening_min_m, opening_max_m, insertion_depth_m);
  if (!std::isfinite(symmetry_period_rad) || symmetry_period_rad <= 0 ||
      symmetry_period_rad > kTwoPi * (1 + 1e-12)) {
    throwArg(where, "symmetry_period_rad must be in (0, 2π], got " + formatNumber(symmetry_period_rad));
  }
  const double turns = kTwoPi / symmetry_period_rad;
  if (std::abs(turns - std::round(turns)) > 1e-6) {
    throwArg(where, "symmetry_period_rad must divide 2π (2π/P an integer), got " +
                        formatNumber(symmetry_period_rad) + " (2π/P = " + formatNumber(turns) + ")");
  }
  // The hand must map onto itself when rotated by P: every finger rotated by P
  // must be another finger with the same shape.
  if (std::round(turns) > 1) {
    double scale = 0;
    for (const auto& f : fingers) {
      for (const auto& p : f.polygon_m) scale = std::max(scale, p.norm());
    }
    const double tol = 1e-9 * std::max(scale, 1e-3);
    for (std::size_t i = 0; i < fingers.size(); ++i) {
      bool found = false;
      for (std::size_t j = 0; j < fingers.size() && !found; ++j) {
        found = std::abs(wrapAngle(fingers[i].direction_rad + symmetry_period_rad - fingers[j].direction_rad)) <
                    1e-9 &&
                std::abs(fingers[i].contact_breadth_m - fingers[j].contact_breadth_m) <= tol &&
                samePolygon(fingers[i].polygon_m, fingers[j].polygon_m, tol);
      }
      if (!found) {
        throwArg(where, "the hand is not symmetric under symmetry_period_rad = " +
                            formatNumber(symmetry_period_rad) + ": finger " + std::to_string(i) +
                            " rotated by it matches no finger with the same polygon and contact "
                            "breadth (use 2π if the hand has no rotational symmetry)");
      }
    }
  }
  HandModel h;
  h.type_ = HandType::Polygon;
  h.opening_min_m_ = opening_min_m;
  h.opening_max_m_ = opening_max_m;
  h.insertion_depth_m_ = insertion_depth_m;
  h.symmetry_period_rad_ = symmetry_period_rad;
  for (const auto& f : fingers) {
    for (const auto& p : f.polygon_m) h.finger_width_m_ = std::max(h.finger_width_m_, p.x());
    h.finger_breadth_m_ = std::max(h.finger_breadth_m_, f.contact_breadth_m);
  }
  h.fingers_ = std::move(fingers);
  return h;
}

HandModel HandModel::fromFile(const std::string& path) {
  // Regular files of at most 1 MiB only (not /dev/zero, a pipe or a directory).
  return fromYamlString(detail::readSmallInput(path, "hand file", detail::kMaxHandFileBytes), path);
}

HandModel HandModel::fromYamlString(const std::string& yaml_text, const std::string& source_name) {
  const YamlReader reader(source_name);
  YAML::Node root;
  try {
    const std::vector<YAML::Node> documents = YAML::LoadAll(yaml_text);
    if (documents.size() > 1) {
      reader.fail("holds " + std::to_string(documents.size()) +
                  " YAML documents (separated by '---'); a hand file holds exactly one");
    }
    if (!documents.empty()) root = documents.front();
  } catch (const YAML::Exception& e) {
    reader.fail(std::string("not valid YAML: ") + e.what());
  }
  try {
    return fromYamlNode(root, reader);
  } catch (const YAML::Exception& e) {  // defensive: any yaml-cpp error becomes a named error
    reader.fail(std::string("bad hand file: ") + e.what());
  }
}

std::string HandModel::toYamlString() const {
  std::ostringstream os;
  os << "type: " << typeName() << "\n";
  if (type_ != HandType::Polygon) {
    os << "finger_width_mm: " << formatNumber(finger_width_m_ * 1000.0) << "\n";
    os << "finger_breadth_mm: " << formatNumber(finger_breadth_m_ * 1000.0) << "\n";
  }
  os << "opening_min_mm: " << formatNumber(opening_min_m_ * 1000.0) << "\n";
  os << "opening_max_mm: " << formatNumber(opening_max_m_ * 1000.0) << "\n";
  os << "insertion_depth_mm: " << formatNumber(insertion_depth_m_ * 1000.0) << "\n";
  if (type_ == HandType::Polygon) {
    os << "symmetry_deg: " << formatNumber(symmetry_period_rad_ * 180.0 / kPi) << "\n";
    os << "fingers:\n";
    for (const auto& f : fingers_) writeFinger(os, f);
  }
  return os.str();
}

std::string HandModel::typeName() const {
  switch (type_) {
    case HandType::Parallel: return "parallel";
    case HandType::ThreeFinger: return "three_finger";
    case HandType::Polygon: return "polygon";
  }
  return "unknown";
}

std::vector<Polygon2d> HandModel::fingerPolygons(const HandState& s) const {
  std::vector<Polygon2d> out;
  out.reserve(fingers_.size());
  for (const auto& f : fingers_) {
    const double a = f.direction_rad + s.angle_rad;
    const Eigen::Vector2d u = unit(a), v(-u.y(), u.x());
    Polygon2d p;
    p.reserve(f.polygon_m.size());
    for (const auto& q : f.polygon_m) p.push_back((0.5 * s.opening_width_m + q.x()) * u + q.y() * v);
    out.push_back(std::move(p));
  }
  return out;
}

Polygon2d HandModel::contactPolygon(const HandState& s) const {
  Polygon2d ends;
  ends.reserve(2 * fingers_.size());
  for (const auto& f : fingers_) {
    const Eigen::Vector2d u = unit(f.direction_rad + s.angle_rad), v(-u.y(), u.x());
    const Eigen::Vector2d c = 0.5 * s.opening_width_m * u;
    ends.push_back(c - 0.5 * f.contact_breadth_m * v);
    ends.push_back(c + 0.5 * f.contact_breadth_m * v);
  }
  return convexHull(std::move(ends));
}

std::vector<Eigen::Vector2d> HandModel::fingertipPositions(const HandState& s) const {
  std::vector<Eigen::Vector2d> out;
  out.reserve(fingers_.size());
  for (const auto& f : fingers_) out.push_back(0.5 * s.opening_width_m * unit(f.direction_rad + s.angle_rad));
  return out;
}

double HandModel::maxRadius_m() const {
  const HandState s{opening_max_m_, 0.0};
  double r = 0;
  for (const auto& poly : fingerPolygons(s)) {
    for (const auto& p : poly) r = std::max(r, p.norm());
  }
  for (const auto& p : contactPolygon(s)) r = std::max(r, p.norm());
  return r;
}

bool HandModel::operator==(const HandModel& o) const {
  if (type_ != o.type_ || fingers_.size() != o.fingers_.size()) return false;
  if (!nearlyEqual(opening_min_m_, o.opening_min_m_) || !nearlyEqual(opening_max_m_, o.opening_max_m_) ||
      !nearlyEqual(insertion_depth_m_, o.insertion_depth_m_) ||
      !nearlyEqual(symmetry_period_rad_, o.symmetry_period_rad_) ||
      !nearlyEqual(finger_width_m_, o.finger_width_m_) || !nearlyEqual(finger_breadth_m_, o.finger_breadth_m_)) {
    return false;
  }
  for (std::size_t i = 0; i < fingers_.size(); ++i) {
    const Finger& a = fingers_[i];
    const Finger& b = o.fingers_[i];
    if (!nearlyEqual(a.direction_rad, b.direction_rad) || !nearlyEqual(a.contact_breadth_m, b.contact_breadth_m) ||
        a.polygon_m.size() != b.polygon_m.size()) {
      return false;
    }
    for (std::size_t k = 0; k < a.polygon_m.size(); ++k) {
      if (!nearlyEqual(a.polygon_m[k].x(), b.polygon_m[k].x()) ||
          !nearlyEqual(a.polygon_m[k].y(), b.polygon_m[k].y())) {
        return false;
      }
    }
  }
  return true;
}

double detectionError(const std::vector<Eigen::Vector2d>& reference_fingertips,
                      const std::vector<Eigen::Vector2d>& detected_fingertips) {
  const std::size_t n = reference_fingertips.size();
  if (n == 0 || detected_fingertips.size() != n) {
    throw std::invalid_argument("graspability::detectionError: need the same non-zero number of fingertips, got " +
                                std::to_string(n) + " reference and " +
                                std::to_string(detected_fingertips.size()) + " detected");
  }
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t shift = 0; shift < n; ++shift) {
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) {
      sum += (reference_fingertips[i] - detected_fingertips[(i + shift) % n]).squaredNorm();
    }
    best = std::min(best, sum);
  }
  return std::sqrt(best);
}

}  // namespace graspability
