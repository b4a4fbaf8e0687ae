// Tests of the `graspability` command-line tool, run as a child process.
// The binary comes from the GRASPABILITY_CLI environment variable (set by
// tests/CMakeLists.txt); the tests skip when it is unset.

#include <graspability/io/io.h>
#include <graspability/synthetic/synthetic.h>
#include <graspability/version.h>

#include "support/grasp_checks.h"

#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>
#include <pcl/PolygonMesh.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validator.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <sys/wait.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace fs = std::filesystem;
namespace gr = graspability;

namespace {

struct Result {
  int code = -1;
  std::string output;
};

std::string cliPath() {
  const char* p = std::getenv("GRASPABILITY_CLI");
  return p ? std::string(p) : std::string();
}

#define REQUIRE_CLI()                                                           \
  do {                                                                          \
    if (cliPath().empty() || !fs::exists(cliPath()))                            \
      GTEST_SKIP() << "GRASPABILITY_CLI is not set to the graspability binary"; \
  } while (0)

/// Runs the tool with `args`; output is stdout, plus stderr when `with_stderr`.
/// `env` (e.g. "env VAR=value") is put before the command.
Result run(const std::string& args, bool with_stderr = true, const std::string& env = "") {
  const std::string command = (env.empty() ? "" : env + " ") + "'" + cliPath() + "' " + args +
                              (with_stderr ? " 2>&1" : " 2>/dev/null");
  Result r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) r.output.append(buffer, n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// Temporary folder shared by the tests of this file, with one synthetic box scene.
class Cli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One folder per process: ctest runs the tests of this file in parallel processes.
    dir_ = fs::temp_directory_path() /
           ("graspability_test_cli_" + std::to_string(static_cast<long>(::getpid())));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  static std::string file(const std::string& name) { return (dir_ / name).string(); }
  /// The box scene as a PCD, made once by `graspability synth`.
  static std::string boxScene() {
    const std::string path = file("box.pcd");
    if (!fs::exists(path)) {
      const Result r = run("synth --scene box --seed 1 --out " + path + " --quiet");
      EXPECT_EQ(r.code, 0) << r.output;
    }
    return path;
  }
  /// Coarse settings that keep a detection on the box scene fast.
  static std::string coarse() {
    return " --resolution-mm 4 --width-step-mm 10 --angle-step-deg 30 --max-levels 3 --top 3";
  }
  static fs::path dir_;
};
fs::path Cli::dir_;

void expectUsageError(const std::string& args, const std::string& needle) {
  const Result r = run(args);
  EXPECT_EQ(r.code, 2) << args << "\n" << r.output;
  EXPECT_NE(r.output.find(needle), std::string::npos)
      << args << ": output lacks '" << needle << "':\n"
      << r.output;
}

}  // namespace

