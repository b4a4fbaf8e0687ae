/// @file io/camera_view.cpp
/// @brief The input's own views of a detection: the pixel mapping of an
///        organized cloud (fitImageProjection()), the overlay on that image
///        (renderCameraOverlay()) and the PLY of cloud and fingers
///        (writeGraspPly()).

#include <graspability/io/atomic_file.h>
#include <graspability/io/io.h>

#include "io/pcl_io_codecs.h"

#include <pcl/PolygonMesh.h>
#include <pcl/conversions.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

namespace graspability {
namespace {

/// Least squares of y = a·x + b; returns the RMS residual.
double fitLine(const std::vector<double>& x, const std::vector<double>& y, double& a, double& b) {
  const double n = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  const double det = n * sxx - sx * sx;
  if (!(std::abs(det) > 1e-12 * std::max(1.0, n * sxx))) {
    a = b = 0;
    return std::numeric_limits<double>::infinity();
  }
  a = (n * sxy - sx * sy) / det;
  b = (sy - a * sx) / n;
  double ss = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double r = a * x[i] + b - y[i];
    ss += r * r;
  }
  return std::sqrt(ss / n);
}

/// Rank colour of the PLY: green for rank 1, then orange to red (BGR→RGB bytes).
void rankColour(int rank, int count, std::uint8_t rgb[3]) {
  if (rank <= 1) {
    rgb[0] = 60, rgb[1] = 220, rgb[2] = 60;
    return;
  }
  const double t = count > 2 ? static_cast<double>(rank - 2) / (count - 2) : 0.0;
  rgb[0] = 255;
  rgb[1] = static_cast<std::uint8_t>(std::lround(160.0 * (1.0 - t)));
  rgb[2] = 0;
}

}  // namespace

bool ImageProjection::project(const Eigen::Vector3d& p_m, Eigen::Vector2d& uv) const {
  if (!p_m.allFinite()) return false;
  if (model == Model::Pinhole) {
    if (!(p_m.z() > 1e-9)) return false;
    uv = {fx * p_m.x() / p_m.z() + cx, fy * p_m.y() / p_m.z() + cy};
    return true;
  }
  if (model == Model::Orthographic) {
    uv = {fx * p_m.x() + cx, fy * p_m.y() + cy};
    return true;
  }
  return false;
}

