// Tests of hand_model.h: factories, YAML files (round trip and every error
// path), metric geometry against closed-form values, and eq. 13's detection error.

#include <graspability/graspability_estimation.h>
#include <graspability/hand/hand_model.h>
#include <graspability/ranking/metrics.h>

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using graspability::Finger;
using graspability::HandModel;
using graspability::HandState;
using graspability::HandType;
using graspability::Polygon2d;

constexpr double kPi = 3.14159265358979323846;
const std::string kHandsDir = std::string(GRASPABILITY_SOURCE_DIR) + "/hands/";

std::string errorOf(const std::string& yaml, const std::string& source = "hands/x.yaml") {
  try {
    HandModel::fromYamlString(yaml, source);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// Expects fromYamlString to throw std::runtime_error whose message names the
// source and contains every fragment.
void expectYamlError(const std::string& yaml, const std::vector<std::string>& fragments) {
  EXPECT_THROW(HandModel::fromYamlString(yaml, "hands/x.yaml"), std::runtime_error) << yaml;
  const std::string msg = errorOf(yaml);
  EXPECT_EQ(msg.rfind("hands/x.yaml: ", 0), 0u) << msg;
  for (const auto& f : fragments)
    EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
}

const std::string kParallelYaml =
    "type: parallel\nfinger_width_mm: 10\nfinger_breadth_mm: 20\nopening_min_mm: 20\n"
    "opening_max_mm: 60\ninsertion_depth_mm: 30\n";

std::string replaceLine(const std::string& yaml, const std::string& key,
                        const std::string& new_line) {
  std::string out;
  std::size_t pos = 0;
  while (pos < yaml.size()) {
    const std::size_t end = yaml.find('\n', pos);
    const std::string line = yaml.substr(pos, end - pos);
    if (line.rfind(key + ":", 0) == 0) {
      if (!new_line.empty()) out += new_line + "\n";
    } else {
      out += line + "\n";
    }
    pos = end + 1;
  }
  return out;
}

const std::string kPolygonYaml =
    "type: polygon\nopening_min_mm: 20\nopening_max_mm: 60\ninsertion_depth_mm: 30\n"
    "symmetry_deg: 180\nfingers:\n"
    "  - direction_deg: 0\n    contact_breadth_mm: 16\n"
    "    polygon_mm: [[0, -8], [6, -12], [14, -12], [14, 12], [6, 12], [0, 8]]\n"
    "  - direction_deg: 180\n    contact_breadth_mm: 16\n"
    "    polygon_mm: [[0, -8], [6, -12], [14, -12], [14, 12], [6, 12], [0, 8]]\n";

std::string polygonHandWithFinger(const std::string& finger_text) {
  return "type: polygon\nopening_min_mm: 20\nopening_max_mm: 60\ninsertion_depth_mm: "
         "30\nfingers:\n" +
         finger_text;
}

Polygon2d rectangle(double w, double b) {
  return {{0, -b / 2}, {w, -b / 2}, {w, b / 2}, {0, b / 2}};
}

// ---------------------------------------------------------------------------
// Factories

TEST(HandModel, ParallelFields) {
  const HandModel h = HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
  EXPECT_EQ(h.type(), HandType::Parallel);
  EXPECT_EQ(h.typeName(), "parallel");
  ASSERT_EQ(h.fingers().size(), 2u);
  EXPECT_DOUBLE_EQ(h.fingers()[0].direction_rad, 0.0);
  EXPECT_DOUBLE_EQ(h.fingers()[1].direction_rad, kPi);
  for (const auto& f : h.fingers()) {
    EXPECT_DOUBLE_EQ(f.contact_breadth_m, 0.02);
    EXPECT_NEAR(std::abs(graspability::polygonArea(f.polygon_m)), 0.01 * 0.02, 1e-15);
  }
  EXPECT_DOUBLE_EQ(h.symmetryPeriod_rad(), kPi);
  EXPECT_DOUBLE_EQ(h.fingerWidth_m(), 0.01);
  EXPECT_DOUBLE_EQ(h.fingerBreadth_m(), 0.02);
  EXPECT_DOUBLE_EQ(h.openingMin_m(), 0.02);
  EXPECT_DOUBLE_EQ(h.openingMax_m(), 0.06);
  EXPECT_DOUBLE_EQ(h.insertionDepth_m(), 0.03);
  // Farthest corner at the largest opening: (d/2 + w, b/2).
  EXPECT_NEAR(h.maxRadius_m(), std::hypot(0.03 + 0.01, 0.01), 1e-15);
}

TEST(HandModel, ThreeFingerFields) {
  const HandModel h = HandModel::threeFinger(0.01, 0.015, 0.02, 0.06, 0.03);
  EXPECT_EQ(h.type(), HandType::ThreeFinger);
  EXPECT_EQ(h.typeName(), "three_finger");
  ASSERT_EQ(h.fingers().size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(h.fingers()[i].direction_rad, i * 2 * kPi / 3, 1e-15);
  EXPECT_NEAR(h.symmetryPeriod_rad(), 2 * kPi / 3, 1e-15);
  EXPECT_NEAR(h.maxRadius_m(), std::hypot(0.03 + 0.01, 0.0075), 1e-15);
}

TEST(HandModel, PolygonFieldsFromShippedExample) {
  const HandModel h = HandModel::fromFile(kHandsDir + "polygon_example.yaml");
  EXPECT_EQ(h.type(), HandType::Polygon);
  EXPECT_EQ(h.typeName(), "polygon");
  ASSERT_EQ(h.fingers().size(), 2u);
  EXPECT_NEAR(h.symmetryPeriod_rad(), kPi, 1e-15);
  EXPECT_NEAR(h.fingerWidth_m(), 0.014, 1e-15);    // largest radial extent
  EXPECT_NEAR(h.fingerBreadth_m(), 0.016, 1e-15);  // largest contact breadth
  EXPECT_NEAR(h.maxRadius_m(), std::hypot(0.03 + 0.014, 0.012), 1e-15);
}

TEST(HandModel, PolygonDefaultSymmetryIsFullTurn) {
  const HandModel h = HandModel::fromYamlString(
      polygonHandWithFinger("  - direction_deg: 30\n    contact_breadth_mm: 5\n"
                            "    polygon_mm: [[0, -3], [4, 0], [0, 3]]\n"));
  EXPECT_NEAR(h.symmetryPeriod_rad(), 2 * kPi, 1e-15);
  EXPECT_NEAR(h.fingers()[0].direction_rad, kPi / 6, 1e-15);
}

TEST(HandModel, FactoriesRejectBadValuesNamingTheParameter) {
  struct Case {
    double w, b, lo, hi, depth;
    std::string name;
  };
  const double nan = std::nan("");
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Case> cases = {
      {-0.01, 0.02, 0.02, 0.06, 0.03, "finger_width_m"},
      {0, 0.02, 0.02, 0.06, 0.03, "finger_width_m"},
      {nan, 0.02, 0.02, 0.06, 0.03, "finger_width_m"},
      {0.01, 0, 0.02, 0.06, 0.03, "finger_breadth_m"},
      {0.01, inf, 0.02, 0.06, 0.03, "finger_breadth_m"},
      {0.01, 0.02, -1, 0.06, 0.03, "opening_min_m"},
      {0.01, 0.02, 0.02, nan, 0.03, "opening_max_m"},
      {0.01, 0.02, 0.02, 0.06, 0, "insertion_depth_m"},
      {0.01, 0.02, 0.07, 0.06, 0.03, "opening_min_m (0.07) must not exceed opening_max_m"},
      // Finite but absurd sizes: a 200 m finger, and one whose radius overflows.
      {200, 0.02, 0.02, 0.06, 0.03, "at most 100 m is supported"},
      {1e230, 0.02, 0.02, 0.06, 0.03, "reaches inf m from its centre"},
      {0.01, 0.02, 0.02, 300, 0.03, "at most 100 m is supported"},
  };
  for (const auto& c : cases) {
    for (int kind = 0; kind < 2; ++kind) {
      try {
        if (kind == 0) {
          HandModel::parallel(c.w, c.b, c.lo, c.hi, c.depth);
        } else {
          HandModel::threeFinger(c.w, c.b, c.lo, c.hi, c.depth);
        }
        ADD_FAILURE() << "no throw for " << c.name;
      } catch (const std::invalid_argument& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("graspability::HandModel::"), std::string::npos) << msg;
        EXPECT_NE(msg.find(c.name), std::string::npos) << msg;
      }
    }
  }
}

TEST(HandModel, PolygonFactoryRejectsBadFingers) {
  const Polygon2d good = rectangle(0.01, 0.02);
  auto expectError = [](std::vector<Finger> fingers, double period, const std::string& fragment) {
    try {
      HandModel::polygon(std::move(fingers), 0.02, 0.06, 0.03, period);
      ADD_FAILURE() << "no throw, expected " << fragment;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expectError({}, 2 * kPi, "finger list is empty");
  expectError({Finger{0, {{0, 0}, {0.01, 0}}, 0.01}}, 2 * kPi, "at least 3 vertices");
  expectError({Finger{0, {{0, 0}, {0.01, 0}, {0.02, 0}}, 0.01}}, 2 * kPi, "zero area");
  expectError({Finger{0, {{0, 0}, {0.01, std::nan("")}, {0.0, 0.01}}, 0.01}}, 2 * kPi,
              "not finite");
  expectError({Finger{0, {{-0.001, -0.01}, {0.01, -0.01}, {0.01, 0.01}}, 0.01}}, 2 * kPi, "x >= 0");
  expectError({Finger{0, {{0, 0}, {0.01, 0.01}, {0.01, 0}, {0, 0.01}}, 0.01}}, 2 * kPi,
              "not simple");
  expectError({Finger{0, good, 0}}, 2 * kPi, "contact_breadth_m");
  expectError({Finger{std::nan(""), good, 0.01}}, 2 * kPi, "direction_rad");
  expectError({Finger{0, good, 0.01}}, 0, "symmetry_period_rad");
  expectError({Finger{0, good, 0.01}}, 7.0, "symmetry_period_rad");
  expectError({Finger{0, good, 0.01}}, 1.0, "must divide 2π");
  // Claimed 180° symmetry, but the fingers are 90° apart.
  expectError({Finger{0, good, 0.02}, Finger{kPi / 2, good, 0.02}}, kPi, "not symmetric");
  // Claimed 180° symmetry, fingers opposite but of different shapes.
  expectError({Finger{0, good, 0.02}, Finger{kPi, rectangle(0.012, 0.02), 0.02}}, kPi,
              "not symmetric");
  // A reversed vertex order of the same shape is the same finger.
  Polygon2d reversed(good.rbegin(), good.rend());
  EXPECT_NO_THROW(HandModel::polygon({Finger{0, good, 0.02}, Finger{kPi, reversed, 0.02}}, 0.02,
                                     0.06, 0.03, kPi));
}

// ---------------------------------------------------------------------------
// YAML files

TEST(HandYaml, ShippedParallelEqualsDefaultHand) {
  const HandModel h = HandModel::fromFile(kHandsDir + "parallel.yaml");
  EXPECT_EQ(h, graspability::defaultParallelHand());
  EXPECT_EQ(h, HandModel::parallel(0.010, 0.020, 0.020, 0.060, 0.030));
}

TEST(HandYaml, ShippedThreeFinger) {
  const HandModel h = HandModel::fromFile(kHandsDir + "three_finger.yaml");
  EXPECT_EQ(h, HandModel::threeFinger(0.010, 0.015, 0.020, 0.060, 0.030));
  EXPECT_NE(h, HandModel::parallel(0.010, 0.015, 0.020, 0.060, 0.030));
}

TEST(HandYaml, RoundTripBuiltInHands) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.001, 0.1);
  for (int i = 0; i < 50; ++i) {
    const double lo = u(rng), hi = lo + u(rng);
    const HandModel p = HandModel::parallel(u(rng), u(rng), lo, hi, u(rng));
    const HandModel t = HandModel::threeFinger(u(rng), u(rng), lo, hi, u(rng));
    EXPECT_EQ(HandModel::fromYamlString(p.toYamlString()), p) << p.toYamlString();
    EXPECT_EQ(HandModel::fromYamlString(t.toYamlString()), t) << t.toYamlString();
  }
}

TEST(HandYaml, RoundTripPolygonHand) {
  const HandModel shipped = HandModel::fromFile(kHandsDir + "polygon_example.yaml");
  EXPECT_EQ(HandModel::fromYamlString(shipped.toYamlString()), shipped);
  // Irregular values: three fingers 120° apart with a non-round triangle, P = 120°.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 0.02);
  for (int trial = 0; trial < 20; ++trial) {
    const Polygon2d tri = {
        {0, -u(rng) - 0.001}, {u(rng) + 0.003, 0.0001 * trial}, {0, u(rng) + 0.001}};
    const double breadth = u(rng) + 0.001, dir0 = u(rng) * 100;
    std::vector<Finger> fingers;
    for (int k = 0; k < 3; ++k) fingers.push_back(Finger{dir0 + k * 2 * kPi / 3, tri, breadth});
    const HandModel h = HandModel::polygon(fingers, 0.013, 0.047, 0.021, 2 * kPi / 3);
    const HandModel back = HandModel::fromYamlString(h.toYamlString());
    EXPECT_EQ(back, h) << h.toYamlString();
    // A vertex moved by 1 µm makes a different hand.
    const HandModel asymmetric = HandModel::polygon(fingers, 0.013, 0.047, 0.021, 2 * kPi);
    fingers[0].polygon_m[1].x() += 1e-6;
    EXPECT_NE(HandModel::polygon(fingers, 0.013, 0.047, 0.021, 2 * kPi), asymmetric);
  }
}

TEST(HandYaml, EqualityComparesEveryField) {
  const HandModel a = HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
  EXPECT_EQ(a, HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03));
  EXPECT_NE(a, HandModel::parallel(0.011, 0.02, 0.02, 0.06, 0.03));
  EXPECT_NE(a, HandModel::parallel(0.01, 0.021, 0.02, 0.06, 0.03));
  EXPECT_NE(a, HandModel::parallel(0.01, 0.02, 0.021, 0.06, 0.03));
  EXPECT_NE(a, HandModel::parallel(0.01, 0.02, 0.02, 0.061, 0.03));
  EXPECT_NE(a, HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.031));
  EXPECT_NE(a, HandModel::threeFinger(0.01, 0.02, 0.02, 0.06, 0.03));
  // The same fingers as a polygon hand are a different type.
  EXPECT_NE(a, HandModel::polygon(a.fingers(), 0.02, 0.06, 0.03, kPi));
}