TEST_F(Cli, UsageVersionAndHelp) {
  REQUIRE_CLI();
  EXPECT_EQ(run("").code, 2);  // a subcommand is required
  expectUsageError("frobnicate", "subcommand");
  const Result version = run("--version");
  EXPECT_EQ(version.code, 0);
  EXPECT_NE(version.output.find(std::string("graspability ") + GRASPABILITY_VERSION),
            std::string::npos)
      << version.output;
  const Result help = run("detect --help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.output.find("--intrinsics"), std::string::npos);
  expectUsageError("--quiet --verbose synth --scene box --out " + file("x.pcd"), "--quiet");
}

/// The CLI run with glibc's loader listing every object it loads
/// (LD_DEBUG=files; LD_DEBUG_OUTPUT would send its lines to a file instead of stderr).
Result runListingLoads(const std::string& args) {
  return run(args, true, "env -u LD_DEBUG_OUTPUT LD_DEBUG=files");
}

/// Whether a runListingLoads() result lists the loaded objects (it always
/// loads libopencv_core).
::testing::AssertionResult listsLoads(const Result& r) {
  if (r.output.find("libopencv_core") != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "LD_DEBUG=files lists no loaded objects:\n"
                                       << r.output.substr(0, 2000);
}

/// Whether the CLI of that run links a shared libgraspability_io, which opens
/// its plugins on first use (a static one links imgcodecs and pcl_io directly).
bool sharedIo(const Result& r) { return r.output.find("libgraspability_io") != std::string::npos; }

// OpenCV's imgcodecs (and its ~140 libraries) is opened only when an image
// is read or written (src/io/image_codecs.h).
TEST_F(Cli, ImageCodecsLoadOnlyForImages) {
  REQUIRE_CLI();
  const std::string scene = boxScene();
  const Result plain =
      runListingLoads("-q detect " + scene + coarse() + " --json " + file("codecs.json"));
  ASSERT_EQ(plain.code, 0) << plain.output;
  ASSERT_TRUE(listsLoads(plain));
  if (!sharedIo(plain))
    GTEST_SKIP() << "a static graspability_io links imgcodecs directly (no plugin)";
  EXPECT_EQ(plain.output.find("libopencv_imgcodecs"), std::string::npos);
  EXPECT_EQ(plain.output.find("libgraspability_imgcodecs"), std::string::npos);

  const std::string png = file("codecs.png");
  const Result image = runListingLoads("-q detect " + scene + coarse() + " --image " + png);
  ASSERT_EQ(image.code, 0) << image.output.substr(0, 2000);
  EXPECT_NE(image.output.find("libgraspability_imgcodecs"), std::string::npos);
  EXPECT_NE(image.output.find("libopencv_imgcodecs"), std::string::npos);
  const cv::Mat decoded = cv::imread(png, cv::IMREAD_COLOR);
  EXPECT_FALSE(decoded.empty()) << png;
}

// PCL's io (and VTK, OpenNI, ...) is opened only when a PCD file is read or
// written or a PLY file written (src/io/pcl_io_codecs.h): a depth image in and
// JSON out never load it.
TEST_F(Cli, PclIoLoadsOnlyForPcdAndPly) {
  REQUIRE_CLI();
  // The box scene's depth as a float32 .npy (metres, NaN without data), with
  // the synthetic camera's intrinsics.
  const auto cloud = gr::loadPcd(boxScene());
  const std::string npy = file("box_depth.npy");
  {
    std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" +
                         std::to_string(cloud->height) + ", " + std::to_string(cloud->width) +
                         "), }";
    while ((10 + header.size() + 1) % 64 != 0) header += ' ';
    header += '\n';
    std::ofstream out(npy, std::ios::binary);
    const std::uint16_t header_len = static_cast<std::uint16_t>(header.size());
    out.write("\x93NUMPY\x01\x00", 8);
    out.put(static_cast<char>(header_len & 0xff));
    out.put(static_cast<char>(header_len >> 8));
    out << header;
    for (const auto& p : *cloud) out.write(reinterpret_cast<const char*>(&p.z), sizeof(float));
    ASSERT_TRUE(out.good()) << npy;
  }
  const auto camera = gr::makeNamedScene("box", 1).camera;
  const std::string intrinsics = std::to_string(camera.fx) + "," + std::to_string(camera.fy) + "," +
                                 std::to_string(camera.cx) + "," + std::to_string(camera.cy);
  const std::string depth_args = "-q detect " + npy + " --intrinsics " + intrinsics + coarse();
  const Result plain = runListingLoads(depth_args + " --json " + file("pcl_io.json"));
  ASSERT_EQ(plain.code, 0) << plain.output.substr(0, 2000);
  ASSERT_TRUE(listsLoads(plain));
  if (!sharedIo(plain))
    GTEST_SKIP() << "a static graspability_io links pcl_io directly (no plugin)";
  EXPECT_EQ(plain.output.find("libpcl_io"), std::string::npos);
  EXPECT_EQ(plain.output.find("libvtk"), std::string::npos);
  EXPECT_EQ(plain.output.find("libgraspability_pcl_io"), std::string::npos);

  const std::string ply = file("pcl_io.ply");
  const Result with_ply = runListingLoads(depth_args + " --ply " + ply);
  ASSERT_EQ(with_ply.code, 0) << with_ply.output.substr(0, 2000);
  EXPECT_NE(with_ply.output.find("libgraspability_pcl_io"), std::string::npos);
  EXPECT_NE(with_ply.output.find("libpcl_io"), std::string::npos);
  pcl::PolygonMesh mesh;
  ASSERT_EQ(pcl::io::loadPLYFile(ply, mesh), 0) << ply;
  EXPECT_GT(mesh.cloud.width * mesh.cloud.height, 1000u);
  EXPECT_FALSE(mesh.polygons.empty());

  const Result pcd =
      runListingLoads("-q detect " + boxScene() + coarse() + " --json " + file("pcl_io_pcd.json"));
  ASSERT_EQ(pcd.code, 0) << pcd.output.substr(0, 2000);
  EXPECT_NE(pcd.output.find("libgraspability_pcl_io"), std::string::npos);
}

// bench reads only what it is given and writes to the current folder by default.
TEST_F(Cli, BenchNamesItsCapturesAndOutputs) {
  REQUIRE_CLI();
  expectUsageError("bench --hands parallel", "--captures");
  const Result no_intrinsics = run("bench --captures " + file("depth_0.npy"));
  EXPECT_EQ(no_intrinsics.code, 1) << no_intrinsics.output;
  EXPECT_NE(no_intrinsics.output.find("--intrinsics"), std::string::npos) << no_intrinsics.output;
  const Result help = run("bench --help");
  EXPECT_EQ(help.code, 0);
  for (const char* default_output : {"bench.md", "bench.csv", "bench-cache"})
    EXPECT_NE(help.output.find(default_output), std::string::npos) << default_output << "\n"
                                                                   << help.output;
  EXPECT_EQ(help.output.find("docs/"), std::string::npos) << help.output;
  EXPECT_EQ(help.output.find("shared/data"), std::string::npos) << help.output;
}

// bench --latency runs `detect` itself, in-process: the grasps it reports are
// those of the command, and every timed run is in the CSV.
TEST_F(Cli, BenchLatencyTimesTheDetectCommand) {
  REQUIRE_CLI();
  const std::string box = boxScene();
  const std::string md = file("latency.md"), csv = file("latency.csv");
  const Result r = run("bench --latency --captures " + box +
                       " --configs grid --repeats 2 --threads 1 "
                       "--out-md " +
                       md + " --out-csv " + csv);
  ASSERT_EQ(r.code, 0) << r.output;
  const Result detect = run("detect " + box + " --no-refine --threads 1 --json -", false);
  ASSERT_EQ(detect.code, 0);
  const auto count_at = detect.output.find("\"grasp_count\":");
  ASSERT_NE(count_at, std::string::npos) << detect.output;
  const int grasps = std::stoi(detect.output.substr(count_at + 14));
  ASSERT_GT(grasps, 0);
  std::ifstream md_in(md);
  std::string md_text((std::istreambuf_iterator<char>(md_in)), std::istreambuf_iterator<char>());
  const std::string row = "| " + box + " | 10 mm/10 deg grid, no refinement | ";
  const auto row_at = md_text.find(row);
  ASSERT_NE(row_at, std::string::npos) << md_text;
  const std::string line = md_text.substr(row_at, md_text.find('\n', row_at) - row_at);
  const std::string last = line.substr(line.rfind('|', line.size() - 2) + 1);
  EXPECT_EQ(std::stoi(last), grasps) << line;
  // One row per timed run, with the search stage's time among its columns.
  std::ifstream csv_in(csv);
  std::string header, csv_line;
  ASSERT_TRUE(std::getline(csv_in, header));
  EXPECT_NE(header.find(",evaluate_ms,"), std::string::npos) << header;
  int timed = 0;
  while (std::getline(csv_in, csv_line)) {
    EXPECT_EQ(csv_line.rfind(box + ",grid,", 0), 0u) << csv_line;
    EXPECT_EQ(csv_line.substr(csv_line.rfind(',') + 1), std::to_string(grasps)) << csv_line;
    ++timed;
  }
  EXPECT_EQ(timed, 2);
  expectUsageError("bench --latency --captures " + box + " --configs fastest",
                   "default, default-fft");
  expectUsageError("bench --captures " + box + " --configs grid", "needs --latency");
  expectUsageError("bench --latency --captures " + box + " --hands parallel",
                   "does not apply to --latency");
  expectUsageError("bench --latency --captures " + box + " --reference exact-box",
                   "does not apply to --latency");
  expectUsageError("bench --captures " + box + " --reference eigen-fit", "exact,exact-box");
  expectUsageError("bench --captures " + box + " --reference-grasps 0", "--reference-grasps");
  expectUsageError("bench --latency --captures synthetic:bin:1", "synthetic scene");
  expectUsageError("bench --latency --captures " + file("depth_0.npy"), "--intrinsics");
}

TEST_F(Cli, MissingAndBadInputFilesExitOne) {
  REQUIRE_CLI();
  const std::string missing = file("no_such_cloud.pcd");
  Result r = run("detect " + missing);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("graspability: error:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(missing), std::string::npos) << r.output;

  const std::string garbage = file("garbage.pcd");
  std::ofstream(garbage) << "hello, not a cloud\n";
  r = run("detect " + garbage);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find(garbage), std::string::npos) << r.output;

  // A depth image without intrinsics names the missing flag.
  const std::string png = file("depth16.png");
  ASSERT_TRUE(cv::imwrite(png, cv::Mat(24, 32, CV_16UC1, cv::Scalar(800))));
  r = run("detect " + png);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("--intrinsics"), std::string::npos) << r.output;

  const std::string hand = file("no_such_hand.yaml");
  r = run("detect " + boxScene() + " --hand " + hand);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find(hand), std::string::npos) << r.output;
}

