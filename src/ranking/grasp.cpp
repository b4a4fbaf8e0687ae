/// @file ranking/grasp.cpp
/// @brief Back-projection of height-map candidates into camera-frame grasps
///        (docs/method.md, "Frames and grasps") and non-maximum suppression.

#include "ranking/candidates.h"
#include <graspability/ranking/grasp.h>

#include "ranking/grasp_frame.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace graspability {

std::vector<Eigen::Vector3d> Grasp::fingertips(const HandModel& hand) const {
  Eigen::Vector3d ex, ey;
  detail::graspHandAxes(*this, hand, ex, ey);
  // Unrotated hand frame: the grasp's rotation already carries θ.
  const auto tips = hand.fingertipPositions(HandState{opening_width_m, 0.0});
  std::vector<Eigen::Vector3d> out;
  out.reserve(tips.size());
  for (const auto& t : tips) out.push_back(detail::graspHandPoint(*this, ex, ey, t));
  return out;
}

std::vector<std::vector<Eigen::Vector3d>> Grasp::fingerPrisms(const HandModel& hand,
                                                              double height_m) const {
  Eigen::Vector3d ex, ey;
  detail::graspHandAxes(*this, hand, ex, ey);
  std::vector<std::vector<Eigen::Vector3d>> out;
  for (const Polygon2d& poly : hand.fingerPolygons(HandState{opening_width_m, 0.0})) {
    std::vector<Eigen::Vector3d> prism;
    prism.reserve(2 * poly.size());
    for (const Eigen::Vector2d& c : poly) prism.push_back(detail::graspHandPoint(*this, ex, ey, c));
    for (std::size_t i = 0; i < poly.size(); ++i) prism.push_back(prism[i] - height_m * approach());
    out.push_back(std::move(prism));
  }
  return out;
}

Eigen::Isometry3d Grasp::pose() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rotation;
  t.translation() = position_m;
  return t;
}

std::string rigidTransformProblem(const Eigen::Matrix4d& m) {
  if (!m.allFinite()) return "it holds a value that is not a finite number";
  if (m.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) {
    std::ostringstream os;
    os << "its last row is " << m(3, 0) << " " << m(3, 1) << " " << m(3, 2) << " " << m(3, 3)
       << ", not 0 0 0 1";
    return os.str();
  }
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double orth = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orth > 1e-4) {
    std::ostringstream os;
    os << "its rotation is not orthonormal (max |R^T R - I| = " << orth
       << "; a scaled or sheared matrix is not a pose)";
    return os.str();
  }
  if (r.determinant() < 0) return "its rotation is a reflection (determinant -1)";
  const double t = m.topRightCorner<3, 1>().norm();
  if (t > 100.0) {
    std::ostringstream os;
    os << "its translation is " << t << " m from the origin; poses are in metres (is it in mm?)";
    return os.str();
  }
  return "";
}

Grasp transformGrasp(const Grasp& grasp, const Eigen::Isometry3d& target_from_camera) {
  const std::string problem = rigidTransformProblem(target_from_camera.matrix());
  if (!problem.empty()) {
    throw std::invalid_argument(
        "graspability::transformGrasp: the transform is not a rigid "
        "transform in metres: " +
        problem);
  }
  Grasp out = grasp;
  out.position_m = target_from_camera * grasp.position_m;
  out.rotation = target_from_camera.linear() * grasp.rotation;
  return out;
}

Grasp backProject(const Candidate& candidate, const HeightMap& map, const HandModel& hand) {
  const HeightMapFrame& frame = map.frame;
  Grasp g;
  // The fingertips go w below the level, or less where they stop above the support.
  const double w = candidate.insertion_m > 0 ? candidate.insertion_m : hand.insertionDepth_m();
  // Response cell (r, c) is the hand centred on that cell's centre; candidate
  // col/row are continuous cell coordinates (centre = integer + 0.5), as cellToPoint expects.
  g.position_m = frame.cellToPoint(candidate.col, candidate.row, candidate.level_m - w);
  const double phi0 = hand.fingers().empty() ? 0.0 : hand.fingers().front().direction_rad;
  const Eigen::Vector3d closing =
      frame.planeDirection(candidate.state.angle_rad + phi0).normalized();
  const Eigen::Vector3d approach = frame.approach.normalized();
  const Eigen::Vector3d breadth = approach.cross(closing).normalized();
  g.rotation.col(0) = closing;
  g.rotation.col(1) = breadth;
  g.rotation.col(2) = approach;
  g.opening_width_m = candidate.state.opening_width_m;
  g.insertion_depth_m = w;
  g.level_m = candidate.level_m;
  g.score = candidate.score;
  g.angle_rad = candidate.state.angle_rad;
  g.pixel = Eigen::Vector2d(candidate.col, candidate.row);
  g.rank = 0;
  return g;
}

std::vector<Candidate> suppressNonMaxima(const std::vector<Candidate>& sorted_candidates,
                                         const HandModel& hand, const RankingParams& params,
                                         int max_count) {
  if (!std::isfinite(params.nms_distance_m)) {
    std::ostringstream s;
    s << "graspability::RankingParams::nms_distance_m = " << params.nms_distance_m
      << " is invalid: must be finite (<= 0 for automatic)";
    throw std::invalid_argument(s.str());
  }
  const double distance_m =
      params.nms_distance_m > 0.0 ? params.nms_distance_m : 0.5 * hand.openingMin_m();
  std::vector<Candidate> kept;
  if (max_count == 0) return kept;
  for (std::size_t i = 0; i < sorted_candidates.size(); ++i) {
    const Candidate& c = sorted_candidates[i];
    if (!std::isfinite(c.resolution_m) || c.resolution_m <= 0.0) {
      throw std::invalid_argument("graspability::suppressNonMaxima: candidate " +
                                  std::to_string(i) +
                                  " has resolution_m = " + std::to_string(c.resolution_m) +
                                  "; it must be the map's cell size (> 0)");
    }
    bool suppressed = false;
    for (const Candidate& k : kept) {
      if (!params.suppress) break;
      const double du = c.col * c.resolution_m - k.col * k.resolution_m;
      const double dv = c.row * c.resolution_m - k.row * k.resolution_m;
      if (du * du + dv * dv < distance_m * distance_m) {
        suppressed = true;
        break;
      }
    }
    if (suppressed) continue;
    kept.push_back(c);
    if (max_count > 0 && static_cast<int>(kept.size()) >= max_count) break;
  }
  return kept;
}

}  // namespace graspability
