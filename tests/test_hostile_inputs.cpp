// Hostile inputs at the library level: what users' sensors and pipelines
// really produce (cut-off and forged files, NaN/Inf, millimetres, absurd
// resolutions and hands, broken hand files). Every case asserts the exact
// outcome: the exception type and a message naming the file and the problem,
// or compute() returning false (PCL_ERROR) / true with no grasp (PCL_WARN),
// or detection that works on the usable part and matches a clean reference.
#include <graspability/eigen_bank.h>
#include <graspability/graspability_estimation.h>
#include <graspability/hand_model.h>
#include <graspability/io.h>
#include <graspability/synthetic.h>

#include <gtest/gtest.h>
#include <pcl/common/transforms.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "support/grasp_checks.h"

namespace gr = graspability;
namespace fs = std::filesystem;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace {

constexpr double kDeg = M_PI / 180.0;
const float kNaN = std::numeric_limits<float>::quiet_NaN();
const float kInf = std::numeric_limits<float>::infinity();

// A fresh directory per test binary run for the files written here.
const fs::path& scratch() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() /
                 ("graspability_hostile_" + std::to_string(static_cast<long>(::getpid())));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

std::string writeFile(const std::string& name, const std::string& bytes) {
  const std::string path = (scratch() / name).string();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Runs `fn`, expects exception E, and returns its message ("" if none/other).
template <typename E, typename Fn>
std::string messageOf(Fn&& fn) {
  try {
    fn();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no exception";
  return "";
}

#define EXPECT_CONTAINS(text, fragment) \
  EXPECT_NE(std::string(text).find(fragment), std::string::npos) << "'" << (fragment) << "' not in: " << (text)
#define EXPECT_NOT_CONTAINS(text, fragment) \
  EXPECT_EQ(std::string(text).find(fragment), std::string::npos) << "'" << (fragment) << "' in: " << (text)

// ---------------------------------------------------------------------------
// PCD files.

std::string pcdHeader(const std::string& width, const std::string& height, const std::string& points,
                      const std::string& data) {
  return "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " + width +
         "\nHEIGHT " + height + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + points + "\nDATA " + data + "\n";
}

std::string binaryPoints(int n) {
  std::vector<float> xyz;
  for (int i = 0; i < n; ++i) {
    xyz.push_back(0.01f * static_cast<float>(i));
    xyz.push_back(0.02f);
    xyz.push_back(0.8f);
  }
  std::string out(xyz.size() * sizeof(float), '\0');
  std::memcpy(out.data(), xyz.data(), out.size());
  return out;
}

std::string asciiPoints(int n) {
  std::string out;
  for (int i = 0; i < n; ++i) out += std::to_string(0.01 * i) + " 0.02 0.8\n";
  return out;
}

std::string pcdError(const std::string& name, const std::string& bytes) {
  const std::string path = writeFile(name, bytes);
  const std::string msg = messageOf<std::runtime_error>([&] { gr::loadPcd(path); });
  EXPECT_CONTAINS(msg, path);
  return msg;
}

TEST(HostilePcd, WidthTimesHeightDiffersFromPoints) {
  const std::string msg = pcdError("wh.pcd", pcdHeader("4", "3", "10", "binary") + binaryPoints(12));
  EXPECT_CONTAINS(msg, "WIDTH × HEIGHT = 4 × 3 = 12 differs from POINTS 10");
}

TEST(HostilePcd, PointsLargerThanTheBinaryBody) {
  const std::string msg = pcdError("points.pcd", pcdHeader("1000", "1", "1000", "binary") + binaryPoints(10));
  EXPECT_CONTAINS(msg, "truncated");
  EXPECT_CONTAINS(msg, "1000 points × 12 bytes");
}

TEST(HostilePcd, ForgedPointCountNeverAllocates) {
  // 2^32 − 1 points × 12 bytes = 48 GiB declared in a 200-byte file.
  const std::string msg = pcdError("forged.pcd", pcdHeader("4294967295", "1", "4294967295", "binary") + binaryPoints(4));
  EXPECT_CONTAINS(msg, "truncated");
  const std::string ascii = pcdError("forged_ascii.pcd", pcdHeader("4294967295", "1", "4294967295", "ascii") + asciiPoints(4));
  EXPECT_CONTAINS(ascii, "truncated");
}

TEST(HostilePcd, HeaderOnly) {
  for (const char* data : {"binary", "ascii", "binary_compressed"}) {
    const std::string msg = pcdError(std::string("header_") + data + ".pcd", pcdHeader("4", "3", "12", data));
    EXPECT_CONTAINS(msg, "truncated");
  }
}

TEST(HostilePcd, HeaderCutBeforeData) {
  const std::string full = pcdHeader("4", "3", "12", "binary");
  const std::string msg = pcdError("cut.pcd", full.substr(0, full.find("POINTS")));
  EXPECT_CONTAINS(msg, "no DATA line");
}

TEST(HostilePcd, HalfTheBinaryData) {
  const std::string msg = pcdError("half.pcd", pcdHeader("4", "3", "12", "binary") + binaryPoints(6));
  EXPECT_CONTAINS(msg, "truncated");
  EXPECT_CONTAINS(msg, "only 72 follow the header");
}

TEST(HostilePcd, HalfTheAsciiData) {
  // 6 of 12 lines: enough bytes to pass the size pre-check, so PCL's reader
  // is the one that finds the missing points.
  const std::string msg = pcdError("half_ascii.pcd", pcdHeader("4", "3", "12", "ascii") + asciiPoints(6));
  EXPECT_CONTAINS(msg, "could not read the point data (corrupted ascii body");
}

TEST(HostilePcd, CorruptedCompressedSizes) {
  std::string body(8, '\0');
  const std::uint32_t sizes[2] = {4, 12 * 12};  // 4 compressed bytes cannot hold 144
  std::memcpy(body.data(), sizes, 8);
  body += "abcd";
  const std::string msg = pcdError("lzf.pcd", pcdHeader("4", "3", "12", "binary_compressed") + body);
  EXPECT_CONTAINS(msg, "could not read the point data (corrupted binary_compressed body");
  const std::uint32_t lying[2] = {1000000, 144};  // compressed size beyond the file
  std::memcpy(body.data(), lying, 8);
  EXPECT_CONTAINS(pcdError("lzf2.pcd", pcdHeader("4", "3", "12", "binary_compressed") + body), "truncated");
}

TEST(HostilePcd, EmptyMissingDirectoryAndGarbage) {
  EXPECT_CONTAINS(pcdError("empty.pcd", ""), "empty (0 bytes)");
  const std::string missing = (scratch() / "missing.pcd").string();
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::loadPcd(missing); }), "does not exist");
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::loadPcd(scratch().string()); }), "is a directory");
  std::mt19937 rng(7);
  std::string garbage(4096, '\0');
  for (char& c : garbage) c = static_cast<char>(rng() & 0xff);
  EXPECT_CONTAINS(pcdError("garbage.pcd", garbage), "not a PCD file");
}