ImageProjection fitImageProjection(const pcl::PointCloud<pcl::PointXYZ>& cloud, double max_rms_px) {
  ImageProjection out;
  if (cloud.height <= 1 || cloud.width <= 1 ||
      cloud.size() != std::size_t{cloud.width} * cloud.height)
    return out;
  // At most about 20 000 points, spread over the image.
  const std::size_t stride = std::max<std::size_t>(1, cloud.size() / 20000);
  std::vector<double> u, v, xz, yz, x, y;
  for (std::size_t i = 0; i < cloud.size(); i += stride) {
    const pcl::PointXYZ& p = cloud[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    u.push_back(static_cast<double>(i % cloud.width));
    v.push_back(static_cast<double>(i / cloud.width));
    x.push_back(p.x);
    y.push_back(p.y);
    xz.push_back(p.z > 1e-9 ? p.x / static_cast<double>(p.z) : std::nan(""));
    yz.push_back(p.z > 1e-9 ? p.y / static_cast<double>(p.z) : std::nan(""));
  }
  if (u.size() < 10) return out;
  out.width = static_cast<int>(cloud.width);
  out.height = static_cast<int>(cloud.height);
  const bool in_front = std::none_of(xz.begin(), xz.end(), [](double t) { return std::isnan(t); });
  if (in_front) {
    const double ru = fitLine(xz, u, out.fx, out.cx), rv = fitLine(yz, v, out.fy, out.cy);
    out.rms_px = std::max(ru, rv);
    if (out.rms_px <= max_rms_px && out.fx > 0 && out.fy > 0) {
      out.model = ImageProjection::Model::Pinhole;
      return out;
    }
  }
  const double ru = fitLine(x, u, out.fx, out.cx), rv = fitLine(y, v, out.fy, out.cy);
  out.rms_px = std::max(ru, rv);
  if (out.rms_px <= max_rms_px && std::abs(out.fx) > 0 && std::abs(out.fy) > 0) {
    out.model = ImageProjection::Model::Orthographic;
    return out;
  }
  out.model = ImageProjection::Model::None;
  return out;
}

cv::Mat renderCameraOverlay(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                            const ImageProjection& projection, const std::vector<Grasp>& grasps,
                            const HandModel& hand, double finger_height_m, int min_size_px) {
  if (!projection.valid()) {
    throw std::invalid_argument(
        "graspability::renderCameraOverlay: the input has no image projection (an unorganized "
        "cloud, or one whose pixels follow neither a pinhole nor a top view)");
  }
  if (cloud.height <= 1 || static_cast<int>(cloud.width) != projection.width ||
      static_cast<int>(cloud.height) != projection.height) {
    throw std::invalid_argument(
        "graspability::renderCameraOverlay: the cloud is not the organized cloud of the "
        "projection");
  }
  const int rows = static_cast<int>(cloud.height), cols = static_cast<int>(cloud.width);
  // Grey by depth along the view: near bright, far dark, no data black.
  cv::Mat depth(rows, cols, CV_32F, cv::Scalar(std::nanf("")));
  std::vector<float> zs;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const pcl::PointXYZ& p = cloud.at(c, r);
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
      depth.at<float>(r, c) = p.z;
      zs.push_back(p.z);
    }
  }
  // Contrast from the 2nd to the 98th percentile (stray far points do not grey the scene).
  double lo = 0, hi = 1;
  if (!zs.empty()) {
    auto at = [&](double q) {
      auto it = zs.begin() + static_cast<std::ptrdiff_t>(q * static_cast<double>(zs.size() - 1));
      std::nth_element(zs.begin(), it, zs.end());
      return static_cast<double>(*it);
    };
    lo = at(0.02);
    hi = at(0.98);
  }
  const double span = hi > lo ? hi - lo : 1.0;
  cv::Mat grey(rows, cols, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const float z = depth.at<float>(r, c);
      if (std::isnan(z)) continue;
      const double t = std::clamp((hi - z) / span, 0.0, 1.0);
      const auto g = static_cast<unsigned char>(std::lround(40.0 + 215.0 * t));
      grey.at<cv::Vec3b>(r, c) = cv::Vec3b(g, g, g);
    }
  }
  const int scale = std::max(1, (std::max(1, min_size_px) + cols - 1) / cols);
  cv::Mat image;
  cv::resize(grey, image, cv::Size(cols * scale, rows * scale), 0, 0, cv::INTER_NEAREST);

  constexpr int kShift = 4;
  const cv::Scalar best(60, 220, 60), other(0, 160, 255);
  const int thickness = std::max(1, image.cols / 400);
  const double font_scale = std::max(0.4, image.cols / 1400.0);
  auto toPx = [&](const Eigen::Vector3d& p, cv::Point& out_px) {
    Eigen::Vector2d uv;
    if (!projection.project(p, uv)) return false;
    // Pixel centres at integer (u, v): the scaled image's pixel centre is (u + 0.5)·s.
    out_px = cv::Point(static_cast<int>(std::lround((uv.x() + 0.5) * scale * (1 << kShift))),
                       static_cast<int>(std::lround((uv.y() + 0.5) * scale * (1 << kShift))));
    return std::abs(uv.x()) < 1e6 && std::abs(uv.y()) < 1e6;
  };
  std::vector<const Grasp*> order;
  for (const Grasp& g : grasps) order.push_back(&g);
  std::stable_sort(order.begin(), order.end(),
                   [](const Grasp* a, const Grasp* b) { return a->rank > b->rank; });
  for (const Grasp* g : order) {
    if (!g->position_m.allFinite() || !g->rotation.allFinite()) continue;
    const cv::Scalar colour = g->rank == 1 ? best : other;
    std::vector<std::vector<cv::Point>> hulls;
    for (const auto& prism : g->fingerPrisms(hand, finger_height_m)) {
      std::vector<cv::Point> pts;
      for (const Eigen::Vector3d& p : prism) {
        cv::Point px;
        if (toPx(p, px)) pts.push_back(px);
      }
      if (pts.size() < 3) continue;
      std::vector<cv::Point> hull;
      cv::convexHull(pts, hull);
      hulls.push_back(hull);
    }
    cv::Mat filled = image.clone();
    cv::fillPoly(filled, hulls, colour, cv::LINE_AA, kShift);
    cv::addWeighted(filled, 0.4, image, 0.6, 0.0, image);
    cv::polylines(image, hulls, true, colour, thickness, cv::LINE_AA, kShift);
    std::vector<cv::Point> tips;
    for (const Eigen::Vector3d& t : g->fingertips(hand)) {
      cv::Point px;
      if (toPx(t, px)) tips.push_back(px);
    }
    if (tips.size() >= 2)
      cv::polylines(image, std::vector<std::vector<cv::Point>>{tips}, tips.size() > 2, colour,
                    thickness, cv::LINE_AA, kShift);
    cv::Point centre;
    if (!toPx(g->position_m, centre)) continue;
    char label[32];
    std::snprintf(label, sizeof label, "%d (%.2f)", g->rank, g->score);
    const cv::Point text_at(centre.x / (1 << kShift) + 3 * thickness,
                            centre.y / (1 << kShift) - 3 * thickness);
    cv::putText(image, label, text_at, cv::FONT_HERSHEY_SIMPLEX, font_scale, cv::Scalar(0, 0, 0),
                thickness + 2, cv::LINE_AA);
    cv::putText(image, label, text_at, cv::FONT_HERSHEY_SIMPLEX, font_scale, colour, thickness,
                cv::LINE_AA);
  }
  return image;
}

