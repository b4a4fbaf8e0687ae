#pragma once
/// @file estimation_core.h
/// @brief EstimationCore: the settings, results and non-template steps of
///        GraspabilityEstimation<PointT> (graspability_estimation.h), compiled
///        once in the library whatever the point type.

#include <graspability/eigen/eigen_options.h>
#include <graspability/hand/hand_model.h>
#include <graspability/method.h>
#include <graspability/progress.h>
#include <graspability/ranking/grasp.h>
#include <graspability/scene/scene_params.h>
#include <graspability/search/search_params.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace graspability {

struct HeightMap;       // scene/height_map.h
struct ContainerInfo;   // scene/container.h
struct MapCoverage;     // scene/map_coverage.h
struct WorkEstimate;    // search/work_estimate.h
struct SceneInput;      // scene/scene.h
struct ApproachChoice;  // scene/scene.h

namespace detail {
struct EstimationState;  // settings, engine cache and results (src/estimation_core.cpp)
struct EstimationStateDeleter {
  void operator()(EstimationState* state) const;
};
}  // namespace detail

/// @brief The point-type independent half of GraspabilityEstimation<PointT>:
/// every setter and getter, and the stages after the point extraction (the
/// scene stage, buildScene(), then the pipeline, runPipeline()). Use it through
/// GraspabilityEstimation<PointT>.
///
/// Setters check their argument and throw std::invalid_argument naming the
/// setter, the value and the valid range (limits.h); the old value then stays.
/// The result types of the getters (HeightMap, ContainerInfo, MapCoverage,
/// WorkEstimate) are declared here and defined in scene/height_map.h,
/// scene/container.h, scene/map_coverage.h and search/work_estimate.h: include
/// those (or graspability.h) to use them.
class EstimationCore {
 public:
  /// Default set-up: defaultParallelHand(), 2 mm cells, approach camera +z,
  /// Method::Exact, default SearchParams and RankingParams, collision check on.
  EstimationCore();
  ~EstimationCore();
  EstimationCore(const EstimationCore&) = delete;
  EstimationCore& operator=(const EstimationCore&) = delete;

  /// The hand to search grasps for (metres; see HandModel). Drops a cached engine.
  void setHand(const HandModel& hand);
  /// The hand set by setHand().
  const HandModel& getHand() const;

  /// Height-map cell size, metres (0.0002–0.05). @throws std::invalid_argument.
  void setResolution(double resolution_m);
  double getResolution() const;  ///< metres per cell
  /// Fixed approach axis in the camera frame (normalised).
  /// @throws std::invalid_argument if zero or not finite.
  void setApproachAxis(const Eigen::Vector3d& approach);
  Eigen::Vector3d getApproachAxis() const;  ///< unit, camera frame
  /// Where the approach axis comes from (default ApproachMode::ByView: the
  /// support's normal for an oblique view, the world's down with
  /// setSensorPose(), else setApproachAxis()); getApproachChoice() says which
  /// was taken and why.
  void setApproachMode(ApproachMode mode);
  /// The mode set by setApproachMode().
  ApproachMode getApproachMode() const;
  /// Hole filling passes (0 = off, at most 50). @throws std::invalid_argument.
  void setFillHoles(int max_hole_px);
  int getFillHoles() const;  ///< passes (cells)

  /// Search parameters (steps, thresholds, levels). Accepts what
  /// validateSearchParams() accepts, within the ranges of limits.h:
  /// width_step_m in [1e-5, 1] m, angle_step_rad in [1e-4, 2π], level_step_m
  /// in [1e-5, 1] m, max_levels <= 1000, collision_tolerance_cells <= 1e6,
  /// |smoothing_sigma_m| <= 1 m, max_peaks_per_map <= 100000, stop_score in
  /// [-1, 1], threads <= 1024.
  /// @throws std::invalid_argument naming the bad field, its value and the range.
  void setSearchParams(const SearchParams& params);
  const SearchParams& getSearchParams() const;  ///< see SearchParams (metres, radians)
  /// Ranking parameters (top-K, NMS). @throws std::invalid_argument.
  void setRankingParams(const RankingParams& params);
  const RankingParams& getRankingParams() const;  ///< see RankingParams

