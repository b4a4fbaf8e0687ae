/// @file shadow_ceiling.cpp
/// @brief The shadow ceiling of unknown height-map cells: the highest line of
///        sight, beyond an observed point, that passes over each cell.

#include <graspability/scene/height_map.h>

#include "detail/thread_pool.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability {

namespace {

/// Fills map.unknown_ceiling_m from the ray bound `ray_ceiling` (CV_32F, -inf
/// where no ray passes; empty: none), the small-hole bound (highest known
/// neighbour within `hole_passes` cells) and `unbounded` for unknown cells
/// that neither bounds.
void writeUnknownCeiling(HeightMap& map, const cv::Mat& ray_ceiling, int hole_passes,
                         float unbounded) {
  const float neg_inf = -std::numeric_limits<float>::infinity();
  const int rows = map.rows(), cols = map.cols();
  HeightMap holes;
  holes.frame = map.frame;
  holes.height_m = map.height_m.clone();
  fillSmallHoles(holes, std::max(0, hole_passes));

  map.unknown_ceiling_m.create(rows, cols, CV_32F);
  for (int rr = 0; rr < rows; ++rr) {
    const float* hgt = map.height_m.ptr<float>(rr);
    const float* ceil_row = ray_ceiling.empty() ? nullptr : ray_ceiling.ptr<float>(rr);
    const float* hole_row = holes.height_m.ptr<float>(rr);
    float* out = map.unknown_ceiling_m.ptr<float>(rr);
    for (int c = 0; c < cols; ++c) {
      if (std::isfinite(hgt[c])) {
        out[c] = hgt[c];  // known: its own height (not used for unknown handling)
        continue;
      }
      float bound = ceil_row ? ceil_row[c] : neg_inf;
      if (std::isfinite(hole_row[c])) bound = std::max(bound, hole_row[c]);
      out[c] = bound == neg_inf ? unbounded : bound;
    }
  }
}

/// Follows the ray from the sensor `o` through the observed point `pf` beyond
/// it, half a cell per step, down to `stop_height` or off the map, raising
/// each cell it passes in `ray` to the ray's height there.
void marchRay(const Eigen::Vector3f& pf, const Eigen::Vector3d& o, const HeightMapFrame& f,
              double res, int rows, int cols, double stop_height, cv::Mat& ray) {
  const Eigen::Vector3d p = pf.cast<double>();
  Eigen::Vector3d r = p - o;
  const double len = r.norm();
  if (!(len > 1e-9)) return;
  r /= len;
  // Per unit of ray length: cells along u and v, height change (negative: down).
  const double du = r.dot(f.axis_u) / res, dv = r.dot(f.axis_v) / res;
  const double dh = -r.dot(f.approach);
  if (!(dh < 0.0)) return;  // the ray rises away from the sensor: hides nothing below it
  const double lateral = std::max(std::abs(du), std::abs(dv));
  if (lateral < 1e-6) return;         // straight down its own cell, which is known
  const double step = 0.5 / lateral;  // half a cell per step
  double h = 0;
  const Eigen::Vector2d start = f.pointToCell(p, &h);
  double col = start.x(), row = start.y();
  // At most as many steps as the drop to stop_height or the map diagonal allow.
  const int max_steps =
      static_cast<int>(std::min((h - stop_height) / (-dh * step) + 1.0, 2.0 * (rows + cols) + 2.0));
  const double step_col = du * step, step_row = dv * step,
               step_h = dh * step;  // as each step adds them
  // The steps that stay a cell inside the map and a step above stop_height
  // (margins far beyond the rounding of the sums) need neither test: they
  // are taken without them, the same additions in the same order.
  // A ray that starts off the map (a point beyond it: computeShadowCeiling()
  // takes any points) takes none of them: the tested loop stops it at once.
  auto inside = [](double x, double dx,
                   int n) {  // steps while x stays in [0, n) and short of 1, n − 1
    if (!(x >= 0.0 && x < n)) return -1.0;
    if (dx > 0.0) return (n - 1.0 - x) / dx;
    if (dx < 0.0) return (x - 1.0) / -dx;
    return 1e18;
  };
  const double unchecked =
      std::min({inside(col, step_col, cols), inside(row, step_row, rows),
                (h - stop_height) / -step_h - 1.0, static_cast<double>(max_steps)});
  int k = 1;
  for (const int k_end = unchecked >= 2.0 ? static_cast<int>(unchecked) - 1 : 0; k <= k_end; ++k) {
    col += step_col;
    row += step_row;
    h += step_h;
    float& cell = ray.at<float>(static_cast<int>(row), static_cast<int>(col));
    cell = std::max(cell, static_cast<float>(h) + 0.0f);
  }
  for (; k <= max_steps; ++k) {
    col += step_col;
    row += step_row;
    h += step_h;
    if (h < stop_height) break;
    // Off the map: floor(col) < 0 or >= cols exactly when col < 0 or
    // >= cols; on it, truncation is floor (and std::floor is a call here).
    if (!(col >= 0.0 && col < cols && row >= 0.0 && row < rows)) break;
    const int c = static_cast<int>(col), rr = static_cast<int>(row);
    float& cell = ray.at<float>(rr, c);
    cell =
        std::max(cell, static_cast<float>(h) + 0.0f);  // + 0: a -0 height is +0, whichever worker
  }
}

}  // namespace

