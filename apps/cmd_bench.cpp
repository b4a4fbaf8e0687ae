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

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <cstdlib>
#include <unistd.h>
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
  double tie_ratio = 0.05;
  std::string reference_method = "exact";
  int reference_grasps = 20000;
  bool quick = false;
  bool latency = false;
  std::vector<std::string> configs;  ///< --latency: configuration names (default: all)
};

/// One configuration of `bench --latency`: `detect` with these flags.
struct LatencyConfig {
  std::string name, description;
  std::vector<std::string> flags;
};

const std::vector<LatencyConfig>& latencyConfigs() {
  static const std::vector<LatencyConfig> configs{
      {"default", "default: 10 mm/10 deg grid, refined to 1 mm/1 deg (box-sum engine)", {}},
      {"default-fft", "the default with the FFT engine", {"--method", "exact-fft"}},
      {"grid", "10 mm/10 deg grid, no refinement", {"--no-refine"}},
      {"exhaustive-5",
       "exhaustive 5 mm/5 deg, no refinement (the paper's grid)",
       {"--no-refine", "--width-step-mm", "5", "--angle-step-deg", "5"}},
      {"exhaustive-5-fft",
       "exhaustive 5 mm/5 deg, no refinement, FFT engine",
       {"--method", "exact-fft", "--no-refine", "--width-step-mm", "5", "--angle-step-deg", "5"}},
      {"eigen-fit",
       "the earlier coarse-to-fine: eigen-fit 10 mm/10 deg grid, refined",
       {"--method", "eigen-fit"}},
  };
  return configs;
}

std::string latencyConfigNames() {
  std::string names;
  for (const LatencyConfig& c : latencyConfigs()) names += (names.empty() ? "" : ", ") + c.name;
  return names;
}

double medianOf(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string ms(double seconds) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(0);
  out << seconds * 1000.0;
  return out.str();
}

/// Whether a capture path names a depth image (by its extension), not a PCD.
bool isDepthImage(const std::string& spec) {
  const std::string ext = std::filesystem::path(spec).extension().string();
  return ext == ".npy" || ext == ".png" || ext == ".tif" || ext == ".tiff";
}

/// The configurations --configs names (all of them without --configs), in its order.
std::vector<const LatencyConfig*> selectLatencyConfigs(const BenchCliOptions& cli) {
  std::vector<const LatencyConfig*> configs;
  if (cli.configs.empty()) {
    for (const LatencyConfig& c : latencyConfigs()) configs.push_back(&c);
  } else {
    for (const std::string& name : cli.configs) {
      const auto& all = latencyConfigs();
      auto it = std::find_if(all.begin(), all.end(),
                             [&](const LatencyConfig& c) { return c.name == name; });
      if (it == all.end()) {
        throw CLI::ValidationError(
            "--configs", "'" + name + "' is not a configuration; known: " + latencyConfigNames());
      }
      configs.push_back(&*it);
    }
  }
  return configs;
}

/// The captures are files (depth images with --intrinsics) and the tables'
/// paths writable: checked before the runs, not after.
void checkLatencyInputs(const BenchCliOptions& cli) {
  for (const std::string& spec : cli.captures) {
    if (spec.rfind("synthetic:", 0) == 0) {
      throw CLI::ValidationError("--captures",
                                 "bench --latency times `detect` on files; '" + spec +
                                     "' is a synthetic scene (give .pcd or depth images)");
    }
    if (isDepthImage(spec) && cli.intrinsics.empty()) {
      throw CLI::ValidationError(
          "--intrinsics",
          "the depth image " + spec + " needs the camera intrinsics: add --intrinsics FILE");
    }
  }
  for (const std::string& path : {cli.out_md, cli.out_csv}) {
    if (path.empty()) continue;
    const auto parent = std::filesystem::path(path).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent);
    checkOutputPath(path, "bench table");
  }
}