  /// Engine selection; eigen engines build (or load) their bank lazily at compute().
  void setMethod(Method method, const EigenEngineOptions& eigen = {});
  /// The method set by setMethod().
  Method getMethod() const;
  /// The eigen engines' options set by setMethod().
  const EigenEngineOptions& getEigenOptions() const;

  /// Coarse-to-fine search (on by default): after the grid search (10 mm / 10°
  /// by default), refine the strongest candidates in (x, y, d, θ) on the
  /// engine's responses (exact, or the eigen engines' continuous model, then
  /// exact). The first local steps are half the grid's steps; the final steps
  /// are `refine.final_width_step_m` / `final_angle_step_rad` (1 mm / 1°).
  /// setRefine(false) returns the grid's own peaks (the paper's search).
  void setRefine(bool refine, const RefineParams& params = {});
  bool getRefine() const;                       ///< whether setRefine(true) is in effect
  const RefineParams& getRefineParams() const;  ///< see setRefine()

  /// How unknown cells (no data) collide; default UnknownCells::ShadowCeiling.
  void setUnknownCells(UnknownCells mode);
  UnknownCells getUnknownCells() const;  ///< see setUnknownCells()
  /// Where the sensor was, camera frame, metres, for the shadow ceiling. Default:
  /// the input's sensor_origin_ when it is finite, else the origin (a cloud
  /// in its camera's optical frame). @throws std::invalid_argument if not finite.
  void setSensorOrigin(const Eigen::Vector3d& origin_m);
  /// Forgets setSensorOrigin(): back to the default.
  void clearSensorOrigin();
  /// How the input was seen (default SensorView::Perspective); Orthographic
  /// for top-down height images (loadHeightMapImage(), the CLI's --heightmap).
  void setSensorView(SensorView view);
  SensorView getSensorView() const;  ///< see setSensorView()
  /// The camera's pose in the robot's base frame (camera to base, metres; see
  /// loadPose()). compute() then returns the grasps in the base frame
  /// (transformGrasp(): position, rotation and so the fingertips; the search,
  /// the 3D check and setSensorOrigin() stay in the cloud's frame).
  /// @throws std::invalid_argument naming the problem if it is not a rigid
  ///         transform in metres (rigidTransformProblem()); the old pose stays.
  void setSensorPose(const Eigen::Isometry3d& base_from_camera);
  /// Forgets setSensorPose(): grasps in the cloud's (camera) frame again.
  void clearSensorPose();
  /// The pose set by setSensorPose(), if any.
  const std::optional<Eigen::Isometry3d>& getSensorPose() const;
  /// Container detection (default ContainerMode::Auto). A background cloud
  /// or an object mask takes precedence: then no container is labelled.
  void setContainerMode(ContainerMode mode);
  ContainerMode getContainerMode() const;  ///< see setContainerMode()
  /// The workspace rules (scene/scene_params.h, delimitWorkspace()).
  /// @throws std::invalid_argument naming the field out of range.
  void setWorkspaceParams(const WorkspaceParams& params);
  const WorkspaceParams& getWorkspaceParams() const;  ///< see setWorkspaceParams()

  /// Drop grasps whose finger volumes hold input points (default on).
  void setVerifyCollisions(bool verify);
  /// Whether the 3D check runs (setVerifyCollisions()).
  bool getVerifyCollisions() const;

  /// Progress of compute(): forwarded to the eigen bank build when an eigen
  /// method builds its bank (stage "bank", first compute() only) and to
  /// evaluateGraspability() (stage "search", (state, level) pairs). An empty
  /// callback (default) reports nothing. An exception thrown by the callback
  /// abandons compute(), which then returns false with PCL_ERROR.
  void setProgressCallback(ProgressCallback progress);

