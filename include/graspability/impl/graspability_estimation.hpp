#pragma once
/// @file impl/graspability_estimation.hpp
/// @brief Template definitions of GraspabilityEstimation<PointT>.

#include <graspability/detail/points.h>
#include <graspability/graspability_estimation.h>
#include <graspability/height_map/map_coverage.h>
#include <graspability/limits.h>
#include <graspability/pipeline.h>
#include <graspability/ranking/grasp_verifier.h>
#include <graspability/search/work_budget.h>

#include <pcl/common/io.h>
#include <pcl/console/print.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace graspability {

namespace detail {
/// Throws std::invalid_argument "[graspability::GraspabilityEstimation::<setter>] <what>".
[[noreturn]] void throwSetterError(const char* setter, const std::string& what);
/// Validates every field of SearchParams (validateSearchParams() of the
/// evaluator, plus upper caps) / RankingParams; names the field on error.
void checkSearchParams(const SearchParams& params, const char* setter);
void checkRankingParams(const RankingParams& params, const char* setter);

/// Axis-aligned bounding box (camera frame, metres) of the points the height
/// map will use: finite and within the projection's garbage limit (1e6 m).
struct SceneBounds {
  Eigen::Vector3d min_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d max_m = -min_m;
  std::size_t points = 0;  ///< usable points counted
  /// Counts the point if it is usable; returns whether it was.
  bool add(double x, double y, double z);
};
/// Refuses clouds whose scale does not fit metres: "" if plausible, else the
/// reason (the cloud is most likely in millimetres: scale by 0.001). See the
/// definition for the two rules.
/// Counts of one compute() for the diagnosis when no grasp is found.
struct NoGraspReport {
  EvaluationStats search;
  std::size_t candidates = 0;      ///< peaks of the search (after refinement)
  std::size_t dropped_grip = 0;    ///< fingers would not reach the minimum grip depth
  std::size_t dropped_centre = 0;  ///< centre off the mask / on a container wall
  int rejected_3d = 0;             ///< removed by the 3D check
  double unknown_fraction = 0;     ///< unknown cells / all cells of the map
  bool fixed_approach = true;      ///< approach given (not the support normal)
};
/// One paragraph: which stage removed the candidates and the likely fix.
std::string diagnoseNoGrasp(const NoGraspReport& report, const HeightMap& map,
                            const ContainerInfo& container, const HandModel& hand,
                            const SearchParams& params, UnknownCells unknown);
std::string checkSceneScale(const SceneBounds& bounds, const HandModel& hand,
                            const HeightMapParams& params);
}  // namespace detail

/// How to raise the work budget, named in the refusal message.
constexpr const char* kBudgetKnobs =
    "setMaxWork() / setMaxMemory() (CLI: --max-work, --max-memory-mb)";

template <typename PointT>
GraspabilityEstimation<PointT>::GraspabilityEstimation() : hand_(defaultParallelHand()) {}

template <typename PointT>
void GraspabilityEstimation<PointT>::setMaxWork(double max_cell_evaluations) {
  if (!limits::kMaxWork.contains(max_cell_evaluations))
    detail::throwSetterError("setMaxWork",
                             "work budget " + std::to_string(max_cell_evaluations) +
                                 " cell-evaluations must be >= 1 (infinity: no limit)");
  max_work_ = max_cell_evaluations;
}

template <typename PointT>
void GraspabilityEstimation<PointT>::setMaxMemory(double max_bytes) {
  if (!limits::kMaxMemory_bytes.contains(max_bytes))
    detail::throwSetterError("setMaxMemory", "memory budget " + std::to_string(max_bytes) +
                                                 " bytes must be >= 1 (infinity: no limit)");
  max_memory_bytes_ = max_bytes;
}

template <typename PointT>
GraspabilityEstimation<PointT>::~GraspabilityEstimation() = default;

template <typename PointT>
void GraspabilityEstimation<PointT>::setResolution(double resolution_m) {
  if (!limits::kResolution_m.contains(resolution_m))
    detail::throwSetterError("setResolution",
                             "resolution " + std::to_string(resolution_m) +
                                 " m per cell is outside [0.0002, 0.05] m (0.2–50 mm)");
  map_params_.resolution_m = resolution_m;
}

template <typename PointT>
void GraspabilityEstimation<PointT>::setApproachAxis(const Eigen::Vector3d& approach) {
  if (!approach.allFinite() || approach.norm() < 1e-9)
    detail::throwSetterError("setApproachAxis", "approach axis must be a finite non-zero vector");
  map_params_.approach = approach.normalized();
}

template <typename PointT>
void GraspabilityEstimation<PointT>::setFillHoles(int max_hole_px) {
  if (!limits::kFillHoles_px.contains(max_hole_px))
    detail::throwSetterError(
        "setFillHoles", "hole filling passes " + std::to_string(max_hole_px) + " outside [0, 50]");
  map_params_.fill_holes_px = max_hole_px;
}

