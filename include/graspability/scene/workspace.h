#pragma once
/// @file scene/workspace.h
/// @brief The workspace: where, above the support, a grasp may make contact
///        (docs/method.md, "Workspace"). Everything else stays an obstacle.

#include <graspability/scene/container.h>
#include <graspability/scene/height_map.h>
#include <graspability/scene/scene_params.h>

#include <Eigen/Core>

#include <vector>

namespace graspability {

/// @brief Delimits the workspace of `map`, whose support detectSupportAndContainer()
///        found (`info`; without a support it does nothing).
///
/// Labels in map.background (obstacles by their height, never contact, never
/// a grasp centre):
/// - kBackgroundOutside: cells beyond the support's extent
///   (info.support_outline_cells), unless a container's walls already bound it:
///   the background behind a table, whatever lies beyond the support's edge.
/// - kBackgroundIntruder: bodies entering the view from the image border.
///   A body is a set of cells (neighbours up to 4 mm apart) rising at least
///   params.min_part_height_m above the support, neighbours differing by at
///   most params.max_body_step_m; it entered the view when it reaches the
///   cells of `view_edge_points` (the points along the image border) and rises
///   towards them: its cells there stand at least as high as its median. A
///   robot arm or the gripper's own fingers reaching in from the border, and
///   depth clipped at the sensor's near limit there, are such bodies; a part
///   lying in the view is not. Without view-edge points (an unorganized
///   cloud) no body is labelled.
/// Then counts info.raised_cells: the cells that may hold contact and rise
/// params.min_part_height_m above the support (0: nothing lies on it).
/// @throws std::invalid_argument for bad parameters.
void delimitWorkspace(HeightMap& map, ContainerInfo& info,
                      const std::vector<Eigen::Vector3f>& view_edge_points,
                      const WorkspaceParams& params = {});

}  // namespace graspability
