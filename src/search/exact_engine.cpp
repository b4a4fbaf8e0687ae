/// @file search/exact_engine.cpp
/// @brief Exact FGE engine (Domae et al. 2014): every state's contact and
///        collision templates are rendered and correlated with the level
///        masks by FFT; each mask is transformed once per batch of levels.

#include "search/exact_engine.h"
#include <graspability/templates/template_bank.h>

#include "detail/simd.h"
#include "search/engine_checks.h"
#include "search/fft_correlator.h"
#include "search/scoring.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace graspability {
namespace {

using detail::FftCorrelator;

/// The bounding box of the cells of `m` (CV_32F) that are not 0 (NaN counts as not 0).
cv::Rect nonzeroBox(const cv::Mat& m) {
  int r_min = m.rows, r_max = -1, c_min = m.cols, c_max = -1;
  for (int r = 0; r < m.rows; ++r) {
    const float* row = m.ptr<float>(r);
    const float* end = row + m.cols;
    const float* first = std::find_if(row, end, [](float v) { return v != 0.0f; });
    if (first == end) continue;
    const float* last = end;
    while (*(last - 1) == 0.0f) --last;
    r_min = std::min(r_min, r);
    r_max = r;
    c_min = std::min(c_min, static_cast<int>(first - row));
    c_max = std::max(c_max, static_cast<int>(last - row) - 1);
  }
  return r_max < 0 ? cv::Rect() : cv::Rect(c_min, r_min, c_max - c_min + 1, r_max - r_min + 1);
}

/// Rows whose prefixes along are summed side by side (rowPrefixSums()).
constexpr int kPrefixLanes = 4;

/// rowPrefixSums() of the rows rows[0 .. n) (n <= kPrefixLanes, each with
/// begin < end) into `out` (already made): kPrefixLanes rows side by side
/// on the columns they share.
template <typename Out, typename In>
void prefixRows(const cv::Mat& in, const int* rows, int n, const std::vector<int>& begin,
                const std::vector<int>& end, cv::Mat& out) {
  constexpr int kLanes = kPrefixLanes;
  const In* a[kLanes];
  Out* p[kLanes];
  double sum[kLanes];
  int c0[kLanes], c1[kLanes];
  int m0 = std::numeric_limits<int>::min(), m1 = std::numeric_limits<int>::max();
  for (int i = 0; i < n; ++i) {
    c0[i] = begin[static_cast<std::size_t>(rows[i])];
    c1[i] = end[static_cast<std::size_t>(rows[i])];
    a[i] = in.ptr<In>(rows[i]);
    p[i] = out.ptr<Out>(rows[i]);
    p[i][c0[i]] = 0;
    sum[i] = 0;
    m0 = std::max(m0, c0[i]);
    m1 = std::min(m1, c1[i]);
  }
  if (n < kLanes || m0 >= m1) m0 = m1 = std::numeric_limits<int>::max();  // rows alone
  for (int i = 0; i < n; ++i) {  // heads (whole rows when alone)
    for (int c = c0[i], e = std::min(c1[i], m0); c < e; ++c)
      p[i][c + 1] = static_cast<Out>(sum[i] += a[i][c]);
  }
  if (m0 < m1) {
    double s0 = sum[0], s1 = sum[1], s2 = sum[2], s3 = sum[3];
    const In *a0 = a[0], *a1 = a[1], *a2 = a[2], *a3 = a[3];
    Out *p0 = p[0], *p1 = p[1], *p2 = p[2], *p3 = p[3];
    for (int c = m0; c < m1; ++c) {
      p0[c + 1] = static_cast<Out>(s0 += a0[c]);
      p1[c + 1] = static_cast<Out>(s1 += a1[c]);
      p2[c + 1] = static_cast<Out>(s2 += a2[c]);
      p3[c + 1] = static_cast<Out>(s3 += a3[c]);
    }
    sum[0] = s0, sum[1] = s1, sum[2] = s2, sum[3] = s3;
    for (int i = 0; i < n; ++i) {  // tails
      for (int c = m1; c < c1[i]; ++c) p[i][c + 1] = static_cast<Out>(sum[i] += a[i][c]);
    }
  }
}

/// Rows handed to prefixRows() kPrefixLanes at a time, in the order given;
/// rows with begin >= end are skipped. flush() takes the last few.
template <typename Out, typename In>
struct PrefixLanes {
  const cv::Mat& in;
  const std::vector<int>& begin;
  const std::vector<int>& end;
  cv::Mat& out;
  int rows[kPrefixLanes] = {};
  int n = 0;
  void add(int r) {
    if (begin[static_cast<std::size_t>(r)] >= end[static_cast<std::size_t>(r)]) return;
    rows[n++] = r;
    if (n == kPrefixLanes) flush();
  }
  void flush() {
    if (n > 0) prefixRows<Out, In>(in, rows, n, begin, end, out);
    n = 0;
  }
};

/// Row prefix sums of `in` on the rows [f0, f1), from begin[k] to end[k] on
/// row k: out(k, l) = Σ_{begin[k] ≤ c < l} in(k, c) for l in [begin[k],
/// end[k]] (`out` made in.rows × (in.cols + 1)). The box engine's sums along
/// ξ (BoxEngine::rowPrefix()) and the exact windows' run sums
/// (TemplateEngine::correlateRuns()) take theirs here.
///
/// Each row's sum is one chain of dependent additions (in double: one row
/// of the turned grid can hold ~10^5 cells of area), so a row alone runs at
/// the adder's latency. Four rows are summed side by side on the columns
/// they share (each row's head and tail alone): the same additions in the
/// same order per row, so the same prefix bit for bit, at the adder's
/// throughput. `In` and `Out`: the element types of `in` and `out`
/// (collisionAcross() takes its double rows through PrefixLanes itself).
template <typename Out = float, typename In = float>
void rowPrefixSums(const cv::Mat& in, int f0, int f1, const std::vector<int>& begin,
                   const std::vector<int>& end, cv::Mat& out) {
  out.create(in.rows, in.cols + 1, cv::DataType<Out>::type);
  PrefixLanes<Out, In> lanes{in, begin, end, out};
  for (int r = f0; r < f1; ++r) lanes.add(r);
  lanes.flush();
}

/// What the exact engines share: the templates rendered with exact area
/// coverage (TemplateBank), the current batch of masks, and windows
/// correlated directly with the rendered templates (windowResponses()), so the
/// refinement's windows are exact whichever exact engine ran the search.
class TemplateEngine : public ResponseEngine {
 public:
  TemplateEngine(const HandModel& hand, double resolution_m)
      : bank_(hand, resolution_m), id_(next_id_.fetch_add(1, std::memory_order_relaxed)) {}

  int padPx() const override { return bank_.radius_px(); }
  double resolution_m() const override { return bank_.resolution_m(); }

  /// Correlates the state's templates with the masks under the window only,
  /// instead of two full-map inverse FFTs: the refinement's exact polish
  /// evaluates many single states on small windows. A template is mostly runs
  /// of one value along its rows (the inside of each region, 1) and a rim of
  /// partly covered cells, so the correlation is taken as row prefix sums of
  /// the masks over each run plus the rim's cells one by one (correlateRuns()).
  void windowResponses(const HandState& state, int level_in_batch, const cv::Rect& window,
                       cv::Mat& t, cv::Mat& c) const override {
    const WindowInput in =
        windowInput("graspability::ExactEngine::windowResponses", state, level_in_batch, window);
    correlateRuns(in.contact, *in.contact_tmpl, window.size(), t, nullptr);
    correlateRuns(in.collision, *in.collision_tmpl, window.size(), c, nullptr);
  }

  /// T where the template can reach a contact cell (0 elsewhere), then C only
  /// in each row's span of cells whose T reaches the bar: every cell of T and
  /// C that is computed is summed as in windowResponses() (the same runs in
  /// the same order), so B is bit for bit the binarised one.
  void windowGraspable(const HandState& state, int level_in_batch, const cv::Rect& window,
                       float contact_bar, float collision_tolerance, cv::Mat& b) const override {
    const WindowInput in =
        windowInput("graspability::ExactEngine::windowGraspable", state, level_in_batch, window);
    thread_local cv::Mat t, c;
    thread_local std::vector<std::pair<int, int>> spans;
    b.create(window.size(), CV_32FC1);
    b.setTo(0.0f);
    // T(i, j) reads the contact crop at (i + u, j + v) for the template's
    // nonzero cells (u, v): away from the crop's nonzero box every term is
    // an exact 0 (0 · h, and differences of equal prefix sums), so T = 0
    // there and, with a bar above 0, B = 0. T is summed near contact only.
    const cv::Rect contact_box = nonzeroBox(in.contact);
    const cv::Rect tmpl_box = nonzeroBox(*in.contact_tmpl);
    if (contact_bar > 0.0f && (contact_box.empty() || tmpl_box.empty())) return;
    spans.assign(static_cast<std::size_t>(window.height), {0, window.width});
    if (contact_bar > 0.0f) {
      const int i0 = std::max(0, contact_box.y - (tmpl_box.y + tmpl_box.height - 1));
      const int i1 = std::min(window.height, contact_box.y + contact_box.height - tmpl_box.y);
      const int j0 = std::max(0, contact_box.x - (tmpl_box.x + tmpl_box.width - 1));
      const int j1 = std::min(window.width, contact_box.x + contact_box.width - tmpl_box.x);
      if (i0 >= i1 || j0 >= j1) return;
      for (int i = 0; i < window.height; ++i)
        spans[static_cast<std::size_t>(i)] =
            i >= i0 && i < i1 ? std::make_pair(j0, j1) : std::make_pair(0, 0);
    }
    correlateRuns(in.contact, *in.contact_tmpl, window.size(), t, &spans);
    bool any = false;
    // Then each row's span of cells whose T reaches the bar (within the
    // computed span: the rest of T is 0, below the bar).
    for (int i = 0; i < window.height; ++i) {
      auto& [j0, j1] = spans[static_cast<std::size_t>(i)];
      const float* tr = t.ptr<float>(i);
      while (j0 < j1 && !(tr[j0] >= contact_bar)) ++j0;
      while (j1 > j0 && !(tr[j1 - 1] >= contact_bar)) --j1;
      any = any || j0 < j1;
    }
    if (!any) return;
    correlateRuns(in.collision, *in.collision_tmpl, window.size(), c, &spans);
    for (int i = 0; i < window.height; ++i) {
      const auto [j0, j1] = spans[static_cast<std::size_t>(i)];
      const float* tr = t.ptr<float>(i);
      const float* cr = c.ptr<float>(i);
      float* br = b.ptr<float>(i);
      for (int j = j0; j < j1; ++j)
        br[j] = detail::graspableCell(tr[j], cr[j], contact_bar, collision_tolerance) ? 1.0f : 0.0f;
    }
  }

