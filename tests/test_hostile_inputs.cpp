// Hostile inputs at the library level: what users' sensors and pipelines
// really produce (cut-off and forged files, NaN/Inf, millimetres, absurd
// resolutions and hands, broken hand files). Every case asserts the exact
// outcome: the exception type and a message naming the file and the problem,
// or compute() returning false (PCL_ERROR) / true with no grasp (PCL_WARN),
// or detection that works on the usable part and matches a clean reference.
#include <graspability/eigen/eigen_bank.h>
#include <graspability/graspability_estimation.h>
#include <graspability/hand/hand_model.h>
#include <graspability/io/io.h>
#include <graspability/synthetic/synthetic.h>

#include <gtest/gtest.h>
#include <pcl/common/transforms.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <unistd.h>

#include <array>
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

#define EXPECT_CONTAINS(text, fragment)                          \
  EXPECT_NE(std::string(text).find(fragment), std::string::npos) \
      << "'" << (fragment) << "' not in: " << (text)
#define EXPECT_NOT_CONTAINS(text, fragment)                      \
  EXPECT_EQ(std::string(text).find(fragment), std::string::npos) \
      << "'" << (fragment) << "' in: " << (text)

// ---------------------------------------------------------------------------
// PCD files.

std::string pcdHeader(const std::string& width, const std::string& height,
                      const std::string& points, const std::string& data) {
  return "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " +
         width + "\nHEIGHT " + height + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + points + "\nDATA " +
         data + "\n";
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
  const std::string msg =
      pcdError("wh.pcd", pcdHeader("4", "3", "10", "binary") + binaryPoints(12));
  EXPECT_CONTAINS(msg, "WIDTH × HEIGHT = 4 × 3 = 12 differs from POINTS 10");
}

TEST(HostilePcd, PointsLargerThanTheBinaryBody) {
  const std::string msg =
      pcdError("points.pcd", pcdHeader("1000", "1", "1000", "binary") + binaryPoints(10));
  EXPECT_CONTAINS(msg, "truncated");
  EXPECT_CONTAINS(msg, "1000 points × 12 bytes");
}

TEST(HostilePcd, ForgedPointCountNeverAllocates) {
  // 2^32 − 1 points × 12 bytes = 48 GiB declared in a 200-byte file.
  const std::string msg = pcdError(
      "forged.pcd", pcdHeader("4294967295", "1", "4294967295", "binary") + binaryPoints(4));
  EXPECT_CONTAINS(msg, "truncated");
  const std::string ascii = pcdError(
      "forged_ascii.pcd", pcdHeader("4294967295", "1", "4294967295", "ascii") + asciiPoints(4));
  EXPECT_CONTAINS(ascii, "truncated");
}

TEST(HostilePcd, HeaderOnly) {
  for (const char* data : {"binary", "ascii", "binary_compressed"}) {
    const std::string msg =
        pcdError(std::string("header_") + data + ".pcd", pcdHeader("4", "3", "12", data));
    EXPECT_CONTAINS(msg, "truncated");
  }
}

TEST(HostilePcd, HeaderCutBeforeData) {
  const std::string full = pcdHeader("4", "3", "12", "binary");
  const std::string msg = pcdError("cut.pcd", full.substr(0, full.find("POINTS")));
  EXPECT_CONTAINS(msg, "no DATA line");
}

TEST(HostilePcd, HalfTheBinaryData) {
  const std::string msg =
      pcdError("half.pcd", pcdHeader("4", "3", "12", "binary") + binaryPoints(6));
  EXPECT_CONTAINS(msg, "truncated");
  EXPECT_CONTAINS(msg, "only 72 follow the header");
}

TEST(HostilePcd, HalfTheAsciiData) {
  // 6 of 12 lines: enough bytes to pass the size pre-check, so PCL's reader
  // is the one that finds the missing points.
  const std::string msg =
      pcdError("half_ascii.pcd", pcdHeader("4", "3", "12", "ascii") + asciiPoints(6));
  EXPECT_CONTAINS(msg, "could not read the point data (corrupted ascii body");
}

