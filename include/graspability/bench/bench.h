#pragma once
/// @file bench/bench.h
/// @brief The experiment harness of `graspability bench`: every
///        engine (exact, eigen-linear, eigen-fit) and the coarse-to-fine search
///        on a set of captures, hands and state-grid resolutions, timed side by
///        side in one run, with the detection error of eq. 13 against an
///        exhaustive exact search at 1 mm / 1° (BenchOptions::reference_method,
///        cached per capture, hand and reference).

#include <graspability/ranking/grasp.h>
#include <graspability/ranking/metrics.h>
#include <graspability/hand/hand_model.h>
#include <graspability/scene/scene.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/types.h>

#include <functional>
#include <optional>
#include <limits>
#include <string>
#include <vector>

namespace graspability {

/// One capture of the bench (already loaded; the harness does not time loading).
struct BenchCapture {
  std::string name;                                ///< label in the table, also the cache key
  pcl::PointCloud<pcl::PointXYZ>::ConstPtr cloud;  ///< camera frame, metres
  /// Real sensor capture: unknown cells are treated as free (structured-light
  /// shadows would otherwise block every grasp), see SearchParams::unknown_is_obstacle.
  bool unknown_is_free = false;
  std::optional<pcl::Indices> roi;  ///< region of interest (points projected), or all points
};

/// The methods of the bench: "exact" (the FFT engine, the paper's baseline),
/// "exact-box" (detect's default engine: box sums for rectangle hands, else
/// FFT), "eigen-linear", "eigen-fit", "coarse-to-fine" (an eigen-fit coarse
/// grid refined on the eigen model, then exactly) and "coarse-to-fine-exact"
/// (detect's default grid and engine: the exact-box coarse grid refined on
/// exact responses; like "coarse-to-fine" it refines `refine_candidates`,
/// where detect refines max(6, 2 × --top)).
std::vector<std::string> benchMethodNames();

/// The bench's default scene parameters (BenchOptions::scene).
SceneParams benchSceneDefaults();

/// Options of runBench().
struct BenchOptions {
  std::vector<std::string> hands{
      "parallel", "three-finger"};  ///< "parallel" and/or "three-finger" (built-in hands)
  /// State-grid resolutions: k means widths by k mm and angles by k° (coarse-to-fine: final
  /// precision).
  std::vector<int> resolutions{10, 5, 2, 1};
  std::vector<std::string> methods = benchMethodNames();
  int repeats = 3;        ///< timed runs per (capture, hand, resolution, method); median reported
  double cell_m = 0.002;  ///< height-map cell size, metres (sets scene.map.resolution_m)
  /// The scene stage of every run (buildScene(), as detect runs it). The
  /// default is the scene the bench's published figures were measured on, a
  /// plain projection: a fixed approach along the camera axis, unknown cells
  /// as obstacles (free for captures with BenchCapture::unknown_is_free), no
  /// support surface and no container (SceneParams::detect_support false).
  SceneParams scene = benchSceneDefaults();
  int threads = 0;            ///< 0 = all hardware threads
  int max_levels = 12;        ///< SearchParams::max_levels
  double stop_score = 0.0;    ///< SearchParams::stop_score (0 = search every level)
  int coarse_step = 10;       ///< coarse-to-fine: coarse grid, mm and degrees
  int refine_candidates = 6;  ///< coarse-to-fine: candidates refined
  /// Cumulative contribution ratio of the eigen banks of eigen-linear and
  /// eigen-fit, (0, 1]; 0 = the bank's default (defaultContributionRatio()).
  double contribution_ratio = 0.0;
  /// The same for the coarse-to-fine search's bank (its final candidates are
  /// polished on exact responses, so a lower rank may do); 0 = the default.
  double coarse_contribution_ratio = 0.0;
  /// The reference of the detection error: this method's exhaustive search at
  /// 1 mm / 1°. "exact" (the FFT engine, the paper's) or "exact-box" (detect's
  /// exact engine: box sums for rectangle hands, else the FFT engine).
  std::string reference_method = "exact";
  std::string cache_dir;  ///< reference grasps are cached here ("" = no cache)
  /// The tie-aware error: the reference's grasps within this fraction of its
  /// best score count as equally right (tieAwareError_m()).
  double tie_ratio = 0.05;
  int ranked_grasps = 10;  ///< grasps each run ranks (top-K)
  /// The most reference grasps a run ranks and its cache holds.
  static constexpr int kMaxReferenceGrasps = 100000;
  /// Grasps the reference ranks without suppression (its best candidates, up
  /// to SearchParams::max_peaks_per_map peaks of G per state and level), in
  /// [1, kMaxReferenceGrasps]: its near-ties for the tie-aware error are among them.
  int reference_grasps = 20000;
  std::function<void(const std::string&)> log;  ///< progress lines (may be empty)
};

/// One row: median over the repeats of one configuration on one capture.
struct BenchRow {
  std::string capture, hand, method;
  int resolution = 0;  ///< mm and degrees
  int states = 0;      ///< states on the grid evaluated (coarse grid for coarse-to-fine)
  int map_cols = 0, map_rows = 0;
  bool unknown_is_free = false;
  double total_ms = 0;   ///< median end-to-end time (height map, search, ranking with 3D check)
  double search_ms = 0;  ///< median time of evaluateGraspability (+ refinement)
  double setup_ms =
      0;  ///< engine construction (bank build), once per hand and method, not in total_ms
  bool found = false;    ///< a grasp was detected
  double score = 0;      ///< G of the detected grasp
  double error_mm = -1;  ///< eq. 13 against the reference, mm (−1: no grasp or no reference)
  /// eq. 13 against the nearest of the reference's near-ties (tieAwareError_m()), mm (−1: none).
  double tie_error_mm = -1;
  int reference_ranked = 0;     ///< grasps the reference ranked (0: no reference grasp)
  int reference_near_ties = 0;  ///< of those, the ones within the tie ratio of its best
  /// 100 × (score / the reference's best score − 1): > 0 when this run's grasp
  /// has a higher G than the reference's grid reaches (NaN: no grasp or no reference).
  double score_vs_reference_pct = std::numeric_limits<double>::quiet_NaN();
};

/// The tie-aware detection error: eq. 13 (detectionError_m()) from `detected`
/// to the nearest grasp of `reference_ranked` (the reference's ranked grasps,
/// best first) whose score is at least (1 − tie_ratio) × the best score. A
/// scene with near-equal grasps on different parts then does not count a
/// swap of two near-ties as an error of a part's spacing.
/// @throws std::invalid_argument for an empty reference, or tie_ratio outside [0, 1].
double tieAwareError_m(const std::vector<Grasp>& reference_ranked, const Grasp& detected,
                       const HandModel& hand, double tie_ratio);

/// Everything the bench measured.
struct BenchReport {
  std::string cpu;           ///< CPU model from /proc/cpuinfo
  int hardware_threads = 0;  ///< std::thread::hardware_concurrency()
  int threads = 0;           ///< threads used
  double cell_m = 0;
  std::string reference_method = "exact";  ///< BenchOptions::reference_method of the run
  int reference_grasps = 0;                ///< BenchOptions::reference_grasps of the run
  std::string command;                     ///< command line (set by the caller)
  std::vector<BenchRow> rows;
};

/// A built-in hand by name: "parallel" (the paper's: 10 mm fingers, 20 mm
/// breadth, 20–60 mm, 30 mm insertion) or "three-finger" (hands/three_finger.yaml).
/// @throws std::invalid_argument for another name.
HandModel benchHand(const std::string& name);

/// The CPU model ("model name" of /proc/cpuinfo), or "unknown".
std::string cpuModel();

/// Runs the bench. Engines are built once per (hand, method); each
/// configuration runs `repeats` times and its median is reported.
/// @throws std::invalid_argument for bad options (unknown hand or method, a
///         reference method other than exact or exact-box, a resolution outside
///         [1, 90], repeats, ranked_grasps or coarse_step < 1, reference_grasps
///         outside [1, 100000], tie_ratio outside [0, 1], a contribution ratio
///         outside [0, 1], cell_m not finite and > 0) or a capture without a cloud.
BenchReport runBench(const std::vector<BenchCapture>& captures, const BenchOptions& options);

/// The scene of `capture` that every run of runBench() searches: buildScene()
/// of its usable points (its region of interest, or all) with
/// options.scene, options.cell_m and the capture's unknown-cell rule.
Scene benchScene(const BenchCapture& capture, const BenchOptions& options);

/// Per-capture rows, then a summary over captures (median time, median error,
/// and the key ratios) as Markdown.
std::string benchMarkdown(const BenchReport& report);
/// One line per row, with a header.
std::string benchCsv(const BenchReport& report);

}  // namespace graspability