  /// out(i, j) = Σ_{u, v} h(u, v) · in(i + u, j + v) for out of `size` (in is
  /// size + h's extent − 1): each maximal run of equal values of a row of h
  /// (two cells or more) as its value times a difference of row prefix sums
  /// of `in` (in double: exact for 0/1 masks), the other cells of h (the
  /// regions' rims) one by one in float. With `spans`, row i of `out` is
  /// computed on the columns [spans[i].first, spans[i].second) only (the rest
  /// is left unset); each cell's sum is the same either way.
  GRASPABILITY_SIMD_CLONES static void correlateRuns(
      const cv::Mat& in, const cv::Mat& h, cv::Size size, cv::Mat& out,
      const std::vector<std::pair<int, int>>* spans) {
    struct Run {
      int u, v0, v1;  // row, columns [v0, v1)
      double w;
    };
    thread_local std::vector<Run> runs, singles, longer;
    thread_local std::vector<double> prefix, acc;
    thread_local std::vector<int> row_begin, row_end;
    thread_local std::vector<float> rim;
    runs.clear();
    int u_min = h.rows, u_max = -1;
    for (int u = 0; u < h.rows; ++u) {
      const float* hr = h.ptr<float>(u);
      for (int v = 0; v < h.cols;) {
        if (hr[v] == 0.0f) {
          ++v;
          continue;
        }
        int e = v + 1;
        while (e < h.cols && hr[e] == hr[v]) ++e;
        runs.push_back({u, v, e, static_cast<double>(hr[v])});
        u_min = std::min(u_min, u);
        u_max = u;
        v = e;
      }
    }
    // The rows of `out` to compute, and the rows of `in` they read.
    int i_first = 0, i_last = size.height - 1;
    if (spans) {
      while (i_first <= i_last && (*spans)[static_cast<std::size_t>(i_first)].first >=
                                      (*spans)[static_cast<std::size_t>(i_first)].second)
        ++i_first;
      while (i_last >= i_first && (*spans)[static_cast<std::size_t>(i_last)].first >=
                                      (*spans)[static_cast<std::size_t>(i_last)].second)
        --i_last;
    }
    out.create(size, CV_32F);
    if (i_first > i_last) return;
    // Row prefix sums of `in`: prefix[r · stride + k] = Σ_{j < k} in(r, j),
    // on the rows the runs read (each row's sums are its own), four rows side
    // by side (rowPrefixSums()), into `prefix` (kept from call to call).
    const int stride = in.cols + 1;
    prefix.resize(static_cast<std::size_t>(in.rows) * static_cast<std::size_t>(stride));
    const int r_begin = u_max >= 0 ? i_first + u_min : 0;
    const int r_end = u_max >= 0 ? std::min(in.rows, i_last + u_max + 1) : 0;
    row_begin.assign(static_cast<std::size_t>(in.rows), 0);
    row_end.assign(static_cast<std::size_t>(in.rows), in.cols);
    cv::Mat prefix_rows(in.rows, stride, CV_64F, prefix.data());
    rowPrefixSums<double, float>(in, r_begin, r_end, row_begin, row_end,
                                 prefix_rows);  // over prefix's storage
    acc.resize(static_cast<std::size_t>(size.width));
    rim.resize(static_cast<std::size_t>(size.width));
    // The single cells add to `rim` and the longer runs to `acc`, each in the
    // order of `runs`; four at a time per pass over the row (the same
    // additions in the same order for every cell, so the same sums, with a
    // quarter of the loads and stores of the accumulator).
    singles.clear();
    longer.clear();
    for (const Run& run : runs) (run.v1 - run.v0 == 1 ? singles : longer).push_back(run);
    constexpr std::size_t kGroup = 4;
    for (int i = i_first; i <= i_last; ++i) {
      int j0 = 0, j1 = size.width;
      if (spans) std::tie(j0, j1) = (*spans)[static_cast<std::size_t>(i)];
      if (j0 >= j1) continue;
      std::fill(acc.begin() + j0, acc.begin() + j1, 0.0);
      std::fill(rim.begin() + j0, rim.begin() + j1, 0.0f);
      auto cell = [&](const Run& run) { return in.ptr<float>(i + run.u) + run.v0; };
      std::size_t k = 0;
      for (; k + kGroup <= singles.size(); k += kGroup) {
        const float *a0 = cell(singles[k]), *a1 = cell(singles[k + 1]), *a2 = cell(singles[k + 2]),
                    *a3 = cell(singles[k + 3]);
        const float w0 = static_cast<float>(singles[k].w),
                    w1 = static_cast<float>(singles[k + 1].w),
                    w2 = static_cast<float>(singles[k + 2].w),
                    w3 = static_cast<float>(singles[k + 3].w);
        for (int j = j0; j < j1; ++j)
          rim[j] = (((rim[j] + w0 * a0[j]) + w1 * a1[j]) + w2 * a2[j]) + w3 * a3[j];
      }
      for (; k < singles.size(); ++k) {
        const float* a = cell(singles[k]);
        const float w = static_cast<float>(singles[k].w);
        for (int j = j0; j < j1; ++j) rim[j] += w * a[j];
      }
      auto row = [&](const Run& run) {
        return prefix.data() +
               static_cast<std::size_t>(i + run.u) * static_cast<std::size_t>(stride);
      };
      k = 0;
      for (; k + kGroup <= longer.size(); k += kGroup) {
        const Run &r0 = longer[k], &r1 = longer[k + 1], &r2 = longer[k + 2], &r3 = longer[k + 3];
        const double *h0 = row(r0) + r0.v1, *l0 = row(r0) + r0.v0, *h1 = row(r1) + r1.v1,
                     *l1 = row(r1) + r1.v0;
        const double *h2 = row(r2) + r2.v1, *l2 = row(r2) + r2.v0, *h3 = row(r3) + r3.v1,
                     *l3 = row(r3) + r3.v0;
        for (int j = j0; j < j1; ++j) {
          acc[j] = (((acc[j] + r0.w * (h0[j] - l0[j])) + r1.w * (h1[j] - l1[j])) +
                    r2.w * (h2[j] - l2[j])) +
                   r3.w * (h3[j] - l3[j]);
        }
      }
      for (; k < longer.size(); ++k) {
        const double* hi = row(longer[k]) + longer[k].v1;
        const double* lo = row(longer[k]) + longer[k].v0;
        const double w = longer[k].w;
        for (int j = j0; j < j1; ++j) acc[j] += w * (hi[j] - lo[j]);
      }
      float* o = out.ptr<float>(i);
      for (int j = j0; j < j1; ++j) o[j] = static_cast<float>(acc[j] + rim[j]);
    }
  }

  /// The gap's area in cells (the sum of the rendered contact template),
  /// remembered per state: the search asks for every state's contact bar once
  /// per level batch, and the refinement once per window.
  double contactArea(const HandState& state) const override {
    const std::pair<double, double> key(state.opening_width_m, state.angle_rad);
    const bool cacheable = std::isfinite(key.first) && std::isfinite(key.second);
    if (cacheable) {
      std::lock_guard<std::mutex> lock(area_mutex_);
      const auto it = areas_.find(key);
      if (it != areas_.end()) return it->second;
    }
    const double area = cv::sum(templatesOf(state).contact)[0];
    if (cacheable) {
      std::lock_guard<std::mutex> lock(area_mutex_);
      if (areas_.size() >= kMaxCachedAreas) areas_.clear();  // bounded in long-lived engines
      areas_.emplace(key, area);
    }
    return area;
  }

 protected:
  /// The mask crops a window reads and the state's templates (rendered into
  /// per-thread scratch), after checking the arguments.
  struct WindowInput {
    cv::Mat contact, collision;
    const cv::Mat* contact_tmpl;
    const cv::Mat* collision_tmpl;
  };
  WindowInput windowInput(const char* where, const HandState& state, int level_in_batch,
                          const cv::Rect& window) const {
    const int size = bank_.size_px();
    const int n_levels = static_cast<int>(masks_.size());
    const int cols = n_levels > 0 ? masks_.front().contact.cols - size + 1 : 0;
    const int rows = n_levels > 0 ? masks_.front().contact.rows - size + 1 : 0;
    detail::checkWindowArguments(where, level_in_batch, n_levels, window, cols, rows);
    const LevelMasks& level = masks_[level_in_batch];
    const CachedTemplates& t = templatesOf(state);
    // Map cell p looks at padded cells p .. p + size − 1: the crop covers the
    // window plus the template's extent, and T(p) = Σ_t H(t) O(p + t).
    const cv::Rect crop(window.x, window.y, window.width + size - 1, window.height + size - 1);
    return {level.contact(crop), level.collision(crop), &t.contact, &t.collision};
  }

  /// A state's templates as bank_.render() makes them, in the calling
  /// thread's cache of the last kCachedTemplates states of any engine (keyed
  /// by the engine's id_, unique per instance, and the state's exact
  /// doubles, bit for bit): the refinement asks for a state's contact area and then its
  /// window, and comes back to a state for other levels and candidates. An
  /// entry stays valid until kCachedTemplates other states are rendered by the
  /// thread. Non-finite states are not cached (render() refuses them).
  struct CachedTemplates {
    std::uint64_t engine = 0;  // 0: empty
    double width_m = 0, angle_rad = 0;
    cv::Mat contact, collision;
  };
  static constexpr int kCachedTemplates = 8;
  static bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
  const CachedTemplates& templatesOf(const HandState& state) const {
    struct Cache {
      CachedTemplates entries[kCachedTemplates];
      int next = 0;
    };
    thread_local Cache cache;
    for (const CachedTemplates& e : cache.entries) {
      if (e.engine == id_ && sameBits(e.width_m, state.opening_width_m) &&
          sameBits(e.angle_rad, state.angle_rad))
        return e;
    }
    CachedTemplates& e = cache.entries[cache.next];
    e.engine = 0;  // empty unless the render succeeds
    bank_.render(state, e.contact, e.collision);
    e.engine = id_;
    e.width_m = state.opening_width_m;
    e.angle_rad = state.angle_rad;
    cache.next = (cache.next + 1) % kCachedTemplates;
    return e;
  }

  static constexpr std::size_t kMaxCachedAreas = 1 << 16;
  mutable std::mutex area_mutex_;
  mutable std::map<std::pair<double, double>, double> areas_;
  TemplateBank bank_;
  static inline std::atomic<std::uint64_t> next_id_{1};
  const std::uint64_t id_;         ///< this instance's key in templatesOf()'s caches
  std::vector<LevelMasks> masks_;  // the current batch (shallow: cv::Mat shares the data)
};

/// FFT engine: every state's templates transformed and multiplied with the
/// shared transform of each mask.
class ExactEngine final : public TemplateEngine {
 public:
  ExactEngine(const HandModel& hand, double resolution_m) : TemplateEngine(hand, resolution_m) {}

  std::string name() const override { return "exact"; }

  void setLevels(const std::vector<LevelMasks>& levels) override {
    const int size = bank_.size_px();
    const cv::Size padded = detail::checkLevelBatch("ExactEngine", levels, size, padPx());
    if (levels.empty()) {
      contact_spectra_.clear();
      collision_spectra_.clear();
      contact_empty_.clear();
      masks_.clear();
      return;
    }
    if (!correlator_ || correlator_->paddedSize() != padded) {
      // FFTW_ESTIMATE: plans (and so the float results) do not depend on timing measurements.
      correlator_ = std::make_unique<FftCorrelator>(padded, size);
    }
    contact_spectra_.resize(levels.size());
    collision_spectra_.resize(levels.size());
    masks_.assign(levels.begin(), levels.end());
    contact_empty_.resize(levels.size());
    for (std::size_t i = 0; i < levels.size(); ++i)
      contact_empty_[i] = nonzeroBox(levels[i].contact).empty() ? 1 : 0;
    for (std::size_t i = 0; i < levels.size(); ++i) {
      correlator_->transformImage(levels[i].contact, contact_spectra_[i]);
      correlator_->transformImage(levels[i].collision, collision_spectra_[i]);
    }
  }

  void responses(
      const HandState& state,
      const std::function<void(int, const cv::Mat&, const cv::Mat&)>& sink) const override {
    if (contact_spectra_.empty()) return;
    // Per-thread scratch: responses() runs concurrently for different states.
    thread_local cv::Mat contact_tmpl, collision_tmpl, t_map, c_map;
    thread_local FftCorrelator::Spectrum contact_spec, collision_spec;
    bank_.render(state, contact_tmpl, collision_tmpl);
    correlator_->transformTemplate(contact_tmpl, contact_spec);
    correlator_->transformTemplate(collision_tmpl, collision_spec);
    for (std::size_t i = 0; i < contact_spectra_.size(); ++i) {
      correlator_->correlate(contact_spectra_[i], contact_spec, t_map);
      correlator_->correlate(collision_spectra_[i], collision_spec, c_map);
      sink(static_cast<int>(i), t_map, c_map);
    }
  }

  /// The default's B (responses() binarised), but C's inverse transform only
  /// for the maps where some cell's T reaches the bar (elsewhere B is empty
  /// whatever C is), and T's not on a level without a contact cell (T is 0
  /// there: the transform of a zero mask is exactly zero) when the bar is
  /// above 0. The maps computed are those of responses(), so B is too.
  void graspableBatch(
      const HandState* states, int count, const float* contact_bars, float collision_tolerance,
      const std::function<void(int, int, const GraspableMap&)>& sink) const override {
    if (contact_spectra_.empty()) return;
    thread_local cv::Mat contact_tmpl, collision_tmpl, t_map, c_map, binary;
    thread_local FftCorrelator::Spectrum contact_spec, collision_spec;
    GraspableMap empty;
    empty.size = masks_.front().contact.size() - cv::Size(bank_.size_px() - 1, bank_.size_px() - 1);
    for (int s = 0; s < count; ++s) {
      const float bar = contact_bars[s];
      bank_.render(states[s], contact_tmpl, collision_tmpl);
      correlator_->transformTemplate(contact_tmpl, contact_spec);
      bool collision_ready = false;
      for (std::size_t i = 0; i < contact_spectra_.size(); ++i) {
        if (bar > 0.0f && contact_empty_[i]) {
          sink(s, static_cast<int>(i), empty);
          continue;
        }
        correlator_->correlate(contact_spectra_[i], contact_spec, t_map);
        bool reaches = false;
        for (int r = 0; r < t_map.rows && !reaches; ++r) {
          const float* t = t_map.ptr<float>(r);
          for (int k = 0; k < t_map.cols; ++k) reaches |= t[k] >= bar;
        }
        if (!reaches) {
          sink(s, static_cast<int>(i), empty);
          continue;
        }
        if (!collision_ready) {
          correlator_->transformTemplate(collision_tmpl, collision_spec);
          collision_ready = true;
        }
        correlator_->correlate(collision_spectra_[i], collision_spec, c_map);
        GraspableMap map;
        detail::binariseMap(t_map, c_map, bar, collision_tolerance, binary, map);
        sink(s, static_cast<int>(i), map);
      }
    }
  }

