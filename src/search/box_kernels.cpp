/// @file search/box_kernels.cpp
/// @brief The SIMD kernels of the exact engines (box_kernels.h documents
///        each): every function here is compiled as SIMD clones; nothing
///        else of the engines is.

#include "search/box_kernels.h"

#include "detail/simd.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <tuple>
#include <utility>
#include <vector>

namespace graspability::detail {
namespace {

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

}  // namespace

GRASPABILITY_SIMD_CLONES void correlateRuns(const cv::Mat& in, const cv::Mat& h, cv::Size size,
                                            cv::Mat& out,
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
      const float w0 = static_cast<float>(singles[k].w), w1 = static_cast<float>(singles[k + 1].w),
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
      return prefix.data() + static_cast<std::size_t>(i + run.u) * static_cast<std::size_t>(stride);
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

void gatherNearest(const cv::Mat& src, const std::vector<int>& index, int k0, int k1,
                   const std::vector<int>& begin, const std::vector<int>& end, int c0, int c1,
                   cv::Mat& dst) {
  if (src.type() == CV_8U) {
    gatherNearestFrom(src.ptr<unsigned char>(), index, k0, k1, begin, end, c0, c1, dst);
  } else {
    gatherNearestFrom(src.ptr<float>(), index, k0, k1, begin, end, c0, c1, dst);
  }
}

GRASPABILITY_SIMD_CLONES void orBit(const unsigned char* mask, std::size_t n, int bit,
                                    std::uint64_t* words) {
  for (std::size_t i = 0; i < n; ++i) words[i] |= static_cast<std::uint64_t>(mask[i]) << bit;
}

GRASPABILITY_SIMD_CLONES void gatherWords(const std::uint64_t* words, const int* index, int l0,
                                          int l1, std::uint32_t* lo, std::uint32_t* hi) {
  for (int l = l0; l < l1; ++l) {
    const int i = index[l];
    const std::uint64_t w = i >= 0 ? words[i] : 0u;
    lo[l] = static_cast<std::uint32_t>(w);
    hi[l] = static_cast<std::uint32_t>(w >> 32);
  }
}

GRASPABILITY_SIMD_CLONES void extractBit(const std::uint32_t* words, int l0, int l1, int bit,
                                         float* out) {
  for (int l = l0; l < l1; ++l) out[l] = static_cast<float>((words[l] >> bit) & 1u);
}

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

GRASPABILITY_SIMD_CLONES void TurnedLookup::build(const cv::Matx23d& a, int rows, int cols,
                                                  int n_rows, int n_cols) {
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

void TurnedLookup::sample(const cv::Mat& ft, const cv::Mat& fc, cv::Mat& t, cv::Mat& c) const {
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

GRASPABILITY_SIMD_CLONES bool isBinary(const cv::Mat& m) {
  const float* p = m.ptr<float>();
  const std::size_t n = m.total();
  int other = 0;
  for (std::size_t i = 0; i < n; ++i) other |= static_cast<int>(p[i] != 0.0f && p[i] != 1.0f);
  return other == 0;
}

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

GRASPABILITY_SIMD_CLONES void boxSums(const float* row, const float* prefix, int n_cells,
                                      int n_begin, int n_end, double lo, double hi, bool accumulate,
                                      float* out) {
  const BoxEdges e(lo, hi);
  const float f_lo = static_cast<float>(e.f_lo), f_hi = static_cast<float>(e.f_hi);
  boxSumsOver(row, prefix, n_cells, n_begin, n_end, e, accumulate, out,
              [=](const float* p_hi, const float* r_hi, const float* p_lo, const float* r_lo,
                  int n) { return (p_hi[n] + f_hi * r_hi[n]) - (p_lo[n] + f_lo * r_lo[n]); });
}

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

GRASPABILITY_SIMD_CLONES void acrossSums(const cv::Mat& turned, int g0, int g1, int f0, int f1,
                                         int c0, int c1, double lo, double hi, cv::Mat& run,
                                         cv::Mat& out) {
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

GRASPABILITY_SIMD_CLONES void collisionAcross(const cv::Mat& turned, int g0, int g1, int f0, int f1,
                                              int c0, int c1, double lo, double hi, double unit,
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

GRASPABILITY_SIMD_CLONES void flagAtLeast(const float* v, int l0, int l1, float bar,
                                          unsigned char* flags) {
  for (int l = l0; l < l1; ++l) flags[l] = v[l] >= bar ? 1 : 0;
}

GRASPABILITY_SIMD_CLONES void orFlagAtMost(const float* v, int l0, int l1, float tolerance,
                                           unsigned char* flags) {
  for (int l = l0; l < l1; ++l) flags[l] |= v[l] <= tolerance ? 2 : 0;
}

GRASPABILITY_SIMD_CLONES int orQuads(const unsigned char* up, const unsigned char* down, int l0,
                                     int l1, unsigned char* q) {
  int in_row = 0;
  for (int l = l0; l < l1; ++l) {
    q[l] = static_cast<unsigned char>(up[l] | up[l + 1] | down[l] | down[l + 1]);
    in_row += q[l] & 1;
  }
  return in_row;
}

}  // namespace graspability::detail
