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

#include <optional>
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
  ContainerInfo container;  ///< the support plane and container found
  MapCoverage coverage;     ///< known cells and one-cell gaps of `map`
  SceneTimes times;         ///< per-step seconds
};

/// @brief Builds the scene of one capture.
///
/// In order: the approach axis (params.map.approach, or the normal of the
/// dominant plane of `input.points` with ApproachMode::SupportPlane); the
/// height map of `input.points`; the background and object-mask labels; the
/// unknown cells' ceiling (the shadow ceiling seen from
/// `input.sensor_origin_m`, or the orthographic one, with
/// UnknownCells::ShadowCeiling); the support plane (unless
/// params.detect_support is false) and, with ContainerMode::Auto and neither a
/// background nor an object mask, the container's walls and rim.
/// @throws std::invalid_argument for bad parameters or no usable point,
///         std::runtime_error when no support plane is found for
///         ApproachMode::SupportPlane.
Scene buildScene(const SceneInput& input, const SceneParams& params);

}  // namespace graspability
