/// @file templates/template_bank.cpp
/// @brief Exact area-coverage rasterisation of the contact (H_t) and collision
///        (H_c) templates of a hand state (d, θ).

#include <graspability/templates/template_bank.h>

#include "detail/polygon.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace graspability {
namespace {

constexpr int kMaxTemplateSide_px = 4097;

struct Pt {
  double x, y;
};

/// Sutherland–Hodgman clip of `in` against one axis-aligned half plane:
/// keeps coord(p) >= bound when `keep_greater`, else coord(p) <= bound;
/// coord is x when `along_x`, else y. Works for any simple subject polygon as
/// far as the (signed) area of the result is concerned.
void clipHalfPlane(const std::vector<Pt>& in, std::vector<Pt>& out, bool along_x, double bound,
                   bool keep_greater) {
  out.clear();
  const std::size_t n = in.size();
  if (n == 0) return;
  auto dist = [&](const Pt& p) {
    const double c = along_x ? p.x : p.y;
    return keep_greater ? c - bound : bound - c;
  };
  Pt prev = in[n - 1];
  double dprev = dist(prev);
  for (std::size_t i = 0; i < n; ++i) {
    const Pt& cur = in[i];
    const double dcur = dist(cur);
    if ((dcur >= 0) != (dprev >= 0)) {
      const double t = dprev / (dprev - dcur);
      Pt q{prev.x + t * (cur.x - prev.x), prev.y + t * (cur.y - prev.y)};
      // Put the crossing exactly on the boundary (avoids drift of 1 ulp).
      (along_x ? q.x : q.y) = bound;
      out.push_back(q);
    }
    if (dcur >= 0) out.push_back(cur);
    prev = cur;
    dprev = dcur;
  }
}

/// Whether `poly` is convex: its vertices, without repeats (consecutive, or
/// the last equal to the first), turn one way only (collinear ones allowed,
/// a reversal along one line not) and once around in all (a star polygon
/// turns the same way at each vertex but twice or more around).
bool isConvex(const std::vector<Pt>& poly) {
  std::vector<Pt> v;
  v.reserve(poly.size());
  for (const Pt& p : poly) {
    if (v.empty() || p.x != v.back().x || p.y != v.back().y) v.push_back(p);
  }
  while (v.size() > 1 && v.front().x == v.back().x && v.front().y == v.back().y) v.pop_back();
  const std::size_t n = v.size();
  if (n < 3) return false;
  int sign = 0;
  double turned = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Pt& a = v[i];
    const Pt& b = v[(i + 1) % n];
    const Pt& c = v[(i + 2) % n];
    const double ux = b.x - a.x, uy = b.y - a.y, wx = c.x - b.x, wy = c.y - b.y;
    const double cross = ux * wy - uy * wx, dot = ux * wx + uy * wy;
    if (cross == 0.0 && dot < 0.0) return false;  // back along the same line
    const int s = cross > 0 ? 1 : cross < 0 ? -1 : 0;
    if (s != 0 && sign != 0 && s != sign) return false;
    if (s != 0) sign = s;
    turned += std::atan2(cross, dot);
  }
  constexpr double kTwoPi = 6.283185307179586;
  return sign != 0 && std::abs(std::abs(turned) - kTwoPi) < 1e-6;
}

double signedArea(const std::vector<Pt>& p) {
  return detail::shoelaceArea(
      p, [](const Pt& v) { return v.x; }, [](const Pt& v) { return v.y; });
}

}  // namespace

