// `graspability detect`: load a cloud / depth image / height-map image, run
// GraspabilityEstimation, print a table or JSON, write JSON and an overlay.
//
// Exit codes: 0 success (also when no grasp is found: a message goes to stderr
// and the JSON has an empty "grasps" list), 1 runtime error (missing or bad
// file, failed detection), 2 usage error (bad flag or value).

#include "commands.h"
#include "progress.h"

#include <graspability/io/atomic_file.h>
#include <graspability/method.h>
#include <graspability/graspability_estimation.h>
#include <graspability/hand/hand_model.h>
#include <graspability/io/io.h>
#include <graspability/scene/container.h>
#include <graspability/scene/scene.h>
#include <graspability/version.h>

#include "detail/angles.h"
#include "detail/format.h"
#include "detect/detect_options.h"
#include "detect/detect_settings.h"

#include <graspability/detail/points.h>
#include <graspability/limits.h>
#include "search/work_budget.h"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability::cli {
namespace {

using graspability::detail::kPi;

/// The flags (detect/detect_options.h): the values of the table's typed options,
/// the text of its Choice, Text and Object options by flag name.
struct DetectOptions {
  std::string input;
  DetectValues values;
  std::map<std::string, std::string> texts;

  // Set after parsing: which options were given.
  bool resolution_given = false;
  bool depth_scale_given = false;
  bool container_given = false;
  bool workspace_given = false;

