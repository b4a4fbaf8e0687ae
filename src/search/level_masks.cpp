/// @file search/level_masks.cpp
/// @brief The masks of one level (eq. 1; level_masks.h).

#include "search/level_masks.h"

#include "detail/format.h"
#include "detail/simd.h"
#include "search/engine_checks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include <stdexcept>
#include <string>
#include <vector>

namespace graspability {

using detail::formatNumber;
namespace {
std::string num(double v) { return formatNumber(v); }
}  // namespace

namespace {
void checkMaskArgs(const HeightMap& map, double level_m, int pad_px, const LevelMaskParams& p) {
  detail::checkHeightMap(map, "graspability::makeLevelMasks");
  if (!std::isfinite(level_m)) {
    throw std::invalid_argument("graspability::makeLevelMasks: level_m = " + num(level_m) +
                                " must be finite");
  }
  if (!std::isfinite(p.insertion_depth_m) || p.insertion_depth_m < 0.0) {
    throw std::invalid_argument("graspability::makeLevelMasks: insertion_depth_m = " +
                                num(p.insertion_depth_m) + " must be finite and >= 0");
  }
  if (!std::isfinite(p.min_grip_depth_m) || p.min_grip_depth_m < 0.0 ||
      p.min_grip_depth_m > p.insertion_depth_m) {
    throw std::invalid_argument(
        "graspability::makeLevelMasks: min_grip_depth_m = " + num(p.min_grip_depth_m) +
        " must be in [0, insertion_depth_m = " + num(p.insertion_depth_m) + "]");
  }
  if (!std::isfinite(p.floor_clearance_m) || p.floor_clearance_m < 0.0) {
    throw std::invalid_argument("graspability::makeLevelMasks: floor_clearance_m = " +
                                num(p.floor_clearance_m) + " must be finite and >= 0");
  }
  if (pad_px < 0) {
    throw std::invalid_argument("graspability::makeLevelMasks: pad_px = " + std::to_string(pad_px) +
                                " must be >= 0");
  }
  if (!map.support_m.empty() &&
      (map.support_m.type() != CV_32FC1 || map.support_m.size() != map.height_m.size())) {
    throw std::invalid_argument(
        "graspability::makeLevelMasks: support_m must be empty or CV_32F of the map's size");
  }
  if (!map.unknown_ceiling_m.empty() && (map.unknown_ceiling_m.type() != CV_32FC1 ||
                                         map.unknown_ceiling_m.size() != map.height_m.size())) {
    throw std::invalid_argument(
        "graspability::makeLevelMasks: unknown_ceiling_m must be empty or CV_32F of the map's "
        "size");
  }
}

/// One row of makeLevelMasks() (eq. 1 with the support, the insertion depth
/// and the shadow ceiling), without branches so that it is vectorised:
/// every cell's contact and collision values are computed both ways and the
/// known or unknown one selected, the same floats as the per-cell branches.
/// `ceil_row` null: unknown cells are `unknown_collision`.
GRASPABILITY_SIMD_CLONES void levelMaskRow(const float* o, const unsigned char* bg,
                                           const float* sup, const float* ceil_row, int cols,
                                           float contact_level, float deepest, float grip_bar,
                                           float clearance, float unknown_collision, float* t,
                                           float* c) {
  for (int k = 0; k < cols; ++k) {
    // The fingertips stop at the deeper of h − w and just above the support.
    const float stop = std::max(deepest, sup[k] + clearance);
    const bool grips = contact_level - stop >= grip_bar;
    const float h = o[k];
    const bool known = std::abs(h) <= std::numeric_limits<float>::max();  // finite
    const bool touches = (bg[k] == 0) & grips & (h >= contact_level);     // & not &&: no branch
    t[k] = (known & touches) ? 1.0f : 0.0f;
    const float known_c = h >= stop ? 1.0f : 0.0f;
    c[k] = known ? known_c : unknown_collision;
  }
  // The ceiling in a second pass: in one loop with a flag for it, GCC did not
  // vectorise the AVX2 clone (137 M instructions against 42 M on depth_1).
  if (!ceil_row) return;
  for (int k = 0; k < cols; ++k) {
    // Nothing hidden here rises above the ceiling: a finger may stop just
    // above it (as above the support) if it still grips deep enough.
    const float stop = std::max(deepest, sup[k] + clearance);
    const float unknown_stop = std::max(stop, ceil_row[k] + clearance);
    // Beyond the workspace (a container's walls and rim, beyond the support's
    // extent) no finger enters space the sensor did not see.
    const bool beyond = (bg[k] == kBackgroundContainer) | (bg[k] == kBackgroundOutside);
    const float unknown_c = (contact_level - unknown_stop >= grip_bar) & !beyond ? 0.0f : 1.0f;
    const bool known = std::abs(o[k]) <= std::numeric_limits<float>::max();
    c[k] = known ? c[k] : unknown_c;
  }
}

}  // namespace

LevelMasks makeLevelMasks(const HeightMap& map, double level_m, int pad_px,
                          const LevelMaskParams& p) {
  checkMaskArgs(map, level_m, pad_px, p);
  const int rows = map.rows(), cols = map.cols();
  const float unknown_value = p.unknown_is_obstacle ? 1.0f : 0.0f;
  LevelMasks masks;
  masks.level_m = level_m;
  masks.contact = cv::Mat::zeros(rows + 2 * pad_px, cols + 2 * pad_px, CV_32FC1);
  masks.collision =
      cv::Mat(rows + 2 * pad_px, cols + 2 * pad_px, CV_32FC1, cv::Scalar(unknown_value));
  // Compared in the map's precision, so that a level taken from a cell's height holds that cell.
  const float contact_level = static_cast<float>(level_m);
  const float deepest = static_cast<float>(level_m - p.insertion_depth_m);
  const float grip = static_cast<float>(p.min_grip_depth_m);
  const float clearance = static_cast<float>(p.floor_clearance_m);
  const float constant_support = static_cast<float>(p.constant_support_m);
  const bool has_background = !map.background.empty();
  const bool has_support = !map.support_m.empty();
  const bool has_ceiling = !map.unknown_ceiling_m.empty();
  const float grip_bar = grip - 1e-6f;
  const float unknown_collision = unknown_value;
  std::vector<float> support_row(has_support ? 0 : static_cast<std::size_t>(cols),
                                 constant_support);
  std::vector<unsigned char> no_background(has_background ? 0 : static_cast<std::size_t>(cols), 0);
  for (int r = 0; r < rows; ++r) {
    const float* o = map.height_m.ptr<float>(r);
    const unsigned char* bg =
        has_background ? map.background.ptr<unsigned char>(r) : no_background.data();
    const float* sup = has_support ? map.support_m.ptr<float>(r) : support_row.data();
    const float* ceil_row = has_ceiling ? map.unknown_ceiling_m.ptr<float>(r) : nullptr;
    float* t = masks.contact.ptr<float>(r + pad_px) + pad_px;
    float* c = masks.collision.ptr<float>(r + pad_px) + pad_px;
    levelMaskRow(o, bg, sup, ceil_row, cols, contact_level, deepest, grip_bar, clearance,
                 unknown_collision, t, c);
  }
  return masks;
}

LevelMasks makeLevelMasks(const HeightMap& map, double level_m, double insertion_depth_m,
                          int pad_px, bool unknown_is_obstacle) {
  // The paper's masks: a fixed insertion w, no support surface (clearance below
  // everything), unknown cells by the flag.
  LevelMaskParams p;
  p.insertion_depth_m = insertion_depth_m;
  p.min_grip_depth_m = std::isfinite(insertion_depth_m) ? std::max(0.0, insertion_depth_m) : 0.0;
  p.floor_clearance_m = 0.0;
  p.constant_support_m = -std::numeric_limits<double>::infinity();
  p.unknown_is_obstacle = unknown_is_obstacle;
  HeightMap plain;
  plain.frame = map.frame;
  plain.height_m = map.height_m;
  plain.background = map.background;
  if (!std::isfinite(insertion_depth_m) || insertion_depth_m < 0.0) {
    throw std::invalid_argument("graspability::makeLevelMasks: insertion_depth_m = " +
                                num(insertion_depth_m) + " must be finite and >= 0");
  }
  return makeLevelMasks(plain, level_m, pad_px, p);
}

}  // namespace graspability