TEST_F(Cli, BadFlagValuesExitTwo) {
  REQUIRE_CLI();
  const std::string in = "detect " + boxScene();
  expectUsageError(in + " --resolution-mm -1", "--resolution-mm");
  expectUsageError(in + " --resolution-mm=0", "--resolution-mm");
  expectUsageError(in + " --top 0", "--top");
  expectUsageError(in + " --width-step-mm 0", "--width-step-mm");
  expectUsageError(in + " --angle-step-deg 500", "--angle-step-deg");
  expectUsageError(in + " --fill-holes 99", "--fill-holes");
  expectUsageError(in + " --threads -2", "--threads");
  expectUsageError(in + " --roi 1,2,3", "--roi");
  expectUsageError(in + " --roi 0,0,0,-1,1,1", "--roi");
  expectUsageError(in + " --roi a,b,c,d,e,f", "--roi");
  expectUsageError(in + " --method foo", "--method");
  expectUsageError(in + " --approach 0,0,0", "--approach");
  expectUsageError(in + " --approach sideways", "--approach");
  expectUsageError(in + " --heightmap", "--pixel-mm");
  expectUsageError(in + " --pixel-mm 1 --height-step-mm 1", "--heightmap");
  expectUsageError(in + " --bank " + file("x.bank"), "--bank");
  expectUsageError(in + " --method eigen-grid --fit-order 4,12", "--fit-order");
  expectUsageError(in + " --method eigen-fit --fit-order 4", "--fit-order");
  expectUsageError(in + " --method eigen-fit --contribution-ratio 1.5", "--contribution-ratio");
  expectUsageError(in + " --intrinsics 1,2", "--intrinsics");
  expectUsageError(in + " --min-contact-mm2 -1", "--min-contact-mm2");
  expectUsageError(in + " --min-contact-ratio 1.5", "--min-contact-ratio");
  // NaN passes every range comparison: each number flag refuses it by name.
  expectUsageError(in + " --tcp-offset-mm nan", "--tcp-offset-mm");
  expectUsageError(in + " --pregrasp-mm nan", "--pregrasp-mm");
  expectUsageError(in + " --resolution-mm nan", "--resolution-mm");
  // ... but a missing intrinsics file is a runtime error naming the file.
  const Result missing_k = run(in + " --intrinsics " + file("no_such_camera.intr"));
  EXPECT_EQ(missing_k.code, 1) << missing_k.output;
  EXPECT_NE(missing_k.output.find("no_such_camera.intr"), std::string::npos) << missing_k.output;
  expectUsageError("detect", "input");
  expectUsageError("synth --scene no-such-scene --out " + file("x.pcd"), "--scene");
  expectUsageError("synth --scene box", "--out");
}