// ---------------------------------------------------------------------------
// Clouds given to GraspabilityEstimation.

gr::SearchParams coarseSearch() {
  gr::SearchParams p;
  p.width_step_m = 0.005;
  p.angle_step_rad = 15 * kDeg;
  p.level_step_m = 0.005;
  p.max_levels = 6;
  return p;
}

struct Outcome {
  bool ok = false;
  std::vector<gr::Grasp> grasps;
  std::string log;  ///< what PCL printed (PCL_ERROR / PCL_WARN go to stderr)
};

Outcome detect(const Cloud::ConstPtr& cloud, const gr::HandModel& hand, double resolution_m = 0.002,
               const gr::SearchParams& search = coarseSearch(),
               const Eigen::Vector3d& approach = Eigen::Vector3d::UnitZ()) {
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(cloud);
  est.setHand(hand);
  est.setResolution(resolution_m);
  est.setSearchParams(search);
  est.setApproachAxis(approach);
  Outcome out;
  testing::internal::CaptureStderr();
  out.ok = est.compute(out.grasps);
  out.log = testing::internal::GetCapturedStderr();
  return out;
}

Cloud::Ptr boxScene() { return gr::renderScene(gr::makeNamedScene("box", 1), 1); }

Cloud::Ptr scaled(const Cloud& cloud, float factor) {
  Cloud::Ptr out(new Cloud(cloud));
  for (auto& p : *out) {
    p.x *= factor;
    p.y *= factor;
    p.z *= factor;
  }
  return out;
}

