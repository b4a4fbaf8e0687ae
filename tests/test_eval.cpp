// `graspability eval`: hit counting on synthetic scenes with known answers,
// the three ground-truth kinds on tiny generated files, manifest errors, the
// reports, and one run of the shipped manifest on the real captures of
// ../shared/data (skipped when it is absent).

#include <graspability/eval/eval.h>
#include <graspability/io/io.h>
#include <graspability/synthetic/synthetic.h>

#include "eval/eval_run.h"
#include "support/grasp_checks.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace fs = std::filesystem;
namespace gr = graspability;
namespace ev = graspability::eval;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace {

/// A fresh folder under the temporary directory, removed at the end.
class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("graspability-eval-" + std::to_string(::getpid()) + "-" + std::to_string(counter_++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(file(name)) << text;
    return file(name);
  }

 private:
  static inline int counter_ = 0;
  fs::path path_;
};

/// The box scene (a 120 × 40 × 50 mm box on a floor 0.8 m below the camera),
/// noise-free, and its truth: the pixels that see the box (nearer than the floor).
struct BoxScene {
  gr::SyntheticScene scene = gr::makeNamedScene("box", 1);
  Cloud::Ptr cloud;
  cv::Mat truth;
  gr::ImageProjection projection;
  BoxScene() {
    scene.camera.noise_sigma_m = 0;
    scene.camera.dropout_fraction = 0;
    cloud = gr::renderScene(scene, 1);
    truth = cv::Mat(static_cast<int>(cloud->height), static_cast<int>(cloud->width), CV_8UC1,
                    cv::Scalar(0));
    for (std::size_t i = 0; i < cloud->size(); ++i) {
      if ((*cloud)[i].z < 0.79f) truth.data[i] = 255;
    }
    projection.model = gr::ImageProjection::Model::Pinhole;
    projection.fx = scene.camera.fx;
    projection.fy = scene.camera.fy;
    projection.cx = scene.camera.cx;
    projection.cy = scene.camera.cy;
    projection.width = scene.camera.width;
    projection.height = scene.camera.height;
  }
};

gr::Grasp graspAt(const Eigen::Vector3d& p, int rank) {
  gr::Grasp g;
  g.position_m = p;
  g.rank = rank;
  g.opening_width_m = 0.05;
  g.insertion_depth_m = 0.03;
  return g;
}

}  // namespace

// Grasps on the box, on the floor, behind the camera and off the image: only
// those whose fingertip midpoint projects onto the box count, and the
// precisions follow (over the first k grasps returned; none returned: one miss).
TEST(EvalHits, CountsOnlyGraspsOnTheMask) {
  const BoxScene box;
  ASSERT_GT(cv::countNonZero(box.truth), 100);
  const std::vector<gr::Grasp> grasps = {
      graspAt({0.0, 0.0, 0.76}, 1),    // box top centre
      graspAt({0.2, 0.15, 0.79}, 2),   // floor, far from the box
      graspAt({0.0, 0.0, -0.5}, 3),    // behind the camera
      graspAt({5.0, 0.0, 0.8}, 4),     // right of the image
      graspAt({0.05, 0.01, 0.76}, 5),  // box top, near its end
      graspAt({0.0, 0.0, 0.76}, 6),    // on the box, but rank 6
  };
  const std::vector<ev::GraspHit> hits = ev::countHits(grasps, box.projection, box.truth);
  ASSERT_EQ(hits.size(), grasps.size());
  EXPECT_TRUE(hits[0].on_part);
  EXPECT_TRUE(hits[0].projected);
  EXPECT_NEAR(hits[0].pixel.x(), box.scene.camera.cx, 1e-9);
  EXPECT_FALSE(hits[1].on_part);
  EXPECT_TRUE(hits[1].projected);
  EXPECT_FALSE(hits[2].on_part);
  EXPECT_FALSE(hits[2].projected);
  EXPECT_FALSE(hits[3].on_part);
  EXPECT_FALSE(hits[3].projected);
  EXPECT_TRUE(hits[4].on_part);
  EXPECT_TRUE(hits[5].on_part);

  ev::CaptureResult r;
  r.name = "box";
  r.family = "synthetic";
  r.grasps = hits;
  EXPECT_EQ(r.hitsAt(1), 1);
  EXPECT_EQ(r.hitsAt(5), 2);
  EXPECT_DOUBLE_EQ(r.precisionAt(1), 1.0);
  EXPECT_DOUBLE_EQ(r.precisionAt(5), 0.4);
  // Two grasps only: precision@5 is over those two.
  r.grasps.resize(2);
  EXPECT_EQ(r.slotsAt(5), 2);
  EXPECT_DOUBLE_EQ(r.precisionAt(5), 0.5);
  r.grasps.clear();
  EXPECT_EQ(r.slotsAt(1), 1);
  EXPECT_DOUBLE_EQ(r.precisionAt(1), 0.0);

  // No projection model: every grasp is a miss.
  EXPECT_FALSE(ev::onTruth(gr::ImageProjection{}, box.truth, {0, 0, 0.76}));
}

