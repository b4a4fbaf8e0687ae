#pragma once
/// @file impl/graspability_estimation.hpp
/// @brief Template definitions of GraspabilityEstimation<PointT>.

#include <graspability/grasp_verifier.h>
#include <graspability/graspability_estimation.h>
#include <graspability/map_coverage.h>
#include <graspability/work_budget.h>

#include <pcl/common/io.h>
#include <pcl/console/print.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>
#include <string>

namespace graspability {

namespace detail {
/// Throws std::invalid_argument "[graspability::GraspabilityEstimation::<setter>] <what>".
[[noreturn]] void throwSetterError(const char* setter, const std::string& what);
/// Validates every field of SearchParams (validateSearchParams() of the
/// evaluator, plus upper caps) / RankingParams; names the field on error.
void checkSearchParams(const SearchParams& params, const char* setter);
void checkRankingParams(const RankingParams& params, const char* setter);
/// Ranks candidates: NMS among collision-free grasps, top-K, back-projection.
/// `verifier` may be null (no 3D check). `rejected` receives the number of
/// candidates the 3D check removed.
std::vector<Grasp> rankAndVerify(const std::vector<Candidate>& sorted_candidates,
                                 const HeightMap& map, const HandModel& hand,
                                 const RankingParams& ranking, const GraspVerifier* verifier,
                                 int& rejected);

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
std::string checkSceneScale(const SceneBounds& bounds, const HandModel& hand,
                            const HeightMapParams& params);
}  // namespace detail

/// How to raise the work budget, named in the refusal message.
constexpr const char* kBudgetKnobs = "setMaxWork() / setMaxMemory() (CLI: --max-work, --max-memory-mb)";

template <typename PointT>
GraspabilityEstimation<PointT>::GraspabilityEstimation() : hand_(defaultParallelHand()) {}

template <typename PointT>
void GraspabilityEstimation<PointT>::setMaxWork(double max_cell_evaluations) {
  if (!(max_cell_evaluations > 0) || std::isnan(max_cell_evaluations))
    detail::throwSetterError("setMaxWork", "work budget " + std::to_string(max_cell_evaluations) +
                                               " cell-evaluations must be > 0 (infinity: no limit)");
  max_work_ = max_cell_evaluations;
}

template <typename PointT>
void GraspabilityEstimation<PointT>::setMaxMemory(double max_bytes) {
  if (!(max_bytes > 0) || std::isnan(max_bytes))
    detail::throwSetterError("setMaxMemory", "memory budget " + std::to_string(max_bytes) +
                                                 " bytes must be > 0 (infinity: no limit)");
  max_memory_bytes_ = max_bytes;
}

template <typename PointT>
GraspabilityEstimation<PointT>::~GraspabilityEstimation() = default;

template <typename PointT>
void GraspabilityEstimation<PointT>::setResolution(double resolution_m) {
  if (!std::isfinite(resolution_m) || resolution_m < 0.0002 || resolution_m > 0.05)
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
  if (max_hole_px < 0 || max_hole_px > 50)
    detail::throwSetterError("setFillHoles", "hole filling passes " + std::to_string(max_hole_px) +
                                                 " outside [0, 50]");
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
  engine_.reset();
}

template <typename PointT>
void GraspabilityEstimation<PointT>::setBackgroundCloud(PointCloudConstPtr background,
                                                        double tolerance_m) {
  if (!std::isfinite(tolerance_m) || tolerance_m < 0 || tolerance_m > 0.1)
    detail::throwSetterError("setBackgroundCloud", "background tolerance " +
                                                       std::to_string(tolerance_m) +
                                                       " m outside [0, 0.1] m");
  background_ = background;
  background_tolerance_m_ = tolerance_m;
}

template <typename PointT>
bool GraspabilityEstimation<PointT>::compute(std::vector<Grasp>& grasps) {
  using Clock = std::chrono::steady_clock;
  grasps.clear();
  stage_times_.clear();
  rejected_ = 0;
  coverage_ = MapCoverage();
  work_estimate_ = WorkEstimate();
  height_map_ = HeightMap();
  if (!input_) {
    PCL_ERROR("[graspability::GraspabilityEstimation::compute] No input cloud given "
              "(call setInputCloud first).\n");
    return false;
  }
  if (input_->empty()) {
    PCL_ERROR("[graspability::GraspabilityEstimation::compute] The input cloud is empty.\n");
    return false;
  }
  if (!pcl::PCLBase<PointT>::initCompute()) {
    PCL_ERROR("[graspability::GraspabilityEstimation::compute] Bad input: invalid indices.\n");
    return false;
  }
  const pcl::Indices* roi = use_indices_ ? indices_.get() : nullptr;
  if (roi) {
    for (const auto index : *roi) {
      if (index < 0 || static_cast<std::size_t>(index) >= input_->size()) {
        PCL_ERROR("[graspability::GraspabilityEstimation::compute] Index %d is outside the "
                  "cloud of %zu points.\n", static_cast<int>(index), input_->size());
        pcl::PCLBase<PointT>::deinitCompute();
        return false;
      }
    }
  }

  // Usable points: finite, and not beyond the 1e6 m the projection treats as garbage.
  detail::SceneBounds bounds;
  const std::size_t candidates_total = roi ? roi->size() : input_->size();
  for (std::size_t i = 0; i < candidates_total; ++i) {
    const PointT& p = (*input_)[roi ? static_cast<std::size_t>((*roi)[i]) : i];
    bounds.add(p.x, p.y, p.z);
  }
  if (bounds.points == 0) {
    PCL_WARN("[graspability::GraspabilityEstimation::compute] The input has no usable point%s "
             "(finite, every coordinate within 1e6 m); no grasp.\n", roi ? " in the region of interest" : "");
    pcl::PCLBase<PointT>::deinitCompute();
    return true;
  }
  const std::string scale_problem = detail::checkSceneScale(bounds, hand_, map_params_);
  if (!scale_problem.empty()) {
    PCL_ERROR("[graspability::GraspabilityEstimation::compute] %s\n", scale_problem.c_str());
    pcl::PCLBase<PointT>::deinitCompute();
    return false;
  }

  bool ok = true;
  try {
    auto t0 = Clock::now();
    auto lap = [&](const char* stage) {
      const auto t1 = Clock::now();
      stage_times_[stage] += std::chrono::duration<double>(t1 - t0).count();
      t0 = t1;
    };

    HeightMapParams map_params = map_params_;
    if (approach_mode_ == ApproachMode::SupportPlane)
      map_params.approach = estimateSupportApproach(*input_, roi);
    lap("approach");
    height_map_ = projectHeightMap(*input_, roi, map_params);
    if (background_) {
      const HeightMap background_map = projectIntoFrame(*background_, height_map_);
      markBackground(height_map_, background_map, background_tolerance_m_);
    }
    lap("height_map");
    coverage_ = measureCoverage(height_map_);  // point spacing vs cells: warn on many 1-cell gaps
    if (const std::string gaps = sparseMapWarning(coverage_, map_params.resolution_m); !gaps.empty())
      PCL_WARN("[graspability::GraspabilityEstimation::compute] %s.\n", gaps.c_str());
    // Work and memory estimated before any engine or search: refused above the budget.
    const SearchParams search = budgetedSearchParams(height_map_, hand_, search_params_, max_work_,
                                                     max_memory_bytes_, kBudgetKnobs, &work_estimate_);

    if (!engine_ || engine_resolution_m_ != map_params.resolution_m) {
      engine_ = makeEngine(method_, hand_, map_params.resolution_m, eigen_options_, progress_);
      engine_resolution_m_ = map_params.resolution_m;
    }
    lap("engine_setup");

    const std::vector<HandState> states =
        makeStateGrid(hand_, search_params_.width_step_m, search_params_.angle_step_rad);
    std::vector<Candidate> candidates =
        evaluateGraspability(height_map_, hand_, states, *engine_, search, progress_);
    lap("evaluate");
    if (refine_ && !candidates.empty()) {
      RefineParams refine = refine_params_;
      refine.initial_width_step_m = search_params_.width_step_m / 2;
      refine.initial_angle_step_rad = search_params_.angle_step_rad / 2;
      refine.final_width_step_m = std::min(refine.final_width_step_m, refine.initial_width_step_m);
      refine.final_angle_step_rad =
          std::min(refine.final_angle_step_rad, refine.initial_angle_step_rad);
      refine.threads = search.threads;
      candidates = refineCandidates(height_map_, hand_, candidates, *engine_, search, refine);
      lap("refine");
    }

    std::unique_ptr<GraspVerifier> verifier;
    if (verify_collisions_) {
      pcl::PointCloud<pcl::PointXYZ>::Ptr xyz(new pcl::PointCloud<pcl::PointXYZ>);
      pcl::copyPointCloud(*input_, *xyz);
      // Every input point is an obstacle, also outside the region of interest.
      verifier = std::make_unique<GraspVerifier>(xyz, nullptr, hand_);
    }
    grasps = detail::rankAndVerify(candidates, height_map_, hand_, ranking_params_,
                                   verifier.get(), rejected_);
    lap("rank_verify");
    if (grasps.empty())
      PCL_WARN("[graspability::GraspabilityEstimation::compute] No collision-free grasp found "
               "(%zu candidates, %d rejected by the 3D check).\n", candidates.size(), rejected_);
  } catch (const std::exception& e) {
    PCL_ERROR("[graspability::GraspabilityEstimation::compute] %s\n", e.what());
    grasps.clear();
    ok = false;
  }
  pcl::PCLBase<PointT>::deinitCompute();
  return ok;
}

}  // namespace graspability

#define GRASPABILITY_INSTANTIATE_GraspabilityEstimation(T) \
  template class graspability::GraspabilityEstimation<T>;
