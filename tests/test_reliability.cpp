// Nothing lost, nothing runaway (docs/reliability.md). Atomic outputs (also
// under `ulimit -f` and on /dev/full), checked standard output, output paths
// checked before the search, bounded inputs and work, messages that name the
// cause, and the projection's cell rule (no border aliasing). CLI cases run the
// binary from GRASPABILITY_CLI (set by tests/CMakeLists.txt) under bash, with
// `ulimit` limits where a case needs them; they skip when it is unset.

#include <graspability/eigen/eigen_bank.h>
#include <graspability/io/atomic_file.h>
#include <graspability/graspability_estimation.h>
#include <graspability/scene/height_map_projection.h>
#include <graspability/io/io.h>
#include <graspability/scene/map_coverage.h>
#include <graspability/synthetic/synthetic.h>
#include "search/work_budget.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <pcl/console/print.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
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

/// Runs `bash -c '<prefix> exec CLI <args> <redirect>'`; output = stdout + stderr
/// unless `redirect` sends stdout elsewhere.
Result runBash(const std::string& prefix, const std::string& args,
               const std::string& redirect = "") {
  const std::string inner = prefix + " exec '" + cliPath() + "' " + args + " " + redirect;
  std::string quoted;
  for (char ch : inner) quoted += ch == '"' ? std::string("\\\"") : std::string(1, ch);
  const std::string command = "bash -c \"" + quoted + "\" 2>&1";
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
Result run(const std::string& args) { return runBash("", args); }

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

bool contains(const std::string& text, const std::string& needle) {
  return text.find(needle) != std::string::npos;
}
#define EXPECT_CONTAINS(text, needle) \
  EXPECT_TRUE(contains(text, needle)) << "lacks '" << (needle) << "':\n" << (text)
#define EXPECT_LACKS(text, needle) \
  EXPECT_FALSE(contains(text, needle)) << "has '" << (needle) << "':\n" << (text)

/// Folder of this test process (ctest runs tests in parallel processes).
class Reliability : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() /
           ("graspability_test_reliability_" + std::to_string(static_cast<long>(::getpid())));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  static std::string file(const std::string& name) { return (dir_ / name).string(); }
  static std::string boxScene() {
    const std::string path = file("box.pcd");
    if (!fs::exists(path)) {
      const Result r = run("synth --scene box --seed 1 --out " + path + " --quiet");
      EXPECT_EQ(r.code, 0) << r.output;
    }
    return path;
  }
  static std::string coarse() {
    return " --resolution-mm 4 --width-step-mm 10 --angle-step-deg 30 --max-levels 3 --top 3";
  }
  /// Files of the folder whose name starts with '.' (left-over temporaries).
  static std::vector<std::string> hiddenFiles() {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir_))
      if (e.path().filename().string().front() == '.') out.push_back(e.path().string());
    return out;
  }
  static fs::path dir_;
};
fs::path Reliability::dir_;

}  // namespace

// ---------------------------------------------------------------------------
// writeFileAtomic / checkOutputPath

TEST_F(Reliability, AtomicWriteReplacesKeepsModeAndFollowsLinks) {
  const std::string path = file("a.txt");
  gr::writeFileAtomic(path, "first", "test file");
  EXPECT_EQ(slurp(path), "first");
  ASSERT_EQ(::chmod(path.c_str(), 0640), 0);
  gr::writeFileAtomic(path, "second", "test file");
  EXPECT_EQ(slurp(path), "second");
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);
  // A link is followed: the file it names is replaced, the link stays a link.
  const std::string link = file("link.txt");
  fs::create_symlink(path, link);
  gr::writeFileAtomic(link, "third", "test file");
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(slurp(path), "third");
  // Non-regular targets are written in place.
  EXPECT_NO_THROW(gr::writeFileAtomic("/dev/null", "x", "test file"));
  EXPECT_TRUE(hiddenFiles().empty());
}

