#pragma once
/// @file search/box_kernels.h
/// @brief Private: the hot loops of the exact engines, defined in
///        box_kernels.cpp, the one file whose functions are compiled as SIMD
///        clones (GRASPABILITY_SIMD_CLONES, detail/simd.h: a baseline and an
///        AVX2 copy of each, one chosen at load time, both making the same
///        IEEE operations in the same order; the attribute is on the
///        definitions only, so that callers in other files call the one
///        dispatching symbol): the box sums, gathers and
///        node flags of the box-sum engine (box_engine.cpp,
///        box_graspable.cpp) and the run sums of the exact windows
///        (template_engine.cpp). Also the small types and templates they
///        share: the row prefix sums, a box's edges on a grid, the turned
///        grid's lookups.

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

namespace graspability::detail {

/// Added before truncating to int so that truncation is floor() (masks and
/// turned grids are far smaller than this many cells; std::floor is a call
/// without SSE4.1).
constexpr int kFloorOffset = 1 << 20;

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
/// (correlateRuns()) take theirs here.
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
  void build(const cv::Matx23d& a, int rows, int cols, int n_rows, int n_cols);

  /// The bilinear sample of f (rows `step` floats apart) at the cell whose
  /// top-left node is f + n and whose weights are u, v. The one formula of
  /// sample() and of the box engine's graspableBatch(), so both give the same floats.
  static float bilinear(const float* f, int step, float u, float v) {
    const float top = f[0] + u * (f[1] - f[0]), bot = f[step] + u * (f[step + 1] - f[step]);
    return top + v * (bot - top);
  }

  /// t, c (rows × cols) = bilinear samples of ft, fc (continuous n_rows × n_cols).
  void sample(const cv::Mat& ft, const cv::Mat& fc, cv::Mat& t, cv::Mat& c) const;
};

// The kernels (box_kernels.cpp).

/// out(i, j) = Σ_{u, v} h(u, v) · in(i + u, j + v) for out of `size` (in is
/// size + h's extent − 1): each maximal run of equal values of a row of h
/// (two cells or more) as its value times a difference of row prefix sums
/// of `in` (in double: exact for 0/1 masks), the other cells of h (the
/// regions' rims) one by one in float. With `spans`, row i of `out` is
/// computed on the columns [spans[i].first, spans[i].second) only (the rest
/// is left unset); each cell's sum is the same either way.
void correlateRuns(const cv::Mat& in, const cv::Mat& h, cv::Size size, cv::Mat& out,
                   const std::vector<std::pair<int, int>>* spans);

/// The nearest-cell lookups of a turned grid: index(k, l) = r·cols + c of the
/// src_rows × src_cols image cell containing the point A·(l, k, 1) (pixel
/// (c, r) spans [c − ½, c + ½] × [r − ½, r + ½]), −1 outside it, for the rows
/// k in [k0, k1) and there the nodes [begin[k], end[k]) only. Built once per
/// angle; every level's masks are then gathered through it (gatherNearest()).
void nearestIndex(const cv::Matx23d& a, int src_rows, int src_cols, int k0, int k1,
                  const std::vector<int>& begin, const std::vector<int>& end, int n_cols,
                  std::vector<int>& index);

/// dst_t(k, l), dst_c(k, l) = src_t, src_c (continuous, of nearestIndex()'s
/// size) at the cell index(k, l), 0 outside them, on the rows [k0, k1) and
/// there the nodes [begin[k], end[k]) (0 elsewhere in the row).
void gatherNearest(const cv::Mat& src_t, const cv::Mat& src_c, const std::vector<int>& index,
                   int k0, int k1, const std::vector<int>& begin, const std::vector<int>& end,
                   cv::Mat& dst_t, cv::Mat& dst_c);

/// dst(k, l) = src at the cell index(k, l) (0 outside it) on the rows
/// [k0, k1) and there the nodes [max(begin[k], c0), min(end[k], c1)); 0 on
/// the rest of [c0, c1). `src` is a mask as CV_32F, or as CV_8U when it is
/// 0/1 (byteMask(): the same floats out, from a quarter of the memory).
void gatherNearest(const cv::Mat& src, const std::vector<int>& index, int k0, int k1,
                   const std::vector<int>& begin, const std::vector<int>& end, int c0, int c1,
                   cv::Mat& dst);

/// words |= mask << bit over `n` cells: one level's 0/1 byte mask into its
/// bit of the packed masks (BoxEngine::setLevels()).
void orBit(const unsigned char* mask, std::size_t n, int bit, std::uint64_t* words);

