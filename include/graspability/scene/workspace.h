#pragma once
/// @file scene/workspace.h
/// @brief The workspace: where, above the support, a grasp may make contact
///        (docs/method.md, "Workspace"). Everything else stays an obstacle.

#include <graspability/scene/container.h>
#include <graspability/scene/height_map.h>
#include <graspability/scene/scene_params.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace graspability {

/// Empty when every field of `params` is in range, else "field = value is
/// invalid: rule" for the first one that is not.
std::string workspaceParamsProblem(const WorkspaceParams& params);

/// @brief Delimits the workspace of `map`, whose support detectSupportAndContainer()
///        found (`info`; without a support it does nothing).
///
/// Labels in map.background (obstacles by their height, never contact, never
/// a grasp centre):
/// - kBackgroundOutside: cells beyond the support's extent
///   (info.support_outline_cells), unless a container's walls already bound it:
///   the background behind a table, whatever lies beyond the support's edge.
/// - kBackgroundIntruder: bodies entering the view from the image border.
///   A body is a set of cells rising at least params.min_part_height_m above
///   the support, neighbours up to max(2 cells, 4 mm) apart and differing by
///   at most params.max_body_step_m in height. It entered the view when it
///   reaches the cells of `view_edge_points` (the points along the image
///   border) standing up: its cells there are at least half its median height,
///   so it goes on beyond the view (a robot arm or the gripper's own fingers
///   reaching in, depth clipped at the sensor's near limit there; also a part
///   cut by the border, whose unseen rest no check can clear). Bodies touching
///   such a body are labelled with it. Without view-edge points (an
///   unorganized cloud) no body is labelled.
/// - kBackgroundContainer: with a labelled container, bodies lying all within
///   params.wall_foot_m of its floor outline (the walls' foot).
/// Then counts info.raised_cells: the cells of the other bodies of at least
/// params.min_body_area_m2 (0: nothing lies on the support).
/// @throws std::invalid_argument for bad parameters.
void delimitWorkspace(HeightMap& map, ContainerInfo& info,
                      const std::vector<Eigen::Vector3f>& view_edge_points,
                      const WorkspaceParams& params = {});

}  // namespace graspability
