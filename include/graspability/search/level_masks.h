#pragma once
/// @file search/level_masks.h
/// @brief The contact and collision masks of one level (eq. 1 of the paper).

#include <graspability/height_map/height_map.h>

#include <opencv2/core/mat.hpp>

namespace graspability {

/// Masks of one level, padded by the template radius R on every side
/// (CV_32F, (rows + 2R) × (cols + 2R)). Outside the map contact is 0 and
/// collision follows unknown_is_obstacle.
struct LevelMasks {
  double level_m = 0;
  cv::Mat contact;    ///< O_t = [O >= h], background and unknown excluded
  cv::Mat collision;  ///< O_c = [O >= h − w] (background cells too), unknown (and outside) per unknown_is_obstacle
};

/// Builds the masks of eq. 1 for level `level_m` (heights compared in the
/// map's float precision). Background cells follow the height rule for
/// collision and never give contact.
/// @throws std::invalid_argument for a non-finite level, a negative depth or
///         pad, or a map whose height/background matrices are malformed.
LevelMasks makeLevelMasks(const HeightMap& map, double level_m, double insertion_depth_m,
                          int pad_px, bool unknown_is_obstacle);

}  // namespace graspability