 private:
  std::unique_ptr<FftCorrelator> correlator_;
  std::vector<FftCorrelator::Spectrum> contact_spectra_, collision_spectra_;
  std::vector<char> contact_empty_;  ///< per level of the batch: no contact cell at all
};

/// Added before truncating to int so that truncation is floor() (masks and
/// turned grids are far smaller than this many cells; std::floor is a call
/// without SSE4.1).
constexpr int kFloorOffset = 1 << 20;

/// The nearest-cell lookups of a turned grid: index(k, l) = r·cols + c of the
/// src_rows × src_cols image cell containing the point A·(l, k, 1) (pixel
/// (c, r) spans [c − ½, c + ½] × [r − ½, r + ½]), −1 outside it, for the rows
/// k in [k0, k1) and there the nodes [begin[k], end[k]) only. Built once per
/// angle; every level's masks are then gathered through it (gatherNearest()).
GRASPABILITY_SIMD_CLONES void nearestIndex(const cv::Matx23d& a, int src_rows, int src_cols, int k0,
                                           int k1, const std::vector<int>& begin,
                                           const std::vector<int>& end, int n_cols,
                                           std::vector<int>& index) {
  index.resize(static_cast<std::size_t>(std::max(k1, 0)) * static_cast<std::size_t>(n_cols));
  for (int k = k0; k < k1; ++k) {
    int* out = index.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(n_cols);
    const int l0 = begin[static_cast<std::size_t>(k)], l1 = end[static_cast<std::size_t>(k)];
    // x, y at l = 0, +½ for the cell rounding (floor(x + ½)).
    const double x0 = a(0, 1) * k + a(0, 2) + 0.5 + kFloorOffset;
    const double y0 = a(1, 1) * k + a(1, 2) + 0.5 + kFloorOffset;
    for (int l = l0; l < l1; ++l) {
      const int c = static_cast<int>(x0 + a(0, 0) * l) - kFloorOffset;
      const int r = static_cast<int>(y0 + a(1, 0) * l) - kFloorOffset;
      out[l] = (c >= 0 && r >= 0 && c < src_cols && r < src_rows) ? r * src_cols + c : -1;
    }
  }
}

/// dst_t(k, l), dst_c(k, l) = src_t, src_c (continuous, of nearestIndex()'s
/// size) at the cell index(k, l), 0 outside them, on the rows [k0, k1) and
/// there the nodes [begin[k], end[k]) (0 elsewhere in the row).
GRASPABILITY_SIMD_CLONES void gatherNearest(const cv::Mat& src_t, const cv::Mat& src_c,
                                            const std::vector<int>& index, int k0, int k1,
                                            const std::vector<int>& begin,
                                            const std::vector<int>& end, cv::Mat& dst_t,
                                            cv::Mat& dst_c) {
  const float* st = src_t.ptr<float>();
  const float* sc = src_c.ptr<float>();
  const int n_cols = dst_t.cols;
  for (int k = k0; k < k1; ++k) {
    float* out_t = dst_t.ptr<float>(k);
    float* out_c = dst_c.ptr<float>(k);
    std::fill(out_t, out_t + n_cols, 0.0f);
    std::fill(out_c, out_c + n_cols, 0.0f);
    const int* in = index.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(n_cols);
    const int l0 = begin[static_cast<std::size_t>(k)], l1 = end[static_cast<std::size_t>(k)];
    for (int l = l0; l < l1; ++l) {
      const int i = in[l];
      if (i < 0) continue;
      out_t[l] = st[i];
      out_c[l] = sc[i];
    }
  }
}

template <typename Src>
GRASPABILITY_SIMD_CLONES void gatherNearestFrom(const Src* sv, const std::vector<int>& index,
                                                int k0, int k1, const std::vector<int>& begin,
                                                const std::vector<int>& end, int c0, int c1,
                                                cv::Mat& dst) {
  const int n_cols = dst.cols;
  for (int k = k0; k < k1; ++k) {
    float* out = dst.ptr<float>(k);
    std::fill(out + c0, out + c1, 0.0f);
    const int* in = index.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(n_cols);
    const int l0 = std::max(begin[static_cast<std::size_t>(k)], c0);
    const int l1 = std::min(end[static_cast<std::size_t>(k)], c1);
    for (int l = l0; l < l1; ++l) {
      const int i = in[l];
      if (i >= 0) out[l] = static_cast<float>(sv[i]);
    }
  }
}

/// dst(k, l) = src at the cell index(k, l) (0 outside it) on the rows
/// [k0, k1) and there the nodes [max(begin[k], c0), min(end[k], c1)); 0 on
/// the rest of [c0, c1). `src` is a mask as CV_32F, or as CV_8U when it is
/// 0/1 (byteMask(): the same floats out, from a quarter of the memory).
void gatherNearest(const cv::Mat& src, const std::vector<int>& index, int k0, int k1,
                   const std::vector<int>& begin, const std::vector<int>& end, int c0, int c1,
                   cv::Mat& dst) {
  if (src.type() == CV_8U) {
    gatherNearestFrom(src.ptr<unsigned char>(), index, k0, k1, begin, end, c0, c1, dst);
  } else {
    gatherNearestFrom(src.ptr<float>(), index, k0, k1, begin, end, c0, c1, dst);
  }
}

/// words |= mask << bit over `n` cells: one level's 0/1 byte mask into its
/// bit of the packed masks (BoxEngine::setLevels()).
GRASPABILITY_SIMD_CLONES void orBit(const unsigned char* mask, std::size_t n, int bit,
                                    std::uint64_t* words) {
  for (std::size_t i = 0; i < n; ++i) words[i] |= static_cast<std::uint64_t>(mask[i]) << bit;
}

/// The words at the cells index(k, l) (0 outside it) on row k's nodes
/// [l0, l1), their low halves to lo and their high halves to hi: the packed
/// masks of every level of the batch in one gather (a 32-bit half per side,
/// so that extractBit() reads contiguous 32-bit words).
GRASPABILITY_SIMD_CLONES void gatherWords(const std::uint64_t* words, const int* index, int l0,
                                          int l1, std::uint32_t* lo, std::uint32_t* hi) {
  for (int l = l0; l < l1; ++l) {
    const int i = index[l];
    const std::uint64_t w = i >= 0 ? words[i] : 0u;
    lo[l] = static_cast<std::uint32_t>(w);
    hi[l] = static_cast<std::uint32_t>(w >> 32);
  }
}

/// out[l] = bit `bit` of words[l] as 0.0f / 1.0f on [l0, l1).
GRASPABILITY_SIMD_CLONES void extractBit(const std::uint32_t* words, int l0, int l1, int bit,
                                         float* out) {
  for (int l = l0; l < l1; ++l) out[l] = static_cast<float>((words[l] >> bit) & 1u);
}

/// `mask` (CV_32F, continuous) as CV_8U when every value is exactly +0 or 1
/// (bit for bit: a −0 keeps the float mask), else an empty matrix. Blocks of
/// values are tested without branches (vectorised), and a mask that is not
/// 0/1 is given up on at the end of its first block that shows it.
GRASPABILITY_SIMD_CLONES cv::Mat byteMask(const cv::Mat& mask) {
  const std::size_t n = mask.total();
  const float* v = mask.ptr<float>();
  cv::Mat out(mask.size(), CV_8U);
  unsigned char* o = out.ptr<unsigned char>();
  constexpr std::uint32_t kOne = 0x3f800000u;  // the bits of 1.0f
  constexpr std::size_t kBlock = 4096;
  for (std::size_t first = 0; first < n; first += kBlock) {
    const std::size_t last = std::min(n, first + kBlock);
    unsigned other = 0;
    for (std::size_t i = first; i < last; ++i) {
      std::uint32_t bits;
      std::memcpy(&bits, v + i, sizeof(bits));
      other |= static_cast<unsigned>(bits != 0u && bits != kOne);
      o[i] = static_cast<unsigned char>(bits == kOne);
    }
    if (other != 0) return cv::Mat();
  }
  return out;
}

/// The two edges of a box [n + lo, n + hi] on a grid of cells (cell m spans
/// [m − ½, m + ½]): edge o lies in cell n + q, q = ⌊o + ½⌋, and the box
/// covers the part f = o + ½ − q of that cell below the edge, so a sum of
/// the box is S(n + hi) − S(n + lo) with S(n + o) = prefix[n + q] + f ·
/// cell[n + q]. The sums along (boxSums()) and across (acrossSums(),
/// collisionAcross()) all take their edges from here.
struct BoxEdges {
  int q_lo, q_hi;
  double f_lo, f_hi;
  BoxEdges(double lo, double hi)
      : q_lo(static_cast<int>(std::floor(lo + 0.5))),
        q_hi(static_cast<int>(std::floor(hi + 0.5))),
        f_lo(lo + 0.5 - q_lo),
        f_hi(hi + 0.5 - q_hi) {}
  /// The nodes of [begin, end) whose both edge cells n + q lie in the cells
  /// [first, last): [max(begin, first − min q), min(end, last − max q)).
  std::pair<int, int> within(int begin, int end, int first, int last) const {
    return {std::max(begin, first - std::min(q_lo, q_hi)),
            std::min(end, last - std::max(q_lo, q_hi))};
  }
};

/// What boxSums() and boxSumsAnchorFree() share: for the nodes n in
/// [n_begin, n_end), out[n] = (or += when `accumulate`) sum(p_hi, r_hi, p_lo,
/// r_lo, n), the four pointers at the edges' cells of `prefix` and `row`;
/// nodes whose edge cells leave [0, N) are 0 (or left alone when
/// accumulating). Inlined into each of their SIMD copies.
template <typename T, typename Sum>
[[gnu::always_inline]] inline void boxSumsOver(const T* row, const T* prefix, int n_cells,
                                               int n_begin, int n_end, const BoxEdges& e,
                                               bool accumulate, float* out, Sum sum) {
  // Both n + q_lo and n + q_hi must index a cell: 0 <= n + q, n + q <= N − 1.
  const auto [n0, n1] = e.within(n_begin, n_end, 0, n_cells);
  const T* p_hi = prefix + e.q_hi;
  const T* r_hi = row + e.q_hi;
  const T* p_lo = prefix + e.q_lo;
  const T* r_lo = row + e.q_lo;
  if (accumulate) {
    for (int n = n0; n < n1; ++n) out[n] += sum(p_hi, r_hi, p_lo, r_lo, n);
  } else {
    // Nodes of the range the bounds cut off are 0, never left unset.
    for (int n = n_begin; n < std::min(n0, n_end); ++n) out[n] = 0.0f;
    for (int n = std::max(n1, n_begin); n < n_end; ++n) out[n] = 0.0f;
    for (int n = n0; n < n1; ++n) out[n] = sum(p_hi, r_hi, p_lo, r_lo, n);
  }
}

/// A sum of a piecewise-constant row over [n + lo, n + hi] for the nodes n in
/// [n_begin, n_end): `row` has N cells (cell n spans [n − ½, n + ½]);
/// `prefix` its N + 1 sums (prefix[m] = Σ_{k<m} row[k]); out[n] = ∫ (or += ∫
/// when `accumulate`). Nodes whose bounds leave [0, N] are left alone (the
/// caller's margins keep them unused).
GRASPABILITY_SIMD_CLONES void boxSums(const float* row, const float* prefix, int n_cells,
                                      int n_begin, int n_end, double lo, double hi, bool accumulate,
                                      float* out) {
  const BoxEdges e(lo, hi);
  const float f_lo = static_cast<float>(e.f_lo), f_hi = static_cast<float>(e.f_hi);
  boxSumsOver(row, prefix, n_cells, n_begin, n_end, e, accumulate, out,
              [=](const float* p_hi, const float* r_hi, const float* p_lo, const float* r_lo,
                  int n) { return (p_hi[n] + f_hi * r_hi[n]) - (p_lo[n] + f_lo * r_lo[n]); });
}

/// boxSums() for the collision side, whose rows and prefixes are exact in
/// double (BoxEngine::collisionAcross()): out[n] = (prefix[n + q_hi] −
/// prefix[n + q_lo]) + (f_hi · row[n + q_hi] − f_lo · row[n + q_lo]). The
/// prefix difference is exact, so the sum does not depend on the column the
/// prefix starts at: a prefix over part of a row gives the full row's sums.
GRASPABILITY_SIMD_CLONES void boxSumsAnchorFree(const double* row, const double* prefix,
                                                int n_cells, int n_begin, int n_end, double lo,
                                                double hi, bool accumulate, float* out) {
  const BoxEdges e(lo, hi);
  const double f_lo = e.f_lo, f_hi = e.f_hi;
  boxSumsOver(
      row, prefix, n_cells, n_begin, n_end, e, accumulate, out,
      [=](const double* p_hi, const double* r_hi, const double* p_lo, const double* r_lo, int n) {
        return static_cast<float>((p_hi[n] - p_lo[n]) + (f_hi * r_hi[n] - f_lo * r_lo[n]));
      });
}

/// The last byte 1 in [first, end), which holds one at `first` (glibc's
/// memrchr where there is one, else a backward loop).
inline const unsigned char* lastOne(const unsigned char* first, const unsigned char* end) {
#if defined(__GLIBC__)
  return static_cast<const unsigned char*>(
      memrchr(first, 1, static_cast<std::size_t>(end - first)));
#else
  const unsigned char* last = end - 1;
  while (*last != 1) --last;
  return last;
#endif
}

/// nonzeroBox() of a 0/1 byte mask (byteMask() of the float mask): the same
/// box, each row's first and last 1 found by memchr and lastOne().
cv::Rect nonzeroBoxOfBytes(const cv::Mat& m) {
  int r_min = m.rows, r_max = -1, c_min = m.cols, c_max = -1;
  for (int r = 0; r < m.rows; ++r) {
    const unsigned char* row = m.ptr<unsigned char>(r);
    const void* found = std::memchr(row, 1, static_cast<std::size_t>(m.cols));
    if (!found) continue;
    const auto* first = static_cast<const unsigned char*>(found);
    const unsigned char* last = lastOne(first, row + m.cols);
    r_min = std::min(r_min, r);
    r_max = r;
    c_min = std::min(c_min, static_cast<int>(first - row));
    c_max = std::max(c_max, static_cast<int>(last - row));
  }
  return r_max < 0 ? cv::Rect() : cv::Rect(c_min, r_min, c_max - c_min + 1, r_max - r_min + 1);
}

/// Keeps a CV_8U matrix 0 outside the spans of its rows written since it
/// was last cleared, so that clearing it zeroes those spans only, not every
/// row (graspableMap() writes a few spans of its node flags per state).
struct ZeroedSpans {
  std::vector<int> lo, hi;  ///< per row: the span [lo, hi) that may be non-zero

