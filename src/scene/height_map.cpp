/// @file scene/height_map.cpp
/// @brief HeightMapFrame / HeightMap helpers, plane axes and hole filling.

#include <graspability/scene/height_map.h>

#include <Eigen/Geometry>  // cross()

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace graspability {

Eigen::Vector3d HeightMapFrame::planeDirection(double angle_rad) const {
  return std::cos(angle_rad) * axis_u + std::sin(angle_rad) * axis_v;
}

int HeightMap::knownCells() const {
  if (height_m.empty()) return 0;
  int count = 0;
  for (int r = 0; r < height_m.rows; ++r) {
    const float* row = height_m.ptr<float>(r);
    for (int c = 0; c < height_m.cols; ++c)
      if (std::isfinite(row[c])) ++count;
  }
  return count;
}

bool HeightMap::heightRange(double& min_m, double& max_m) const {
  bool any = false;
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  for (int r = 0; r < height_m.rows; ++r) {
    const float* row = height_m.ptr<float>(r);
    for (int c = 0; c < height_m.cols; ++c) {
      if (!std::isfinite(row[c])) continue;
      any = true;
      lo = std::min(lo, static_cast<double>(row[c]));
      hi = std::max(hi, static_cast<double>(row[c]));
    }
  }
  if (any) {
    min_m = lo;
    max_m = hi;
  }
  return any;
}

void makePlaneAxes(const Eigen::Vector3d& approach, HeightMapFrame& frame) {
  const double norm = approach.norm();
  if (!approach.allFinite() || !std::isfinite(norm) || norm < 1e-12) {
    std::ostringstream msg;
    msg << "graspability::makePlaneAxes: approach axis (" << approach.x() << ", " << approach.y()
        << ", " << approach.z() << ") must be a finite non-zero vector";
    throw std::invalid_argument(msg.str());
  }
  const Eigen::Vector3d a = approach / norm;
  // Camera +x projected onto the plane; +y when x is (nearly) along the approach.
  Eigen::Vector3d u = Eigen::Vector3d::UnitX() - a.x() * a;
  if (u.norm() < 0.1) u = Eigen::Vector3d::UnitY() - a.y() * a;
  u.normalize();
  // u × (a × u) = a: right-handed. For a = +z this is exactly u = +x, v = +y.
  const Eigen::Vector3d v = a.cross(u);
  frame.approach = a;
  frame.axis_u = u;
  frame.axis_v = v.normalized();
}

void fillSmallHoles(HeightMap& map, int max_hole_px) {
  if (max_hole_px <= 0 || map.height_m.empty()) return;
  CV_Assert(map.height_m.type() == CV_32F);
  const float neg_inf = -std::numeric_limits<float>::infinity();
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  cv::Mat& h = map.height_m;
  for (int pass = 0; pass < max_hole_px; ++pass) {
    // known: 1 where finite; filled: NaN replaced by -inf so that dilate yields
    // the highest known neighbour (the centre cell is unknown, so it never wins).
    cv::Mat known(h.size(), CV_32F), filled(h.size(), CV_32F);
    bool any_unknown = false;
    for (int r = 0; r < h.rows; ++r) {
      const float* hr = h.ptr<float>(r);
      float* kr = known.ptr<float>(r);
      float* fr = filled.ptr<float>(r);
      for (int c = 0; c < h.cols; ++c) {
        const bool ok = std::isfinite(hr[c]);
        kr[c] = ok ? 1.f : 0.f;
        fr[c] = ok ? hr[c] : neg_inf;
        any_unknown |= !ok;
      }
    }
    if (!any_unknown) return;
    cv::Mat count, highest;
    cv::boxFilter(known, count, CV_32F, cv::Size(3, 3), cv::Point(-1, -1), false,
                  cv::BORDER_CONSTANT);
    cv::dilate(filled, highest, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT,
               cv::Scalar(neg_inf));
    bool changed = false;
    for (int r = 0; r < h.rows; ++r) {
      float* hr = h.ptr<float>(r);
      const float* kr = known.ptr<float>(r);
      const float* nr = count.ptr<float>(r);
      const float* mr = highest.ptr<float>(r);
      for (int c = 0; c < h.cols; ++c) {
        if (kr[c] != 0.f) continue;
        if (nr[c] >= 2.5f && std::isfinite(mr[c])) {  // at least 3 known neighbours
          hr[c] = mr[c];
          changed = true;
        }
      }
    }
    if (!changed) return;
  }
}

}  // namespace graspability