void expectSameGrasps(const std::vector<gr::Grasp>& a, const std::vector<gr::Grasp>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].score, b[i].score) << "rank " << i + 1;
    EXPECT_EQ(a[i].position_m, b[i].position_m) << "rank " << i + 1;
    EXPECT_EQ(a[i].opening_width_m, b[i].opening_width_m) << "rank " << i + 1;
  }
}

TEST(HostileCloud, AllNaNGivesNoGraspAndAWarning) {
  Cloud::Ptr cloud(new Cloud(64, 48, pcl::PointXYZ(kNaN, kNaN, kNaN)));
  cloud->is_dense = true;  // lying flag: must not be trusted
  const Outcome out = detect(cloud, gr::defaultParallelHand());
  EXPECT_TRUE(out.ok);
  EXPECT_TRUE(out.grasps.empty());
  EXPECT_CONTAINS(out.log, "no finite point");
}

TEST(HostileCloud, InfAndHugeCoordinatesAreIgnored) {
  // Every 101st point becomes garbage: ±Inf, NaN mixed with numbers, or finite
  // values far beyond any sensor (1e7 m up to FLT_MAX). Detection must give
  // exactly what it gives when those points are NaN (no data), for a top-down
  // and for a tilted approach axis.
  const Cloud::Ptr clean = boxScene();
  Cloud::Ptr hostile(new Cloud(*clean)), reference(new Cloud(*clean));
  const float garbage[][3] = {{kInf, 0.1f, 0.8f},  {-kInf, -kInf, -kInf}, {0.f, kNaN, 0.8f},
                              {1e30f, 1e30f, 1e30f}, {0.f, 0.f, -3.4e38f},  {3.4e38f, 3.4e38f, 3.4e38f},
                              {1e7f, 0.f, 0.8f}};
  int k = 0;
  for (std::size_t i = 0; i < clean->size(); i += 101, ++k) {
    const float* g = garbage[k % 7];
    (*hostile)[i] = pcl::PointXYZ(g[0], g[1], g[2]);
    (*reference)[i] = pcl::PointXYZ(kNaN, kNaN, kNaN);
  }
  hostile->is_dense = true;  // lying flag
  reference->is_dense = false;
  const gr::HandModel hand = gr::defaultParallelHand();
  for (const Eigen::Vector3d& approach : {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0.05, -0.04, 1.0)}) {
    const Outcome got = detect(hostile, hand, 0.002, coarseSearch(), approach);
    const Outcome want = detect(reference, hand, 0.002, coarseSearch(), approach);
    ASSERT_TRUE(got.ok) << got.log;
    ASSERT_TRUE(want.ok) << want.log;
    ASSERT_FALSE(got.grasps.empty()) << got.log;
    expectSameGrasps(got.grasps, want.grasps);
    for (const auto& g : got.grasps) {
      const auto check = gr::test::bruteForceCheck(*reference, g, hand);
      EXPECT_EQ(check.finger_points, 0) << "rank " << g.rank;
      EXPECT_GT(check.gap_points, 0) << "rank " << g.rank;
    }
  }
}