TEST_F(Cli, SynthWritesAReadableOrganizedPcd) {
  REQUIRE_CLI();
  const std::string out = file("synth_box.pcd");
  const Result r = run("synth --scene box --seed 5 --out " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  const auto cloud = graspability::loadPcd(out);
  EXPECT_TRUE(cloud->isOrganized());
  std::size_t finite = 0;
  float zmin = 1e9f, zmax = -1e9f;
  for (const auto& p : *cloud) {
    if (!std::isfinite(p.z)) continue;
    ++finite;
    zmin = std::min(zmin, p.z);
    zmax = std::max(zmax, p.z);
  }
  EXPECT_GT(finite, cloud->size() / 2);
  // Box top at 0.75 m, floor at 0.8 m below the camera (synthetic.h).
  EXPECT_NEAR(zmin, 0.75f, 0.002f);
  EXPECT_GT(zmax, 0.8f - 1e-3f);

  const Result bad = run("synth --scene box --out " + file("no/such/dir/x.pcd"));
  EXPECT_EQ(bad.code, 1) << bad.output;
  EXPECT_NE(bad.output.find("no/such/dir/x.pcd"), std::string::npos) << bad.output;
}

namespace {

/// The 120 × 40 × 50 mm box fits the 20–60 mm hand only across its 40 mm side (y).
void expectBoxGrasp(const nlohmann::json& best) {
  EXPECT_EQ(best["rank"], 1);
  EXPECT_LT(std::abs(best["position_m"][0].get<double>()), 0.06);
  EXPECT_LT(std::abs(best["position_m"][1].get<double>()), 0.01);
  EXPECT_GT(std::abs(best["closing"][1].get<double>()), 0.9);
  EXPECT_GE(best["opening_width_m"].get<double>(), 0.04);
  EXPECT_GT(best["score"].get<double>(), 0.0);
}

}  // namespace

TEST_F(Cli, DetectOnBoxWritesJsonAndOverlay) {
  REQUIRE_CLI();
  const std::string json = file("box.json"), image = file("box.png");
  const Result r = run("detect " + boxScene() + coarse() + " --json " + json + " --image " + image);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("rank"), std::string::npos) << r.output;  // the table

  std::ifstream in(json);
  const nlohmann::json doc = nlohmann::json::parse(in);
  ASSERT_TRUE(doc["grasps"].is_array());
  ASSERT_GE(doc["grasps"].size(), 1u);
  EXPECT_LE(doc["grasps"].size(), 3u);  // --top 3
  expectBoxGrasp(doc["grasps"][0]);

  const cv::Mat overlay = cv::imread(image, cv::IMREAD_COLOR);
  ASSERT_FALSE(overlay.empty());
  EXPECT_GE(overlay.cols, 640);
}