TEST(HostilePcd, CorruptedCompressedSizes) {
  std::string body(8, '\0');
  const std::uint32_t sizes[2] = {4, 12 * 12};  // 4 compressed bytes cannot hold 144
  std::memcpy(body.data(), sizes, 8);
  body += "abcd";
  const std::string msg =
      pcdError("lzf.pcd", pcdHeader("4", "3", "12", "binary_compressed") + body);
  EXPECT_CONTAINS(msg, "could not read the point data (corrupted binary_compressed body");
  const std::uint32_t lying[2] = {1000000, 144};  // compressed size beyond the file
  std::memcpy(body.data(), lying, 8);
  EXPECT_CONTAINS(pcdError("lzf2.pcd", pcdHeader("4", "3", "12", "binary_compressed") + body),
                  "truncated");
}

TEST(HostilePcd, EmptyMissingDirectoryAndGarbage) {
  EXPECT_CONTAINS(pcdError("empty.pcd", ""), "empty (0 bytes)");
  const std::string missing = (scratch() / "missing.pcd").string();
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::loadPcd(missing); }), "does not exist");
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::loadPcd(scratch().string()); }),
                  "is a directory");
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
  EXPECT_CONTAINS(out.log, "no usable point");
}

TEST(HostileCloud, InfAndHugeCoordinatesAreIgnored) {
  // Every 101st point becomes garbage: ±Inf, NaN mixed with numbers, or finite
  // values far beyond any sensor (1e7 m up to FLT_MAX). Detection must give
  // exactly what it gives when those points are NaN (no data), for a top-down
  // and for a tilted approach axis.
  const Cloud::Ptr clean = boxScene();
  Cloud::Ptr hostile(new Cloud(*clean)), reference(new Cloud(*clean));
  const float garbage[][3] = {
      {kInf, 0.1f, 0.8f},   {-kInf, -kInf, -kInf},       {0.f, kNaN, 0.8f}, {1e30f, 1e30f, 1e30f},
      {0.f, 0.f, -3.4e38f}, {3.4e38f, 3.4e38f, 3.4e38f}, {1e7f, 0.f, 0.8f}};
  int k = 0;
  for (std::size_t i = 0; i < clean->size(); i += 101, ++k) {
    const float* g = garbage[k % 7];
    (*hostile)[i] = pcl::PointXYZ(g[0], g[1], g[2]);
    (*reference)[i] = pcl::PointXYZ(kNaN, kNaN, kNaN);
  }
  hostile->is_dense = true;  // lying flag
  reference->is_dense = false;
  const gr::HandModel hand = gr::defaultParallelHand();
  for (const Eigen::Vector3d& approach :
       {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0.05, -0.04, 1.0)}) {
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
  EXPECT_CONTAINS(out.log, "no usable point");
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
  // 1e300 mm fingers are finite and positive, but no hand reaches beyond
  // 100 m: the hand file is refused when it is read.
  try {
    gr::HandModel::fromYamlString(
        "type: parallel\nfinger_width_mm: 1e300\nfinger_breadth_mm: 20\nopening_min_mm: 20\n"
        "opening_max_mm: 60\ninsertion_depth_mm: 30\n");
    ADD_FAILURE() << "a 1e300 mm finger was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_CONTAINS(std::string(e.what()), "at most 100 m is supported");
  }
  // 50 m fingers load, but no template at 2 mm cells can hold them.
  const gr::HandModel absurd = gr::HandModel::fromYamlString(
      "type: parallel\nfinger_width_mm: 50000\nfinger_breadth_mm: 20\nopening_min_mm: 20\n"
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
  EXPECT_CONTAINS(
      depthError(
          "huge.npy",
          npy("{'descr': '<f4', 'fortran_order': False, 'shape': (65536, 65536), }", floats)),
      "truncated");
  EXPECT_CONTAINS(
      depthError(
          "cut.npy",
          npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", floats).substr(0, 70)),
      "truncated");
  EXPECT_CONTAINS(
      depthError("dtype.npy",
                 npy("{'descr': '<i8', 'fortran_order': False, 'shape': (2, 3), }", floats)),
      "not a depth type");
  EXPECT_CONTAINS(
      depthError("shape.npy",
                 npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4), }", floats)),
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
  gr::EigenBank::build(gr::HandModel::parallel(0.004, 0.006, 0.004, 0.012, 0.01), options)
      .save(good);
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
  EXPECT_CONTAINS(bankError("foreign.bank", pcdHeader("1", "1", "1", "ascii") + "0 0 0\n"),
                  "bad magic");
  std::string flipped = bytes;
  flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x40);
  EXPECT_CONTAINS(bankError("flipped.bank", flipped), "checksum mismatch");
  EXPECT_CONTAINS(bankError("trailing.bank", bytes + "x"), "unexpected trailing bytes");
  EXPECT_CONTAINS(bankError("empty.bank", ""), "truncated header (0 bytes");
  const std::string missing = (scratch() / "missing.bank").string();
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::EigenBank::load(missing); }),
                  "does not exist");
}

