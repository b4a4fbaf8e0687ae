/// @file container.cpp
/// @brief Support plane (RANSAC over the height map's cells) and container
///        tracing: floor region, convex outline, walls around it.

#include <graspability/scene/container.h>

#include "detail/simd.h"

#include <Eigen/Dense>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace graspability {
namespace {

void requirePositive(const char* field, double value) {
  if (!std::isfinite(value) || value <= 0.0) {
    std::ostringstream msg;
    msg << "graspability::ContainerParams::" << field << " = " << value
        << " is invalid: must be finite and > 0";
    throw std::invalid_argument(msg.str());
  }
}

/// The cells i in [first, last) of (x, y, z) on the plane n·p + d = 0 (|dist|
/// <= band) and, of the rest, those more than `below` under it, added to `on`
/// and `under`: dist as (n_x·x + n_y·y) + n_z·z + d, Eigen's order for
/// n.dot(p) + d, without branches (vectorised).
GRASPABILITY_SIMD_CLONES void countPlaneCells(const double* x, const double* y, const double* z,
                                              std::size_t first, std::size_t last, double nx,
                                              double ny, double nz, double d, double band,
                                              double below, int& on, int& under) {
  std::int64_t o = 0, u = 0;  // 64-bit, as the double lanes' compare masks
  for (std::size_t i = first; i < last; ++i) {
    const double dist = ((nx * x[i] + ny * y[i]) + nz * z[i]) + d;  // > 0: above the plane
    const double a = std::abs(dist);
    o += a <= band;
    u += static_cast<std::int64_t>(!(a <= band)) & static_cast<std::int64_t>(dist < -below);
  }
  on += static_cast<int>(o);
  under += static_cast<int>(u);
}

/// The parameters' checks: std::invalid_argument naming the first field out of range.
void checkParams(const ContainerParams& params) {
  requirePositive("plane_distance_m", params.plane_distance_m);
  requirePositive("below_tolerance_m", params.below_tolerance_m);
  requirePositive("min_wall_height_m", params.min_wall_height_m);
  requirePositive("max_tilt_rad", params.max_tilt_rad);
  if (!std::isfinite(params.max_below_fraction) || params.max_below_fraction < 0.0 ||
      params.max_below_fraction > 1.0) {
    throw std::invalid_argument(
        "graspability::ContainerParams::max_below_fraction must be in [0, 1]");
  }
  requirePositive("wall_reach_m", params.wall_reach_m);
  if (!(params.min_walled_share >= 0.0 && params.min_walled_share <= 1.0)) {
    throw std::invalid_argument(
        "graspability::ContainerParams::min_walled_share must be in [0, 1]");
  }
  if (!std::isfinite(params.min_wall_cells_per_outline_cell) ||
      params.min_wall_cells_per_outline_cell < 0.0) {
    throw std::invalid_argument(
        "graspability::ContainerParams::min_wall_cells_per_outline_cell must be finite and >= 0");
  }
}

/// Known cells as metric points (x, y, height), as three coordinate arrays
/// (countPlaneCells() reads them vectorised).
struct CellSample {
  std::vector<double> x, y, z;
  std::size_t size() const { return x.size(); }
  Eigen::Vector3d cell(std::size_t i) const { return Eigen::Vector3d(x[i], y[i], z[i]); }
};

/// A regular subsample of the map's `known` known cells for RANSAC: every
/// stride-th one in row-major order, at most about 20000.
CellSample sampleKnownCells(const HeightMap& map, int known) {
  const int rows = map.rows(), cols = map.cols();
  const double res = map.frame.resolution_m;
  const int stride = std::max(1, known / 20000);
  CellSample cells;
  const std::size_t expected = static_cast<std::size_t>(known / stride + 1);
  for (std::vector<double>* v : {&cells.x, &cells.y, &cells.z}) v->reserve(expected);
  int seen = 0;
  for (int r = 0; r < rows; ++r) {
    const float* h = map.height_m.ptr<float>(r);
    for (int c = 0; c < cols; ++c) {
      if (!std::isfinite(h[c])) continue;
      if (seen++ % stride != 0) continue;
      cells.x.push_back((c + 0.5) * res);
      cells.y.push_back((r + 0.5) * res);
      cells.z.push_back(h[c]);
    }
  }
  return cells;
}

/// RANSAC for the support: a plane n·p + d = 0 with many cells on it and few
/// below it (the floor is the bottom of the scene; a box top or a tilted pile
/// is not). Fixed seed: deterministic. Returns the best plane's score (cells
/// on it − 10 · cells under it; 0 when no plane scores above 0, best_n and
/// best_d then (0, 0, 1) and 0).
double ransacSupportPlane(const CellSample& cells, const ContainerParams& params,
                          Eigen::Vector3d& best_n, double& best_d) {
  std::mt19937 rng(12345);
  const std::size_t n_cells = cells.size();
  std::uniform_int_distribution<std::size_t> pick(0, n_cells - 1);
  const double band = params.plane_distance_m;
  double best_score = 0;
  best_n = Eigen::Vector3d(0, 0, 1);
  best_d = 0;
  const double cos_max_tilt = std::cos(params.max_tilt_rad);
  for (int it = 0; it < 400; ++it) {
    const Eigen::Vector3d a = cells.cell(pick(rng));
    const Eigen::Vector3d b = cells.cell(pick(rng));
    const Eigen::Vector3d c = cells.cell(pick(rng));
    Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    if (!(len > 1e-12)) continue;
    n /= len;
    if (n.z() < 0) n = -n;
    if (n.z() < cos_max_tilt) continue;
    const double d = -n.dot(a);
    // A plane can score at most on + (cells left) − 10 · under: once that is
    // no more than the best score it cannot win (a win is strictly greater),
    // and the rest of its cells are skipped (the same best plane as scoring
    // every cell, at a fraction of the work: most random planes cut the floor).
    int on = 0, under = 0;
    constexpr std::size_t kBlock = 512;
    for (std::size_t first = 0; first < n_cells; first += kBlock) {
      const std::size_t last = std::min(n_cells, first + kBlock);
      countPlaneCells(cells.x.data(), cells.y.data(), cells.z.data(), first, last, n.x(), n.y(),
                      n.z(), d, band, params.below_tolerance_m, on, under);
      if (static_cast<double>(on) + static_cast<double>(n_cells - last) - 10.0 * under <=
          best_score)
        break;
    }
    const double score = on - 10.0 * under;
    if (score > best_score) {
      best_score = score;
      best_n = n;
      best_d = d;
    }
  }
  return best_score;
}

/// A quadric surface h = q·[x², y², xy, x, y, 1] over the map's metric (x, y).
using Quadric = Eigen::Matrix<double, 6, 1>;

Quadric quadricBasis(double x, double y) {
  Quadric v;
  v << x * x, y * y, x * y, x, y, 1.0;
  return v;
}

double quadricHeight(const Quadric& q, double x, double y) { return q.dot(quadricBasis(x, y)); }

/// Refines the RANSAC plane n·p + d = 0: a quadric surface (real bin floors
/// sag and ripple by millimetres) fitted by least squares to the cells within
/// `band` of the current surface, three times. x_scale and y_scale (the map's
/// extent) condition the normal equations.
Quadric fitSupportSurface(const CellSample& cells, const Eigen::Vector3d& n, double d, double band,
                          double x_scale, double y_scale) {
  Quadric q = Quadric::Zero();
  q << 0, 0, 0, -n.x() / n.z(), -n.y() / n.z(), -d / n.z();
  for (int iter = 0; iter < 3; ++iter) {
    Eigen::Matrix<double, 6, 6> ata = Eigen::Matrix<double, 6, 6>::Zero();
    Quadric atb = Quadric::Zero();
    int used = 0;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const Eigen::Vector3d p = cells.cell(i);
      if (std::abs(p.z() - quadricHeight(q, p.x(), p.y())) > band) continue;
      Quadric v = quadricBasis(p.x() / x_scale, p.y() / y_scale);
      ata += v * v.transpose();
      atb += v * p.z();
      ++used;
    }
    if (used < 20) break;
    const Quadric qs = ata.ldlt().solve(atb);
    if (!qs.allFinite()) break;
    q << qs(0) / (x_scale * x_scale), qs(1) / (y_scale * y_scale), qs(2) / (x_scale * y_scale),
        qs(3) / x_scale, qs(4) / y_scale, qs(5);
  }
  return q;
}