TEST(HostileCloud, OnlyGarbageCoordinatesGiveNoGrasp) {
  Cloud::Ptr cloud(new Cloud(8, 8, pcl::PointXYZ(1e30f, -1e30f, 1e30f)));
  (*cloud)[5] = pcl::PointXYZ(kInf, 0, 0);
  const Outcome out = detect(cloud, gr::defaultParallelHand());
  EXPECT_TRUE(out.ok);
  EXPECT_TRUE(out.grasps.empty());
  EXPECT_CONTAINS(out.log, "no finite point");
}

TEST(HostileCloud, MillimetreSceneIsRefusedWithTheFix) {
  const Cloud::Ptr metres = boxScene();
  const Cloud::Ptr millimetres = scaled(*metres, 1000.0f);
  const Outcome out = detect(millimetres, gr::defaultParallelHand());
  EXPECT_FALSE(out.ok);
  EXPECT_TRUE(out.grasps.empty());
  EXPECT_CONTAINS(out.log, "looks like millimetres; scale by 0.001");
  EXPECT_CONTAINS(out.log, "[graspability::GraspabilityEstimation::compute]");
  // The advertised fix works: scaled back, the same cloud gives grasps.
  const Outcome fixed = detect(scaled(*millimetres, 0.001f), gr::defaultParallelHand());
  EXPECT_TRUE(fixed.ok);
  EXPECT_FALSE(fixed.grasps.empty());
}

TEST(HostileCloud, MillimetreCropIsRefusedWithTheFix) {
  // A 60 mm patch around the box, in millimetres: "60 m" wide, under the
  // 100 m rule, but 1000 hand radii wide with a height map far too large.
  const gr::SyntheticScene scene = gr::makeNamedScene("box", 1);
  const Cloud::Ptr full = gr::renderScene(scene, 1);
  const Eigen::Vector3d c = scene.boxes.at(0).pose.translation();
  Cloud::Ptr crop(new Cloud);
  for (const auto& p : *full) {
    if (std::isfinite(p.x) && std::abs(p.x - c.x()) < 0.03 && std::abs(p.y - c.y()) < 0.03)
      crop->push_back(pcl::PointXYZ(p.x * 1000, p.y * 1000, p.z * 1000));
  }
  ASSERT_GT(crop->size(), 100u);
  const Outcome out = detect(crop, gr::defaultParallelHand());
  EXPECT_FALSE(out.ok);
  EXPECT_TRUE(out.grasps.empty());
  EXPECT_CONTAINS(out.log, "looks like millimetres; scale by 0.001");
  EXPECT_CONTAINS(out.log, "1000 times the hand's radius");
}

TEST(HostileCloud, EnormousHeightMapIsRefusedBeforeAllocating) {
  // A 2.6 m × 1.9 m scene in metres at the finest allowed resolution (0.2 mm):
  // about 1.2e8 cells, above max_cells = 5e7. Not millimetres: the message
  // says what is too large and how to fix it.
  const Cloud::Ptr wide = scaled(*boxScene(), 6.0f);
  const Outcome out = detect(wide, gr::defaultParallelHand(), 0.0002);
  EXPECT_FALSE(out.ok);
  EXPECT_TRUE(out.grasps.empty());
  EXPECT_CONTAINS(out.log, "more than max_cells");
  EXPECT_CONTAINS(out.log, "coarser resolution");
  EXPECT_NOT_CONTAINS(out.log, "millimetres");
}

TEST(HostileCloud, HandLargerThanTheSceneGivesNoGraspAndAWarning) {
  // Openings of 0.9–1.0 m on a 0.85 m × 0.64 m view: a finger always lands
  // outside the map (unknown = obstacle).
  const gr::HandModel giant = gr::HandModel::parallel(0.05, 0.1, 0.9, 1.0, 0.05);
  gr::SearchParams search = coarseSearch();
  search.width_step_m = 0.05;
  search.angle_step_rad = 30 * kDeg;
  search.max_levels = 3;
  const Outcome out = detect(boxScene(), giant, 0.01, search);
  EXPECT_TRUE(out.ok) << out.log;
  EXPECT_TRUE(out.grasps.empty());
  EXPECT_CONTAINS(out.log, "No collision-free grasp");
}

