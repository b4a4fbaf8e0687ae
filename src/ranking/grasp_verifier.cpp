/// @file ranking/grasp_verifier.cpp
/// @brief 3D check of grasps against the input points: the points projected
///        onto the plane orthogonal to the approach axis, binned in a uniform
///        grid over that plane (heights kept aside); each finger volume is an
///        infinite prism above the fingertip, its polygon's bounding box the
///        grid cells to test.

#include "ranking/grasp_verifier.h"

#include <graspability/detail/points.h>

#include "ranking/grasp_frame.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <utility>
#include <cmath>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace graspability {
namespace {

/// Distance from p to the segment [a, b] (2D).
double segmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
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
  std::vector<double> plane_u, plane_v;  ///< plane coordinates of every point
  std::vector<double> heights;           ///< −p·a of every point
  // A uniform grid over the plane coordinates: the points of cell (iu, iv)
  // are order[start[k] .. start[k + 1]) with k = iv · grid_u + iu. It spans
  // the bulk of the points (robustExtent()); the points beyond it (sensor
  // outliers) lie in its border cells, and queries beyond it read those.
  double grid_u0 = 0, grid_v0 = 0, cell_m = 1;
  int grid_u = 0, grid_v = 0;
  std::vector<int> start, order;

  explicit Impl(const HandModel& h) : hand(h) {}

  int cellU(double u) const { return cellIndex((u - grid_u0) / cell_m, grid_u); }
  int cellV(double v) const { return cellIndex((v - grid_v0) / cell_m, grid_v); }
  /// floor(x) clamped to [0, n − 1] before the cast (no overflow; NaN → 0).
  static int cellIndex(double x, int n) {
    if (!(x > 0.0)) return 0;
    return x < n - 1.0 ? static_cast<int>(x) : n - 1;
  }

