// `graspability bench`: the experiment harness of issue 4 (see bench.h).
//
// Captures are files (.pcd, or depth images .npy/.png/.tif with --intrinsics)
// or synthetic scenes "synthetic:NAME:SEED" (rendered with renderScene()).
// Depth images are real sensor captures: their unknown cells are treated as
// free (structured-light shadows), the synthetic ones keep the default.
// Nothing is implied: --captures is required, and depth images need
// --intrinsics. The tables go to --out-md / --out-csv (default bench.md and
// bench.csv in the current folder), the reference cache to --cache-dir
// (default bench-cache/ in the current folder).

#include "commands.h"

#include <graspability/bench/bench.h>
#include <graspability/io/atomic_file.h>
#include <graspability/io/io.h>
#include <graspability/synthetic/synthetic.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace graspability::cli {
namespace {

struct BenchCliOptions {
  std::vector<std::string> captures;
  std::vector<std::string> hands{"parallel", "three-finger"};
  std::vector<int> resolutions{10, 5, 2, 1};
  std::vector<std::string> methods;
  int repeats = 3;
  // Outputs go to the current folder unless told otherwise; no input is implied.
  std::string out_md = "bench.md", out_csv = "bench.csv";
  std::string cache_dir = "bench-cache";
  std::string intrinsics;  ///< required for depth-image captures
  double cell_mm = 2.0;
  int threads = 0;
  int max_levels = 12;
  double stop_score = 0.0;
  double contribution_ratio = 0.0, coarse_contribution_ratio = 0.0;
  bool quick = false;
};

BenchCapture loadCapture(const std::string& spec, const BenchCliOptions& o) {
  BenchCapture c;
  if (spec.rfind("synthetic:", 0) == 0) {
    const std::string rest = spec.substr(10);
    const auto colon = rest.find(':');
    const std::string name = rest.substr(0, colon);
    const std::uint32_t seed =
        colon == std::string::npos ? 1u : static_cast<std::uint32_t>(std::stoul(rest.substr(colon + 1)));
    c.name = "synthetic-" + name + "-" + std::to_string(seed);
    c.cloud = renderScene(makeNamedScene(name, seed), seed);
    return c;
  }
  const std::filesystem::path path(spec);
  const std::string ext = path.extension().string();
  InputOptions in;
  const bool depth = ext == ".npy" || ext == ".png" || ext == ".tif" || ext == ".tiff";
  if (depth) {
    if (o.intrinsics.empty()) {
      throw std::invalid_argument("bench: the depth image " + spec +
                                  " needs the camera intrinsics: add --intrinsics FILE (e.g. "
                                  "../shared/data/gqcnn/calib/phoxi.intr for the PhoXi captures)");
    }
    in.intrinsics = parseIntrinsics(o.intrinsics);
  }
  c.cloud = loadCloud(spec, in);
  c.unknown_is_free = depth;
  // Name: parent folder + stem, e.g. "dex-net_4.0/depth_0".
  c.name = path.parent_path().filename().string() + "/" + path.stem().string();
  return c;
}

void runBenchCommand(const BenchCliOptions& cli, const GlobalOptions& global,
                     const std::string& command_line) {
  for (const std::string& path : {cli.out_md, cli.out_csv}) {  // fail before the runs, not after
    if (path.empty()) continue;
    const auto parent = std::filesystem::path(path).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent);
    checkOutputPath(path, "bench table");
  }
  BenchOptions o;
  o.hands = cli.hands;
  o.resolutions = cli.resolutions;
  if (!cli.methods.empty()) o.methods = cli.methods;
  o.repeats = cli.repeats;
  o.cell_m = cli.cell_mm * 1e-3;
  o.threads = cli.threads;
  o.max_levels = cli.max_levels;
  o.stop_score = cli.stop_score;
  o.contribution_ratio = cli.contribution_ratio;
  o.coarse_contribution_ratio = cli.coarse_contribution_ratio;
  o.cache_dir = cli.cache_dir;
  if (!global.quiet) o.log = [](const std::string& s) { std::cerr << "bench: " << s << "\n"; };

  std::vector<BenchCapture> captures;
  for (const auto& s : cli.captures) captures.push_back(loadCapture(s, cli));

