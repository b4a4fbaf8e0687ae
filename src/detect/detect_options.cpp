#include "detect/detect_options.h"

#include <cmath>
#include <locale>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace graspability {
namespace {

using detail::kPi;

constexpr double kMm = 1000.0;                    // metres to millimetres
constexpr double kDeg = 180.0 / kPi;              // radians to degrees
constexpr double kMiB = 1.0 / (1024.0 * 1024.0);  // bytes to MiB
constexpr double kMm2 = 1e6;                      // m^2 to mm^2

/// A library range (limits.h) in an option's unit.
constexpr ValueRange scaled(const ValueRange& r, double scale) {
  return ValueRange{r.min * scale, r.max * scale};
}

/// Builds one DetectOption.
class Def {
 public:
  Def(const char* flag, const char* keyword) {
    o_.flag = flag;
    o_.keyword = keyword;
  }
  Def& number(double DetectValues::*field, const char* unit, ValueRange range) {
    o_.type = OptionType::Number;
    o_.number = field;
    o_.unit = unit;
    o_.range = range;
    return *this;
  }
  Def& integer(int DetectValues::*field, ValueRange range) {
    o_.type = OptionType::Integer;
    o_.integer = field;
    o_.range = range;
    return *this;
  }
  Def& flag(bool DetectValues::*field) {
    o_.type = OptionType::Switch;
    o_.flag_field = field;
    return *this;
  }
  Def& choice(std::vector<std::string> names, void (*choose)(DetectValues&, const std::string&),
              std::string (*chosen)(const DetectValues&)) {
    o_.type = OptionType::Choice;
    o_.choices = std::move(names);
    o_.choose = choose;
    o_.chosen = chosen;
    return *this;
  }
  Def& text(const char* type_name, std::string DetectValues::*field = nullptr) {
    o_.type = OptionType::Text;
    o_.type_name = type_name;
    o_.text = field;
    return *this;
  }
  Def& object(const char* type_name, const char* default_text = "") {
    o_.type = OptionType::Object;
    o_.type_name = type_name;
    o_.default_text = default_text;
    return *this;
  }
  /// Named values an Object option takes besides its numbers (--approach camera).
  Def& named(std::vector<std::string> names) {
    o_.choices = std::move(names);
    return *this;
  }
  Def& help(const char* cli, const char* python = "") {
    o_.help = cli;
    o_.keyword_help = python;
    return *this;
  }
  Def& unset(double value) {
    o_.unset = value;
    o_.cli_shows_default = false;
    return *this;
  }
  Def& methods(OptionMethods m) {
    o_.methods = m;
    return *this;
  }
  Def& record(const char* key, double scale = 1.0, std::vector<std::string> choices = {}) {
    o_.record_key = key;
    o_.record_scale = scale;
    o_.record_choices = std::move(choices);
    return *this;
  }
  Def& resolved() {
    o_.record_resolved = true;
    return *this;
  }
  Def& library(std::vector<std::string> names) {
    o_.library_names = std::move(names);
    return *this;
  }
  operator DetectOption() const { return o_; }  // NOLINT(google-explicit-constructor)