TEST(HandYaml, MissingFile) {
  const std::string path = kHandsDir + "does_not_exist.yaml";
  EXPECT_THROW(HandModel::fromFile(path), std::runtime_error);
  try {
    HandModel::fromFile(path);
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
}

TEST(HandYaml, DirectoryIsNotAHandFile) {
  try {
    HandModel::fromFile(kHandsDir);
    ADD_FAILURE() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
}

TEST(HandYaml, FromFileNamesTheFileInValueErrors) {
  const std::string path = testing::TempDir() + "graspability_bad_hand.yaml";
  {
    std::ofstream out(path);
    out << replaceLine(kParallelYaml, "finger_width_mm", "finger_width_mm: -3");
  }
  try {
    HandModel::fromFile(path);
    ADD_FAILURE() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ": key 'finger_width_mm' must be a positive number of millimetres, got '-3'");
  }
  std::remove(path.c_str());
}

// yaml-cpp 0.7's LoadAll() never returns on these (it yields empty documents
// forever after the malformed line); fuzz_hand_yaml found it. The reader must
// end with an error, not hang (ctest's timeout would catch a hang here).
TEST(HandYaml, TextThatYamlCppCannotEndIsAnErrorNotAHang) {
  for (const std::string& text : {std::string(" ,"), std::string("# a comment\n , [14, -12]\n")}) {
    try {
      (void)HandModel::fromYamlString(text, "comma.yaml");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("comma.yaml"), std::string::npos) << e.what();
    }
  }
}