/// The words at the cells index(k, l) (0 outside it) on row k's nodes
/// [l0, l1), their low halves to lo and their high halves to hi: the packed
/// masks of every level of the batch in one gather (a 32-bit half per side,
/// so that extractBit() reads contiguous 32-bit words).
void gatherWords(const std::uint64_t* words, const int* index, int l0, int l1, std::uint32_t* lo,
                 std::uint32_t* hi);

/// out[l] = bit `bit` of words[l] as 0.0f / 1.0f on [l0, l1).
void extractBit(const std::uint32_t* words, int l0, int l1, int bit, float* out);

/// `mask` (CV_32F, continuous) as CV_8U when every value is exactly +0 or 1
/// (bit for bit: a −0 keeps the float mask), else an empty matrix. Blocks of
/// values are tested without branches (vectorised), and a mask that is not
/// 0/1 is given up on at the end of its first block that shows it.
cv::Mat byteMask(const cv::Mat& mask);

/// Whether every value of `m` (continuous CV_32F) is 0 or 1.
bool isBinary(const cv::Mat& m);

/// nonzeroBox() of a 0/1 byte mask (byteMask() of the float mask): the same
/// box, each row's first and last 1 found by memchr and lastOne().
cv::Rect nonzeroBoxOfBytes(const cv::Mat& m);

/// A sum of a piecewise-constant row over [n + lo, n + hi] for the nodes n in
/// [n_begin, n_end): `row` has N cells (cell n spans [n − ½, n + ½]);
/// `prefix` its N + 1 sums (prefix[m] = Σ_{k<m} row[k]); out[n] = ∫ (or += ∫
/// when `accumulate`). Nodes whose bounds leave [0, N] are left alone (the
/// caller's margins keep them unused).
void boxSums(const float* row, const float* prefix, int n_cells, int n_begin, int n_end, double lo,
             double hi, bool accumulate, float* out);

/// boxSums() for the collision side, whose rows and prefixes are exact in
/// double (collisionAcross()): out[n] = (prefix[n + q_hi] −
/// prefix[n + q_lo]) + (f_hi · row[n + q_hi] − f_lo · row[n + q_lo]). The
/// prefix difference is exact, so the sum does not depend on the column the
/// prefix starts at: a prefix over part of a row gives the full row's sums.
void boxSumsAnchorFree(const double* row, const double* prefix, int n_cells, int n_begin, int n_end,
                       double lo, double hi, bool accumulate, float* out);

/// Sum over η ∈ [node + lo, node + hi] of `turned` (cells) from the mask
/// rows [g0, g1) (the prefix starts at g0) for the
/// F rows [f0, f1) and the columns [c0, c1) only.
///
/// The column prefix P (P(g0) = 0, P(r + 1) = P(r) + g(r)) is not stored
/// for the whole grid: two running rows, `run` (2 × cols), follow P(r +
/// q_lo) and P(r + q_hi) down the F rows, each made by the same additions
/// in the same order as the full prefix, so the sums are the same bit for
/// bit, with a fraction of the memory traffic.
void acrossSums(const cv::Mat& turned, int g0, int g1, int f0, int f1, int c0, int c1, double lo,
                double hi, cv::Mat& run, cv::Mat& out);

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
void collisionAcross(const cv::Mat& turned, int g0, int g1, int f0, int f1, int c0, int c1,
                     double lo, double hi, double unit, const std::vector<int>& begin,
                     const std::vector<int>& end, cv::Mat& window, cv::Mat& out, cv::Mat& prefix);

/// flags[l] = 1 where v[l] >= bar, else 0, for l in [l0, l1): the contact
/// flags of the box engine's graspableMap().
void flagAtLeast(const float* v, int l0, int l1, float bar, unsigned char* flags);

/// flags[l] |= 2 where v[l] <= tolerance, for l in [l0, l1): the collision
/// flags of graspableMap().
void orFlagAtMost(const float* v, int l0, int l1, float tolerance, unsigned char* flags);

/// q[l] = up[l] | up[l + 1] | down[l] | down[l + 1] for l in [l0, l1): the
/// flags of the 2 × 2 nodes from node l of a row (`up`) and the next
/// (`down`), or-ed. Returns how many of them hold bit 0.
int orQuads(const unsigned char* up, const unsigned char* down, int l0, int l1, unsigned char* q);

}  // namespace graspability::detail