TEST(HostileCloud, HandTooLargeForTemplatesIsRefused) {
  // 1e300 mm fingers are finite and positive: the hand file loads, but no
  // template can hold it at any resolution.
  const gr::HandModel absurd = gr::HandModel::fromYamlString(
      "type: parallel\nfinger_width_mm: 1e300\nfinger_breadth_mm: 20\nopening_min_mm: 20\n"
      "opening_max_mm: 60\ninsertion_depth_mm: 30\n");
  const Outcome out = detect(boxScene(), absurd);
  EXPECT_FALSE(out.ok);
  EXPECT_TRUE(out.grasps.empty());
  EXPECT_CONTAINS(out.log, "px on a side");
  EXPECT_CONTAINS(out.log, "coarser resolution or a smaller hand");
}

TEST(HostileCloud, InconsistentWidthAndHeightDoNotMatter) {
  // width × height that disagree with the point count (a pipeline that
  // forgot to update them): the geometry is the same, so are the grasps.
  const Cloud::Ptr clean = boxScene();
  Cloud::Ptr lying(new Cloud(*clean));
  lying->width = 7;
  lying->height = 3;
  const Outcome got = detect(lying, gr::defaultParallelHand());
  const Outcome want = detect(clean, gr::defaultParallelHand());
  ASSERT_TRUE(got.ok) << got.log;
  ASSERT_FALSE(got.grasps.empty());
  expectSameGrasps(got.grasps, want.grasps);
}

TEST(HostileCloud, SinglePointAndEmptyCloud) {
  Cloud::Ptr one(new Cloud);
  one->push_back(pcl::PointXYZ(0.f, 0.f, 0.8f));
  const Outcome single = detect(one, gr::defaultParallelHand());
  EXPECT_TRUE(single.ok) << single.log;
  EXPECT_TRUE(single.grasps.empty());
  EXPECT_CONTAINS(single.log, "No collision-free grasp");

  const Outcome empty = detect(Cloud::Ptr(new Cloud), gr::defaultParallelHand());
  EXPECT_FALSE(empty.ok);
  EXPECT_CONTAINS(empty.log, "empty");
}

TEST(HostileCloud, OutOfRangeIndicesAreRefused) {
  const Cloud::Ptr cloud = boxScene();
  for (const pcl::index_t bad : {static_cast<pcl::index_t>(cloud->size()), pcl::index_t(-1)}) {
    gr::GraspabilityEstimation<pcl::PointXYZ> est;
    est.setInputCloud(cloud);
    pcl::IndicesPtr roi(new pcl::Indices{0, 1, bad});
    est.setIndices(roi);
    std::vector<gr::Grasp> grasps(3);
    testing::internal::CaptureStderr();
    EXPECT_FALSE(est.compute(grasps));
    const std::string log = testing::internal::GetCapturedStderr();
    EXPECT_TRUE(grasps.empty());
    EXPECT_CONTAINS(log, "Index " + std::to_string(bad) + " is outside the cloud of " +
                             std::to_string(cloud->size()) + " points");
  }
}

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
    for (const std::string key :
         {"finger_width_mm", "finger_breadth_mm", "opening_min_mm", "opening_max_mm", "insertion_depth_mm"}) {
      SCOPED_TRACE(type + " " + key);
      EXPECT_CONTAINS(handError(withLine(base, key, "")), "missing key '" + key + "'");
      const std::string positive = "key '" + key + "' must be a positive number of millimetres";
      const struct {
        const char* value;
        const char* shown;
      } bad[] = {{"-5", "got '-5'"},       {"0", "got '0'"},         {"abc", "got 'abc'"},
                 {"10mm", "got '10mm'"},   {"[1, 2]", "got a sequence"}, {"{a: 1}", "got a map"},
                 {"", "got nothing (null)"}, {".nan", "(finite)"},   {".inf", "(finite)"},
                 {"1e400", "got '1e400'"}, {"-.inf", "(finite)"}};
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
  EXPECT_CONTAINS(handError(yaml), "key 'opening_min_mm' (60) must not exceed 'opening_max_mm' (20)");
}

