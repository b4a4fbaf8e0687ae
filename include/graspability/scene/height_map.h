#pragma once
/// @file scene/height_map.h
/// @brief The height map: an orthographic projection of a cloud onto the plane
///        orthogonal to the approach axis (docs/method.md). Plain data; the
///        projection from PCL clouds is in height_map_projection.h.

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include <vector>

namespace graspability {

/// @brief Geometry of a height map in the camera frame.
///
/// A camera-frame point p has plane coordinates u = p·axis_u, v = p·axis_v and
/// height h = −p·approach − height_offset_m (higher = closer to the gripper).
/// Cell (col, row) covers u ∈ [u_min_m + col·res, u_min_m + (col+1)·res) and
/// likewise for v and rows. axis_u × axis_v = approach (right-handed).
struct HeightMapFrame {
  Eigen::Vector3d approach{0, 0,
                           1};      ///< unit approach axis a (gripper moves along +a), camera frame
  Eigen::Vector3d axis_u{1, 0, 0};  ///< unit in-plane axis along columns
  Eigen::Vector3d axis_v{0, 1, 0};  ///< unit in-plane axis along rows
  double u_min_m = 0.0;             ///< u of the left edge of column 0, metres
  double v_min_m = 0.0;             ///< v of the top edge of row 0, metres
  double height_offset_m =
      0.0;  ///< subtracted from −p·a so that heights are near 0 at the lowest point
  double resolution_m = 0.002;  ///< cell size, metres per cell

  /// Camera-frame point at continuous cell coordinates (col, row) — cell centres
  /// are at integer + 0.5 — and height `height_m`.
  Eigen::Vector3d cellToPoint(double col, double row, double height_m) const {
    const double u = u_min_m + col * resolution_m;
    const double v = v_min_m + row * resolution_m;
    return u * axis_u + v * axis_v - (height_m + height_offset_m) * approach;
  }
  /// Continuous cell coordinates (col, row) of a camera-frame point; its height in `height_m`.
  Eigen::Vector2d pointToCell(const Eigen::Vector3d& p, double* height_m = nullptr) const {
    if (height_m) *height_m = -p.dot(approach) - height_offset_m;
    return {(p.dot(axis_u) - u_min_m) / resolution_m, (p.dot(axis_v) - v_min_m) / resolution_m};
  }
  /// Direction in the camera frame of the in-plane angle θ (0 along axis_u, π/2 along axis_v).
  Eigen::Vector3d planeDirection(double angle_rad) const;
};

/// @brief Height map with unknown cells and an optional background label.
struct HeightMap {
  HeightMapFrame frame;  ///< geometry: axes, origin, height offset, metres per cell
  /// CV_32F rows × cols: the highest point in each cell, metres (see frame);
  /// NaN where no point fell (unknown).
  cv::Mat height_m;
  /// CV_8U rows × cols or empty: non-zero where the cell is not a grasp target:
  /// it matches the empty-bin background capture (kBackgroundCapture), belongs
  /// to a detected container's walls or rim (kBackgroundContainer), lies
  /// outside a user's object mask (kBackgroundMask), beyond the support's
  /// extent (kBackgroundOutside) or on a body entering the view from the image
  /// border (kBackgroundIntruder). Such cells are obstacles
  /// for collision (by their height), never contact.
  cv::Mat background;
  /// CV_32F rows × cols or empty: for unknown cells, the highest height
  /// anything hidden in the cell can reach (metres, as height_m): the sensor's
  /// line of sight that grazes the occluding edge (the "shadow ceiling"), or
  /// the highest known neighbour for small dropout holes; +inf where nothing
  /// bounds it (outside the view, large dropouts). Used for the collision test
  /// only, never contact. Empty: unknown cells follow
  /// SearchParams::unknown_is_obstacle. See computeShadowCeiling().
  cv::Mat unknown_ceiling_m;
  /// CV_32F rows × cols or empty: height of the support surface (table, bin
  /// floor) under each cell, metres, as height_m. The fingertips may stop
  /// above it (variable insertion, see LevelMaskParams). Empty: the lowest
  /// known height is the support everywhere.
  cv::Mat support_m;