TEST_F(Reliability, AtomicWriteFailuresNameTheFileAndKeepTheOld) {
  EXPECT_THROW(
      {
        try {
          gr::writeFileAtomic(dir_.string(), "x", "JSON file");
        } catch (const std::runtime_error& e) {
          EXPECT_CONTAINS(std::string(e.what()), "folder");
          throw;
        }
      },
      std::runtime_error);
  const std::string missing = file("no_such_folder/out.json");
  try {
    gr::writeFileAtomic(missing, "x", "JSON file");
    ADD_FAILURE() << "no error for a missing folder";
  } catch (const std::runtime_error& e) {
    EXPECT_CONTAINS(std::string(e.what()), missing);
    EXPECT_CONTAINS(std::string(e.what()), "does not exist");
  }
  try {
    gr::writeFileAtomic("/dev/full", "x", "JSON file");
    ADD_FAILURE() << "no error on /dev/full";
  } catch (const std::runtime_error& e) {
    EXPECT_CONTAINS(std::string(e.what()), "/dev/full");
    EXPECT_CONTAINS(std::string(e.what()), "No space left");
  }
  EXPECT_THROW(gr::checkOutputPath(missing, "JSON file"), std::runtime_error);
  EXPECT_THROW(gr::checkOutputPath(dir_.string(), "JSON file"), std::runtime_error);
  EXPECT_NO_THROW(gr::checkOutputPath(file("new.json"), "JSON file"));
  EXPECT_FALSE(fs::exists(file("new.json")));  // the check leaves nothing behind
  EXPECT_TRUE(hiddenFiles().empty());
}

// ---------------------------------------------------------------------------
// Failed writes keep the old file, exit 1, name the file

TEST_F(Reliability, JsonAndOverlayUnderFileSizeLimitKeepTheOldFiles) {
  REQUIRE_CLI();
  const std::string json = file("detect.json"), png = file("detect.png");
  Result r = run("detect " + boxScene() + coarse() + " -q --json " + json + " --image " + png);
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string good_json = slurp(json), good_png = slurp(png);
  ASSERT_GT(good_json.size(), 1024u);
  ASSERT_TRUE(nlohmann::json::accept(good_json));
  // 1 KiB file-size limit: the new JSON (> 1 KiB) cannot be written.
  r = runBash("ulimit -f 1;", "detect " + boxScene() + coarse() + " -q --json " + json);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, json);
  EXPECT_CONTAINS(r.output, "File too large");
  EXPECT_EQ(slurp(json), good_json);
  // Same for the overlay (the JSON goes to stdout here).
  r = runBash("ulimit -f 1;", "detect " + boxScene() + coarse() + " -q --json - --image " + png,
              "> /dev/null");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, png);
  EXPECT_EQ(slurp(png), good_png);
  EXPECT_TRUE(hiddenFiles().empty());
}

TEST_F(Reliability, BankAndPcdUnderFileSizeLimit) {
  REQUIRE_CLI();
  const std::string bank = file("old.bank");
  std::ofstream(bank) << "previous bank";
  const std::string hand = std::string(GRASPABILITY_SOURCE_DIR) + "/hands/parallel.yaml";
  Result r =
      runBash("ulimit -f 4;", "bank build --hand " + hand +
                                  " --resolution-mm 4 --width-step-mm 10 --angle-step-deg 30 "
                                  "-q --out " +
                                  bank);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, bank);
  EXPECT_EQ(slurp(bank), "previous bank");

  const std::string pcd = file("synth.pcd");
  r = runBash("ulimit -f 4;", "synth --scene box --seed 1 -q --out " + pcd);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, pcd);
  EXPECT_FALSE(fs::exists(pcd)) << "a partial or 0-byte PCD was left";
  EXPECT_TRUE(hiddenFiles().empty());
}

TEST_F(Reliability, FullStandardOutputExitsOne) {
  REQUIRE_CLI();
  // JSON on stdout, then the table on stdout, to /dev/full.
  Result r = runBash("", "detect " + boxScene() + coarse() + " -q --json -", "> /dev/full");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, "standard output");
  r = runBash("", "detect " + boxScene() + coarse() + " -q", "> /dev/full");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, "standard output");
  r = runBash("", "bank info --help", "> /dev/full");
  EXPECT_NE(r.code, 0) << r.output;
  // A JSON file on a full device.
  r = run("detect " + boxScene() + coarse() + " -q --json /dev/full");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, "/dev/full");
  // Bench tables: a file on a full device, and the table on a full stdout.
  const std::string bench =
      "bench --captures synthetic:box:1 --hands parallel --resolutions 10 "
      "--methods exact --repeats 1 --cell-mm 8 --max-levels 1 -q --cache-dir " +
      file("bench_cache");
  r = runBash("", bench + " --out-csv /dev/full", "> /dev/null");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, "/dev/full");
  r = runBash("", bench + " --out-md " + file("bench.md"), "> /dev/full");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, "standard output");
}

