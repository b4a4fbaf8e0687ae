/// @file search/response_engine.cpp
/// @brief The default implementations of ResponseEngine (response_engine.h).

#include <graspability/search/response_engine.h>

#include <opencv2/core.hpp>

#include <stdexcept>
#include <string>

namespace graspability {

void ResponseEngine::responsesBatch(
    const HandState* states, int count,
    const std::function<void(int, int, const cv::Mat&, const cv::Mat&)>& sink) const {
  for (int i = 0; i < count; ++i) {
    responses(states[i], [&](int level, const cv::Mat& t, const cv::Mat& c) { sink(i, level, t, c); });
  }
}

void ResponseEngine::windowResponses(const HandState& state, int level_in_batch,
                                     const cv::Rect& window, cv::Mat& t, cv::Mat& c) const {
  if (level_in_batch < 0) {
    throw std::invalid_argument("graspability::ResponseEngine::windowResponses: level index " +
                                std::to_string(level_in_batch) + " must be >= 0");
  }
  if (window.width <= 0 || window.height <= 0 || window.x < 0 || window.y < 0) {
    throw std::invalid_argument("graspability::ResponseEngine::windowResponses: window must be "
                                "non-empty and inside the map");
  }
  bool found = false;
  responses(state, [&](int level, const cv::Mat& t_map, const cv::Mat& c_map) {
    if (level != level_in_batch) return;
    if (window.x + window.width > t_map.cols || window.y + window.height > t_map.rows) {
      throw std::invalid_argument("graspability::ResponseEngine::windowResponses: window " +
                                  std::to_string(window.width) + "x" +
                                  std::to_string(window.height) + " at (" +
                                  std::to_string(window.x) + ", " + std::to_string(window.y) +
                                  ") is outside the " + std::to_string(t_map.cols) + "x" +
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

}  // namespace graspability