void rasterizePolygon(const Polygon2d& polygon_px, cv::Mat& image) {
  if (image.type() != CV_32FC1) {
    throw std::invalid_argument(
        "graspability::rasterizePolygon: image must be CV_32FC1, got type " +
        std::to_string(image.type()));
  }
  if (polygon_px.size() < 3 || image.empty()) return;
  std::vector<Pt> poly;
  poly.reserve(polygon_px.size());
  double min_x = polygon_px[0].x(), max_x = min_x, min_y = polygon_px[0].y(), max_y = min_y;
  for (const auto& v : polygon_px) {
    if (!v.allFinite()) {
      throw std::invalid_argument("graspability::rasterizePolygon: polygon vertex is not finite");
    }
    poly.push_back({v.x(), v.y()});
    min_x = std::min(min_x, v.x());
    max_x = std::max(max_x, v.x());
    min_y = std::min(min_y, v.y());
    max_y = std::max(max_y, v.y());
  }
  // Pixel c spans [c − 0.5, c + 0.5].
  const double cols = image.cols, rows = image.rows;
  const double r0d = std::max(0.0, std::floor(min_y + 0.5));
  const double r1d = std::min(rows - 1, std::ceil(max_y - 0.5));
  if (r0d > r1d ||
      std::max(0.0, std::floor(min_x + 0.5)) > std::min(cols - 1, std::ceil(max_x - 0.5))) {
    return;  // entirely outside the image
  }
  const int r0 = static_cast<int>(r0d), r1 = static_cast<int>(r1d);

  // A convex polygon covers the cells of a row whose square lies between
  // both of the row's edges' crossings whole: area 1, without clipping.
  const bool convex = isConvex(poly);
  std::vector<Pt> tmp, strip, cell_tmp, cell;
  tmp.reserve(poly.size() + 4);
  strip.reserve(poly.size() + 4);
  cell_tmp.reserve(poly.size() + 8);
  cell.reserve(poly.size() + 8);
  for (int r = r0; r <= r1; ++r) {
    clipHalfPlane(poly, tmp, false, r - 0.5, true);
    clipHalfPlane(tmp, strip, false, r + 0.5, false);
    if (strip.size() < 3) continue;
    double sx0 = strip[0].x, sx1 = sx0;
    for (const auto& p : strip) {
      sx0 = std::min(sx0, p.x);
      sx1 = std::max(sx1, p.x);
    }
    const double c0d = std::max(0.0, std::floor(sx0 + 0.5));
    const double c1d = std::min(cols - 1, std::ceil(sx1 - 0.5));
    if (c0d > c1d) continue;
    // With a convex polygon, the strip's vertices on the row's lower and upper
    // edges (the crossings are put exactly on them) span where it covers the
    // whole height of the row; a cell a hair inside that is covered whole.
    double full_lo = 1.0, full_hi = 0.0;  // empty
    if (convex) {
      double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
      for (const auto& p : strip) {
        for (int e = 0; e < 2; ++e) {
          if (p.y == r - 0.5 + e) {
            lo[e] = std::min(lo[e], p.x);
            hi[e] = std::max(hi[e], p.x);
          }
        }
      }
      full_lo = std::max(lo[0], lo[1]) + 1e-9;
      full_hi = std::min(hi[0], hi[1]) - 1e-9;
    }
    float* row = image.ptr<float>(r);
    for (int c = static_cast<int>(c0d); c <= static_cast<int>(c1d); ++c) {
      if (c - 0.5 >= full_lo && c + 0.5 <= full_hi) {
        row[c] = std::min(1.0f, row[c] + 1.0f);
        continue;
      }
      clipHalfPlane(strip, cell_tmp, true, c - 0.5, true);
      clipHalfPlane(cell_tmp, cell, true, c + 0.5, false);
      const double a = std::abs(signedArea(cell));
      if (a > 0) row[c] = std::min(1.0f, row[c] + static_cast<float>(a));
    }
  }
}

TemplateBank::TemplateBank(const HandModel& hand, double resolution_m)
    : hand_(hand), resolution_m_(resolution_m), radius_px_(0) {
  if (!std::isfinite(resolution_m) || resolution_m <= 0) {
    throw std::invalid_argument(
        "graspability::TemplateBank: resolution_m must be a positive finite number of metres per "
        "cell, got " +
        std::to_string(resolution_m));
  }
  const double radius_cells = hand_.maxRadius_m() / resolution_m;
  const double max_radius_px = (kMaxTemplateSide_px - 1) / 2;  // 2R + 1 <= 4097
  if (!std::isfinite(radius_cells) || std::ceil(radius_cells) + 1 > max_radius_px) {
    const double side = 2 * (std::ceil(radius_cells) + 1) + 1;
    throw std::invalid_argument(
        "graspability::TemplateBank: templates of this hand (radius " +
        std::to_string(hand_.maxRadius_m()) + " m) at resolution " + std::to_string(resolution_m) +
        " m/cell would be " + std::to_string(side) + " px on a side; the limit is " +
        std::to_string(kMaxTemplateSide_px) + " px (use a coarser resolution or a smaller hand)");
  }
  radius_px_ = static_cast<int>(std::ceil(radius_cells)) + 1;
}

TemplatePair TemplateBank::render(const HandState& state) const {
  TemplatePair out;
  render(state, out.contact, out.collision);
  return out;
}

void TemplateBank::render(const HandState& state, cv::Mat& contact, cv::Mat& collision) const {
  if (!std::isfinite(state.opening_width_m) || !std::isfinite(state.angle_rad)) {
    throw std::invalid_argument(
        "graspability::TemplateBank::render: state must be finite, got d = " +
        std::to_string(state.opening_width_m) + " m, θ = " + std::to_string(state.angle_rad) +
        " rad");
  }
  const int n = size_px();
  contact.create(n, n, CV_32FC1);
  collision.create(n, n, CV_32FC1);
  contact.setTo(0);
  collision.setTo(0);
  const double inv = 1.0 / resolution_m_;
  const double c = radius_px_;
  auto toPixels = [&](Polygon2d p) {
    for (auto& v : p) v = Eigen::Vector2d(v.x() * inv + c, v.y() * inv + c);
    return p;
  };
  rasterizePolygon(toPixels(hand_.contactPolygon(state)), contact);
  for (const auto& finger : hand_.fingerPolygons(state))
    rasterizePolygon(toPixels(finger), collision);
}

}  // namespace graspability
