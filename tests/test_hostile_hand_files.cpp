// Hostile hand files at the library level: every key missing, negative,
// zero, non-numeric, a list, null, not finite; openings swapped; polygon hands
// broken in every field. Every case asserts the exception type and a message
// naming the file or the key and the problem.
#include <graspability/hand/hand_model.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "support/hostile_files.h"

namespace gr = graspability;
using gr::test::messageOf;
using gr::test::scratch;
using gr::test::writeFile;

namespace {

constexpr double kDeg = M_PI / 180.0;

// ---------------------------------------------------------------------------
// Hand files: every key missing, negative, zero, non-numeric, a list, null,
// not finite; openings swapped; polygon hands broken in every field.

const std::string kParallel =
    "type: parallel\nfinger_width_mm: 10\nfinger_breadth_mm: 20\nopening_min_mm: 20\n"
    "opening_max_mm: 60\ninsertion_depth_mm: 30\n";

// kParallel with the line of `key` replaced by `line` ("" removes it).
std::string withLine(const std::string& yaml, const std::string& key, const std::string& line) {
  std::string out;
  std::size_t pos = 0;
  while (pos < yaml.size()) {
    const std::size_t end = yaml.find('\n', pos);
    const std::string current = yaml.substr(pos, end - pos);
    out += current.rfind(key + ":", 0) == 0 ? (line.empty() ? "" : line + "\n") : current + "\n";
    pos = end + 1;
  }
  return out;
}

std::string handError(const std::string& yaml) {
  const std::string msg =
      messageOf<std::runtime_error>([&] { gr::HandModel::fromYamlString(yaml, "hostile.yaml"); });
  EXPECT_EQ(msg.rfind("hostile.yaml: ", 0), 0u) << msg;
  return msg;
}

TEST(HostileHandFile, EveryBuiltInKeyMissingOrBad) {
  for (const std::string type : {"parallel", "three_finger"}) {
    const std::string base = withLine(kParallel, "type", "type: " + type);
    for (const std::string key : {"finger_width_mm", "finger_breadth_mm", "opening_min_mm",
                                  "opening_max_mm", "insertion_depth_mm"}) {
      SCOPED_TRACE(type + " " + key);
      EXPECT_CONTAINS(handError(withLine(base, key, "")), "missing key '" + key + "'");
      const std::string positive = "key '" + key + "' must be a positive number of millimetres";
      const struct {
        const char* value;
        const char* shown;
      } bad[] = {{"-5", "got '-5'"},           {"0", "got '0'"},
                 {"abc", "got 'abc'"},         {"10mm", "got '10mm'"},
                 {"[1, 2]", "got a sequence"}, {"{a: 1}", "got a map"},
                 {"", "got nothing (null)"},   {".nan", "(finite)"},
                 {".inf", "(finite)"},         {"1e400", "got '1e400'"},
                 {"-.inf", "(finite)"}};
      for (const auto& b : bad) {
        const std::string msg = handError(withLine(base, key, key + ": " + b.value));
        EXPECT_CONTAINS(msg, positive);
        EXPECT_CONTAINS(msg, b.shown);
      }
    }
  }
}

TEST(HostileHandFile, SwappedOpenings) {
  const std::string yaml = withLine(withLine(kParallel, "opening_min_mm", "opening_min_mm: 60"),
                                    "opening_max_mm", "opening_max_mm: 20");
  EXPECT_CONTAINS(handError(yaml),
                  "key 'opening_min_mm' (60) must not exceed 'opening_max_mm' (20)");
}

TEST(HostileHandFile, TypeAndStructure) {
  EXPECT_CONTAINS(handError(withLine(kParallel, "type", "")), "missing key 'type'");
  EXPECT_CONTAINS(handError(withLine(kParallel, "type", "type: gripper")), "got 'gripper'");
  EXPECT_CONTAINS(handError(withLine(kParallel, "type", "type: [parallel]")), "got a sequence");
  EXPECT_CONTAINS(handError(kParallel + "finger_width_m: 0.01\n"), "unknown key 'finger_width_m'");
  EXPECT_CONTAINS(handError(""), "must be a YAML map");
  EXPECT_CONTAINS(handError("- 1\n- 2\n"), "must be a YAML map");
  EXPECT_CONTAINS(handError("type: [parallel\n"), "not valid YAML");
  EXPECT_CONTAINS(handError(kParallel + "finger_width_mm: 12\n"),
                  "duplicate key 'finger_width_mm'");
}

TEST(HostileHandFile, BinaryGarbageAndDeepNesting) {
  std::mt19937 rng(11);
  for (int round = 0; round < 20; ++round) {
    std::string garbage(256, '\0');
    for (char& c : garbage) c = static_cast<char>(rng() & 0xff);
    EXPECT_THROW(gr::HandModel::fromYamlString(garbage, "garbage.yaml"), std::runtime_error);
  }
  // Nesting far deeper than any hand file: refused, not a stack overflow.
  const std::string deep = "type: " + std::string(100000, '[') + std::string(100000, ']') + "\n";
  EXPECT_CONTAINS(handError(deep), "not valid YAML");
  const std::string deep_map = std::string(20000, '{') + std::string(20000, '}');
  EXPECT_CONTAINS(handError(deep_map), "not valid YAML");
}

TEST(HostileHandFile, FromFileNamesTheFile) {
  const std::string path =
      writeFile("bad_hand.yaml", withLine(kParallel, "finger_width_mm", "finger_width_mm: -1"));
  const std::string msg = messageOf<std::runtime_error>([&] { gr::HandModel::fromFile(path); });
  EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;
  EXPECT_CONTAINS(msg, "finger_width_mm");
  const std::string empty = writeFile("empty_hand.yaml", "");
  EXPECT_EQ(
      messageOf<std::runtime_error>([&] { gr::HandModel::fromFile(empty); }).rfind(empty + ": ", 0),
      0u);
  const std::string missing = (scratch() / "no_hand.yaml").string();
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::HandModel::fromFile(missing); }),
                  missing);
  EXPECT_CONTAINS(
      messageOf<std::runtime_error>([&] { gr::HandModel::fromFile(scratch().string()); }),
      "is a directory");
}