// ---------------------------------------------------------------------------
// Search parameters: the setter refuses what compute() would refuse later.

TEST(HostileParams, SetSearchParamsRefusesWhatTheEvaluatorRefuses) {
  struct Case {
    const char* field;
    void (*set)(gr::SearchParams&);
  };
  const Case cases[] = {
      {"min_contact_ratio", [](gr::SearchParams& p) { p.min_contact_ratio = -0.5; }},
      {"min_contact_ratio", [](gr::SearchParams& p) { p.min_contact_ratio = 1.5; }},
      {"min_contact_area_m2", [](gr::SearchParams& p) { p.min_contact_area_m2 = -1e-6; }},
      {"min_contact_area_m2",
       [](gr::SearchParams& p) { p.min_contact_area_m2 = 25.0; }},  // mm² as m²: a cap of the class
      {"collision_tolerance_cells", [](gr::SearchParams& p) { p.collision_tolerance_cells = -1; }},
      {"stop_score", [](gr::SearchParams& p) { p.stop_score = std::nan(""); }},
      {"threads", [](gr::SearchParams& p) { p.threads = -1; }},
      {"width_step_m", [](gr::SearchParams& p) { p.width_step_m = 0.0; }},
      {"max_levels", [](gr::SearchParams& p) { p.max_levels = 5000; }},  // a cap of the class
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.field);
    gr::SearchParams p = coarseSearch();
    c.set(p);
    gr::GraspabilityEstimation<pcl::PointXYZ> est;
    const std::string msg = messageOf<std::invalid_argument>([&] { est.setSearchParams(p); });
    EXPECT_CONTAINS(msg, "[graspability::GraspabilityEstimation::setSearchParams]");
    EXPECT_CONTAINS(msg, c.field);
    EXPECT_EQ(est.getSearchParams().max_levels, gr::SearchParams().max_levels);  // old value kept
  }
  // The largest accepted ratio and the paper's T > 0 are accepted.
  gr::SearchParams p = coarseSearch();
  p.min_contact_ratio = 1.0;
  p.min_contact_area_m2 = 0.0;
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  EXPECT_NO_THROW(est.setSearchParams(p));
}

// ---------------------------------------------------------------------------
// Fuzz reproducers (fuzz/regressions/<target>/): each file that once crashed
// or exhausted memory now gives an exact outcome.

std::string regression(const std::string& target, const std::string& name) {
  return std::string(GRASPABILITY_SOURCE_DIR) + "/fuzz/regressions/" + target + "/" + name;
}

// The floats stored right after the first "DATA binary" line of `bytes`.
std::vector<float> floatsAfterData(const std::string& bytes, std::size_t count) {
  const std::size_t at = bytes.find("\nDATA binary\n");
  EXPECT_NE(at, std::string::npos);
  std::vector<float> out(count);
  const std::size_t body = at + std::strlen("\nDATA binary\n");
  EXPECT_LE(body + count * sizeof(float), bytes.size());
  std::memcpy(out.data(), bytes.data() + body, count * sizeof(float));
  return out;
}

void expectCloudIs(const Cloud& cloud, const std::vector<float>& xyz) {
  ASSERT_EQ(cloud.size() * 3, xyz.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    // Bitwise: NaNs and garbage must come through as stored.
    EXPECT_EQ(std::memcmp(&cloud[i].x, &xyz[3 * i], 4), 0) << "point " << i << " x";
    EXPECT_EQ(std::memcmp(&cloud[i].y, &xyz[3 * i + 1], 4), 0) << "point " << i << " y";
    EXPECT_EQ(std::memcmp(&cloud[i].z, &xyz[3 * i + 2], 4), 0) << "point " << i << " z";
  }
}

