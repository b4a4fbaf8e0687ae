/// @file scene/height_map_projection.cpp
/// @brief Explicit instantiations of the projection templates and the
///        non-template background labelling.

#include <graspability/scene/height_map_projection.h>
#include <graspability/scene/impl/height_map_projection.hpp>

#include <graspability/detail/point_types.h>

// PCL's RANSAC and plane model, not through pcl::SACSegmentation
// (pcl_segmentation links pcl_features and so VTK, and VTK's MPI, which needs
// the C language, into every user of the core), and from their template
// definitions (impl/, the way PCL_NO_PRECOMPILE builds them): the library
// instantiates them for pcl::PointXYZ, and needs no symbol of
// libpcl_sample_consensus, whose loading and relocations take about 7 ms of
// every process start.
#include <pcl/point_types.h>
#include <pcl/sample_consensus/impl/ransac.hpp>
#include <pcl/sample_consensus/impl/sac_model_plane.hpp>

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace graspability {

namespace detail {
namespace {

/// Writes the max height of each point into `map.height_m` (already sized, NaN-filled).
void splatMaxHeight(const std::vector<Eigen::Vector3f>& points, HeightMap& map) {
  const HeightMapFrame& f = map.frame;
  const int rows = map.height_m.rows, cols = map.height_m.cols;
  for (const Eigen::Vector3f& pt : points) {
    if (!usableXYZ(pt.x(), pt.y(), pt.z())) continue;
    const Eigen::Vector3d p(pt.x(), pt.y(), pt.z());
    // Same arithmetic as HeightMapFrame::pointToCell, so both agree on the cell.
    const double cu = std::floor((p.dot(f.axis_u) - f.u_min_m) / f.resolution_m);
    const double cv = std::floor((p.dot(f.axis_v) - f.v_min_m) / f.resolution_m);
    if (!(cu >= 0.0 && cu < cols && cv >= 0.0 && cv < rows)) continue;
    const float h = static_cast<float>(-p.dot(f.approach) - f.height_offset_m);
    float& cell = map.height_m.at<float>(static_cast<int>(cv), static_cast<int>(cu));
    if (!(cell >= h)) cell = h;  // NaN cell or lower: take the new point
  }
}

}  // namespace
}  // namespace detail

void validateHeightMapParams(const HeightMapParams& params, const char* caller) {
  if (!(params.resolution_m > 0.0) || !std::isfinite(params.resolution_m)) {
    std::ostringstream msg;
    msg << "graspability::" << caller << ": resolution_m = " << params.resolution_m
        << " must be a finite value > 0 (metres per cell)";
    throw std::invalid_argument(msg.str());
  }
  HeightMapFrame frame;
  makePlaneAxes(params.approach, frame);  // throws on a degenerate approach
}

HeightMap projectHeightMap(const std::vector<Eigen::Vector3f>& points,
                           const HeightMapParams& params) {
  validateHeightMapParams(params, "projectHeightMap");
  HeightMap map;
  makePlaneAxes(params.approach, map.frame);
  HeightMapFrame& f = map.frame;
  f.resolution_m = params.resolution_m;

  // Pass 1: bounds in (u, v) and the lowest point along the approach.
  double u_min = std::numeric_limits<double>::infinity(), u_max = -u_min;
  double v_min = u_min, v_max = -u_min, d_min = u_min;  // d = −p·a
  std::size_t n_points = 0;
  for (const Eigen::Vector3f& pt : points) {
    if (!detail::usableXYZ(pt.x(), pt.y(), pt.z())) continue;
    const Eigen::Vector3d p(pt.x(), pt.y(), pt.z());
    const double u = p.dot(f.axis_u), v = p.dot(f.axis_v), d = -p.dot(f.approach);
    u_min = std::min(u_min, u);
    u_max = std::max(u_max, u);
    v_min = std::min(v_min, v);
    v_max = std::max(v_max, v);
    d_min = std::min(d_min, d);
    ++n_points;
  }
  if (n_points == 0) {
    std::ostringstream msg;
    msg << "graspability::projectHeightMap: no usable point (finite, within 1e6 m) among the "
        << points.size() << " points";
    throw std::invalid_argument(msg.str());
  }

  // Cell rule: the origin lies half a cell before the lowest point, so a point
  // lattice of the cell's spacing (a height-map image at its pixel size) falls
  // on cell centres, one point per cell; with the origin at the lowest point
  // the points would lie on cell borders, where float rounding puts two in
  // one cell and none in the next.
  u_min -= 0.5 * f.resolution_m;
  v_min -= 0.5 * f.resolution_m;
  // Size check before allocating anything.
  const double cols_d = std::floor((u_max - u_min) / f.resolution_m) + 1.0;
  const double rows_d = std::floor((v_max - v_min) / f.resolution_m) + 1.0;
  const double cells_d = cols_d * rows_d;
  const double int_max = static_cast<double>(std::numeric_limits<int>::max());
  if (!(cells_d <= static_cast<double>(params.max_cells)) || cols_d > int_max || rows_d > int_max) {
    std::ostringstream msg;
    msg << "graspability::projectHeightMap: the height map would be " << cols_d << " x " << rows_d
        << " = " << cells_d << " cells (" << (u_max - u_min) << " m x " << (v_max - v_min)
        << " m at " << f.resolution_m * 1000.0
        << " mm per cell), more than max_cells = " << params.max_cells
        << "; use a coarser resolution (HeightMapParams::resolution_m) or restrict the "
        << "cloud to a region of interest (indices / ROI)";
    throw std::invalid_argument(msg.str());
  }
  f.u_min_m = u_min;
  f.v_min_m = v_min;
  f.height_offset_m = d_min;
  map.height_m.create(static_cast<int>(rows_d), static_cast<int>(cols_d), CV_32F);
  map.height_m.setTo(cv::Scalar(std::numeric_limits<float>::quiet_NaN()));

  // Pass 2: each cell keeps its highest point.
  detail::splatMaxHeight(points, map);
  fillSmallHoles(map, params.fill_holes_px);
  return map;
}

HeightMap projectIntoFrame(const std::vector<Eigen::Vector3f>& points, const HeightMap& like) {
  if (like.empty()) {
    throw std::invalid_argument(
        "graspability::projectIntoFrame: the reference height map is empty (project the scene "
        "first, then the background capture into its frame)");
  }
  if (!(like.frame.resolution_m > 0.0) || !std::isfinite(like.frame.resolution_m)) {
    std::ostringstream msg;
    msg << "graspability::projectIntoFrame: reference resolution_m = " << like.frame.resolution_m
        << " must be a finite value > 0";
    throw std::invalid_argument(msg.str());
  }
  HeightMap map;
  map.frame = like.frame;
  map.height_m.create(like.rows(), like.cols(), CV_32F);
  map.height_m.setTo(cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  detail::splatMaxHeight(points, map);
  return map;
}

Eigen::Vector3d estimateSupportApproach(const std::vector<Eigen::Vector3f>& points,
                                        double distance_threshold_m, double* inlier_fraction) {
  if (!(distance_threshold_m > 0.0) || !std::isfinite(distance_threshold_m)) {
    std::ostringstream msg;
    msg << "graspability::estimateSupportApproach: distance_threshold_m = " << distance_threshold_m
        << " must be a finite value > 0 (metres)";
    throw std::invalid_argument(msg.str());
  }
  // Only usable points go to RANSAC (PCL's plane model does not skip NaN), in
  // their order, so its samples and counts are those of the cloud's usable points.
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->reserve(points.size());
  for (const Eigen::Vector3f& p : points) {
    if (detail::usableXYZ(p.x(), p.y(), p.z()))
      cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }
  pcl::Indices finite(cloud->size());
  for (std::size_t i = 0; i < finite.size(); ++i) finite[i] = static_cast<pcl::index_t>(i);
  if (finite.size() < 3) {
    std::ostringstream msg;
    msg << "graspability::estimateSupportApproach: " << finite.size()
        << " finite points; a support plane needs at least 3";
    throw std::runtime_error(msg.str());
  }

  // What pcl::SACSegmentation (SACMODEL_PLANE, SAC_RANSAC, optimized
  // coefficients, random = false) does, step by step: the generators are
  // seeded with 12345, so the result is deterministic.
  pcl::SampleConsensusModelPlane<pcl::PointXYZ>::Ptr model(
      new pcl::SampleConsensusModelPlane<pcl::PointXYZ>(cloud, finite, /*random=*/false));
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, distance_threshold_m);
  ransac.setProbability(0.99);
  ransac.setMaxIterations(1000);
  pcl::Indices inliers;
  Eigen::VectorXf coefficients;
  if (ransac.computeModel(0)) {
    ransac.getInliers(inliers);
    Eigen::VectorXf raw;
    ransac.getModelCoefficients(raw);
    model->optimizeModelCoefficients(inliers, raw, coefficients);
    model->selectWithinDistance(coefficients, distance_threshold_m, inliers);  // refined inliers
  }
  if (inliers.size() < 3 || coefficients.size() < 4) {
    std::ostringstream msg;
    msg << "graspability::estimateSupportApproach: no plane found among " << finite.size()
        << " finite points at a distance threshold of " << distance_threshold_m
        << " m (is a table or bin floor in view? try a larger threshold)";
    throw std::runtime_error(msg.str());
  }
  Eigen::Vector3d normal(coefficients[0], coefficients[1], coefficients[2]);
  const double norm = normal.norm();
  if (!std::isfinite(norm) || norm < 1e-12) {
    throw std::runtime_error(
        "graspability::estimateSupportApproach: RANSAC returned a degenerate plane normal");
  }
  normal /= norm;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto idx : inliers) {
    const pcl::PointXYZ& p = (*cloud)[static_cast<std::size_t>(idx)];
    centroid += Eigen::Vector3d(p.x, p.y, p.z);
  }
  centroid /= static_cast<double>(inliers.size());
  if (normal.dot(centroid) < 0.0) normal = -normal;  // point away from the camera
  if (inlier_fraction)
    *inlier_fraction = static_cast<double>(inliers.size()) / static_cast<double>(finite.size());
  return normal;
}