  /// The 0.5 % and 99.5 % quantiles of `values`, from a regular subsample of
  /// at most about 16 k of them (a copy, partially sorted). They size the point
  /// grid only: points beyond them go to its edge cells, and every count is
  /// of the points themselves, so the grid's extent changes no result.
  static std::pair<double, double> robustExtent(const std::vector<double>& all) {
    const std::size_t stride = std::max<std::size_t>(1, all.size() / 16384);
    std::vector<double> values;
    values.reserve(all.size() / stride + 1);
    for (std::size_t i = 0; i < all.size(); i += stride) values.push_back(all[i]);
    const std::size_t n = values.size();
    const std::size_t lo = n / 200, hi = n - 1 - n / 200;
    std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(lo),
                     values.end());
    const double v_lo = values[lo];
    std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(hi),
                     values.end());
    return {v_lo, values[hi]};
  }

  void project(const Eigen::Vector3d& a) {
    approach = a;
    axis_u = a.unitOrthogonal();
    axis_v = a.cross(axis_u);
    const std::size_t n = points.size();
    plane_u.resize(n);
    plane_v.resize(n);
    heights.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d& p = points[i];
      plane_u[i] = p.dot(axis_u);
      plane_v[i] = p.dot(axis_v);
      heights[i] = -p.dot(a);
    }
    projected = true;
    if (n == 0) return;
    // About kPointsPerCell points per cell on average, at most kMaxCells a side.
    constexpr double kPointsPerCell = 8.0;
    constexpr int kMaxCells = 4096;
    const auto [u_lo, u_hi] = robustExtent(plane_u);
    const auto [v_lo, v_hi] = robustExtent(plane_v);
    const double du = u_hi - u_lo, dv = v_hi - v_lo;
    cell_m = std::sqrt(du * dv * kPointsPerCell / static_cast<double>(n));
    cell_m = std::max(cell_m, std::max(du, dv) / kMaxCells);
    if (!(cell_m > 0.0)) cell_m = 1.0;  // (nearly) all points at one place
    grid_u0 = u_lo;
    grid_v0 = v_lo;
    grid_u = std::min(kMaxCells, static_cast<int>(du / cell_m) + 1);
    grid_v = std::min(kMaxCells, static_cast<int>(dv / cell_m) + 1);
    // Counting sort of the points by cell.
    start.assign(static_cast<std::size_t>(grid_u) * grid_v + 1, 0);
    std::vector<int> cell_of(n);
    for (std::size_t i = 0; i < n; ++i) {
      cell_of[i] = cellV(plane_v[i]) * grid_u + cellU(plane_u[i]);
      ++start[static_cast<std::size_t>(cell_of[i]) + 1];
    }
    for (std::size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
    order.resize(n);
    std::vector<int> next(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      order[static_cast<std::size_t>(next[cell_of[i]]++)] = static_cast<int>(i);
  }

  Eigen::Vector2d toPlane(const Eigen::Vector3d& p) const { return {p.dot(axis_u), p.dot(axis_v)}; }

  /// Points inside `polygon` (plane coordinates) shrunk by the margin and
  /// higher than `tip_height + margin`.
  int countInPrism(const std::vector<Eigen::Vector2d>& polygon, double tip_height) const {
    if (order.empty() || polygon.size() < 3) return 0;
    Eigen::Vector2d lo = polygon.front(), hi = polygon.front();
    for (const auto& v : polygon) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    // Small slack for the float coordinates of OpenCV's containment test below.
    const double slack =
        1e-6 * (1.0 + std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff()));
    lo.array() -= slack;
    hi.array() += slack;
    if (!lo.allFinite() || !hi.allFinite()) {
      throw std::invalid_argument(
          "graspability::GraspVerifier::check: the grasp's finger or gap polygon is not finite "
          "(position or opening width too large)");
    }
    std::vector<cv::Point2f> contour;
    for (const auto& v : polygon)
      contour.emplace_back(static_cast<float>(v.x()), static_cast<float>(v.y()));
    const int iu0 = cellU(lo.x()), iu1 = cellU(hi.x()), iv0 = cellV(lo.y()), iv1 = cellV(hi.y());
    int count = 0;
    for (int iv = iv0; iv <= iv1; ++iv) {
      const std::size_t row = static_cast<std::size_t>(iv) * grid_u;
      for (int k = start[row + iu0]; k < start[row + iu1 + 1]; ++k) {
        const auto i = static_cast<std::size_t>(order[static_cast<std::size_t>(k)]);
        const Eigen::Vector2d p(plane_u[i], plane_v[i]);
        if (p.x() < lo.x() || p.x() > hi.x() || p.y() < lo.y() || p.y() > hi.y()) continue;
        if (!(heights[i] > tip_height + margin_m)) continue;
        // Inside or on the boundary (OpenCV's test; a point on a finger's edge collides).
        const cv::Point2f q(static_cast<float>(p.x()), static_cast<float>(p.y()));
        if (cv::pointPolygonTest(contour, q, false) < 0) continue;
        if (margin_m > 0.0) {
          bool deep = true;
          for (std::size_t a = 0, b = polygon.size() - 1; a < polygon.size() && deep; b = a++) {
            deep = segmentDistance(p, polygon[b], polygon[a]) >= margin_m;
          }
          if (!deep) continue;
        }
        ++count;
      }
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
  // Same usable points as the height map: finite and within kMaxCoordinateM
  // (sensor garbage up to FLT_MAX would stretch the point grid to uselessness).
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
  const Polygon2d gap = impl.hand.contactPolygon(state);
  result.gap_points = impl.countInPrism(toPlane(gap), tip_height);
  result.centre_points = result.gap_points;
  if (impl.hand.type() == HandType::Parallel && result.gap_points > 0) {
    // The gap's middle slab: the contact rectangle narrowed along the closing axis.
    const double half = std::max(0.002, GraspCheck::kCentreSlab * grasp.opening_width_m);
    Polygon2d slab;
    for (const Eigen::Vector2d& v : gap) slab.emplace_back(std::clamp(v.x(), -half, half), v.y());
    result.centre_points = impl.countInPrism(toPlane(slab), tip_height);
  }
  return result;
}

}  // namespace graspability
