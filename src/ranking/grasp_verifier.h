#pragma once
/// @file ranking/grasp_verifier.h
/// @brief Checks grasps against the input points in 3D: the height map may
///        hide obstacles (overhangs, unknown cells, the anti-aliasing
///        tolerance), the points do not.

#include <graspability/ranking/grasp.h>
#include <graspability/hand/hand_model.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/types.h>

#include <memory>

namespace graspability {

/// Result of checking one grasp.
struct GraspCheck {
  int finger_points = 0;  ///< input points inside a finger volume above the fingertips
  int gap_points = 0;  ///< input points between the fingers (contact region), above the fingertips
  /// Input points in the middle of the gap, above the fingertips: for a
  /// parallel hand the slab of the contact region within kCentreSlab of the
  /// opening (at least 2 mm) of its centre; for other hands gap_points.
  int centre_points = 0;
  static constexpr double kCentreSlab = 0.05;
  /// True when no input point lies in a finger volume.
  bool collisionFree() const { return finger_points == 0; }
  /// True when the fingers close on seen material at the grasp's centre, not
  /// on unseen space (the gap between two parts, a dark part the sensor missed).
  bool closesOnPoints() const { return centre_points > 0; }
};

/// @brief The input points binned over the plane of the approach; checks finger volumes.
///
/// A finger volume is the finger polygon at the grasp's state, swept along the
/// approach axis from the fingertip (h − w) upwards without limit. A point is
/// inside if its in-plane position lies inside the polygon shrunk by
/// `margin_m` and it lies higher than `margin_m` above the fingertip.
class GraspVerifier {
 public:
  /// @param cloud  the input points, camera frame, metres (null = no points).
  ///               Points with a non-finite coordinate or one beyond 1e6 m
  ///               (sensor garbage) are ignored, the same points the height-map
  ///               projection ignores.
  /// @param indices region of interest, or null for all points
  /// @param hand   the hand whose finger volumes are checked
  /// @param margin_m  tolerance in metres (>= 0), see the class comment
  /// @throws std::invalid_argument for a negative or non-finite margin or an
  ///         index outside the cloud.
  GraspVerifier(pcl::PointCloud<pcl::PointXYZ>::ConstPtr cloud, const pcl::Indices* indices,
                const HandModel& hand, double margin_m = 0.0);
  ~GraspVerifier();
  /// Not copyable (owns the point grid).
  GraspVerifier(const GraspVerifier&) = delete;
  /// Not copyable (owns the point grid).
  GraspVerifier& operator=(const GraspVerifier&) = delete;

  /// Counts the points in the finger volumes and the gap of `grasp` (camera
  /// frame, metres, as Grasp). The points
  /// are projected onto the plane orthogonal to the grasp's approach axis (the
  /// grid is rebuilt when the axis changes). Serialised by an internal mutex.
  /// @throws std::invalid_argument for a grasp with non-finite pose or width,
  ///         or one so large that its finger polygons are not finite.
  GraspCheck check(const Grasp& grasp) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace graspability