void markBackground(HeightMap& map, const HeightMap& background, double tolerance_m) {
  if (map.height_m.size() != background.height_m.size() || map.empty()) {
    std::ostringstream msg;
    msg << "graspability::markBackground: the map is " << map.cols() << " x " << map.rows()
        << " cells but the background is " << background.cols() << " x " << background.rows()
        << " (both must be non-empty and share one frame: use projectIntoFrame)";
    throw std::invalid_argument(msg.str());
  }
  if (!std::isfinite(tolerance_m) || tolerance_m < 0.0) {
    std::ostringstream msg;
    msg << "graspability::markBackground: tolerance_m = " << tolerance_m
        << " must be finite and >= 0 (metres)";
    throw std::invalid_argument(msg.str());
  }
  if (map.background.size() != map.height_m.size() || map.background.type() != CV_8U)
    map.background = cv::Mat::zeros(map.height_m.size(), CV_8U);
  for (int r = 0; r < map.rows(); ++r) {
    const float* h = map.height_m.ptr<float>(r);
    const float* b = background.height_m.ptr<float>(r);
    std::uint8_t* out = map.background.ptr<std::uint8_t>(r);
    for (int c = 0; c < map.cols(); ++c) {
      if (std::isfinite(h[c]) && std::isfinite(b[c]) &&
          static_cast<double>(h[c]) <= static_cast<double>(b[c]) + tolerance_m)
        out[c] = 255;
    }
  }
}