const std::string kFinger =
    "    contact_breadth_mm: 16\n    polygon_mm: [[0, -8], [14, -8], [14, 8], [0, 8]]\n";

std::string polygonHand(const std::string& fingers,
                        const std::string& extra = "symmetry_deg: 180\n") {
  return "type: polygon\nopening_min_mm: 20\nopening_max_mm: 60\ninsertion_depth_mm: 30\n" + extra +
         "fingers:\n" + fingers;
}

std::string twoFingers() {
  return "  - direction_deg: 0\n" + kFinger + "  - direction_deg: 180\n" + kFinger;
}

TEST(HostileHandFile, PolygonHandFields) {
  ASSERT_NO_THROW(gr::HandModel::fromYamlString(polygonHand(twoFingers())));
  EXPECT_CONTAINS(handError(polygonHand("")),
                  "key 'fingers' must be a list of at least one finger");
  EXPECT_CONTAINS(handError(polygonHand("[]\n")), "an empty list");
  EXPECT_CONTAINS(
      handError("type: polygon\nopening_min_mm: 20\nopening_max_mm: 60\ninsertion_depth_mm: 30\n"),
      "missing key 'fingers'");
  EXPECT_CONTAINS(handError(polygonHand("  - 3\n")), "'fingers[0]' must be a map");
  EXPECT_CONTAINS(
      handError(polygonHand(
          "  - contact_breadth_mm: 16\n    polygon_mm: [[0, 0], [1, 0], [1, 1]]\n", "")),
      "missing key 'fingers[0].direction_deg'");
  EXPECT_CONTAINS(handError(polygonHand("  - direction_deg: north\n" + kFinger, "")),
                  "key 'fingers[0].direction_deg' must be a number of degrees, got 'north'");
  for (const char* breadth : {"0", "-16", "x"}) {
    EXPECT_CONTAINS(handError(polygonHand(
                        "  - direction_deg: 0\n    contact_breadth_mm: " + std::string(breadth) +
                            "\n    polygon_mm: [[0, -8], [14, -8], [14, 8]]\n",
                        "")),
                    "key 'fingers[0].contact_breadth_mm' must be a positive number of millimetres");
  }
  const auto polygonError = [&](const std::string& polygon) {
    return handError(polygonHand(
        "  - direction_deg: 0\n    contact_breadth_mm: 16\n    polygon_mm: " + polygon + "\n", ""));
  };
  EXPECT_CONTAINS(polygonError("[[0, 0], [1, 1]]"), "got 2 vertices");
  EXPECT_CONTAINS(polygonError("3"), "must be a list of at least 3 [x, y] vertices");
  EXPECT_CONTAINS(polygonError("[[0, 0], [1, 0], [1]]"), "polygon_mm[2]' must be a vertex [x, y]");
  EXPECT_CONTAINS(polygonError("[[0, 0], [1, 0], [a, 1]]"), "polygon_mm[2][0]' must be a number");
  EXPECT_CONTAINS(polygonError("[[0, 0], [-1, 0], [1, 1]]"), "x = -1 mm < 0");
  EXPECT_CONTAINS(polygonError("[[0, 0], [2, 2], [2, 0], [0, 2]]"), "not simple");  // bow tie
  EXPECT_CONTAINS(polygonError("[[0, 0], [1, 1], [2, 2]]"), "zero area");
  EXPECT_CONTAINS(polygonError("[[0, 0], [1, 0], [1, .nan]]"), "(finite)");
  EXPECT_CONTAINS(polygonError("[[0, 0], [1, 0], [1, 1e400]]"),
                  "polygon_mm[2][1]' must be a number");
  for (const char* symmetry : {"0", "-90", "x"}) {
    EXPECT_CONTAINS(
        handError(polygonHand(twoFingers(), "symmetry_deg: " + std::string(symmetry) + "\n")),
        "key 'symmetry_deg' must be a positive number of degrees");
  }
  EXPECT_CONTAINS(handError(polygonHand(twoFingers(), "symmetry_deg: 400\n")),
                  "must be in (0, 360] degrees");
  EXPECT_CONTAINS(handError(polygonHand(twoFingers(), "symmetry_deg: 70\n")), "must divide 2π");
  EXPECT_CONTAINS(handError(polygonHand(twoFingers(), "symmetry_deg: 120\n")), "not symmetric");
}

TEST(HostileHandFile, OversizedPolygonsAreRefused) {
  // A polygon hand of 20001 vertices (a converted CAD outline gone wrong):
  // refused with the limit instead of a quadratic simplicity check.
  std::string polygon = "[[0, -1]";
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double t = M_PI * i / (n - 1) - M_PI / 2;
    polygon +=
        ", [" + std::to_string(10 * std::cos(t)) + ", " + std::to_string(10 * std::sin(t)) + "]";
  }
  polygon += "]";
  const std::string msg = handError(polygonHand(
      "  - direction_deg: 0\n    contact_breadth_mm: 2\n    polygon_mm: " + polygon + "\n", ""));
  EXPECT_CONTAINS(msg, "20001 vertices");
  EXPECT_CONTAINS(msg, "at most");
}

}  // namespace