 private:
  DetectOption o_;
};

const char* const kUnknownNames[] = {"ceiling", "obstacle", "free"};

std::vector<DetectOption> searchOptions() {
  using DV = DetectValues;
  namespace L = limits;
  return {
      Def("--hand", "")
          .text("FILE.yaml")
          .help("Hand file (YAML) or a shipped hand's name (parallel, parallel_wide, "
                "three_finger, fge_wire_bin, polygon_example); default: parallel hand, 10 mm "
                "fingers, 20 mm breadth, 20-60 mm opening, 30 mm insertion"),
      Def("--top", "top")
          .integer(&DV::top, L::kTopK)
          .help("Grasps reported at most", "grasps reported at most")
          .record("top_k"),
      Def("--method", "method")
          .choice(
              methodNames(), [](DV& v, const std::string& s) { v.method = methodFromString(s); },
              [](const DV& v) { return toString(v.method); })
          .help("Response engine: exact (box sums on turned masks for a parallel hand, a few "
                "lookups per cell; FFT for other hands), exact-fft (FFT of every template, "
                "Domae et al.), or an eigen-template engine",
                "'exact', 'exact-fft', 'eigen-grid', 'eigen-linear' or 'eigen-fit'")
          .record("method"),
      Def("--resolution-mm", "resolution_mm")
          .number(&DV::resolution_mm, "mm", scaled(L::kResolution_m, kMm))
          .help("Height-map cell size, mm (with --heightmap: --pixel-mm by default)",
                "height-map cell size, mm")
          .record("resolution_m", 1.0 / kMm)
          .library({"HeightMapParams::resolution_m", "setResolution"}),
      Def("--width-step-mm", "width_step_mm")
          .number(&DV::width_step_mm, "mm", scaled(L::kWidthStep_m, kMm))
          .help("Opening-width step, mm", "opening-width step of the grid, mm")
          .record("width_step_m", 1.0 / kMm),
      Def("--angle-step-deg", "angle_step_deg")
          .number(&DV::angle_step_deg, "degrees", scaled(L::kAngleStep_rad, kDeg))
          .help("Angle step, degrees", "angle step of the grid, degrees")
          .record("angle_step_deg"),
      Def("--level-step-mm", "level_step_mm")
          .number(&DV::level_step_mm, "mm", scaled(L::kLevelStep_m, kMm))
          .help("Step between grasp levels, mm", "step between grasp levels, mm")
          .record("level_step_m", 1.0 / kMm),
      Def("--max-levels", "max_levels")
          .integer(&DV::max_levels, L::kMaxLevels)
          .help("Levels searched at most", "levels searched at most")
          .record("max_levels"),
      Def("--nms-distance-mm", "nms_distance_mm")
          .number(&DV::nms_distance_mm, "mm", L::kNmsDistanceOption_mm)
          .help("Grasps whose centres are closer than this are the same grasp (the weaker is "
                "dropped); 0 = half the hand's smallest opening",
                "grasps closer than this are one grasp; 0 = half the smallest opening")
          .record("nms_distance_m", 1.0 / kMm)
          .resolved(),
  };
}

std::vector<DetectOption> inputOutputOptions() {
  using DV = DetectValues;
  namespace L = limits;
  return {
      Def("--json", "").text("FILE|-").help("Write the grasps as JSON to FILE ('-': stdout)"),
      Def("--camera-image", "")
          .text("FILE.png")
          .help("Write an overlay of the grasps on the input's own image (depth images, "
                "organized clouds, height-map images): the fingers as projected 3D boxes"),
      Def("--ply", "")
          .text("FILE.ply")
          .help("Write a PLY of the cloud and each grasp's fingers as rank-coloured boxes "
                "(MeshLab, CloudCompare; the cloud's frame)"),
      Def("--image", "").text("FILE.png").help("Write an overlay of the grasps on the height map"),
      Def("--intrinsics", "")
          .text("K|FILE")
          .help("Depth-image intrinsics: fx,fy,cx,cy (pixels) or a file (gqcnn .intr JSON, 3x3 "
                "matrix)"),
      Def("--depth-scale", "")
          .number(&DV::depth_scale, "metres per unit", L::kDepthScale_m_per_unit)
          .unset(0.0)
          .help("Metres per unit of integer depth images (default 0.001 = mm)"),
      Def("--heightmap", "")
          .flag(&DV::heightmap)
          .help("Input is a bin height-map image (brighter = higher), seen from above"),
      Def("--pixel-mm", "")
          .number(&DV::pixel_mm, "mm", L::kHeightMapPixel_mm)
          .unset(0.0)
          .help("Height-map image pixel size, mm"),
      Def("--height-step-mm", "")
          .number(&DV::height_step_mm, "mm", L::kHeightMapStep_mm)
          .unset(0.0)
          .help("Height of one grey level of the height-map image, mm"),
      Def("--zero-is-unknown", "")
          .flag(&DV::zero_is_unknown)
          .help("Height-map value 0 means no data (dropout)"),
  };
}

/// The named approach modes, in the order of the --approach option's names.
constexpr std::pair<const char*, ApproachMode> kApproachNames[] = {
    {"default", ApproachMode::ByView},
    {"camera", ApproachMode::Fixed},
    {"auto", ApproachMode::SupportPlane},
    {"gravity", ApproachMode::Gravity}};
constexpr const char* kApproachRecords[] = {"by_view", "fixed", "support_plane", "gravity"};

std::vector<DetectOption> sceneOptions() {
  using DV = DetectValues;
  namespace L = limits;
  return {Def("--approach", "approach")
              .object("TEXT", "default")
              .named({"default", "camera", "auto", "gravity"})
              .help("Approach axis: 'default' (the support's normal when the view is oblique, more "
                    "than 20 deg from the camera axis; the world's down with --camera-pose; else "
                    "the camera axis; -v and the JSON say which was taken and why), 'camera' (+z), "
                    "'auto' (normal of the dominant plane), 'gravity' (the world's down, needs "
                    "--camera-pose) or X,Y,Z",
                    "'default' (the support's normal for an oblique view, the world's down with "
                    "camera_pose, else +z), 'camera' (+z), 'auto' (normal of the dominant plane), "
                    "'gravity' (the world's down, needs camera_pose) or an (x, y, z) axis")
              .record("approach_mode", 1.0,
                      {kApproachRecords[0], kApproachRecords[1], kApproachRecords[2],
                       kApproachRecords[3]}),
          Def("--unknown", "unknown")
              .choice(
                  {kUnknownNames[0], kUnknownNames[1], kUnknownNames[2]},
                  [](DV& v, const std::string& s) {
                    v.unknown = s == "ceiling"    ? UnknownCells::ShadowCeiling
                                : s == "obstacle" ? UnknownCells::Obstacle
                                                  : UnknownCells::Free;
                  },
                  [](const DV& v) {
                    return std::string(v.unknown == UnknownCells::ShadowCeiling ? kUnknownNames[0]
                                       : v.unknown == UnknownCells::Obstacle    ? kUnknownNames[1]
                                                                                : kUnknownNames[2]);
                  })
              .help("Cells without data: 'ceiling' (default: bounded by the sensor's line of sight "
                    "that grazes the occluding edge; small dropouts take their highest neighbour; "
                    "cells nothing bounds are obstacles; a --heightmap image is seen straight "
                    "down, without shadows: larger dropouts lie at its lowest known height), "
                    "'obstacle' (every unknown cell collides) "
                    "or 'free' (never collide; the final 3D check still uses every input point)",
                    "cells without data: 'ceiling', 'obstacle' or 'free'")
              .record("unknown_cells", 1.0, {"shadow_ceiling", "obstacle", "free"}),
          Def("--container", "container")
              .choice(
                  {"auto", "none"}, [](DV& v, const std::string& s) { v.container = s == "auto"; },
                  [](const DV& v) { return std::string(v.container ? "auto" : "none"); })
              .help("Bins: 'auto' finds the support plane and, when walls rise around it, never "
                    "grasps walls or rim (they stay obstacles); 'none' turns it off. --background "
                    "and --mask take precedence. Default auto, none for --heightmap images (crops "
                    "of a bin's inside)",
                    "'auto' (find the bin, never grasp its walls) or 'none'")
              .record("container_mode"),
          Def("--workspace", "workspace")
              .choice(
                  {"auto", "none"}, [](DV& v, const std::string& s) { v.workspace = s == "auto"; },
                  [](const DV& v) { return std::string(v.workspace ? "auto" : "none"); })
              .help("Workspace: 'auto' grasps only above the support, inside its extent (a bin's "
                    "floor, a table's top), and never a body entering the view from the image "
                    "border and rising towards it (a robot arm, the gripper's own fingers); all of "
                    "it stays an obstacle. 'none' turns it off. --background and --mask take "
                    "precedence. Default auto, none for --heightmap images",
                    "'auto' (grasp above the support only, never bodies entering the view) or "
                    "'none'")
              .record("workspace_mode")};
}

/// The sensor and the contact test.
std::vector<DetectOption> sensorContactOptions() {
  using DV = DetectValues;
  namespace L = limits;
  return {
      Def("--sensor-origin", "sensor_origin")
          .object("X,Y,Z")
          .help("Sensor position X,Y,Z in the cloud's frame, metres, for the shadow ceiling "
                "(default: the PCD's VIEWPOINT, else 0,0,0: a cloud in its camera frame; "
                "with --heightmap it replaces the straight-down view)",
                "sensor position (x, y, z) in the cloud's frame, metres, for the shadow ceiling"),
      Def("--min-contact-mm2", "min_contact_mm2")
          .number(&DV::min_contact_mm2, "mm^2", scaled(L::kMinContactArea_m2, kMm2))
          .help("Contact test: at least this much material (top-view area, mm^2) above the "
                "grasp level between the fingers; 0 = any contact (the paper's T > 0)",
                "contact test: material between the fingers, mm^2")
          .record("min_contact_area_m2", 1.0 / kMm2)
          .library({"SearchParams::min_contact_area_m2", "min_contact_area_m2"}),
      Def("--min-contact-ratio", "min_contact_ratio")
          .number(&DV::min_contact_ratio, "", L::kMinContactRatio)
          .help("Contact test, optional second bar: the material also fills at least this "
                "fraction of the gap between the fingers (0 = off; 0.5 keeps bulky parts only)",
                "contact test: fraction of the gap filled, 0 = off")
          .record("min_contact_ratio"),
      Def("--fill-holes", "fill_holes")
          .integer(&DV::fill_holes, L::kFillHoles_px)
          .help("Fill unknown holes up to ~2*PX cells wide",
                "fill unknown holes up to ~2*N cells wide")
          .library({"setFillHoles"}),
      Def("--refine,!--no-refine", "refine")
          .flag(&DV::refine)
          .help("Coarse-to-fine (default on): the grid (--width-step-mm/--angle-step-deg, "
                "10 mm/10 deg) finds the peaks, then the best 2 x --top are refined in (x, y, "
                "width, angle) down to --refine-width-mm/--refine-angle-deg on exact responses. "
                "--no-refine returns the grid's own peaks (the paper's search; use 5 mm/5 deg "
                "steps for its precision, at 1.1-2.0x the time on the bundled and PhoXi bins: "
                "bench --latency)",
                "coarse-to-fine refinement of the best 2 x top grasps")
          .record("refine"),
      Def("--refine-width-mm", "refine_width_mm")
          .number(&DV::refine_width_mm, "mm", L::kRefineWidthStep_mm)
          .help("Final width step of --refine, mm", "final width step of refine, mm")
          .record("refine_width_step_m", 1.0 / kMm),
      Def("--refine-angle-deg", "refine_angle_deg")
          .number(&DV::refine_angle_deg, "degrees", L::kRefineAngleStep_deg)
          .help("Final angle step of --refine, degrees", "final angle step of refine, degrees")
          .record("refine_angle_step_rad", 1.0 / kDeg),
      Def("--threads", "threads")
          .integer(&DV::threads, L::kThreads)
          .help("Worker threads (0 = all cores)", "worker threads, 0 = all cores")
          .record("threads")
          .resolved()
          .library({"SearchParams::threads", "RefineParams::threads"}),
      Def("--max-work", "max_work")
          .number(&DV::max_work, "", L::kMaxWork)
          .help("Work budget in cell-evaluations (states x levels x padded map cells): a search "
                "estimated above it is refused before it starts (~1e8 per core-second)",
                "work budget, cell-evaluations")
          .library({"setMaxWork"}),
      Def("--max-memory-mb", "max_memory_mb")
          .number(&DV::max_memory_mb, "MiB", scaled(L::kMaxMemory_bytes, kMiB))
          .help("Memory budget of the search, MiB: fewer threads are started when they would "
                "exceed it; a search that does not fit with one thread is refused",
                "memory budget of the search, MiB")
          .library({"setMaxMemory"}),
  };
}

std::vector<DetectOption> eigenOptions() {
  using DV = DetectValues;
  namespace L = limits;
  return {
      Def("--no-bank-cache", "")
          .flag(&DV::no_bank_cache)
          .help("Eigen methods: build the bank instead of reusing the cached one (the cache "
                "folder is $GRASPABILITY_CACHE_DIR, else $XDG_CACHE_HOME/graspability/banks, "
                "else ~/.cache/graspability/banks; files are checksummed, a bad one is "
                "rebuilt)"),
      Def("--bank", "bank")
          .text("FILE", &DV::bank)
          .methods(OptionMethods::Eigen)
          .help("Eigen bank file for the eigen methods (see graspability bank); must match the "
                "hand and --resolution-mm",
                "eigen bank file for the eigen methods"),
      Def("--contribution-ratio", "contribution_ratio")
          .number(&DV::contribution_ratio, "", L::kContributionRatio)
          .unset(0.0)
          .methods(OptionMethods::Eigen)
          .help("Eigen templates kept by cumulative contribution ratio (0, 1]",
                "eigen templates kept by cumulative contribution ratio (0, 1]"),
      Def("--eigen-count", "eigen_count")
          .integer(&DV::eigen_count, L::kEigenCount)
          .unset(0.0)
          .methods(OptionMethods::Eigen)
          .help("Eigen templates kept (instead of --contribution-ratio)",
                "eigen templates kept, instead of contribution_ratio"),
      Def("--fit-order", "fit_order")
          .object("J,K")
          .methods(OptionMethods::EigenFit)
          .help("Orders J,K of the continuous eigenfunction fit (eigen-fit)",
                "orders (J, K) of the eigen-fit model"),
  };
}

std::vector<DetectOption> frameOptions() {
  using DV = DetectValues;
  namespace L = limits;
  return {
      Def("--roi", "roi")
          .object("BOX")
          .help("Region of interest X0,Y0,Z0,X1,Y1,Z1: camera-frame box, metres",
                "region of interest (x0, y0, z0, x1, y1, z1): camera-frame box, metres"),
      Def("--mask", "mask")
          .object("FILE.png")
          .help("Object mask aligned with the depth image or organized cloud (PNG, non-zero = "
                "object, like gqcnn's segmask_*.png): grasp centres must lie on it; everything "
                "else is still an obstacle",
                "object mask (H, W) aligned with the organized input (non-zero = object) or a "
                "PNG file"),
      Def("--background", "background")
          .object("FILE")
          .help("Empty-bin capture of the same kind as the input (same camera)",
                "empty-bin capture of the same kind as the input"),
      Def("--camera-pose", "camera_pose")
          .object("FILE")
          .help("Camera-to-robot-base pose (4x4 or 3x4 text matrix, metres, e.g. a capture "
                "set's camera-N.pose.txt): grasps are reported in the base frame",
                "camera-to-robot-base pose: 4x4 (or 3x4) array or text file, metres; grasps are "
                "then in the base frame"),
      Def("--tcp-offset-mm", "tcp_offset_mm")
          .number(&DV::tcp_offset_mm, "mm", L::kTcpOffset_mm)
          .help("Tool-centre point this far back from the fingertip midpoint along the "
                "approach (JSON tcp_position_m), mm",
                "tool-centre point this far back from the fingertip midpoint, mm"),
      Def("--pregrasp-mm", "pregrasp_mm")
          .number(&DV::pregrasp_mm, "mm", L::kPregrasp_mm)
          .help("Pre-grasp point this far back from the TCP along the approach (JSON "
                "pregrasp_position_m), mm",
                "pre-grasp point this far back from the TCP, mm"),
  };
}

}  // namespace