TEST_F(Cli, DetectWithEigenFitMethod) {
  REQUIRE_CLI();
  const std::string json = file("box_fit.json");
  const Result r = run("detect " + boxScene() + coarse() + " --method eigen-fit --json " + json);
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(json);
  const nlohmann::json doc = nlohmann::json::parse(in);
  ASSERT_GE(doc["grasps"].size(), 1u);
  expectBoxGrasp(doc["grasps"][0]);
}

TEST_F(Cli, ContactRuleFlags) {
  REQUIRE_CLI();
  // The paper's plain T > 0 and the half-gap bar are both selectable;
  // the box (40 mm across a 60 mm opening) passes both.
  for (const char* rule : {" --min-contact-mm2 0", " --min-contact-mm2 0 --min-contact-ratio 0.5",
                           " --min-contact-mm2 50"}) {
    const Result r = run("detect " + boxScene() + coarse() + rule + " --json -", false);
    ASSERT_EQ(r.code, 0) << rule << ": " << r.output;
    EXPECT_GE(nlohmann::json::parse(r.output)["grasps"].size(), 1u) << rule;
  }
}

TEST_F(Cli, DetectJsonToStdout) {
  REQUIRE_CLI();
  const Result r = run("detect " + boxScene() + coarse() + " --json - --verbose", false);
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json doc = nlohmann::json::parse(r.output);  // nothing but JSON on stdout
  EXPECT_EQ(doc["input"], boxScene());
  EXPECT_GE(doc["grasps"].size(), 1u);
  EXPECT_TRUE(doc["hand"].contains("opening_max_m"));
}