// Summaries: per family in order of appearance, then all; precision@5 over
// the first five grasps of each capture; collisions counted from the finger points.
TEST(EvalHits, SummariesAddUpPerFamily) {
  auto result = [](const std::string& family, std::vector<bool> on, int colliding) {
    ev::CaptureResult r;
    r.family = family;
    r.name = family + std::to_string(on.size());
    for (std::size_t i = 0; i < on.size(); ++i) {
      ev::GraspHit h;
      h.rank = static_cast<int>(i) + 1;
      h.on_part = on[i];
      h.finger_points = static_cast<int>(i) < colliding ? 3 : 0;
      r.grasps.push_back(h);
    }
    r.detect_s = 0.5;
    return r;
  };
  const std::vector<ev::CaptureResult> results = {
      result("a", {true, true, false, true, true, true}, 0),
      result("b", {false, true}, 1),
      result("a", {false, false, false, false, false}, 0),
  };
  const std::vector<ev::Summary> s = ev::summarize(results);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].group, "a");
  EXPECT_EQ(s[0].captures, 2);
  EXPECT_DOUBLE_EQ(s[0].precision1(), 0.5);
  EXPECT_DOUBLE_EQ(s[0].precision5(), 4.0 / 10.0);
  EXPECT_EQ(s[1].group, "b");
  EXPECT_EQ(s[1].colliding, 1);
  EXPECT_DOUBLE_EQ(s[1].precision5(), 1.0 / 2.0);
  EXPECT_EQ(s[2].group, "all");
  EXPECT_EQ(s[2].captures, 3);
  EXPECT_EQ(s[2].grasps, 13);
  EXPECT_DOUBLE_EQ(s[2].precision1(), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(s[2].detect_s, 1.5);

  const std::string table = ev::formatTable(results, s);
  EXPECT_NE(table.find("a6"), std::string::npos) << table;
  const std::string csv = ev::formatCsv(results, s);
  EXPECT_NE(csv.find("all,all,,3,0.3333,"), std::string::npos) << csv;
  const nlohmann::json j = nlohmann::json::parse(ev::formatJson("m.yaml", {}, results, s));
  EXPECT_EQ(j["captures"].size(), 3u);
  EXPECT_EQ(j["families"].size(), 2u);
  EXPECT_EQ(j["all"]["colliding_grasps"], 1);

  const cv::Mat montage = ev::composeMontage(
      {cv::Mat(30, 40, CV_8UC3, cv::Scalar(0, 0, 255)), cv::Mat()}, {"one", "two"}, 64, 4);
  EXPECT_EQ(montage.cols, 128);
  EXPECT_THROW(ev::composeMontage({cv::Mat()}, {}, 64, 4), std::invalid_argument);
}

