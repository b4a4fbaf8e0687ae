#pragma once
/// @file search/engine_checks.h
/// @brief Private argument checks shared by the response engines, the
///        evaluator and the refinement (exact_engine.cpp, eigen_engine.cpp,
///        evaluator.cpp, level_masks.cpp, refine.cpp): the height map, the
///        engine's resolution, a batch of level masks and windowResponses().

#include <graspability/scene/height_map.h>
#include "search/level_masks.h"
#include "search/response_engine.h"

#include "detail/format.h"

#include <opencv2/core.hpp>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability::detail {

/// Whether every value of `m` (CV_32F, any steps) is finite: cv::checkRange()
/// without range, in one vectorised pass (response_engine.cpp).
bool allFinite(const cv::Mat& m);

/// Throws std::invalid_argument naming `where` unless the height map is CV_32F
/// (or empty), its background empty or CV_8U of its size, and its resolution
/// finite and > 0.
inline void checkHeightMap(const HeightMap& map, const char* where) {
  if (!map.height_m.empty() && map.height_m.type() != CV_32FC1) {
    throw std::invalid_argument(std::string(where) + ": height map must be CV_32F, got type " +
                                std::to_string(map.height_m.type()));
  }
  if (!map.background.empty() &&
      (map.background.type() != CV_8UC1 || map.background.size() != map.height_m.size())) {
    throw std::invalid_argument(std::string(where) +
                                ": background must be empty or CV_8U of the map's size");
  }
  if (!std::isfinite(map.frame.resolution_m) || map.frame.resolution_m <= 0.0) {
    throw std::invalid_argument(std::string(where) + ": map resolution " +
                                formatNumber(map.frame.resolution_m) + " m must be finite and > 0");
  }
}

/// The check of ResponseEngine::setLevels() for every engine: each level's
/// masks CV_32F, finite, of one size for the whole batch, and at least the
/// template's side `template_px` (masks padded by `pad_px`). Returns the
/// padded size (empty for an empty batch). `engine` names the engine class.
/// @throws std::invalid_argument naming the engine and the level.
inline cv::Size checkLevelBatch(const char* engine, const std::vector<LevelMasks>& levels,
                                int template_px, int pad_px) {
  cv::Size padded;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const LevelMasks& level = levels[i];
    const std::string where =
        std::string("graspability::") + engine + "::setLevels: level " + std::to_string(i);
    if (level.contact.type() != CV_32FC1 || level.collision.type() != CV_32FC1)
      throw std::invalid_argument(where + ": masks must be CV_32F");
    if (level.contact.size() != level.collision.size())
      throw std::invalid_argument(where + ": contact and collision masks differ in size");
    if (i == 0) padded = level.contact.size();
    if (level.contact.size() != padded)
      throw std::invalid_argument(where + ": all levels of a batch must have the same size");
    if (padded.width < template_px || padded.height < template_px) {
      throw std::invalid_argument(where + ": masks of " + std::to_string(padded.width) + "x" +
                                  std::to_string(padded.height) +
                                  " are smaller than the template (" + std::to_string(template_px) +
                                  " px); pad them by padPx() = " + std::to_string(pad_px));
    }
    if (!allFinite(level.contact) || !allFinite(level.collision))
      throw std::invalid_argument(where + ": masks hold NaN or infinite values");
  }
  return padded;
}

/// Throws std::invalid_argument naming `where` unless the map's resolution is
/// finite and > 0 and, when the engine knows its own (> 0), equal to it.
inline void checkEngineResolution(const HeightMap& map, const ResponseEngine& engine,
                                  const char* where) {
  const double res = map.frame.resolution_m;
  if (!std::isfinite(res) || res <= 0.0) {
    throw std::invalid_argument(std::string(where) + ": map resolution " + formatNumber(res) +
                                " m must be finite and > 0");
  }
  const double engine_res = engine.resolution_m();
  if (engine_res > 0.0 && std::abs(engine_res - res) > 1e-9 * res) {
    throw std::invalid_argument(std::string(where) + ": engine '" + engine.name() +
                                "' was made for a resolution of " + formatNumber(engine_res) +
                                " m, the map has " + formatNumber(res) + " m");
  }
}

/// Throws std::invalid_argument naming `where` unless `level_in_batch` is in
/// [0, levels) and `window` is non-empty and inside a cols × rows map.
inline void checkWindowArguments(const char* where, int level_in_batch, int levels,
                                 const cv::Rect& window, int cols, int rows) {
  if (level_in_batch < 0 || level_in_batch >= levels) {
    throw std::invalid_argument(
        std::string(where) + ": level index " + std::to_string(level_in_batch) +
        " is not in the current batch of " + std::to_string(levels) + " levels");
  }
  if (window.width <= 0 || window.height <= 0 || window.x < 0 || window.y < 0 ||
      window.x + window.width > cols || window.y + window.height > rows) {
    throw std::invalid_argument(std::string(where) + ": window " + std::to_string(window.width) +
                                "x" + std::to_string(window.height) + " at (" +
                                std::to_string(window.x) + ", " + std::to_string(window.y) +
                                ") is empty or outside the " + std::to_string(cols) + "x" +
                                std::to_string(rows) + " map");
  }
}

}  // namespace graspability::detail