void computeShadowCeiling(HeightMap& map, const std::vector<Eigen::Vector3f>& points,
                          const Eigen::Vector3d& sensor_origin_m, int hole_passes, int threads) {
  if (map.empty()) {
    throw std::invalid_argument("graspability::computeShadowCeiling: the height map is empty");
  }
  if (threads < 0) {
    throw std::invalid_argument(
        "graspability::computeShadowCeiling: threads = " + std::to_string(threads) +
        " must be >= 0 (0 = all hardware threads)");
  }
  if (!sensor_origin_m.allFinite()) {
    std::ostringstream msg;
    msg << "graspability::computeShadowCeiling: sensor origin (" << sensor_origin_m.transpose()
        << ") must be finite (metres, camera frame)";
    throw std::invalid_argument(msg.str());
  }
  const int rows = map.rows(), cols = map.cols();
  const float neg_inf = -std::numeric_limits<float>::infinity();
  const float pos_inf = std::numeric_limits<float>::infinity();
  double lowest = 0, highest = 0;
  if (!map.heightRange(lowest, highest)) {
    map.unknown_ceiling_m = cv::Mat(rows, cols, CV_32F, cv::Scalar(pos_inf));
    return;
  }
  const HeightMapFrame& f = map.frame;
  const double res = f.resolution_m;
  const double stop_height = lowest - 0.05;  // rays are followed a little below the floor
  const Eigen::Vector3d o = sensor_origin_m;
  // Each ray raises the cells it passes to its height there, a maximum: the
  // rays are split over the workers, each with a map of its own, and the
  // maps combined by maximum (the same ceiling however they are split). The
  // workers' extra maps take at most kExtraMapBytes.
  constexpr int kChunks = 16;
  constexpr double kExtraMapBytes = 64.0 * 1024 * 1024;
  const std::size_t n_points = points.size();
  const int chunks =
      static_cast<int>(std::max<std::size_t>(1, std::min<std::size_t>(kChunks, n_points)));
  const double map_bytes = 4.0 * rows * cols;
  const int by_memory = 1 + static_cast<int>(std::min(1024.0, kExtraMapBytes / map_bytes));
  const int workers = std::min(detail::workerCount(chunks, threads), by_memory);
  std::vector<cv::Mat> rays(static_cast<std::size_t>(workers));
  for (cv::Mat& m : rays) m = cv::Mat(rows, cols, CV_32F, cv::Scalar(neg_inf));
  detail::parallelFor(chunks, workers, [&](int chunk, int worker) {
    cv::Mat& ray = rays[static_cast<std::size_t>(worker)];
    const std::size_t first =
        n_points * static_cast<std::size_t>(chunk) / static_cast<std::size_t>(chunks);
    const std::size_t last =
        n_points * static_cast<std::size_t>(chunk + 1) / static_cast<std::size_t>(chunks);
    for (std::size_t i = first; i < last; ++i)
      marchRay(points[i], o, f, res, rows, cols, stop_height, ray);
  });
  cv::Mat ray = rays.front();
  for (std::size_t w = 1; w < rays.size(); ++w) cv::max(ray, rays[w], ray);
  // Neighbouring rays leave gaps between them: take the highest over 3×3.
  cv::Mat ceiling;
  cv::dilate(ray, ceiling, cv::Mat(), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT,
             cv::Scalar(neg_inf));

  writeUnknownCeiling(map, ceiling, hole_passes, pos_inf);
}

void computeOrthographicCeiling(HeightMap& map, int hole_passes) {
  if (map.empty()) {
    throw std::invalid_argument(
        "graspability::computeOrthographicCeiling: the height map is empty");
  }
  const float pos_inf = std::numeric_limits<float>::infinity();
  double lowest = 0, highest = 0;
  if (!map.heightRange(lowest, highest)) {
    map.unknown_ceiling_m = cv::Mat(map.rows(), map.cols(), CV_32F, cv::Scalar(pos_inf));
    return;
  }
  // Vertical rays hide nothing below any point: no ray bound, only the holes'
  // and, beyond them, the lowest known height.
  writeUnknownCeiling(map, cv::Mat(), hole_passes, static_cast<float>(lowest));
}

}  // namespace graspability