// The three truth kinds on tiny generated files (4 × 3 pixels).
TEST(EvalTruth, MaskLabelFieldAndEmptyScene) {
  const TempDir dir;
  Cloud cloud(4, 3, pcl::PointXYZ(0.f, 0.f, 1.f));
  // Mask: pixels (1, 0) and (3, 2) are object pixels.
  cv::Mat mask(3, 4, CV_8UC1, cv::Scalar(0));
  mask.at<unsigned char>(0, 1) = 255;
  mask.at<unsigned char>(2, 3) = 255;
  ASSERT_TRUE(cv::imwrite(dir.file("mask.png"), mask));
  ev::ManifestEntry e;
  e.name = "tiny";
  e.truth.kind = ev::TruthKind::Mask;
  e.truth.path = dir.file("mask.png");
  cv::Mat t = ev::loadTruthMask(e, cloud);
  ASSERT_EQ(t.size(), mask.size());
  EXPECT_EQ(cv::countNonZero(t != mask), 0);

  // Label field: labels 0, 1, 5, 20, 35, ... of the row-major points; >= 20 are objects.
  pcl::PointCloud<pcl::PointXYZL> labelled(4, 3);
  const std::uint32_t labels[12] = {0, 1, 5, 20, 35, 9, 0, 0, 19, 21, 2, 170};
  for (int i = 0; i < 12; ++i) {
    labelled[i].x = 0.01f * i;
    labelled[i].y = 0.f;
    labelled[i].z = 1.f;
    labelled[i].label = labels[i];
  }
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(dir.file("labels.pcd"), labelled), 0);
  e.input = dir.file("labels.pcd");
  e.truth.kind = ev::TruthKind::LabelField;
  e.truth.label_field = "label";
  e.truth.min_label = 20;
  t = ev::loadTruthMask(e, cloud);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(t.data[i] != 0, labels[i] >= 20) << "point " << i;
  e.truth.label_field = "class";
  try {
    ev::loadTruthMask(e, cloud);
    ADD_FAILURE() << "a missing field must throw";
  } catch (const std::runtime_error& err) {
    EXPECT_NE(std::string(err.what()).find("no field 'class'"), std::string::npos) << err.what();
    EXPECT_NE(std::string(err.what()).find("labels.pcd"), std::string::npos) << err.what();
  }

  // Empty scene: 16-bit mm depth; an object pixel differs by more than 8 mm
  // and has data in both images.
  cv::Mat empty(3, 4, CV_16UC1, cv::Scalar(1000));
  cv::Mat full = empty.clone();
  full.at<std::uint16_t>(0, 0) = 950;  // 50 mm nearer: object
  full.at<std::uint16_t>(1, 1) = 995;  // 5 mm: noise
  full.at<std::uint16_t>(1, 2) = 0;    // no data in the capture
  empty.at<std::uint16_t>(2, 0) = 0;   // no data in the empty scene
  full.at<std::uint16_t>(2, 0) = 900;
  full.at<std::uint16_t>(2, 3) = 1009;  // 9 mm farther: object
  ASSERT_TRUE(cv::imwrite(dir.file("full.png"), full));
  ASSERT_TRUE(cv::imwrite(dir.file("empty.png"), empty));
  e.input = dir.file("full.png");
  e.truth.kind = ev::TruthKind::EmptyScene;
  e.truth.path = dir.file("empty.png");
  e.truth.min_difference_mm = 8;
  t = ev::loadTruthMask(e, cloud);
  EXPECT_EQ(cv::countNonZero(t), 2);
  EXPECT_NE(t.at<unsigned char>(0, 0), 0);
  EXPECT_NE(t.at<unsigned char>(2, 3), 0);
}