TEST(HandYaml, UnparsableYaml) {
  expectYamlError("type: [parallel\nfinger_width_mm: 3\n", {"not valid YAML"});
}

TEST(HandYaml, NotAMap) {
  expectYamlError("- 1\n- 2\n", {"must be a YAML map", "a sequence"});
  expectYamlError("just a scalar\n", {"must be a YAML map"});
  expectYamlError("", {"must be a YAML map"});
}

TEST(HandYaml, TypeErrors) {
  expectYamlError(replaceLine(kParallelYaml, "type", "type: gripper"),
                  {"key 'type'", "parallel, three_finger, polygon", "'gripper'"});
  expectYamlError(replaceLine(kParallelYaml, "type", ""),
                  {"missing key 'type'", "parallel, three_finger, polygon"});
  expectYamlError(replaceLine(kParallelYaml, "type", "type: [parallel]"),
                  {"key 'type'", "a sequence"});
}

TEST(HandYaml, BuiltInKeyErrors) {
  for (const std::string type : {"parallel", "three_finger"}) {
    const std::string base = replaceLine(kParallelYaml, "type", "type: " + type);
    EXPECT_NO_THROW(HandModel::fromYamlString(base));
    for (const std::string key : {"finger_width_mm", "finger_breadth_mm", "opening_min_mm",
                                  "opening_max_mm", "insertion_depth_mm"}) {
      SCOPED_TRACE(type + " " + key);
      expectYamlError(replaceLine(base, key, ""),
                      {"missing key '" + key + "'", "positive number of millimetres"});
      expectYamlError(replaceLine(base, key, key + ": abc"), {"key '" + key + "'", "got 'abc'"});
      expectYamlError(replaceLine(base, key, key + ": [1, 2]"),
                      {"key '" + key + "'", "a sequence"});
      expectYamlError(replaceLine(base, key, key + ":"), {"key '" + key + "'", "null"});
      expectYamlError(replaceLine(base, key, key + ": .nan"),
                      {"key '" + key + "'", "finite", ".nan"});
      expectYamlError(replaceLine(base, key, key + ": .inf"),
                      {"key '" + key + "'", "finite", ".inf"});
      expectYamlError(replaceLine(base, key, key + ": -3"),
                      {"key '" + key + "'", "positive", "got '-3'"});
      expectYamlError(replaceLine(base, key, key + ": 0"),
                      {"key '" + key + "'", "positive", "got '0'"});
    }
    // A size in metres where millimetres are expected is caught (fuzz
    // regression huge-finger-width-overflows-radius.yaml: 3.3e233 mm).
    expectYamlError(replaceLine(base, "finger_width_mm", "finger_width_mm: 3.3e233"),
                    {"at most 100 m is supported", "millimetres"});
    expectYamlError(replaceLine(base, "opening_max_mm", "opening_max_mm: 250000"),
                    {"at most 100 m is supported"});
    expectYamlError(replaceLine(base, "opening_min_mm", "opening_min_mm: 61"),
                    {"'opening_min_mm' (61) must not exceed 'opening_max_mm' (60)"});
    expectYamlError(base + "finger_widht_mm: 10\n", {"unknown key 'finger_widht_mm'", "valid keys",
                                                     "finger_width_mm", "insertion_depth_mm"});
    // Polygon-only keys are unknown for built-in hands.
    expectYamlError(base + "symmetry_deg: 180\n", {"unknown key 'symmetry_deg'"});
  }
}