/// The surface q at every cell's centre (`surface`, CV_32F) and the residuals
/// (height − surface) of the known cells within `band` of it (`residuals`).
void surfaceResiduals(const HeightMap& map, const Quadric& q, double band, cv::Mat& surface,
                      std::vector<float>& residuals) {
  const int rows = map.rows(), cols = map.cols();
  const double res = map.frame.resolution_m;
  surface.create(rows, cols, CV_32F);
  for (int r = 0; r < rows; ++r) {
    const float* h = map.height_m.ptr<float>(r);
    float* s = surface.ptr<float>(r);
    for (int c = 0; c < cols; ++c) {
      s[c] = static_cast<float>(quadricHeight(q, (c + 0.5) * res, (r + 0.5) * res));
      if (!std::isfinite(h[c])) continue;
      const float e = h[c] - s[c];
      if (std::abs(e) <= band) residuals.push_back(e);
    }
  }
}

/// The support under every cell: under floor cells (at most the ripple above
/// the surface) the cell itself (the fingertips stop on it); elsewhere (under
/// parts, unknown) the surface raised by the ripple.
cv::Mat supportHeights(const HeightMap& map, const cv::Mat& surface, float ripple, double band) {
  cv::Mat support = surface.clone();
  support += ripple;
  for (int r = 0; r < map.rows(); ++r) {
    const float* h = map.height_m.ptr<float>(r);
    const float* sf = surface.ptr<float>(r);
    float* s = support.ptr<float>(r);
    for (int c = 0; c < map.cols(); ++c)
      if (std::isfinite(h[c]) && h[c] - sf[c] <= ripple && sf[c] - h[c] <= band) s[c] = h[c];
  }
  return support;
}

