#pragma once
/// @file height_map.h
/// @brief The height map: an orthographic projection of a cloud onto the plane
///        orthogonal to the approach axis (DESIGN.md §2). Plain data; the
///        projection from PCL clouds is in height_map_projection.h.

#include <Eigen/Core>
#include <cmath>
#include <opencv2/core/mat.hpp>

namespace graspability {

/// Coordinates beyond this magnitude (metres) are sensor garbage: every stage
/// (projection, scene bounds, 3D check, CLI counts) skips such points.
constexpr double kMaxCoordinate_m = 1e6;

/// The one usable-point rule: all three coordinates finite and within
/// ±kMaxCoordinate_m (camera frame, metres).
inline bool isUsablePoint(double x, double y, double z) {
  return std::isfinite(x) && std::isfinite(y) && std::isfinite(z) && std::abs(x) <= kMaxCoordinate_m &&
         std::abs(y) <= kMaxCoordinate_m && std::abs(z) <= kMaxCoordinate_m;
}

/// @brief Geometry of a height map in the camera frame.
///
/// A camera-frame point p has plane coordinates u = p·axis_u, v = p·axis_v and
/// height h = −p·approach − height_offset_m (higher = closer to the gripper).
/// Cell (col, row) covers u ∈ [u_min_m + col·res, u_min_m + (col+1)·res) and
/// likewise for v and rows. axis_u × axis_v = approach (right-handed).
struct HeightMapFrame {
  Eigen::Vector3d approach{0, 0, 1};  ///< unit approach axis a (gripper moves along +a), camera frame
  Eigen::Vector3d axis_u{1, 0, 0};    ///< unit in-plane axis along columns
  Eigen::Vector3d axis_v{0, 1, 0};    ///< unit in-plane axis along rows
  double u_min_m = 0.0;               ///< u of the left edge of column 0, metres
  double v_min_m = 0.0;               ///< v of the top edge of row 0, metres
  double height_offset_m = 0.0;       ///< subtracted from −p·a so that heights are near 0 at the lowest point
  double resolution_m = 0.002;        ///< cell size, metres per cell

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
  /// CV_8U rows × cols or empty: non-zero where the cell matches the empty-bin
  /// background capture. Such cells are obstacles for collision, never contact.
  cv::Mat background;

  int rows() const { return height_m.rows; }       ///< cells along axis_v
  int cols() const { return height_m.cols; }       ///< cells along axis_u
  bool empty() const { return height_m.empty(); }  ///< true before a projection
  /// Number of known (finite) cells.
  int knownCells() const;
  /// Largest and smallest finite height, metres; false if there is none.
  bool heightRange(double& min_m, double& max_m) const;
};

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
