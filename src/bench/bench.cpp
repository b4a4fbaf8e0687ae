/// @file bench/bench.cpp
/// @brief The experiment harness (bench.h): engines side by side on captures,
///        hands and resolutions; medians, eq. 13 errors, Markdown and CSV.

#include <graspability/bench/bench.h>
#include <graspability/io/atomic_file.h>

#include <graspability/method.h>
#include "search/evaluator.h"
#include "ranking/grasp_verifier.h"
#include <graspability/detail/points.h>
#include <graspability/scene/scene.h>
#include "pipeline.h"
#include "search/refine.h"

#include "detail/angles.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

namespace graspability {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kDeg = detail::kPi / 180.0;
const char* kCoarseToFine = "coarse-to-fine";  // eigen-fit grid, refined
const char* kCoarseToFineExact =
    "coarse-to-fine-exact";  // the default engine's grid, refined exactly

bool isCoarseToFine(const std::string& method) {
  return method == kCoarseToFine || method == kCoarseToFineExact;
}

std::string methodChoices() {
  std::string s;
  for (const std::string& m : benchMethodNames()) s += (s.empty() ? "" : ", ") + m;
  return s;
}

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// What one configuration detected.
struct Detection {
  bool found = false;
  Grasp grasp;                ///< the best (ranked[0])
  std::vector<Grasp> ranked;  ///< all ranked grasps, best first
};

SearchParams searchParams(const BenchOptions& o, const BenchCapture& c, double step_mm) {
  SearchParams p;
  p.width_step_m = step_mm * 1e-3;
  p.angle_step_rad = step_mm * kDeg;
  p.max_levels = o.max_levels;
  p.stop_score = o.stop_score;
  p.threads = o.threads;
  p.unknown_is_obstacle = !c.unknown_is_free;
  return p;
}

/// One end-to-end run (projection + runPipeline(), the code path of
/// GraspabilityEstimation::compute()); returns (total ms, search ms).
std::pair<double, double> runOnce(const BenchCapture& capture, const HandModel& hand,
                                  const std::string& method, int resolution, ResponseEngine& engine,
                                  const BenchOptions& o, Detection& detection,
                                  bool as_reference = false) {
  const auto t0 = Clock::now();
  const Scene scene = benchScene(capture, o);
  // 3D check against every input point, as GraspabilityEstimation does.
  const GraspVerifier verifier(capture.cloud, nullptr, hand);
  PipelineParams params;
  params.ranking.top_k = o.ranked_grasps;
  if (as_reference) {
    // The reference keeps its near-ties, unsuppressed: every (state, level,
    // cell) among its best reference_grasps, for the tie-aware error.
    params.ranking.top_k = o.reference_grasps;
    params.ranking.suppress = false;
  }
  params.verifier = &verifier;
  if (isCoarseToFine(method)) {
    // The coarse grid, refined down to `resolution` (capped at half the coarse steps).
    params.search = searchParams(o, capture, o.coarse_step);
    params.refine = true;
    params.refine_params.max_candidates = o.refine_candidates;
    params.refine_params.final_width_step_m = resolution * 1e-3;
    params.refine_params.final_angle_step_rad = resolution * kDeg;
  } else {
    params.search = searchParams(o, capture, resolution);
    params.refine = false;  // the exhaustive grid of the paper's experiments
  }
  const PipelineResult result = runPipeline(scene.map, hand, params, engine);
  const double total_ms = msSince(t0);
  detection.found = !result.grasps.empty();
  detection.ranked = result.grasps;
  if (detection.found) detection.grasp = result.grasps.front();
  return {total_ms, 1e3 * (result.times.evaluate_s + result.times.refine_s)};
}

std::unique_ptr<ResponseEngine> engineFor(const std::string& method, const HandModel& hand,
                                          const BenchOptions& o) {
  const double cell_m = o.cell_m;
  EigenEngineOptions eigen;
  eigen.use_cache = false;  // the bank build is the setup the bench reports
  eigen.bank.contribution_ratio =
      method == kCoarseToFine ? o.coarse_contribution_ratio : o.contribution_ratio;
  if (method == "exact") return makeEngine(Method::ExactFft, hand, cell_m);  // the paper's baseline
  // detect's default engine: box sums for rectangle hands, else the FFT engine.
  if (method == "exact-box" || method == kCoarseToFineExact)
    return makeEngine(Method::Exact, hand, cell_m);
  if (method == "eigen-linear") return makeEngine(Method::EigenLinear, hand, cell_m, eigen);
  if (method == "eigen-fit" || method == kCoarseToFine)
    return makeEngine(Method::EigenFit, hand, cell_m, eigen);
  throw std::invalid_argument("graspability::runBench: unknown method '" + method +
                              "' (choices: " + methodChoices() + ")");
}

std::string cacheKey(const BenchCapture& c, const std::string& hand, const BenchOptions& o) {
  std::ostringstream s;
  s << c.name << "_" << hand << "_cell" << o.cell_m * 1e3 << "mm_L" << o.max_levels << "_stop"
    << o.stop_score << (c.unknown_is_free ? "_ufree" : "_uobst") << (c.roi ? "_roi" : "") << "_n"
    << c.cloud->size();
  std::string key = s.str();
  for (char& ch : key) {
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '.' && ch != '_' && ch != '-')
      ch = '_';
  }
  // A scene other than the bench's default is part of what the reference saw.
  const SceneParams d = benchSceneDefaults();
  const SceneParams& sp = o.scene;
  if (sp.approach_mode != d.approach_mode || sp.unknown != d.unknown || sp.view != d.view ||
      sp.container != d.container || sp.detect_support != d.detect_support ||
      sp.map.fill_holes_px != d.map.fill_holes_px || sp.map.approach != d.map.approach) {
    key += "_scene" + std::to_string(static_cast<int>(sp.approach_mode)) +
           std::to_string(static_cast<int>(sp.unknown)) +
           std::to_string(static_cast<int>(sp.view)) +
           std::to_string(static_cast<int>(sp.container)) + (sp.detect_support ? "s" : "n") +
           std::to_string(sp.map.fill_holes_px);
  }
  // One file per reference method and count of unsuppressed grasps ("all").
  return key + "_" + o.reference_method + "_all" + std::to_string(o.reference_grasps) + ".ref";
}