TEST(FuzzRegressionPcd, HeaderKeywordsInABinaryBodyAreData) {
  // PCL's own header parser read these bodies as more header (a 100 TB
  // allocation, a 3.7 GB one, a segfault); the body is plain point data.
  for (const char* name :
       {"crash-pcl-rereads-header-after-data-100tb-alloc.pcd",
        "oom-pcl-rereads-header-after-data.pcd", "crash-segv-pcl-fields-after-data.pcd"}) {
    SCOPED_TRACE(name);
    const std::string path = regression("fuzz_pcd", name);
    ASSERT_TRUE(fs::exists(path)) << path;
    const Cloud::Ptr cloud = gr::loadPcd(path);
    EXPECT_EQ(cloud->width, 8u);
    EXPECT_EQ(cloud->height, 6u);
    expectCloudIs(*cloud, floatsAfterData(readFile(path), 48 * 3));
  }
}

TEST(FuzzRegressionPcd, SecondDataLineInAnAsciiBody) {
  const std::string path = regression("fuzz_pcd", "crash-null-deref-pcl-second-data-line.pcd");
  const std::string msg = messageOf<std::runtime_error>([&] { gr::loadPcd(path); });
  EXPECT_CONTAINS(msg, "PCD file '" + path + "'");
  EXPECT_CONTAINS(msg,
                  "corrupted ascii body: ascii point 2 (line 2 after DATA, '-0.25 -') has 2 "
                  "values, the header declares 3 per point");
}

TEST(FuzzRegressionPcd, ColumnsAfterDataWithABadViewpoint) {
  const std::string path =
      regression("fuzz_pcd", "crash-use-after-free-pcl-columns-after-data.pcd");
  const std::string msg = messageOf<std::runtime_error>([&] { gr::loadPcd(path); });
  EXPECT_CONTAINS(msg, "PCD file '" + path + "'");
  EXPECT_CONTAINS(msg, "header VIEWPOINT value '=0' is not a finite number");
}

TEST(HostilePcd, HeaderKeywordsInAnAsciiBodyAreRefusedByLine) {
  EXPECT_CONTAINS(pcdError("kw1.pcd", pcdHeader("2", "1", "2", "ascii") + "FIELDS a b c\n0 0 0\n"),
                  "ascii point 1 (line 1 after DATA, 'FIELDS a b c') has 4 values, the header "
                  "declares 3 per point");
  EXPECT_CONTAINS(pcdError("kw2.pcd", pcdHeader("2", "1", "2", "ascii") + "0 0 0\n\nCOLUMNS x y\n"),
                  "value 1 of ascii point 2 (line 3 after DATA, 'COLUMNS x y') is not a number");
  EXPECT_CONTAINS(pcdError("kw3.pcd", pcdHeader("2", "1", "2", "ascii") + "0 0 0\nDATA binary\n"),
                  "ascii point 2 (line 2 after DATA, 'DATA binary') has 2 values");
  // A blank-looking line is not an empty one: PCL would count it as a point.
  EXPECT_CONTAINS(pcdError("blank.pcd", pcdHeader("2", "1", "2", "ascii") + "0 0 0\n \t\n1 1 1\n"),
                  "ascii point 2 (line 2 after DATA, ' ?') has 0 values");
  EXPECT_CONTAINS(
      pcdError("short.pcd", pcdHeader("3", "1", "3", "ascii") + "0 0 0\n\n\n\n\n\n1 1 1\n"),
      "it holds 2 of the 3 points the header declares");
}

TEST(HostilePcd, AsciiBodyWithEmptyLinesAndSpellingsOfNumbers) {
  const std::string path =
      writeFile("spellings.pcd", pcdHeader("4", "1", "4", "ascii") +
                                     "\n0.5 -0.25 +1e-1\r\n\nnan NaN inf\n1e400 -0 7\n\t3\t4 5 \n");
  const Cloud::Ptr cloud = gr::loadPcd(path);
  ASSERT_EQ(cloud->size(), 4u);
  EXPECT_FLOAT_EQ((*cloud)[0].x, 0.5f);
  EXPECT_FLOAT_EQ((*cloud)[0].y, -0.25f);
  EXPECT_FLOAT_EQ((*cloud)[0].z, 0.1f);
  EXPECT_TRUE(std::isnan((*cloud)[1].x));
  EXPECT_TRUE(std::isnan((*cloud)[1].y));
  EXPECT_TRUE(std::isinf((*cloud)[1].z));
  EXPECT_TRUE(std::isinf((*cloud)[2].x));  // out of float range: stored as inf
  EXPECT_FLOAT_EQ((*cloud)[2].z, 7.f);
  EXPECT_FLOAT_EQ((*cloud)[3].x, 3.f);
  EXPECT_FLOAT_EQ((*cloud)[3].z, 5.f);
  EXPECT_FALSE(cloud->is_dense);
}