// --camera-pose: the JSON's grasps are the camera-frame ones moved by the
// pose (a half turn about x and a translation, checked by hand), with the TCP
// and pre-grasp points back along the approach; a pose in millimetres fails.
TEST_F(Cli, CameraPosePutsTheGraspsInTheBaseFrame) {
  REQUIRE_CLI();
  const std::string pose = file("camera.pose.txt");
  std::ofstream(pose) << "1 0 0 0.5\n0 -1 0 0.25\n0 0 -1 1.0\n0 0 0 1\n";
  const std::string args = "detect " + boxScene() + coarse() + " --json -";
  const Result cam = run(args, false);
  const Result base =
      run(args + " --camera-pose " + pose + " --tcp-offset-mm 20 --pregrasp-mm 80", false);
  ASSERT_EQ(cam.code, 0) << cam.output;
  ASSERT_EQ(base.code, 0) << base.output;
  const nlohmann::json c = nlohmann::json::parse(cam.output),
                       b = nlohmann::json::parse(base.output);
  EXPECT_NE(b["frame"].get<std::string>().find("robot base"), std::string::npos) << b["frame"];
  ASSERT_EQ(b["grasps"].size(), c["grasps"].size());
  ASSERT_GE(b["grasps"].size(), 1u);
  for (std::size_t k = 0; k < b["grasps"].size(); ++k) {
    const auto& pc = c["grasps"][k]["position_m"];
    const auto& pb = b["grasps"][k]["position_m"];
    EXPECT_NEAR(pb[0].get<double>(), 0.5 + pc[0].get<double>(), 1e-9);
    EXPECT_NEAR(pb[1].get<double>(), 0.25 - pc[1].get<double>(), 1e-9);
    EXPECT_NEAR(pb[2].get<double>(), 1.0 - pc[2].get<double>(), 1e-9);
    const auto& a = b["grasps"][k]["approach"];
    EXPECT_NEAR(a[2].get<double>(), -c["grasps"][k]["approach"][2].get<double>(), 1e-9);
    for (int i = 0; i < 3; ++i) {
      const double p = pb[i].get<double>(), ai = a[i].get<double>();
      EXPECT_NEAR(b["grasps"][k]["tcp_position_m"][i].get<double>(), p - 0.020 * ai, 1e-9);
      EXPECT_NEAR(b["grasps"][k]["pregrasp_position_m"][i].get<double>(), p - 0.100 * ai, 1e-9);
    }
  }
  const std::string mm = file("camera_mm.pose.txt");
  std::ofstream(mm) << "1 0 0 500\n0 -1 0 250\n0 0 -1 1000\n0 0 0 1\n";
  const Result bad = run(args + " --camera-pose " + mm);
  EXPECT_EQ(bad.code, 1) << bad.output;
  EXPECT_NE(bad.output.find(mm), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("in mm?"), std::string::npos) << bad.output;
}

// --hand NAME finds a shipped hand (same grasps as its file); an unknown
// name lists the shipped ones. --nms-distance-mm keeps grasps that far apart.
TEST_F(Cli, HandByNameAndNmsDistance) {
  REQUIRE_CLI();
  const std::string args = "detect " + boxScene() + coarse() + " --json -";
  const Result by_name = run(args + " --hand parallel_wide", false);
  const Result by_file =
      run(args + " --hand " + gr::test::sourcePath("hands/parallel_wide.yaml"), false);
  ASSERT_EQ(by_name.code, 0) << by_name.output;
  ASSERT_EQ(by_file.code, 0) << by_file.output;
  EXPECT_EQ(nlohmann::json::parse(by_name.output)["grasps"],
            nlohmann::json::parse(by_file.output)["grasps"]);
  const Result unknown = run(args + " --hand no_such_hand");
  EXPECT_EQ(unknown.code, 1) << unknown.output;
  EXPECT_NE(unknown.output.find("no_such_hand"), std::string::npos) << unknown.output;
  EXPECT_NE(unknown.output.find("parallel_wide"), std::string::npos) << unknown.output;
  const Result far = run(args + " --nms-distance-mm 40", false);
  ASSERT_EQ(far.code, 0) << far.output;
  const nlohmann::json grasps = nlohmann::json::parse(far.output)["grasps"];
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    for (std::size_t j = i + 1; j < grasps.size(); ++j) {
      const auto& a = grasps[i]["pixel"];
      const auto& b = grasps[j]["pixel"];
      const double cells = std::hypot(a[0].get<double>() - b[0].get<double>(),
                                      a[1].get<double>() - b[1].get<double>());
      EXPECT_GE(cells * 4.0, 40.0 - 1e-6) << i << " " << j;  // 4 mm cells (coarse())
    }
  }
}