  /// Work budget of one compute(), in cell-evaluations (states × levels ×
  /// padded map cells; see search/work_estimate.h): a search estimated above it is
  /// refused before it starts (compute() returns false with PCL_ERROR giving
  /// the estimate). Default kDefaultMaxWork (2e10, ~6 min on 2 cores);
  /// infinity disables the check. @throws std::invalid_argument below 1 (limits::kMaxWork).
  void setMaxWork(double max_cell_evaluations);
  double getMaxWork() const;  ///< cell-evaluations
  /// Memory budget of the search, bytes (default kDefaultMaxMemory_bytes, 2
  /// GiB): fewer worker threads are started when shared + threads ×
  /// per-thread memory would exceed it, and a search that does not fit with
  /// one thread is refused. @throws std::invalid_argument below 1 byte (limits::kMaxMemory_bytes).
  void setMaxMemory(double max_bytes);
  double getMaxMemory() const;  ///< bytes

  /// The height map of the last compute() (for overlays); empty before one.
  /// Its type is in scene/height_map.h.
  const HeightMap& getHeightMap() const;
  /// The approach axis the last compute() used (unit, camera frame): the
  /// support plane's normal with ApproachMode::SupportPlane; before any
  /// compute(), getApproachAxis().
  Eigen::Vector3d getUsedApproachAxis() const;
  /// The approach axis the last compute() took and why (scene/scene.h).
  const ApproachChoice& getApproachChoice() const;
  /// Support plane, container and workspace found by the last compute() (scene/container.h).
  const ContainerInfo& getContainer() const;
  /// Seconds spent in each stage of the last compute().
  const std::map<std::string, double>& getStageTimes() const;
  /// Why the last compute() found no grasp: which stage removed the candidates
  /// and the likely fix (empty when it found grasps).
  const std::string& getDiagnosis() const;
  /// Why the last compute() returned false: the message it printed with
  /// PCL_ERROR (empty after a compute() that returned true). For callers that
  /// report errors themselves (e.g. the Python bindings raise it).
  const std::string& getError() const;
  /// Whether a failed compute() prints getError() with PCL_ERROR (default
  /// true). Callers that report getError() themselves turn it off, so that the
  /// message is said once (the Python bindings raise it as an exception).
  /// Warnings (PCL_WARN) are printed either way.
  void setPrintErrors(bool print);
  bool getPrintErrors() const;
  /// Number of grasps the 3D check removed in the last compute().
  int getRejectedCount() const;
  /// Estimate of the last compute() (zero before the height map was built):
  /// work, memory and the threads actually started (search/work_estimate.h).
  const WorkEstimate& getWorkEstimate() const;
  /// Known cells and one-cell gaps of the last height map (scene/map_coverage.h):
  /// many gaps (a warning is printed above 5 %) mean the point spacing is
  /// larger than the cell.
  const MapCoverage& getMapCoverage() const;

 protected:
  /// What the usable points of an input are for compute().
  enum class PointsCheck {
    Ok,      ///< go on
    Empty,   ///< no usable point: no grasp, PCL_WARN, compute() returns true
    Refused  ///< a scale that does not fit metres: PCL_ERROR, compute() returns false
  };
  /// Forgets the results of the last compute().
  void resetResults();
  /// Keeps `message` for getError() and prints it with PCL_ERROR.
  void fail(const std::string& message);
  /// The scale check of the points to project (`in_roi`: they are a region of interest's).
  PointsCheck checkPoints(const std::vector<Eigen::Vector3f>& points, bool in_roi);
  /// The tolerance of setBackgroundCloud(), checked. @throws std::invalid_argument.
  void setBackgroundTolerance(double tolerance_m);
  /// The origin of setSensorOrigin(), or `cloud_origin` (the cloud's
  /// sensor_origin_) when finite, else zero.
  Eigen::Vector3d sensorOriginFor(const Eigen::Vector4f& cloud_origin) const;
  /// The scene stage and the pipeline on `input`; `all_points` are the
  /// obstacles of the 3D check (every input point; null: no check).
  /// Grasps in the output frame, ranked. false (with fail()) on an error.
  /// @throws what the stages throw; compute() turns it into fail().
  bool detect(const SceneInput& input, pcl::PointCloud<pcl::PointXYZ>::ConstPtr all_points,
              std::vector<Grasp>& grasps);

 private:
  std::unique_ptr<detail::EstimationState, detail::EstimationStateDeleter> state_;
};

}  // namespace graspability