TEST(HostileHandFile, TypeAndStructure) {
  EXPECT_CONTAINS(handError(withLine(kParallel, "type", "")), "missing key 'type'");
  EXPECT_CONTAINS(handError(withLine(kParallel, "type", "type: gripper")), "got 'gripper'");
  EXPECT_CONTAINS(handError(withLine(kParallel, "type", "type: [parallel]")), "got a sequence");
  EXPECT_CONTAINS(handError(kParallel + "finger_width_m: 0.01\n"), "unknown key 'finger_width_m'");
  EXPECT_CONTAINS(handError(""), "must be a YAML map");
  EXPECT_CONTAINS(handError("- 1\n- 2\n"), "must be a YAML map");
  EXPECT_CONTAINS(handError("type: [parallel\n"), "not valid YAML");
  EXPECT_CONTAINS(handError(kParallel + "finger_width_mm: 12\n"), "duplicate key 'finger_width_mm'");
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
  const std::string path = writeFile("bad_hand.yaml", withLine(kParallel, "finger_width_mm", "finger_width_mm: -1"));
  const std::string msg = messageOf<std::runtime_error>([&] { gr::HandModel::fromFile(path); });
  EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;
  EXPECT_CONTAINS(msg, "finger_width_mm");
  const std::string empty = writeFile("empty_hand.yaml", "");
  EXPECT_EQ(messageOf<std::runtime_error>([&] { gr::HandModel::fromFile(empty); }).rfind(empty + ": ", 0), 0u);
  const std::string missing = (scratch() / "no_hand.yaml").string();
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::HandModel::fromFile(missing); }), missing);
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::HandModel::fromFile(scratch().string()); }),
                  "is a directory");
}

const std::string kFinger = "    contact_breadth_mm: 16\n    polygon_mm: [[0, -8], [14, -8], [14, 8], [0, 8]]\n";

std::string polygonHand(const std::string& fingers, const std::string& extra = "symmetry_deg: 180\n") {
  return "type: polygon\nopening_min_mm: 20\nopening_max_mm: 60\ninsertion_depth_mm: 30\n" + extra +
         "fingers:\n" + fingers;
}

std::string twoFingers() {
  return "  - direction_deg: 0\n" + kFinger + "  - direction_deg: 180\n" + kFinger;
}

