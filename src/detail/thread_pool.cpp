/// @file detail/thread_pool.cpp
/// @brief The library's parallel-for (detail/thread_pool.h).

#include "detail/thread_pool.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

namespace graspability::detail {
namespace {

ThreadPoolHooks& hooks() {
  static ThreadPoolHooks h;
  return h;
}

}  // namespace

ThreadPoolHooks setThreadPoolHooks(ThreadPoolHooks h) {
  std::swap(hooks(), h);
  return h;
}

int workerCount(int n, int threads) {
  const unsigned hw = std::thread::hardware_concurrency();
  const int wanted = threads > 0 ? threads : static_cast<int>(hw > 0 ? hw : 1);
  return std::max(1, std::min(n, wanted));
}

void parallelFor(int n, int threads, const std::function<void(int, int)>& f) {
  const ThreadPoolHooks& h = hooks();
  const int workers = workerCount(n, threads);
  if (workers <= 1) {
    if (h.on_worker) h.on_worker();
    for (int i = 0; i < n; ++i) f(i, 0);
    return;
  }
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&](int worker) {
    try {
      if (h.on_worker) h.on_worker();
      for (int i = next++; i < n; i = next++) f(i, worker);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      next = n;
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(workers - 1));
  int not_started = 0;
  std::string reason;
  for (int t = 1; t < workers; ++t) {
    try {
      if (h.before_start) h.before_start(t);
      pool.emplace_back(work, t);
    } catch (const std::system_error& e) {
      not_started = workers - t;  // this one and the rest are not tried
      reason = e.what();
      break;
    }
  }
  if (not_started > 0)
    next = n;  // the started workers stop after their current index
  else
    work(0);
  for (auto& t : pool) t.join();
  if (not_started > 0) {
    throw std::runtime_error("graspability: could not start " + std::to_string(not_started) +
                             " of " + std::to_string(workers - 1) + " worker threads (" + reason +
                             "); use fewer threads (SearchParams::threads, RefineParams::threads)");
  }
  if (error) std::rethrow_exception(error);
}

void parallelFor(int n, int threads, const std::function<void(int)>& f) {
  parallelFor(n, threads, [&f](int i, int) { f(i); });
}

}  // namespace graspability::detail
