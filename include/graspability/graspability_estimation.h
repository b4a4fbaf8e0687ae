#pragma once
/// @file graspability_estimation.h
/// @brief The PCL-facing class: organized (or unorganized) cloud in, ranked
///        collision-checked 3D grasps out.

#include <graspability/detail/precompile.h>
#if !GRASPABILITY_DETAIL_HEADER_ONLY
#include <graspability/detail/point_types.h>  // the static_assert's list and the extern templates
#endif
#include <graspability/height_map/container.h>
#include <graspability/method.h>
#include <graspability/pipeline.h>
#include <graspability/search/evaluator.h>
#include <graspability/ranking/grasp.h>
#include <graspability/hand/hand_model.h>
#include <graspability/height_map/height_map.h>
#include <graspability/height_map/height_map_projection.h>
#include <graspability/progress.h>
#include <graspability/search/refine.h>
#include <graspability/height_map/map_coverage.h>
#include <graspability/search/work_budget.h>

#include <pcl/pcl_base.h>
#include <pcl/point_cloud.h>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace graspability {

/// Where the approach axis comes from.
enum class ApproachMode {
  Fixed,        ///< the axis given by setApproachAxis() (default camera +z)
  SupportPlane  ///< normal of the dominant plane (RANSAC), pointing away from the camera
};

/// What cells without data are for the collision test (never contact).
enum class UnknownCells {
  /// Bounded by the sensor's line of sight (shadow ceiling, see
  /// computeShadowCeiling()); small dropout holes take their highest known
  /// neighbour; cells nothing bounds are obstacles. Default.
  ShadowCeiling,
  Obstacle,  ///< every unknown cell collides (a wall to the sky)
  Free       ///< unknown cells never collide (the 3D check still uses every point)
};

/// How the input was seen, for the unknown cells of UnknownCells::ShadowCeiling.
enum class SensorView {
  /// From one point (a camera: setSensorOrigin()): shadows behind edges are
  /// bounded by the line of sight (computeShadowCeiling()). Default.
  Perspective,
  /// Straight down the approach axis everywhere (a top-down height image):
  /// no shadows; small dropouts take their highest known neighbour, larger
  /// ones the lowest known height (computeOrthographicCeiling()).
  Orthographic
};

/// Container (bin) handling.
enum class ContainerMode {
  Auto,  ///< find the support plane and, if walls rise around it, exclude walls and rim (default)
  None   ///< no container detection (the support plane is still used for the levels)
};

/// @brief Grasp detection on point clouds (FGE with eigen templates).
/// @code
/// graspability::GraspabilityEstimation<pcl::PointXYZ> est;
/// est.setInputCloud(cloud);            // organized, NaN allowed
/// est.setHand(graspability::HandModel::fromFile("hands/parallel.yaml"));
/// std::vector<graspability::Grasp> grasps;
/// est.compute(grasps);                 // empty + PCL_ERROR on bad data
/// @endcode
/// setIndices() restricts the search to a region of interest: only those
/// points are projected (the others are unknown, i.e. obstacles by default),
/// but every input point is used for the final 3D collision check.
template <typename PointT>
class GraspabilityEstimation : public pcl::PCLBase<PointT> {
#if !GRASPABILITY_DETAIL_HEADER_ONLY
  static_assert(detail::kPrecompiledPoint<PointT>,
                "graspability::GraspabilityEstimation<PointT>: the library is precompiled "
                "for " GRASPABILITY_PRECOMPILED_POINT_TYPE_NAMES
                " only. For another point type, define "
                "PCL_NO_PRECOMPILE or GRASPABILITY_NO_PRECOMPILE before including graspability "
                "headers (CMake: target_compile_definitions(<target> PRIVATE PCL_NO_PRECOMPILE)); "
                "the templates are then compiled in your code.");
#endif

 public:
  using Ptr = pcl::shared_ptr<GraspabilityEstimation<PointT>>;
  using ConstPtr = pcl::shared_ptr<const GraspabilityEstimation<PointT>>;
  using PointCloud = pcl::PointCloud<PointT>;
  using PointCloudConstPtr = typename PointCloud::ConstPtr;
  using pcl::PCLBase<PointT>::input_;
  using pcl::PCLBase<PointT>::indices_;
  using pcl::PCLBase<PointT>::use_indices_;

