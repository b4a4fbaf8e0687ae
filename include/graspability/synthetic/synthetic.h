#pragma once
/// @file synthetic/synthetic.h
/// @brief Synthetic organized clouds rendered through a pinhole camera with
///        known ground truth: a box on a floor, cylinders, a bin of parts.
///        Used by the tests and by `graspability synth`.

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace graspability {

/// A solid in the scene (camera frame, metres).
struct SceneBox {
  Eigen::Isometry3d pose =
      Eigen::Isometry3d::Identity();  ///< box frame → camera; the box is centred on its origin
  Eigen::Vector3d size_m{0.1, 0.05, 0.05};  ///< full extents along the box's x, y, z
};
/// A solid cylinder in the scene (camera frame, metres).
struct SceneCylinder {
  Eigen::Isometry3d pose =
      Eigen::Isometry3d::Identity();  ///< axis along the local z, centred on the origin
  double radius_m = 0.03;             ///< metres
  double length_m = 0.1;              ///< full length along the axis, metres
};

/// Pinhole camera and sensor model.
struct SyntheticCamera {
  int width = 320;                ///< image width, pixels (width × height at most 1e8)
  int height = 240;               ///< image height, pixels
  double fx = 300, fy = 300;      ///< focal lengths, pixels (> 0)
  double cx = 159.5, cy = 119.5;  ///< principal point, pixels
  double noise_sigma_m = 0.0;     ///< Gaussian noise on depth, metres (standard deviation)
  double dropout_fraction = 0.0;  ///< fraction of pixels turned NaN at random
};

/// A scene: a floor plane, an optional bin (four walls standing on the floor), boxes and cylinders.
struct SyntheticScene {
  SyntheticCamera camera;
  /// Floor: the plane {p : floor_normal·p = floor_offset_m} seen from the camera; normal points
  /// towards the camera.
  Eigen::Vector3d floor_normal{0, 0, -1};
  double floor_offset_m = -0.8;                ///< z = 0.8 m for the default normal
  bool has_bin = false;                        ///< add the bin described below
  Eigen::Vector3d bin_centre_m{0, 0, 0.8};     ///< centre of the bin floor
  Eigen::Vector3d bin_size_m{0.4, 0.3, 0.15};  ///< inner length (x), width (y), wall height (−z)
  double bin_wall_thickness_m = 0.01;          ///< metres
  std::vector<SceneBox> boxes;                 ///< parts (and anything else) as boxes
  std::vector<SceneCylinder> cylinders;        ///< parts as cylinders
};

/// Ray-casts the scene: organized cloud width × height, NaN where no surface
/// (or dropped out). Camera frame, metres. Deterministic for a given `seed`.
/// @throws std::invalid_argument for a bad camera (size not positive or above
///         1e8 pixels, fx/fy not finite and > 0, cx/cy not finite, negative or
///         non-finite noise, dropout outside [0, 1]) or a degenerate floor.
pcl::PointCloud<pcl::PointXYZ>::Ptr renderScene(const SyntheticScene& scene, std::uint32_t seed);

/// Named scenes for `graspability synth --scene NAME`:
///  - "box": one 0.12 × 0.04 × 0.05 m box on a floor 0.8 m below the camera;
///  - "cylinder": a lying cylinder (r 0.02 m, l 0.15 m) on the floor;
///  - "bin": a bin with ~10 randomly posed boxes and cylinders (from `seed`);
///  - "bin-empty": the same bin without parts (background capture);
///  - "oblique-box": the box scene seen by a camera tilted by 30° about its y axis
///    (the box's shadow falls beyond one end);
/// @throws std::invalid_argument for an unknown name (the message lists them).
SyntheticScene makeNamedScene(const std::string& name, std::uint32_t seed);
/// The names makeNamedScene() accepts.
std::vector<std::string> namedSceneNames();

/// The four bin walls of `scene` as boxes (camera frame), empty without a bin.
/// The bin's x axis is camera +x projected onto the floor, its "up" the floor normal.
std::vector<SceneBox> binWallBoxes(const SyntheticScene& scene);

/// Nearest hit of the ray p(t) = t·direction from the camera origin with the
/// floor, the bin walls, the boxes and the cylinders (noise-free ground truth).
/// @return false if the ray hits nothing; else `t_hit` > 0 receives the ray
///         parameter (the depth z when direction.z() = 1).
bool raycastScene(const SyntheticScene& scene, const Eigen::Vector3d& direction, double* t_hit);

/// Foot of the perpendicular from the camera centre onto the floor plane, metres.
Eigen::Vector3d floorPointUnderCamera(const SyntheticScene& scene);

}  // namespace graspability