TEST(HandYaml, PolygonKeyErrors) {
  EXPECT_NO_THROW(HandModel::fromYamlString(kPolygonYaml));
  expectYamlError(replaceLine(kPolygonYaml, "symmetry_deg", "symmetry_deg: 0"),
                  {"key 'symmetry_deg'", "positive"});
  expectYamlError(replaceLine(kPolygonYaml, "symmetry_deg", "symmetry_deg: 400"),
                  {"key 'symmetry_deg'", "(0, 360]", "400"});
  expectYamlError(replaceLine(kPolygonYaml, "symmetry_deg", "symmetry_deg: 100"),
                  {"must divide 2π"});
  expectYamlError(replaceLine(kPolygonYaml, "symmetry_deg", "symmetry_deg: 90"), {"not symmetric"});
  expectYamlError(replaceLine(kPolygonYaml, "symmetry_deg", "symmetry_deg: x"),
                  {"key 'symmetry_deg'", "degrees"});
  expectYamlError(replaceLine(kPolygonYaml, "opening_max_mm", ""),
                  {"missing key 'opening_max_mm'"});
  expectYamlError(kPolygonYaml + "finger_width_mm: 3\n",
                  {"unknown key 'finger_width_mm'", "fingers"});
  const std::string head =
      "type: polygon\nopening_min_mm: 20\nopening_max_mm: 60\ninsertion_depth_mm: 30\n";
  expectYamlError(head, {"missing key 'fingers'"});
  expectYamlError(head + "fingers: []\n", {"key 'fingers'", "an empty list"});
  expectYamlError(head + "fingers: 3\n", {"key 'fingers'", "'3'"});
}