template <typename PointT>
void GraspabilityEstimation<PointT>::setSearchParams(const SearchParams& params) {
  detail::checkSearchParams(params, "setSearchParams");
  search_params_ = params;
}

template <typename PointT>
void GraspabilityEstimation<PointT>::setRankingParams(const RankingParams& params) {
  detail::checkRankingParams(params, "setRankingParams");
  ranking_params_ = params;
}

template <typename PointT>
void GraspabilityEstimation<PointT>::setMethod(Method method, const EigenEngineOptions& eigen) {
  method_ = method;
  eigen_options_ = eigen;
  engines_.clear();
}

template <typename PointT>
void GraspabilityEstimation<PointT>::setSensorPose(const Eigen::Isometry3d& base_from_camera) {
  const std::string problem = rigidTransformProblem(base_from_camera.matrix());
  if (!problem.empty()) {
    detail::throwSetterError("setSensorPose",
                             "the camera pose must be a rigid transform in metres: " + problem);
  }
  sensor_pose_ = base_from_camera;
}

template <typename PointT>
void GraspabilityEstimation<PointT>::setSensorOrigin(const Eigen::Vector3d& origin_m) {
  if (!origin_m.allFinite())
    detail::throwSetterError("setSensorOrigin", "sensor origin must be finite (metres)");
  sensor_origin_m_ = origin_m;
  sensor_origin_set_ = true;
}

template <typename PointT>
void GraspabilityEstimation<PointT>::setBackgroundCloud(PointCloudConstPtr background,
                                                        double tolerance_m) {
  if (!limits::kBackgroundTolerance_m.contains(tolerance_m))
    detail::throwSetterError(
        "setBackgroundCloud",
        "background tolerance " + std::to_string(tolerance_m) + " m outside [0, 0.1] m");
  background_ = background;
  background_tolerance_m_ = tolerance_m;
}

template <typename PointT>
void GraspabilityEstimation<PointT>::fail(const std::string& message) {
  error_ = message;
  PCL_ERROR("[graspability::GraspabilityEstimation::compute] %s\n", message.c_str());
}

template <typename PointT>
bool GraspabilityEstimation<PointT>::checkInput(const pcl::Indices*& roi) {
  if (!input_) {
    fail("No input cloud given (call setInputCloud first).");
    return false;
  }
  if (input_->empty()) {
    fail("The input cloud is empty.");
    return false;
  }
  if (!pcl::PCLBase<PointT>::initCompute()) {
    fail("Bad input: invalid indices.");
    return false;
  }
  roi = use_indices_ ? indices_.get() : nullptr;
  if (roi) {
    const std::ptrdiff_t bad = detail::firstIndexOutOfRange(*roi, input_->size());
    if (bad >= 0) {
      fail("Index " + std::to_string((*roi)[bad]) + " is outside the cloud of " +
           std::to_string(input_->size()) + " points.");
      pcl::PCLBase<PointT>::deinitCompute();
      return false;
    }
  }
  return true;
}

template <typename PointT>
typename GraspabilityEstimation<PointT>::SceneCheck GraspabilityEstimation<PointT>::checkScene(
    const pcl::Indices* roi) {
  detail::SceneBounds bounds;
  detail::forEachUsablePoint(*input_, roi, "GraspabilityEstimation::compute",
                             [&](const PointT& p) { bounds.add(p.x, p.y, p.z); });
  if (bounds.points == 0) {
    PCL_WARN(
        "[graspability::GraspabilityEstimation::compute] The input has no usable point%s "
        "(finite, every coordinate within 1e6 m); no grasp.\n",
        roi ? " in the region of interest" : "");
    return SceneCheck::Empty;
  }
  const std::string scale_problem = detail::checkSceneScale(bounds, hand_, map_params_);
  if (!scale_problem.empty()) {
    fail(scale_problem);
    return SceneCheck::Refused;
  }
  return SceneCheck::Ok;
}

template <typename PointT>
void GraspabilityEstimation<PointT>::project(const pcl::Indices* roi) {
  using Clock = std::chrono::steady_clock;
  auto t0 = Clock::now();
  HeightMapParams map_params = map_params_;
  if (approach_mode_ == ApproachMode::SupportPlane)
    map_params.approach = estimateSupportApproach(*input_, roi);
  const auto t1 = Clock::now();
  stage_times_["approach"] += std::chrono::duration<double>(t1 - t0).count();
  height_map_ = projectHeightMap(*input_, roi, map_params);
  if (background_) {
    const HeightMap background_map = projectIntoFrame(*background_, height_map_);
    markBackground(height_map_, background_map, background_tolerance_m_);
  }
  if (grasp_mask_) {
    const HeightMap object_map = projectIntoFrame(*input_, height_map_, grasp_mask_.get());
    markOutsideMask(height_map_, object_map);
  }
  if (unknown_cells_ == UnknownCells::ShadowCeiling && sensor_view_ == SensorView::Orthographic) {
    computeOrthographicCeiling(height_map_, std::max(2, map_params.fill_holes_px));
  } else if (unknown_cells_ == UnknownCells::ShadowCeiling) {
    Eigen::Vector3d origin = sensor_origin_m_;
    if (!sensor_origin_set_) {
      const Eigen::Vector4f& o = input_->sensor_origin_;
      origin = Eigen::Vector3d(o[0], o[1], o[2]);
      if (!origin.allFinite()) origin = Eigen::Vector3d::Zero();
    }
    computeShadowCeiling(height_map_, detail::usablePoints(*input_, roi), origin,
                         std::max(2, map_params.fill_holes_px), search_params_.threads);
  }
  const auto t2 = Clock::now();
  stage_times_["height_map"] += std::chrono::duration<double>(t2 - t1).count();
  container_ = detectSupportAndContainer(
      height_map_, ContainerParams{},
      container_mode_ == ContainerMode::Auto && !background_ && !grasp_mask_);
  stage_times_["container"] += std::chrono::duration<double>(Clock::now() - t2).count();
}