bool approachModeNamed(const std::string& name, ApproachMode& mode) {
  for (const auto& [text, m] : kApproachNames) {
    if (name != text) continue;
    mode = m;
    return true;
  }
  return false;
}

std::string approachModeRecord(ApproachMode mode) {
  for (std::size_t i = 0; i < std::size(kApproachNames); ++i)
    if (kApproachNames[i].second == mode) return kApproachRecords[i];
  return "fixed";
}

std::string optionNumber(double v) {
  std::ostringstream os;  // as CLI11 shows a default: precision 6, "%g"
  os.imbue(std::locale::classic());
  os << v;
  return os.str();
}

std::string DetectOption::flagName() const { return flag.substr(0, flag.find(',')); }

std::string DetectOption::flagText() const {
  std::string out;
  std::size_t start = 0;
  while (start <= flag.size()) {
    std::size_t end = flag.find(',', start);
    if (end == std::string::npos) end = flag.size();
    std::string name = flag.substr(start, end - start);
    if (!name.empty() && name[0] == '!') name.erase(0, 1);
    out += (out.empty() ? "" : " / ") + name;
    start = end + 1;
  }
  return out;
}

std::string DetectOption::defaultText() const {
  const DetectValues d;
  switch (type) {
    case OptionType::Number:
      return given(d) || std::isnan(unset) ? optionNumber(d.*number) : "";
    case OptionType::Integer:
      return given(d) || std::isnan(unset) ? std::to_string(d.*integer) : "";
    case OptionType::Switch:
      return d.*flag_field ? "true" : "false";
    case OptionType::Choice:
      return chosen(d);
    case OptionType::Text:
      return text ? d.*text : "";
    case OptionType::Object:
      return default_text;
  }
  return "";
}

