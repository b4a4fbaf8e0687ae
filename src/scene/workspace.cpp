/// @file scene/workspace.cpp
/// @brief delimitWorkspace() (workspace.h): the support's extent and the
///        bodies that enter the view from the image border.

#include <graspability/scene/workspace.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability {
namespace {

/// The cells inside a convex outline given in continuous cell coordinates
/// (ContainerInfo's outlines), as a CV_8U mask of the map's size.
cv::Mat insideOutline(const HeightMap& map, const std::vector<Eigen::Vector2d>& outline_cells) {
  std::vector<cv::Point> hull;
  for (const Eigen::Vector2d& p : outline_cells)
    hull.emplace_back(static_cast<int>(std::floor(p.x())), static_cast<int>(std::floor(p.y())));
  cv::Mat inside = cv::Mat::zeros(map.rows(), map.cols(), CV_8U);
  cv::fillConvexPoly(inside, hull, cv::Scalar(255));
  return inside;
}

/// Labels kBackgroundOutside the unlabelled cells outside the support's
/// extent; returns how many.
int labelOutside(HeightMap& map, const std::vector<Eigen::Vector2d>& outline_cells) {
  const cv::Mat inside = insideOutline(map, outline_cells);
  int labelled = 0;
  for (int r = 0; r < map.rows(); ++r) {
    const std::uint8_t* in = inside.ptr<std::uint8_t>(r);
    std::uint8_t* bg = map.background.ptr<std::uint8_t>(r);
    for (int c = 0; c < map.cols(); ++c) {
      if (in[c] || bg[c] != 0) continue;
      bg[c] = kBackgroundOutside;
      ++labelled;
    }
  }
  return labelled;
}

/// Cells holding a point of `points`, grown by one cell (the border's points
/// leave gaps between them in the map).
cv::Mat edgeCells(const HeightMap& map, const std::vector<Eigen::Vector3f>& points) {
  cv::Mat edge = cv::Mat::zeros(map.rows(), map.cols(), CV_8U);
  for (const Eigen::Vector3f& p : points) {
    const Eigen::Vector2d cell = map.frame.pointToCell(p.cast<double>());
    const double col = std::floor(cell.x()), row = std::floor(cell.y());
    if (!(col >= 0 && row >= 0 && col < map.cols() && row < map.rows())) continue;
    edge.at<std::uint8_t>(static_cast<int>(row), static_cast<int>(col)) = 255;
  }
  cv::dilate(edge, edge, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  return edge;
}

/// Heights above the support of the cells that may hold contact and rise at
/// least `min_height_m` above it; NaN elsewhere.
cv::Mat raisedHeights(const HeightMap& map, double min_height_m) {
  cv::Mat raised(map.rows(), map.cols(), CV_32F, cv::Scalar(std::nanf("")));
  for (int r = 0; r < map.rows(); ++r) {
    const float* h = map.height_m.ptr<float>(r);
    const float* s = map.support_m.ptr<float>(r);
    const std::uint8_t* bg = map.background.ptr<std::uint8_t>(r);
    float* out = raised.ptr<float>(r);
    for (int c = 0; c < map.cols(); ++c) {
      if (!std::isfinite(h[c]) || !isGraspTarget(bg[c])) continue;
      const float above = h[c] - s[c];
      if (above >= min_height_m) out[c] = above;
    }
  }
  return raised;
}

float median(std::vector<float>& v) {
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  return v[mid];
}

/// The point spacing bodies are traced over: on maps finer than the points,
/// cells this far apart belong to one body, and each cell stands for at
/// least this square of surface (metres).
constexpr double kPointSpacing_m = 0.004;

/// One body of raised cells (neighbours up to `reach` cells apart, bridging
/// the gaps of a map finer than its points, and within `max_step_m` of each
/// other in height) from `seed`, whose cells are cleared in `raised` as they are taken.
std::vector<int> takeBody(cv::Mat& raised, int seed, float max_step_m, int reach,
                          std::vector<float>& heights) {
  const int rows = raised.rows, cols = raised.cols;
  float* h = raised.ptr<float>(0);  // continuous (created above)
  std::vector<int> body{seed};
  heights.assign(1, h[seed]);
  h[seed] = std::nanf("");
  for (std::size_t i = 0; i < body.size(); ++i) {
    const int r = body[i] / cols, c = body[i] % cols;
    const float here = heights[i];
    for (int dr = -reach; dr <= reach; ++dr) {
      for (int dc = -reach; dc <= reach; ++dc) {
        const int rr = r + dr, cc = c + dc;
        if (rr < 0 || cc < 0 || rr >= rows || cc >= cols) continue;
        const int k = rr * cols + cc;
        if (!std::isfinite(h[k]) || std::abs(h[k] - here) > max_step_m) continue;
        body.push_back(k);
        heights.push_back(h[k]);
        h[k] = std::nanf("");
      }
    }
  }
  return body;
}

/// Whether a cell of `body` has an 8-neighbour labelled kBackgroundIntruder.
bool touchesIntruder(const std::vector<int>& body, const cv::Mat& background) {
  const int rows = background.rows, cols = background.cols;
  const std::uint8_t* bg = background.ptr<std::uint8_t>(0);
  for (const int k : body) {
    const int r = k / cols, c = k % cols;
    for (int rr = std::max(0, r - 1); rr <= std::min(rows - 1, r + 1); ++rr)
      for (int cc = std::max(0, c - 1); cc <= std::min(cols - 1, c + 1); ++cc)
        if (bg[rr * cols + cc] == kBackgroundIntruder) return true;
  }
  return false;
}

/// Distance (cells, CV_32F) of every cell inside the container's floor
/// outline to the outline; empty without a container.
cv::Mat distanceToWalls(const HeightMap& map, const ContainerInfo& info) {
  if (!info.container_found || info.floor_outline_cells.size() < 3) return cv::Mat();
  cv::Mat distance;
  cv::distanceTransform(insideOutline(map, info.floor_outline_cells), distance, cv::DIST_L2, 3);
  return distance;
}

/// Whether every cell of `body` lies within `band_cells` of the walls.
bool alongTheWalls(const std::vector<int>& body, const cv::Mat& wall_distance, float band_cells) {
  if (wall_distance.empty()) return false;
  const float* d = wall_distance.ptr<float>(0);
  return std::all_of(body.begin(), body.end(),
                     [&](int k) { return d[k] > 0.0f && d[k] <= band_cells; });
}

/// Labels kBackgroundIntruder the bodies that reach the view's edge cells
/// standing up, and the bodies touching those (a fragment of an arm past a
/// step, material the fingers hold); labels the walls' foot; counts the
/// raised cells left.
void labelIntruders(HeightMap& map, const cv::Mat& edge, const WorkspaceParams& params,
                    ContainerInfo& info) {
  cv::Mat raised = raisedHeights(map, params.min_part_height_m);
  const int cols = map.cols();
  const std::uint8_t* edge_cells = edge.empty() ? nullptr : edge.ptr<std::uint8_t>(0);
  std::uint8_t* bg = map.background.ptr<std::uint8_t>(0);
  std::vector<std::vector<int>> others;  // bodies not (yet) found to intrude
  std::vector<float> heights, at_edge;
  const auto intrude = [&](const std::vector<int>& body) {
    ++info.intruders;
    info.intruder_cells += static_cast<int>(body.size());
    for (const int k : body) bg[k] = kBackgroundIntruder;
  };
  const int reach =
      std::max(2, static_cast<int>(std::ceil(kPointSpacing_m / map.frame.resolution_m)));
  for (int seed = 0; seed < map.rows() * cols; ++seed) {
    if (!std::isfinite(raised.ptr<float>(0)[seed])) continue;
    std::vector<int> body =
        takeBody(raised, seed, static_cast<float>(params.max_body_step_m), reach, heights);
    at_edge.clear();
    if (edge_cells) {
      for (std::size_t i = 0; i < body.size(); ++i)
        if (edge_cells[body[i]]) at_edge.push_back(heights[i]);
    }
    // Cut by the border while standing up: it goes on beyond the view.
    if (at_edge.size() >= 3 && median(at_edge) >= 0.5f * median(heights)) {
      intrude(body);
    } else {
      others.push_back(std::move(body));
    }
  }
  for (bool grew = info.intruders > 0; grew;) {
    grew = false;
    for (std::vector<int>& body : others) {
      if (body.empty() || !touchesIntruder(body, map.background)) continue;
      intrude(body);
      body.clear();
      grew = true;
    }
  }
  // A body that lies all along the walls is their foot (a fillet, the draft
  // of a moulded bin), not a part: a wall, never a grasp centre.
  // Only where the walls were labelled (ContainerMode::Auto): with the
  // container off, walls are no obstacle rule of their own.
  const cv::Mat wall_distance = info.container_cells > 0 ? distanceToWalls(map, info) : cv::Mat();
  const float foot_cells = static_cast<float>(params.wall_foot_m / map.frame.resolution_m);
  // A cell stands for at least the sensors' point spacing of surface.
  const double cell_side_m = std::max(map.frame.resolution_m, kPointSpacing_m);
  const double cell_area_m2 = cell_side_m * cell_side_m;
  for (const std::vector<int>& body : others) {
    if (body.empty()) continue;
    if (alongTheWalls(body, wall_distance, foot_cells)) {
      for (const int k : body) bg[k] = kBackgroundContainer;
      info.container_cells += static_cast<int>(body.size());
    } else if (static_cast<double>(body.size()) * cell_area_m2 >= params.min_body_area_m2) {
      info.raised_cells += static_cast<int>(body.size());
    }
  }
}

}  // namespace

std::string workspaceParamsProblem(const WorkspaceParams& p) {
  const auto bad = [](const char* field, double value, const char* rule) {
    std::ostringstream msg;
    msg << field << " = " << value << " is invalid: " << rule;
    return msg.str();
  };
  if (!(std::isfinite(p.min_part_height_m) && p.min_part_height_m > 0.0))
    return bad("min_part_height_m", p.min_part_height_m, "must be finite and > 0 (metres)");
  if (!(std::isfinite(p.max_body_step_m) && p.max_body_step_m > 0.0))
    return bad("max_body_step_m", p.max_body_step_m, "must be finite and > 0 (metres)");
  if (!(std::isfinite(p.wall_foot_m) && p.wall_foot_m >= 0.0))
    return bad("wall_foot_m", p.wall_foot_m, "must be finite and >= 0 (metres)");
  if (!(std::isfinite(p.min_body_area_m2) && p.min_body_area_m2 >= 0.0))
    return bad("min_body_area_m2", p.min_body_area_m2, "must be finite and >= 0 (m^2)");
  if (!(std::isfinite(p.view_edge_fraction) && p.view_edge_fraction >= 0.0 &&
        p.view_edge_fraction < 0.5))
    return bad("view_edge_fraction", p.view_edge_fraction, "must be in [0, 0.5)");
  return {};
}

void delimitWorkspace(HeightMap& map, ContainerInfo& info,
                      const std::vector<Eigen::Vector3f>& view_edge_points,
                      const WorkspaceParams& params) {
  if (const std::string problem = workspaceParamsProblem(params); !problem.empty())
    throw std::invalid_argument("graspability::WorkspaceParams::" + problem);
  if (map.empty() || !info.support_found || map.support_m.size() != map.height_m.size()) return;
  if (map.background.size() != map.height_m.size() || map.background.type() != CV_8U)
    map.background = cv::Mat::zeros(map.rows(), map.cols(), CV_8U);
  // Labels are written through row-major pointers over the whole map.
  if (!map.background.isContinuous()) map.background = map.background.clone();
  info.workspace_found = true;
  if (!info.container_found && info.support_outline_cells.size() >= 3)
    info.outside_cells = labelOutside(map, info.support_outline_cells);
  const cv::Mat edge = view_edge_points.empty() ? cv::Mat() : edgeCells(map, view_edge_points);
  labelIntruders(map, edge, params, info);
}

}  // namespace graspability