// ---------------------------------------------------------------------------
// Output paths checked before loading and searching

TEST_F(Reliability, OutputPathsAreCheckedBeforeTheSearch) {
  REQUIRE_CLI();
  const std::string json = file("never.json");
  // A bad --image: nothing is loaded, searched or written (not even the JSON).
  Result r = run("detect " + boxScene() + coarse() + " --json " + json + " --image " +
                 file("overlay.bmpx"));
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, "overlay.bmpx");
  EXPECT_LACKS(r.output, "loaded");
  EXPECT_FALSE(fs::exists(json));
  r = run("detect " + boxScene() + coarse() + " --json " + file("missing_folder/x.json"));
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, "missing_folder");
  EXPECT_LACKS(r.output, "loaded");
  r = run("detect " + boxScene() + coarse() + " --image " + dir_.string() + "/");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_LACKS(r.output, "loaded");
  const std::string hand = std::string(GRASPABILITY_SOURCE_DIR) + "/hands/parallel.yaml";
  r = run("bank build --hand " + hand + " --out " + file("no_folder/b.bank"));
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, "no_folder");
  EXPECT_LACKS(r.output, "states");
}

// ---------------------------------------------------------------------------
// Messages that name the cause

TEST_F(Reliability, OneRowDepthImageHasNoPclIndexingError) {
  REQUIRE_CLI();
  const std::string png = file("one_row.png");
  ASSERT_TRUE(cv::imwrite(png, cv::Mat(1, 64, CV_16UC1, cv::Scalar(800))));
  const Result r = run("detect " + png + " --intrinsics 500,500,32,0 " + coarse());
  EXPECT_LACKS(r.output, "2D indexing");
  EXPECT_LACKS(r.output, "unorganized");
  EXPECT_CONTAINS(r.output, png);
  EXPECT_TRUE(r.code == 0 || r.code == 1) << r.output;
  // The library: a 1-row image is a 1-row cloud.
  const auto cloud = gr::depthToCloud(cv::Mat(1, 5, CV_32F, cv::Scalar(0.8f)),
                                      gr::Intrinsics{500, 500, 2, 0, 0, 0});
  ASSERT_EQ(cloud->size(), 5u);
  EXPECT_FLOAT_EQ((*cloud)[4].x, static_cast<float>((4 - 2) * 0.8 / 500));
}

TEST_F(Reliability, FarCloudCountsAgree) {
  REQUIRE_CLI();
  const std::string pcd = file("far.pcd");
  {
    std::ofstream out(pcd);
    out << "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 100\nHEIGHT 1\n"
           "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 100\nDATA ascii\n";
    for (int i = 0; i < 100; ++i) out << i * 0.001 << " 0 1000000.8\n";  // z + 1e6 m
  }
  const Result r = run("detect " + pcd + coarse());
  EXPECT_CONTAINS(r.output, "0 usable");
  EXPECT_CONTAINS(r.output, "no usable point");
  EXPECT_LACKS(r.output, "100 finite");
}

TEST_F(Reliability, IntrinsicsValueErrorsAreUsageErrors) {
  REQUIRE_CLI();
  const std::string png = file("depth.png");
  ASSERT_TRUE(cv::imwrite(png, cv::Mat(24, 32, CV_16UC1, cv::Scalar(800))));
  for (const char* k : {"nan,500,16,12", "-500,500,16,12", "500,inf,16,12", "500,500,16"}) {
    const Result r = run("detect " + png + " --intrinsics " + k);
    EXPECT_EQ(r.code, 2) << k << "\n" << r.output;
  }
  const Result missing = run("detect " + png + " --intrinsics " + file("no_such.intr"));
  EXPECT_EQ(missing.code, 1) << missing.output;
}

TEST_F(Reliability, DirectoryAsBankOrHandSaysSo) {
  REQUIRE_CLI();
  Result r =
      run("detect " + boxScene() + coarse() + " --method eigen-grid --bank " + dir_.string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, "is a directory");
  EXPECT_LACKS(r.output, "read error");
  r = run("detect " + boxScene() + coarse() + " --hand " + dir_.string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, "is a directory");
}