  const BenchReport probe{cpuModel(), 0, 0, 0, "", {}};
  std::cout << "CPU: " << probe.cpu << "\nthreads: "
            << (o.threads > 0 ? o.threads : static_cast<int>(std::thread::hardware_concurrency()))
            << " (hardware " << std::thread::hardware_concurrency() << ")\n";
  const auto t0 = std::chrono::steady_clock::now();
  BenchReport report = runBench(captures, o);
  if (global.verbose) {
    std::cerr << "graspability: bench ran in "
              << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
              << " s (per-run times in the table)\n";
  }
  report.command = command_line;
  const std::string md = benchMarkdown(report);
  std::cout << md;
  auto write = [](const std::string& path, const std::string& text) {
    if (!path.empty()) writeFileAtomic(path, text, "bench table");
  };
  write(cli.out_md, md);
  write(cli.out_csv, benchCsv(report));
}

}  // namespace

void addBenchCommand(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<BenchCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "bench", "Time every engine and the coarse-to-fine search side by side, with the detection "
               "error (eq. 13) against the exact engine at 1 mm/1 deg; Markdown and CSV out");
  cmd->add_option("--captures", o->captures,
                  "Captures, required: .pcd files, depth images (.npy/.png/.tif with --intrinsics; "
                  "real: unknown = free) or synthetic:NAME:SEED, e.g. --captures "
                  "clouds/bin_01.pcd,synthetic:bin:2")
      ->delimiter(',')
      ->required();
  cmd->add_option("--hands", o->hands, "parallel and/or three-finger")->delimiter(',');
  cmd->add_option("--resolutions", o->resolutions, "State-grid steps k (k mm and k deg)")
      ->delimiter(',');
  cmd->add_option("--methods", o->methods, "exact, eigen-linear, eigen-fit, coarse-to-fine")
      ->delimiter(',');
  cmd->add_option("--contribution-ratio", o->contribution_ratio,
                  "Eigen-template contribution ratio of eigen-linear/eigen-fit (default: the bank's)")
      ->check(CLI::Range(1e-6, 1.0));
  cmd->add_option("--coarse-contribution-ratio", o->coarse_contribution_ratio,
                  "Contribution ratio of the coarse-to-fine search's bank (default: the bank's)")
      ->check(CLI::Range(1e-6, 1.0));
  cmd->add_option("--repeats", o->repeats, "Timed runs per configuration (median)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--out-md", o->out_md, "Markdown table file ('' = none)")->capture_default_str();
  cmd->add_option("--out-csv", o->out_csv, "CSV file ('' = none)")->capture_default_str();
  cmd->add_option("--cache-dir", o->cache_dir,
                  "Cache of the 1 mm/1 deg exact reference grasps ('' = none)")->capture_default_str();
  cmd->add_option("--intrinsics", o->intrinsics,
                  "Intrinsics file of the depth-image captures (required with any)");
  cmd->add_option("--cell-mm", o->cell_mm, "Height-map cell size, mm")->check(CLI::Range(0.2, 50.0));
  cmd->add_option("--threads", o->threads, "Worker threads (0 = all)")->check(CLI::Range(0, 1024));
  cmd->add_option("--max-levels", o->max_levels, "Levels searched at most")->check(CLI::Range(1, 1000));
  cmd->add_option("--stop-score", o->stop_score,
                  "Stop at the first level with a grasp scoring at least this (0 = off)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_flag("--quick", o->quick,
                "Preset that runs in a few minutes on 1-2 captures: resolutions 5,2,1, 1 repeat, "
                "4 mm cells, early stop at the first level with a grasp of G >= 0.1 "
                "(--stop-score 0.1)");
  cmd->callback([o, cmd, &global]() {
    BenchCliOptions run = *o;
    if (run.quick) {
      if (cmd->count("--resolutions") == 0) run.resolutions = {5, 2, 1};
      if (cmd->count("--repeats") == 0) run.repeats = 1;
      if (cmd->count("--max-levels") == 0) run.max_levels = 12;
      if (cmd->count("--stop-score") == 0) run.stop_score = 0.1;
      if (cmd->count("--cell-mm") == 0) run.cell_mm = 4.0;
    }
    std::ostringstream line;
    line << "graspability bench";
    if (run.quick) line << " --quick";
    for (const auto* opt : cmd->get_options()) {
      if (opt->count() == 0 || opt->get_name() == "--quick" || opt->get_name() == "--help") continue;
      line << " " << opt->get_name();
      for (const auto& r : opt->results()) line << " " << r;
    }
    runBenchCommand(run, global, line.str());
  });
}

}  // namespace graspability::cli