/// The support's mean plane in the camera frame, (n, d) with n·p + d = 0 and n
/// pointing away from the camera, along the approach. A camera point p has map
/// coordinates x = p·u − u_min, y = p·v − v_min, height = −p·a − offset; the
/// map plane is height = gx·x + gy·y + c0.
Eigen::Vector4d planeInCameraFrame(const HeightMapFrame& f, double gx, double gy, double c0) {
  const double a = gx, b = gy;
  Eigen::Vector3d nc = -f.approach - a * f.axis_u - b * f.axis_v;
  double dc = -f.height_offset_m + a * f.u_min_m + b * f.v_min_m - c0;
  const double ncn = nc.norm();
  nc /= ncn;
  dc /= ncn;
  if (nc.dot(f.approach) < 0) {
    nc = -nc;
    dc = -dc;
  }
  Eigen::Vector4d plane;
  plane << nc, dc;
  return plane;
}

/// The floor band for tracing the container: the known cells within `band` of
/// the fitted surface, thin gaps (dropout lines, empty cells between pixels)
/// bridged before the floor is split into connected regions.
cv::Mat floorMask(const HeightMap& map, const cv::Mat& surface, double band) {
  cv::Mat floor_mask = cv::Mat::zeros(map.rows(), map.cols(), CV_8U);
  for (int r = 0; r < map.rows(); ++r) {
    const float* h = map.height_m.ptr<float>(r);
    const float* s = surface.ptr<float>(r);
    std::uint8_t* m = floor_mask.ptr<std::uint8_t>(r);
    for (int c = 0; c < map.cols(); ++c) {
      if (std::isfinite(h[c]) && std::abs(h[c] - s[c]) <= band) m[c] = 255;
    }
  }
  cv::morphologyEx(floor_mask, floor_mask, cv::MORPH_CLOSE,
                   cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  return floor_mask;
}

/// Convex hull (counter-clockwise) of the cells whose label is flagged in
/// `keep`: the hull of each row's first and last such cell (the cells between
/// them lie on the segment joining them). Empty when no cell is kept.
std::vector<cv::Point> hullOfLabels(const cv::Mat& labels, const std::vector<char>& keep) {
  std::vector<cv::Point> points;
  for (int r = 0; r < labels.rows; ++r) {
    const int* lr = labels.ptr<int>(r);
    int first = -1, last = -1;
    for (int c = 0; c < labels.cols; ++c) {
      if (!keep[static_cast<std::size_t>(lr[c])]) continue;
      if (first < 0) first = c;
      last = c;
    }
    if (first < 0) continue;
    points.emplace_back(first, r);
    if (last != first) points.emplace_back(last, r);
  }
  std::vector<cv::Point> hull;
  if (!points.empty()) cv::convexHull(points, hull, /*clockwise=*/false);
  return hull;
}

/// The support's large regions in `floor_mask` (8-connected, at least
/// max(200, largest / 20) cells: parts lying across a floor split it into
/// several; small islands such as a flat part top are left aside).
struct FloorRegions {
  /// Hull of every large region: the support's extent (a table's top; a bin's
  /// floor and the floor around the bin).
  std::vector<cv::Point> extent;
  /// Hull of the large regions that walls enclose, i.e. that do not reach the
  /// edge of the map (the floor around a bin, a table, does): the container's
  /// floor. Empty when there is none.
  std::vector<cv::Point> enclosed;
};

FloorRegions floorRegions(const cv::Mat& floor_mask) {
  const int rows = floor_mask.rows, cols = floor_mask.cols;
  cv::Mat labels, stats, centroids;
  const int n_labels =
      cv::connectedComponentsWithStats(floor_mask, labels, stats, centroids, 8, CV_32S);
  int largest = 0;
  for (int l = 1; l < n_labels; ++l)
    largest = std::max(largest, stats.at<int>(l, cv::CC_STAT_AREA));
  FloorRegions regions;
  if (largest < 50) return regions;
  const int min_area = std::max(std::min(200, largest), largest / 20);
  std::vector<char> large(static_cast<std::size_t>(n_labels), 0);
  std::vector<char> enclosed(static_cast<std::size_t>(n_labels), 0);
  bool any_enclosed = false;
  for (int l = 1; l < n_labels; ++l) {
    const int x = stats.at<int>(l, cv::CC_STAT_LEFT), y = stats.at<int>(l, cv::CC_STAT_TOP);
    const int w = stats.at<int>(l, cv::CC_STAT_WIDTH), h = stats.at<int>(l, cv::CC_STAT_HEIGHT);
    const bool touches_edge = x == 0 || y == 0 || x + w == cols || y + h == rows;
    large[l] = stats.at<int>(l, cv::CC_STAT_AREA) >= min_area;
    enclosed[l] = large[l] && !touches_edge && stats.at<int>(l, cv::CC_STAT_AREA) >= 200;
    any_enclosed = any_enclosed || enclosed[l];
  }
  regions.extent = hullOfLabels(labels, large);
  if (any_enclosed) regions.enclosed = hullOfLabels(labels, enclosed);
  return regions;
}

/// The known cells inside `interior` and, of them, those more than
/// `below_tolerance_m` under the surface (outside the band): the support is
/// the bottom of its own extent (a box top's extent has the floor below it).
void countBelowInside(const HeightMap& map, const cv::Mat& surface, const cv::Mat& interior,
                      double band, double below_tolerance_m, int& known, int& below) {
  known = below = 0;
  for (int r = 0; r < map.rows(); ++r) {
    const float* h = map.height_m.ptr<float>(r);
    const float* s = surface.ptr<float>(r);
    const std::uint8_t* in = interior.ptr<std::uint8_t>(r);
    for (int c = 0; c < map.cols(); ++c) {
      if (!in[c] || !std::isfinite(h[c])) continue;
      ++known;
      const float e = h[c] - s[c];
      if (std::abs(e) > band && e < -below_tolerance_m) ++below;
    }
  }
}

/// Continuous cell coordinates of a hull of cell indices (cell (c, r) spans
/// [c, c+1) × [r, r+1)).
std::vector<Eigen::Vector2d> cellOutline(const std::vector<cv::Point>& hull) {
  std::vector<Eigen::Vector2d> out;
  for (const cv::Point& p : hull) out.emplace_back(p.x + 0.5, p.y + 0.5);
  return out;
}

/// Walls: the heights above the surface of the known cells outside the floor
/// outline (`interior` 0) rising at least `min_rise_m` above it.
std::vector<float> wallHeights(const HeightMap& map, const cv::Mat& surface,
                               const cv::Mat& interior, double min_rise_m) {
  std::vector<float> wall_heights;
  for (int r = 0; r < map.rows(); ++r) {
    const float* h = map.height_m.ptr<float>(r);
    const float* s = surface.ptr<float>(r);
    const std::uint8_t* in = interior.ptr<std::uint8_t>(r);
    for (int c = 0; c < map.cols(); ++c) {
      if (in[c] || !std::isfinite(h[c])) continue;
      if (h[c] - s[c] >= min_rise_m) wall_heights.push_back(h[c] - s[c]);
    }
  }
  return wall_heights;
}

/// The share of the floor outline's cells that have a wall cell (known, at
/// least `min_rise_m` above the surface, outside the outline) within
/// `reach_cells`: a bin's floor meets its walls, a patch of table that
/// shadows of tall parts enclose meets unseen cells.
double walledShare(const HeightMap& map, const cv::Mat& surface, const cv::Mat& interior,
                   const std::vector<cv::Point>& hull, double min_rise_m, int reach_cells) {
  cv::Mat wall = cv::Mat::zeros(map.rows(), map.cols(), CV_8U);
  for (int r = 0; r < map.rows(); ++r) {
    const float* h = map.height_m.ptr<float>(r);
    const float* s = surface.ptr<float>(r);
    const std::uint8_t* in = interior.ptr<std::uint8_t>(r);
    std::uint8_t* w = wall.ptr<std::uint8_t>(r);
    for (int c = 0; c < map.cols(); ++c)
      if (!in[c] && std::isfinite(h[c]) && h[c] - s[c] >= min_rise_m) w[c] = 255;
  }
  const int k = 2 * reach_cells + 1;
  cv::dilate(wall, wall, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)));
  cv::Mat outline = cv::Mat::zeros(map.rows(), map.cols(), CV_8U);
  cv::polylines(outline, hull, /*isClosed=*/true, cv::Scalar(255));
  const int on_outline = cv::countNonZero(outline);
  cv::Mat walled;
  cv::bitwise_and(outline, wall, walled);
  return on_outline > 0 ? static_cast<double>(cv::countNonZero(walled)) / on_outline : 0.0;
}