TEST_F(Reliability, SecondYamlDocumentAndDuplicatePcdFieldsAreRefused) {
  const std::string hand = file("two_docs.yaml");
  std::ofstream(hand) << "type: parallel\nfinger_width_mm: 10\nfinger_breadth_mm: 20\n"
                         "opening_min_mm: 20\nopening_max_mm: 60\ninsertion_depth_mm: 30\n"
                         "---\ntype: parallel\nfinger_width_mm: 99\n";
  try {
    gr::HandModel::fromFile(hand);
    ADD_FAILURE() << "a second YAML document was ignored";
  } catch (const std::runtime_error& e) {
    EXPECT_CONTAINS(std::string(e.what()), hand);
    EXPECT_CONTAINS(std::string(e.what()), "more than one YAML document");
  }
  const std::string pcd = file("dup.pcd");
  std::ofstream(pcd) << "VERSION .7\nFIELDS x y z x\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
                        "WIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n"
                        "0 0 1 5\n";
  try {
    gr::loadPcd(pcd);
    ADD_FAILURE() << "duplicate field 'x' was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_CONTAINS(std::string(e.what()), pcd);
    EXPECT_CONTAINS(std::string(e.what()), "'x' twice");
  }
  // PCL's padding field "_" may repeat.
  const std::string padded = file("padded.pcd");
  std::ofstream(padded) << "VERSION .7\nFIELDS x y z _ _\nSIZE 4 4 4 1 1\nTYPE F F F U U\n"
                           "COUNT 1 1 1 1 1\nWIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
                           "POINTS 1\nDATA ascii\n0 0 1 0 0\n";
  EXPECT_NO_THROW(gr::loadPcd(padded));
}

// ---------------------------------------------------------------------------
// Bounded inputs

TEST_F(Reliability, LoadersTakeRegularFilesOfBoundedSize) {
  for (const char* device : {"/dev/zero", "/dev/null"}) {
    try {
      gr::HandModel::fromFile(device);
      ADD_FAILURE() << device << " accepted as a hand file";
    } catch (const std::runtime_error& e) {
      EXPECT_CONTAINS(std::string(e.what()), "not a regular file");
    }
  }
  const std::string big = file("big_hand.yaml");
  {
    std::ofstream out(big);
    out << "type: parallel\n";
    const std::string comment = "# " + std::string(1000, 'x') + "\n";
    for (int i = 0; i < 1100; ++i) out << comment;
  }
  try {
    gr::HandModel::fromFile(big);
    ADD_FAILURE() << "a 1.1 MB hand file was read";
  } catch (const std::runtime_error& e) {
    EXPECT_CONTAINS(std::string(e.what()), "1 MiB");
  }
  try {
    gr::EigenBank::load("/dev/zero");
    ADD_FAILURE() << "/dev/zero accepted as a bank";
  } catch (const std::runtime_error& e) {
    EXPECT_CONTAINS(std::string(e.what()), "not a regular file");
  }
}

namespace {
/// A hand file with `fingers` fingers of `vertices` vertices each (a convex fan).
std::string polygonHand(int fingers, int vertices) {
  std::ostringstream y;
  y << "type: polygon\nopening_min_mm: 20\nopening_max_mm: 60\ninsertion_depth_mm: 30\n"
    << "symmetry_deg: " << 360.0 / fingers << "\nfingers:\n";
  for (int f = 0; f < fingers; ++f) {
    y << "  - direction_deg: " << 360.0 * f / fingers << "\n    contact_breadth_mm: 10\n"
      << "    polygon_mm: [";
    for (int i = 0; i < vertices; ++i) {
      const double a = 3.14159265358979 * i / (vertices - 1) - 3.14159265358979 / 2;
      y << (i ? ", " : "") << "[" << 5 + 5 * std::cos(a) << ", " << 5 * std::sin(a) << "]";
    }
    y << "]\n";
  }
  return y.str();
}
}  // namespace

