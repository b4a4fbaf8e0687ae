#pragma once
/// @file engine_util.h
/// @brief Private helpers shared by the response engines and the refinement
///        (exact_engine.cpp, eigen_engine.cpp, refine.cpp): a small thread
///        pool loop and the argument check of windowResponses().

#include <graspability/evaluator.h>
#include <graspability/height_map.h>

#include "format_util.h"

#include <opencv2/core/types.hpp>

#include <algorithm>
#include <cmath>
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace graspability::detail {

/// Runs f(0), ..., f(n − 1) on up to `threads` threads (0 = all hardware
/// threads), each index once, in any order. After an exception the remaining
/// indices are skipped and the first exception is rethrown here.
inline void parallelFor(int n, int threads, const std::function<void(int)>& f) {
  const unsigned hw = std::thread::hardware_concurrency();
  const int wanted = threads > 0 ? threads : static_cast<int>(hw > 0 ? hw : 1);
  const int workers = std::max(1, std::min(n, wanted));
  if (workers <= 1) {
    for (int i = 0; i < n; ++i) f(i);
    return;
  }
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&]() {
    for (int i = next++; i < n; i = next++) {
      try {
        f(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = n;
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(workers - 1);
  for (int t = 1; t < workers; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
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
    throw std::invalid_argument(std::string(where) + ": level index " +
                                std::to_string(level_in_batch) + " is not in the current batch of " +
                                std::to_string(levels) + " levels");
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
