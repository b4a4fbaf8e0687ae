/// @file io/overlay.cpp
/// @brief renderOverlay() and writeImage().

#include <graspability/io/atomic_file.h>
#include <graspability/io/io.h>

#include "io/io_util.h"
#include "io/image_codecs.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability {
namespace {

constexpr int kShift = 4;  // sub-pixel bits of the OpenCV drawing calls
constexpr double kShiftScale = 1 << kShift;
constexpr int kMaxSidePx = 16384;

const cv::Scalar kBestColour(60, 220, 60);   // BGR green: rank 1
const cv::Scalar kOtherColour(0, 160, 255);  // BGR orange: the others

/// Grey image of the map: known cells 40..255 by height, unknown 0, background
/// (empty-bin capture, outside the object mask) tinted blue, a detected
/// container's walls and rim tinted purple.
cv::Mat greyMap(const HeightMap& map) {
  double lo = 0, hi = 0;
  const bool any = map.heightRange(lo, hi);
  const bool has_bg = !map.background.empty() && map.background.size() == map.height_m.size() &&
                      map.background.type() == CV_8UC1;
  cv::Mat out(map.rows(), map.cols(), CV_8UC3, cv::Scalar(0, 0, 0));
  const double span = hi - lo;
  for (int r = 0; r < map.rows(); ++r) {
    const float* h = map.height_m.ptr<float>(r);
    cv::Vec3b* px = out.ptr<cv::Vec3b>(r);
    for (int c = 0; c < map.cols(); ++c) {
      if (!any || !std::isfinite(h[c])) continue;
      const double t = span > 0 ? (h[c] - lo) / span : 1.0;
      const int g = static_cast<int>(std::lround(40.0 + 215.0 * std::clamp(t, 0.0, 1.0)));
      const unsigned char label = has_bg ? map.background.at<unsigned char>(r, c) : 0;
      if (label == kBackgroundContainer) {
        px[c] = cv::Vec3b(static_cast<unsigned char>(std::min(255, 90 + g / 2)),
                          static_cast<unsigned char>(g * 2 / 5),
                          static_cast<unsigned char>(std::min(255, 70 + g / 2)));
      } else if (label == kBackgroundIntruder) {  // a body entering the view: cyan
        px[c] = cv::Vec3b(static_cast<unsigned char>(std::min(255, 90 + g / 2)),
                          static_cast<unsigned char>(std::min(255, 90 + g / 2)),
                          static_cast<unsigned char>(g / 4));
      } else if (label == kBackgroundOutside) {  // beyond the support's extent: dimmed blue
        px[c] = cv::Vec3b(static_cast<unsigned char>(40 + g / 3), static_cast<unsigned char>(g / 4),
                          static_cast<unsigned char>(g / 4));
      } else if (label != 0) {
        px[c] =
            cv::Vec3b(static_cast<unsigned char>(std::min(255, 110 + g / 2)),
                      static_cast<unsigned char>(g * 3 / 5), static_cast<unsigned char>(g * 3 / 5));
      } else {
        px[c] = cv::Vec3b(static_cast<unsigned char>(g), static_cast<unsigned char>(g),
                          static_cast<unsigned char>(g));
      }
    }
  }
  return out;
}

/// Fixed-point OpenCV coordinates of continuous cell coordinates (col, row)
/// in an image upscaled by `scale` (cell c covers pixels [c·s, (c+1)·s)).
cv::Point toImage(double col, double row, int scale) {
  const double x = col * scale - 0.5;
  const double y = row * scale - 0.5;
  return {static_cast<int>(std::lround(x * kShiftScale)),
          static_cast<int>(std::lround(y * kShiftScale))};
}

}  // namespace