TEST_F(Cli, NoGraspIsNotAnError) {
  REQUIRE_CLI();
  // A flat height map: nothing stands out, so nothing can be grasped.
  const std::string flat = file("flat.png"), json = file("flat.json");
  ASSERT_TRUE(cv::imwrite(flat, cv::Mat(60, 60, CV_8UC1, cv::Scalar(100))));
  const Result r =
      run("detect " + flat + " --heightmap --pixel-mm 2 --height-step-mm 0.5 --json " + json);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("no grasp found"), std::string::npos) << r.output;
  std::ifstream in(json);
  const nlohmann::json doc = nlohmann::json::parse(in);
  ASSERT_TRUE(doc["grasps"].is_array());
  EXPECT_TRUE(doc["grasps"].empty());
  EXPECT_EQ(doc["grasp_count"], 0);
}

TEST_F(Cli, DetectWithRoiOutsideTheCloudFails) {
  REQUIRE_CLI();
  const Result r = run("detect " + boxScene() + coarse() + " --roi 5,5,5,6,6,6");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("--roi"), std::string::npos) << r.output;
}

namespace {

/// Validates `doc` against docs/grasps.schema.json (valijson); "" when valid,
/// else the first errors with their JSON paths.
std::string schemaErrors(const nlohmann::json& doc) {
  std::ifstream in(gr::test::sourcePath("docs/grasps.schema.json"));
  const nlohmann::json schema_doc = nlohmann::json::parse(in);
  valijson::Schema schema;
  valijson::SchemaParser parser;
  valijson::adapters::NlohmannJsonAdapter schema_adapter(schema_doc);
  parser.populateSchema(schema_adapter, schema);
  valijson::Validator validator;
  valijson::ValidationResults results;
  valijson::adapters::NlohmannJsonAdapter adapter(doc);
  if (validator.validate(schema, adapter, &results)) return "";
  std::string out;
  valijson::ValidationResults::Error e;
  for (int n = 0; n < 5 && results.popError(e); ++n) {
    std::string at;
    for (const std::string& c : e.context) at += c;
    out += at + ": " + e.description + "\n";
  }
  return out;
}

}  // namespace