  /// The text of a Choice, Text or Object flag ("" when not given and without default).
  const std::string& text(const char* flag) const { return texts.at(flag); }
};

/// Comma-separated numbers of a flag value, all finite, exactly `count` of them.
std::vector<double> parseNumbers(const std::string& flag, const std::string& text,
                                 std::size_t count, const std::string& form) {
  std::vector<double> out;
  std::string bad;
  if (detail::parseFiniteNumbers(text, count, out, &bad)) return out;
  if (!bad.empty())
    throw CLI::ValidationError(flag,
                               "'" + text + "' is not " + form + " (bad number '" + bad + "')");
  throw CLI::ValidationError(flag, "'" + text + "' is not " + form + " (" + std::to_string(count) +
                                       " comma-separated numbers)");
}

struct Roi {
  Eigen::Vector3d min, max;
};

Roi parseRoi(const std::string& text) {
  const std::vector<double> v = parseNumbers("--roi", text, 6, "X0,Y0,Z0,X1,Y1,Z1 in metres");
  Roi roi{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
  for (int i = 0; i < 3; ++i) {
    if (!(roi.min[i] < roi.max[i])) {
      const char axis = static_cast<char>('X' + i);
      std::ostringstream msg;
      msg << "'" << text << "': " << axis << "0 = " << roi.min[i] << " must be smaller than "
          << axis << "1 = " << roi.max[i];
      throw CLI::ValidationError("--roi", msg.str());
    }
  }
  return roi;
}

InputOptions inputOptions(const DetectOptions& o) {
  InputOptions in;
  const std::string& intrinsics = o.text("--intrinsics");
  if (!intrinsics.empty()) {
    try {
      in.intrinsics = parseIntrinsics(intrinsics);
    } catch (const std::runtime_error& e) {
      // Bad inline values (malformed, nan, negative fx) are a usage error
      // (exit 2); a missing or bad file is a runtime error (exit 1).
      std::error_code ec;
      const bool inline_values =
          !std::filesystem::exists(intrinsics, ec) &&
          (intrinsics.find(',') != std::string::npos ||
           intrinsics.find_first_not_of("0123456789.+-eE \t") == std::string::npos);
      if (inline_values) throw CLI::ValidationError("--intrinsics", e.what());
      throw;
    }
  }
  in.depth_scale_m_per_unit = o.values.depth_scale;
  in.heightmap = o.values.heightmap;
  in.pixel_mm = o.values.pixel_mm;
  in.height_step_mm = o.values.height_step_mm;
  in.zero_is_unknown = o.values.zero_is_unknown;
  return in;
}

std::string fixed(double v, int precision) {
  if (!std::isfinite(v)) return "nan";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", precision, v);
  return buf;
}

void printTable(std::ostream& out, const std::vector<Grasp>& grasps) {
  char line[256];
  std::snprintf(line, sizeof(line), "%4s %7s %9s %9s %9s %9s %9s %9s\n", "rank", "score", "x_mm",
                "y_mm", "z_mm", "width_mm", "angle_deg", "level_mm");
  out << line;
  for (const Grasp& g : grasps) {
    std::snprintf(
        line, sizeof(line), "%4d %7s %9s %9s %9s %9s %9s %9s\n", g.rank, fixed(g.score, 3).c_str(),
        fixed(g.position_m.x() * 1000, 1).c_str(), fixed(g.position_m.y() * 1000, 1).c_str(),
        fixed(g.position_m.z() * 1000, 1).c_str(), fixed(g.opening_width_m * 1000, 1).c_str(),
        fixed(g.angle_rad * 180 / kPi, 1).c_str(), fixed(g.level_m * 1000, 1).c_str());
    out << line;
  }
}

/// Points the library uses (detail::usablePoint: finite, within 1e6 m).
std::size_t usableCount(const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  std::size_t n = 0;
  detail::forEachUsablePoint(cloud, nullptr, "detect", [&](const pcl::PointXYZ&) { ++n; });
  return n;
}

/// Flags that are accepted but change nothing for this input or method.
void warnIneffectiveFlags(const DetectOptions& o, const GlobalOptions& global) {
  if (global.quiet) return;
  auto ends_with = [](const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() &&
           s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  const bool pcd = ends_with(o.input, ".pcd") || ends_with(o.input, ".PCD");
  // (A .npy is scaled too: integer arrays by default 0.001, float ones 1, and
  // --depth-scale replaces either.)
  if (o.depth_scale_given && pcd) {
    std::cerr << "graspability: warning: --depth-scale has no effect on '" << o.input
              << "' (a .pcd holds metres; it scales depth images)\n";
  }
  if (!o.text("--sensor-origin").empty() && o.text("--unknown") != "ceiling") {
    std::cerr << "graspability: warning: --sensor-origin has no effect with --unknown "
              << o.text("--unknown") << " (it bounds the shadows of --unknown ceiling)\n";
  }
}

/// Fails before any loading or search if --json, --image, --camera-image or
/// --ply cannot be written (the image and PLY writers' plugins loaded).
void checkOutputPaths(const DetectOptions& o) {
  const std::string& json = o.text("--json");
  if (!json.empty() && json != "-") checkOutputPath(json, "JSON file");
  if (!o.text("--image").empty()) checkImageOutputPath(o.text("--image"));
  if (!o.text("--camera-image").empty()) checkImageOutputPath(o.text("--camera-image"));
  if (!o.text("--ply").empty()) checkPlyOutputPath(o.text("--ply"));
}

/// The eigen options the flags give; usage errors for flags of another method.
EigenEngineOptions eigenOptions(const DetectOptions& o, Method method) {
  const std::string& fit_order = o.text("--fit-order");
  std::vector<std::string> given;
  for (const DetectOption& opt : detectOptions()) {
    if (opt.given(o.values)) given.push_back(opt.flagName());
  }
  if (!fit_order.empty()) given.push_back("--fit-order");
  if (const DetectOption* misplaced = firstMisplacedOption(method, given)) {
    throw CLI::ValidationError(misplaced->flagName(),
                               isEigenMethod(method)
                                   ? std::string("applies to --method eigen-fit only")
                                   : std::string("applies to the eigen methods only (add --method "
                                                 "eigen-grid, eigen-linear or eigen-fit)"));
  }
  if (o.values.contribution_ratio > 0 && o.values.eigen_count > 0) {
    throw CLI::ValidationError("--contribution-ratio",
                               "give either --contribution-ratio or --eigen-count, not both");
  }
  EigenEngineOptions eigen_options;
  eigen_options.use_cache = !o.values.no_bank_cache;
  if (!fit_order.empty()) {
    const std::vector<double> jk = parseNumbers("--fit-order", fit_order, 2, "J,K");
    const ValueRange& j = limits::kFitOrderJ;
    const ValueRange& k = limits::kFitOrderK;
    if (jk[0] != std::floor(jk[0]) || jk[1] != std::floor(jk[1]) || !j.contains(jk[0]) ||
        !k.contains(jk[1])) {
      throw CLI::ValidationError(
          "--fit-order", "'" + fit_order + "': J must be an integer in [" + optionNumber(j.min) +
                             ", " + optionNumber(j.max) + "] and K an integer in [" +
                             optionNumber(k.min) + ", " + optionNumber(k.max) + "]");
    }
    eigen_options.fit_order_j = static_cast<int>(jk[0]);
    eigen_options.fit_order_k = static_cast<int>(jk[1]);
  }
  return eigen_options;
}

/// Indices of the usable points of `cloud` inside the --roi box.
pcl::IndicesPtr roiIndices(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Roi& roi,
                           const DetectOptions& o, const GlobalOptions& global) {
  auto indices = pcl::make_shared<pcl::Indices>();
  detail::forEachUsableIndex(cloud, nullptr, "detect", [&](pcl::index_t i, const pcl::PointXYZ& p) {
    const Eigen::Vector3d q(p.x, p.y, p.z);
    if ((q.array() >= roi.min.array()).all() && (q.array() <= roi.max.array()).all())
      indices->push_back(i);
  });
  if (indices->empty()) {
    throw std::runtime_error("no usable point of '" + o.input + "' lies inside --roi " +
                             o.text("--roi") + " (camera frame, metres)");
  }
  if (!global.quiet) std::cerr << "graspability: --roi keeps " << indices->size() << " points\n";
  return indices;
}

/// Table or JSON on stdout, then the JSON and overlay files. Both files are
/// produced in memory first (an overlay that cannot be encoded fails before
/// the JSON is written), then each is replaced atomically.
void writeOutputs(const DetectOptions& o, const std::vector<Grasp>& grasps, const HandModel& hand,
                  const GraspabilityEstimation<pcl::PointXYZ>& est,
                  const pcl::PointCloud<pcl::PointXYZ>& cloud, const ImageProjection& projection,
                  const std::optional<Eigen::Isometry3d>& camera_pose, bool print_table) {
  const HeightMap& map = est.getHeightMap();
  JsonFrame frame;
  frame.image = projection;
  if (camera_pose) frame.to_cloud = camera_pose->inverse();
  // The 3D views draw in the cloud's frame.
  std::vector<Grasp> in_cloud = grasps;
  if (camera_pose) {
    for (Grasp& g : in_cloud) g = transformGrasp(g, frame.to_cloud);
  }
  cv::Mat camera_overlay;
  if (!o.text("--camera-image").empty()) {
    camera_overlay = renderCameraOverlay(cloud, projection, in_cloud, hand);
  }
  if (!o.text("--camera-pose").empty()) {
    frame.description = "robot base (the camera pose of '" + o.text("--camera-pose") +
                        "', camera to base, applied); lengths in metres";
  }
  frame.tcp_offset_m = o.values.tcp_offset_mm / 1000.0;
  frame.pregrasp_distance_m = o.values.pregrasp_mm / 1000.0;
  const DetectionRecord record = describeDetection(est, GRASPABILITY_VERSION);
  const std::string json =
      graspsToJson(grasps, hand, o.input, &est.getContainer(), &frame, &record);
  cv::Mat overlay;
  if (!o.text("--image").empty()) {
    if (map.empty()) {
      std::cerr << "graspability: warning: no height map was built, '" << o.text("--image")
                << "' not written\n";
    } else {
      overlay = renderOverlay(map, grasps, hand);
    }
  }
  if (o.text("--json") == "-") {
    std::cout << json;
  } else {
    if (!grasps.empty() && print_table) printTable(std::cout, grasps);
    if (!o.text("--json").empty()) writeFileAtomic(o.text("--json"), json, "JSON file");
  }
  if (!overlay.empty()) writeImage(o.text("--image"), overlay);
  if (!camera_overlay.empty()) writeImage(o.text("--camera-image"), camera_overlay);
  if (!o.text("--ply").empty()) writeGraspPly(o.text("--ply"), cloud, in_cloud, hand);
}

/// What the checks between flags give (usage errors, exit 2).
struct CheckedFlags {
  Method method = Method::Exact;
  EigenEngineOptions eigen;
  std::optional<Roi> roi;
  ApproachMode approach_mode = ApproachMode::ByView;
  Eigen::Vector3d approach = Eigen::Vector3d(0, 0, 1);
  double resolution_mm = 0;
  InputOptions input;
};

CheckedFlags checkFlags(const DetectOptions& o, const GlobalOptions& global) {
  CheckedFlags c;
  c.method = o.values.method;  // set from the IsMember-checked --method
  c.eigen = eigenOptions(o, c.method);
  if (!o.text("--roi").empty()) c.roi = parseRoi(o.text("--roi"));
  const std::string& approach = o.text("--approach");
  if (approachModeNamed(approach, c.approach_mode)) {
    if (c.approach_mode == ApproachMode::Gravity && o.text("--camera-pose").empty())
      throw CLI::ValidationError("--approach",
                                 "'gravity' needs --camera-pose (the world's down is the robot "
                                 "base's -z seen from the camera)");
    // Height-map images are seen straight down: their approach is the image's axis.
    if (c.approach_mode == ApproachMode::ByView && o.values.heightmap)
      c.approach_mode = ApproachMode::Fixed;
  } else {
    c.approach_mode = ApproachMode::Fixed;
    const std::vector<double> a =
        parseNumbers("--approach", approach, 3, "default, camera, auto, gravity or X,Y,Z");
    c.approach = Eigen::Vector3d(a[0], a[1], a[2]);
    if (!(c.approach.norm() > 1e-9)) {
      throw CLI::ValidationError("--approach", "'" + approach + "' is the zero vector");
    }
  }
  c.resolution_mm = o.values.resolution_mm;
  if (!o.resolution_given && o.values.heightmap) {
    const ValueRange& cells = detectOption("--resolution-mm").range;  // in mm
    if (!limits::kResolution_m.contains(o.values.pixel_mm / 1000.0)) {
      std::ostringstream msg;
      msg << o.values.pixel_mm << " mm is outside the height-map cell sizes ["
          << optionNumber(cells.min) << ", " << optionNumber(cells.max)
          << "] mm that the detection uses by default for --heightmap; give --resolution-mm";
      throw CLI::ValidationError("--pixel-mm", msg.str());
    }
    c.resolution_mm = o.values.pixel_mm;
  }
  c.input = inputOptions(o);
  warnIneffectiveFlags(o, global);
  checkOutputPaths(o);  // a bad --json/--image fails now, not after the search
  return c;
}

/// The estimator settings of the flags.
DetectSettings detectSettings(const DetectOptions& o, const CheckedFlags& c) {
  DetectSettings settings = o.values;
  settings.resolution_mm = c.resolution_mm;
  // Height-map images are crops of a bin's inside seen orthographically: the
  // container is found in camera captures only, unless asked for.
  settings.container = o.values.container && !(o.values.heightmap && !o.container_given);
  settings.workspace = o.values.workspace && !(o.values.heightmap && !o.workspace_given);
  // A height-map image is seen straight down everywhere (no shadows), unless
  // --sensor-origin places a camera.
  const std::string& sensor_origin = o.text("--sensor-origin");
  settings.sensor_view = o.values.heightmap && sensor_origin.empty() ? SensorView::Orthographic
                                                                     : SensorView::Perspective;
  if (!sensor_origin.empty()) {
    const std::vector<double> v =
        parseNumbers("--sensor-origin", sensor_origin, 3, "X,Y,Z in metres");
    settings.sensor_origin_m = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  settings.approach_mode = c.approach_mode;
  settings.approach = c.approach;
  settings.eigen = c.eigen;
  return settings;
}

/// The input cloud, its image projection and the background (runtime errors, exit 1).
struct LoadedInputs {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;
  ImageProjection projection;
  pcl::PointCloud<pcl::PointXYZ>::Ptr background;
};

LoadedInputs loadInputs(const DetectOptions& o, const InputOptions& in_opts,
                        const GlobalOptions& global) {
  LoadedInputs in;
  in.cloud = loadCloud(o.input, in_opts);
  // The input image's pixels (image_pixel, --camera-image): a pinhole or top view fitted
  // from the organized cloud itself.
  in.projection = fitImageProjection(*in.cloud);
  if (!o.text("--camera-image").empty() && !in.projection.valid()) {
    throw std::runtime_error("'" + o.input + "' has no image to draw on (" +
                             (in.cloud->height <= 1
                                  ? std::string("an unorganized cloud")
                                  : "its pixels follow neither a pinhole camera nor a top view") +
                             "); drop --camera-image, or use --image for the height-map view");
  }
  if (!global.quiet) {
    std::cerr << "graspability: loaded '" << o.input << "': " << in.cloud->width << " x "
              << in.cloud->height << " points, " << usableCount(*in.cloud)
              << " usable (finite, within 1e6 m)\n";
  }
  const std::string& background = o.text("--background");
  if (!background.empty()) {
    in.background = loadCloud(background, in_opts);
    if (!global.quiet) {
      std::cerr << "graspability: loaded background '" << background
                << "': " << in.background->width << " x " << in.background->height << " points\n";
    }
  }
  return in;
}

/// Stage times, container and work estimate (--verbose); the grasp count or the diagnosis.
void reportDetection(const DetectOptions& o, const GlobalOptions& global,
                     const GraspabilityEstimation<pcl::PointXYZ>& est, std::size_t grasps,
                     double seconds, Method method) {
  if (global.verbose) {
    std::cerr << "graspability: stage times (s)\n";
    for (const auto& [stage, s] : est.getStageTimes()) {
      std::cerr << "  " << stage << ": " << fixed(s, 4) << "\n";
    }
    std::cerr << "  rejected by the 3D check: " << est.getRejectedCount() << "\n";
    const ApproachChoice& approach = est.getApproachChoice();
    std::cerr << "graspability: approach " << approach.source << " (" << fixed(approach.axis.x(), 3)
              << ", " << fixed(approach.axis.y(), 3) << ", " << fixed(approach.axis.z(), 3)
              << "): " << approach.reason << "\n";
    std::cerr << "graspability: " << est.getContainer().summary() << "\n";
    const WorkEstimate& work = est.getWorkEstimate();
    std::cerr << "  work estimate: " << work.work << " cell-evaluations (" << work.states
              << " states x " << work.levels << " levels x " << work.padded_cells
              << " padded cells), " << fixed(work.memoryBytes() / 1048576.0, 0) << " MiB, "
              << work.threads << " of " << work.threads_requested << " threads\n";
  }
  if (grasps == 0) {
    std::cerr << "graspability: no grasp found in '" << o.input << "': " << est.getDiagnosis()
              << "\n";
  } else if (!global.quiet) {
    std::cerr << "graspability: " << grasps << " grasp" << (grasps == 1 ? "" : "s") << " found in "
              << fixed(seconds, 2) << " s (method " << toString(method) << ")\n";
  }
}

void runDetect(const DetectOptions& o, const GlobalOptions& global, DetectTimes* times) {
  using Clock = std::chrono::steady_clock;
  const CheckedFlags flags = checkFlags(o, global);

  // --- inputs (runtime errors, exit 1)
  const std::string& hand_path = o.text("--hand");
  HandModel hand = hand_path.empty() ? defaultParallelHand() : loadHandArgument(hand_path);
  std::optional<Eigen::Isometry3d> camera_pose;
  if (!o.text("--camera-pose").empty()) camera_pose = loadPose(o.text("--camera-pose"));
  const auto t_load = Clock::now();
  const LoadedInputs in = loadInputs(o, flags.input, global);
  if (times) times->load_s = std::chrono::duration<double>(Clock::now() - t_load).count();

  // --- estimation set-up (setter errors come from flag values: exit 2)
  GraspabilityEstimation<pcl::PointXYZ> est;
  try {
    est.setInputCloud(in.cloud);
    est.setHand(hand);
    configureEstimation(est, detectSettings(o, flags));
  } catch (const std::invalid_argument& e) {
    throw CLI::ValidationError(e.what());
  }
  if (in.background) est.setBackgroundCloud(in.background);
  if (camera_pose) est.setSensorPose(*camera_pose);
  if (!o.text("--mask").empty()) {
    est.setGraspMask(loadObjectMask(o.text("--mask"), *in.cloud, o.input));
  }
  if (flags.roi) est.setIndices(roiIndices(*in.cloud, *flags.roi, o, global));

  const auto t0 = Clock::now();
  std::vector<Grasp> grasps;
  ProgressLine progress(std::cerr, ProgressLine::stderrWanted(global.quiet));
  est.setProgressCallback(progress.callback());
  const bool ok = est.compute(grasps);
  progress.clear();
  if (!ok) {
    // Library messages name the library's parameters; their flags:
    throw std::runtime_error("detection failed on '" + o.input +
                             "' (see the error above; resolution_m is --resolution-mm, "
                             "SearchParams::threads is --threads)");
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  reportDetection(o, global, est, grasps.size(), seconds, flags.method);

  const auto t_out = Clock::now();
  writeOutputs(o, grasps, hand, est, *in.cloud, in.projection, camera_pose, times == nullptr);
  if (times) {
    times->compute_s = seconds;
    times->output_s = std::chrono::duration<double>(Clock::now() - t_out).count();
    times->stages = est.getStageTimes();
    times->grasps = grasps.size();
  }
}

/// Refuses "nan" (CLI::Range lets it through: every comparison with NaN is false).
const CLI::Validator kNotNaN(
    [](std::string& input) -> std::string {
      double v = 0;
      if (CLI::detail::lexical_cast(input, v) && std::isnan(v))
        return "NaN is not a value; give a number";
      return {};
    },
    "", "not NaN");

/// The CLI11 option of one table entry, bound to its field of `o`.
void addFlag(CLI::App& cmd, const DetectOption& opt, DetectOptions& o) {
  CLI::Option* flag = nullptr;
  const CLI::Range range(opt.range.min, opt.range.max);
  switch (opt.type) {
    case OptionType::Number:
      flag = cmd.add_option(opt.flag, o.values.*opt.number, opt.help)->check(kNotNaN)->check(range);
      break;
    case OptionType::Integer:
      flag = cmd.add_option(opt.flag, o.values.*opt.integer, opt.help)->check(range);
      break;
    case OptionType::Switch:
      cmd.add_flag(opt.flag, o.values.*opt.flag_field, opt.help);
      return;
    case OptionType::Choice:
      o.texts[opt.flagName()] = opt.defaultText();
      flag = cmd.add_option(opt.flag, o.texts[opt.flagName()], opt.help)
                 ->check(CLI::IsMember(opt.choices));
      break;
    case OptionType::Text:
    case OptionType::Object:
      // Text with a field (--bank) is read from the field; the others from `texts`.
      o.texts[opt.flagName()] = opt.text ? "" : opt.default_text;
      flag = cmd.add_option(opt.flag, opt.text ? o.values.*opt.text : o.texts[opt.flagName()],
                            opt.help)
                 ->type_name(opt.type_name);
      break;
  }
  if (opt.cli_shows_default && !opt.defaultText().empty()) flag->capture_default_str();
}

}  // namespace

void addDetectCommand(CLI::App& app, const GlobalOptions& global, DetectTimes* times) {
  auto o = std::make_shared<DetectOptions>();
  CLI::App* cmd = app.add_subcommand(
      "detect",
      "Find grasps on a point cloud (.pcd), a depth image (.png/.tif/.tiff/.npy with "
      "--intrinsics) or a bin height-map image (--heightmap)");
  cmd->add_option("input", o->input, "Input file")->required()->type_name("FILE");
  for (const DetectOption& opt : detectOptions()) addFlag(*cmd, opt, *o);
  CLI::Option* heightmap = cmd->get_option("--heightmap");
  CLI::Option* pixel = cmd->get_option("--pixel-mm");
  CLI::Option* height_step = cmd->get_option("--height-step-mm");
  heightmap->needs(pixel)->needs(height_step);
  heightmap->excludes(cmd->get_option("--intrinsics"))->excludes(cmd->get_option("--depth-scale"));
  pixel->needs(heightmap);
  height_step->needs(heightmap);
  cmd->get_option("--zero-is-unknown")->needs(heightmap);
  cmd->footer(
      "Exit codes: 0 success (also when no grasp is found: a message on stderr and an empty "
      "\"grasps\" list in the JSON), 1 runtime error (missing or bad file, failed detection), "
      "2 usage error. Environment: GRASPABILITY_CACHE_DIR (the bank cache), "
      "GRASPABILITY_NO_HUGEPAGES=1 (do not back the heap with transparent huge pages; "
      "they make a fresh process ~20 % faster where the kernel allows them on request).");
  cmd->callback([o, cmd, &global, times]() {
    o->resolution_given = cmd->get_option("--resolution-mm")->count() > 0;
    o->depth_scale_given = cmd->get_option("--depth-scale")->count() > 0;
    o->container_given = cmd->get_option("--container")->count() > 0;
    o->workspace_given = cmd->get_option("--workspace")->count() > 0;
    for (const DetectOption& opt : detectOptions()) {
      if (opt.type == OptionType::Choice) opt.choose(o->values, o->text(opt.flagName().c_str()));
    }
    runDetect(*o, global, times);
  });
}

}  // namespace graspability::cli
