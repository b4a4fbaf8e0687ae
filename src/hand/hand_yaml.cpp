/// @file hand/hand_yaml.cpp
/// @brief Hand files: HandModel::fromFile(), fromYamlString() and
///        toYamlString() (keys with units: _mm, _deg). The geometry is in
///        hand_model.cpp.

#include <graspability/hand/hand_model.h>

#include "detail/angles.h"
#include "detail/format.h"
#include "hand/hand_limits.h"
#include "io/input_file.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace graspability {
namespace {

using detail::kMaxFingers;
using detail::kMaxPolygonVertices;
using detail::kMaxTotalVertices;
using detail::kPi;
std::string formatNumber(double v) { return detail::formatShortest(v); }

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

  double positive(const YAML::Node& map, const std::string& key,
                  const std::string& prefix = "") const {
    const std::string full = prefix + key;
    const YAML::Node node = map[key];
    const std::string expected = "a positive number of " + unitOf(key);
    if (!node.IsDefined()) fail("missing key '" + full + "' (" + expected + ")");
    const double v = number(node, full, expected);
    if (v <= 0) fail("key '" + full + "' must be " + expected + ", got " + describe(node));
    return v;
  }

  double finiteNumber(const YAML::Node& map, const std::string& key,
                      const std::string& prefix = "") const {
    const std::string full = prefix + key;
    const YAML::Node node = map[key];
    const std::string expected = "a number of " + unitOf(key);
    if (!node.IsDefined()) fail("missing key '" + full + "' (" + expected + ")");
    return number(node, full, expected);
  }

  void checkKeys(const YAML::Node& map, const std::vector<std::string>& valid,
                 const std::string& prefix, const std::string& what) const {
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

const std::vector<std::string> kBuiltinKeys = {
    "type",           "finger_width_mm",    "finger_breadth_mm", "opening_min_mm",
    "opening_max_mm", "insertion_depth_mm", "min_grip_depth_mm"};
const std::vector<std::string> kPolygonKeys = {
    "type",         "opening_min_mm", "opening_max_mm",   "insertion_depth_mm",
    "symmetry_deg", "fingers",        "min_grip_depth_mm"};

/// Applies the optional key min_grip_depth_mm.
HandModel readMinGrip(const YamlReader& r, const YAML::Node& root, const HandModel& hand) {
  if (!root["min_grip_depth_mm"].IsDefined()) return hand;
  const double grip_mm = r.positive(root, "min_grip_depth_mm");
  if (grip_mm > hand.insertionDepth_m() * 1000.0 * (1 + 1e-12)) {
    r.fail("key 'min_grip_depth_mm' (" + formatNumber(grip_mm) +
           ") must not exceed 'insertion_depth_mm' (" +
           formatNumber(hand.insertionDepth_m() * 1000.0) + ")");
  }
  return hand.withMinGripDepth(std::min(grip_mm / 1000.0, hand.insertionDepth_m()));
}

/// Hand sizes are millimetres: a hand whose largest opening is below 1 mm was
/// almost certainly written in metres under the _mm keys.
void refuseMetreLookingSizes(const YamlReader& r, double max_mm, double depth_mm) {
  if (max_mm < 1.0 || depth_mm < 0.5) {
    r.fail("opening_max_mm = " + formatNumber(max_mm) +
           " and insertion_depth_mm = " + formatNumber(depth_mm) +
           " look like metres: the hand-file keys are millimetres (e.g. opening_max_mm: 60, "
           "not 0.06)");
  }
}
const std::vector<std::string> kFingerKeys = {"direction_deg", "contact_breadth_mm", "polygon_mm"};

void readOpenings(const YamlReader& r, const YAML::Node& root, double& min_mm, double& max_mm,
                  double& depth_mm) {
  min_mm = r.positive(root, "opening_min_mm");
  max_mm = r.positive(root, "opening_max_mm");
  depth_mm = r.positive(root, "insertion_depth_mm");
  if (min_mm > max_mm) {
    r.fail("key 'opening_min_mm' (" + formatNumber(min_mm) +
           ") must not exceed 'opening_max_mm' (" + formatNumber(max_mm) + ")");
  }
}

Finger readFinger(const YamlReader& r, const YAML::Node& node, std::size_t index) {
  const std::string prefix = "fingers[" + std::to_string(index) + "].";
  if (!node.IsMap()) {
    r.fail("'fingers[" + std::to_string(index) +
           "]' must be a map with keys direction_deg, "
           "contact_breadth_mm, polygon_mm, got " +
           YamlReader::describe(node));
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
           (poly.IsSequence() ? std::to_string(poly.size()) + " vertices"
                              : YamlReader::describe(poly)));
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
             (v.IsSequence() ? "a list of " + std::to_string(v.size()) + " numbers"
                             : YamlReader::describe(v)));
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
      refuseMetreLookingSizes(r, max_mm, depth_mm);
      if (type == "parallel") {
        return readMinGrip(
            r, root,
            HandModel::parallel(width_mm / 1000.0, breadth_mm / 1000.0, min_mm / 1000.0,
                                max_mm / 1000.0, depth_mm / 1000.0));
      }
      return readMinGrip(
          r, root,
          HandModel::threeFinger(width_mm / 1000.0, breadth_mm / 1000.0, min_mm / 1000.0,
                                 max_mm / 1000.0, depth_mm / 1000.0));
    }
    if (type == "polygon") {
      r.checkKeys(root, kPolygonKeys, "", "a polygon hand");
      double min_mm, max_mm, depth_mm;
      readOpenings(r, root, min_mm, max_mm, depth_mm);
      double symmetry_deg = 360.0;
      if (root["symmetry_deg"].IsDefined()) {
        symmetry_deg = r.positive(root, "symmetry_deg");
        if (symmetry_deg > 360.0) {
          r.fail("key 'symmetry_deg' must be in (0, 360] degrees, got " +
                 formatNumber(symmetry_deg));
        }
      }
      const YAML::Node fingers = root["fingers"];
      if (!fingers.IsDefined()) r.fail("missing key 'fingers' (a list of at least one finger)");
      if (!fingers.IsSequence() || fingers.size() == 0) {
        r.fail(
            "key 'fingers' must be a list of at least one finger, got " +
            (fingers.IsSequence() ? std::string("an empty list") : YamlReader::describe(fingers)));
      }
      if (fingers.size() > kMaxFingers) {
        r.fail("key 'fingers' has " + std::to_string(fingers.size()) + " fingers; at most " +
               std::to_string(kMaxFingers) + " are supported");
      }
      std::size_t total_vertices = 0;
      for (const YAML::Node& finger : fingers) {
        if (!finger.IsMap()) continue;
        const YAML::Node poly =
            finger["polygon_mm"];  // invalid when missing: check IsDefined first
        if (poly.IsDefined() && poly.IsSequence()) total_vertices += poly.size();
      }
      if (total_vertices > kMaxTotalVertices) {
        r.fail("the fingers have " + std::to_string(total_vertices) +
               " vertices in all (keys polygon_mm); at most " + std::to_string(kMaxTotalVertices) +
               " in all and " + std::to_string(kMaxPolygonVertices) +
               " per finger are supported (simplify the outlines)");
      }
      std::vector<Finger> list;
      for (std::size_t i = 0; i < fingers.size(); ++i) list.push_back(readFinger(r, fingers[i], i));
      refuseMetreLookingSizes(r, max_mm, depth_mm);
      return readMinGrip(r, root,
                         HandModel::polygon(std::move(list), min_mm / 1000.0, max_mm / 1000.0,
                                            depth_mm / 1000.0, symmetry_deg * kPi / 180.0));
    }
  } catch (const std::invalid_argument& e) {
    r.fail(std::string("invalid hand: ") + e.what());
  }
  r.fail("key 'type' must be one of " + valid_types + ", got '" + type + "'");
}