// A manifest with every kind of entry loads, relative paths resolved against
// data_root; errors name the manifest file and the entry.
TEST(EvalManifest, LoadsAndReportsErrors) {
  const TempDir dir;
  fs::create_directories(dir.file("data"));
  std::ofstream(dir.file("data/in.npy")) << "x";
  std::ofstream(dir.file("data/mask.png")) << "x";
  std::ofstream(dir.file("data/cloud.pcd")) << "x";
  const std::string good = dir.write("good.yaml", R"(data_root: data
detect: {top: 5}
captures:
  - name: one
    family: f
    input: in.npy
    intrinsics: 500,500,2,1.5
    depth_scale: 0.0001
    detect: {method: eigen-grid}
    truth: {mask: mask.png}
  - name: two
    family: f
    input: cloud.pcd
    truth: {label_field: label, min_label: 30}
  - name: three
    family: g
    input: in.npy
    intrinsics: mask.png
    truth: {empty_scene: in.npy, min_difference_mm: 5}
)");
  const ev::Manifest m = ev::loadManifest(good);
  ASSERT_EQ(m.entries.size(), 3u);
  EXPECT_EQ(m.detect.size(), 1u);
  EXPECT_EQ(m.entries[0].input, (fs::path(dir.file("data")) / "in.npy").string());
  EXPECT_EQ(m.entries[0].intrinsics, "500,500,2,1.5");
  EXPECT_DOUBLE_EQ(m.entries[0].depth_scale_m_per_unit, 0.0001);
  ASSERT_EQ(m.entries[0].detect.size(), 1u);
  EXPECT_EQ(m.entries[0].detect[0].first, "method");
  EXPECT_EQ(m.entries[1].truth.kind, ev::TruthKind::LabelField);
  EXPECT_DOUBLE_EQ(m.entries[1].truth.min_label, 30);
  EXPECT_EQ(m.entries[2].truth.kind, ev::TruthKind::EmptyScene);
  EXPECT_DOUBLE_EQ(m.entries[2].truth.min_difference_mm, 5);

  auto expectError = [&](const std::string& name, const std::string& text,
                         std::vector<std::string> parts) {
    const std::string path = dir.write(name, text);
    try {
      ev::loadManifest(path);
      ADD_FAILURE() << name << " must be refused";
    } catch (const std::runtime_error& e) {
      parts.push_back(path);
      for (const std::string& p : parts) {
        EXPECT_NE(std::string(e.what()).find(p), std::string::npos)
            << name << ": '" << e.what() << "' does not name " << p;
      }
    }
  };
  const std::string head = "data_root: data\ncaptures:\n";
  expectError("missing_input.yaml",
              head + "  - {name: lost, family: f, input: gone.npy, truth: {mask: mask.png}}\n",
              {"entry 1 'lost'", "gone.npy", "does not exist"});
  expectError("missing_mask.yaml",
              head +
                  "  - {name: a, family: f, input: in.npy, truth: {mask: mask.png}}\n"
                  "  - {name: b, family: f, input: in.npy, truth: {mask: nomask.png}}\n",
              {"entry 2 'b'", "nomask.png"});
  expectError("unknown_truth.yaml",
              head + "  - {name: odd, family: f, input: in.npy, truth: {boxes: x.txt}}\n",
              {"entry 1 'odd'", "unknown truth kind", "mask, label_field or empty_scene"});
  expectError("bad.yaml", head + "  - {name: broken, family: f\n", {"bad YAML", "line"});
  expectError("no_name.yaml", head + "  - {family: f, input: in.npy, truth: {mask: mask.png}}\n",
              {"entry 1", "missing key 'name'"});
  expectError("typo.yaml",
              head +
                  "  - {name: t, family: f, input: in.npy, truth: {mask: mask.png}, "
                  "intrinsic: x}\n",
              {"entry 1 't'", "unknown key 'intrinsic'"});
  expectError("twice.yaml",
              head +
                  "  - {name: d, family: f, input: in.npy, truth: {mask: mask.png}}\n"
                  "  - {name: d, family: f, input: in.npy, truth: {mask: mask.png}}\n",
              {"entry 2 'd'", "earlier entry"});
  try {
    ev::loadManifest(dir.file("absent.yaml"));
    ADD_FAILURE() << "a missing manifest must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("absent.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos) << e.what();
  }
}