TEST(HandYaml, PolygonFingerErrors) {
  auto finger = [](const std::string& dir, const std::string& breadth, const std::string& poly) {
    std::string s = "  - ";
    bool first = true;
    for (const auto& line : {dir, breadth, poly}) {
      if (line.empty()) continue;
      s += (first ? "" : "    ") + line + "\n";
      first = false;
    }
    return polygonHandWithFinger(s);
  };
  const std::string dir = "direction_deg: 0", br = "contact_breadth_mm: 10",
                    poly = "polygon_mm: [[0, -5], [10, -5], [10, 5], [0, 5]]";
  EXPECT_NO_THROW(HandModel::fromYamlString(finger(dir, br, poly)));
  expectYamlError(finger("", br, poly), {"missing key 'fingers[0].direction_deg'", "degrees"});
  expectYamlError(finger("direction_deg: left", br, poly),
                  {"key 'fingers[0].direction_deg'", "'left'"});
  expectYamlError(finger("direction_deg: .inf", br, poly),
                  {"key 'fingers[0].direction_deg'", "finite"});
  expectYamlError(finger(dir, "", poly), {"missing key 'fingers[0].contact_breadth_mm'"});
  expectYamlError(finger(dir, "contact_breadth_mm: 0", poly),
                  {"key 'fingers[0].contact_breadth_mm'", "positive"});
  expectYamlError(finger(dir, "contact_breadth_mm: -1", poly),
                  {"key 'fingers[0].contact_breadth_mm'", "'-1'"});
  expectYamlError(finger(dir, br, ""), {"missing key 'fingers[0].polygon_mm'"});
  expectYamlError(finger(dir, br, "polygon_mm: [[0, -5], [10, 5]]"),
                  {"key 'fingers[0].polygon_mm'", "at least 3", "2 vertices"});
  expectYamlError(finger(dir, br, "polygon_mm: 5"), {"key 'fingers[0].polygon_mm'", "at least 3"});
  expectYamlError(finger(dir, br, "polygon_mm: [[0, -5], [10, 5, 1], [0, 5]]"),
                  {"key 'fingers[0].polygon_mm[1]'", "[x, y]", "3 numbers"});
  expectYamlError(finger(dir, br, "polygon_mm: [[0, -5], [10, a], [0, 5]]"),
                  {"key 'fingers[0].polygon_mm[1][1]'", "'a'"});
  expectYamlError(finger(dir, br, "polygon_mm: [[0, -5], [10, .nan], [0, 5]]"),
                  {"key 'fingers[0].polygon_mm[1][1]'", "finite"});
  expectYamlError(finger(dir, br, "polygon_mm: [[-1, -5], [10, 0], [0, 5]]"),
                  {"key 'fingers[0].polygon_mm[0]'", "x >= 0", "outside the gap"});
  expectYamlError(finger(dir, br, "polygon_mm: [[0, 0], [5, 0], [10, 0]]"),
                  {"finger 0", "zero area"});
  expectYamlError(finger(dir, br, "polygon_mm: [[0, 0], [10, 10], [10, 0], [0, 10]]"),
                  {"finger 0", "not simple"});
  expectYamlError(
      finger(dir, br, poly) + "    grip_mm: 3\n",
      {"unknown key 'fingers[0].grip_mm'", "direction_deg, contact_breadth_mm, polygon_mm"});
  expectYamlError(polygonHandWithFinger("  - 3\n"), {"'fingers[0]' must be a map"});
}