template <typename PointT>
bool GraspabilityEstimation<PointT>::compute(std::vector<Grasp>& grasps) {
  grasps.clear();
  diagnosis_.clear();
  error_.clear();
  container_ = ContainerInfo();
  stage_times_.clear();
  rejected_ = 0;
  coverage_ = MapCoverage();
  work_estimate_ = WorkEstimate();
  height_map_ = HeightMap();
  const pcl::Indices* roi = nullptr;
  if (!checkInput(roi)) return false;
  const SceneCheck scene = checkScene(roi);
  if (scene != SceneCheck::Ok) {
    pcl::PCLBase<PointT>::deinitCompute();
    return scene == SceneCheck::Empty;
  }

  bool ok = true;
  try {
    project(roi);
    coverage_ = measureCoverage(height_map_);  // point spacing vs cells: warn on many 1-cell gaps
    if (const std::string gaps = sparseMapWarning(coverage_, map_params_.resolution_m);
        !gaps.empty())
      PCL_WARN("[graspability::GraspabilityEstimation::compute] %s.\n", gaps.c_str());
    // Work and memory estimated before any engine or search: refused above the budget
    // (the thread count is lowered to what the memory budget allows).
    const SearchParams search =
        budgetedSearchParams(height_map_, hand_, search_params_, max_work_, max_memory_bytes_,
                             kBudgetKnobs, &work_estimate_);
    // Every input point is an obstacle for the 3D check, also outside the region of interest.
    std::unique_ptr<GraspVerifier> verifier;
    if (verify_collisions_) {
      if constexpr (std::is_same_v<PointT, pcl::PointXYZ>) {
        verifier = std::make_unique<GraspVerifier>(input_, nullptr, hand_);  // no copy needed
      } else {
        auto xyz = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
        pcl::copyPointCloud(*input_, *xyz);
        verifier = std::make_unique<GraspVerifier>(xyz, nullptr, hand_);
      }
    }
    PipelineParams params;
    params.search = search;
    // Unknown cells: the shadow ceiling (outside the map: obstacle), or the explicit rule.
    params.search.unknown_is_obstacle = unknown_cells_ != UnknownCells::Free;
    params.ranking = ranking_params_;
    params.method = method_;
    params.eigen = eigen_options_;
    params.refine = refine_;
    params.refine_params = refine_params_;
    params.verifier = verifier.get();
    params.progress = progress_;
    const PipelineResult result = runPipeline(height_map_, hand_, params, engines_);
    stage_times_["engine_setup"] += result.times.engine_setup_s;
    stage_times_["evaluate"] += result.times.evaluate_s;
    if (result.refined) stage_times_["refine"] += result.times.refine_s;
    stage_times_["rank_verify"] += result.times.rank_verify_s;
    grasps = result.grasps;
    if (sensor_pose_) {
      for (Grasp& g : grasps) g = transformGrasp(g, *sensor_pose_);
    }
    rejected_ = result.rejected;
    if (grasps.empty()) {
      detail::NoGraspReport report;
      report.search = result.stats;
      report.candidates = result.candidates;
      report.dropped_grip = result.dropped_grip;
      report.dropped_centre = result.dropped_centre;
      report.rejected_3d = rejected_;
      report.unknown_fraction =
          1.0 - static_cast<double>(height_map_.knownCells()) /
                    std::max(1.0, static_cast<double>(height_map_.rows()) * height_map_.cols());
      report.fixed_approach = approach_mode_ == ApproachMode::Fixed;
      diagnosis_ = detail::diagnoseNoGrasp(report, height_map_, container_, hand_, params.search,
                                           unknown_cells_);
      PCL_WARN(
          "[graspability::GraspabilityEstimation::compute] No collision-free grasp found: %s\n",
          diagnosis_.c_str());
    }
  } catch (const std::exception& e) {
    fail(e.what());
    grasps.clear();
    ok = false;
  }
  pcl::PCLBase<PointT>::deinitCompute();
  return ok;
}

}  // namespace graspability

#define GRASPABILITY_INSTANTIATE_GraspabilityEstimation(T) \
  template class graspability::GraspabilityEstimation<T>;