/// Cached reference: "grasps N", then per ranked grasp its pose, opening,
/// angle, score and level (enough for eq. 13 and the ties); N = 0: no grasp.
bool loadReference(const std::string& path, Detection& ref, const HandModel& hand) {
  std::ifstream in(path);
  if (!in) return false;
  std::string tag;
  int n = -1;
  in >> tag >> n;
  if (tag != "grasps" || !in || n < 0 || n > BenchOptions::kMaxReferenceGrasps) return false;
  std::vector<Grasp> ranked;
  for (int k = 0; k < n; ++k) {
    Grasp g;
    double px, py, pz;
    in >> px >> py >> pz >> g.opening_width_m >> g.angle_rad >> g.score >> g.level_m;
    Eigen::Matrix3d rot;
    for (int i = 0; i < 9; ++i) in >> rot(i / 3, i % 3);
    if (!in) return false;
    g.position_m = {px, py, pz};
    g.rotation = rot;
    g.insertion_depth_m = hand.insertionDepth_m();
    ranked.push_back(g);
  }
  ref.ranked = ranked;
  ref.found = !ranked.empty();
  if (ref.found) ref.grasp = ranked.front();
  return true;
}

void saveReference(const std::string& path, const Detection& ref) {
  std::ostringstream out;
  out << std::setprecision(17);
  out << "grasps " << ref.ranked.size() << "\n";
  for (const Grasp& g : ref.ranked) {
    out << g.position_m.x() << " " << g.position_m.y() << " " << g.position_m.z() << " "
        << g.opening_width_m << " " << g.angle_rad << " " << g.score << " " << g.level_m;
    for (int i = 0; i < 9; ++i) out << " " << g.rotation(i / 3, i % 3);
    out << "\n";
  }
  try {
    writeFileAtomic(path, out.str(), "reference cache");  // never a truncated cache entry
  } catch (const std::runtime_error&) {
    // the cache is best effort
  }
}

std::string fmt(double v, int precision) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(precision) << v;
  return s.str();
}

}  // namespace

SceneParams benchSceneDefaults() {
  SceneParams p;
  p.approach_mode = ApproachMode::Fixed;  // along the camera axis, as the figures were measured
  p.unknown = UnknownCells::Obstacle;
  p.container = ContainerMode::None;
  p.detect_support = false;
  return p;
}

