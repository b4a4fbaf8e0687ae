/// @file search/response_engine.cpp
/// @brief The default implementations of ResponseEngine (response_engine.h).

#include "search/response_engine.h"

#include "detail/simd.h"
#include "search/engine_checks.h"
#include "search/scoring.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cstdint>
#include <cstring>

#include <stdexcept>
#include <string>

namespace graspability {

void ResponseEngine::responsesBatch(
    const HandState* states, int count,
    const std::function<void(int, int, const cv::Mat&, const cv::Mat&)>& sink) const {
  for (int i = 0; i < count; ++i) {
    responses(states[i],
              [&](int level, const cv::Mat& t, const cv::Mat& c) { sink(i, level, t, c); });
  }
}

void ResponseEngine::graspableBatch(
    const HandState* states, int count, const float* contact_bars, float collision_tolerance,
    const std::function<void(int, int, const GraspableMap&)>& sink) const {
  thread_local GraspableMap map;
  thread_local cv::Mat binary;
  responsesBatch(states, count, [&](int i, int level, const cv::Mat& t_map, const cv::Mat& c_map) {
    if (i < 0 || i >= count || t_map.size() != c_map.size() || t_map.type() != CV_32FC1 ||
        c_map.type() != CV_32FC1) {
      throw std::runtime_error("graspability::ResponseEngine::graspableBatch: engine '" + name() +
                               "' returned a state outside the batch or T and C of different "
                               "sizes or types");
    }
    detail::binariseMap(t_map, c_map, contact_bars[i], collision_tolerance, binary, map);
    sink(i, level, map);
  });
}

void ResponseEngine::windowResponses(const HandState& state, int level_in_batch,
                                     const cv::Rect& window, cv::Mat& t, cv::Mat& c) const {
  if (level_in_batch < 0) {
    throw std::invalid_argument("graspability::ResponseEngine::windowResponses: level index " +
                                std::to_string(level_in_batch) + " must be >= 0");
  }
  if (window.width <= 0 || window.height <= 0 || window.x < 0 || window.y < 0) {
    throw std::invalid_argument(
        "graspability::ResponseEngine::windowResponses: window must be "
        "non-empty and inside the map");
  }
  bool found = false;
  responses(state, [&](int level, const cv::Mat& t_map, const cv::Mat& c_map) {
    if (level != level_in_batch) return;
    if (window.x + window.width > t_map.cols || window.y + window.height > t_map.rows) {
      throw std::invalid_argument(
          "graspability::ResponseEngine::windowResponses: window " + std::to_string(window.width) +
          "x" + std::to_string(window.height) + " at (" + std::to_string(window.x) + ", " +
          std::to_string(window.y) + ") is outside the " + std::to_string(t_map.cols) + "x" +
          std::to_string(t_map.rows) + " map");
    }
    t_map(window).copyTo(t);
    c_map(window).copyTo(c);
    found = true;
  });
  if (!found) {
    throw std::invalid_argument("graspability::ResponseEngine::windowResponses: level index " +
                                std::to_string(level_in_batch) + " is not in the current batch");
  }
}

void ResponseEngine::windowGraspable(const HandState& state, int level_in_batch,
                                     const cv::Rect& window, float contact_bar,
                                     float collision_tolerance, cv::Mat& b) const {
  thread_local cv::Mat t, c;
  windowResponses(state, level_in_batch, window, t, c);
  b.create(t.size(), CV_32FC1);
  for (int r = 0; r < t.rows; ++r) {
    const float* tr = t.ptr<float>(r);
    const float* cr = c.ptr<float>(r);
    float* br = b.ptr<float>(r);
    for (int k = 0; k < t.cols; ++k)
      br[k] = detail::graspableCell(tr[k], cr[k], contact_bar, collision_tolerance) ? 1.0f : 0.0f;
  }
}

namespace detail {

GRASPABILITY_SIMD_CLONES bool allFinite(const cv::Mat& m) {
  // A float is NaN or infinite when its exponent bits are all set.
  constexpr std::uint32_t kExponent = 0x7f800000u;
  std::uint32_t bad = 0;
  for (int r = 0; r < m.rows; ++r) {
    const float* p = m.ptr<float>(r);
    for (int c = 0; c < m.cols; ++c) {
      std::uint32_t bits;
      std::memcpy(&bits, p + c, sizeof bits);
      bad |= static_cast<std::uint32_t>((bits & kExponent) == kExponent);
    }
    if (bad) return false;
  }
  return true;
}

}  // namespace detail

}  // namespace graspability