TEST(HostilePcd, HeaderKeywordsInABinaryBodyAreData) {
  std::string body = "POINTS 99999999\nDATA ascii\nFIELDS q\n";
  body.resize(4 * 12, '#');
  const std::string path = writeFile("kw_binary.pcd", pcdHeader("4", "1", "4", "binary") + body);
  const Cloud::Ptr cloud = gr::loadPcd(path);
  ASSERT_EQ(cloud->size(), 4u);
  std::vector<float> xyz(12);
  std::memcpy(xyz.data(), body.data(), body.size());
  expectCloudIs(*cloud, xyz);
}

TEST(HostilePcd, ViewpointIsReadFromOurHeader) {
  std::string text = pcdHeader("2", "1", "2", "ascii") + "0 0 1\n0 0 2\n";
  text.replace(text.find("VIEWPOINT 0 0 0 1 0 0 0"), 23, "VIEWPOINT 0.5 -1 2 0 1 0 0");
  const Cloud::Ptr cloud = gr::loadPcd(writeFile("viewpoint.pcd", text));
  EXPECT_EQ(cloud->sensor_origin_, Eigen::Vector4f(0.5f, -1.f, 2.f, 0.f));
  EXPECT_EQ(cloud->sensor_orientation_.coeffs(), Eigen::Vector4f(1.f, 0.f, 0.f, 0.f));  // x y z w
  // An underflow reads as 0 (as in PCL); overflow, NaN and text are refused.
  std::string tiny = text;
  tiny.replace(tiny.find("VIEWPOINT 0.5"), 13, "VIEWPOINT 1e-60");
  EXPECT_EQ(gr::loadPcd(writeFile("viewpoint_tiny.pcd", tiny))->sensor_origin_.x(), 0.f);
  for (const char* bad : {"nan", "1e60", "0.5x", "inf"}) {
    std::string forged = text;
    forged.replace(forged.find("VIEWPOINT 0.5"), 13, std::string("VIEWPOINT ") + bad);
    EXPECT_CONTAINS(pcdError("viewpoint_bad.pcd", forged),
                    std::string("header VIEWPOINT value '") + bad + "' is not a finite number");
  }
}

TEST(HostilePcd, MoreThanFourGibibytesOfPointDataIsRefused) {
  // 357913942 points × 12 bytes = 2^32 + 8 bytes, all in the (sparse) file:
  // PCL's readers index the data with 32-bit offsets.
  const std::string path =
      writeFile("4gib.pcd", pcdHeader("357913942", "1", "357913942", "binary"));
  fs::resize_file(path, fs::file_size(path) + 4294967304ull);
  const std::string msg = messageOf<std::runtime_error>([&] { gr::loadPcd(path); });
  fs::remove(path);
  EXPECT_CONTAINS(msg, "PCD file '" + path + "'");
  EXPECT_CONTAINS(msg,
                  "357913942 points × 12 bytes = 4294967304 bytes of point data, more than "
                  "PCL's reader supports (4 GiB)");
}

std::uint32_t crc32(const std::string& bytes) {
  std::uint32_t crc = 0xffffffffu;
  for (unsigned char c : bytes) {
    crc ^= c;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

std::string be32(std::uint32_t v) {
  return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
          static_cast<char>(v)};
}

// A PNG signature and IHDR chunk (valid CRC); no image data.
std::string pngIhdr(std::uint32_t width, std::uint32_t height, int bit_depth, int colour_type) {
  std::string chunk = "IHDR" + be32(width) + be32(height);
  chunk += static_cast<char>(bit_depth);
  chunk += static_cast<char>(colour_type);
  chunk += std::string(3, '\0');
  return std::string("\x89PNG\r\n\x1a\n", 8) + be32(13) + chunk + be32(crc32(chunk));
}

// A little- or big-endian TIFF (classic or BigTIFF) whose first directory
// holds `entries` {tag, type (3 SHORT, 4 LONG), value} after the 8- or
// 16-byte header, followed by `data`.
std::string tiff(bool little, bool big, const std::vector<std::array<std::uint32_t, 3>>& entries,
                 const std::string& data = "") {
  auto put = [&](std::string& out, std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) {
      const int shift = 8 * (little ? i : n - 1 - i);
      out += static_cast<char>((v >> shift) & 0xff);
    }
  };
  std::string out = little ? "II" : "MM";
  put(out, big ? 43 : 42, 2);
  if (big) {
    put(out, 8, 2);
    put(out, 0, 2);
    put(out, 16, 8);
  } else {
    put(out, 8, 4);
  }
  const int off = big ? 8 : 4;
  put(out, entries.size(), big ? 8 : 2);
  for (const auto& [tag, type, value] : entries) {
    put(out, tag, 2);
    put(out, type, 2);
    put(out, 1, off);
    std::string v;
    put(v, value, type == 3 ? 2 : 4);
    v.resize(static_cast<std::size_t>(off), '\0');
    out += v;
  }
  put(out, 0, off);  // no next directory
  return out + data;
}

