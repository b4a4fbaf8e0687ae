/// @file ranking/grasp_verifier.cpp
/// @brief 3D check of grasps against the input points: a 2D kd-tree (PCL's
///        KdTreeFLANN on plane coordinates (u, v, 0)) over the points projected
///        onto the plane orthogonal to the approach axis, heights kept aside;
///        each finger volume is an infinite prism above the fingertip.

#include <graspability/ranking/grasp_verifier.h>

#include <graspability/detail/points.h>

#include "ranking/grasp_frame.h"

#include <pcl/kdtree/kdtree_flann.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace graspability {
namespace {

/// Distance from p to the segment [a, b] (2D).
double segmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

}  // namespace

struct GraspVerifier::Impl {
  HandModel hand;
  double margin_m = 0.0;
  std::vector<Eigen::Vector3d> points;  ///< finite ROI points, camera frame

  // Projection for one approach axis, rebuilt when a grasp has another axis.
  std::mutex mutex;
  bool projected = false;
  Eigen::Vector3d approach = Eigen::Vector3d::Zero(), axis_u, axis_v;
  pcl::PointCloud<pcl::PointXYZ>::Ptr plane_cloud;  ///< (u, v, 0) of every point
  std::vector<double> heights;                      ///< −p·a of every point
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;

  explicit Impl(const HandModel& h) : hand(h) {}

  void project(const Eigen::Vector3d& a) {
    approach = a;
    axis_u = a.unitOrthogonal();
    axis_v = a.cross(axis_u);
    // pcl::make_shared: allocated and freed by the same allocator wherever the
    // last reference drops (PCL's own code may release it).
    plane_cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    plane_cloud->reserve(points.size());
    heights.clear();
    heights.reserve(points.size());
    for (const auto& p : points) {
      plane_cloud->push_back(pcl::PointXYZ(static_cast<float>(p.dot(axis_u)),
                                           static_cast<float>(p.dot(axis_v)), 0.0f));
      heights.push_back(-p.dot(a));
    }
    if (!plane_cloud->empty()) tree.setInputCloud(plane_cloud);
    projected = true;
  }

  Eigen::Vector2d toPlane(const Eigen::Vector3d& p) const { return {p.dot(axis_u), p.dot(axis_v)}; }

  /// Points inside `polygon` (plane coordinates) shrunk by the margin and
  /// higher than `tip_height + margin`.
  int countInPrism(const std::vector<Eigen::Vector2d>& polygon, double tip_height) {
    if (plane_cloud->empty() || polygon.size() < 3) return 0;
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (const auto& v : polygon) centre += v;
    centre /= static_cast<double>(polygon.size());
    double radius = 0.0;
    for (const auto& v : polygon) radius = std::max(radius, (v - centre).norm());
    std::vector<cv::Point2f> contour;
    for (const auto& v : polygon) contour.emplace_back(static_cast<float>(v.x()), static_cast<float>(v.y()));
    pcl::Indices found;
    std::vector<float> sq_dist;
    const pcl::PointXYZ query(static_cast<float>(centre.x()), static_cast<float>(centre.y()), 0.0f);
    // Small slack for the float plane coordinates; containment is tested exactly below.
    tree.radiusSearch(query, radius * (1.0 + 1e-6) + 1e-6, found, sq_dist);
    int count = 0;
    for (const auto i : found) {
      if (!(heights[i] > tip_height + margin_m)) continue;
      const Eigen::Vector2d p = toPlane(points[i]);
      // Inside or on the boundary (OpenCV's test; a point on a finger's edge collides).
      const cv::Point2f q(static_cast<float>(p.x()), static_cast<float>(p.y()));
      if (cv::pointPolygonTest(contour, q, false) < 0) continue;
      if (margin_m > 0.0) {
        bool deep = true;
        for (std::size_t k = 0, j = polygon.size() - 1; k < polygon.size() && deep; j = k++) {
          deep = segmentDistance(p, polygon[j], polygon[k]) >= margin_m;
        }
        if (!deep) continue;
      }
      ++count;
    }
    return count;
  }
};

GraspVerifier::GraspVerifier(pcl::PointCloud<pcl::PointXYZ>::ConstPtr cloud,
                             const pcl::Indices* indices, const HandModel& hand, double margin_m)
    : impl_(std::make_unique<Impl>(hand)) {
  if (!std::isfinite(margin_m) || margin_m < 0.0) {
    std::ostringstream s;
    s << "graspability::GraspVerifier: margin_m = " << margin_m << " must be finite and >= 0";
    throw std::invalid_argument(s.str());
  }
  impl_->margin_m = margin_m;
  if (!cloud) return;
  // Same usable points as the height map: finite and within kMaxCoordinateM.
  // Beyond it (sensor garbage up to FLT_MAX) the plane coordinates overflow
  // float and FLANN's kd-tree construction aborts.
  auto add = [&](const pcl::PointXYZ& p) {
    if (detail::usablePoint(p)) impl_->points.emplace_back(p.x, p.y, p.z);
  };
  if (indices) {
    for (const auto i : *indices) {
      if (i < 0 || static_cast<std::size_t>(i) >= cloud->size()) {
        std::ostringstream s;
        s << "graspability::GraspVerifier: index " << i << " is outside the cloud of "
          << cloud->size() << " points";
        throw std::invalid_argument(s.str());
      }
      add((*cloud)[i]);
    }
  } else {
    for (const auto& p : *cloud) add(p);
  }
}

GraspVerifier::~GraspVerifier() = default;

GraspCheck GraspVerifier::check(const Grasp& grasp) const {
  GraspCheck result;
  Impl& impl = *impl_;
  if (impl.points.empty()) return result;
  if (!grasp.rotation.allFinite() || !grasp.position_m.allFinite() ||
      !std::isfinite(grasp.opening_width_m)) {
    throw std::invalid_argument("graspability::GraspVerifier::check: the grasp is not finite");
  }
  const Eigen::Vector3d a = grasp.approach().normalized();
  std::lock_guard<std::mutex> lock(impl.mutex);
  if (!impl.projected || (impl.approach - a).norm() > 1e-9) impl.project(a);

  Eigen::Vector3d ex, ey;
  detail::graspHandAxes(grasp, impl.hand, ex, ey);
  const double tip_height = -grasp.position_m.dot(a);
  auto toPlane = [&](const Polygon2d& hand_polygon) {
    std::vector<Eigen::Vector2d> out;
    out.reserve(hand_polygon.size());
    for (const auto& v : hand_polygon) {
      out.push_back(impl.toPlane(detail::graspHandPoint(grasp, ex, ey, v)));
    }
    return out;
  };
  const HandState state{grasp.opening_width_m, 0.0};  // the rotation carries θ
  for (const auto& finger : impl.hand.fingerPolygons(state)) {
    result.finger_points += impl.countInPrism(toPlane(finger), tip_height);
  }
  result.gap_points = impl.countInPrism(toPlane(impl.hand.contactPolygon(state)), tip_height);
  return result;
}

}  // namespace graspability