TEST_F(Reliability, PolygonHandsCapVerticesPerFingerAndInTotal) {
  EXPECT_NO_THROW(gr::HandModel::fromYamlString(polygonHand(2, 1000), "ok.yaml"));
  try {
    gr::HandModel::fromYamlString(polygonHand(2, 1001), "per_finger.yaml");
    ADD_FAILURE() << "1001 vertices accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_CONTAINS(std::string(e.what()), "at most 1000");
  }
  try {
    gr::HandModel::fromYamlString(polygonHand(5, 900), "total.yaml");
    ADD_FAILURE() << "4500 vertices accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_CONTAINS(std::string(e.what()), "4500");
    EXPECT_CONTAINS(std::string(e.what()), "4096");
  }
}

// ---------------------------------------------------------------------------
// The work budget

TEST_F(Reliability, WorkEstimateMatchesTheSearch) {
  const gr::HandModel hand = gr::defaultParallelHand();
  gr::HeightMap map;
  map.frame.resolution_m = 0.002;
  map.height_m = cv::Mat(50, 80, CV_32F, cv::Scalar(0.0f));
  map.height_m(cv::Rect(30, 15, 20, 15)).setTo(0.04f);
  gr::SearchParams p;
  p.threads = 3;
  const gr::WorkEstimate e = gr::estimateSearchWork(map, hand, p);
  EXPECT_EQ(e.states, gr::makeStateGrid(hand, p.width_step_m, p.angle_step_rad).size());
  EXPECT_EQ(e.levels, gr::makeLevels(map, hand, p).size());
  const int r = static_cast<int>(std::ceil(hand.maxRadius_m() / 0.002)) + 1;
  EXPECT_EQ(e.radius_px, r);
  EXPECT_EQ(e.padded_cells, static_cast<std::size_t>((50 + 2 * r) * (80 + 2 * r)));
  EXPECT_DOUBLE_EQ(e.work, static_cast<double>(e.states * e.levels * e.padded_cells));
  EXPECT_EQ(e.threads, 3);
  // Over the work budget: refused, the message gives the estimate and the knob.
  try {
    gr::checkWorkBudget(map, hand, p, e.work / 2, 1e12, "--max-work");
    ADD_FAILURE() << "not refused";
  } catch (const std::runtime_error& ex) {
    EXPECT_CONTAINS(std::string(ex.what()), "--max-work");
    EXPECT_CONTAINS(std::string(ex.what()), "cell-evaluations");
  }
  // The memory budget lowers the thread count, or refuses when one thread does not fit.
  const double one = e.shared_bytes + e.per_thread_bytes;
  EXPECT_EQ(gr::checkWorkBudget(map, hand, p, e.work, one + 0.5 * e.per_thread_bytes, "x").threads,
            1);
  EXPECT_EQ(gr::checkWorkBudget(map, hand, p, e.work, one + e.per_thread_bytes, "x").threads, 2);
  EXPECT_THROW(gr::checkWorkBudget(map, hand, p, e.work, one * 0.9, "x"), std::runtime_error);
  // A tiny step grid multiplies the states; the estimate follows without building them.
  gr::SearchParams fine = p;
  fine.width_step_m = 0.0001;
  fine.angle_step_rad = 0.1 * 3.14159265358979 / 180;
  EXPECT_EQ(gr::estimateSearchWork(map, hand, fine).states,
            gr::makeStateGrid(hand, fine.width_step_m, fine.angle_step_rad).size());
}

TEST_F(Reliability, PclClassRefusesAboveTheBudgetAndCapsThreads) {
  const auto cloud = gr::renderScene(gr::makeNamedScene("box", 1), 1);
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(cloud);
  est.setResolution(0.004);
  gr::SearchParams p = est.getSearchParams();
  p.width_step_m = 0.01;
  p.angle_step_rad = 0.5;
  p.max_levels = 2;
  p.threads = 8;
  est.setSearchParams(p);
  std::vector<gr::Grasp> grasps;
  ASSERT_TRUE(est.compute(grasps));
  const gr::WorkEstimate e = est.getWorkEstimate();
  ASSERT_GT(e.work, 0);
  EXPECT_EQ(e.threads, 8);
  est.setMaxWork(e.work / 2);
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  EXPECT_FALSE(est.compute(grasps));
  EXPECT_TRUE(grasps.empty());
  est.setMaxWork(e.work);
  est.setMaxMemory(e.shared_bytes + 2.5 * e.per_thread_bytes);
  EXPECT_TRUE(est.compute(grasps));
  EXPECT_EQ(est.getWorkEstimate().threads, 2);
  pcl::console::setVerbosityLevel(pcl::console::L_INFO);
  EXPECT_THROW(est.setMaxWork(0), std::invalid_argument);
  EXPECT_THROW(est.setMaxMemory(-1), std::invalid_argument);
}