TEST(HostileHandFile, PolygonHandFields) {
  ASSERT_NO_THROW(gr::HandModel::fromYamlString(polygonHand(twoFingers())));
  EXPECT_CONTAINS(handError(polygonHand("")), "key 'fingers' must be a list of at least one finger");
  EXPECT_CONTAINS(handError(polygonHand("[]\n")), "an empty list");
  EXPECT_CONTAINS(handError("type: polygon\nopening_min_mm: 20\nopening_max_mm: 60\ninsertion_depth_mm: 30\n"),
                  "missing key 'fingers'");
  EXPECT_CONTAINS(handError(polygonHand("  - 3\n")), "'fingers[0]' must be a map");
  EXPECT_CONTAINS(handError(polygonHand("  - contact_breadth_mm: 16\n    polygon_mm: [[0, 0], [1, 0], [1, 1]]\n",
                                        "")),
                  "missing key 'fingers[0].direction_deg'");
  EXPECT_CONTAINS(handError(polygonHand("  - direction_deg: north\n" + kFinger, "")),
                  "key 'fingers[0].direction_deg' must be a number of degrees, got 'north'");
  for (const char* breadth : {"0", "-16", "x"}) {
    EXPECT_CONTAINS(handError(polygonHand("  - direction_deg: 0\n    contact_breadth_mm: " + std::string(breadth) +
                                              "\n    polygon_mm: [[0, -8], [14, -8], [14, 8]]\n",
                                          "")),
                    "key 'fingers[0].contact_breadth_mm' must be a positive number of millimetres");
  }
  const auto polygonError = [&](const std::string& polygon) {
    return handError(polygonHand("  - direction_deg: 0\n    contact_breadth_mm: 16\n    polygon_mm: " + polygon + "\n",
                                 ""));
  };
  EXPECT_CONTAINS(polygonError("[[0, 0], [1, 1]]"), "got 2 vertices");
  EXPECT_CONTAINS(polygonError("3"), "must be a list of at least 3 [x, y] vertices");
  EXPECT_CONTAINS(polygonError("[[0, 0], [1, 0], [1]]"), "polygon_mm[2]' must be a vertex [x, y]");
  EXPECT_CONTAINS(polygonError("[[0, 0], [1, 0], [a, 1]]"), "polygon_mm[2][0]' must be a number");
  EXPECT_CONTAINS(polygonError("[[0, 0], [-1, 0], [1, 1]]"), "x = -1 mm < 0");
  EXPECT_CONTAINS(polygonError("[[0, 0], [2, 2], [2, 0], [0, 2]]"), "not simple");  // bow tie
  EXPECT_CONTAINS(polygonError("[[0, 0], [1, 1], [2, 2]]"), "zero area");
  EXPECT_CONTAINS(polygonError("[[0, 0], [1, 0], [1, .nan]]"), "(finite)");
  EXPECT_CONTAINS(polygonError("[[0, 0], [1, 0], [1, 1e400]]"), "polygon_mm[2][1]' must be a number");
  for (const char* symmetry : {"0", "-90", "x"}) {
    EXPECT_CONTAINS(handError(polygonHand(twoFingers(), "symmetry_deg: " + std::string(symmetry) + "\n")),
                    "key 'symmetry_deg' must be a positive number of degrees");
  }
  EXPECT_CONTAINS(handError(polygonHand(twoFingers(), "symmetry_deg: 400\n")), "must be in (0, 360] degrees");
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
    polygon += ", [" + std::to_string(10 * std::cos(t)) + ", " + std::to_string(10 * std::sin(t)) + "]";
  }
  polygon += "]";
  const std::string msg = handError(polygonHand(
      "  - direction_deg: 0\n    contact_breadth_mm: 2\n    polygon_mm: " + polygon + "\n", ""));
  EXPECT_CONTAINS(msg, "20001 vertices");
  EXPECT_CONTAINS(msg, "at most");
}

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
  EXPECT_CONTAINS(depthError("huge.npy", npy("{'descr': '<f4', 'fortran_order': False, 'shape': (65536, 65536), }", floats)),
                  "truncated");
  EXPECT_CONTAINS(depthError("cut.npy", npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", floats).substr(0, 70)),
                  "truncated");
  EXPECT_CONTAINS(depthError("dtype.npy", npy("{'descr': '<i8', 'fortran_order': False, 'shape': (2, 3), }", floats)),
                  "not a depth type");
  EXPECT_CONTAINS(depthError("shape.npy", npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4), }", floats)),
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
  gr::EigenBank::build(gr::HandModel::parallel(0.004, 0.006, 0.004, 0.012, 0.01), options).save(good);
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
  EXPECT_CONTAINS(bankError("foreign.bank", pcdHeader("1", "1", "1", "ascii") + "0 0 0\n"), "bad magic");
  std::string flipped = bytes;
  flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x40);
  EXPECT_CONTAINS(bankError("flipped.bank", flipped), "checksum mismatch");
  EXPECT_CONTAINS(bankError("trailing.bank", bytes + "x"), "unexpected trailing bytes");
  EXPECT_CONTAINS(bankError("empty.bank", ""), "truncated header (0 bytes");
  const std::string missing = (scratch() / "missing.bank").string();
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::EigenBank::load(missing); }), "cannot open");
}

}  // namespace