// ---------------------------------------------------------------------------
// Geometry

TEST(HandGeometry, ParallelContactRectangle) {
  const HandModel h = HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
  for (double d : {0.02, 0.037, 0.06}) {
    for (double theta : {0.0, 0.3, 1.7, -2.5}) {
      const Polygon2d c = h.contactPolygon({d, theta});
      ASSERT_EQ(c.size(), 4u);
      EXPECT_NEAR(graspability::polygonArea(c), d * 0.02, 1e-15);  // positive: counter-clockwise
      // In the rotated frame the corners are (±d/2, ±b/2).
      const Eigen::Rotation2Dd inv(-theta);
      for (const auto& p : c) {
        const Eigen::Vector2d q = inv * p;
        EXPECT_NEAR(std::abs(q.x()), d / 2, 1e-15);
        EXPECT_NEAR(std::abs(q.y()), 0.01, 1e-15);
      }
    }
  }
}

TEST(HandGeometry, ThreeFingerContactHexagon) {
  for (double b : {0.005, 0.015, 0.02}) {
    const HandModel h = HandModel::threeFinger(0.01, b, 0.02, 0.06, 0.03);
    for (double d : {0.02, 0.04, 0.06}) {
      const double r = d / 2;
      // Contact edges lie on the sides of an equilateral triangle of inradius r
      // (area 3√3 r²); the hull cuts its three corners, each a 60° triangle
      // whose two sides are (half side − b/2) = √3 r − b/2 long.
      const double corner = std::sqrt(3.0) * r - b / 2;
      const double expected =
          3 * std::sqrt(3.0) * r * r - 3 * (std::sqrt(3.0) / 4) * corner * corner;
      for (double theta : {0.0, 0.4, 2.0}) {
        const Polygon2d c = h.contactPolygon({d, theta});
        EXPECT_EQ(c.size(), 6u);
        EXPECT_NEAR(graspability::polygonArea(c), expected, 1e-14);
      }
    }
  }
}