TEST_F(Reliability, CliRefusesRunawaySearchesWithTheEstimate) {
  REQUIRE_CLI();
  const std::string bin = std::string(GRASPABILITY_SOURCE_DIR) + "/clouds/bin_01.pcd";
  // Runaway searches: 0.2 mm cells; 0.1 mm / 0.1 deg steps; a 49 M-cell map.
  for (const std::string& flags : {std::string(" --resolution-mm 0.2"),
                                   std::string(" --width-step-mm 0.1 --angle-step-deg 0.1"),
                                   std::string(" --resolution-mm 0.2 --threads 32")}) {
    const Result r = run("detect " + bin + flags);
    EXPECT_EQ(r.code, 1) << flags << "\n" << r.output;
    EXPECT_CONTAINS(r.output, "cell-evaluations");
    EXPECT_CONTAINS(r.output, "--max-work");
  }
  // A 49 M-cell map (a patch and one point 14 m away): refused by its memory.
  const std::string wide = file("wide.pcd");
  {
    std::ofstream out(wide);
    out << "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 801\nHEIGHT 1\n"
           "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 801\nDATA ascii\n";
    for (int i = 0; i < 400; ++i) out << (i % 20) * 0.005 << " " << (i / 20) * 0.005 << " 0.8\n";
    for (int i = 0; i < 400; ++i)  // a 15 mm high part, 20 x 20 mm, on the floor
      out << 0.04 + (i % 20) * 0.001 << " " << 0.04 + (i / 20) * 0.001 << " 0.785\n";
    out << "13.9 13.9 0.8\n";
  }
  const Result w = run("detect " + wide + " -v --max-levels 1");
  EXPECT_EQ(w.code, 1) << w.output;
  EXPECT_CONTAINS(w.output, "memory budget");
  EXPECT_CONTAINS(w.output, "--max-memory-mb");
  // A hand with a 5 m opening is refused before its templates are rendered.
  const std::string hand = file("huge.yaml");
  std::ofstream(hand) << "type: parallel\nfinger_width_mm: 10\nfinger_breadth_mm: 20\n"
                         "opening_min_mm: 20\nopening_max_mm: 5000\ninsertion_depth_mm: 30\n";
  const Result r = run("detect " + bin + " --hand " + hand);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, "--max-work");
}

// ---------------------------------------------------------------------------
// The projection's cell rule

namespace {
/// An n × m lattice of spacing `step` at height z, rotated by `angle` in the
/// image plane, as float32 points (the coordinates of a height-map image).
pcl::PointCloud<pcl::PointXYZ> lattice(int n, int m, double step, double angle, double x0 = 0,
                                       double y0 = 0) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (int r = 0; r < m; ++r) {
    for (int c = 0; c < n; ++c) {
      const double x = c * step, y = r * step;
      cloud.push_back(
          pcl::PointXYZ(static_cast<float>(x0 + std::cos(angle) * x - std::sin(angle) * y),
                        static_cast<float>(y0 + std::sin(angle) * x + std::cos(angle) * y), 0.5f));
    }
  }
  return cloud;
}
}  // namespace

