#pragma once
/// @file detail/thread_pool.h
/// @brief Private: the one parallel-for of the library (evaluator, engines,
///        refinement). Honours the caller's thread count; a thread that cannot
///        be started is an exception, never std::terminate.

#include <functional>

namespace graspability::detail {

/// Workers parallelFor() uses for `n` items and a requested thread count:
/// min(n, threads) with threads = 0 meaning std::thread::hardware_concurrency()
/// (1 if unknown), and at least 1.
int workerCount(int n, int threads);

/// Runs f(i, worker) for i = 0 .. n − 1 on workerCount(n, threads) workers,
/// each index once, in any order; `worker` in [0, workers) names the worker
/// running it (0 is the calling thread), for per-worker scratch. After an
/// exception the remaining indices are skipped and the first exception is
/// rethrown here once every worker has stopped.
/// @throws std::runtime_error if a worker thread cannot be started (the
///         message says how many of how many could not, and to lower the
///         thread count); the threads that did start are joined first.
void parallelFor(int n, int threads, const std::function<void(int index, int worker)>& f);

/// parallelFor() without the worker number.
void parallelFor(int n, int threads, const std::function<void(int index)>& f);

/// Test hooks of parallelFor() (process-wide; tests only, not thread-safe to set).
struct ThreadPoolHooks {
  /// Called before the k-th extra thread of a parallelFor() is started (k = 1,
  /// 2, ...); may throw (std::system_error) to simulate a failed start.
  std::function<void(int k)> before_start;
  /// Called once by every worker (the calling thread included) before it takes work.
  std::function<void()> on_worker;
};
/// Installs `hooks` (empty members: none) and returns the previous ones.
ThreadPoolHooks setThreadPoolHooks(ThreadPoolHooks hooks);

}  // namespace graspability::detail