/// Counts the YAML documents in @p text, stopping at @p limit: every call of
/// Parser::HandleNextDocument() is bounded, the loop over them is not.
class DocumentCounter final : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

int countDocumentsUpTo(const std::string& text, int limit) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  DocumentCounter counter;
  int documents = 0;
  while (documents < limit && parser.HandleNextDocument(counter)) ++documents;
  return documents;
}

}  // namespace

// ---------------------------------------------------------------------------

HandModel HandModel::fromFile(const std::string& path) {
  // Regular files of at most 1 MiB only (not /dev/zero, a pipe or a directory).
  return fromYamlString(detail::readSmallInput(path, "hand file", detail::kMaxHandFileBytes), path);
}

HandModel HandModel::fromYamlString(const std::string& yaml_text, const std::string& source_name) {
  const YamlReader reader(source_name);
  YAML::Node root;
  try {
    // Not YAML::LoadAll(): yaml-cpp 0.7 (Debian 12) accepts some malformed
    // text (e.g. a line that starts with " ,") and then returns empty
    // documents forever, so LoadAll() never ends (jbeder/yaml-cpp PR 1319;
    // found by fuzz_hand_yaml). The first document is loaded, and a second
    // one is looked for at most once.
    if (countDocumentsUpTo(yaml_text, 2) > 1) {
      reader.fail(
          "holds more than one YAML document (separated by '---'), or text after the "
          "first document that yaml-cpp cannot end; a hand file holds exactly one");
    }
    root = YAML::Load(yaml_text);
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
  if (min_grip_depth_m_ > 0)
    os << "min_grip_depth_mm: " << formatNumber(min_grip_depth_m_ * 1000.0) << "\n";
  if (type_ == HandType::Polygon) {
    os << "symmetry_deg: " << formatNumber(symmetry_period_rad_ * 180.0 / kPi) << "\n";
    os << "fingers:\n";
    for (const auto& f : fingers_) writeFinger(os, f);
  }
  return os.str();
}

}  // namespace graspability