/// Labels kBackgroundContainer the cells outside the floor outline (`interior`
/// 0) not labelled yet in map.background (made a CV_8U map of zeros first if it
/// is not one of the map's size); returns how many.
int labelContainer(HeightMap& map, const cv::Mat& interior) {
  if (map.background.size() != map.height_m.size() || map.background.type() != CV_8U)
    map.background = cv::Mat::zeros(map.rows(), map.cols(), CV_8U);
  int labelled = 0;
  for (int r = 0; r < map.rows(); ++r) {
    const std::uint8_t* in = interior.ptr<std::uint8_t>(r);
    std::uint8_t* bg = map.background.ptr<std::uint8_t>(r);
    for (int c = 0; c < map.cols(); ++c) {
      if (!in[c] && bg[c] == 0) {
        bg[c] = kBackgroundContainer;
        ++labelled;
      }
    }
  }
  return labelled;
}

}  // namespace

std::string ContainerInfo::summary() const {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  if (!support_found) return "no support plane found";
  s << "support plane tilted " << tilt_rad * 180.0 / 3.14159265358979323846
    << " deg from the approach (" << inlier_fraction * 100.0 << " % of the known cells on it)";
  if (container_found) {
    s << "; container: " << wall_cells << " wall cells, walls " << wall_height_m * 1000.0
      << " mm high, " << container_cells << " cells outside the floor excluded";
  } else {
    s << "; no container walls";
  }
  if (workspace_found) {
    s << "; workspace: " << raised_cells << " cells above the support";
    if (outside_cells > 0) s << ", " << outside_cells << " beyond its extent excluded";
    if (intruders > 0)
      s << ", " << intruders << (intruders == 1 ? " body" : " bodies") << " entering the view ("
        << intruder_cells << " cells) excluded";
  }
  return s.str();
}