  /// Default set-up: defaultParallelHand(), 2 mm cells, approach camera +z,
  /// Method::Exact, default SearchParams and RankingParams, collision check on.
  GraspabilityEstimation();
  ~GraspabilityEstimation() override;

  /// The hand to search grasps for (metres; see HandModel). Drops a cached engine.
  void setHand(const HandModel& hand) {
    hand_ = hand;
    engines_.clear();
  }
  /// The hand set by setHand().
  const HandModel& getHand() const { return hand_; }

  /// Height-map cell size, metres (0.0002–0.05). @throws std::invalid_argument.
  void setResolution(double resolution_m);
  double getResolution() const { return map_params_.resolution_m; }  ///< metres per cell
  /// Fixed approach axis in the camera frame (normalised). @throws std::invalid_argument if
  /// zero/non-finite.
  void setApproachAxis(const Eigen::Vector3d& approach);
  Eigen::Vector3d getApproachAxis() const { return map_params_.approach; }  ///< unit, camera frame
  /// Fixed axis (setApproachAxis()) or the support plane's normal found per compute().
  void setApproachMode(ApproachMode mode) { approach_mode_ = mode; }
  /// The mode set by setApproachMode().
  ApproachMode getApproachMode() const { return approach_mode_; }
  /// Hole filling passes (0 = off, at most 50). @throws std::invalid_argument.
  void setFillHoles(int max_hole_px);
  int getFillHoles() const { return map_params_.fill_holes_px; }  ///< passes (cells)

  /// Search parameters (steps, thresholds, levels). Accepts what
  /// validateSearchParams() accepts, within caps: width_step_m in [1e-5, 1] m,
  /// angle_step_rad in [1e-4, 2π], level_step_m in [1e-5, 1] m, max_levels
  /// <= 1000, collision_tolerance_cells <= 1e6, |smoothing_sigma_m| <= 1 m,
  /// max_peaks_per_map <= 100000, stop_score in [-1, 1], threads <= 1024.
  /// @throws std::invalid_argument naming the bad field, its value and the range.
  void setSearchParams(const SearchParams& params);
  const SearchParams& getSearchParams() const {
    return search_params_;
  }  ///< see SearchParams (metres, radians)
  /// Ranking parameters (top-K, NMS). @throws std::invalid_argument.
  void setRankingParams(const RankingParams& params);
  const RankingParams& getRankingParams() const { return ranking_params_; }  ///< see RankingParams

  /// Engine selection; eigen engines build (or load) their bank lazily at compute().
  void setMethod(Method method, const EigenEngineOptions& eigen = {});
  /// The method set by setMethod().
  Method getMethod() const { return method_; }

  /// Coarse-to-fine search (on by default): after the grid search (10 mm / 10°
  /// by default), refine the strongest candidates in (x, y, d, θ) on the
  /// engine's responses (exact, or the eigen engines' continuous model, then
  /// exact). The first local steps are half the grid's steps; the final steps
  /// are `refine.final_width_step_m` / `final_angle_step_rad` (1 mm / 1°).
  /// setRefine(false) returns the grid's own peaks (the paper's search).
  void setRefine(bool refine, const RefineParams& params = {}) {
    refine_ = refine;
    refine_params_ = params;
  }
  bool getRefine() const { return refine_; }  ///< whether setRefine(true) is in effect
  const RefineParams& getRefineParams() const { return refine_params_; }  ///< see setRefine()

  /// Empty-bin capture from the same camera: cells at or below it (plus
  /// `tolerance_m`, metres, in [0, 0.1]) are obstacles, never contact.
  /// nullptr clears it. @throws std::invalid_argument for a bad tolerance.
  void setBackgroundCloud(PointCloudConstPtr background, double tolerance_m = 0.005);