void markOutsideMask(HeightMap& map, const HeightMap& objects) {
  if (map.height_m.size() != objects.height_m.size() || map.empty()) {
    std::ostringstream msg;
    msg << "graspability::markOutsideMask: the map is " << map.cols() << " x " << map.rows()
        << " cells but the object map is " << objects.cols() << " x " << objects.rows()
        << " (both must be non-empty and share one frame: use projectIntoFrame)";
    throw std::invalid_argument(msg.str());
  }
  if (map.background.size() != map.height_m.size() || map.background.type() != CV_8U)
    map.background = cv::Mat::zeros(map.height_m.size(), CV_8U);
  for (int r = 0; r < map.rows(); ++r) {
    const float* h = map.height_m.ptr<float>(r);
    const float* o = objects.height_m.ptr<float>(r);
    std::uint8_t* out = map.background.ptr<std::uint8_t>(r);
    for (int c = 0; c < map.cols(); ++c) {
      if (!std::isfinite(h[c]) || out[c] != 0) continue;
      if (!(std::isfinite(o[c]) && o[c] >= h[c] - 1e-6f)) out[c] = kBackgroundMask;
    }
  }
}

#define GRASPABILITY_INSTANTIATE_PROJECTION(T)                                             \
  template HeightMap projectHeightMap<T>(const pcl::PointCloud<T>&, const pcl::Indices*,   \
                                         const HeightMapParams&);                          \
  template HeightMap projectIntoFrame<T>(const pcl::PointCloud<T>&, const HeightMap&,      \
                                         const pcl::Indices*);                             \
  template std::vector<Eigen::Vector3f> detail::usablePoints<T>(const pcl::PointCloud<T>&, \
                                                                const pcl::Indices*);      \
  template Eigen::Vector3d estimateSupportApproach<T>(const pcl::PointCloud<T>&,           \
                                                      const pcl::Indices*, double, double*);

GRASPABILITY_PRECOMPILED_POINT_TYPES(GRASPABILITY_INSTANTIATE_PROJECTION)

#undef GRASPABILITY_INSTANTIATE_PROJECTION

}  // namespace graspability
