/// @file search/level_masks.cpp
/// @brief The masks of one level (eq. 1; level_masks.h).

#include <graspability/search/level_masks.h>

#include "detail/format.h"
#include "search/engine_checks.h"

#include <cmath>
#include <opencv2/core.hpp>

#include <stdexcept>
#include <string>

namespace graspability {

using detail::formatNumber;
namespace {
std::string num(double v) { return formatNumber(v); }
}  // namespace

LevelMasks makeLevelMasks(const HeightMap& map, double level_m, double insertion_depth_m,
                          int pad_px, bool unknown_is_obstacle) {
  detail::checkHeightMap(map, "graspability::makeLevelMasks");
  if (!std::isfinite(level_m)) {
    throw std::invalid_argument("graspability::makeLevelMasks: level_m = " + num(level_m) +
                                " must be finite");
  }
  if (!std::isfinite(insertion_depth_m) || insertion_depth_m < 0.0) {
    throw std::invalid_argument("graspability::makeLevelMasks: insertion_depth_m = " +
                                num(insertion_depth_m) + " must be finite and >= 0");
  }
  if (pad_px < 0) {
    throw std::invalid_argument("graspability::makeLevelMasks: pad_px = " +
                                std::to_string(pad_px) + " must be >= 0");
  }
  const int rows = map.rows(), cols = map.cols();
  const float unknown_value = unknown_is_obstacle ? 1.0f : 0.0f;
  LevelMasks masks;
  masks.level_m = level_m;
  masks.contact = cv::Mat::zeros(rows + 2 * pad_px, cols + 2 * pad_px, CV_32FC1);
  masks.collision = cv::Mat(rows + 2 * pad_px, cols + 2 * pad_px, CV_32FC1, cv::Scalar(unknown_value));
  // Compared in the map's precision, so that a level taken from a cell's height holds that cell.
  const float contact_level = static_cast<float>(level_m);
  const float collision_level = static_cast<float>(level_m - insertion_depth_m);
  const bool has_background = !map.background.empty();
  for (int r = 0; r < rows; ++r) {
    const float* o = map.height_m.ptr<float>(r);
    const unsigned char* bg = has_background ? map.background.ptr<unsigned char>(r) : nullptr;
    float* t = masks.contact.ptr<float>(r + pad_px) + pad_px;
    float* c = masks.collision.ptr<float>(r + pad_px) + pad_px;
    for (int k = 0; k < cols; ++k) {
      const float h = o[k];
      if (!std::isfinite(h)) {
        t[k] = 0.0f;
        c[k] = unknown_value;
        continue;
      }
      const bool background = bg && bg[k] != 0;
      t[k] = (!background && h >= contact_level) ? 1.0f : 0.0f;
      c[k] = h >= collision_level ? 1.0f : 0.0f;
    }
  }
  return masks;
}

}  // namespace graspability
