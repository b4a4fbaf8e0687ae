/// @file search/box_graspable.cpp
/// @brief The box-sum engine's B near contact (box_engine.h):
///        graspableMap() flags the turned grid's nodes where T can reach the
///        bar and C stay within the tolerance, and turns T and C back onto
///        the map only on the cells those flags allow; and the spans near
///        the contact cells that the angle's sums are taken on
///        (contactSpans(), collisionSpans()).

#include "search/box_engine.h"

#include "search/box_kernels.h"
#include "search/scoring.h"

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

bool BoxEngine::anyQuadToVisit(const unsigned char* q, bool any_contact) {
  constexpr std::uint64_t kOnes = 0x0101010101010101ull, kHigh = 0x8080808080808080ull;
  std::uint64_t w;
  std::memcpy(&w, q, sizeof w);
  if (!any_contact) return (w & kOnes) != 0;
  const std::uint64_t x = w ^ (3 * kOnes);  // a byte of 3 becomes 0
  return ((x - kOnes) & ~x & kHigh) != 0;   // some byte is 0
}

float BoxEngine::flagSlack() const {
  return 8.0f * std::numeric_limits<float>::epsilon() * static_cast<float>(bank_.size_px()) *
         static_cast<float>(bank_.size_px());
}

std::pair<int, int> BoxEngine::quadSpan(const Scratch& s, int k) {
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

/// One map cell's T, and C where its four nodes allow B = 1 (`f`, its
/// quad's flags, is 3): the graspable cells go to `cells`.
struct BoxEngine::CellVisit {
  const float* pt;  ///< F_t
  const float* pc;  ///< F_c
  int step;         ///< nodes per row
  const TurnedLookup& lk;
  float bar, tol;
  std::vector<int>& cells;
  bool any_contact = false;  ///< some visited cell's T reached the bar

  /// Map cell `at` (row-major), whose top-left node is `n`.
  void operator()(std::size_t at, int n, int f) {
    const float t = TurnedLookup::bilinear(pt + n, step, lk.wl[at], lk.wk[at]);
    any_contact |= t >= bar;
    if (f == 3 && detail::graspableCell(
                      t, TurnedLookup::bilinear(pc + n, step, lk.wl[at], lk.wk[at]), bar, tol))
      cells.push_back(static_cast<int>(at));
  }
};

void BoxEngine::graspableMap(Scratch& s, int rows, int cols, double half_d, float bar, float tol,
                             GraspableMap& out) const {
  // The flags allow for the float rounding of the bilinear formula (a
  // sample can leave its nodes' range by a few ulp of their magnitude, at
  // most the template's area): a node flagged needlessly costs one more
  // sample, and B itself is decided on the samples.
  const float slack = flagSlack();
  const float t_flag = bar - slack, c_flag = tol + slack;
  const bool any_t = flagContactNodes(s, t_flag);
  out.size = cv::Size(cols, rows);
  out.box = cv::Rect();
  out.b = cv::Mat();
  out.any_contact = false;
  // Cells off the turned grid have T = C = 0 (TurnedLookup::sample()).
  const bool off_grid_contact = 0.0f >= bar;
  const bool off_grid_graspable = detail::graspableCell(0.0f, 0.0f, bar, tol);
  if (!any_t && !off_grid_contact) return;  // T < bar on every node, so on every cell
  flagCollisionNodes(s, half_d, c_flag);
  const std::size_t touching = formQuads(s);
  // The map cells: bilinear T and C where the four nodes allow B = 1.
  s.cells.clear();
  CellVisit visit{s.f_t.ptr<float>(), s.f_c.ptr<float>(), s.f_t.cols, s.lookup, bar, tol, s.cells};
  // Few such nodes: the cells are found from the nodes, not by a pass over
  // every cell. kNodeCost: one node's search relative to the dense pass's
  // cost per cell (callgrind, default detect on the PhoXi depth_0 without
  // refinement, engine instructions: 8.04 G at 12, 7.77 G at 6, 6.76 G at 3,
  // 5.86 G at 2 and at 1).
  constexpr std::size_t kNodeCost = 2;
  if (!off_grid_contact && touching * kNodeCost < static_cast<std::size_t>(s.t_cells.area())) {
    cellsFromNodes(s, rows, cols, visit);
  } else {
    cellsByPass(s, cols, off_grid_contact, off_grid_graspable, visit);
  }
  out.any_contact = visit.any_contact;
  if (s.cells.empty()) return;
  boxOfCells(s, rows, cols, out);
}

bool BoxEngine::flagContactNodes(Scratch& s, float t_flag) {
  const Region& rg = s.region;
  const int n_rows = s.f_t.rows, n_cols = s.f_t.cols;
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
    flagAtLeast(s.f_t.ptr<float>(k), l0, l1, t_flag, fl);
    const void* found = std::memchr(fl + l0, 1, static_cast<std::size_t>(l1 - l0));
    if (!found) continue;
    const auto* first = static_cast<const unsigned char*>(found);
    const auto* last = lastOne(first, fl + l1);
    s.t_lo[static_cast<std::size_t>(k)] = static_cast<int>(first - fl);
    s.t_hi[static_cast<std::size_t>(k)] = static_cast<int>(last + 1 - fl);
    any_t = true;
  }
  return any_t;
}

