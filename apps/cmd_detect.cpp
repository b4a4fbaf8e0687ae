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
#include <graspability/version.h>

#include "detail/angles.h"
#include "detect/detect_settings.h"

#include <graspability/detail/points.h>
#include <graspability/limits.h>
#include <graspability/search/work_budget.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability::cli {
namespace {

using graspability::detail::kPi;

/// The flags; the estimator's defaults are DetectSettings' (detect/detect_settings.h).
struct DetectOptions {
  std::string input;
  std::string hand_path;
  std::string method = "exact";
  double width_step_mm = DetectSettings{}.width_step_mm;
  double angle_step_deg = DetectSettings{}.angle_step_deg;
  double resolution_mm = DetectSettings{}.resolution_mm;
  double level_step_mm = DetectSettings{}.level_step_mm;
  int max_levels = DetectSettings{}.max_levels;
  int top = DetectSettings{}.top;
  double nms_distance_mm = 0.0;
  std::string json_path;
  std::string image_path;
  std::string camera_image_path;
  bool no_bank_cache = false;
  std::string ply_path;
  std::string intrinsics;
  double depth_scale = 0.0;
  bool heightmap = false;
  double pixel_mm = 0.0;
  double height_step_mm = 0.0;
  bool zero_is_unknown = false;
  std::string approach = "camera";
  std::string roi;
  std::string background;
  int fill_holes = 0;
  std::string unknown = "ceiling";
  std::string container = "auto";
  std::string sensor_origin;
  std::string mask;
  double min_contact_mm2 = DetectSettings{}.min_contact_mm2;
  double min_contact_ratio = DetectSettings{}.min_contact_ratio;
  std::string bank;
  double contribution_ratio = 0.0;
  int eigen_count = 0;
  std::string fit_order;
  int threads = 0;
  bool refine = DetectSettings{}.refine;
  std::string camera_pose;
  double tcp_offset_mm = 0.0;
  double pregrasp_mm = JsonFrame{}.pregrasp_distance_m * 1000.0;
  double refine_width_mm = DetectSettings{}.refine_width_mm;
  double refine_angle_deg = DetectSettings{}.refine_angle_deg;
  double max_work = DetectSettings{}.max_work;
  double max_memory_mb = DetectSettings{}.max_memory_mb;