  /// Makes m n_rows × n_cols, CV_8U, all 0 (by the spans when it already is that size).
  void clear(cv::Mat& m, int n_rows, int n_cols) {
    const auto n = static_cast<std::size_t>(n_rows);
    if (m.rows != n_rows || m.cols != n_cols || m.type() != CV_8U || lo.size() != n) {
      m.create(n_rows, n_cols, CV_8U);
      m.setTo(0);
      lo.assign(n, n_cols);
      hi.assign(n, 0);
      return;
    }
    for (std::size_t k = 0; k < n; ++k) {
      if (lo[k] >= hi[k]) continue;
      unsigned char* row = m.ptr<unsigned char>(static_cast<int>(k));
      std::fill(row + lo[k], row + hi[k], static_cast<unsigned char>(0));
      lo[k] = n_cols;
      hi[k] = 0;
    }
  }
  /// Row k may be non-zero on [l0, l1) from now on.
  void mark(int k, int l0, int l1) {
    const auto at = static_cast<std::size_t>(k);
    lo[at] = std::min(lo[at], l0);
    hi[at] = std::max(hi[at], l1);
  }
};

/// Where each map cell samples the turned grid: the top-left node of its
/// 2 × 2 bilinear neighbourhood (−1: outside the grid) and the weights; and,
/// per turned row, the nodes [begin, end) any cell reads.
struct TurnedLookup {
  std::vector<int> node;
  std::vector<float> wl, wk;
  std::vector<int> row_begin, row_end;
  std::vector<int> row_k;  ///< build()'s scratch: the node row of each cell of one map row

  /// For the map cells (i, j) at node coordinates A·(j, i, 1), on an
  /// n_rows × n_cols grid.
  GRASPABILITY_SIMD_CLONES void build(const cv::Matx23d& a, int rows, int cols, int n_rows,
                                      int n_cols) {
    const std::size_t n = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
    node.resize(n);
    wl.resize(n);
    wk.resize(n);
    row_begin.assign(static_cast<std::size_t>(n_rows), n_cols);
    row_end.assign(static_cast<std::size_t>(n_rows), 0);
    row_k.resize(static_cast<std::size_t>(cols));
    for (int i = 0; i < rows; ++i) {
      const double l0 = a(0, 1) * i + a(0, 2), k0 = a(1, 1) * i + a(1, 2);
      const std::size_t first = static_cast<std::size_t>(i) * static_cast<std::size_t>(cols);
      int* nd = node.data() + first;
      float* ul = wl.data() + first;
      float* uk = wk.data() + first;
      int* kr = row_k.data();
      // Without branches (vectorised): a cell off the grid gets node −1 and
      // row −1 (its weights are never read).
      for (int j = 0; j < cols; ++j) {
        const double lf = l0 + a(0, 0) * j, kf = k0 + a(1, 0) * j;
        const int l = static_cast<int>(lf + kFloorOffset) - kFloorOffset;
        const int k = static_cast<int>(kf + kFloorOffset) - kFloorOffset;
        const bool on = l >= 0 && k >= 0 && l + 1 < n_cols && k + 1 < n_rows;
        nd[j] = on ? k * n_cols + l : -1;
        kr[j] = on ? k : -1;
        ul[j] = static_cast<float>(lf - l);
        uk[j] = static_cast<float>(kf - k);
      }
      // The node rows' ranges, per run of cells on one node row k (along a
      // map row k changes only every few cells): the same minima and maxima
      // as per cell.
      for (int j = 0; j < cols;) {
        const int k = kr[j];
        if (k < 0) {
          ++j;
          continue;
        }
        int lo = nd[j] - k * n_cols, hi = lo;
        for (++j; j < cols && kr[j] == k; ++j) {
          const int l = nd[j] - k * n_cols;
          lo = std::min(lo, l);
          hi = std::max(hi, l);
        }
        for (int kk : {k, k + 1}) {
          row_begin[static_cast<std::size_t>(kk)] =
              std::min(row_begin[static_cast<std::size_t>(kk)], lo);
          row_end[static_cast<std::size_t>(kk)] =
              std::max(row_end[static_cast<std::size_t>(kk)], hi + 2);
        }
      }
    }
  }

  /// The bilinear sample of f (rows `step` floats apart) at the cell whose
  /// top-left node is f + n and whose weights are u, v. The one formula of
  /// sample() and of the box engine's graspableBatch(), so both give the same floats.
  static float bilinear(const float* f, int step, float u, float v) {
    const float top = f[0] + u * (f[1] - f[0]), bot = f[step] + u * (f[step + 1] - f[step]);
    return top + v * (bot - top);
  }

  /// t, c (rows × cols) = bilinear samples of ft, fc (continuous n_rows × n_cols).
  void sample(const cv::Mat& ft, const cv::Mat& fc, cv::Mat& t, cv::Mat& c) const {
    const int step = ft.cols;
    const float* pt = ft.ptr<float>();
    const float* pc = fc.ptr<float>();
    float* out_t = t.ptr<float>();
    float* out_c = c.ptr<float>();
    for (std::size_t at = 0; at < node.size(); ++at) {
      const int n = node[at];
      if (n < 0) {
        out_t[at] = out_c[at] = 0.0f;
        continue;
      }
      out_t[at] = bilinear(pt + n, step, wl[at], wk[at]);
      out_c[at] = bilinear(pc + n, step, wl[at], wk[at]);
    }
  }
};

/// The rectangles of a two-finger hand whose fingers are rectangles facing
/// each other, in the hand frame rotated by `phi0_rad` (the + finger's
/// direction): at opening d the contact region is ξ ∈ [−d/2, d/2],
/// η ∈ [−b/2, b/2]; finger k covers ξ ∈ d/2·s_k + [x0, x1]·s_k... stored as
/// offsets from ±d/2 (metres).
struct BoxHand {
  double phi0_rad = 0;
  double contact_half_breadth_m = 0;
  struct FingerBox {
    double sign = 1;        ///< +1: at +d/2 along ξ; −1: at −d/2
    double x0 = 0, x1 = 0;  ///< extent along ξ beyond the contact face: [s(d/2 + x0), s(d/2 + x1)]
    double y0 = 0, y1 = 0;  ///< extent along η (already mirrored for s = −1)
  };
  std::vector<FingerBox> fingers;
};

bool nearlySame(double a, double b) {
  return std::abs(a - b) <= 1e-9 * std::max({1.0, std::abs(a), std::abs(b)});
}

/// The BoxHand of `hand`, if its regions are rectangles in one frame: two
/// fingers at directions φ and φ + π, each an axis-aligned rectangle in its
/// frame that stays outside the gap (x >= 0), with equal contact breadths.
std::optional<BoxHand> boxHandOf(const HandModel& hand) {
  const std::vector<Finger>& fingers = hand.fingers();
  if (fingers.size() != 2) return std::nullopt;
  const double phi0 = fingers[0].direction_rad;
  double turn = std::remainder(fingers[1].direction_rad - phi0 - M_PI, 2 * M_PI);
  if (std::abs(turn) > 1e-12) return std::nullopt;
  if (!nearlySame(fingers[0].contact_breadth_m, fingers[1].contact_breadth_m)) return std::nullopt;
  BoxHand out;
  out.phi0_rad = phi0;
  out.contact_half_breadth_m = 0.5 * fingers[0].contact_breadth_m;
  for (std::size_t k = 0; k < 2; ++k) {
    const Polygon2d& p = fingers[k].polygon_m;
    if (p.size() != 4) return std::nullopt;
    double x0 = p[0].x(), x1 = x0, y0 = p[0].y(), y1 = y0;
    for (const auto& v : p) {
      x0 = std::min(x0, v.x());
      x1 = std::max(x1, v.x());
      y0 = std::min(y0, v.y());
      y1 = std::max(y1, v.y());
    }
    // An axis-aligned rectangle: every vertex on a corner of its bounding box.
    for (const auto& v : p) {
      const bool on_x = nearlySame(v.x(), x0) || nearlySame(v.x(), x1);
      const bool on_y = nearlySame(v.y(), y0) || nearlySame(v.y(), y1);
      if (!on_x || !on_y) return std::nullopt;
    }
    if (!nearlySame(std::abs(polygonArea(p)), (x1 - x0) * (y1 - y0))) return std::nullopt;
    if (x0 < 0) return std::nullopt;  // reaches into the gap: may overlap the other finger
    BoxHand::FingerBox f;
    f.sign = k == 0 ? 1.0 : -1.0;
    f.x0 = x0;
    f.x1 = x1;
    // Finger k's frame: x along s·u, y along s·v (v = u rotated by +90°).
    f.y0 = k == 0 ? y0 : -y1;
    f.y1 = k == 0 ? y1 : -y0;
    out.fingers.push_back(f);
  }
  return out;
}

/// Exact FGE by box sums, for hands whose contact and finger regions are
/// rectangles in one frame (BoxHand). Per angle θ each level's masks are
/// resampled once onto a grid turned by θ (nearest cell; the rasterisation
/// difference to the FFT engine), their sums across the closing axis and
/// prefix sums along it are taken, and every opening's T and C is then two and
/// four lookups per node (rectangles with fractional edges, exact on the
/// turned grid), turned back onto the map by bilinear interpolation. The cost
/// per state and level is a few passes over the map, independent of the
/// template's size. Windows (the refinement) are exact as in ExactEngine.
class BoxEngine final : public TemplateEngine {
 public:
  BoxEngine(const HandModel& hand, double resolution_m, BoxHand box)
      : TemplateEngine(hand, resolution_m), box_(std::move(box)) {}

  std::string name() const override { return "exact-box"; }
  int batchSize() const override { return 64; }
  /// Per level the masks and their 0/1 byte copies only (10 bytes per padded
  /// cell; the FFT engine keeps their spectra too, 16), and per batch their
  /// bits (8 bytes per padded cell, packed_; work_budget.cpp). The turned
  /// grid of each angle is built, and the packed masks gathered to it, once
  /// per batch: up to 32 levels, while their masks take at most 64 MB
  /// (detail::boxLevelBatch()).
  int levelBatchSize() const override { return 32; }  // at most kCollisionBit (packed_)
  int levelBatchSizeFor(double padded_cells) const override {
    return detail::boxLevelBatch(padded_cells);
  }
  bool groupsStatesByAngle() const override { return true; }

  void setLevels(const std::vector<LevelMasks>& levels) override {
    detail::checkLevelBatch("BoxEngine", levels, bank_.size_px(), padPx());
    try {
      takeLevels(levels);
    } catch (...) {  // e.g. a worker thread that cannot start: no batch held, none half made
      masks_.clear();
      contact_boxes_.clear();
      binary_collision_.clear();
      gather_masks_.clear();
      packed_contact_.clear();
      packed_collision_.clear();
      packed_.clear();
      throw;
    }
  }

  /// setLevels() once its levels are checked.
  void takeLevels(const std::vector<LevelMasks>& levels) {
    masks_.assign(levels.begin(), levels.end());
    for (LevelMasks& m : masks_) {  // gatherNearest() indexes them as one block
      if (!m.contact.isContinuous()) m.contact = m.contact.clone();
      if (!m.collision.isContinuous()) m.collision = m.collision.clone();
    }
    contact_boxes_.resize(masks_.size());
    binary_collision_.assign(masks_.size(), 0);
    gather_masks_.resize(masks_.size());
    // Each level on its own (in parallel), then the packed bits by blocks of cells.
    detail::parallelFor(static_cast<int>(masks_.size()), threads(), [&](int level) {
      const std::size_t i = static_cast<std::size_t>(level);
      const cv::Mat contact_bytes = byteMask(masks_[i].contact);
      contact_boxes_[i] =
          contact_bytes.empty() ? nonzeroBox(masks_[i].contact) : nonzeroBoxOfBytes(contact_bytes);
      const cv::Mat collision_bytes = byteMask(masks_[i].collision);
      gather_masks_[i].contact = contact_bytes.empty() ? masks_[i].contact : contact_bytes;
      gather_masks_[i].collision = collision_bytes.empty() ? masks_[i].collision : collision_bytes;
      // 0/1 bytes: a 0/1 mask; else (a −0, or other values) the full test.
      binary_collision_[i] = !collision_bytes.empty() || isBinary(masks_[i].collision);
    });
    // The byte masks as bits of one word per cell (a batch larger than the
    // bits allow, or a mask that is not 0/1, is gathered level by level).
    packed_contact_.assign(masks_.size(), false);
    packed_collision_.assign(masks_.size(), false);
    packed_.clear();
    if (masks_.size() > static_cast<std::size_t>(kCollisionBit)) return;
    bool any_packed = false;
    for (std::size_t i = 0; i < masks_.size(); ++i) {
      packed_contact_[i] = gather_masks_[i].contact.type() == CV_8U;
      packed_collision_[i] = gather_masks_[i].collision.type() == CV_8U;
      any_packed = any_packed || packed_contact_[i] || packed_collision_[i];
    }
    if (!any_packed) return;
    packed_.assign(masks_.front().contact.total(), 0u);
    std::uint64_t* words = packed_.data();
    constexpr std::size_t kBlockCells = 1 << 14;
    const std::size_t n_cells = packed_.size();
    const int n_blocks = static_cast<int>((n_cells + kBlockCells - 1) / kBlockCells);
    detail::parallelFor(n_blocks, threads(), [&](int block) {
      const std::size_t first = static_cast<std::size_t>(block) * kBlockCells;
      const std::size_t n = std::min(kBlockCells, n_cells - first);
      for (std::size_t i = 0; i < masks_.size(); ++i) {
        if (packed_contact_[i])
          orBit(gather_masks_[i].contact.ptr<unsigned char>() + first, n, static_cast<int>(i),
                words + first);
        if (packed_collision_[i])
          orBit(gather_masks_[i].collision.ptr<unsigned char>() + first, n,
                kCollisionBit + static_cast<int>(i), words + first);
      }
    });
  }