std::string depthError(const std::string& name, const std::string& bytes) {
  const std::string path = writeFile(name, bytes);
  const std::string msg = messageOf<std::runtime_error>([&] { gr::loadDepthImage(path); });
  EXPECT_CONTAINS(msg, "depth image '" + path + "'");
  return msg;
}

TEST(FuzzRegressionDepthPng, SixtyNineBytesDeclaring32768Squared) {
  const std::string path = regression("fuzz_depth_png", "oom-69-byte-png-declares-32768x32768.png");
  ASSERT_EQ(fs::file_size(path), 69u);
  const std::string msg = messageOf<std::runtime_error>([&] { gr::loadDepthImage(path); });
  EXPECT_CONTAINS(msg, "depth image '" + path + "'");
  EXPECT_CONTAINS(msg,
                  "its PNG header declares 32768 × 32768 pixels (16-bit grey) = 2147483648 "
                  "bytes of samples, but a 69-byte file holds at most 71208 (deflate expands "
                  "at most 1032:1)");
  // The height-map loader reads images through the same check.
  EXPECT_CONTAINS(messageOf<std::runtime_error>([&] { gr::loadHeightMapImage(path, 1, 1); }),
                  "height-map image '" + path + "': its PNG header declares 32768 × 32768");
}

TEST(HostileDepth, PngHeadersAreCheckedBeforeDecoding) {
  // Enough bytes for the deflate bound, but more pixels than the limit.
  std::string many = pngIhdr(9000, 9000, 8, 0);
  many.resize(80000, '\0');
  EXPECT_CONTAINS(depthError("many.png", many),
                  "its PNG header declares 9000 × 9000 pixels (8-bit grey) = 81000000 pixels, more "
                  "than the limit of 67108864 pixels");
  // An 8-bit RGBA image of 2000 × 1000 needs 8 MB of samples: 7751 bytes can't.
  std::string rgba = pngIhdr(2000, 1000, 8, 6);
  rgba.resize(7751, '\0');
  EXPECT_CONTAINS(
      depthError("rgba.png", rgba),
      "2000 × 1000 pixels (8-bit RGBA) = 8000000 bytes of samples, but a 7751-byte file "
      "holds at most 7999032");
  EXPECT_CONTAINS(depthError("palette16.png", pngIhdr(4, 4, 16, 3)),
                  "bit depth 16 with colour type 3, a combination PNG does not have");
  EXPECT_CONTAINS(depthError("zero.png", pngIhdr(0, 4, 16, 0)), "declares 0 × 4 pixels");
  EXPECT_CONTAINS(depthError("pgm.png", "P5 32768 32768 65535\n" + std::string(16, '\0')),
                  "cannot decode it (not a PNG/TIFF image");
  // A valid header of a small image passes on to the decoder, which refuses
  // the missing data.
  EXPECT_CONTAINS(depthError("small.png", pngIhdr(4, 4, 16, 0)), "cannot decode it");
}