  // Set after parsing: which options were given.
  bool resolution_given = false;
  bool depth_scale_given = false;
  bool container_given = false;
};

/// Comma-separated numbers of a flag value, all finite, exactly `count` of them.
std::vector<double> parseNumbers(const std::string& flag, const std::string& text,
                                 std::size_t count, const std::string& form) {
  std::vector<double> out;
  std::stringstream in(text);
  in.imbue(std::locale::classic());
  std::string tok;
  while (std::getline(in, tok, ',')) {
    std::istringstream t(tok);
    t.imbue(std::locale::classic());
    double v = 0;
    t >> v;
    if (t.fail() || !(t >> std::ws).eof() || !std::isfinite(v)) {
      throw CLI::ValidationError(flag,
                                 "'" + text + "' is not " + form + " (bad number '" + tok + "')");
    }
    out.push_back(v);
  }
  if (out.size() != count) {
    throw CLI::ValidationError(flag, "'" + text + "' is not " + form + " (" +
                                         std::to_string(count) + " comma-separated numbers)");
  }
  return out;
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
  if (!o.intrinsics.empty()) {
    try {
      in.intrinsics = parseIntrinsics(o.intrinsics);
    } catch (const std::runtime_error& e) {
      // Bad inline values (malformed, nan, negative fx) are a usage error
      // (exit 2); a missing or bad file is a runtime error (exit 1).
      std::error_code ec;
      const bool inline_values =
          !std::filesystem::exists(o.intrinsics, ec) &&
          (o.intrinsics.find(',') != std::string::npos ||
           o.intrinsics.find_first_not_of("0123456789.+-eE \t") == std::string::npos);
      if (inline_values) throw CLI::ValidationError("--intrinsics", e.what());
      throw;
    }
  }
  in.depth_scale_m_per_unit = o.depth_scale;
  in.heightmap = o.heightmap;
  in.pixel_mm = o.pixel_mm;
  in.height_step_mm = o.height_step_mm;
  in.zero_is_unknown = o.zero_is_unknown;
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
  if (!o.sensor_origin.empty() && o.unknown != "ceiling") {
    std::cerr << "graspability: warning: --sensor-origin has no effect with --unknown " << o.unknown
              << " (it bounds the shadows of --unknown ceiling)\n";
  }
}

/// A flag range from a library range (limits.h) scaled to the flag's unit.
CLI::Range flagRange(const ValueRange& range, double scale = 1.0) {
  return CLI::Range(range.min * scale, range.max * scale);
}

/// Fails before any loading or search if --json, --image, --camera-image or
/// --ply cannot be written (the image and PLY writers' plugins loaded).
void checkOutputPaths(const DetectOptions& o) {
  if (!o.json_path.empty() && o.json_path != "-") checkOutputPath(o.json_path, "JSON file");
  if (!o.image_path.empty()) checkImageOutputPath(o.image_path);
  if (!o.camera_image_path.empty()) checkImageOutputPath(o.camera_image_path);
  if (!o.ply_path.empty()) checkPlyOutputPath(o.ply_path);
}

/// The eigen options the flags give; usage errors for flags of another method.
EigenEngineOptions eigenOptions(const DetectOptions& o, Method method) {
  const bool eigen = isEigenMethod(method);
  if (!eigen) {
    for (const auto& [given, flag] : {std::pair{!o.bank.empty(), "--bank"},
                                      std::pair{o.contribution_ratio > 0, "--contribution-ratio"},
                                      std::pair{o.eigen_count > 0, "--eigen-count"},
                                      std::pair{!o.fit_order.empty(), "--fit-order"}}) {
      if (given) {
        throw CLI::ValidationError(flag, std::string("applies to the eigen methods only "
                                                     "(add --method eigen-grid, eigen-linear or "
                                                     "eigen-fit)"));
      }
    }
  }
  if (!o.fit_order.empty() && method != Method::EigenFit) {
    throw CLI::ValidationError("--fit-order", "applies to --method eigen-fit only");
  }
  if (o.contribution_ratio > 0 && o.eigen_count > 0) {
    throw CLI::ValidationError("--contribution-ratio",
                               "give either --contribution-ratio or --eigen-count, not both");
  }
  EigenEngineOptions eigen_options;
  eigen_options.use_cache = !o.no_bank_cache;
  if (!o.fit_order.empty()) {
    const std::vector<double> jk = parseNumbers("--fit-order", o.fit_order, 2, "J,K");
    if (jk[0] != std::floor(jk[0]) || jk[1] != std::floor(jk[1]) || jk[0] < 0 || jk[0] > 20 ||
        jk[1] < 0 || jk[1] > 60) {
      throw CLI::ValidationError("--fit-order", "'" + o.fit_order +
                                                    "': J must be an integer in [0, 20] and K an "
                                                    "integer in [0, 60]");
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
    throw std::runtime_error("no usable point of '" + o.input + "' lies inside --roi " + o.roi +
                             " (camera frame, metres)");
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
  if (!o.camera_image_path.empty()) {
    camera_overlay = renderCameraOverlay(cloud, projection, in_cloud, hand);
  }
  if (!o.camera_pose.empty()) {
    frame.description = "robot base (the camera pose of '" + o.camera_pose +
                        "', camera to base, applied); lengths in metres";
  }
  frame.tcp_offset_m = o.tcp_offset_mm / 1000.0;
  frame.pregrasp_distance_m = o.pregrasp_mm / 1000.0;
  const DetectionRecord record = describeDetection(est, GRASPABILITY_VERSION);
  const std::string json =
      graspsToJson(grasps, hand, o.input, &est.getContainer(), &frame, &record);
  cv::Mat overlay;
  if (!o.image_path.empty()) {
    if (map.empty()) {
      std::cerr << "graspability: warning: no height map was built, '" << o.image_path
                << "' not written\n";
    } else {
      overlay = renderOverlay(map, grasps, hand);
    }
  }
  if (o.json_path == "-") {
    std::cout << json;
  } else {
    if (!grasps.empty() && print_table) printTable(std::cout, grasps);
    if (!o.json_path.empty()) writeFileAtomic(o.json_path, json, "JSON file");
  }
  if (!overlay.empty()) writeImage(o.image_path, overlay);
  if (!camera_overlay.empty()) writeImage(o.camera_image_path, camera_overlay);
  if (!o.ply_path.empty()) writeGraspPly(o.ply_path, cloud, in_cloud, hand);
}

void runDetect(const DetectOptions& o, const GlobalOptions& global, DetectTimes* times) {
  using Clock = std::chrono::steady_clock;
  // --- checks between flags (usage errors, exit 2)
  const Method method = methodFromString(o.method);  // validated by IsMember
  EigenEngineOptions eigen_options = eigenOptions(o, method);
  std::optional<Roi> roi;
  if (!o.roi.empty()) roi = parseRoi(o.roi);
  ApproachMode approach_mode = ApproachMode::Fixed;
  Eigen::Vector3d approach(0, 0, 1);
  if (o.approach == "auto") {
    approach_mode = ApproachMode::SupportPlane;
  } else if (o.approach != "camera") {
    const std::vector<double> a =
        parseNumbers("--approach", o.approach, 3, "camera, auto or X,Y,Z");
    approach = Eigen::Vector3d(a[0], a[1], a[2]);
    if (!(approach.norm() > 1e-9)) {
      throw CLI::ValidationError("--approach", "'" + o.approach + "' is the zero vector");
    }
  }
  double resolution_mm = o.resolution_mm;
  if (!o.resolution_given && o.heightmap) {
    if (!limits::kResolution_m.contains(o.pixel_mm / 1000.0)) {
      std::ostringstream msg;
      msg << o.pixel_mm << " mm is outside the height-map cell sizes [0.2, 50] mm that the "
          << "detection uses by default for --heightmap; give --resolution-mm";
      throw CLI::ValidationError("--pixel-mm", msg.str());
    }
    resolution_mm = o.pixel_mm;
  }
  const InputOptions in_opts = inputOptions(o);
  warnIneffectiveFlags(o, global);
  checkOutputPaths(o);  // a bad --json/--image fails now, not after the search

  // --- inputs (runtime errors, exit 1)
  HandModel hand = o.hand_path.empty() ? defaultParallelHand() : loadHandArgument(o.hand_path);
  std::optional<Eigen::Isometry3d> camera_pose;
  if (!o.camera_pose.empty()) camera_pose = loadPose(o.camera_pose);
  const auto t_load = Clock::now();
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud = loadCloud(o.input, in_opts);
  // The input image's pixels (image_pixel, --camera-image): a pinhole or top view fitted
  // from the organized cloud itself.
  const ImageProjection projection = fitImageProjection(*cloud);
  if (!o.camera_image_path.empty() && !projection.valid()) {
    throw std::runtime_error("'" + o.input + "' has no image to draw on (" +
                             (cloud->height <= 1
                                  ? std::string("an unorganized cloud")
                                  : "its pixels follow neither a pinhole camera nor a top view") +
                             "); drop --camera-image, or use --image for the height-map view");
  }
  if (!global.quiet) {
    std::cerr << "graspability: loaded '" << o.input << "': " << cloud->width << " x "
              << cloud->height << " points, " << usableCount(*cloud)
              << " usable (finite, within 1e6 m)\n";
  }
  pcl::PointCloud<pcl::PointXYZ>::Ptr background;
  if (!o.background.empty()) {
    background = loadCloud(o.background, in_opts);
    if (!global.quiet) {
      std::cerr << "graspability: loaded background '" << o.background << "': " << background->width
                << " x " << background->height << " points\n";
    }
  }

  if (times) times->load_s = std::chrono::duration<double>(Clock::now() - t_load).count();

  // --- estimation set-up (setter errors come from flag values: exit 2)
  GraspabilityEstimation<pcl::PointXYZ> est;
  try {
    est.setInputCloud(cloud);
    est.setHand(hand);
    DetectSettings settings;
    settings.method = method;
    settings.resolution_mm = resolution_mm;
    settings.width_step_mm = o.width_step_mm;
    settings.angle_step_deg = o.angle_step_deg;
    settings.level_step_mm = o.level_step_mm;
    settings.max_levels = o.max_levels;
    settings.threads = o.threads;
    settings.unknown = o.unknown == "ceiling"    ? UnknownCells::ShadowCeiling
                       : o.unknown == "obstacle" ? UnknownCells::Obstacle
                                                 : UnknownCells::Free;
    settings.min_contact_mm2 = o.min_contact_mm2;
    settings.min_contact_ratio = o.min_contact_ratio;
    // Height-map images are crops of a bin's inside seen orthographically: the
    // container is found in camera captures only, unless asked for.
    settings.container = o.container == "auto" && !(o.heightmap && !o.container_given);
    // A height-map image is seen straight down everywhere (no shadows), unless
    // --sensor-origin places a camera.
    settings.sensor_view =
        o.heightmap && o.sensor_origin.empty() ? SensorView::Orthographic : SensorView::Perspective;
    if (!o.sensor_origin.empty()) {
      const std::vector<double> v =
          parseNumbers("--sensor-origin", o.sensor_origin, 3, "X,Y,Z in metres");
      settings.sensor_origin_m = Eigen::Vector3d(v[0], v[1], v[2]);
    }
    settings.top = o.top;
    settings.nms_distance_mm = o.nms_distance_mm;
    settings.approach_mode = approach_mode;
    settings.approach = approach;
    settings.fill_holes = o.fill_holes;
    settings.eigen = eigen_options;
    settings.bank = o.bank;
    settings.contribution_ratio = o.contribution_ratio;
    settings.eigen_count = o.eigen_count;
    settings.refine = o.refine;
    settings.refine_width_mm = o.refine_width_mm;
    settings.refine_angle_deg = o.refine_angle_deg;
    settings.max_work = o.max_work;
    settings.max_memory_mb = o.max_memory_mb;
    configureEstimation(est, settings);
  } catch (const std::invalid_argument& e) {
    throw CLI::ValidationError(e.what());
  }
  if (background) est.setBackgroundCloud(background);
  if (camera_pose) est.setSensorPose(*camera_pose);
  if (!o.mask.empty()) est.setGraspMask(loadObjectMask(o.mask, *cloud, o.input));
  if (roi) est.setIndices(roiIndices(*cloud, *roi, o, global));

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

  if (global.verbose) {
    std::cerr << "graspability: stage times (s)\n";
    for (const auto& [stage, s] : est.getStageTimes()) {
      std::cerr << "  " << stage << ": " << fixed(s, 4) << "\n";
    }
    std::cerr << "  rejected by the 3D check: " << est.getRejectedCount() << "\n";
    std::cerr << "graspability: " << est.getContainer().summary() << "\n";
    const WorkEstimate& work = est.getWorkEstimate();
    std::cerr << "  work estimate: " << work.work << " cell-evaluations (" << work.states
              << " states x " << work.levels << " levels x " << work.padded_cells
              << " padded cells), " << fixed(work.memoryBytes() / 1048576.0, 0) << " MiB, "
              << work.threads << " of " << work.threads_requested << " threads\n";
  }
  if (grasps.empty()) {
    std::cerr << "graspability: no grasp found in '" << o.input << "': " << est.getDiagnosis()
              << "\n";
  } else if (!global.quiet) {
    std::cerr << "graspability: " << grasps.size() << " grasp" << (grasps.size() == 1 ? "" : "s")
              << " found in " << fixed(seconds, 2) << " s (method " << toString(method) << ")\n";
  }

  const auto t_out = Clock::now();
  writeOutputs(o, grasps, hand, est, *cloud, projection, camera_pose, times == nullptr);
  if (times) {
    times->compute_s = seconds;
    times->output_s = std::chrono::duration<double>(Clock::now() - t_out).count();
    times->stages = est.getStageTimes();
    times->grasps = grasps.size();
  }
}

}  // namespace

void addDetectCommand(CLI::App& app, const GlobalOptions& global, DetectTimes* times) {
  auto o = std::make_shared<DetectOptions>();
  CLI::App* cmd = app.add_subcommand(
      "detect",
      "Find grasps on a point cloud (.pcd), a depth image (.png/.tif/.tiff/.npy with "
      "--intrinsics) or a bin height-map image (--heightmap)");
  cmd->add_option("input", o->input, "Input file")->required()->type_name("FILE");
  cmd->add_option("--hand", o->hand_path,
                  "Hand file (YAML) or a shipped hand's name (parallel, parallel_wide, "
                  "three_finger, fge_wire_bin, polygon_example); default: parallel hand, 10 mm "
                  "fingers, 20 mm breadth, 20-60 mm opening, 30 mm insertion")
      ->type_name("FILE.yaml");
  cmd->add_option("--method", o->method,
                  "Response engine: exact (box sums on turned masks for a parallel hand, a few "
                  "lookups per cell; FFT for other hands), exact-fft (FFT of every template, "
                  "Domae et al.), or an eigen-template engine")
      ->check(CLI::IsMember(methodNames()))
      ->capture_default_str();
  cmd->add_option("--width-step-mm", o->width_step_mm, "Opening-width step, mm")
      ->check(flagRange(limits::kWidthStep_m, 1000.0))
      ->capture_default_str();
  cmd->add_option("--angle-step-deg", o->angle_step_deg, "Angle step, degrees")
      ->check(flagRange(limits::kAngleStep_rad, 180.0 / kPi))
      ->capture_default_str();
  CLI::Option* resolution =
      cmd->add_option("--resolution-mm", o->resolution_mm,
                      "Height-map cell size, mm (default 2; with --heightmap: --pixel-mm)")
          ->check(flagRange(limits::kResolution_m, 1000.0));
  cmd->add_option("--level-step-mm", o->level_step_mm, "Step between grasp levels, mm")
      ->check(flagRange(limits::kLevelStep_m, 1000.0))
      ->capture_default_str();
  cmd->add_option("--max-levels", o->max_levels, "Levels searched at most")
      ->check(flagRange(limits::kMaxLevels))
      ->capture_default_str();
  cmd->add_option("--top", o->top, "Grasps reported at most")
      ->check(flagRange(limits::kTopK))
      ->capture_default_str();
  cmd->add_option("--nms-distance-mm", o->nms_distance_mm,
                  "Grasps whose centres are closer than this are the same grasp (the weaker is "
                  "dropped); 0 = half the hand's smallest opening")
      ->check(CLI::Range(0.0, limits::kNmsDistance_m.max * 1000.0))
      ->capture_default_str();
  cmd->add_option("--json", o->json_path, "Write the grasps as JSON to FILE ('-': stdout)")
      ->type_name("FILE|-");
  cmd->add_option("--camera-image", o->camera_image_path,
                  "Write an overlay of the grasps on the input's own image (depth images, "
                  "organized clouds, height-map images): the fingers as projected 3D boxes")
      ->type_name("FILE.png");
  cmd->add_option("--ply", o->ply_path,
                  "Write a PLY of the cloud and each grasp's fingers as rank-coloured boxes "
                  "(MeshLab, CloudCompare; the cloud's frame)")
      ->type_name("FILE.ply");
  cmd->add_option("--image", o->image_path, "Write an overlay of the grasps on the height map")
      ->type_name("FILE.png");
  CLI::Option* intrinsics = cmd->add_option("--intrinsics", o->intrinsics,
                                            "Depth-image intrinsics: fx,fy,cx,cy (pixels) or a "
                                            "file (gqcnn .intr JSON, 3x3 matrix)")
                                ->type_name("K|FILE");
  CLI::Option* depth_scale =
      cmd->add_option("--depth-scale", o->depth_scale,
                      "Metres per unit of integer depth images (default 0.001 = mm)")
          ->check(CLI::Range(1e-9, 1.0));
  CLI::Option* heightmap =
      cmd->add_flag("--heightmap", o->heightmap,
                    "Input is a bin height-map image (brighter = higher), seen from above");
  CLI::Option* pixel = cmd->add_option("--pixel-mm", o->pixel_mm, "Height-map image pixel size, mm")
                           ->check(CLI::Range(0.001, 1000.0));
  CLI::Option* height_step = cmd->add_option("--height-step-mm", o->height_step_mm,
                                             "Height of one grey level of the height-map image, mm")
                                 ->check(CLI::Range(0.0001, 1000.0));
  CLI::Option* zero_unknown = cmd->add_flag("--zero-is-unknown", o->zero_is_unknown,
                                            "Height-map value 0 means no data (dropout)");
  heightmap->needs(pixel)->needs(height_step)->excludes(intrinsics)->excludes(depth_scale);
  pixel->needs(heightmap);
  height_step->needs(heightmap);
  zero_unknown->needs(heightmap);
  cmd->add_option("--approach", o->approach,
                  "Approach axis: camera (+z), auto (normal of the dominant plane) or X,Y,Z")
      ->capture_default_str();
  cmd->add_option("--roi", o->roi, "Region of interest X0,Y0,Z0,X1,Y1,Z1: camera-frame box, metres")
      ->type_name("BOX");
  cmd->add_option("--background", o->background,
                  "Empty-bin capture of the same kind as the input (same camera)")
      ->type_name("FILE");
  cmd->add_option("--unknown", o->unknown,
                  "Cells without data: 'ceiling' (default: bounded by the sensor's line of sight "
                  "that grazes the occluding edge; small dropouts take their highest neighbour; "
                  "cells nothing bounds are obstacles; a --heightmap image is seen straight "
                  "down, without shadows: larger dropouts lie at its lowest known height), "
                  "'obstacle' (every unknown cell collides) "
                  "or 'free' (never collide; the final 3D check still uses every input point)")
      ->check(CLI::IsMember({"ceiling", "obstacle", "free"}))
      ->capture_default_str();
  cmd->add_option("--min-contact-mm2", o->min_contact_mm2,
                  "Contact test: at least this much material (top-view area, mm^2) above the "
                  "grasp level between the fingers; 0 = any contact (the paper's T > 0)")
      ->check(CLI::Range(0.0, 1e4))
      ->capture_default_str();
  cmd->add_option("--min-contact-ratio", o->min_contact_ratio,
                  "Contact test, optional second bar: the material also fills at least this "
                  "fraction of the gap between the fingers (0 = off; 0.5 keeps bulky parts only)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--sensor-origin", o->sensor_origin,
                  "Sensor position X,Y,Z in the cloud's frame, metres, for the shadow ceiling "
                  "(default: the PCD's VIEWPOINT, else 0,0,0: a cloud in its camera frame; "
                  "with --heightmap it replaces the straight-down view)")
      ->type_name("X,Y,Z");
  CLI::Option* container_opt =
      cmd->add_option(
             "--container", o->container,
             "Bins: 'auto' finds the support plane and, when walls rise around it, never "
             "grasps walls or rim (they stay obstacles); 'none' turns it off. --background "
             "and --mask take precedence. Default auto, none for --heightmap images (crops "
             "of a bin's inside)")
          ->check(CLI::IsMember({"auto", "none"}))
          ->capture_default_str();
  cmd->add_option("--camera-pose", o->camera_pose,
                  "Camera-to-robot-base pose (4x4 or 3x4 text matrix, metres, e.g. a capture "
                  "set's camera-N.pose.txt): grasps are reported in the base frame")
      ->type_name("FILE");
  cmd->add_option("--tcp-offset-mm", o->tcp_offset_mm,
                  "Tool-centre point this far back from the fingertip midpoint along the "
                  "approach (JSON tcp_position_m), mm")
      ->check(CLI::Range(0.0, 2000.0))
      ->capture_default_str();
  cmd->add_option("--pregrasp-mm", o->pregrasp_mm,
                  "Pre-grasp point this far back from the TCP along the approach (JSON "
                  "pregrasp_position_m), mm")
      ->check(CLI::Range(0.0, 2000.0))
      ->capture_default_str();
  cmd->add_option("--mask", o->mask,
                  "Object mask aligned with the depth image or organized cloud (PNG, non-zero = "
                  "object, like gqcnn's segmask_*.png): grasp centres must lie on it; everything "
                  "else is still an obstacle")
      ->type_name("FILE.png");
  cmd->add_option("--fill-holes", o->fill_holes, "Fill unknown holes up to ~2*PX cells wide")
      ->check(flagRange(limits::kFillHoles_px))
      ->capture_default_str();
  cmd->add_flag("--no-bank-cache", o->no_bank_cache,
                "Eigen methods: build the bank instead of reusing the cached one (the cache "
                "folder is $GRASPABILITY_CACHE_DIR, else $XDG_CACHE_HOME/graspability/banks, else "
                "~/.cache/graspability/banks; files are checksummed, a bad one is rebuilt)");
  cmd->add_option("--bank", o->bank,
                  "Eigen bank file for the eigen methods (see graspability bank); must match the "
                  "hand and --resolution-mm")
      ->type_name("FILE");
  cmd->add_option("--contribution-ratio", o->contribution_ratio,
                  "Eigen templates kept by cumulative contribution ratio (0, 1]")
      ->check(CLI::Range(1e-6, 1.0));
  cmd->add_option("--eigen-count", o->eigen_count,
                  "Eigen templates kept (instead of --contribution-ratio)")
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--fit-order", o->fit_order,
                  "Orders J,K of the continuous eigenfunction fit (eigen-fit)")
      ->type_name("J,K");
  cmd->add_flag("--refine,!--no-refine", o->refine,
                "Coarse-to-fine (default on): the grid (--width-step-mm/--angle-step-deg, "
                "10 mm/10 deg) finds the peaks, then the best 2 x --top are refined in (x, y, "
                "width, angle) down to --refine-width-mm/--refine-angle-deg on exact responses. "
                "--no-refine returns the grid's own peaks (the paper's search; use 5 mm/5 deg "
                "steps for its precision, at 1.1-2.0x the time on the bundled and PhoXi bins: "
                "bench --latency)");
  cmd->add_option("--refine-width-mm", o->refine_width_mm, "Final width step of --refine, mm")
      ->check(CLI::Range(0.01, 100.0))
      ->capture_default_str();
  cmd->add_option("--refine-angle-deg", o->refine_angle_deg,
                  "Final angle step of --refine, degrees")
      ->check(CLI::Range(0.01, 90.0))
      ->capture_default_str();
  cmd->add_option("--max-work", o->max_work,
                  "Work budget in cell-evaluations (states x levels x padded map cells): a search "
                  "estimated above it is refused before it starts (~1e8 per core-second)")
      ->check(flagRange(limits::kMaxWork))
      ->capture_default_str();
  cmd->add_option("--max-memory-mb", o->max_memory_mb,
                  "Memory budget of the search, MiB: fewer threads are started when they would "
                  "exceed it; a search that does not fit with one thread is refused")
      ->check(flagRange(limits::kMaxMemory_bytes, 1.0 / (1024.0 * 1024.0)))
      ->capture_default_str();
  cmd->add_option("--threads", o->threads, "Worker threads (0 = all cores)")
      ->check(flagRange(limits::kThreads))
      ->capture_default_str();
  cmd->footer(
      "Exit codes: 0 success (also when no grasp is found: a message on stderr and an empty "
      "\"grasps\" list in the JSON), 1 runtime error (missing or bad file, failed detection), "
      "2 usage error. Environment: GRASPABILITY_CACHE_DIR (the bank cache), "
      "GRASPABILITY_NO_HUGEPAGES=1 (do not back the heap with transparent huge pages; "
      "they make a fresh process ~20 % faster where the kernel allows them on request).");
  cmd->callback([o, resolution, depth_scale, container_opt, &global, times]() {
    o->resolution_given = resolution->count() > 0;
    o->depth_scale_given = depth_scale->count() > 0;
    o->container_given = container_opt->count() > 0;
    runDetect(*o, global, times);
  });
}

}  // namespace graspability::cli
