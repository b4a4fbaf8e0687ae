#pragma once
/// @file scene/scene.h
/// @brief The scene stage: usable points (plus an optional empty-scene
///        capture, object mask and sensor origin) in, the Scene the search
///        runs on out: the approach axis, the height map with its shadow
///        ceiling, the support and container, and the cells that may hold
///        contact (HeightMap::background labels). GraspabilityEstimation, the
///        CLI, the Python module and the bench all build it with buildScene().

#include <graspability/scene/container.h>
#include <graspability/scene/height_map.h>
#include <graspability/scene/map_coverage.h>
#include <graspability/scene/scene_params.h>

#include <Eigen/Core>

#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace graspability {

/// The points of one capture, camera frame, metres (detail::usablePoints()
/// of a cloud gives them; unusable points are skipped).
struct SceneInput {
  /// The points projected into the height map (a region of interest, or all).
  std::vector<Eigen::Vector3f> points;
  /// An empty-scene capture from the same camera: cells at or below it (plus
  /// SceneParams::background_tolerance_m) are obstacles, never contact.
  std::optional<std::vector<Eigen::Vector3f>> background;
  /// The points of the object mask: grasp centres must lie on them, every
  /// other point is still an obstacle.
  std::optional<std::vector<Eigen::Vector3f>> object_points;
  /// Where the sensor was (for the shadow ceiling of a perspective view).
  Eigen::Vector3d sensor_origin_m = Eigen::Vector3d::Zero();
  /// The usable points seen along the border of the input's image (an
  /// organized cloud's outer WorkspaceParams::view_edge_fraction of rows and
  /// columns, detail::viewEdgePoints()): material there that rises towards the
  /// sensor entered the view from outside (a robot arm, the gripper's own
  /// fingers) and is never grasped. Empty (unorganized clouds): no such rule.
  std::vector<Eigen::Vector3f> view_edge_points;
};

/// Which approach axis buildScene() took, and why.
struct ApproachChoice {
  /// Unit axis in the camera frame (HeightMap::frame.approach).
  Eigen::Vector3d axis = Eigen::Vector3d(0, 0, 1);
  /// "fixed" (the given axis), "camera" (the given axis, the view is not
  /// oblique), "support_normal" or "gravity".
  std::string source = "fixed";
  std::string reason;  ///< one sentence for logs and the JSON
  /// Angle between the given axis and the dominant plane's normal, radians;
  /// NaN when it was not measured.
  double view_tilt_rad = std::numeric_limits<double>::quiet_NaN();
};

/// Seconds spent in each step of buildScene().
struct SceneTimes {
  double approach_s = 0;    ///< the support plane's normal (ApproachMode::SupportPlane only)
  double height_map_s = 0;  ///< projection, background / mask labels and the shadow ceiling
  double container_s = 0;   ///< support plane and container detection
};

/// What the search runs on.
struct Scene {
  /// Heights along the approach axis (HeightMap::frame.approach: the axis
  /// taken), the shadow ceiling of unknown cells and the labels of cells that
  /// may not hold a grasp (background, off the mask, container walls and rim).
  HeightMap map;
  ApproachChoice approach;  ///< the axis taken and why
  ContainerInfo container;  ///< the support plane, container and workspace found
  MapCoverage coverage;     ///< known cells and one-cell gaps of `map`
  SceneTimes times;         ///< per-step seconds
};

/// @brief Builds the scene of one capture.
///
/// In order: the approach axis (ApproachMode: params.map.approach, the normal
/// of the dominant plane of `input.points`, the world's down, or by the view);
/// the
/// height map of `input.points`; the background and object-mask labels; the
/// unknown cells' ceiling (the shadow ceiling seen from
/// `input.sensor_origin_m`, or the orthographic one, with
/// UnknownCells::ShadowCeiling); the support plane (unless
/// params.detect_support is false) and, with ContainerMode::Auto and neither a
/// background nor an object mask, the container's walls and rim; then the
/// workspace (delimitWorkspace(): the support's extent, intruding bodies).
/// @throws std::invalid_argument for bad parameters or no usable point,
///         std::runtime_error when no support plane is found for
///         ApproachMode::SupportPlane; std::invalid_argument for
///         ApproachMode::Gravity without params.down_camera.
Scene buildScene(const SceneInput& input, const SceneParams& params);

}  // namespace graspability
