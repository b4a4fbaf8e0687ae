// The library's one thread pool (src/detail/thread_pool.h): the thread count
// is honoured by every stage (evaluator, eigen engine transforms, refinement),
// and a worker thread that cannot be started is an exception, not a crash.

#include <graspability/graspability_estimation.h>
#include <graspability/scene/height_map_projection.h>
#include "pipeline.h"
#include <graspability/synthetic/synthetic.h>

#include "detail/thread_pool.h"

#include <gtest/gtest.h>

#include <pcl/point_types.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

namespace graspability {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

/// Records the threads that run pool workers while alive.
class ThreadRecorder {
 public:
  ThreadRecorder() {
    detail::ThreadPoolHooks h;
    h.on_worker = [this] {
      std::lock_guard<std::mutex> lock(mutex_);
      ids_.insert(std::this_thread::get_id());
      ++workers_;
    };
    previous_ = detail::setThreadPoolHooks(h);
  }
  ~ThreadRecorder() { detail::setThreadPoolHooks(previous_); }
  std::set<std::thread::id> ids() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return ids_;
  }
  int workers() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return workers_;
  }

 private:
  mutable std::mutex mutex_;
  std::set<std::thread::id> ids_;
  int workers_ = 0;
  detail::ThreadPoolHooks previous_;
};

/// Makes the k-th extra thread of every parallelFor() fail to start.
class FailingStart {
 public:
  explicit FailingStart(int k) {
    detail::ThreadPoolHooks h;
    h.before_start = [k](int started) {
      if (started == k)
        throw std::system_error(std::make_error_code(std::errc::resource_unavailable_try_again),
                                "simulated");
    };
    previous_ = detail::setThreadPoolHooks(h);
  }
  ~FailingStart() { detail::setThreadPoolHooks(previous_); }

 private:
  detail::ThreadPoolHooks previous_;
};

TEST(ThreadPool, WorkerCountHonoursTheRequest) {
  EXPECT_EQ(detail::workerCount(100, 1), 1);
  EXPECT_EQ(detail::workerCount(100, 3), 3);
  EXPECT_EQ(detail::workerCount(2, 8), 2);
  EXPECT_EQ(detail::workerCount(0, 8), 1);
  EXPECT_GE(detail::workerCount(100, 0), 1);
}

TEST(ThreadPool, RunsEveryIndexOnceOnTheRequestedThreads) {
  for (int threads : {1, 3}) {
    ThreadRecorder rec;
    std::vector<std::atomic<int>> hits(200);
    detail::parallelFor(200, threads, [&](int i, int worker) {
      EXPECT_GE(worker, 0);
      EXPECT_LT(worker, threads);
      ++hits[i];
    });
    for (const auto& h : hits) EXPECT_EQ(h.load(), 1);
    EXPECT_EQ(rec.workers(), threads);
    EXPECT_EQ(static_cast<int>(rec.ids().size()), threads);
    if (threads == 1) {
      EXPECT_EQ(*rec.ids().begin(), std::this_thread::get_id());
    }
  }
}

TEST(ThreadPool, RethrowsTheFirstWorkException) {
  EXPECT_THROW(detail::parallelFor(50, 3,
                                   [](int i) {
                                     if (i == 7) throw std::invalid_argument("seven");
                                   }),
               std::invalid_argument);
}

TEST(ThreadPool, AThreadThatCannotStartIsAnExceptionNotACrash) {
  const FailingStart fail(2);  // the second of three extra threads
  std::atomic<int> ran{0};
  try {
    detail::parallelFor(1000, 4, [&](int) { ++ran; });
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("could not start 2 of 3 worker threads"), std::string::npos) << what;
    EXPECT_NE(what.find("SearchParams::threads"), std::string::npos) << what;
  }
  EXPECT_LE(ran.load(), 1000);
}

struct PipelineScene {
  HeightMap map;
  HandModel hand = defaultParallelHand();
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;
};

const PipelineScene& scene() {
  static const PipelineScene s = [] {
    PipelineScene p;
    p.cloud = renderScene(makeNamedScene("box", 1), 1);
    HeightMapParams mp;
    mp.resolution_m = 0.004;
    p.map = projectHeightMap(*p.cloud, nullptr, mp);
    return p;
  }();
  return s;
}

PipelineParams coarseParams(int threads) {
  PipelineParams params;
  params.search.width_step_m = 0.010;
  params.search.angle_step_rad = 30 * kDeg;
  params.search.max_levels = 3;
  params.search.threads = threads;
  params.refine = true;  // the refinement's pool too
  params.refine_params.max_candidates = 3;
  params.eigen.bank.width_step_m = 0.010;
  params.eigen.bank.angle_step_rad = 15 * kDeg;
  return params;
}

// SearchParams::threads = 1 keeps every stage of every engine (the eigen
// engine's transforms in setLevels(), the evaluator, the refinement) on the
// calling thread; 2 threads do use a second one (so the hook does see them).
TEST(ThreadPool, OneThreadKeepsEveryEngineOnTheCallingThread) {
  for (Method method : {Method::Exact, Method::EigenGrid, Method::EigenLinear, Method::EigenFit}) {
    SCOPED_TRACE(toString(method));
    PipelineParams params = coarseParams(1);
    params.method = method;
    EngineCache engines;
    engines.get(method, scene().hand, scene().map.frame.resolution_m,
                params.eigen);  // bank outside
    PipelineResult one;
    std::set<std::thread::id> ids;
    {
      ThreadRecorder rec;
      one = runPipeline(scene().map, scene().hand, params, engines);
      ids = rec.ids();
    }
    ASSERT_FALSE(one.grasps.empty());
    ASSERT_EQ(ids.size(), 1u);
    EXPECT_EQ(*ids.begin(), std::this_thread::get_id());

    params.search.threads = 2;
    PipelineResult two;
    {
      ThreadRecorder rec;
      two = runPipeline(scene().map, scene().hand, params, engines);
      EXPECT_EQ(rec.ids().size(), 2u);
    }
    // The thread count does not change the result.
    ASSERT_EQ(one.grasps.size(), two.grasps.size());
    for (std::size_t i = 0; i < one.grasps.size(); ++i) {
      EXPECT_EQ(one.grasps[i].score, two.grasps[i].score);
      EXPECT_EQ(one.grasps[i].position_m, two.grasps[i].position_m);
    }
  }
}

TEST(ThreadPool, ComputeReturnsFalseWhenAThreadCannotStart) {
  GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(scene().cloud);
  est.setResolution(0.004);
  SearchParams search = est.getSearchParams();
  search.width_step_m = 0.010;
  search.angle_step_rad = 30 * kDeg;
  search.max_levels = 2;
  search.threads = 4;
  est.setSearchParams(search);
  std::vector<Grasp> grasps;
  {
    const FailingStart fail(1);
    EXPECT_FALSE(est.compute(grasps));
    EXPECT_TRUE(grasps.empty());
  }
  EXPECT_TRUE(est.compute(grasps));  // the same set-up without the failure
  EXPECT_FALSE(grasps.empty());
}

}  // namespace
}  // namespace graspability