bool DetectOption::given(const DetectValues& v) const {
  switch (type) {
    case OptionType::Number:
      return !std::isnan(unset) && v.*number != unset;
    case OptionType::Integer:
      return !std::isnan(unset) && v.*integer != unset;
    case OptionType::Text:
      return text && !(v.*text).empty();
    default:
      return false;
  }
}

const std::vector<DetectOption>& detectOptions() {
  static const std::vector<DetectOption> table = [] {
    std::vector<DetectOption> t;
    for (auto part : {searchOptions, inputOutputOptions, sceneOptions, sensorContactOptions,
                      eigenOptions, frameOptions}) {
      for (DetectOption& o : part()) t.push_back(std::move(o));
    }
    return t;
  }();
  return table;
}

const DetectOption& detectOption(const std::string& name) {
  for (const DetectOption& o : detectOptions()) {
    if (name == o.flagName() || (!o.keyword.empty() && name == o.keyword)) return o;
  }
  throw std::out_of_range("graspability: no detect option '" + name + "'");
}

const DetectOption* firstMisplacedOption(Method method, const std::vector<std::string>& given) {
  for (const DetectOption& o : detectOptions()) {
    const bool applies = o.methods == OptionMethods::All ||
                         (o.methods == OptionMethods::Eigen && isEigenMethod(method)) ||
                         (o.methods == OptionMethods::EigenFit && method == Method::EigenFit);
    if (applies) continue;
    for (const std::string& name : given) {
      if (name == o.flagName() || name == o.keyword) return &o;
    }
  }
  return nullptr;
}

}  // namespace graspability