TEST(HandGeometry, FingerPolygonsAtState) {
  const HandModel h = HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
  const auto at0 = h.fingerPolygons({0.04, 0.0});
  ASSERT_EQ(at0.size(), 2u);
  for (const auto& p : at0[0]) {
    EXPECT_GE(p.x(), 0.02 - 1e-15);
    EXPECT_LE(p.x(), 0.03 + 1e-15);
    EXPECT_LE(std::abs(p.y()), 0.01 + 1e-15);
  }
  for (const auto& p : at0[1]) {
    EXPECT_GE(p.x(), -0.03 - 1e-15);
    EXPECT_LE(p.x(), -0.02 + 1e-15);
  }
  // At 90° finger 0 is at +y.
  const auto at90 = h.fingerPolygons({0.04, kPi / 2});
  for (const auto& p : at90[0]) {
    EXPECT_GE(p.y(), 0.02 - 1e-15);
    EXPECT_LE(std::abs(p.x()), 0.01 + 1e-15);
  }
}

TEST(HandGeometry, FingertipsAreContactEdgeCentres) {
  const HandModel h3 = HandModel::threeFinger(0.01, 0.015, 0.02, 0.06, 0.03);
  const HandModel p = HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
  const HandModel g = HandModel::fromFile(kHandsDir + "polygon_example.yaml");
  for (const HandModel* h : {&p, &h3, &g}) {
    for (double d : {0.02, 0.05}) {
      for (double theta : {0.0, 0.9, -2.2}) {
        const HandState s{d, theta};
        const auto tips = h->fingertipPositions(s);
        const auto polys = h->fingerPolygons(s);
        ASSERT_EQ(tips.size(), h->fingers().size());
        for (std::size_t i = 0; i < tips.size(); ++i) {
          const double a = h->fingers()[i].direction_rad + theta;
          EXPECT_NEAR((tips[i] - d / 2 * Eigen::Vector2d(std::cos(a), std::sin(a))).norm(), 0,
                      1e-15);
          EXPECT_NEAR(tips[i].norm(), d / 2, 1e-15);
        }
        if (h != &g) {
          // Rectangle fingers: vertices 0 and 3 are the ends of the contact edge.
          for (std::size_t i = 0; i < tips.size(); ++i) {
            EXPECT_NEAR((tips[i] - 0.5 * (polys[i][0] + polys[i][3])).norm(), 0, 1e-15);
          }
        }
      }
    }
  }
}