  /// How unknown cells (no data) collide; default UnknownCells::ShadowCeiling.
  void setUnknownCells(UnknownCells mode) { unknown_cells_ = mode; }
  UnknownCells getUnknownCells() const { return unknown_cells_; }  ///< see setUnknownCells()
  /// Where the sensor was, camera frame, metres, for the shadow ceiling. Default:
  /// the input's sensor_origin_ when it is not zero, else the origin (a cloud
  /// in its camera's optical frame). @throws std::invalid_argument if not finite.
  void setSensorOrigin(const Eigen::Vector3d& origin_m);
  /// Forgets setSensorOrigin(): back to the default.
  void clearSensorOrigin() { sensor_origin_set_ = false; }
  /// How the input was seen (default SensorView::Perspective); Orthographic
  /// for top-down height images (loadHeightMapImage(), the CLI's --heightmap).
  void setSensorView(SensorView view) { sensor_view_ = view; }
  SensorView getSensorView() const { return sensor_view_; }  ///< see setSensorView()
  /// The camera's pose in the robot's base frame (camera to base, metres; see
  /// loadPose()). compute() then returns the grasps in the base frame
  /// (transformGrasp(): position, rotation and so the fingertips; the search,
  /// the 3D check and setSensorOrigin() stay in the cloud's frame).
  /// @throws std::invalid_argument naming the problem if it is not a rigid
  ///         transform in metres (rigidTransformProblem()); the old pose stays.
  void setSensorPose(const Eigen::Isometry3d& base_from_camera);
  /// Forgets setSensorPose(): grasps in the cloud's (camera) frame again.
  void clearSensorPose() { sensor_pose_.reset(); }
  /// The pose set by setSensorPose(), if any.
  const std::optional<Eigen::Isometry3d>& getSensorPose() const { return sensor_pose_; }
  /// Container detection (default ContainerMode::Auto). A background cloud
  /// (setBackgroundCloud()) takes precedence: then no container is labelled.
  void setContainerMode(ContainerMode mode) { container_mode_ = mode; }
  ContainerMode getContainerMode() const { return container_mode_; }  ///< see setContainerMode()
  /// Support plane and container found by the last compute().
  const ContainerInfo& getContainer() const { return container_; }
  /// Object mask: indices of the input points that lie on graspable objects
  /// (e.g. the non-zero pixels of a segmentation mask of an organized cloud).
  /// Grasp centres must lie on it; every other point is still an obstacle.
  /// nullptr clears it.
  void setGraspMask(pcl::IndicesConstPtr object_indices) {
    grasp_mask_ = std::move(object_indices);
  }

  /// Drop grasps whose finger volumes hold input points (default on).
  void setVerifyCollisions(bool verify) { verify_collisions_ = verify; }

  /// Progress of compute(): forwarded to the eigen bank build when an eigen
  /// method builds its bank (stage "bank", first compute() only) and to
  /// evaluateGraspability() (stage "search", (state, level) pairs). An empty
  /// callback (default) reports nothing. An exception thrown by the callback
  /// abandons compute(), which then returns false with PCL_ERROR.
  void setProgressCallback(ProgressCallback progress) { progress_ = std::move(progress); }

  /// Runs the pipeline. Returns false, prints PCL_ERROR and leaves `grasps`
  /// empty on bad input; returns true with possibly no grasp (PCL_WARN) otherwise.
  /// Grasps are in the input cloud's frame, metres and radians, ranked best first.
  bool compute(std::vector<Grasp>& grasps);

  /// The height map of the last compute() (for overlays); empty before one.
  const HeightMap& getHeightMap() const { return height_map_; }
  /// The approach axis the last compute() used (unit, camera frame): the
  /// support plane's normal with ApproachMode::SupportPlane; before any
  /// compute(), getApproachAxis().
  Eigen::Vector3d getUsedApproachAxis() const {
    return height_map_.empty() ? map_params_.approach : height_map_.frame.approach;
  }
  /// Seconds spent in each stage of the last compute().
  const std::map<std::string, double>& getStageTimes() const { return stage_times_; }
  /// Why the last compute() found no grasp: which stage removed the candidates
  /// and the likely fix (empty when it found grasps).
  const std::string& getDiagnosis() const { return diagnosis_; }
  /// Why the last compute() returned false: the message it printed with
  /// PCL_ERROR (empty after a compute() that returned true). For callers that
  /// report errors themselves (e.g. the Python bindings raise it).
  const std::string& getError() const { return error_; }
  /// Number of grasps the 3D check removed in the last compute().
  int getRejectedCount() const { return rejected_; }