cv::Mat renderOverlay(const HeightMap& map, const std::vector<Grasp>& grasps, const HandModel& hand,
                      int min_size_px) {
  if (map.empty() || map.height_m.type() != CV_32FC1) {
    throw std::invalid_argument("renderOverlay: the height map is empty (run compute() first)");
  }
  if (min_size_px < 1 || min_size_px > kMaxSidePx) {
    throw std::invalid_argument("renderOverlay: min_size_px = " + std::to_string(min_size_px) +
                                " is outside [1, " + std::to_string(kMaxSidePx) + "]");
  }
  const double res = map.frame.resolution_m;
  if (!std::isfinite(res) || res <= 0) {
    throw std::invalid_argument("renderOverlay: the height map resolution is not positive");
  }
  int scale = std::max(1, (min_size_px + map.cols() - 1) / map.cols());
  // Keep the image bounded for extreme aspect ratios.
  scale = std::min(scale, std::max(1, kMaxSidePx / std::max(map.rows(), map.cols())));

  cv::Mat image;
  cv::resize(greyMap(map), image, cv::Size(map.cols() * scale, map.rows() * scale), 0, 0,
             cv::INTER_NEAREST);

  const int thickness = std::max(1, image.cols / 400);
  const double font_scale = std::max(0.4, image.cols / 1400.0);
  // Draw the weakest first so that rank 1 ends on top.
  std::vector<const Grasp*> order;
  for (const Grasp& g : grasps) order.push_back(&g);
  std::stable_sort(order.begin(), order.end(),
                   [](const Grasp* a, const Grasp* b) { return a->rank > b->rank; });

  for (const Grasp* g : order) {
    if (!std::isfinite(g->pixel.x()) || !std::isfinite(g->pixel.y()) ||
        !std::isfinite(g->opening_width_m) || !std::isfinite(g->angle_rad)) {
      continue;
    }
    const cv::Scalar colour = g->rank == 1 ? kBestColour : kOtherColour;
    const HandState state{g->opening_width_m, g->angle_rad};
    auto cell = [&](const Eigen::Vector2d& hand_xy) {
      // Hand frame x → columns, y → rows; metres → cells.
      return toImage(g->pixel.x() + hand_xy.x() / res, g->pixel.y() + hand_xy.y() / res, scale);
    };

    std::vector<std::vector<cv::Point>> fingers;
    for (const Polygon2d& poly : hand.fingerPolygons(state)) {
      std::vector<cv::Point> pts;
      for (const Eigen::Vector2d& p : poly) pts.push_back(cell(p));
      if (pts.size() >= 3) fingers.push_back(pts);
    }
    cv::Mat filled = image.clone();
    cv::fillPoly(filled, fingers, colour, cv::LINE_AA, kShift);
    cv::addWeighted(filled, 0.4, image, 0.6, 0.0, image);
    cv::polylines(image, fingers, true, colour, thickness, cv::LINE_AA, kShift);

    const std::vector<Eigen::Vector2d> tips = hand.fingertipPositions(state);
    std::vector<cv::Point> tip_px;
    for (const Eigen::Vector2d& t : tips) tip_px.push_back(cell(t));
    if (tip_px.size() == 2) {
      cv::line(image, tip_px[0], tip_px[1], colour, thickness, cv::LINE_AA, kShift);
    } else if (tip_px.size() > 2) {
      cv::polylines(image, std::vector<std::vector<cv::Point>>{tip_px}, true, colour, thickness,
                    cv::LINE_AA, kShift);
    }

    const cv::Point centre = toImage(g->pixel.x(), g->pixel.y(), scale);
    const cv::Point text_at(centre.x / (1 << kShift) + 2 * thickness,
                            centre.y / (1 << kShift) - 2 * thickness);
    char label_text[32];
    std::snprintf(label_text, sizeof label_text, "%d (%.2f)", g->rank, g->score);
    const std::string label = label_text;  // the legend: rank and score
    cv::putText(image, label, text_at, cv::FONT_HERSHEY_SIMPLEX, font_scale, cv::Scalar(0, 0, 0),
                thickness + 2, cv::LINE_AA);
    cv::putText(image, label, text_at, cv::FONT_HERSHEY_SIMPLEX, font_scale, colour, thickness,
                cv::LINE_AA);
  }
  return image;
}

void checkImageOutputPath(const std::string& path) {
  const std::string ext = io_detail::lowerExtension(path);
  bool writer = false;
  try {
    writer = !ext.empty() && io_detail::haveImageWriter(path);
  } catch (const cv::Exception&) {
    writer = false;
  }
  if (!writer) {
    throw std::runtime_error(
        "cannot write image " + io_detail::quoted(path) + ": " +
        (ext.empty() ? std::string("no extension") : "unknown extension '" + ext + "'") +
        " (use .png)");
  }
  checkOutputPath(path, "image");
}

void writeImage(const std::string& path, const cv::Mat& image) {
  const std::string where = io_detail::quoted(path);
  if (image.empty())
    throw std::runtime_error("cannot write image " + where + ": the image is empty");
  checkImageOutputPath(path);
  std::vector<uchar> bytes;
  bool ok = false;
  try {
    ok = io_detail::imencodeImage(io_detail::lowerExtension(path), image, bytes);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot write image " + where +
                             " (unknown extension or unsupported format? use .png): " + e.what());
  }
  if (!ok) {
    throw std::runtime_error("cannot write image " + where +
                             " (the encoder refused the image; check the extension, e.g. .png)");
  }
  writeFileAtomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
                  "image");
}

}  // namespace graspability
