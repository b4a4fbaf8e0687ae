// Micro-benchmarks of the stages on a synthetic bin at 2 mm cells, parallel
// hand: level masks, exact (FFT and box-sum) and eigen-fit responses, one full
// evaluateGraspability level at 5 mm/5°, and the refinement of the best
// coarse candidates. Run: build/tests/benchmarks/graspability_microbench.
#include <graspability/method.h>
#include "search/evaluator.h"
#include "search/exact_engine.h"
#include <graspability/scene/height_map_projection.h>
#include "search/refine.h"
#include <graspability/synthetic/synthetic.h>

#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

namespace {
using namespace graspability;
constexpr double kDeg = M_PI / 180.0;

struct Fixture {
  HandModel hand = HandModel::parallel(0.010, 0.020, 0.020, 0.060, 0.030);
  HeightMap map;
  std::vector<LevelMasks> masks;
  std::unique_ptr<ResponseEngine> exact, box, fit;  // FFT, box sums, eigen-fit
  Fixture() {
    const auto cloud = renderScene(makeNamedScene("bin", 1), 1);
    HeightMapParams mp;
    mp.resolution_m = 0.002;
    map = projectHeightMap(*cloud, nullptr, mp);
    exact = makeExactEngine(hand, 0.002);
    box = makeBoxEngine(hand, 0.002);
    fit = makeEngine(Method::EigenFit, hand, 0.002);
    SearchParams p;
    const auto levels = makeLevels(map, hand, p);
    masks.push_back(
        makeLevelMasks(map, levels.front(), hand.insertionDepth_m(), exact->padPx(), true));
  }
};
Fixture& fx() {
  static Fixture f;
  return f;
}

void BM_LevelMasks(benchmark::State& st) {
  auto& f = fx();
  for (auto _ : st)
    benchmark::DoNotOptimize(
        makeLevelMasks(f.map, f.masks[0].level_m, 0.03, f.exact->padPx(), true));
}
BENCHMARK(BM_LevelMasks)->Unit(benchmark::kMillisecond);

void responsesOf(benchmark::State& st, ResponseEngine& e) {
  e.setLevels(fx().masks);
  const HandState s{0.037, 33 * kDeg};
  for (auto _ : st)
    e.responses(s, [](int, const cv::Mat& t, const cv::Mat&) { benchmark::DoNotOptimize(t.data); });
}
void BM_ExactResponsesOneState(benchmark::State& st) { responsesOf(st, *fx().exact); }
void BM_EigenFitResponsesOneState(benchmark::State& st) { responsesOf(st, *fx().fit); }
BENCHMARK(BM_ExactResponsesOneState)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EigenFitResponsesOneState)->Unit(benchmark::kMillisecond);

// A batch of states (16 unless the argument says otherwise) through responsesBatch(): one GEMM per
// matrix for the eigen engine, 16 × 2 inverse FFTs for the exact engine (its default batch).
void batchOf(benchmark::State& st, ResponseEngine& e) {
  e.setLevels(fx().masks);
  std::vector<HandState> states;
  for (int i = 0; i < st.range(0); ++i)
    states.push_back({0.02 + 0.04 * (i % 17) / 16.0, (5.0 + 11.0 * i) * kDeg});
  for (auto _ : st) {
    e.responsesBatch(
        states.data(), static_cast<int>(states.size()),
        [](int, int, const cv::Mat& t, const cv::Mat&) { benchmark::DoNotOptimize(t.data); });
  }
}
void BM_ExactResponsesBatch(benchmark::State& st) { batchOf(st, *fx().exact); }
void BM_EigenFitResponsesBatch(benchmark::State& st) { batchOf(st, *fx().fit); }
BENCHMARK(BM_ExactResponsesBatch)->Unit(benchmark::kMillisecond)->Arg(16);
BENCHMARK(BM_EigenFitResponsesBatch)->Unit(benchmark::kMillisecond)->Arg(4)->Arg(16)->Arg(64);

void BM_EigenFitSetLevel(benchmark::State& st) {
  for (auto _ : st) fx().fit->setLevels(fx().masks);
}
BENCHMARK(BM_EigenFitSetLevel)->Unit(benchmark::kMillisecond);

// One angle's openings (5, 6, ..., 60 mm at 10 mm steps: the search's 10 mm
// grid), the block the box-sum engine shares its turned masks over.
void angleGroupOf(benchmark::State& st, ResponseEngine& e) {
  e.setLevels(fx().masks);
  std::vector<HandState> states;
  for (double d = 0.02; d <= 0.0601; d += 0.01) states.push_back({d, 33 * kDeg});
  for (auto _ : st) {
    e.responsesBatch(
        states.data(), static_cast<int>(states.size()),
        [](int, int, const cv::Mat& t, const cv::Mat&) { benchmark::DoNotOptimize(t.data); });
  }
}
void BM_ExactFftAngleGroup(benchmark::State& st) { angleGroupOf(st, *fx().exact); }
void BM_ExactBoxAngleGroup(benchmark::State& st) { angleGroupOf(st, *fx().box); }
BENCHMARK(BM_ExactFftAngleGroup)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ExactBoxAngleGroup)->Unit(benchmark::kMillisecond);

void evaluateOneLevel(benchmark::State& st, ResponseEngine& e, double step) {
  auto& f = fx();
  SearchParams p;
  p.max_levels = 1;
  const auto states = makeStateGrid(f.hand, step * 1e-3, step * kDeg);
  for (auto _ : st) benchmark::DoNotOptimize(evaluateGraspability(f.map, f.hand, states, e, p));
}
void BM_EvaluateExact5mm(benchmark::State& st) { evaluateOneLevel(st, *fx().exact, 5); }
void BM_EvaluateEigenFit5mm(benchmark::State& st) { evaluateOneLevel(st, *fx().fit, 5); }
void BM_EvaluateExactBox5mm(benchmark::State& st) { evaluateOneLevel(st, *fx().box, 5); }
BENCHMARK(BM_EvaluateExact5mm)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_EvaluateExactBox5mm)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_EvaluateEigenFit5mm)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_RefineTop6(benchmark::State& st) {
  auto& f = fx();
  SearchParams p;
  p.max_levels = 12;
  p.width_step_m = 0.01;
  p.angle_step_rad = 10 * kDeg;
  const auto states = makeStateGrid(f.hand, 0.01, 10 * kDeg);
  const auto coarse = evaluateGraspability(f.map, f.hand, states, *f.fit, p);
  RefineParams rp;
  for (auto _ : st)
    benchmark::DoNotOptimize(refineCandidates(f.map, f.hand, coarse, *f.fit, p, rp));
}
BENCHMARK(BM_RefineTop6)->Unit(benchmark::kMillisecond)->Iterations(2);
}  // namespace
