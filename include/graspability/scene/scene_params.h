#pragma once
/// @file scene/scene_params.h
/// @brief The parameters of the scene stage (buildScene(), scene.h): how the
///        points are projected into a height map, where the approach axis
///        comes from, what unknown cells are, and how the support and the
///        container are found. Lengths in metres, angles in radians.

#include <Eigen/Core>

#include <cstddef>
#include <optional>

namespace graspability {

/// Parameters of the projection. Lengths in metres.
struct HeightMapParams {
  double resolution_m = 0.002;         ///< cell size (m per cell), > 0
  Eigen::Vector3d approach{0, 0, 1};   ///< approach axis in the camera frame (normalised on use)
  int fill_holes_px = 0;               ///< see fillSmallHoles(); 0 = off
  std::size_t max_cells = 50'000'000;  ///< refuse maps larger than this (checked before allocating)
};

/// Where the approach axis comes from.
enum class ApproachMode {
  /// The support's normal when the view is oblique (the dominant plane's normal
  /// more than SceneParams::oblique_view_rad from the fixed axis), the world's
  /// down direction when SceneParams::down_camera is set, else the fixed axis.
  /// Default.
  ByView,
  Fixed,         ///< the axis given by setApproachAxis() (default camera +z)
  SupportPlane,  ///< normal of the dominant plane (RANSAC), pointing away from the camera
  Gravity        ///< SceneParams::down_camera (the world's down, from the camera pose)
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

/// Parameters of support and container detection. Lengths in metres.
struct ContainerParams {
  /// RANSAC inlier distance of the support plane, and the band around it that
  /// counts as floor when the container is traced, metres.
  double plane_distance_m = 0.012;
  /// A plane is the support only if at most this fraction of the known cells
  /// inside its extent (ContainerInfo::support_outline_cells) lie more than
  /// `below_tolerance_m` below it: it is the bottom of what it holds (cells
  /// beyond its extent, such as the room beyond a tote, may lie lower).
  double max_below_fraction = 0.03;
  double below_tolerance_m = 0.02;  ///< see max_below_fraction, metres
  /// Cells outside the floor that rise at least this much above the plane are
  /// wall cells, metres.
  double min_wall_height_m = 0.02;
  /// A container is reported when its wall cells number at least this many
  /// times the floor outline's length in cells (walls on a good part of it).
  double min_wall_cells_per_outline_cell = 0.5;
  /// ... and wall cells lie within `wall_reach_m` of at least this share of
  /// the outline (a bin's floor meets its walls; a patch of table that the
  /// shadows of tall parts enclose meets unseen cells).
  double min_walled_share = 0.5;
  double wall_reach_m = 0.02;  ///< see min_walled_share, metres
  /// Largest tilt between the support normal and the approach axis, radians
  /// (beyond it the plane is a wall, not a floor).
  double max_tilt_rad = 1.0471975511965976;  // 60°
};

/// Parameters of the workspace (delimitWorkspace(), workspace.h): where, above
/// the support, a grasp may make contact. Lengths in metres.
struct WorkspaceParams {
  /// Trace the workspace: the support's extent, and intruding bodies. false:
  /// every cell the support and container rules leave may be grasped.
  bool enabled = true;
  /// Cells at least this high above the support are material on it (parts,
  /// or an intruding body); lower ones are the support itself, metres.
  double min_part_height_m = 0.003;
  /// Neighbouring raised cells belong to one body when their heights differ
  /// by at most this, metres (a part lying against a taller body is its own).
  double max_body_step_m = 0.02;
  /// Bodies smaller than this (top-view area, m²) are noise, not something on
  /// the support: the default contact bar (SearchParams::min_contact_area_m2).
  double min_body_area_m2 = 50e-6;
  /// A body lying all within this of a container's floor outline is the
  /// walls' foot (a fillet, a moulded bin's draft): a wall, metres.
  double wall_foot_m = 0.02;
  /// The band along the image border where a body entering the view is
  /// seen, as a fraction of the image's width and height (at least 2 pixels).
  double view_edge_fraction = 0.015;
};

/// Everything buildScene() needs besides the points.
struct SceneParams {
  HeightMapParams map;  ///< cell size, fixed approach axis, hole filling, size cap
  ApproachMode approach_mode = ApproachMode::ByView;  ///< Fixed: map.approach
  /// ApproachMode::ByView: a view is oblique, and the support's normal taken,
  /// when it lies more than this from map.approach, radians.
  double oblique_view_rad = 0.3490658503988659;  // 20°
  /// The world's down direction in the camera frame (unit), from a camera
  /// pose: the approach of ApproachMode::Gravity and of ByView. Unset: none.
  std::optional<Eigen::Vector3d> down_camera;
  UnknownCells unknown = UnknownCells::ShadowCeiling;
  SensorView view = SensorView::Perspective;
  ContainerMode container = ContainerMode::Auto;
  /// Find the support surface (HeightMap::support_m, the levels' floor and the
  /// fingertips' stop) and, with ContainerMode::Auto, the container. false: a
  /// plain projection, whose lowest known height is the support everywhere.
  bool detect_support = true;
  ContainerParams container_params;
  WorkspaceParams workspace;  ///< with detect_support: the support's extent, intruding bodies
  /// Cells at or below the background capture plus this (metres) are obstacles, never contact.
  double background_tolerance_m = 0.005;
  int threads = 0;  ///< worker threads of the shadow ceiling; 0 = all hardware threads
};

}  // namespace graspability