// Detect flags go through the detect option table: names with or without
// dashes or as keywords, the flags' ranges and choices; unknown names, bad
// values and the ground truth as an input are refused, naming the capture.
TEST(EvalManifest, DetectFlagsByTheOptionTable) {
  gr::DetectValues s;
  ev::applyDetectFlags(s,
                       {{"method", "eigen-grid"},
                        {"--top", "5"},
                        {"refine", "false"},
                        {"resolution_mm", "3"},
                        {"approach", "auto"},
                        {"container", "none"}},
                       "x");
  EXPECT_EQ(s.method, gr::Method::EigenGrid);
  EXPECT_EQ(s.top, 5);
  EXPECT_FALSE(s.refine);
  EXPECT_DOUBLE_EQ(s.resolution_mm, 3.0);
  EXPECT_EQ(s.approach_mode, gr::ApproachMode::SupportPlane);
  EXPECT_FALSE(s.container);
  ev::applyDetectFlags(s, {{"no-refine", "false"}}, "x");
  EXPECT_TRUE(s.refine);
  auto refused = [](const gr::eval::DetectFlags& flags, const std::string& part) {
    gr::DetectValues v;
    try {
      ev::applyDetectFlags(v, flags, "capture 'c'");
      ADD_FAILURE() << flags[0].first << " must be refused";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("capture 'c'"), std::string::npos) << e.what();
    }
  };
  refused({{"mask", "m.png"}}, "ground truth is never an input");
  refused({{"background", "b.png"}}, "ground truth is never an input");
  refused({{"resolution-mm", "-1"}}, "in [");
  refused({{"unknown", "maybe"}}, "one of ceiling, obstacle, free");
  refused({{"bank", "b.bank"}}, "does not apply to method exact");
  try {
    ev::applyDetectFlags(s, {{"topp", "5"}}, "capture 'c'");
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("capture 'c': unknown detect flag 'topp'"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ev::applyDetectFlags(s, {{"top", "five"}}, "c"), std::runtime_error);
}

// A detection on the synthetic box scene through a manifest entry: the box is
// the only graspable object, so the top grasp is on it, and no returned grasp
// collides with the points.
TEST(EvalRun, SyntheticBoxCaptureIsOnThePart) {
  const TempDir dir;
  const BoxScene box;
  gr::savePcd(dir.file("box.pcd"), *box.cloud);
  ASSERT_TRUE(cv::imwrite(dir.file("box_mask.png"), box.truth));
  const std::string manifest = dir.write("m.yaml", R"(captures:
  - name: box
    family: synthetic
    input: box.pcd
    detect: {top: 5}
    truth: {mask: box_mask.png}
)");
  const ev::Manifest m = ev::loadManifest(manifest);
  cv::Mat overlay;
  const ev::CaptureResult r =
      ev::evaluateCapture(m.entries[0], {{"threads", "1"}}, gr::defaultParallelHand(), &overlay);
  ASSERT_TRUE(r.error.empty()) << r.error;
  ASSERT_FALSE(r.grasps.empty());
  EXPECT_LE(r.grasps.size(), 5u);
  EXPECT_EQ(r.hitsAt(1), 1);
  EXPECT_EQ(r.collisions(), 0);
  EXPECT_EQ(r.threads, 1);
  EXPECT_GT(r.truth_pixels, 100);
  EXPECT_FALSE(overlay.empty());

  // A capture that fails (bad detect value) is reported, not thrown.
  const ev::CaptureResult bad = ev::evaluateCapture(
      m.entries[0], {{"resolution-mm", "0.5"}, {"max-work", "1"}}, gr::defaultParallelHand());
  EXPECT_FALSE(bad.error.empty());
  EXPECT_TRUE(bad.grasps.empty());
}