  /// Work budget of one compute(), in cell-evaluations (states × levels ×
  /// padded map cells; see work_budget.h): a search estimated above it is
  /// refused before it starts (compute() returns false with PCL_ERROR giving
  /// the estimate). Default kDefaultMaxWork (2e10, ~6 min on 2 cores);
  /// infinity disables the check. @throws std::invalid_argument below 1 (limits::kMaxWork).
  void setMaxWork(double max_cell_evaluations);
  double getMaxWork() const { return max_work_; }  ///< cell-evaluations
  /// Memory budget of the search, bytes (default kDefaultMaxMemory_bytes, 2
  /// GiB): fewer worker threads are started when shared + threads ×
  /// per-thread memory would exceed it, and a search that does not fit with
  /// one thread is refused. @throws std::invalid_argument below 1 byte (limits::kMaxMemory_bytes).
  void setMaxMemory(double max_bytes);
  double getMaxMemory() const { return max_memory_bytes_; }  ///< bytes
  /// Estimate of the last compute() (zero before the height map was built):
  /// work, memory and the threads actually started.
  const WorkEstimate& getWorkEstimate() const { return work_estimate_; }
  /// Known cells and one-cell gaps of the last height map (map_coverage.h):
  /// many gaps (a warning is printed above 5 %) mean the point spacing is
  /// larger than the cell.
  const MapCoverage& getMapCoverage() const { return coverage_; }

 private:
  enum class SceneCheck { Ok, Empty, Refused };
  /// compute()'s input checks (cloud, indices); PCL_ERROR and false on bad input.
  bool checkInput(const pcl::Indices*& roi);
  /// Keeps `message` for getError() and prints it with PCL_ERROR.
  void fail(const std::string& message);
  /// Usable points and their scale (PCL_WARN for none, PCL_ERROR for millimetres).
  SceneCheck checkScene(const pcl::Indices* roi);
  /// Approach axis, height map and background marks of the current input.
  void project(const pcl::Indices* roi);

  HandModel hand_;
  HeightMapParams map_params_;
  ApproachMode approach_mode_ = ApproachMode::Fixed;
  SearchParams search_params_;
  RankingParams ranking_params_;
  Method method_ = Method::Exact;
  EigenEngineOptions eigen_options_;
  PointCloudConstPtr background_;
  double background_tolerance_m_ = 0.005;
  bool verify_collisions_ = true;
  UnknownCells unknown_cells_ = UnknownCells::ShadowCeiling;
  bool sensor_origin_set_ = false;
  SensorView sensor_view_ = SensorView::Perspective;
  Eigen::Vector3d sensor_origin_m_ = Eigen::Vector3d::Zero();
  ContainerMode container_mode_ = ContainerMode::Auto;
  ContainerInfo container_;
  pcl::IndicesConstPtr grasp_mask_;
  std::optional<Eigen::Isometry3d> sensor_pose_;
  bool refine_ = PipelineParams{}.refine;
  RefineParams refine_params_;
  ProgressCallback progress_;

  EngineCache engines_;
  HeightMap height_map_;
  std::map<std::string, double> stage_times_;
  int rejected_ = 0;
  std::string diagnosis_;
  std::string error_;
  double max_work_ = kDefaultMaxWork;
  double max_memory_bytes_ = kDefaultMaxMemory_bytes;
  WorkEstimate work_estimate_;
  MapCoverage coverage_;
};

}  // namespace graspability

#if GRASPABILITY_DETAIL_HEADER_ONLY  // PCL_NO_PRECOMPILE or GRASPABILITY_NO_PRECOMPILE
#include <graspability/impl/graspability_estimation.hpp>
#else
// Precompiled in the library (src/graspability_estimation.cpp) for the point
// types of detail/point_types.h; the static_assert above names the fix for others.
namespace graspability {
#define GRASPABILITY_DECLARE_GraspabilityEstimation(T) \
  extern template class GraspabilityEstimation<T>;
GRASPABILITY_PRECOMPILED_POINT_TYPES(GRASPABILITY_DECLARE_GraspabilityEstimation)
#undef GRASPABILITY_DECLARE_GraspabilityEstimation
}  // namespace graspability
#endif