ContainerInfo detectSupportAndContainer(HeightMap& map, const ContainerParams& params,
                                        bool label_container) {
  checkParams(params);
  ContainerInfo info;
  if (map.empty()) return info;
  const int rows = map.rows(), cols = map.cols();
  const double res = map.frame.resolution_m;

  // Support: a RANSAC plane through a subsample of the known cells, refined
  // into a quadric surface.
  const int known = map.knownCells();
  if (known < 100) return info;
  const CellSample cells = sampleKnownCells(map, known);
  Eigen::Vector3d plane_n;
  double plane_d;
  if (!(ransacSupportPlane(cells, params, plane_n, plane_d) > 0)) return info;
  const double band = params.plane_distance_m;
  const double x_scale = cols * res, y_scale = rows * res;  // for conditioning
  const Quadric q = fitSupportSurface(cells, plane_n, plane_d, band, x_scale, y_scale);
  // Tilt of the surface's mean plane (its linear part at the map centre).
  const double xc = 0.5 * x_scale, yc = 0.5 * y_scale;
  const double gx = 2 * q(0) * xc + q(2) * yc + q(3), gy = 2 * q(1) * yc + q(2) * xc + q(4);
  Eigen::Vector3d n(-gx, -gy, 1.0);
  n.normalize();
  const double tilt = std::acos(std::clamp(n.z(), -1.0, 1.0));
  if (tilt > params.max_tilt_rad) return info;

  // Residuals of the cells on the surface: the fingertips stop above most of
  // the floor's ripple (its 95th percentile above the fitted surface).
  cv::Mat surface;
  std::vector<float> residuals;
  surfaceResiduals(map, q, band, surface, residuals);
  if (residuals.size() < 50) return info;
  // The support is the bottom of its own extent: a box top is not (the floor
  // lies below it, around it), a tote's floor is (the room seen beyond the
  // tote lies below it, outside its extent).
  const FloorRegions regions = floorRegions(floorMask(map, surface, band));
  if (regions.extent.size() < 3) return info;
  cv::Mat extent = cv::Mat::zeros(rows, cols, CV_8U);
  cv::fillConvexPoly(extent, regions.extent, cv::Scalar(255));
  int known_inside = 0, below_inside = 0;
  countBelowInside(map, surface, extent, band, params.below_tolerance_m, known_inside,
                   below_inside);
  if (static_cast<double>(below_inside) > params.max_below_fraction * known_inside) return info;
  const std::size_t q95 = residuals.size() * 95 / 100;
  std::nth_element(residuals.begin(), residuals.begin() + q95, residuals.end());
  const float ripple = std::max(0.0f, residuals[q95]);
  info.support_found = true;
  info.inlier_fraction = static_cast<double>(residuals.size()) / known;
  info.tilt_rad = tilt;
  info.ripple_m = ripple;
  info.support_outline_cells = cellOutline(regions.extent);
  map.support_m = supportHeights(map, surface, ripple, band);
  // The mean plane: through the surface at the map centre with gradient (gx, gy).
  info.plane_camera =
      planeInCameraFrame(map.frame, gx, gy, quadricHeight(q, xc, yc) - gx * xc - gy * yc);

  // Container: the floor's outline, and walls around it.
  const std::vector<cv::Point>& hull = regions.enclosed;
  if (hull.size() < 3) return info;
  cv::Mat interior = cv::Mat::zeros(rows, cols, CV_8U);
  cv::fillConvexPoly(interior, hull, cv::Scalar(255));
  std::vector<float> wall_heights =
      wallHeights(map, surface, interior, params.min_wall_height_m + ripple);
  info.wall_cells = static_cast<int>(wall_heights.size());
  const double outline = cv::arcLength(hull, /*closed=*/true);
  if (info.wall_cells < 20 ||
      static_cast<double>(info.wall_cells) < params.min_wall_cells_per_outline_cell * outline) {
    return info;
  }
  // Walls along most of the outline (an oblique view hides the near wall's
  // foot behind its rim, so not all of it).
  const double walled = walledShare(map, surface, interior, hull, params.min_wall_height_m + ripple,
                                    static_cast<int>(std::ceil(params.wall_reach_m / res)));
  if (walled < params.min_walled_share) return info;
  info.container_found = true;
  const std::size_t q90 = wall_heights.size() * 9 / 10;
  std::nth_element(wall_heights.begin(), wall_heights.begin() + q90, wall_heights.end());
  info.wall_height_m = wall_heights[q90];
  info.floor_outline_cells = cellOutline(hull);
  if (label_container) info.container_cells += labelContainer(map, interior);
  return info;
}

}  // namespace graspability