  void responses(
      const HandState& state,
      const std::function<void(int, const cv::Mat&, const cv::Mat&)>& sink) const override {
    responsesBatch(&state, 1,
                   [&](int, int level, const cv::Mat& t, const cv::Mat& c) { sink(level, t, c); });
  }

  void responsesBatch(
      const HandState* states, int count,
      const std::function<void(int, int, const cv::Mat&, const cv::Mat&)>& sink) const override {
    forEachAngle(states, count, Output{&sink, nullptr, 0.0f, nullptr});
  }

  /// B without the full T and C maps: per state and level, T on the turned
  /// grid first (its sums near the level's contact cells, contactSpans());
  /// C only on the nodes next to one whose T reaches the contact bar (its
  /// sums, exact for 0/1 collision masks, near those cells too:
  /// collisionSpans()); and T and C turned back (by TurnedLookup's bilinear formula, so B is
  /// the default's bit for bit) only on the map cells whose four nodes hold
  /// both a node with T at the bar and one with C within the tolerance: the
  /// bilinear sample lies between its nodes' values, so B is 0 on every other cell.
  void graspableBatch(
      const HandState* states, int count, const float* contact_bars, float collision_tolerance,
      const std::function<void(int, int, const GraspableMap&)>& sink) const override {
    forEachAngle(states, count, Output{nullptr, contact_bars, collision_tolerance, &sink});
  }

 private:
  /// Where angleGroup() delivers: T and C maps (`responses`), or B (`graspable`).
  struct Output {
    const std::function<void(int, int, const cv::Mat&, const cv::Mat&)>* responses;
    const float* contact_bars;
    float collision_tolerance;
    const std::function<void(int, int, const GraspableMap&)>* graspable;
  };