/// A temporary folder (for the runs' JSON files), removed with its contents
/// on destruction.
struct TempDir {
  TempDir() {
    std::string tmp_template =
        (std::filesystem::temp_directory_path() / "graspability-latency-XXXXXX").string();
    if (::mkdtemp(tmp_template.data()) == nullptr) {
      throw std::runtime_error("bench --latency: cannot create a temporary folder like '" +
                               tmp_template +
                               "' for the JSON files (set TMPDIR to a writable folder)");
    }
    dir = tmp_template;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  std::filesystem::path dir;
};

/// One `detect` of capture `spec` with `config`'s flags through the CLI's own
/// command, its JSON to `json_path`: its times, and in `total_s` the wall
/// time of the whole command.
DetectTimes runDetectOnce(const BenchCliOptions& cli, const std::string& spec,
                          const LatencyConfig& config, const std::string& json_path,
                          double& total_s) {
  std::vector<std::string> args{"detect", spec, "--json", json_path};
  if (!cli.intrinsics.empty() && isDepthImage(spec)) {
    args.insert(args.end(), {"--intrinsics", cli.intrinsics});
  }
  if (cli.threads > 0) args.insert(args.end(), {"--threads", std::to_string(cli.threads)});
  args.insert(args.end(), config.flags.begin(), config.flags.end());
  GlobalOptions quiet;
  quiet.quiet = true;
  DetectTimes times;
  CLI::App app("graspability");
  addDetectCommand(app, quiet, &times);
  app.require_subcommand(1);
  std::reverse(args.begin(), args.end());  // CLI11 takes the arguments reversed
  const auto t0 = std::chrono::steady_clock::now();
  app.parse(args);
  total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return times;
}

/// The timed runs of one capture and configuration.
struct LatencyRuns {
  std::vector<double> total, load, compute, output;
  std::map<std::string, std::vector<double>> stages;
  std::size_t grasps = 0;
};

/// One timed run, a row of the CSV table.
struct LatencyCsvRow {
  std::string capture, config;
  int run;
  double total, load, compute, output;
  std::map<std::string, double> stages;
  std::size_t grasps;
};

/// The Markdown table's header: the machine, the runs, the command.
std::string latencyTableHeader(const BenchCliOptions& cli, const std::string& command_line) {
  const int threads =
      cli.threads > 0 ? cli.threads : static_cast<int>(std::thread::hardware_concurrency());
  std::ostringstream md;
  md << "CPU: " << cpuModel() << "; " << threads << " threads (hardware "
     << std::thread::hardware_concurrency() << "); " << cli.repeats
     << " timed runs each after one untimed, medians, in ms; `detect` in one process (no process "
        "start)\n\n"
     << "command: " << command_line << "\n\n"
     << "| capture | configuration | total | load | compute | search | refine | JSON | grasps |\n"
     << "|---|---|---:|---:|---:|---:|---:|---:|---:|\n";
  return md.str();
}

/// The Markdown table's row of capture `spec` in one configuration: medians.
std::string latencyTableRow(const std::string& spec, const LatencyConfig& config,
                            const LatencyRuns& out) {
  auto stage = [&](const std::string& name) {
    auto it = out.stages.find(name);
    return it == out.stages.end() ? std::string("-") : ms(medianOf(it->second));
  };
  std::ostringstream md;
  md << "| " << spec << " | " << config.description << " | " << ms(medianOf(out.total)) << " | "
     << ms(medianOf(out.load)) << " | " << ms(medianOf(out.compute)) << " | " << stage("evaluate")
     << " | " << stage("refine") << " | " << ms(medianOf(out.output)) << " | " << out.grasps
     << " |\n";
  return md.str();
}

/// The CSV table: one row per timed run, a column per stage (the union of the
/// stages seen, `stage_names`).
std::string latencyCsv(const std::vector<LatencyCsvRow>& csv_rows,
                       const std::set<std::string>& stage_names) {
  std::ostringstream csv;
  csv << "capture,configuration,run,total_ms,load_ms,compute_ms,output_ms";
  for (const std::string& name : stage_names) csv << "," << name << "_ms";
  csv << ",grasps\n";
  for (const LatencyCsvRow& row : csv_rows) {
    csv << row.capture << "," << row.config << "," << row.run << "," << ms(row.total) << ","
        << ms(row.load) << "," << ms(row.compute) << "," << ms(row.output);
    for (const std::string& name : stage_names) {
      auto it = row.stages.find(name);
      csv << "," << (it == row.stages.end() ? std::string() : ms(it->second));
    }
    csv << "," << row.grasps << "\n";
  }
  return csv.str();
}

/// `bench --latency`: `detect` run in this process through its own command
/// (the same flags, code and outputs as on the command line, minus the
/// process start), `repeats` timed runs per capture and configuration after
/// one untimed run (file caches, bank), the configurations interleaved so
/// that machine load hits them alike; medians.
void runLatencyBench(const BenchCliOptions& cli, const std::string& command_line) {
  const std::vector<const LatencyConfig*> configs = selectLatencyConfigs(cli);
  checkLatencyInputs(cli);
  const TempDir tmp;
  const std::string json_path = (tmp.dir / "grasps.json").string();

  std::ostringstream md;
  md << latencyTableHeader(cli, command_line);
  std::vector<LatencyCsvRow> csv_rows;
  std::set<std::string> stage_names;
  for (const std::string& spec : cli.captures) {
    std::vector<LatencyRuns> runs(configs.size());
    for (int r = 0; r <= cli.repeats; ++r) {  // run 0: untimed
      for (std::size_t c = 0; c < configs.size(); ++c) {
        double total = 0.0;
        const DetectTimes times = runDetectOnce(cli, spec, *configs[c], json_path, total);
        if (r == 0) continue;
        LatencyRuns& out = runs[c];
        out.total.push_back(total);
        out.load.push_back(times.load_s);
        out.compute.push_back(times.compute_s);
        out.output.push_back(times.output_s);
        for (const auto& [stage, seconds] : times.stages) out.stages[stage].push_back(seconds);
        out.grasps = times.grasps;
        csv_rows.push_back({spec, configs[c]->name, r, total, times.load_s, times.compute_s,
                            times.output_s, times.stages, times.grasps});
        for (const auto& entry : times.stages) stage_names.insert(entry.first);
      }
    }
    for (std::size_t c = 0; c < configs.size(); ++c)
      md << latencyTableRow(spec, *configs[c], runs[c]);
  }
  const std::string csv = latencyCsv(csv_rows, stage_names);
  std::cout << md.str();
  if (!cli.out_md.empty()) writeFileAtomic(cli.out_md, md.str(), "bench table");
  if (!cli.out_csv.empty()) writeFileAtomic(cli.out_csv, csv, "bench table");
}

BenchCapture loadCapture(const std::string& spec, const BenchCliOptions& o) {
  BenchCapture c;
  if (spec.rfind("synthetic:", 0) == 0) {
    const std::string rest = spec.substr(10);
    const auto colon = rest.find(':');
    const std::string name = rest.substr(0, colon);
    const std::uint32_t seed = colon == std::string::npos
                                   ? 1u
                                   : static_cast<std::uint32_t>(std::stoul(rest.substr(colon + 1)));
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
  if (cli.latency) {
    runLatencyBench(cli, command_line);
    return;
  }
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
  o.tie_ratio = cli.tie_ratio;
  o.reference_method = cli.reference_method;
  o.reference_grasps = cli.reference_grasps;
  o.cache_dir = cli.cache_dir;
  if (!global.quiet) o.log = [](const std::string& s) { std::cerr << "bench: " << s << "\n"; };

  std::vector<BenchCapture> captures;
  for (const auto& s : cli.captures) captures.push_back(loadCapture(s, cli));

  std::cout << "CPU: " << cpuModel() << "\nthreads: "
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
      "bench",
      "Time every engine and the coarse-to-fine search side by side, with the detection "
      "error (eq. 13, and tie-aware) against an exact engine at 1 mm/1 deg; Markdown "
      "and CSV out; or (--latency) time `detect` end to end");
  cmd->add_option("--captures", o->captures,
                  "Captures, required: .pcd files, depth images (.npy/.png/.tif with --intrinsics; "
                  "real: unknown = free) or synthetic:NAME:SEED, e.g. --captures "
                  "clouds/bin_01.pcd,synthetic:bin:2")
      ->delimiter(',')
      ->required();
  cmd->add_option("--hands", o->hands, "parallel and/or three-finger")->delimiter(',');
  cmd->add_option("--resolutions", o->resolutions, "State-grid steps k (k mm and k deg)")
      ->delimiter(',');
  cmd->add_option(
         "--methods", o->methods,
         "exact (FFT), exact-box (detect's engine), eigen-linear, eigen-fit, "
         "coarse-to-fine (eigen-fit grid, refined), coarse-to-fine-exact (detect's grid and "
         "engine, refined)")
      ->delimiter(',');
  cmd->add_option(
         "--contribution-ratio", o->contribution_ratio,
         "Eigen-template contribution ratio of eigen-linear/eigen-fit (default: the bank's)")
      ->check(CLI::Range(1e-6, 1.0));
  cmd->add_option("--coarse-contribution-ratio", o->coarse_contribution_ratio,
                  "Contribution ratio of the coarse-to-fine search's bank (default: the bank's)")
      ->check(CLI::Range(1e-6, 1.0));
  cmd->add_option("--tie-ratio", o->tie_ratio,
                  "Tie-aware error: the reference's grasps scoring within this fraction of its "
                  "best count as equally right")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--reference", o->reference_method,
                  "The error's reference, searched exhaustively at 1 mm/1 deg: exact (the FFT "
                  "engine, the paper's) or exact-box (detect's exact engine)")
      ->check(CLI::IsMember({"exact", "exact-box"}))
      ->capture_default_str();
  cmd->add_option("--reference-grasps", o->reference_grasps,
                  "Grasps the reference ranks without suppression (its near-ties for the "
                  "tie-aware error are among them)")
      ->check(CLI::Range(1, BenchOptions::kMaxReferenceGrasps))
      ->capture_default_str();
  cmd->add_option("--repeats", o->repeats, "Timed runs per configuration (median)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--out-md", o->out_md, "Markdown table file ('' = none)")->capture_default_str();
  cmd->add_option("--out-csv", o->out_csv, "CSV file ('' = none)")->capture_default_str();
  cmd->add_option("--cache-dir", o->cache_dir,
                  "Cache of the 1 mm/1 deg reference grasps, one file per capture, hand, "
                  "--reference and --reference-grasps ('' = none)")
      ->capture_default_str();
  cmd->add_option("--intrinsics", o->intrinsics,
                  "Intrinsics file of the depth-image captures (required with any)");
  cmd->add_option("--cell-mm", o->cell_mm, "Height-map cell size, mm")
      ->check(CLI::Range(0.2, 50.0));
  cmd->add_option("--threads", o->threads, "Worker threads (0 = all)")->check(CLI::Range(0, 1024));
  cmd->add_option("--max-levels", o->max_levels, "Levels searched at most")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--stop-score", o->stop_score,
                  "Stop at the first level with a grasp scoring at least this (0 = off)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_flag("--latency", o->latency,
                "Time `detect` end to end instead (load -> JSON, in this process) and per stage, "
                "on --captures files, in the configurations of --configs; --repeats runs each "
                "(default 5 here), medians");
  cmd->add_option("--configs", o->configs,
                  "With --latency: configurations to time (default: all): " + latencyConfigNames())
      ->delimiter(',');
  cmd->add_flag("--quick", o->quick,
                "Preset that runs in a few minutes on 1-2 captures: resolutions 5,2,1, 1 repeat, "
                "4 mm cells, early stop at the first level with a grasp of G >= 0.1 "
                "(--stop-score 0.1)");
  cmd->callback([o, cmd, &global]() {
    BenchCliOptions run = *o;
    if (run.latency && cmd->count("--repeats") == 0) run.repeats = 5;
    if (!run.latency && !run.configs.empty()) {
      throw CLI::ValidationError("--configs",
                                 "needs --latency (the configurations of `detect` it times)");
    }
    if (run.latency) {
      // The latency runs are `detect` with its own defaults: the experiment's options do not apply.
      for (const char* name :
           {"--quick", "--hands", "--resolutions", "--methods", "--cell-mm", "--max-levels",
            "--stop-score", "--tie-ratio", "--cache-dir", "--reference", "--reference-grasps",
            "--contribution-ratio", "--coarse-contribution-ratio"}) {
        if (cmd->count(name) > 0)
          throw CLI::ValidationError(name,
                                     "does not apply to --latency (it times `detect` with "
                                     "its defaults; see --configs)");
      }
    }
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
      if (opt->count() == 0 || opt->get_name() == "--quick" || opt->get_name() == "--help")
        continue;
      line << " " << opt->get_name();
      if (opt->get_expected_max() == 0) continue;  // a flag: its name says it
      for (const auto& r : opt->results()) line << " " << r;
    }
    runBenchCommand(run, global, line.str());
  });
}

}  // namespace graspability::cli
