/// @file estimation_core.cpp
/// @brief EstimationCore (estimation_core.h): the settings and results of
///        GraspabilityEstimation, and the stages after the point extraction:
///        buildScene(), the work budget, runPipeline() and the diagnosis.

#include <graspability/estimation_core.h>

#include <graspability/scene/container.h>
#include <graspability/scene/height_map.h>
#include <graspability/scene/map_coverage.h>
#include <graspability/limits.h>
#include "pipeline.h"
#include "ranking/grasp_verifier.h"
#include <graspability/scene/scene.h>
#include <graspability/scene/workspace.h>
#include "search/work_budget.h"

#include "estimation_checks.h"

#include <pcl/console/print.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <utility>

namespace graspability {
namespace detail {

/// What the setters set.
struct EstimationSettings {
  HandModel hand = defaultParallelHand();
  /// The scene stage's parameters (its `threads` follows search.threads).
  SceneParams scene;
  SearchParams search;
  RankingParams ranking;
  Method method = Method::Exact;
  EigenEngineOptions eigen;
  bool refine = PipelineParams{}.refine;
  RefineParams refine_params;
  bool verify_collisions = true;
  std::optional<Eigen::Vector3d> sensor_origin_m;  ///< setSensorOrigin(); none: the cloud's
  std::optional<Eigen::Isometry3d> sensor_pose;
  ProgressCallback progress;
  double max_work = kDefaultMaxWork;
  double max_memory_bytes = kDefaultMaxMemory_bytes;
  bool print_errors = true;  ///< setPrintErrors()
};

/// What the last compute() found.
struct EstimationResults {
  HeightMap height_map;
  ApproachChoice approach;
  ContainerInfo container;
  MapCoverage coverage;
  WorkEstimate work_estimate;
  std::map<std::string, double> stage_times;
  int rejected = 0;
  std::string diagnosis;
  std::string error;
};

struct EstimationState {
  EstimationSettings settings;
  EngineCache engines;  ///< the engine of the last compute(), reused while the settings allow
  EstimationResults results;
};

void EstimationStateDeleter::operator()(EstimationState* state) const { delete state; }

}  // namespace detail

namespace {

/// How to raise the work budget, named in the refusal message.
constexpr const char* kBudgetKnobs =
    "setMaxWork() / setMaxMemory() (CLI: --max-work, --max-memory-mb)";

/// The pipeline's parameters for the estimator's settings and the budgeted search.
PipelineParams pipelineParams(const detail::EstimationSettings& s, const SearchParams& search,
                              const GraspVerifier* verifier) {
  PipelineParams params;
  params.search = search;
  // Unknown cells: the shadow ceiling (outside the map: obstacle), or the explicit rule.
  params.search.unknown_is_obstacle = s.scene.unknown != UnknownCells::Free;
  params.ranking = s.ranking;
  params.method = s.method;
  params.eigen = s.eigen;
  params.refine = s.refine;
  params.refine_params = s.refine_params;
  params.verifier = verifier;
  params.progress = s.progress;
  return params;
}

}  // namespace

EstimationCore::EstimationCore() : state_(new detail::EstimationState) {}
EstimationCore::~EstimationCore() = default;

void EstimationCore::setHand(const HandModel& hand) {
  state_->settings.hand = hand;
  state_->engines.clear();
}
const HandModel& EstimationCore::getHand() const { return state_->settings.hand; }

void EstimationCore::setResolution(double resolution_m) {
  if (!limits::kResolution_m.contains(resolution_m))
    detail::throwSetterError("setResolution",
                             "resolution " + std::to_string(resolution_m) +
                                 " m per cell is outside [0.0002, 0.05] m (0.2–50 mm)");
  state_->settings.scene.map.resolution_m = resolution_m;
}
double EstimationCore::getResolution() const { return state_->settings.scene.map.resolution_m; }

void EstimationCore::setApproachAxis(const Eigen::Vector3d& approach) {
  if (!approach.allFinite() || approach.norm() < 1e-9)
    detail::throwSetterError("setApproachAxis", "approach axis must be a finite non-zero vector");
  state_->settings.scene.map.approach = approach.normalized();
}
Eigen::Vector3d EstimationCore::getApproachAxis() const {
  return state_->settings.scene.map.approach;
}
void EstimationCore::setApproachMode(ApproachMode mode) {
  state_->settings.scene.approach_mode = mode;
}
ApproachMode EstimationCore::getApproachMode() const {
  return state_->settings.scene.approach_mode;
}

void EstimationCore::setFillHoles(int max_hole_px) {
  if (!limits::kFillHoles_px.contains(max_hole_px))
    detail::throwSetterError(
        "setFillHoles", "hole filling passes " + std::to_string(max_hole_px) + " outside [0, 50]");
  state_->settings.scene.map.fill_holes_px = max_hole_px;
}
int EstimationCore::getFillHoles() const { return state_->settings.scene.map.fill_holes_px; }

void EstimationCore::setSearchParams(const SearchParams& params) {
  detail::checkSearchParams(params, "setSearchParams");
  state_->settings.search = params;
}
const SearchParams& EstimationCore::getSearchParams() const { return state_->settings.search; }

void EstimationCore::setRankingParams(const RankingParams& params) {
  detail::checkRankingParams(params, "setRankingParams");
  state_->settings.ranking = params;
}
const RankingParams& EstimationCore::getRankingParams() const { return state_->settings.ranking; }

void EstimationCore::setMethod(Method method, const EigenEngineOptions& eigen) {
  state_->settings.method = method;
  state_->settings.eigen = eigen;
  state_->engines.clear();
}
Method EstimationCore::getMethod() const { return state_->settings.method; }
const EigenEngineOptions& EstimationCore::getEigenOptions() const { return state_->settings.eigen; }

void EstimationCore::setRefine(bool refine, const RefineParams& params) {
  state_->settings.refine = refine;
  state_->settings.refine_params = params;
}
bool EstimationCore::getRefine() const { return state_->settings.refine; }
const RefineParams& EstimationCore::getRefineParams() const {
  return state_->settings.refine_params;
}

void EstimationCore::setUnknownCells(UnknownCells mode) { state_->settings.scene.unknown = mode; }
UnknownCells EstimationCore::getUnknownCells() const { return state_->settings.scene.unknown; }

void EstimationCore::setSensorOrigin(const Eigen::Vector3d& origin_m) {
  if (!origin_m.allFinite())
    detail::throwSetterError("setSensorOrigin", "sensor origin must be finite (metres)");
  state_->settings.sensor_origin_m = origin_m;
}
void EstimationCore::clearSensorOrigin() { state_->settings.sensor_origin_m.reset(); }
void EstimationCore::setSensorView(SensorView view) { state_->settings.scene.view = view; }
SensorView EstimationCore::getSensorView() const { return state_->settings.scene.view; }

void EstimationCore::setSensorPose(const Eigen::Isometry3d& base_from_camera) {
  const std::string problem = rigidTransformProblem(base_from_camera.matrix());
  if (!problem.empty()) {
    detail::throwSetterError("setSensorPose",
                             "the camera pose must be a rigid transform in metres: " + problem);
  }
  state_->settings.sensor_pose = base_from_camera;
}
void EstimationCore::clearSensorPose() { state_->settings.sensor_pose.reset(); }

void EstimationCore::setWorkspaceParams(const WorkspaceParams& params) {
  if (const std::string problem = workspaceParamsProblem(params); !problem.empty())
    detail::throwSetterError("setWorkspaceParams", problem);
  state_->settings.scene.workspace = params;
}
const WorkspaceParams& EstimationCore::getWorkspaceParams() const {
  return state_->settings.scene.workspace;
}
const std::optional<Eigen::Isometry3d>& EstimationCore::getSensorPose() const {
  return state_->settings.sensor_pose;
}

void EstimationCore::setContainerMode(ContainerMode mode) {
  state_->settings.scene.container = mode;
}
ContainerMode EstimationCore::getContainerMode() const { return state_->settings.scene.container; }

void EstimationCore::setVerifyCollisions(bool verify) {
  state_->settings.verify_collisions = verify;
}
bool EstimationCore::getVerifyCollisions() const { return state_->settings.verify_collisions; }

void EstimationCore::setPrintErrors(bool print) { state_->settings.print_errors = print; }
bool EstimationCore::getPrintErrors() const { return state_->settings.print_errors; }

void EstimationCore::setProgressCallback(ProgressCallback progress) {
  state_->settings.progress = std::move(progress);
}

void EstimationCore::setMaxWork(double max_cell_evaluations) {
  if (!limits::kMaxWork.contains(max_cell_evaluations))
    detail::throwSetterError("setMaxWork",
                             "work budget " + std::to_string(max_cell_evaluations) +
                                 " cell-evaluations must be >= 1 (infinity: no limit)");
  state_->settings.max_work = max_cell_evaluations;
}
double EstimationCore::getMaxWork() const { return state_->settings.max_work; }

void EstimationCore::setMaxMemory(double max_bytes) {
  if (!limits::kMaxMemory_bytes.contains(max_bytes))
    detail::throwSetterError("setMaxMemory", "memory budget " + std::to_string(max_bytes) +
                                                 " bytes must be >= 1 (infinity: no limit)");
  state_->settings.max_memory_bytes = max_bytes;
}
double EstimationCore::getMaxMemory() const { return state_->settings.max_memory_bytes; }

void EstimationCore::setBackgroundTolerance(double tolerance_m) {
  if (!limits::kBackgroundTolerance_m.contains(tolerance_m))
    detail::throwSetterError(
        "setBackgroundCloud",
        "background tolerance " + std::to_string(tolerance_m) + " m outside [0, 0.1] m");
  state_->settings.scene.background_tolerance_m = tolerance_m;
}

const HeightMap& EstimationCore::getHeightMap() const { return state_->results.height_map; }
Eigen::Vector3d EstimationCore::getUsedApproachAxis() const {
  const HeightMap& map = state_->results.height_map;
  return map.empty() ? state_->settings.scene.map.approach : map.frame.approach;
}
const ApproachChoice& EstimationCore::getApproachChoice() const { return state_->results.approach; }
const ContainerInfo& EstimationCore::getContainer() const { return state_->results.container; }
const std::map<std::string, double>& EstimationCore::getStageTimes() const {
  return state_->results.stage_times;
}
const std::string& EstimationCore::getDiagnosis() const { return state_->results.diagnosis; }
const std::string& EstimationCore::getError() const { return state_->results.error; }
int EstimationCore::getRejectedCount() const { return state_->results.rejected; }
const WorkEstimate& EstimationCore::getWorkEstimate() const {
  return state_->results.work_estimate;
}
const MapCoverage& EstimationCore::getMapCoverage() const { return state_->results.coverage; }

void EstimationCore::resetResults() { state_->results = detail::EstimationResults(); }

void EstimationCore::fail(const std::string& message) {
  state_->results.error = message;
  if (!state_->settings.print_errors) return;
  PCL_ERROR("[graspability::GraspabilityEstimation::compute] %s\n", message.c_str());
}

EstimationCore::PointsCheck EstimationCore::checkPoints(const std::vector<Eigen::Vector3f>& points,
                                                        bool in_roi) {
  detail::SceneBounds bounds;
  for (const Eigen::Vector3f& p : points) bounds.add(p.x(), p.y(), p.z());
  if (bounds.points == 0) {
    PCL_WARN(
        "[graspability::GraspabilityEstimation::compute] The input has no usable point%s "
        "(finite, every coordinate within 1e6 m); no grasp.\n",
        in_roi ? " in the region of interest" : "");
    return PointsCheck::Empty;
  }
  const std::string scale_problem =
      detail::checkSceneScale(bounds, state_->settings.hand, state_->settings.scene.map);
  if (!scale_problem.empty()) {
    fail(scale_problem);
    return PointsCheck::Refused;
  }
  return PointsCheck::Ok;
}

Eigen::Vector3d EstimationCore::sensorOriginFor(const Eigen::Vector4f& cloud_origin) const {
  if (state_->settings.sensor_origin_m) return *state_->settings.sensor_origin_m;
  const Eigen::Vector3d origin(cloud_origin[0], cloud_origin[1], cloud_origin[2]);
  return origin.allFinite() ? origin : Eigen::Vector3d::Zero();
}

bool EstimationCore::detect(const SceneInput& input,
                            pcl::PointCloud<pcl::PointXYZ>::ConstPtr all_points,
                            std::vector<Grasp>& grasps) {
  const detail::EstimationSettings& s = state_->settings;
  detail::EstimationResults& r = state_->results;
  SceneParams scene_params = s.scene;
  scene_params.threads = s.search.threads;
  // The world's down (base −z, the robot frame's convention) seen from the camera.
  if (s.sensor_pose) scene_params.down_camera = -(s.sensor_pose->linear().transpose().col(2));
  Scene scene = buildScene(input, scene_params);
  r.approach = scene.approach;
  r.stage_times["approach"] += scene.times.approach_s;
  r.stage_times["height_map"] += scene.times.height_map_s;
  r.stage_times["container"] += scene.times.container_s;
  r.height_map = std::move(scene.map);
  r.container = std::move(scene.container);
  r.coverage = scene.coverage;  // point spacing vs cells: warn on many 1-cell gaps
  if (const std::string gaps = sparseMapWarning(r.coverage, s.scene.map.resolution_m);
      !gaps.empty())
    PCL_WARN("[graspability::GraspabilityEstimation::compute] %s.\n", gaps.c_str());
  if (r.container.workspace_found && r.container.raised_cells == 0) {
    // An empty bin or table: weak grasps on the support's ripple are no answer.
    std::ostringstream d;
    d.setf(std::ios::fixed);
    d.precision(1);
    d << "nothing above the support: no body of " << s.scene.workspace.min_body_area_m2 * 1e6
      << " mm² or more that may be grasped rises " << s.scene.workspace.min_part_height_m * 1000.0
      << " mm above it";
    if (r.container.intruders > 0)
      d << " (" << r.container.intruders << (r.container.intruders == 1 ? " body" : " bodies")
        << " entering the view from the image border excluded: WorkspaceParams, --workspace "
           "none)";
    r.diagnosis = d.str();
    PCL_WARN("[graspability::GraspabilityEstimation::compute] No grasp: %s.\n",
             r.diagnosis.c_str());
    return true;
  }
  // Work and memory estimated before any engine or search: refused above the budget
  // (the thread count is lowered to what the memory budget allows).
  const SearchParams search =
      budgetedSearchParams(r.height_map, s.hand, s.search, s.max_work, s.max_memory_bytes,
                           kBudgetKnobs, &r.work_estimate);
  std::unique_ptr<GraspVerifier> verifier;
  if (all_points) verifier = std::make_unique<GraspVerifier>(all_points, nullptr, s.hand);
  const PipelineParams params = pipelineParams(s, search, verifier.get());
  const PipelineResult result = runPipeline(r.height_map, s.hand, params, state_->engines);
  r.stage_times["engine_setup"] += result.times.engine_setup_s;
  r.stage_times["evaluate"] += result.times.evaluate_s;
  if (result.refined) r.stage_times["refine"] += result.times.refine_s;
  r.stage_times["rank_verify"] += result.times.rank_verify_s;
  grasps = result.grasps;
  if (s.sensor_pose) {
    for (Grasp& g : grasps) g = transformGrasp(g, *s.sensor_pose);
  }
  r.rejected = result.rejected;
  if (grasps.empty()) {
    detail::NoGraspReport report;
    report.search = result.stats;
    report.candidates = result.candidates;
    report.dropped_grip = result.dropped_grip;
    report.dropped_centre = result.dropped_centre;
    report.rejected_3d = r.rejected;
    const HeightMap& map = r.height_map;
    report.unknown_fraction = 1.0 - static_cast<double>(map.knownCells()) /
                                        std::max(1.0, static_cast<double>(map.rows()) * map.cols());
    report.fixed_approach = s.scene.approach_mode == ApproachMode::Fixed;
    r.diagnosis =
        detail::diagnoseNoGrasp(report, map, r.container, s.hand, params.search, s.scene.unknown);
    PCL_WARN("[graspability::GraspabilityEstimation::compute] No collision-free grasp found: %s\n",
             r.diagnosis.c_str());
  }
  return true;
}

}  // namespace graspability