Scene benchScene(const BenchCapture& capture, const BenchOptions& o) {
  SceneParams params = o.scene;
  params.map.resolution_m = o.cell_m;
  params.threads = o.threads;
  if (capture.unknown_is_free) params.unknown = UnknownCells::Free;
  SceneInput input;
  input.points =
      detail::usablePoints(*capture.cloud, capture.roi ? &*capture.roi : nullptr, "benchScene");
  const Eigen::Vector4f& o4 = capture.cloud->sensor_origin_;
  const Eigen::Vector3d origin(o4[0], o4[1], o4[2]);
  if (origin.allFinite()) input.sensor_origin_m = origin;
  return buildScene(input, params);
}

std::vector<std::string> benchMethodNames() {
  return {"exact", "exact-box", "eigen-linear", "eigen-fit", kCoarseToFine, kCoarseToFineExact};
}

HandModel benchHand(const std::string& name) {
  if (name == "parallel") return defaultParallelHand();
  if (name == "three-finger") return HandModel::threeFinger(0.010, 0.015, 0.020, 0.060, 0.030);
  throw std::invalid_argument("graspability::benchHand: unknown hand '" + name +
                              "' (choices: parallel, three-finger)");
}

std::string cpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) {
        std::string v = line.substr(colon + 1);
        v.erase(0, v.find_first_not_of(" \t"));
        return v;
      }
    }
  }
  return "unknown";
}

double tieAwareError_m(const std::vector<Grasp>& reference_ranked, const Grasp& detected,
                       const HandModel& hand, double tie_ratio) {
  if (reference_ranked.empty())
    throw std::invalid_argument("graspability::tieAwareError_m: the reference has no grasp");
  if (!(tie_ratio >= 0.0 && tie_ratio <= 1.0))
    throw std::invalid_argument("graspability::tieAwareError_m: tie_ratio = " +
                                std::to_string(tie_ratio) + " must be in [0, 1]");
  double best = reference_ranked.front().score;
  for (const Grasp& g : reference_ranked) best = std::max(best, g.score);
  const double bar = (1.0 - tie_ratio) * best;
  double error = std::numeric_limits<double>::infinity();
  for (const Grasp& g : reference_ranked) {
    if (g.score >= bar) error = std::min(error, detectionError_m(g, detected, hand));
  }
  return error;
}