TEST(HandGeometry, PolygonAreaSignAndValue) {
  const Polygon2d ccw = {{0, 0}, {2, 0}, {2, 1}, {0, 1}};
  const Polygon2d cw(ccw.rbegin(), ccw.rend());
  EXPECT_DOUBLE_EQ(graspability::polygonArea(ccw), 2.0);
  EXPECT_DOUBLE_EQ(graspability::polygonArea(cw), -2.0);
  EXPECT_DOUBLE_EQ(graspability::polygonArea({{0, 0}, {1, 1}}), 0.0);
  // L-shape (non-convex): 2×2 square minus a 1×1 corner.
  EXPECT_DOUBLE_EQ(graspability::polygonArea({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}}),
                   3.0);
}

// ---------------------------------------------------------------------------
// Detection error (eq. 13)

TEST(DetectionError, SwappedFingerOrderIsSameGrasp) {
  const HandModel h = HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
  const auto a = h.fingertipPositions({0.04, 0.3});
  const auto b = h.fingertipPositions({0.04, 0.3 + kPi});  // same grasp, fingers swapped
  EXPECT_NEAR((a[0] - b[1]).norm(), 0, 1e-15);
  EXPECT_GT((a[0] - b[0]).norm(), 0.039);
  EXPECT_NEAR(graspability::detectionError(a, b), 0.0, 1e-15);
  EXPECT_NEAR(graspability::detectionError(a, a), 0.0, 0.0);
}

TEST(DetectionError, MatchesEquation13) {
  const std::vector<Eigen::Vector2d> r = {{0, 0}, {0.04, 0}};
  const std::vector<Eigen::Vector2d> a = {{0.003, 0.004}, {0.04, -0.002}};
  EXPECT_NEAR(graspability::detectionError(r, a), std::sqrt(0.005 * 0.005 + 0.002 * 0.002), 1e-15);
  // Swapped detection: the better correspondence is used.
  const std::vector<Eigen::Vector2d> swapped = {a[1], a[0]};
  EXPECT_NEAR(graspability::detectionError(r, swapped), std::sqrt(0.005 * 0.005 + 0.002 * 0.002),
              1e-15);
}

TEST(DetectionError, ThreeFingerCyclicShiftsOnly) {
  const HandModel h = HandModel::threeFinger(0.01, 0.015, 0.02, 0.06, 0.03);
  const auto a = h.fingertipPositions({0.04, 0.2});
  const auto shifted = h.fingertipPositions({0.04, 0.2 + 2 * kPi / 3});
  EXPECT_NEAR(graspability::detectionError(a, shifted), 0.0, 1e-15);
  // A mirrored order is not a rotation of the hand: brute force over cyclic shifts.
  const std::vector<Eigen::Vector2d> mirrored = {a[0], a[2] + Eigen::Vector2d(0.001, 0), a[1]};
  double best = 1e9;
  for (int s = 0; s < 3; ++s) {
    double sum = 0;
    for (int i = 0; i < 3; ++i) sum += (a[i] - mirrored[(i + s) % 3]).squaredNorm();
    best = std::min(best, std::sqrt(sum));
  }
  EXPECT_GT(best, 0.01);
  EXPECT_NEAR(graspability::detectionError(a, mirrored), best, 1e-15);
}

TEST(DetectionError, RejectsMismatchedSizes) {
  const std::vector<Eigen::Vector2d> two = {{0, 0}, {1, 0}}, three = {{0, 0}, {1, 0}, {2, 0}}, none;
  EXPECT_THROW(graspability::detectionError(two, three), std::invalid_argument);
  EXPECT_THROW(graspability::detectionError(none, none), std::invalid_argument);
  try {
    graspability::detectionError(two, three);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("2 reference and 3 detected"), std::string::npos)
        << e.what();
  }
}

}  // namespace