// The JSON validates against docs/grasps.schema.json and records how it was
// made (read back from the estimator); the schema refuses a document that
// breaks it. image_pixel is the pinhole projection of the grasp's position
// (the synthetic camera's intrinsics, fitted from the organized cloud).
TEST_F(Cli, JsonValidatesAgainstTheSchemaAndRecordsItsParameters) {
  REQUIRE_CLI();
  const std::string overlay = file("camera_overlay.png"), ply = file("grasps.ply");
  const Result r = run("detect " + boxScene() + coarse() + " --json - --camera-image " + overlay +
                           " --ply " + ply + " --nms-distance-mm 12",
                       false);
  ASSERT_EQ(r.code, 0) << r.output;
  nlohmann::json doc = nlohmann::json::parse(r.output);
  EXPECT_EQ(schemaErrors(doc), "");
  EXPECT_EQ(doc["schema_version"], gr::kJsonSchemaVersion);
  const auto& p = doc["parameters"];
  EXPECT_EQ(p["method"], "exact");
  EXPECT_NEAR(p["resolution_m"].get<double>(), 0.004, 1e-12);
  EXPECT_NEAR(p["angle_step_deg"].get<double>(), 30.0, 1e-9);
  EXPECT_EQ(p["max_levels"], 3);
  EXPECT_EQ(p["top_k"], 3);
  EXPECT_NEAR(p["nms_distance_m"].get<double>(), 0.012, 1e-12);
  EXPECT_EQ(p["refine"], true);
  EXPECT_EQ(p["approach_mode"], "by_view");
  EXPECT_EQ(p["approach_source"], "camera");  // the box's floor faces the camera
  EXPECT_EQ(p["workspace_mode"], "auto");
  EXPECT_NEAR(p["approach_axis"][2].get<double>(), 1.0, 1e-12);
  EXPECT_EQ(p["unknown_cells"], "shadow_ceiling");

  // image_pixel against the cloud's own pixels: the organized cloud's point at
  // that pixel lies on the ray through the grasp position.
  const auto cloud = gr::loadPcd(boxScene());
  const gr::ImageProjection k = gr::fitImageProjection(*cloud);
  ASSERT_EQ(k.model, gr::ImageProjection::Model::Pinhole);
  EXPECT_LT(k.rms_px, 1e-3);
  ASSERT_GE(doc["grasps"].size(), 1u);
  const cv::Mat image = cv::imread(overlay, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  const int scale = image.cols / static_cast<int>(cloud->width);
  ASSERT_GE(scale, 1);
  for (const auto& g : doc["grasps"]) {
    const auto& pos = g["position_m"];
    const double x = pos[0], y = pos[1], z = pos[2];
    const double u = g["image_pixel"][0], v = g["image_pixel"][1];
    EXPECT_NEAR(u, k.fx * x / z + k.cx, 1e-6);
    EXPECT_NEAR(v, k.fy * y / z + k.cy, 1e-6);
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, cloud->width);
    EXPECT_GE(v, 0.0);
    EXPECT_LT(v, cloud->height);
    if (g["rank"] == 1) {
      // The line between the fingertips passes through the position's pixel: green there.
      const int cu = static_cast<int>((u + 0.5) * scale), cv_ = static_cast<int>((v + 0.5) * scale);
      int green = 0;
      for (int dv = -2; dv <= 2; ++dv)
        for (int du = -2; du <= 2; ++du) {
          const cv::Vec3b c = image.at<cv::Vec3b>(cv_ + dv, cu + du);
          if (c[1] > c[0] + 60 && c[1] > c[2] + 60) ++green;
        }
      EXPECT_GT(green, 0) << "no rank-1 colour at (" << u << ", " << v << ")";
    }
  }
  // The PLY: the cloud's finite points, then 8 corners and 12 triangles per finger.
  pcl::PolygonMesh mesh;
  ASSERT_EQ(pcl::io::loadPLYFile(ply, mesh), 0);
  std::size_t finite = 0;
  for (const auto& pt : *cloud)
    finite += std::isfinite(pt.x) && std::isfinite(pt.y) && std::isfinite(pt.z);
  const std::size_t grasps = doc["grasps"].size();
  EXPECT_EQ(mesh.cloud.width * mesh.cloud.height, finite + grasps * 2 * 8);
  EXPECT_EQ(mesh.polygons.size(), grasps * 2 * 12);

  // The schema is not a check that cannot fail.
  nlohmann::json broken = doc;
  broken["grasps"][0]["score"] = "high";
  EXPECT_NE(schemaErrors(broken), "");
  broken = doc;
  broken.erase("schema_version");
  EXPECT_NE(schemaErrors(broken), "");
  broken = doc;
  broken["parameters"]["method"] = "magic";
  EXPECT_NE(schemaErrors(broken), "");
}

// An unorganized cloud has no image: image_pixel is null, and --camera-image
// is refused before the search with the reason and the other view.
TEST_F(Cli, UnorganizedCloudHasNoImagePixelAndNoCameraImage) {
  REQUIRE_CLI();
  auto cloud = gr::loadPcd(boxScene());
  pcl::PointCloud<pcl::PointXYZ> flat;
  for (const auto& pt : *cloud)
    if (std::isfinite(pt.z)) flat.push_back(pt);
  const std::string path = file("box_unorganized.pcd");
  ASSERT_EQ(pcl::io::savePCDFileBinary(path, flat), 0);
  const Result r = run("detect " + path + coarse() + " --json -", false);
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json doc = nlohmann::json::parse(r.output);
  EXPECT_EQ(schemaErrors(doc), "");
  ASSERT_GE(doc["grasps"].size(), 1u);
  EXPECT_TRUE(doc["grasps"][0]["image_pixel"].is_null());
  const Result bad = run("detect " + path + coarse() + " --camera-image " + file("no.png"));
  EXPECT_EQ(bad.code, 1) << bad.output;
  EXPECT_NE(bad.output.find("has no image to draw on"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("--image"), std::string::npos) << bad.output;
}