namespace {

using BenchLog = std::function<void(const std::string&)>;
using TimedRows = std::vector<std::pair<BenchRow, Detection>>;

/// Every option of runBench() in its range, every capture with points.
void checkBenchOptions(const std::vector<BenchCapture>& captures, const BenchOptions& o) {
  if (!(o.tie_ratio >= 0.0 && o.tie_ratio <= 1.0))
    throw std::invalid_argument("graspability::runBench: tie_ratio = " +
                                std::to_string(o.tie_ratio) + " must be in [0, 1]");
  if (o.ranked_grasps < 1)
    throw std::invalid_argument("graspability::runBench: ranked_grasps = " +
                                std::to_string(o.ranked_grasps) + " must be >= 1");
  if (o.reference_grasps < 1 || o.reference_grasps > BenchOptions::kMaxReferenceGrasps)
    throw std::invalid_argument(
        "graspability::runBench: reference_grasps = " + std::to_string(o.reference_grasps) +
        " must be in [1, " + std::to_string(BenchOptions::kMaxReferenceGrasps) + "]");
  if (o.repeats < 1)
    throw std::invalid_argument("graspability::runBench: repeats = " + std::to_string(o.repeats) +
                                " must be >= 1");
  if (!std::isfinite(o.cell_m) || o.cell_m <= 0.0)
    throw std::invalid_argument("graspability::runBench: cell_m must be finite and > 0");
  if (o.coarse_step < 1)
    throw std::invalid_argument("graspability::runBench: coarse_step must be >= 1");
  for (const double r : {o.contribution_ratio, o.coarse_contribution_ratio}) {
    if (!std::isfinite(r) || r < 0.0 || r > 1.0)
      throw std::invalid_argument("graspability::runBench: contribution ratio " +
                                  std::to_string(r) + " must be in (0, 1], or 0 for the default");
  }
  for (int r : o.resolutions) {
    if (r < 1 || r > 90)
      throw std::invalid_argument("graspability::runBench: resolution " + std::to_string(r) +
                                  " must be in [1, 90] (mm and degrees)");
  }
  for (const auto& c : captures) {
    if (!c.cloud || c.cloud->empty())
      throw std::invalid_argument("graspability::runBench: capture '" + c.name + "' has no points");
  }
  if (o.reference_method != "exact" && o.reference_method != "exact-box")
    throw std::invalid_argument("graspability::runBench: reference method '" + o.reference_method +
                                "' must be exact or exact-box (an exhaustive exact search)");
  for (const auto& m : o.methods) {
    const auto names = benchMethodNames();
    if (std::find(names.begin(), names.end(), m) == names.end())
      throw std::invalid_argument("graspability::runBench: unknown method '" + m +
                                  "' (choices: " + methodChoices() + ")");
  }
}

/// The timed rows of one capture and hand: every (resolution, method), the
/// median of o.repeats runs each; `reference` is the reference method's 1/1
/// detection when it is among them (`have_reference`).
TimedRows timeCapture(const BenchCapture& capture, const std::string& hand_name,
                      const HandModel& hand,
                      std::map<std::string, std::unique_ptr<ResponseEngine>>& engines,
                      std::map<std::string, double>& setup_ms, const BenchOptions& o,
                      const BenchLog& log, Detection& reference, bool& have_reference) {
  std::vector<std::pair<BenchRow, Detection>> rows;
  for (int res : o.resolutions) {
    for (const std::string& m : o.methods) {
      BenchRow row;
      row.capture = capture.name;
      row.hand = hand_name;
      row.method = m;
      row.resolution = res;
      row.unknown_is_free = capture.unknown_is_free;
      row.setup_ms = setup_ms[m];
      const int grid_step = isCoarseToFine(m) ? o.coarse_step : res;
      row.states = static_cast<int>(makeStateGrid(hand, grid_step * 1e-3, grid_step * kDeg).size());
      std::vector<double> totals, searches;
      Detection det;
      const bool is_reference = m == o.reference_method && res == 1;
      for (int k = 0; k < o.repeats; ++k) {
        const auto [total, search] =
            runOnce(capture, hand, m, res, *engines[m], o, det, is_reference);
        totals.push_back(total);
        searches.push_back(search);
      }
      row.total_ms = median(totals);
      row.search_ms = median(searches);
      row.found = det.found;
      row.score = det.found ? det.grasp.score : 0.0;
      log(capture.name + " " + hand_name + " " + std::to_string(res) + " " + m + ": " +
          fmt(row.total_ms, 1) + " ms, score " + fmt(row.score, 3));
      if (is_reference) {
        reference = det;
        have_reference = true;
      }
      rows.emplace_back(row, det);
    }
  }
  return rows;
}

/// The map size of every row, then the reference (from the cache, or computed
/// with its own engine) with its near-ties.
void attachReference(const BenchCapture& capture, const std::string& hand_name,
                     const HandModel& hand, std::unique_ptr<ResponseEngine>& reference_engine,
                     const BenchOptions& o, const BenchLog& log, TimedRows& rows,
                     Detection& reference, bool have_reference) {
  {
    const HeightMap map = benchScene(capture, o).map;
    for (auto& r : rows) {
      r.first.map_cols = map.cols();
      r.first.map_rows = map.rows();
    }
  }
  const std::string cache_path =
      o.cache_dir.empty()
          ? ""
          : (std::filesystem::path(o.cache_dir) / cacheKey(capture, hand_name, o)).string();
  if (!have_reference && !cache_path.empty() && loadReference(cache_path, reference, hand)) {
    have_reference = true;
    log(capture.name + " " + hand_name + ": reference from " + cache_path);
  }
  if (!have_reference) {
    log(capture.name + " " + hand_name + ": computing the reference (" + o.reference_method +
        ", 1 mm / 1 deg)");
    if (!reference_engine) reference_engine = engineFor(o.reference_method, hand, o);
    runOnce(capture, hand, o.reference_method, 1, *reference_engine, o, reference, true);
    have_reference = true;
  }
  if (!cache_path.empty()) {
    std::filesystem::create_directories(o.cache_dir);
    saveReference(cache_path, reference);
  }
  if (reference.found) {
    const double bar = (1.0 - o.tie_ratio) * reference.grasp.score;
    const auto ties = std::count_if(reference.ranked.begin(), reference.ranked.end(),
                                    [&](const Grasp& g) { return g.score >= bar; });
    const bool full = static_cast<int>(reference.ranked.size()) >= o.reference_grasps;
    log(capture.name + " " + hand_name + ": the reference's near-ties: " + std::to_string(ties) +
        " of its " + std::to_string(reference.ranked.size()) + " grasps" +
        (full && reference.ranked.back().score >= bar
             ? " (all of them: more may be cut off; raise --reference-grasps)"
             : ""));
    for (auto& r : rows) {
      r.first.reference_ranked = static_cast<int>(reference.ranked.size());
      r.first.reference_near_ties = static_cast<int>(ties);
    }
  }
}

}  // namespace

