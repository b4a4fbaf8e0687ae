#pragma once
/// @file container.h
/// @brief The support surface (table, bin floor) and the container (bin walls
///        and rim) found in a height map (docs/method.md, "Support and container").

#include <graspability/scene/height_map.h>
#include <graspability/scene/scene_params.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace graspability {

/// What detectSupportAndContainer() found.
struct ContainerInfo {
  bool support_found = false;  ///< a support plane below the scene was found
  /// Support plane in the camera frame: n·p + d = 0, n unit, pointing away
  /// from the camera (into the support). Valid when support_found.
  Eigen::Vector4d plane_camera = Eigen::Vector4d::Zero();
  double inlier_fraction = 0;  ///< known cells within plane_distance_m of the plane
  double tilt_rad = 0;         ///< angle between the plane normal and the approach axis
  /// The support surface (a quadric fitted to the floor cells) is raised by the
  /// floor's ripple: the 95th percentile of the floor cells above it, metres.
  double ripple_m = 0;
  bool container_found = false;  ///< walls rise around the floor
  /// Outline of the floor (container interior) in height-map cell coordinates
  /// (col, row), convex, counter-clockwise. Empty without a container.
  std::vector<Eigen::Vector2d> floor_outline_cells;
  int wall_cells = 0;        ///< known cells outside the floor, above it by min_wall_height_m
  double wall_height_m = 0;  ///< 90th percentile height of the wall cells above the floor, metres
  int container_cells = 0;   ///< cells labelled kBackgroundContainer
  /// Outline of the support's extent (the convex hull of its large connected
  /// regions: a bin's floor with the floor around it, a table's top) in cell
  /// coordinates (col, row), convex, counter-clockwise. Valid when support_found.
  std::vector<Eigen::Vector2d> support_outline_cells;
  // The workspace (delimitWorkspace(), workspace.h).
  bool workspace_found = false;  ///< the workspace was delimited
  int outside_cells = 0;   ///< cells labelled kBackgroundOutside (beyond the support's extent)
  int intruders = 0;       ///< bodies entering the view from the image border
  int intruder_cells = 0;  ///< cells labelled kBackgroundIntruder
  /// Cells of the bodies that may hold contact, rise WorkspaceParams::min_part_height_m
  /// above the support and cover WorkspaceParams::min_body_area_m2: 0 means
  /// nothing lies on the support (an empty bin).
  int raised_cells = 0;
  std::string summary() const;  ///< one line for logs
};

/// Finds the support plane of `map` (RANSAC over the known cells, scoring
/// cells on the plane against cells below it, so that the floor wins over a
/// box top) and, when it is the bottom of the scene, refines it to a quadric
/// surface (floors sag) and writes map.support_m: its height under every
/// cell, raised by the floor's ripple. Then traces the floor: the largest connected region of cells
/// on the plane, its convex outline, and the known cells outside it rising above the plane (walls,
/// rim). With walls along enough of the outline, a container is reported and, if `label_container`,
/// every cell outside the outline is labelled kBackgroundContainer in map.background (obstacle,
/// never contact). Deterministic (fixed RANSAC seed).
/// @throws std::invalid_argument for bad parameters.
ContainerInfo detectSupportAndContainer(HeightMap& map, const ContainerParams& params = {},
                                        bool label_container = true);

}  // namespace graspability
