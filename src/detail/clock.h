#pragma once
/// @file detail/clock.h
/// @brief Private helper: the stage timer of the pipeline and the scene stage.

#include <chrono>

namespace graspability::detail {

using Clock = std::chrono::steady_clock;

/// Seconds from `t0` to now; `t0` becomes now (the start of the next stage).
inline double secondsSince(Clock::time_point& t0) {
  const Clock::time_point t1 = Clock::now();
  const double s = std::chrono::duration<double>(t1 - t0).count();
  t0 = t1;
  return s;
}

}  // namespace graspability::detail