BenchReport runBench(const std::vector<BenchCapture>& captures, const BenchOptions& o) {
  checkBenchOptions(captures, o);
  const BenchLog log = [&](const std::string& s) {
    if (o.log) o.log(s);
  };
  BenchReport report;
  report.cpu = cpuModel();
  report.hardware_threads = static_cast<int>(std::thread::hardware_concurrency());
  report.threads = o.threads > 0 ? o.threads : std::max(1, report.hardware_threads);
  report.cell_m = o.cell_m;
  report.reference_method = o.reference_method;
  report.reference_grasps = o.reference_grasps;

  for (const std::string& hand_name : o.hands) {
    const HandModel hand = benchHand(hand_name);
    // Engines once per hand and method (the bank build is setup, reported apart).
    std::map<std::string, std::unique_ptr<ResponseEngine>> engines;
    std::map<std::string, double> setup_ms;
    for (const std::string& m : o.methods) {
      const auto t0 = Clock::now();
      engines[m] = engineFor(m, hand, o);
      setup_ms[m] = msSince(t0);
    }
    std::unique_ptr<ResponseEngine> reference_engine;
    for (const BenchCapture& capture : captures) {
      Detection reference;
      bool have_reference = false;
      TimedRows rows = timeCapture(capture, hand_name, hand, engines, setup_ms, o, log, reference,
                                   have_reference);
      attachReference(capture, hand_name, hand, reference_engine, o, log, rows, reference,
                      have_reference);
      for (auto& [row, det] : rows) {
        if (reference.found && det.found) {
          row.error_mm = 1e3 * detectionError_m(reference.grasp, det.grasp, hand);
          row.tie_error_mm = 1e3 * tieAwareError_m(reference.ranked, det.grasp, hand, o.tie_ratio);
          if (reference.grasp.score > 0.0)
            row.score_vs_reference_pct = 100.0 * (det.grasp.score / reference.grasp.score - 1.0);
        }
        report.rows.push_back(row);
      }
    }
  }
  return report;
}

namespace {

/// Summary rows: per (hand, resolution, method), medians over captures.
struct Summary {
  double total_ms = 0, search_ms = 0, error_mm = -1, tie_error_mm = -1;
  double score_vs_reference_pct = std::numeric_limits<double>::quiet_NaN();  ///< median
  int captures = 0, found = 0;
  int compared = 0,
      at_least_reference = 0;  ///< rows with a G to compare; those with G >= the reference's
};

std::map<std::tuple<std::string, int, std::string>, Summary> summarise(const BenchReport& r) {
  std::map<std::tuple<std::string, int, std::string>, std::vector<const BenchRow*>> groups;
  for (const auto& row : r.rows) groups[{row.hand, row.resolution, row.method}].push_back(&row);
  std::map<std::tuple<std::string, int, std::string>, Summary> out;
  for (const auto& [key, rows] : groups) {
    Summary s;
    std::vector<double> t, se, e, te, g;
    for (const BenchRow* row : rows) {
      if (std::isfinite(row->score_vs_reference_pct)) {
        g.push_back(row->score_vs_reference_pct);
        s.at_least_reference += row->score_vs_reference_pct >= 0.0 ? 1 : 0;
      }
      t.push_back(row->total_ms);
      se.push_back(row->search_ms);
      if (row->error_mm >= 0) e.push_back(row->error_mm);
      if (row->tie_error_mm >= 0) te.push_back(row->tie_error_mm);
      s.found += row->found ? 1 : 0;
    }
    s.captures = static_cast<int>(rows.size());
    s.total_ms = median(t);
    s.search_ms = median(se);
    s.error_mm = e.empty() ? -1 : median(e);
    s.tie_error_mm = te.empty() ? -1 : median(te);
    s.compared = static_cast<int>(g.size());
    if (!g.empty()) s.score_vs_reference_pct = median(g);
    out[key] = s;
  }
  return out;
}

}  // namespace