void writeGraspPly(const std::string& path, const pcl::PointCloud<pcl::PointXYZ>& cloud,
                   const std::vector<Grasp>& grasps, const HandModel& hand,
                   double finger_height_m) {
  checkOutputPath(path, "PLY file");
  pcl::PointCloud<pcl::PointXYZRGB> vertices;
  for (const pcl::PointXYZ& p : cloud) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    pcl::PointXYZRGB v(std::uint8_t{170}, std::uint8_t{170}, std::uint8_t{170});
    v.x = p.x, v.y = p.y, v.z = p.z;
    vertices.push_back(v);
  }
  pcl::PolygonMesh mesh;
  const int count = static_cast<int>(grasps.size());
  for (const Grasp& g : grasps) {
    if (!g.position_m.allFinite() || !g.rotation.allFinite()) continue;
    std::uint8_t rgb[3];
    rankColour(g.rank, count, rgb);
    for (const auto& prism : g.fingerPrisms(hand, finger_height_m)) {
      const auto n = static_cast<std::uint32_t>(prism.size() / 2);
      const auto base = static_cast<std::uint32_t>(vertices.size());
      for (const Eigen::Vector3d& p : prism) {
        pcl::PointXYZRGB v(rgb[0], rgb[1], rgb[2]);
        v.x = static_cast<float>(p.x()), v.y = static_cast<float>(p.y()),
        v.z = static_cast<float>(p.z());
        vertices.push_back(v);
      }
      auto tri = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
        pcl::Vertices f;
        f.vertices = {static_cast<pcl::index_t>(base + a), static_cast<pcl::index_t>(base + b),
                      static_cast<pcl::index_t>(base + c)};
        mesh.polygons.push_back(f);
      };
      for (std::uint32_t i = 1; i + 1 < n; ++i) {
        tri(0, i + 1, i);          // the fingertip face
        tri(n, n + i, n + i + 1);  // the top face
      }
      for (std::uint32_t i = 0; i < n; ++i) {  // the sides
        const std::uint32_t j = (i + 1) % n;
        tri(i, j, n + j);
        tri(i, n + j, n + i);
      }
    }
  }
  vertices.width = static_cast<std::uint32_t>(vertices.size());
  vertices.height = 1;
  pcl::toPCLPointCloud2(vertices, mesh.cloud);
  // PCL's PLY writer writes to a path: write a private temporary file, then
  // replace the target all-or-nothing.
  char tmp[] = "/tmp/graspability-ply-XXXXXX";
  const int fd = mkstemp(tmp);
  if (fd < 0) throw std::runtime_error("cannot write PLY file '" + path + "': no temporary file");
  close(fd);
  int rc = -1;
  try {
    rc = io_detail::savePlyBinary(tmp, mesh);
  } catch (...) {
    std::remove(tmp);
    throw;
  }
  std::ifstream in(tmp, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  std::remove(tmp);
  if (rc < 0 || bytes.empty()) {
    throw std::runtime_error("cannot write PLY file '" + path + "': PCL's PLY writer failed");
  }
  writeFileAtomic(path, bytes, "PLY file");
}

void checkPlyOutputPath(const std::string& path) {
  checkOutputPath(path, "PLY file");
  io_detail::requirePclIo();
}

}  // namespace graspability
