#pragma once
/// @file progress.h
/// @brief Progress reporting of long work (a fine state grid, building a
///        bank, the bench), for front ends that draw a progress line.

#include <cstddef>
#include <functional>

namespace graspability {

/// Called as work advances: `stage` names the work ("search", "bank"),
/// `done` of `total` units are finished (0 <= done <= total). Calls are
/// serialised by the caller (never two at once, even from worker threads),
/// `done` never decreases within a stage, and the last call of a stage has
/// done == total. An exception thrown by the callback abandons the work and
/// propagates to the caller of the long function.
using ProgressCallback =
    std::function<void(const char* stage, std::size_t done, std::size_t total)>;

}  // namespace graspability