std::string benchMarkdown(const BenchReport& r) {
  std::ostringstream s;
  s << "CPU: " << r.cpu << "; " << r.threads << " thread(s) used of " << r.hardware_threads
    << "; height-map cells " << fmt(r.cell_m * 1e3, 1) << " mm.\n";
  if (!r.command.empty()) s << "Command: `" << r.command << "`\n";
  s << "\nTimes are medians per capture (height map + search + ranking with the 3D check; "
       "engine/bank construction excluded, listed as setup). Search = evaluateGraspability "
       "(+ refinement). exact = the FFT engine (the paper's), exact-box = detect's default "
       "engine (box sums for rectangle hands, else FFT); coarse-to-fine = eigen-fit 10 mm/10° "
       "grid refined on the eigen model then polished exactly, coarse-to-fine-exact = detect's "
       "default grid and engine (exact-box grid refined on exact responses; both coarse-to-fine "
       "methods refine the same number of candidates). Error = eq. 13 against the reference, "
    << r.reference_method
    << " at 1 mm / 1°, mm; tie-aware "
       "error = eq. 13 to the nearest of its grasps (its best "
    << r.reference_grasps << " candidates, up to " << SearchParams().max_peaks_per_map
    << " peaks of G per state and level, without suppression; "
       "when the reference's own row is in the table, its total includes ranking them) scoring "
       "within the tie ratio of its best. G vs reference = the detected grasp's G over the "
       "reference's best G, −1, in per cent (> 0: a higher G than the reference's grid reaches, "
       "e.g. at the sub-cell centres and off-grid angles of the refinement). "
       "Resolution k = widths by k mm and angles by k° (coarse-to-fine: coarse grid refined to "
       "k mm / k°). Captures marked * treat unknown cells as free.\n\n";
  const auto sum = summarise(r);
  s << "| hand | res | method | captures | found | median total ms | median search ms | "
       "median error mm | median tie-aware error mm | median G vs reference % | G >= reference |\n"
       "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [key, v] : sum) {
    const auto& [hand, res, method] = key;
    s << "| " << hand << " | " << res << " | " << method << " | " << v.captures << " | " << v.found
      << " | " << fmt(v.total_ms, 1) << " | " << fmt(v.search_ms, 1) << " | "
      << (v.error_mm >= 0 ? fmt(v.error_mm, 2) : std::string("–")) << " | "
      << (v.tie_error_mm >= 0 ? fmt(v.tie_error_mm, 2) : std::string("–")) << " | "
      << (std::isfinite(v.score_vs_reference_pct) ? fmt(v.score_vs_reference_pct, 3)
                                                  : std::string("–"))
      << " | " << v.at_least_reference << " of " << v.compared << " |\n";
  }
  // Key ratios per hand (search times, medians over captures).
  s << "\nKey ratios (median search time, same run):\n\n";
  std::map<std::string, bool> hands;
  for (const auto& row : r.rows) hands[row.hand] = true;
  for (const auto& hand_entry : hands) {
    // Not a structured binding: clang 14 (C++17) refuses to capture one in a lambda.
    const std::string& hand = hand_entry.first;
    auto get = [&](int res, const std::string& m) -> const Summary* {
      auto it = sum.find({hand, res, m});
      return it == sum.end() ? nullptr : &it->second;
    };
    const Summary* ex1 = get(1, "exact");
    const Summary* ex5 = get(5, "exact");
    const std::string& ref = r.reference_method;
    const Summary* ref2 =
        get(2, ref);  // the error target: coarse-to-fine 1/1 vs the reference at 2/2
    const Summary* fit1 = get(1, "eigen-fit");
    const Summary* box5 = get(5, "exact-box");
    if (ex1 && fit1 && fit1->search_ms > 0)
      s << "- " << hand
        << ": eigen-fit / exact at 1 mm/1°: " << fmt(fit1->search_ms / ex1->search_ms, 3) << "\n";
    if (ex5 && box5 && box5->search_ms > 0)
      s << "- " << hand
        << ": exact (FFT) / exact-box at 5 mm/5°: " << fmt(ex5->search_ms / box5->search_ms, 2)
        << "×\n";
    for (const char* c2f : {kCoarseToFine, kCoarseToFineExact}) {
      const Summary* c2f1 = get(1, c2f);
      if (ex1 && c2f1 && c2f1->search_ms > 0)
        s << "- " << hand << ": exact 1 mm/1° / " << c2f
          << " 1 mm/1°: " << fmt(ex1->search_ms / c2f1->search_ms, 1) << "×\n";
      if (ex5 && c2f1 && c2f1->search_ms > 0)
        s << "- " << hand << ": exact 5 mm/5° / " << c2f
          << " 1 mm/1°: " << fmt(ex5->search_ms / c2f1->search_ms, 2) << "×\n";
      if (ref2 && c2f1)
        s << "- " << hand << ": median error " << c2f
          << " 1 mm/1° = " << (c2f1->error_mm >= 0 ? fmt(c2f1->error_mm, 2) : std::string("–"))
          << " mm vs " << ref
          << " 2 mm/2° = " << (ref2->error_mm >= 0 ? fmt(ref2->error_mm, 2) : std::string("–"))
          << " mm (tie-aware: "
          << (c2f1->tie_error_mm >= 0 ? fmt(c2f1->tie_error_mm, 2) : std::string("–")) << " vs "
          << (ref2->tie_error_mm >= 0 ? fmt(ref2->tie_error_mm, 2) : std::string("–")) << " mm); "
          << "its G >= the reference's best on " << c2f1->at_least_reference << " of "
          << c2f1->compared << " captures\n";
    }
  }
  s << "\nPer capture:\n\n| capture | map | hand | res | method | states | total ms | search ms | "
       "setup ms | score | error mm | tie-aware error mm | G vs reference % |\n"
       "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& row : r.rows) {
    s << "| " << row.capture << (row.unknown_is_free ? "*" : "") << " | " << row.map_cols << "×"
      << row.map_rows << " | " << row.hand << " | " << row.resolution << " | " << row.method
      << " | " << row.states << " | " << fmt(row.total_ms, 1) << " | " << fmt(row.search_ms, 1)
      << " | " << fmt(row.setup_ms, 0) << " | " << (row.found ? fmt(row.score, 3) : "–") << " | "
      << (row.error_mm >= 0 ? fmt(row.error_mm, 2) : std::string("–")) << " | "
      << (row.tie_error_mm >= 0 ? fmt(row.tie_error_mm, 2) : std::string("–")) << " | "
      << (std::isfinite(row.score_vs_reference_pct) ? fmt(row.score_vs_reference_pct, 3)
                                                    : std::string("–"))
      << " |\n";
  }
  return s.str();
}