  void forEachAngle(const HandState* states, int count, const Output& output) const {
    if (masks_.empty() || count <= 0) return;
    for (int i = 0; i < count; ++i) {
      if (!std::isfinite(states[i].opening_width_m) || !std::isfinite(states[i].angle_rad)) {
        throw std::invalid_argument("graspability::BoxEngine: state must be finite, got d = " +
                                    std::to_string(states[i].opening_width_m) +
                                    " m, θ = " + std::to_string(states[i].angle_rad) + " rad");
      }
    }
    // States of one angle share the turned masks: in order of angle.
    std::vector<int> order(static_cast<std::size_t>(count));
    for (int i = 0; i < count; ++i) order[static_cast<std::size_t>(i)] = i;
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return states[a].angle_rad < states[b].angle_rad; });
    for (std::size_t g0 = 0; g0 < order.size();) {
      std::size_t g1 = g0 + 1;
      while (g1 < order.size() && states[order[g1]].angle_rad == states[order[g0]].angle_rad) ++g1;
      angleGroup(states, order.data() + g0, static_cast<int>(g1 - g0), output);
      g0 = g1;
    }
  }

  /// The part of the turned grid one angle needs: F on the nodes the map
  /// cells sample (TurnedLookup's rows), the sums across and along on those
  /// plus the hand's reach, the turned masks on those plus the reach across.
  struct Region {
    int f_row0 = 0, f_row1 = 0;           ///< rows of F (and of the sums across), [f_row0, f_row1)
    int g_row0 = 0, g_row1 = 0;           ///< rows of the turned masks
    std::vector<int> sum_begin, sum_end;  ///< per row: nodes of the prefix sums along ξ
    std::vector<int> g_begin, g_end;      ///< per row: nodes of the turned masks

    /// `reach`: the largest offset (cells) of any rectangle edge from the
    /// hand centre, across or along.
    void build(const TurnedLookup& lookup, int n_rows, int n_cols, int reach) {
      const int r = reach + 2;
      f_row0 = n_rows;
      f_row1 = 0;
      sum_begin.assign(static_cast<std::size_t>(n_rows), 0);
      sum_end.assign(static_cast<std::size_t>(n_rows), 0);
      for (int k = 0; k < n_rows; ++k) {
        const int l0 = lookup.row_begin[static_cast<std::size_t>(k)];
        const int l1 = lookup.row_end[static_cast<std::size_t>(k)];
        if (l0 >= l1) continue;
        f_row0 = std::min(f_row0, k);
        f_row1 = k + 1;
        sum_begin[static_cast<std::size_t>(k)] = std::max(0, l0 - r);
        sum_end[static_cast<std::size_t>(k)] = std::min(n_cols, l1 + r);
      }
      if (f_row0 >= f_row1) f_row0 = f_row1 = 0;
      g_row0 = std::max(0, f_row0 - r);
      g_row1 = std::min(n_rows, f_row1 + r);
      g_begin.assign(static_cast<std::size_t>(n_rows), 0);
      g_end.assign(static_cast<std::size_t>(n_rows), 0);
      for (int k = g_row0; k < g_row1; ++k) {
        int lo = n_cols, hi = 0;
        for (int kk = std::max(f_row0, k - r); kk < std::min(f_row1, k + r + 1); ++kk) {
          if (sum_begin[static_cast<std::size_t>(kk)] >= sum_end[static_cast<std::size_t>(kk)])
            continue;
          lo = std::min(lo, sum_begin[static_cast<std::size_t>(kk)]);
          hi = std::max(hi, sum_end[static_cast<std::size_t>(kk)]);
        }
        g_begin[static_cast<std::size_t>(k)] = lo < hi ? lo : 0;
        g_end[static_cast<std::size_t>(k)] = lo < hi ? hi : 0;
      }
    }
  };

  /// Sum over η ∈ [node + lo, node + hi] of `turned` (cells), for the nodes
  /// of the region's F rows (turned is 0 outside its rows' ranges).
  static void acrossSums(const cv::Mat& turned, const Region& region, double lo, double hi,
                         cv::Mat& run, cv::Mat& out) {
    acrossSums(turned, region.g_row0, region.g_row1, region.f_row0, region.f_row1, 0, turned.cols,
               lo, hi, run, out);
  }

  /// The same from the mask rows [g0, g1) (the prefix starts at g0) for the
  /// F rows [f0, f1) and the columns [c0, c1) only.
  ///
  /// The column prefix P (P(g0) = 0, P(r + 1) = P(r) + g(r)) is not stored
  /// for the whole grid: two running rows, `run` (2 × cols), follow P(r +
  /// q_lo) and P(r + q_hi) down the F rows, each made by the same additions
  /// in the same order as the full prefix, so the sums are the same bit for
  /// bit, with a fraction of the memory traffic.
  GRASPABILITY_SIMD_CLONES static void acrossSums(const cv::Mat& turned, int g0, int g1, int f0,
                                                  int f1, int c0, int c1, double lo, double hi,
                                                  cv::Mat& run, cv::Mat& out) {
    const int rows = turned.rows, cols = turned.cols;
    out.create(rows, cols, CV_32F);
    const BoxEdges e(lo, hi);
    const int q_lo = e.q_lo, q_hi = e.q_hi;
    const float f_lo = static_cast<float>(e.f_lo), f_hi = static_cast<float>(e.f_hi);
    const auto [r0, r1] = e.within(f0, f1, g0, g1);
    // F rows the bounds cut off (none with the grid's margins) are 0, not unset.
    for (int r = f0; r < f1; ++r) {
      if (r < r0 || r >= r1) std::fill(out.ptr<float>(r) + c0, out.ptr<float>(r) + c1, 0.0f);
    }
    if (r0 >= r1) return;
    run.create(2, cols, CV_32F);
    float* p_lo = run.ptr<float>(0);
    float* p_hi = run.ptr<float>(1);
    // P(r0 + q) from P(g0) = 0.
    for (auto [p, q] : {std::pair<float*, int>{p_lo, q_lo}, std::pair<float*, int>{p_hi, q_hi}}) {
      std::fill(p + c0, p + c1, 0.0f);
      for (int r = g0; r < r0 + q; ++r) {
        const float* g = turned.ptr<float>(r);
        for (int c = c0; c < c1; ++c) p[c] = p[c] + g[c];
      }
    }
    for (int r = r0; r < r1; ++r) {
      const float* g_hi = turned.ptr<float>(r + q_hi);
      const float* g_lo = turned.ptr<float>(r + q_lo);
      float* o = out.ptr<float>(r);
      for (int c = c0; c < c1; ++c) {
        o[c] = (p_hi[c] + f_hi * g_hi[c]) - (p_lo[c] + f_lo * g_lo[c]);
        p_hi[c] = p_hi[c] + g_hi[c];
        p_lo[c] = p_lo[c] + g_lo[c];
      }
    }
  }

  /// The collision side's sums across, exact and so the same whichever rows
  /// and columns they are taken on: out(r, c) (CV_64F) = W(r, c) + (f_hi ·
  /// g(r + q_hi, c) − f_lo · g(r + q_lo, c)) for the F rows [f0, f1) and the
  /// columns [c0, c1), with W(r) the count of the turned mask g over the rows
  /// [r + q_lo, r + q_hi) (mask rows [g0, g1)). W is kept as a running sum
  /// down the rows, one row of `window` (W(r + 1) = W(r) + g(r + q_hi) −
  /// g(r + q_lo)), not as a column prefix of the whole grid. For a 0/1 mask W
  /// is an integer, exact in double, so it does not depend on g0; the
  /// fractions f are snapped to multiples of `unit` (a power of two), so every
  /// sum is a multiple of `unit` and the prefix along (rowPrefix(), in
  /// double) is exact too while its magnitude stays below 2^53 · unit
  /// (collisionUnit()). Rows of [f0, f1) that the mask rows cannot cover are 0.
  /// Also `prefix` = rowPrefix<double, double>(out, f0, f1, begin, end), each
  /// group of rows taken as soon as it is summed (while in the cache).
  GRASPABILITY_SIMD_CLONES static void collisionAcross(const cv::Mat& turned, int g0, int g1,
                                                       int f0, int f1, int c0, int c1, double lo,
                                                       double hi, double unit,
                                                       const std::vector<int>& begin,
                                                       const std::vector<int>& end, cv::Mat& window,
                                                       cv::Mat& out, cv::Mat& prefix) {
    const int rows = turned.rows, cols = turned.cols;
    out.create(rows, cols, CV_64F);
    prefix.create(rows, cols + 1, CV_64F);
    const BoxEdges e(lo, hi);
    const int q_lo = e.q_lo, q_hi = e.q_hi;
    const double f_lo = unit > 0 ? unit * std::round(e.f_lo / unit) : e.f_lo;
    const double f_hi = unit > 0 ? unit * std::round(e.f_hi / unit) : e.f_hi;
    const auto [r0, r1] = e.within(f0, f1, g0, g1);
    window.create(1, cols, CV_64F);
    double* w = window.ptr<double>();
    std::fill(w + c0, w + c1, 0.0);
    for (int r = r0 + q_lo; r < r0 + q_hi && r0 < r1; ++r) {  // W(r0)
      const float* g = turned.ptr<float>(r);
      for (int c = c0; c < c1; ++c) w[c] += static_cast<double>(g[c]);
    }
    // Row by row, and the prefix along of every kPrefixLanes rows while
    // they are in the cache (the same sums as rowPrefix() after).
    PrefixLanes<double, double> lanes{out, begin, end, prefix};
    for (int r = f0; r < f1; ++r) {
      double* o = out.ptr<double>(r);
      if (r < r0 || r >= r1) {
        std::fill(o + c0, o + c1, 0.0);  // F rows the bounds cut off are 0, not unset
      } else {
        const float* g_hi = turned.ptr<float>(r + q_hi);
        const float* g_lo = turned.ptr<float>(r + q_lo);
        for (int c = c0; c < c1; ++c) {
          const double h = static_cast<double>(g_hi[c]), l = static_cast<double>(g_lo[c]);
          o[c] = w[c] + (f_hi * h - f_lo * l);
          w[c] += h - l;
        }
      }
      lanes.add(r);
    }
    lanes.flush();
  }

  /// The unit collisionAcross() snaps to: the finest power of two, at most
  /// 2^-24 cell, for which a prefix along a row of `n_cols` nodes of sums
  /// across at most `across_rows` mask rows stays exact in double (below
  /// 2^52 units). The edges move by at most half of it: 2^-25 cell while
  /// (n_cols + 1) · (across_rows + 2) ≤ 2^28, e.g. rows of a million nodes and
  /// rectangles of 250 cells. 0 when no unit of at most one cell is exact
  /// (beyond 2^52 cells of sums: not on any map the limits allow); the sums
  /// are then not snapped, and graspableBatch() takes them on the whole grid.
  static double collisionUnit(int n_cols, int across_rows) {
    const double bound = static_cast<double>(n_cols + 1) * static_cast<double>(across_rows + 2);
    const int bits = 52 - static_cast<int>(std::ceil(std::log2(bound)));
    if (bits < 0) return 0.0;
    return std::ldexp(1.0, -std::min(bits, 24));
  }

  /// Prefix sums along ξ of `in` on each F row's nodes [sum_begin, sum_end):
  /// out(k, l) = Σ_{sum_begin ≤ c < l} in(k, c) for l in [sum_begin, sum_end]
  /// (differences, all the box sums use, are those of the full prefix).
  template <typename Out = float, typename In = float>
  static void rowPrefix(const cv::Mat& in, const Region& region, cv::Mat& out) {
    rowPrefixSums<Out, In>(in, region.f_row0, region.f_row1, region.sum_begin, region.sum_end, out);
  }

  struct Scratch {
    cv::Mat turned_t, turned_c;      // masks on the turned grid
    cv::Mat across_t;                // contact: sum over η ∈ [−b/2, b/2], per node
    std::vector<cv::Mat> across_c;   // per distinct finger η range (CV_64F, collisionAcross())
    cv::Mat prefix_t;                // prefix sums along ξ of across_t (cols + 1)
    std::vector<cv::Mat> prefix_c;   // of across_c (CV_64F)
    cv::Mat across_run;              // acrossSums()' running column prefixes (2 rows)
    cv::Mat collision_window;        // collisionAcross()'s running count, one row (CV_64F)
    cv::Mat f_t, f_c, t_map, c_map;  // per state: on the turned grid, then on the map
    TurnedLookup lookup;             // per angle: where the map cells sample the grid
    Region region;                   // per angle: the nodes computed
    std::vector<int> mask_index;     // per angle: the mask cell of each node (nearestIndex())
    /// Per angle: the packed masks (BoxEngine::packed_) gathered to the
    /// nodes [words_lo, words_hi) of each row, as the levels ask for them
    /// (gatherLevelMask()): their low halves (the contact bits) and high
    /// halves (the collision bits), CV_32S holding std::uint32_t.
    cv::Mat turned_lo, turned_hi;
    std::vector<int> words_lo, words_hi;
    // graspableBatch() only:
    cv::Mat flags;                       // per node: bit 0 T >= bar, bit 1 C <= tolerance
    cv::Mat quad;                        // per node: the flags of the 2 × 2 nodes from it, or-ed
    ZeroedSpans flag_spans, quad_spans;  // flags and quad: 0 outside these spans
    std::vector<int> t_lo, t_hi;         // per row: nodes [t_lo, t_hi) span those with bit 0
    /// Per level: the nodes [f_begin, f_end) of each row on which F_t is
    /// computed: the row's sampled nodes (TurnedLookup), or only those near
    /// the level's contact cells (contactSpans()); and the map cells whose
    /// T may reach the bar (all cells without that restriction).
    std::vector<int> f_begin, f_end;
    cv::Rect t_cells;
    /// With contactSpans(): the prefix along on [p_begin, p_end) per row, on
    /// the F rows [f_row0, f_row1) and the nodes [c0, c1), from the sums
    /// across the mask rows [g_row0, g_row1).
    std::vector<int> p_begin, p_end;
    struct Near {
      int f_row0 = 0, f_row1 = 0, g_row0 = 0, g_row1 = 0, c0 = 0, c1 = 0;
      /// Empty, for add(): the F rows and nodes as minima and maxima.
      static Near none() {
        Near n;
        n.f_row0 = n.c0 = std::numeric_limits<int>::max();
        return n;
      }
      /// Takes in F row k (the rows found in increasing order) and its nodes
      /// [begin, end).
      void add(int k, int begin, int end) {
        f_row0 = std::min(f_row0, k);
        f_row1 = k + 1;
        c0 = std::min(c0, begin);
        c1 = std::max(c1, end);
      }
    } near;
    /// With collisionSpans(): the collision side's prefix along on
    /// [begin, end) per row, on the F rows and the nodes of `box`, from the
    /// sums across its mask rows.
    struct NearCollision {
      Near box;
      std::vector<int> begin, end;
    } near_c;
    std::vector<int> cells;  // graspable map cells (row-major index)
    cv::Mat b;               // B on its bounding box
    /// Per angle: node (l, k) → map cell (j, i) = R^T·(l − l0, k − k0), R the
    /// rotation of TurnedLookup's transform and (l0, k0) its offset.
    struct Inverse {
      double ux = 1, uy = 0, vx = 0, vy = 1, l0 = 0, k0 = 0;
    } inverse;
  };

  /// Whether one of the eight quads at `q` is visited by graspableMap()'s
  /// node search: one with bit 0 (T at the bar), or once a cell's T reached
  /// the bar, one with both bits (3).
  static bool anyQuadToVisit(const unsigned char* q, bool any_contact) {
    constexpr std::uint64_t kOnes = 0x0101010101010101ull, kHigh = 0x8080808080808080ull;
    std::uint64_t w;
    std::memcpy(&w, q, sizeof w);
    if (!any_contact) return (w & kOnes) != 0;
    const std::uint64_t x = w ^ (3 * kOnes);  // a byte of 3 becomes 0
    return ((x - kOnes) & ~x & kHigh) != 0;   // some byte is 0
  }

  /// How far the node flags reach below the bar and above the tolerance.
  float flagSlack() const {
    return 8.0f * std::numeric_limits<float>::epsilon() * static_cast<float>(bank_.size_px()) *
           static_cast<float>(bank_.size_px());
  }

  /// The quads (top-left nodes l) of row k that can hold a node of rows k
  /// and k + 1 with bit 0: [first, second), from one before the rows' first
  /// such node to their last.
  static std::pair<int, int> quadSpan(const Scratch& s, int k) {
    int lo = std::numeric_limits<int>::max(), hi = 0;
    for (int kk : {k, k + 1}) {
      const std::size_t at = static_cast<std::size_t>(kk);
      if (s.t_lo[at] >= s.t_hi[at]) continue;
      lo = std::min(lo, s.t_lo[at] - 1);
      hi = std::max(hi, s.t_hi[at]);
    }
    lo = std::max(lo, s.lookup.row_begin[static_cast<std::size_t>(k)]);
    hi = std::min(hi, s.lookup.row_end[static_cast<std::size_t>(k)] - 1);
    return {lo, hi};
  }

  /// B of one state on one level from its F_t (s.f_begin/f_end) and the
  /// per-finger sums; computes F_c where B needs it (graspableBatch()).
  GRASPABILITY_SIMD_CLONES void graspableMap(Scratch& s, int rows, int cols, double half_d,
                                             float bar, float tol, GraspableMap& out) const {
    const double inv_res = 1.0 / bank_.resolution_m();
    const Region& rg = s.region;
    const int n_rows = s.f_t.rows, n_cols = s.f_t.cols;
    // The flags allow for the float rounding of the bilinear formula (a
    // sample can leave its nodes' range by a few ulp of their magnitude, at
    // most the template's area): a node flagged needlessly costs one more
    // sample, and B itself is decided on the samples.
    const float slack = flagSlack();
    const float t_flag = bar - slack, c_flag = tol + slack;
    s.flag_spans.clear(s.flags, n_rows, n_cols);
    s.t_lo.assign(static_cast<std::size_t>(n_rows), 0);
    s.t_hi.assign(static_cast<std::size_t>(n_rows), 0);
    bool any_t = false;
    for (int k = rg.f_row0; k < rg.f_row1; ++k) {
      unsigned char* fl = s.flags.ptr<unsigned char>(k);
      const int l0 = s.f_begin[static_cast<std::size_t>(k)];
      const int l1 = s.f_end[static_cast<std::size_t>(k)];
      if (l0 >= l1) continue;  // F_t is 0 on this row, or no map cell reads it
      s.flag_spans.mark(k, l0, l1);
      const float* ft = s.f_t.ptr<float>(k);
      for (int l = l0; l < l1; ++l) fl[l] = ft[l] >= t_flag ? 1 : 0;
      const void* found = std::memchr(fl + l0, 1, static_cast<std::size_t>(l1 - l0));
      if (!found) continue;
      const auto* first = static_cast<const unsigned char*>(found);
      const auto* last = lastOne(first, fl + l1);
      s.t_lo[static_cast<std::size_t>(k)] = static_cast<int>(first - fl);
      s.t_hi[static_cast<std::size_t>(k)] = static_cast<int>(last + 1 - fl);
      any_t = true;
    }
    out.size = cv::Size(cols, rows);
    out.box = cv::Rect();
    out.b = cv::Mat();
    out.any_contact = false;
    // Cells off the turned grid have T = C = 0 (TurnedLookup::sample()).
    const bool off_grid_contact = 0.0f >= bar;
    const bool off_grid_graspable = detail::graspableCell(0.0f, 0.0f, bar, tol);
    if (!any_t && !off_grid_contact) return;  // T < bar on every node, so on every cell
    // F_c on the nodes within one row and one node of a T node at the bar:
    // all four nodes of every cell that has one such node.
    for (int k = rg.f_row0; k < rg.f_row1; ++k) {
      int lo = n_cols, hi = 0;
      for (int kk = std::max(rg.f_row0, k - 1); kk <= std::min(rg.f_row1 - 1, k + 1); ++kk) {
        const std::size_t at = static_cast<std::size_t>(kk);
        if (s.t_lo[at] >= s.t_hi[at]) continue;
        lo = std::min(lo, s.t_lo[at] - 1);
        hi = std::max(hi, s.t_hi[at] + 1);
      }
      lo = std::max(lo, s.lookup.row_begin[static_cast<std::size_t>(k)]);
      hi = std::min(hi, s.lookup.row_end[static_cast<std::size_t>(k)]);
      if (lo >= hi) continue;
      collisionRow(s, k, lo, hi, half_d, inv_res);
      const float* fc = s.f_c.ptr<float>(k);
      unsigned char* fl = s.flags.ptr<unsigned char>(k);
      s.flag_spans.mark(k, lo, hi);
      for (int l = lo; l < hi; ++l) fl[l] |= fc[l] <= c_flag ? 2 : 0;
    }
    // Per cell's top-left node: the flags of its four nodes, or-ed; and the
    // count of those with a T node at the bar.
    // Only quads that can hold bit 0 are formed (the others are 0: without
    // bit 0 a quad is never read further).
    s.quad_spans.clear(s.quad, n_rows, n_cols);
    std::size_t touching = 0;
    for (int k = rg.f_row0; k + 1 < rg.f_row1; ++k) {
      const unsigned char* up = s.flags.ptr<unsigned char>(k);
      const unsigned char* down = s.flags.ptr<unsigned char>(k + 1);
      unsigned char* q = s.quad.ptr<unsigned char>(k);
      const auto [lo, hi] = quadSpan(s, k);
      if (lo < hi) s.quad_spans.mark(k, lo, hi);
      int in_row = 0;
      for (int l = lo; l < hi; ++l) {
        q[l] = static_cast<unsigned char>(up[l] | up[l + 1] | down[l] | down[l + 1]);
        in_row += q[l] & 1;
      }
      touching += static_cast<std::size_t>(in_row);
    }
    // The map cells: bilinear T and C where the four nodes allow B = 1.
    const int step = n_cols;
    const unsigned char* fl = s.quad.ptr<unsigned char>();
    const float* pt = s.f_t.ptr<float>();
    const float* pc = s.f_c.ptr<float>();
    const TurnedLookup& lk = s.lookup;
    s.cells.clear();
    bool any_contact = false;
    // One cell's T (and C if the four nodes allow B = 1), `n` its top-left node.
    auto visit = [&](std::size_t at, int n, int f) {
      const float t = TurnedLookup::bilinear(pt + n, step, lk.wl[at], lk.wk[at]);
      any_contact |= t >= bar;
      if (f == 3 && detail::graspableCell(
                        t, TurnedLookup::bilinear(pc + n, step, lk.wl[at], lk.wk[at]), bar, tol))
        s.cells.push_back(static_cast<int>(at));
    };
    // Few such nodes: the cells are found from the nodes (the cells whose
    // top-left node a node is lie in the map-frame image of its unit square),
    // not by a pass over every cell. kNodeCost: one node's search relative to
    // the dense pass's cost per cell (callgrind, default detect on the PhoXi
    // depth_0 without refinement, engine instructions: 8.04 G at 12, 7.77 G at
    // 6, 6.76 G at 3, 5.86 G at 2 and at 1).
    constexpr std::size_t kNodeCost = 2;
    if (!off_grid_contact && touching * kNodeCost < static_cast<std::size_t>(s.t_cells.area())) {
      const Scratch::Inverse& inv = s.inverse;
      for (int k = rg.f_row0; k + 1 < rg.f_row1; ++k) {
        const auto [lo, hi] = quadSpan(s, k);
        const unsigned char* q = s.quad.ptr<unsigned char>(k);
        for (int l = lo; l < hi; ++l) {
          // Eight quads at once past those none of which is visited below.
          if (((l - lo) & 7) == 0 && hi - l >= 8 && !anyQuadToVisit(q + l, any_contact)) {
            l += 7;
            continue;
          }
          const int f = q[l];
          if (!(f & 1) || (any_contact && f != 3)) continue;
          // The square [l, l + 1] × [k, k + 1] in map cells (j, i), a little widened.
          double j_lo = 1e300, j_hi = -1e300, i_lo = 1e300, i_hi = -1e300;
          for (int corner = 0; corner < 4; ++corner) {
            const double ll = l + (corner & 1) - inv.l0, kk = k + (corner >> 1) - inv.k0;
            const double j = inv.ux * ll + inv.vx * kk, i = inv.uy * ll + inv.vy * kk;
            j_lo = std::min(j_lo, j);
            j_hi = std::max(j_hi, j);
            i_lo = std::min(i_lo, i);
            i_hi = std::max(i_hi, i);
          }
          const int n = k * n_cols + l;
          const int j0 = std::max(0, static_cast<int>(std::ceil(j_lo - 1e-6)));
          const int j1 = std::min(cols - 1, static_cast<int>(std::floor(j_hi + 1e-6)));
          const int i0 = std::max(0, static_cast<int>(std::ceil(i_lo - 1e-6)));
          const int i1 = std::min(rows - 1, static_cast<int>(std::floor(i_hi + 1e-6)));
          for (int i = i0; i <= i1; ++i) {
            for (int j = j0; j <= j1; ++j) {
              const std::size_t at = static_cast<std::size_t>(i) * static_cast<std::size_t>(cols) +
                                     static_cast<std::size_t>(j);
              if (lk.node[at] == n) visit(at, n, f);
            }
          }
        }
      }
    } else {
      // The cells whose T may reach the bar (all of them unless contactSpans() ran).
      const cv::Rect& tc = s.t_cells;
      for (int i = tc.y; i < tc.y + tc.height; ++i) {
        for (int j = tc.x; j < tc.x + tc.width; ++j) {
          const std::size_t at = static_cast<std::size_t>(i) * static_cast<std::size_t>(cols) +
                                 static_cast<std::size_t>(j);
          const int n = lk.node[at];
          if (n < 0) {
            any_contact |= off_grid_contact;
            if (off_grid_graspable) s.cells.push_back(static_cast<int>(at));
            continue;
          }
          const int f = fl[n];
          if (!(f & 1) || (any_contact && f != 3)) continue;
          visit(at, n, f);
        }
      }
    }
    out.any_contact = any_contact;
    if (s.cells.empty()) return;
    int r_min = rows, r_max = -1, c_min = cols, c_max = -1;
    for (int at : s.cells) {
      const int r = at / cols, c = at % cols;
      r_min = std::min(r_min, r);
      r_max = std::max(r_max, r);
      c_min = std::min(c_min, c);
      c_max = std::max(c_max, c);
    }
    out.box = cv::Rect(c_min, r_min, c_max - c_min + 1, r_max - r_min + 1);
    s.b.create(out.box.size(), CV_32F);
    s.b.setTo(0);
    for (int at : s.cells) s.b.at<float>(at / cols - r_min, at % cols - c_min) = 1.0f;
    out.b = s.b;
  }

  /// F_c of one turned row on the nodes [l0, l1): the sum of the fingers' rectangles.
  void collisionRow(Scratch& s, int k, int l0, int l1, double half_d, double inv_res) const {
    const int n_cols = s.f_c.cols;
    for (std::size_t f = 0; f < box_.fingers.size(); ++f) {
      const BoxHand::FingerBox& fb = box_.fingers[f];
      // Finger at s·(d/2 + [x0, x1]) along ξ.
      const double e0 = fb.sign * (half_d + fb.x0 * inv_res),
                   e1 = fb.sign * (half_d + fb.x1 * inv_res);
      boxSumsAnchorFree(s.across_c[f].ptr<double>(k), s.prefix_c[f].ptr<double>(k), n_cols, l0, l1,
                        std::min(e0, e1), std::max(e0, e1), f > 0, s.f_c.ptr<float>(k));
    }
  }

  /// The calling thread's scratch. Not inlined, so that the compiler cannot
  /// specialise the functions taking it for the thread-local's address and
  /// recompute that address (__tls_get_addr) at each use.
  [[gnu::noinline]] static Scratch& threadScratch() {
    thread_local Scratch s;
    return s;
  }

  /// gatherNearest() of one level's contact or collision mask into `dst`
  /// (rows [k0, k1), there the nodes [max(begin[k], c0), min(end[k], c1)); 0
  /// on the rest of [c0, c1)): from the packed masks gathered to the turned
  /// grid (each row's gathered span grown to the nodes asked for) where the
  /// mask is packed, else from the mask itself.
  void gatherLevelMask(Scratch& s, std::size_t level, bool collision, int k0, int k1,
                       const std::vector<int>& begin, const std::vector<int>& end, int c0, int c1,
                       cv::Mat& dst) const {
    const bool packed = collision ? packed_collision_[level] : packed_contact_[level];
    if (!packed) {
      const GatherMasks& src = gather_masks_[level];
      gatherNearest(collision ? src.collision : src.contact, s.mask_index, k0, k1, begin, end, c0,
                    c1, dst);
      return;
    }
    const int bit = static_cast<int>(level);  // of the half that holds this side's bits
    const std::uint64_t* words = packed_.data();
    const int n_cols = dst.cols;
    for (int k = k0; k < k1; ++k) {
      const std::size_t at = static_cast<std::size_t>(k);
      float* out = dst.ptr<float>(k);
      std::fill(out + c0, out + c1, 0.0f);
      const int l0 = std::max(begin[at], c0), l1 = std::min(end[at], c1);
      if (l0 >= l1) continue;
      auto* row_lo = reinterpret_cast<std::uint32_t*>(s.turned_lo.ptr<int>(k));
      auto* row_hi = reinterpret_cast<std::uint32_t*>(s.turned_hi.ptr<int>(k));
      const int* index = s.mask_index.data() + at * static_cast<std::size_t>(n_cols);
      int& lo = s.words_lo[at];
      int& hi = s.words_hi[at];
      if (lo >= hi) {
        gatherWords(words, index, l0, l1, row_lo, row_hi);
        lo = l0;
        hi = l1;
      } else {
        if (l0 < lo) gatherWords(words, index, l0, lo, row_lo, row_hi);
        if (l1 > hi) gatherWords(words, index, hi, l1, row_lo, row_hi);
        lo = std::min(lo, l0);
        hi = std::max(hi, l1);
      }
      extractBit(collision ? row_hi : row_lo, l0, l1, bit, out);
    }
  }

  void angleGroup(const HandState* states, const int* members, int n_members,
                  const Output& output) const {
    Scratch& s = threadScratch();
    const double inv_res = 1.0 / bank_.resolution_m();
    const int pad = padPx();
    const cv::Size padded = masks_.front().contact.size();
    const int rows = padded.height - bank_.size_px() + 1, cols = padded.width - bank_.size_px() + 1;
    const double a = states[members[0]].angle_rad + box_.phi0_rad;
    const double ux = std::cos(a), uy = std::sin(a);  // ξ axis in (col, row) pixel units
    const double vx = -uy, vy = ux;                   // η axis
    // The turned grid: node (k, l) at ξ = ξ0 + l, η = η0 + k, covering the
    // padded masks' corners plus a margin of the template radius (lookups of
    // nodes that the map samples stay inside it).
    double xi_min = 1e300, xi_max = -1e300, eta_min = 1e300, eta_max = -1e300;
    for (double x : {-0.5, padded.width - 0.5}) {
      for (double y : {-0.5, padded.height - 0.5}) {
        const double xi = x * ux + y * uy, eta = x * vx + y * vy;
        xi_min = std::min(xi_min, xi);
        xi_max = std::max(xi_max, xi);
        eta_min = std::min(eta_min, eta);
        eta_max = std::max(eta_max, eta);
      }
    }
    const int margin = pad + 2;
    const double xi0 = std::floor(xi_min) - margin, eta0 = std::floor(eta_min) - margin;
    const int n_cols = static_cast<int>(std::ceil(xi_max) - xi0) + margin + 1;
    const int n_rows = static_cast<int>(std::ceil(eta_max) - eta0) + margin + 1;
    // dst (l, k) → padded pixel (x, y) = (ξ0 + l)·u + (η0 + k)·v.
    const cv::Matx23d to_masks(ux, vx, xi0 * ux + eta0 * vx, uy, vy, xi0 * uy + eta0 * vy);
    // Map cell (j, i) is centred on padded pixel (j + R, i + R): its node is
    // l = (j + R)·u_x + (i + R)·u_y − ξ0, k = (j + R)·v_x + (i + R)·v_y − η0.
    const cv::Matx23d to_turned(ux, uy, pad * (ux + uy) - xi0, vx, vy, pad * (vx + vy) - eta0);
    const double half_b = box_.contact_half_breadth_m * inv_res;
    s.lookup.build(to_turned, rows, cols, n_rows, n_cols);
    s.inverse = Scratch::Inverse{ux, uy, vx, vy, to_turned(0, 2), to_turned(1, 2)};
    s.region.build(s.lookup, n_rows, n_cols, pad);
    nearestIndex(to_masks, padded.height, padded.width, s.region.g_row0, s.region.g_row1,
                 s.region.g_begin, s.region.g_end, n_cols, s.mask_index);
    if (!packed_.empty()) {
      s.turned_lo.create(n_rows, n_cols, CV_32S);
      s.turned_hi.create(n_rows, n_cols, CV_32S);
      s.words_lo.assign(static_cast<std::size_t>(n_rows), 0);
      s.words_hi.assign(static_cast<std::size_t>(n_rows), 0);
    }
    // With every contact bar above the flags' slack, only the nodes near a
    // level's contact cells can be flagged (contactSpans()); elsewhere F_t is
    // exactly 0 and B is 0.
    bool near_contact = output.graspable != nullptr;
    double half_d_max = 0;
    for (int j = 0; j < n_members; ++j) {
      const int i = members[j];
      half_d_max = std::max(half_d_max, 0.5 * states[i].opening_width_m * inv_res);
      if (near_contact && !(output.contact_bars[i] - flagSlack() > 0.0f)) near_contact = false;
    }
    // The collision side's reach from a node: along ξ the fingers' outer
    // edges, across η their sides (cells, with a node to spare); the rows of
    // a sum across, for collisionUnit().
    double finger_l = 0, finger_k = 0, finger_rows = 0;
    for (const BoxHand::FingerBox& fb : box_.fingers) {
      finger_l = std::max({finger_l, std::abs(fb.x0) * inv_res, std::abs(fb.x1) * inv_res});
      finger_k = std::max({finger_k, std::abs(fb.y0) * inv_res, std::abs(fb.y1) * inv_res});
      finger_rows = std::max(finger_rows, (fb.y1 - fb.y0) * inv_res);
    }
    const int collision_reach_l = static_cast<int>(std::ceil(half_d_max + finger_l)) + 2;
    const int collision_reach_k = static_cast<int>(std::ceil(finger_k)) + 2;
    const double collision_unit =
        collisionUnit(n_cols, static_cast<int>(std::ceil(finger_rows)) + 2);

    for (std::size_t level = 0; level < masks_.size(); ++level) {
      const LevelMasks& m = masks_[level];
      if (near_contact && contact_boxes_[level].empty()) {
        // No contact cell: T = 0 everywhere, below every bar.
        thread_local GraspableMap none;
        none.size = cv::Size(cols, rows);
        none.box = cv::Rect();
        none.b = cv::Mat();
        none.any_contact = false;
        for (int j = 0; j < n_members; ++j)
          (*output.graspable)(members[j], static_cast<int>(level), none);
        continue;
      }
      if (near_contact) {
        contactSpans(s, contact_boxes_[level], ux, uy, xi0, eta0, pad, rows, cols, half_d_max + 1.0,
                     half_b + 1.0);
      } else {
        s.f_begin = s.lookup.row_begin;
        s.f_end = s.lookup.row_end;
        s.t_cells = cv::Rect(0, 0, cols, rows);
      }
      s.turned_t.create(n_rows, n_cols, CV_32F);
      s.turned_c.create(n_rows, n_cols, CV_32F);
      const Region& rg = s.region;
      // The collision side near contact too (collisionSpans()) when its sums
      // are exact, so that they are the full grid's there.
      const bool near_collision = near_contact && binary_collision_[level] && collision_unit > 0;
      const Scratch::Near& nc = s.near_c.box;
      if (near_collision) {
        collisionSpans(s, collision_reach_l, collision_reach_k);
        if (nc.f_row0 < nc.f_row1) {
          gatherLevelMask(s, level, true, nc.g_row0, nc.g_row1, rg.g_begin, rg.g_end, nc.c0, nc.c1,
                          s.turned_c);
        }
      }
      if (near_contact) {
        // The contact side near the contact cells only (contactSpans()).
        const Scratch::Near& nr = s.near;
        if (!near_collision) {
          gatherLevelMask(s, level, true, rg.g_row0, rg.g_row1, rg.g_begin, rg.g_end, 0, n_cols,
                          s.turned_c);
        }
        if (nr.f_row0 < nr.f_row1) {
          gatherLevelMask(s, level, false, nr.g_row0, nr.g_row1, rg.g_begin, rg.g_end, nr.c0, nr.c1,
                          s.turned_t);
          acrossSums(s.turned_t, nr.g_row0, nr.g_row1, nr.f_row0, nr.f_row1, nr.c0, nr.c1, -half_b,
                     half_b, s.across_run, s.across_t);
          rowPrefixSums(s.across_t, nr.f_row0, nr.f_row1, s.p_begin, s.p_end, s.prefix_t);
        }
      } else {
        gatherNearest(m.contact, m.collision, s.mask_index, rg.g_row0, rg.g_row1, rg.g_begin,
                      rg.g_end, s.turned_t, s.turned_c);
        acrossSums(s.turned_t, rg, -half_b, half_b, s.across_run, s.across_t);
        rowPrefix(s.across_t, rg, s.prefix_t);
      }
      s.across_c.resize(box_.fingers.size());
      s.prefix_c.resize(box_.fingers.size());
      for (std::size_t f = 0; f < box_.fingers.size(); ++f) {
        const BoxHand::FingerBox& fb = box_.fingers[f];
        if (f > 0 && nearlySame(fb.y0, box_.fingers[0].y0) &&
            nearlySame(fb.y1, box_.fingers[0].y1)) {
          s.across_c[f] = s.across_c[0];  // the same η range: shared
          s.prefix_c[f] = s.prefix_c[0];
          continue;
        }
        if (f > 0 && s.across_c[f].data == s.across_c[0].data) {  // shared at an earlier call
          s.across_c[f] = cv::Mat();
          s.prefix_c[f] = cv::Mat();
        }
        if (!near_collision) {
          collisionAcross(s.turned_c, rg.g_row0, rg.g_row1, rg.f_row0, rg.f_row1, 0, n_cols,
                          fb.y0 * inv_res, fb.y1 * inv_res, collision_unit, rg.sum_begin,
                          rg.sum_end, s.collision_window, s.across_c[f], s.prefix_c[f]);
        } else if (nc.f_row0 < nc.f_row1) {
          collisionAcross(s.turned_c, nc.g_row0, nc.g_row1, nc.f_row0, nc.f_row1, nc.c0, nc.c1,
                          fb.y0 * inv_res, fb.y1 * inv_res, collision_unit, s.near_c.begin,
                          s.near_c.end, s.collision_window, s.across_c[f], s.prefix_c[f]);
        }
      }
      for (int j = 0; j < n_members; ++j) {
        const int i = members[j];
        const double half_d = 0.5 * states[i].opening_width_m * inv_res;
        s.f_t.create(n_rows, n_cols, CV_32F);
        s.f_c.create(n_rows, n_cols, CV_32F);
        for (int k = s.region.f_row0; k < s.region.f_row1; ++k) {
          const int l0 = s.f_begin[static_cast<std::size_t>(k)];
          const int l1 = s.f_end[static_cast<std::size_t>(k)];
          if (l0 >= l1) continue;  // no map cell reads this row (or F_t is 0 on it)
          boxSums(s.across_t.ptr<float>(k), s.prefix_t.ptr<float>(k), n_cols, l0, l1, -half_d,
                  half_d, false, s.f_t.ptr<float>(k));
          if (output.responses) collisionRow(s, k, l0, l1, half_d, inv_res);
        }
        if (output.responses) {
          s.t_map.create(rows, cols, CV_32F);
          s.c_map.create(rows, cols, CV_32F);
          s.lookup.sample(s.f_t, s.f_c, s.t_map, s.c_map);
          (*output.responses)(i, static_cast<int>(level), s.t_map, s.c_map);
        } else {
          thread_local GraspableMap gm;
          graspableMap(s, rows, cols, half_d, output.contact_bars[i], output.collision_tolerance,
                       gm);
          (*output.graspable)(i, static_cast<int>(level), gm);
        }
      }
    }
  }

  /// Where graspableMap() can take F_c (collisionRow()): within one row and
  /// one node of the nodes [f_begin, f_end) on which F_t can reach the bar
  /// (contactSpans()). Per such F row the prefix along on [begin, end): those
  /// nodes plus the fingers' reach `reach_l` along (within the region's
  /// sums); the nodes of all of them (box.c0, box.c1); and the mask rows of
  /// their sums across, `reach_k` beyond the F rows. The sums there are the
  /// full grid's (collisionAcross(), boxSumsAnchorFree()).
  void collisionSpans(Scratch& s, int reach_l, int reach_k) const {
    const Region& rg = s.region;
    const TurnedLookup& lk = s.lookup;
    const int n_rows = static_cast<int>(lk.row_begin.size());
    Scratch::NearCollision& nc = s.near_c;
    nc.begin.assign(static_cast<std::size_t>(n_rows), 0);
    nc.end.assign(static_cast<std::size_t>(n_rows), 0);
    nc.box = Scratch::Near::none();
    for (int k = rg.f_row0; k < rg.f_row1; ++k) {
      int lo = std::numeric_limits<int>::max(), hi = std::numeric_limits<int>::min();
      for (int kk = std::max(rg.f_row0, k - 1); kk <= std::min(rg.f_row1 - 1, k + 1); ++kk) {
        const std::size_t at = static_cast<std::size_t>(kk);
        if (s.f_begin[at] >= s.f_end[at]) continue;
        lo = std::min(lo, s.f_begin[at] - 1);
        hi = std::max(hi, s.f_end[at] + 1);
      }
      const std::size_t at = static_cast<std::size_t>(k);
      lo = std::max(lo, lk.row_begin[at]);
      hi = std::min(hi, lk.row_end[at]);
      if (lo >= hi) continue;
      nc.begin[at] = std::max(rg.sum_begin[at], lo - reach_l);
      nc.end[at] = std::min(rg.sum_end[at], hi + reach_l);
      if (nc.begin[at] < nc.end[at]) nc.box.add(k, nc.begin[at], nc.end[at]);
    }
    if (nc.box.f_row0 < nc.box.f_row1) {
      nc.box.g_row0 = std::max(rg.g_row0, nc.box.f_row0 - reach_k);
      nc.box.g_row1 = std::min(rg.g_row1, nc.box.f_row1 + reach_k);
    } else {
      nc.box = Scratch::Near{};
    }
  }

  /// The nodes on which F_t can be other than 0 when the contact mask is 0
  /// outside `box` (padded pixels), per F row: [f_begin, f_end) within the
  /// row's sampled nodes. A turned node takes the mask cell containing its
  /// point, so the turned contact mask is 0 outside Q, the image of the box's
  /// square [x0 − ½, x1 + ½] × [y0 − ½, y1 + ½] on the turned grid. The sums
  /// across reach `reach_k` rows and those along `reach_l` nodes (both with a
  /// node to spare): outside the band they make, every sum adds exact zeros
  /// and F_t is exactly 0, as in the full computation. Also the map cells
  /// whose sample can reach such a node (s.t_cells).
  void contactSpans(Scratch& s, const cv::Rect& box, double ux, double uy, double xi0, double eta0,
                    int pad, int rows, int cols, double reach_l, double reach_k) const {
    const Region& rg = s.region;
    const TurnedLookup& lk = s.lookup;
    const int n_rows = static_cast<int>(lk.row_begin.size());
    s.f_begin.assign(static_cast<std::size_t>(n_rows), 0);
    s.f_end.assign(static_cast<std::size_t>(n_rows), 0);
    s.p_begin.assign(static_cast<std::size_t>(n_rows), 0);
    s.p_end.assign(static_cast<std::size_t>(n_rows), 0);
    s.near = Scratch::Near::none();
    const double vx = -uy, vy = ux;
    const double x0 = box.x - 0.5, x1 = box.x + box.width - 0.5;
    const double y0 = box.y - 0.5, y1 = box.y + box.height - 0.5;
    // Q's corners (l, k), in order around it.
    const double cx[4] = {x0, x1, x1, x0}, cy[4] = {y0, y0, y1, y1};
    double ql[4], qk[4];
    for (int i = 0; i < 4; ++i) {
      ql[i] = cx[i] * ux + cy[i] * uy - xi0;
      qk[i] = cx[i] * vx + cy[i] * vy - eta0;
    }
    const double dk = reach_k + 1.0, dl = reach_l + 1.0;
    for (int k = rg.f_row0; k < rg.f_row1; ++k) {
      const int b0 = lk.row_begin[static_cast<std::size_t>(k)],
                b1 = lk.row_end[static_cast<std::size_t>(k)];
      if (b0 >= b1) continue;
      // Q's extent along l within the rows [k − dk, k + dk]: its corners in the
      // band and its edges' crossings of the band's two lines.
      const double lo_k = k - dk, hi_k = k + dk;
      double lo = 1e300, hi = -1e300;
      for (int i = 0; i < 4; ++i) {
        if (qk[i] >= lo_k && qk[i] <= hi_k) {
          lo = std::min(lo, ql[i]);
          hi = std::max(hi, ql[i]);
        }
        const int j = (i + 1) % 4;
        if (qk[i] == qk[j]) continue;
        for (double y : {lo_k, hi_k}) {
          const double t = (y - qk[i]) / (qk[j] - qk[i]);
          if (t < 0.0 || t > 1.0) continue;
          const double l = ql[i] + t * (ql[j] - ql[i]);
          lo = std::min(lo, l);
          hi = std::max(hi, l);
        }
      }
      if (lo > hi) continue;
      const int begin = std::max(b0, static_cast<int>(std::floor(lo - dl)));
      const int end = std::min(b1, static_cast<int>(std::ceil(hi + dl)) + 1);
      if (begin >= end) continue;
      const std::size_t at = static_cast<std::size_t>(k);
      s.f_begin[at] = begin;
      s.f_end[at] = end;
      // The prefix along: the box sums of [begin, end) read it on
      // [begin − reach, end + reach]; it starts where the sums across are
      // still 0 (left of Q's band), so its values are the full row's.
      const int reach = static_cast<int>(std::ceil(dl));
      s.p_begin[at] =
          std::max(rg.sum_begin[at], std::min(begin - reach, static_cast<int>(std::floor(lo)) - 2));
      s.p_end[at] = std::min(rg.sum_end[at], end + reach);
      if (s.p_begin[at] < s.p_end[at]) s.near.add(k, s.p_begin[at], s.p_end[at]);
    }
    // The mask rows of the sums across: from where the contact mask is
    // still 0 (above Q) to the reach below the last F row.
    double k_min = qk[0];
    for (double v : qk) k_min = std::min(k_min, v);
    const int reach_rows = static_cast<int>(std::ceil(dk)) + 1;
    if (s.near.f_row0 < s.near.f_row1) {
      s.near.g_row0 = std::max(
          rg.g_row0, std::min(s.near.f_row0 - reach_rows, static_cast<int>(std::floor(k_min)) - 2));
      s.near.g_row1 = std::min(rg.g_row1, s.near.f_row1 + reach_rows);
    }
    // Map cell (j, i) is padded pixel (j + R, i + R); its four nodes lie
    // within a node of its point, which lies within dl + dk + 2 (along and
    // across) of Q, so within dl + dk + 2 pixels of the square along x and y.
    const double e = dl + dk + 2.0;
    const int j0 = std::max(0, static_cast<int>(std::floor(x0 - e)) - pad);
    const int j1 = std::min(cols - 1, static_cast<int>(std::ceil(x1 + e)) - pad);
    const int i0 = std::max(0, static_cast<int>(std::floor(y0 - e)) - pad);
    const int i1 = std::min(rows - 1, static_cast<int>(std::ceil(y1 + e)) - pad);
    s.t_cells = j0 <= j1 && i0 <= i1 ? cv::Rect(j0, i0, j1 - j0 + 1, i1 - i0 + 1) : cv::Rect();
  }

  /// Whether every value of `m` (continuous CV_32F) is 0 or 1.
  GRASPABILITY_SIMD_CLONES static bool isBinary(const cv::Mat& m) {
    const float* p = m.ptr<float>();
    const std::size_t n = m.total();
    int other = 0;
    for (std::size_t i = 0; i < n; ++i) other |= static_cast<int>(p[i] != 0.0f && p[i] != 1.0f);
    return other == 0;
  }

  BoxHand box_;
  std::vector<cv::Rect>
      contact_boxes_;  ///< per level of the batch: nonzeroBox() of the contact mask
  /// Per level of the batch: the masks gatherNearest() reads, as bytes where
  /// they are 0/1 (byteMask()), else the float masks themselves.
  struct GatherMasks {
    cv::Mat contact, collision;
  };
  std::vector<GatherMasks> gather_masks_;
  /// Per padded cell, the 0/1 masks of the batch's levels as bits: bit
  /// `level` the contact mask, bit kCollisionBit + `level` the collision
  /// mask, where that mask is 0/1 (packed_contact_, packed_collision_), the
  /// cells in the masks' row-major order. Each angle gathers it once (gatherWords()) instead of
  /// every level's masks one by one: the same 0/1 values, one random read per
  /// node instead of one per level and mask.
  std::vector<std::uint64_t> packed_;
  std::vector<bool> packed_contact_, packed_collision_;
  static constexpr int kCollisionBit = 32;

  /// Per level of the batch: the collision mask is 0/1, so its sums across
  /// and along are exact (collisionAcross()) and can be taken near contact only.
  std::vector<char> binary_collision_;  // char, not bool: written by parallel workers
};

}  // namespace

std::unique_ptr<ResponseEngine> makeExactEngine(const HandModel& hand, double resolution_m) {
  return std::make_unique<ExactEngine>(hand, resolution_m);
}

bool supportsBoxEngine(const HandModel& hand) { return boxHandOf(hand).has_value(); }

std::unique_ptr<ResponseEngine> makeBoxEngine(const HandModel& hand, double resolution_m) {
  std::optional<BoxHand> box = boxHandOf(hand);
  if (!box) {
    throw std::invalid_argument(
        "graspability::makeBoxEngine: the box-sum engine needs two facing fingers that are "
        "rectangles (a parallel hand); this " +
        hand.typeName() + " hand is not (use the FFT engine, method exact-fft)");
  }
  return std::make_unique<BoxEngine>(hand, resolution_m, std::move(*box));
}

bool isExactEngine(const ResponseEngine& engine) {
  return dynamic_cast<const TemplateEngine*>(&engine) != nullptr;
}

}  // namespace graspability
