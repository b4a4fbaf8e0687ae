#pragma once
/// @file search/level_masks.h
/// @brief The contact and collision masks of one level (eq. 1 of the paper).

#include <graspability/scene/height_map.h>

#include <opencv2/core/mat.hpp>

namespace graspability {

/// Masks of one level, padded by the template radius R on every side
/// (CV_32F, (rows + 2R) × (cols + 2R)). Outside the map contact is 0 and
/// collision follows unknown_is_obstacle.
struct LevelMasks {
  double level_m = 0;
  cv::Mat contact;    ///< O_t = [O >= h], background and unknown excluded
  cv::Mat collision;  ///< O_c = [O >= h − w] (background cells too), unknown (and outside) per
                      ///< unknown_is_obstacle
};

/// How the masks of a level treat depth: the fingers go w below the level h,
/// but stop `floor_clearance_m` above the support surface; a level is usable
/// above a cell only if the fingers still reach min_grip_depth_m below h
/// there. With min_grip_depth_m = insertion_depth_m these are the paper's
/// masks for a fixed insertion (eq. 1). Metres.
struct LevelMaskParams {
  double insertion_depth_m = 0;  ///< w
  double min_grip_depth_m = 0;   ///< in (0, w]
  double floor_clearance_m = 0;  ///< >= 0
  /// Support height used where map.support_m is empty (−inf: none, the fingers
  /// always go w deep).
  double constant_support_m = 0;
  bool unknown_is_obstacle = true;  ///< see SearchParams::unknown_is_obstacle
};

/// Masks of eq. 1 with variable insertion: per cell x with support s(x), the
/// fingertips stop at max(h − w, s(x) + clearance); O_c(x) = [O(x) >= stop],
/// O_t(x) = [O(x) >= h] ∧ [h − stop >= min grip]. Unknown cells never give
/// contact; where the map has a shadow ceiling the fingers may stop just above
/// it too (nothing hidden rises higher), so they collide only when that stop
/// leaves less than the minimum grip, and always beyond the workspace (cells
/// labelled kBackgroundContainer or kBackgroundOutside: no finger enters
/// unseen space beyond a wall or the support's edge); without a ceiling, per
/// unknown_is_obstacle. Padded as makeLevelMasks() below.
/// @throws std::invalid_argument as makeLevelMasks() below.
LevelMasks makeLevelMasks(const HeightMap& map, double level_m, int pad_px,
                          const LevelMaskParams& params);

/// Builds the masks of eq. 1 for level `level_m` (heights compared in the
/// map's float precision). Background cells follow the height rule for
/// collision and never give contact.
/// @throws std::invalid_argument for a non-finite level, a negative depth or
///         pad, or a map whose height/background matrices are malformed.
LevelMasks makeLevelMasks(const HeightMap& map, double level_m, double insertion_depth_m,
                          int pad_px, bool unknown_is_obstacle);

}  // namespace graspability