std::string benchCsv(const BenchReport& r) {
  std::ostringstream s;
  s << "cpu,threads,cell_mm,capture,unknown_is_free,map_cols,map_rows,hand,resolution,method,"
       "states,total_ms,search_ms,setup_ms,found,score,error_mm,tie_error_mm,score_vs_reference_"
       "pct\n";
  std::string cpu = r.cpu;
  std::replace(cpu.begin(), cpu.end(), ',', ' ');
  for (const auto& row : r.rows) {
    s << cpu << "," << r.threads << "," << r.cell_m * 1e3 << "," << row.capture << ","
      << (row.unknown_is_free ? 1 : 0) << "," << row.map_cols << "," << row.map_rows << ","
      << row.hand << "," << row.resolution << "," << row.method << "," << row.states << ","
      << fmt(row.total_ms, 3) << "," << fmt(row.search_ms, 3) << "," << fmt(row.setup_ms, 1) << ","
      << (row.found ? 1 : 0) << "," << fmt(row.score, 6) << ","
      << (row.error_mm >= 0 ? fmt(row.error_mm, 4) : std::string("")) << ","
      << (row.tie_error_mm >= 0 ? fmt(row.tie_error_mm, 4) : std::string("")) << ","
      << (std::isfinite(row.score_vs_reference_pct) ? fmt(row.score_vs_reference_pct, 4)
                                                    : std::string(""))
      << "\n";
  }
  return s.str();
}

}  // namespace graspability
