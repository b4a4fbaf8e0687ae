/// @file hand/hand_model.cpp
/// @brief Metric hand models (parallel, three-finger, polygon): geometry and
///        checks. The hand files (YAML) are read and written in hand_yaml.cpp.

#include <graspability/hand/hand_model.h>

#include "detail/angles.h"
#include "detail/format.h"
#include "detail/polygon.h"
#include "hand/hand_limits.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace graspability {
namespace {

using detail::kMaxFingers;
using detail::kMaxPolygonVertices;
using detail::kMaxTotalVertices;
using detail::kPi;
using detail::kTwoPi;

std::string formatNumber(double v) { return detail::formatShortest(v); }

[[noreturn]] void throwArg(const std::string& where, const std::string& what) {
  throw std::invalid_argument("graspability::HandModel::" + where + ": " + what);
}

void requirePositive(const std::string& where, const char* name, double value, const char* unit) {
  if (!std::isfinite(value) || value <= 0.0) {
    throwArg(where, std::string(name) + " must be a positive finite number of " + unit + ", got " +
                        formatNumber(value));
  }
}

void checkRanges(const std::string& where, double opening_min_m, double opening_max_m,
                 double insertion_depth_m) {
  requirePositive(where, "opening_min_m", opening_min_m, "metres");
  requirePositive(where, "opening_max_m", opening_max_m, "metres");
  requirePositive(where, "insertion_depth_m", insertion_depth_m, "metres");
  if (opening_min_m > opening_max_m) {
    throwArg(where, "opening_min_m (" + formatNumber(opening_min_m) +
                        ") must not exceed opening_max_m (" + formatNumber(opening_max_m) + ")");
  }
}

/// Hands reach at most this far from their centre (at the widest opening):
/// larger sizes are unit mistakes, and far larger ones overflow the geometry
/// (a finger 1e230 m wide has an infinite radius).
constexpr double kMaxHandRadius_m = 100.0;

void checkSize(const std::string& where, double max_radius_m) {
  if (!std::isfinite(max_radius_m) || max_radius_m > kMaxHandRadius_m) {
    throwArg(where, "the hand reaches " + formatNumber(max_radius_m) +
                        " m from its centre at its widest opening; at most " +
                        formatNumber(kMaxHandRadius_m) +
                        " m is supported (a unit mistake? hand files give millimetres)");
  }
}

/// Cross product z of (b − a) × (c − a).
double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

/// Convex hull, counter-clockwise, no collinear points (Andrew's monotone chain).
/// Hand-written because cv::convexHull works in float/int and this is a dozen lines.
Polygon2d convexHull(Polygon2d points) {
  std::sort(points.begin(), points.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  Polygon2d hull(2 * points.size());
  std::size_t k = 0;
  for (const auto& p : points) {  // lower hull
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0) --k;
    hull[k++] = p;
  }
  for (std::size_t i = points.size() - 1, t = k + 1; i-- > 0;) {  // upper hull
    while (k >= t && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

/// Do the closed segments p1p2 and q1q2 intersect properly (cross at interior points)?
bool segmentsCross(const Eigen::Vector2d& p1, const Eigen::Vector2d& p2, const Eigen::Vector2d& q1,
                   const Eigen::Vector2d& q2) {
  const double d1 = cross(q1, q2, p1), d2 = cross(q1, q2, p2);
  const double d3 = cross(p1, p2, q1), d4 = cross(p1, p2, q2);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

/// Validates one finger; `label` names it in messages ("finger 1").
void checkFinger(const std::string& where, const Finger& f, const std::string& label) {
  if (!std::isfinite(f.direction_rad)) {
    throwArg(where, label + ": direction_rad must be finite, got " + formatNumber(f.direction_rad));
  }
  if (!std::isfinite(f.contact_breadth_m) || f.contact_breadth_m <= 0) {
    throwArg(where, label + ": contact_breadth_m must be a positive finite number of metres, got " +
                        formatNumber(f.contact_breadth_m));
  }
  const Polygon2d& poly = f.polygon_m;
  if (poly.size() < 3) {
    throwArg(where,
             label + ": polygon needs at least 3 vertices, got " + std::to_string(poly.size()));
  }
  if (poly.size() > kMaxPolygonVertices) {
    throwArg(where, label + ": polygon has " + std::to_string(poly.size()) + " vertices; at most " +
                        std::to_string(kMaxPolygonVertices) +
                        " are supported (simplify the outline)");
  }
  for (std::size_t i = 0; i < poly.size(); ++i) {
    if (!poly[i].allFinite()) {
      throwArg(where, label + ": polygon vertex " + std::to_string(i) + " is not finite");
    }
    if (poly[i].x() < 0.0) {
      throwArg(where, label + ": polygon vertex " + std::to_string(i) +
                          " has x = " + formatNumber(poly[i].x()) +
                          " m < 0; finger polygons must lie at x >= 0 in the finger frame "
                          "(outside the gap; x = 0 is the contact face)");
    }
  }
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // adjacent through the closing edge
      if (segmentsCross(poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n])) {
        throwArg(where, label + ": polygon is not simple (edge " + std::to_string(i) +
                            " crosses edge " + std::to_string(j) + ")");
      }
    }
  }
  double extent = 0;
  for (const auto& p : poly) extent = std::max(extent, p.norm());
  if (std::abs(polygonArea(poly)) <= 1e-12 * extent * extent) {
    throwArg(where, label + ": polygon has zero area");
  }
}

/// Same polygon up to a cyclic shift or reversal of the vertex order?
bool samePolygon(const Polygon2d& a, const Polygon2d& b, double tol) {
  if (a.size() != b.size()) return false;
  const std::size_t n = a.size();
  for (int dir : {1, -1}) {
    for (std::size_t shift = 0; shift < n; ++shift) {
      bool ok = true;
      for (std::size_t i = 0; i < n && ok; ++i) {
        const std::size_t j = dir == 1 ? (shift + i) % n : (shift + n - i) % n;
        ok = (a[i] - b[j]).norm() <= tol;
      }
      if (ok) return true;
    }
  }
  return false;
}

bool nearlyEqual(double a, double b) {
  if (a == b) return true;
  return std::abs(a - b) <= 1e-12 * std::max({std::abs(a), std::abs(b), 1e-3});
}

Eigen::Vector2d unit(double angle_rad) { return {std::cos(angle_rad), std::sin(angle_rad)}; }

}  // namespace

// ---------------------------------------------------------------------------

double polygonArea(const Polygon2d& polygon) {
  return detail::shoelaceArea(
      polygon, [](const Eigen::Vector2d& v) { return v.x(); },
      [](const Eigen::Vector2d& v) { return v.y(); });
}

HandModel HandModel::withMinGripDepth(double depth_m) const {
  if (!std::isfinite(depth_m) || depth_m < 0.0 || depth_m > insertion_depth_m_ * (1 + 1e-12)) {
    throw std::invalid_argument("graspability::HandModel::withMinGripDepth: min_grip_depth_m = " +
                                formatNumber(depth_m) + " must be in (0, insertion depth " +
                                formatNumber(insertion_depth_m_) + "] metres (0: default)");
  }
  HandModel h = *this;
  h.min_grip_depth_m_ = std::min(depth_m, insertion_depth_m_);
  return h;
}

HandModel defaultParallelHand() { return HandModel::parallel(0.010, 0.020, 0.020, 0.060, 0.030); }

HandModel HandModel::rectangularFingers(const char* where, HandType type, int fingers,
                                        double finger_width_m, double finger_breadth_m,
                                        double opening_min_m, double opening_max_m,
                                        double insertion_depth_m) {
  requirePositive(where, "finger_width_m", finger_width_m, "metres");
  requirePositive(where, "finger_breadth_m", finger_breadth_m, "metres");
  checkRanges(where, opening_min_m, opening_max_m, insertion_depth_m);
  HandModel h;
  h.type_ = type;
  const double b2 = finger_breadth_m / 2;
  const Polygon2d rect = {{0, -b2}, {finger_width_m, -b2}, {finger_width_m, b2}, {0, b2}};
  // Directions i·2π/n (exactly 0 and π for two fingers), symmetry 2π/n.
  for (int i = 0; i < fingers; ++i)
    h.fingers_.push_back(Finger{i * kTwoPi / fingers, rect, finger_breadth_m});
  h.opening_min_m_ = opening_min_m;
  h.opening_max_m_ = opening_max_m;
  h.insertion_depth_m_ = insertion_depth_m;
  h.symmetry_period_rad_ = kTwoPi / fingers;
  h.finger_width_m_ = finger_width_m;
  h.finger_breadth_m_ = finger_breadth_m;
  checkSize(where, h.maxRadius_m());
  return h;
}

HandModel HandModel::parallel(double finger_width_m, double finger_breadth_m, double opening_min_m,
                              double opening_max_m, double insertion_depth_m) {
  return rectangularFingers("parallel", HandType::Parallel, 2, finger_width_m, finger_breadth_m,
                            opening_min_m, opening_max_m, insertion_depth_m);
}

HandModel HandModel::threeFinger(double finger_width_m, double finger_breadth_m,
                                 double opening_min_m, double opening_max_m,
                                 double insertion_depth_m) {
  return rectangularFingers("threeFinger", HandType::ThreeFinger, 3, finger_width_m,
                            finger_breadth_m, opening_min_m, opening_max_m, insertion_depth_m);
}

HandModel HandModel::polygon(std::vector<Finger> fingers, double opening_min_m,
                             double opening_max_m, double insertion_depth_m,
                             double symmetry_period_rad) {
  const std::string where = "polygon";
  if (fingers.empty()) throwArg(where, "the finger list is empty (need at least one finger)");
  if (fingers.size() > kMaxFingers) {
    throwArg(where, "the hand has " + std::to_string(fingers.size()) + " fingers; at most " +
                        std::to_string(kMaxFingers) + " are supported");
  }
  std::size_t total_vertices = 0;
  for (const Finger& f : fingers) total_vertices += f.polygon_m.size();
  if (total_vertices > kMaxTotalVertices) {
    throwArg(where, "the fingers have " + std::to_string(total_vertices) +
                        " vertices in total; at most " + std::to_string(kMaxTotalVertices) +
                        " are supported (simplify the outlines)");
  }
  for (std::size_t i = 0; i < fingers.size(); ++i) {
    checkFinger(where, fingers[i], "finger " + std::to_string(i));
  }
  checkRanges(where, opening_min_m, opening_max_m, insertion_depth_m);
  if (!std::isfinite(symmetry_period_rad) || symmetry_period_rad <= 0 ||
      symmetry_period_rad > kTwoPi * (1 + 1e-12)) {
    throwArg(where,
             "symmetry_period_rad must be in (0, 2π], got " + formatNumber(symmetry_period_rad));
  }
  const double turns = kTwoPi / symmetry_period_rad;
  if (std::abs(turns - std::round(turns)) > 1e-6) {
    throwArg(where, "symmetry_period_rad must divide 2π (2π/P an integer), got " +
                        formatNumber(symmetry_period_rad) + " (2π/P = " + formatNumber(turns) +
                        ")");
  }
  // The hand must map onto itself when rotated by P: every finger rotated by P
  // must be another finger with the same shape.
  if (std::round(turns) > 1) {
    double scale = 0;
    for (const auto& f : fingers) {
      for (const auto& p : f.polygon_m) scale = std::max(scale, p.norm());
    }
    const double tol = 1e-9 * std::max(scale, 1e-3);
    for (std::size_t i = 0; i < fingers.size(); ++i) {
      bool found = false;
      for (std::size_t j = 0; j < fingers.size() && !found; ++j) {
        found =
            std::abs(detail::wrapAngleDifference(fingers[i].direction_rad + symmetry_period_rad -
                                                 fingers[j].direction_rad)) < 1e-9 &&
            std::abs(fingers[i].contact_breadth_m - fingers[j].contact_breadth_m) <= tol &&
            samePolygon(fingers[i].polygon_m, fingers[j].polygon_m, tol);
      }
      if (!found) {
        throwArg(where, "the hand is not symmetric under symmetry_period_rad = " +
                            formatNumber(symmetry_period_rad) + ": finger " + std::to_string(i) +
                            " rotated by it matches no finger with the same polygon and contact "
                            "breadth (use 2π if the hand has no rotational symmetry)");
      }
    }
  }
  HandModel h;
  h.type_ = HandType::Polygon;
  h.opening_min_m_ = opening_min_m;
  h.opening_max_m_ = opening_max_m;
  h.insertion_depth_m_ = insertion_depth_m;
  h.symmetry_period_rad_ = symmetry_period_rad;
  for (const auto& f : fingers) {
    for (const auto& p : f.polygon_m) h.finger_width_m_ = std::max(h.finger_width_m_, p.x());
    h.finger_breadth_m_ = std::max(h.finger_breadth_m_, f.contact_breadth_m);
  }
  h.fingers_ = std::move(fingers);
  checkSize(where, h.maxRadius_m());
  return h;
}

std::string HandModel::typeName() const {
  switch (type_) {
    case HandType::Parallel:
      return "parallel";
    case HandType::ThreeFinger:
      return "three_finger";
    case HandType::Polygon:
      return "polygon";
  }
  return "unknown";
}

std::vector<Polygon2d> HandModel::fingerPolygons(const HandState& s) const {
  std::vector<Polygon2d> out;
  out.reserve(fingers_.size());
  for (const auto& f : fingers_) {
    const double a = f.direction_rad + s.angle_rad;
    const Eigen::Vector2d u = unit(a), v(-u.y(), u.x());
    Polygon2d p;
    p.reserve(f.polygon_m.size());
    for (const auto& q : f.polygon_m)
      p.push_back((0.5 * s.opening_width_m + q.x()) * u + q.y() * v);
    out.push_back(std::move(p));
  }
  return out;
}

Polygon2d HandModel::contactPolygon(const HandState& s) const {
  Polygon2d ends;
  ends.reserve(2 * fingers_.size());
  for (const auto& f : fingers_) {
    const Eigen::Vector2d u = unit(f.direction_rad + s.angle_rad), v(-u.y(), u.x());
    const Eigen::Vector2d c = 0.5 * s.opening_width_m * u;
    ends.push_back(c - 0.5 * f.contact_breadth_m * v);
    ends.push_back(c + 0.5 * f.contact_breadth_m * v);
  }
  return convexHull(std::move(ends));
}

std::vector<Eigen::Vector2d> HandModel::fingertipPositions(const HandState& s) const {
  std::vector<Eigen::Vector2d> out;
  out.reserve(fingers_.size());
  for (const auto& f : fingers_)
    out.push_back(0.5 * s.opening_width_m * unit(f.direction_rad + s.angle_rad));
  return out;
}

double HandModel::maxRadius_m() const {
  const HandState s{opening_max_m_, 0.0};
  double r = 0;
  for (const auto& poly : fingerPolygons(s)) {
    for (const auto& p : poly) r = std::max(r, p.norm());
  }
  for (const auto& p : contactPolygon(s)) r = std::max(r, p.norm());
  return r;
}

bool HandModel::operator==(const HandModel& o) const {
  if (type_ != o.type_ || fingers_.size() != o.fingers_.size()) return false;
  if (!nearlyEqual(opening_min_m_, o.opening_min_m_) ||
      !nearlyEqual(opening_max_m_, o.opening_max_m_) ||
      !nearlyEqual(insertion_depth_m_, o.insertion_depth_m_) ||
      !nearlyEqual(minGripDepth_m(), o.minGripDepth_m()) ||
      !nearlyEqual(symmetry_period_rad_, o.symmetry_period_rad_) ||
      !nearlyEqual(finger_width_m_, o.finger_width_m_) ||
      !nearlyEqual(finger_breadth_m_, o.finger_breadth_m_)) {
    return false;
  }
  for (std::size_t i = 0; i < fingers_.size(); ++i) {
    const Finger& a = fingers_[i];
    const Finger& b = o.fingers_[i];
    if (!nearlyEqual(a.direction_rad, b.direction_rad) ||
        !nearlyEqual(a.contact_breadth_m, b.contact_breadth_m) ||
        a.polygon_m.size() != b.polygon_m.size()) {
      return false;
    }
    for (std::size_t k = 0; k < a.polygon_m.size(); ++k) {
      if (!nearlyEqual(a.polygon_m[k].x(), b.polygon_m[k].x()) ||
          !nearlyEqual(a.polygon_m[k].y(), b.polygon_m[k].y())) {
        return false;
      }
    }
  }
  return true;
}

}  // namespace graspability