TEST(HostileDepth, TiffHeadersAreCheckedBeforeDecoding) {
  using E = std::array<std::uint32_t, 3>;
  const auto image = [](std::uint32_t w, std::uint32_t h, std::uint32_t bits, std::uint32_t samples,
                        std::uint32_t compression, std::uint32_t data_offset,
                        std::uint32_t data_bytes) {
    return std::vector<E>{{256, 4, w},           {257, 4, h}, {258, 3, bits},
                          {259, 3, compression}, {262, 3, 1}, {273, 4, data_offset},
                          {277, 3, samples},     {278, 4, h}, {279, 4, data_bytes}};
  };
  // 9 entries × 12 + 2 + 4 + 8 = 122 bytes of header before the data.
  EXPECT_CONTAINS(
      depthError("huge.tiff", tiff(true, false, image(32768, 32768, 16, 1, 1, 122, 1u << 31))),
      "its TIFF header declares 32768 × 32768 pixels (16-bit, 1 sample) = 2147483648 bytes "
      "of samples, but a 122-byte file holds at most 122 (it is uncompressed)");
  EXPECT_CONTAINS(
      depthError("huge_be.tiff", tiff(false, false, image(40000, 20, 16, 1, 8, 122, 10))),
      "40000 × 20 pixels (16-bit, 1 sample) = 1600000 bytes of samples, but a 122-byte "
      "file holds at most 125904 (deflate expands at most 1032:1)");
  // ZSTD (50000) has no expansion bound here: only the limits apply.
  EXPECT_CONTAINS(
      depthError("zstd.tiff", tiff(true, false, image(8192, 8192, 64, 2, 50000, 122, 10))),
      "8192 × 8192 pixels (64-bit, 2 samples), which decode to 1073741824 bytes, more than "
      "the limit of 536870912 bytes");
  EXPECT_CONTAINS(
      depthError("zstd2.tiff", tiff(true, false, image(10000, 10000, 16, 1, 50000, 122, 10))),
      "= 100000000 pixels, more than the limit of 67108864 pixels");
  std::vector<E> tiled = image(8, 8, 16, 1, 1, 146, 128);
  tiled.push_back({322, 4, 65536});
  tiled.push_back({323, 4, 65536});
  EXPECT_CONTAINS(depthError("tiles.tiff", tiff(true, false, tiled, std::string(128, '\0'))),
                  "declares tiles of 65536 × 65536 pixels for a 8 × 8 image");
  std::string far = tiff(true, false, image(8, 8, 16, 1, 1, 122, 128));
  far[4] = '\x7f';  // first directory offset past the end
  EXPECT_CONTAINS(depthError("far.tiff", far), "TIFF header: a field at byte 127");
  std::string counts = tiff(true, false, image(8, 8, 16, 1, 1, 122, 128), std::string(128, '\0'));
  counts[8 + 2 + 5 * 12 + 4] = '\xff';  // StripOffsets count 255 (LONG): 1020 bytes > file
  counts[8 + 2 + 5 * 12 + 5] = '\xff';
  EXPECT_CONTAINS(depthError("counts.tiff", counts),
                  "directory entry 6 (tag 273) declares 65535 values");
}

TEST(HostileDepth, HandMadeTiffsOfEveryHeaderKindStillLoad) {
  using E = std::array<std::uint32_t, 3>;
  // 3 × 2 uint16, row-major, values 100..600 (mm).
  std::string le_data, be_data;
  for (int i = 0; i < 6; ++i) {
    const int v = 100 * (i + 1);
    le_data += static_cast<char>(v & 0xff);
    le_data += static_cast<char>(v >> 8);
    be_data += static_cast<char>(v >> 8);
    be_data += static_cast<char>(v & 0xff);
  }
  for (const bool little : {true, false}) {
    for (const bool big : {false, true}) {
      SCOPED_TRACE(std::string(little ? "II" : "MM") + (big ? " BigTIFF" : " TIFF"));
      const std::uint32_t header = big ? 16 + 8 + 9 * 20 + 8 : 8 + 2 + 9 * 12 + 4;
      const std::vector<E> entries = {{256, 3, 3}, {257, 3, 2}, {258, 3, 16},
                                      {259, 3, 1}, {262, 3, 1}, {273, 4, header},
                                      {277, 3, 1}, {278, 3, 2}, {279, 4, 12}};
      const std::string path =
          writeFile("hand.tiff", tiff(little, big, entries, little ? le_data : be_data));
      const cv::Mat depth = gr::loadDepthImage(path);
      ASSERT_EQ(depth.cols, 3);
      ASSERT_EQ(depth.rows, 2);
      for (int i = 0; i < 6; ++i)
        EXPECT_FLOAT_EQ(depth.at<float>(i / 3, i % 3), 0.1f * (i + 1)) << i;
    }
  }
}

}  // namespace