// The shipped manifest on the real captures, detect defaults: every capture
// runs and is reported, every returned grasp is collision-free against the
// raw points and closes on some of them, and the precisions stay at least a
// little below those measured (docs/eval.md: all 83 % / 78 %, Primesense
// 100 % / 96 %, ARC 100 % / 80 %, PhoXi 75 % / 80 %, mOSD 67 % / 58 %).
TEST(EvalRun, ShippedManifestOnRealCaptures) {
  const std::string data = GRASPABILITY_DATA_DIR;
  if (!fs::is_directory(data)) GTEST_SKIP() << data << " is absent";
  const ev::Manifest m = ev::loadManifest(gr::test::sourcePath("eval/real_captures.yaml"), data);
  ASSERT_EQ(m.entries.size(), 18u);
  std::vector<ev::CaptureResult> results;
  for (const ev::ManifestEntry& e : m.entries) {
    results.push_back(ev::evaluateCapture(e, m.detect, gr::defaultParallelHand()));
    const ev::CaptureResult& r = results.back();
    EXPECT_TRUE(r.error.empty()) << e.name << ": " << r.error;
    EXPECT_GT(r.truth_pixels, 0) << e.name;
    EXPECT_EQ(r.collisions(), 0) << e.name;
    EXPECT_EQ(r.emptyGaps(), 0) << e.name;
  }
  const std::vector<ev::Summary> s = ev::summarize(results);
  EXPECT_EQ(s.back().captures, 18);
  EXPECT_EQ(s.back().failed, 0);
  EXPECT_EQ(s.back().colliding, 0);
  const auto family = [&](const std::string& name) -> const ev::Summary& {
    const auto it =
        std::find_if(s.begin(), s.end(), [&](const ev::Summary& f) { return f.group == name; });
    EXPECT_NE(it, s.end()) << name;
    return it == s.end() ? s.back() : *it;
  };
  EXPECT_GE(s.back().precision1(), 0.75);
  EXPECT_GE(s.back().precision5(), 0.75);
  EXPECT_GE(family("primesense-board").precision1(), 0.85);  // never the robot's own fingers
  EXPECT_GE(family("primesense-board").precision5(), 0.9);
  EXPECT_EQ(family("arc-tote").precision1(), 1.0);  // inside the tote, not on its rim
  EXPECT_GE(family("arc-tote").precision5(), 0.8);
  EXPECT_GE(family("phoxi-bin").precision5(), 0.75);
  EXPECT_GE(family("mosd-tabletop").precision5(), 0.5);
  const std::string table = ev::formatTable(results, s);
  for (const ev::ManifestEntry& e : m.entries) {
    EXPECT_NE(table.find(e.name), std::string::npos) << e.name;
  }
  std::cout << table;
}

// The command line: the table on stdout, the CSV, JSON and montage files;
// a bad manifest exits 1 naming it, a bad --detect flag is a usage error (2).
TEST(EvalCli, WritesReportsAndExitCodes) {
  const char* cli = std::getenv("GRASPABILITY_CLI");
  if (!cli || !fs::exists(cli)) GTEST_SKIP() << "GRASPABILITY_CLI is not set";
  const TempDir dir;
  const BoxScene box;
  gr::savePcd(dir.file("box.pcd"), *box.cloud);
  ASSERT_TRUE(cv::imwrite(dir.file("box_mask.png"), box.truth));
  const std::string manifest = dir.write("m.yaml", R"(captures:
  - {name: box, family: synthetic, input: box.pcd, truth: {mask: box_mask.png}}
)");
  auto run = [&](const std::string& args) {
    const std::string command =
        "'" + std::string(cli) + "' -q eval " + args + " > '" + dir.file("out.txt") + "' 2>&1";
    const int status = std::system(command.c_str());
    std::ifstream in(dir.file("out.txt"));
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return std::make_pair(WIFEXITED(status) ? WEXITSTATUS(status) : -1, text);
  };
  auto [code, out] =
      run("'" + manifest + "' --detect threads=1 --csv '" + dir.file("r.csv") + "' --json '" +
          dir.file("r.json") + "' --montage '" + dir.file("r.png") + "'");
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("synthetic"), std::string::npos) << out;
  std::ifstream csv(dir.file("r.csv"));
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("level,name,family,captures,precision_at_1", 0), 0u) << header;
  std::ifstream json_file(dir.file("r.json"));
  const nlohmann::json j = nlohmann::json::parse(json_file);
  EXPECT_EQ(j["all"]["captures"], 1);
  EXPECT_EQ(j["all"]["colliding_grasps"], 0);
  EXPECT_EQ(j["detect"]["threads"], "1");
  EXPECT_FALSE(cv::imread(dir.file("r.png")).empty());

  std::tie(code, out) = run("'" + dir.file("absent.yaml") + "'");
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("absent.yaml"), std::string::npos) << out;
  std::tie(code, out) = run("'" + manifest + "' --detect topp=3");
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("unknown detect flag 'topp'"), std::string::npos) << out;
}