  int rows() const { return height_m.rows; }       ///< cells along axis_v
  int cols() const { return height_m.cols; }       ///< cells along axis_u
  bool empty() const { return height_m.empty(); }  ///< true before a projection
  /// Number of known (finite) cells.
  int knownCells() const;
  /// Largest and smallest finite height, metres; false if there is none.
  bool heightRange(double& min_m, double& max_m) const;
};

/// Labels of HeightMap::background (any non-zero value: not a grasp target).
constexpr unsigned char kBackgroundCapture = 255;    ///< at or below the empty-bin capture
constexpr unsigned char kBackgroundContainer = 128;  ///< wall or rim of a detected container
constexpr unsigned char kBackgroundMask = 64;        ///< outside the user's object mask
constexpr unsigned char kBackgroundOutside = 96;     ///< beyond the support's extent (workspace)
constexpr unsigned char kBackgroundIntruder = 32;    ///< a body entering the view (workspace)

/// Whether a grasp centre may lie on a cell of this HeightMap::background
/// label: unlabelled cells and those of the empty-bin capture (never on a
/// container's walls or rim, off the object mask, outside the workspace or on
/// an intruding body).
inline bool isGraspTarget(unsigned char background_label) {
  return background_label == 0 || background_label == kBackgroundCapture;
}

/// Bounds the unknown cells of `map` by the sensor's lines of sight (the
/// "shadow ceiling", docs/method.md) and fills map.unknown_ceiling_m. Every
/// point of `points` (camera frame, metres: the points that made the map) was
/// seen from `sensor_origin_m`, so nothing lies on the segment between them;
/// whatever hides in an unknown cell lies on the extension of such a ray
/// beyond its point. The ceiling of a cell is the highest such extension over
/// it (over the cell and its 8 neighbours, to cover the gaps between
/// neighbouring rays). Rays are followed down to 0.05 m below the lowest known
/// height. Unknown cells within `hole_passes` cells of known ones (small
/// dropouts on visible surfaces, where no ray passes above the surface) take
/// at least the highest known neighbour, as fillSmallHoles() would
/// (conservative); cells with neither bound get +inf (obstacle). The rays are
/// followed on up to `threads` workers (0 = all hardware threads; at most 16,
/// and fewer when their extra ray maps, 4 bytes per cell each, would pass
/// 64 MiB); the ceiling does not depend on it.
/// @throws std::invalid_argument for an empty map, a non-finite origin or
///         threads < 0.
void computeShadowCeiling(HeightMap& map, const std::vector<Eigen::Vector3f>& points,
                          const Eigen::Vector3d& sensor_origin_m, int hole_passes = 2,
                          int threads = 1);

/// The unknown-cell bound of a top-down height image (an orthographic view:
/// every ray runs straight down the approach axis), filling
/// map.unknown_ceiling_m. Vertical rays cast no shadow, so no surface hides
/// below another: an unknown cell is a surface the sensor could not measure
/// or lies below its range. Cells within `hole_passes` cells of known ones
/// (small dropouts, as in computeShadowCeiling()) take at least their highest
/// known neighbour; farther cells take the map's lowest known height (the
/// floor: such images write what lies below their range as their lowest
/// value). A map without known cells gets +inf (obstacle) everywhere.
/// @throws std::invalid_argument for an empty map.
void computeOrthographicCeiling(HeightMap& map, int hole_passes = 2);

/// Builds an orthonormal right-handed frame (axis_u, axis_v, approach) from a
/// unit approach axis: for the camera +z this gives axis_u = +x, axis_v = +y;
/// in general axis_u is camera +x projected onto the plane (or +y if x is
/// nearly parallel to the approach).
/// @throws std::invalid_argument if `approach` is zero or not finite.
void makePlaneAxes(const Eigen::Vector3d& approach, HeightMapFrame& frame);

/// Fills small holes (in place): an unknown cell with at least 3 known cells among its 8
/// neighbours takes the highest of them (conservative for collision). Repeated
/// for `max_hole_px` passes, so holes up to about 2·max_hole_px cells wide close
/// while large unknown areas (shadows, outside the view) stay unknown.
/// Background labels are not changed. `max_hole_px` <= 0 does nothing.
void fillSmallHoles(HeightMap& map, int max_hole_px);

}  // namespace graspability