void BoxEngine::flagCollisionNodes(Scratch& s, double half_d, float c_flag) const {
  const double inv_res = 1.0 / bank_.resolution_m();
  const Region& rg = s.region;
  const int n_cols = s.f_t.cols;
  // All four nodes of every cell that has one node with T at the bar.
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
    unsigned char* fl = s.flags.ptr<unsigned char>(k);
    s.flag_spans.mark(k, lo, hi);
    orFlagAtMost(s.f_c.ptr<float>(k), lo, hi, c_flag, fl);
  }
}

std::size_t BoxEngine::formQuads(Scratch& s) {
  const Region& rg = s.region;
  s.quad_spans.clear(s.quad, s.f_t.rows, s.f_t.cols);
  std::size_t touching = 0;
  for (int k = rg.f_row0; k + 1 < rg.f_row1; ++k) {
    const unsigned char* up = s.flags.ptr<unsigned char>(k);
    const unsigned char* down = s.flags.ptr<unsigned char>(k + 1);
    unsigned char* q = s.quad.ptr<unsigned char>(k);
    const auto [lo, hi] = quadSpan(s, k);
    if (lo < hi) s.quad_spans.mark(k, lo, hi);
    touching += static_cast<std::size_t>(orQuads(up, down, lo, hi, q));
  }
  return touching;
}

void BoxEngine::cellsFromNodes(const Scratch& s, int rows, int cols, CellVisit& visit) {
  const Region& rg = s.region;
  const int n_cols = s.f_t.cols;
  const TurnedLookup& lk = s.lookup;
  const Scratch::Inverse& inv = s.inverse;
  for (int k = rg.f_row0; k + 1 < rg.f_row1; ++k) {
    const auto [lo, hi] = quadSpan(s, k);
    const unsigned char* q = s.quad.ptr<unsigned char>(k);
    for (int l = lo; l < hi; ++l) {
      // Eight quads at once past those none of which is visited below.
      if (((l - lo) & 7) == 0 && hi - l >= 8 && !anyQuadToVisit(q + l, visit.any_contact)) {
        l += 7;
        continue;
      }
      const int f = q[l];
      if (!(f & 1) || (visit.any_contact && f != 3)) continue;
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
}

void BoxEngine::cellsByPass(const Scratch& s, int cols, bool off_grid_contact,
                            bool off_grid_graspable, CellVisit& visit) {
  const unsigned char* fl = s.quad.ptr<unsigned char>();
  const TurnedLookup& lk = s.lookup;
  // The cells whose T may reach the bar (all of them unless contactSpans() ran).
  const cv::Rect& tc = s.t_cells;
  for (int i = tc.y; i < tc.y + tc.height; ++i) {
    for (int j = tc.x; j < tc.x + tc.width; ++j) {
      const std::size_t at = static_cast<std::size_t>(i) * static_cast<std::size_t>(cols) +
                             static_cast<std::size_t>(j);
      const int n = lk.node[at];
      if (n < 0) {
        visit.any_contact |= off_grid_contact;
        if (off_grid_graspable) visit.cells.push_back(static_cast<int>(at));
        continue;
      }
      const int f = fl[n];
      if (!(f & 1) || (visit.any_contact && f != 3)) continue;
      visit(at, n, f);
    }
  }
}

void BoxEngine::boxOfCells(Scratch& s, int rows, int cols, GraspableMap& out) {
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

void BoxEngine::collisionRow(Scratch& s, int k, int l0, int l1, double half_d,
                             double inv_res) const {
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

void BoxEngine::collisionSpans(Scratch& s, int reach_l, int reach_k) const {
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

void BoxEngine::contactSpans(Scratch& s, const cv::Rect& box, double ux, double uy, double xi0,
                             double eta0, int pad, int rows, int cols, double reach_l,
                             double reach_k) const {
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

}  // namespace graspability::detail