TEST(ProjectionCells, LatticeOnCellBordersGivesOnePointPerCell) {
  // Pixel coordinates c·P for P = resolution: exactly on the borders of a grid
  // starting at the lowest point. Every cell must hold a point.
  for (double res : {0.001, 0.0007, 0.002, 0.0003}) {
    for (double x0 : {0.0, 0.123, -0.5}) {
      gr::HeightMapParams params;
      params.resolution_m = res;
      const gr::HeightMap map =
          gr::projectHeightMap(lattice(173, 91, res, 0.0, x0, x0), nullptr, params);
      EXPECT_EQ(map.cols(), 173) << res;
      EXPECT_EQ(map.rows(), 91) << res;
      EXPECT_EQ(cv::countNonZero(map.height_m == map.height_m), 173 * 91)
          << "empty cells at " << res * 1000 << " mm, origin " << x0;
    }
  }
  // Rotated by 90 and 180 degrees (axes flipped): still one point per cell.
  for (double angle : {3.14159265358979 / 2, 3.14159265358979}) {
    gr::HeightMapParams params;
    params.resolution_m = 0.001;
    const gr::HeightMap map = gr::projectHeightMap(lattice(60, 40, 0.001, angle), nullptr, params);
    EXPECT_EQ(cv::countNonZero(map.height_m == map.height_m), 60 * 40) << angle;
    EXPECT_EQ(gr::measureCoverage(map).gaps, 0u);
  }
}

TEST(ProjectionCells, RotatedLatticeCoverageAndTheSparseCount) {
  gr::HeightMapParams params;
  params.resolution_m = 0.001;
  // 30 degrees, spacing half a cell: every cell of the footprint is hit.
  gr::HeightMap dense = gr::projectHeightMap(lattice(200, 200, 0.0005, 0.5236), nullptr, params);
  EXPECT_EQ(gr::measureCoverage(dense).gaps, 0u);
  EXPECT_TRUE(gr::sparseMapWarning(gr::measureCoverage(dense), 0.001).empty());
  // Spacing 1.3 cells (clouds/box.pcd at 1 mm): many one-cell gaps, reported.
  gr::HeightMap sparse = gr::projectHeightMap(lattice(80, 80, 0.0013, 0.0), nullptr, params);
  const gr::MapCoverage c = gr::measureCoverage(sparse);
  EXPECT_GT(c.gapFraction(), 0.2);
  EXPECT_CONTAINS(gr::sparseMapWarning(c, 0.001), "--fill-holes 1");
}

TEST_F(Reliability, HeightMapBoxGetsItsGraspAtTheDefaultResolution) {
  REQUIRE_CLI();
  // 30 x 40 x 50 mm box on a floor, 1 mm pixels, 1 mm per grey level.
  cv::Mat image(160, 200, CV_8UC1, cv::Scalar(10));
  image(cv::Rect(80, 60, 30, 40)).setTo(60);
  const std::string png = file("box_heightmap.png");
  ASSERT_TRUE(cv::imwrite(png, image));
  const std::string json = file("box_heightmap.json");
  const Result r =
      run("detect " + png + " --heightmap --pixel-mm 1 --height-step-mm 1 --json " + json);
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json doc = nlohmann::json::parse(slurp(json));
  ASSERT_GT(doc["grasp_count"].get<int>(), 0) << r.output;
  const auto& best = doc["grasps"][0];
  // Centred on the box (pixels 80..109 x 60..99 → x 94.5 mm, y 79.5 mm).
  EXPECT_NEAR(best["position_m"][0].get<double>(), 0.0945, 0.006);
  EXPECT_NEAR(best["position_m"][1].get<double>(), 0.0795, 0.006);
  EXPECT_LACKS(r.output, "empty between known neighbours");
}

TEST_F(Reliability, SparseCloudWarnsAndCounts) {
  REQUIRE_CLI();
  const std::string box = std::string(GRASPABILITY_SOURCE_DIR) + "/clouds/box.pcd";
  const Result r = run("detect " + box +
                       " --resolution-mm 1 --width-step-mm 10 --angle-step-deg 30 "
                       "--max-levels 2");
  EXPECT_CONTAINS(r.output, "empty between known neighbours");
  const auto cloud = gr::loadPcd(box);
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(cloud);
  est.setResolution(0.001);
  gr::SearchParams p = est.getSearchParams();
  p.width_step_m = 0.01;
  p.angle_step_rad = 0.5;
  p.max_levels = 2;
  est.setSearchParams(p);
  std::vector<gr::Grasp> grasps;
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  ASSERT_TRUE(est.compute(grasps));
  EXPECT_GT(est.getMapCoverage().gapFraction(), gr::kSparseGapFraction);
  est.setResolution(0.002);
  ASSERT_TRUE(est.compute(grasps));
  EXPECT_LT(est.getMapCoverage().gapFraction(), gr::kSparseGapFraction);
  pcl::console::setVerbosityLevel(pcl::console::L_INFO);
}
