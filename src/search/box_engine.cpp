/// @file search/box_engine.cpp
/// @brief The box-sum exact engine (box_engine.h; makeBoxEngine(),
///        supportsBoxEngine(), search/exact_engine.h): its hands (boxHandOf()),
///        its level batch, and per angle the turned grid, the masks turned
///        onto it and their sums, and T and C (or B, box_graspable.cpp) of
///        each of the angle's states.

#include "search/box_engine.h"

#include "search/exact_engine.h"

#include "detail/thread_pool.h"
#include "search/box_kernels.h"
#include "search/engine_checks.h"
#include "search/scoring.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace graspability {
namespace detail {

bool nearlySame(double a, double b) {
  return std::abs(a - b) <= 1e-9 * std::max({1.0, std::abs(a), std::abs(b)});
}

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

BoxEngine::BoxEngine(const HandModel& hand, double resolution_m, BoxHand box)
    : TemplateEngine(TemplateBank(hand, resolution_m), boxTraits()), box_(std::move(box)) {}

EngineTraits BoxEngine::boxTraits() {
  EngineTraits t;
  t.name = "exact-box";
  t.level_batch = kCollisionBit;  // at most the bits of a side of packed_
  t.level_batch_by_memory = true;
  t.groups_states_by_angle = true;
  return t;
}

void BoxEngine::setLevels(const std::vector<LevelMasks>& levels) {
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

void BoxEngine::takeLevels(const std::vector<LevelMasks>& levels) {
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

void BoxEngine::responses(
    const HandState& state,
    const std::function<void(int, const cv::Mat&, const cv::Mat&)>& sink) const {
  responsesBatch(&state, 1,
                 [&](int, int level, const cv::Mat& t, const cv::Mat& c) { sink(level, t, c); });
}

void BoxEngine::responsesBatch(
    const HandState* states, int count,
    const std::function<void(int, int, const cv::Mat&, const cv::Mat&)>& sink) const {
  forEachAngle(states, count, Output{&sink, nullptr, 0.0f, nullptr});
}

void BoxEngine::graspableBatch(
    const HandState* states, int count, const float* contact_bars, float collision_tolerance,
    const std::function<void(int, int, const GraspableMap&)>& sink) const {
  forEachAngle(states, count, Output{nullptr, contact_bars, collision_tolerance, &sink});
}

void BoxEngine::forEachAngle(const HandState* states, int count, const Output& output) const {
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

void BoxEngine::Region::build(const TurnedLookup& lookup, int n_rows, int n_cols, int reach) {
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

void BoxEngine::acrossSums(const cv::Mat& turned, const Region& region, double lo, double hi,
                           cv::Mat& run, cv::Mat& out) {
  detail::acrossSums(turned, region.g_row0, region.g_row1, region.f_row0, region.f_row1, 0,
                     turned.cols, lo, hi, run, out);
}

double BoxEngine::collisionUnit(int n_cols, int across_rows) {
  const double bound = static_cast<double>(n_cols + 1) * static_cast<double>(across_rows + 2);
  const int bits = 52 - static_cast<int>(std::ceil(std::log2(bound)));
  if (bits < 0) return 0.0;
  return std::ldexp(1.0, -std::min(bits, 24));
}

[[gnu::noinline]] BoxEngine::Scratch& BoxEngine::threadScratch() {
  thread_local Scratch s;
  return s;
}

void BoxEngine::gatherLevelMask(Scratch& s, std::size_t level, bool collision, int k0, int k1,
                                const std::vector<int>& begin, const std::vector<int>& end, int c0,
                                int c1, cv::Mat& dst) const {
  const bool packed = collision ? packed_collision_[level] : packed_contact_[level];
  if (!packed) {
    const GatherMasks& src = gather_masks_[level];
    gatherNearest(collision ? src.collision : src.contact, s.mask_index, k0, k1, begin, end, c0, c1,
                  dst);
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

void BoxEngine::angleGroup(const HandState* states, const int* members, int n_members,
                           const Output& output) const {
  Scratch& s = threadScratch();
  const TurnedGrid g = turnGrid(s, states[members[0]].angle_rad);
  // With every contact bar above the flags' slack, only the nodes near a
  // level's contact cells can be flagged (contactSpans()); elsewhere F_t is
  // exactly 0 and B is 0.
  bool near_contact = output.graspable != nullptr;
  double half_d_max = 0;
  for (int j = 0; j < n_members; ++j) {
    const int i = members[j];
    half_d_max = std::max(half_d_max, 0.5 * states[i].opening_width_m * g.inv_res);
    if (near_contact && !(output.contact_bars[i] - flagSlack() > 0.0f)) near_contact = false;
  }
  const CollisionReach reach = collisionReach(half_d_max, g);
  for (std::size_t level = 0; level < masks_.size(); ++level) {
    if (near_contact && contact_boxes_[level].empty()) {
      noContact(members, n_members, level, g, output);
      continue;
    }
    const bool near_collision = turnLevel(s, level, g, near_contact, half_d_max, reach);
    fingerSums(s, near_collision, reach, g);
    deliverStates(s, states, members, n_members, level, g, output);
  }
}

/// The turned grid of one angle: node (k, l) at ξ = ξ0 + l, η = η0 + k,
/// covering the padded masks' corners plus a margin of the template radius
/// (lookups of nodes that the map samples stay inside it); its lookups
/// (s.lookup, s.inverse), region (s.region) and nearest mask cells
/// (s.mask_index), and the rows of the packed masks gathered to it.
BoxEngine::TurnedGrid BoxEngine::turnGrid(Scratch& s, double angle_rad) const {
  TurnedGrid g;
  g.inv_res = 1.0 / bank_.resolution_m();
  g.pad = padPx();
  const int pad = g.pad;
  const cv::Size padded = masks_.front().contact.size();
  g.rows = padded.height - bank_.size_px() + 1;
  g.cols = padded.width - bank_.size_px() + 1;
  const double a = angle_rad + box_.phi0_rad;
  const double ux = std::cos(a), uy = std::sin(a);  // ξ axis in (col, row) pixel units
  const double vx = -uy, vy = ux;                   // η axis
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
  g.half_b = box_.contact_half_breadth_m * g.inv_res;
  s.lookup.build(to_turned, g.rows, g.cols, n_rows, n_cols);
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
  g.n_rows = n_rows;
  g.n_cols = n_cols;
  g.ux = ux;
  g.uy = uy;
  g.xi0 = xi0;
  g.eta0 = eta0;
  return g;
}

/// The collision side's reach from a node: along ξ the fingers' outer
/// edges, across η their sides (cells, with a node to spare); and the rows
/// of a sum across, for collisionUnit().
BoxEngine::CollisionReach BoxEngine::collisionReach(double half_d_max, const TurnedGrid& g) const {
  const double inv_res = g.inv_res;
  double finger_l = 0, finger_k = 0, finger_rows = 0;
  for (const BoxHand::FingerBox& fb : box_.fingers) {
    finger_l = std::max({finger_l, std::abs(fb.x0) * inv_res, std::abs(fb.x1) * inv_res});
    finger_k = std::max({finger_k, std::abs(fb.y0) * inv_res, std::abs(fb.y1) * inv_res});
    finger_rows = std::max(finger_rows, (fb.y1 - fb.y0) * inv_res);
  }
  CollisionReach reach;
  reach.l = static_cast<int>(std::ceil(half_d_max + finger_l)) + 2;
  reach.k = static_cast<int>(std::ceil(finger_k)) + 2;
  reach.unit = collisionUnit(g.n_cols, static_cast<int>(std::ceil(finger_rows)) + 2);
  return reach;
}

/// B of every state on a level without a contact cell: T = 0 everywhere,
/// below every bar.
void BoxEngine::noContact(const int* members, int n_members, std::size_t level, const TurnedGrid& g,
                          const Output& output) const {
  thread_local GraspableMap none;
  none.size = cv::Size(g.cols, g.rows);
  none.box = cv::Rect();
  none.b = cv::Mat();
  none.any_contact = false;
  for (int j = 0; j < n_members; ++j)
    (*output.graspable)(members[j], static_cast<int>(level), none);
}

/// One level's masks on the turned grid and the contact side's sums: the
/// nodes F_t is computed on (near the level's contact cells with
/// `near_contact`, contactSpans(); else all the lookup's), the turned
/// collision mask (near contact too where its sums are exact,
/// collisionSpans(), so that they are the full grid's there) and contact
/// mask, the contact's sums across (s.across_t) and along (s.prefix_t).
/// Returns whether the collision side is taken near contact only.
bool BoxEngine::turnLevel(Scratch& s, std::size_t level, const TurnedGrid& g, bool near_contact,
                          double half_d_max, const CollisionReach& reach) const {
  const LevelMasks& m = masks_[level];
  const int n_rows = g.n_rows, n_cols = g.n_cols;
  const double half_b = g.half_b;
  if (near_contact) {
    contactSpans(s, contact_boxes_[level], g.ux, g.uy, g.xi0, g.eta0, g.pad, g.rows, g.cols,
                 half_d_max + 1.0, half_b + 1.0);
  } else {
    s.f_begin = s.lookup.row_begin;
    s.f_end = s.lookup.row_end;
    s.t_cells = cv::Rect(0, 0, g.cols, g.rows);
  }
  s.turned_t.create(n_rows, n_cols, CV_32F);
  s.turned_c.create(n_rows, n_cols, CV_32F);
  const Region& rg = s.region;
  // The collision side near contact too (collisionSpans()) when its sums
  // are exact, so that they are the full grid's there.
  const bool near_collision = near_contact && binary_collision_[level] && reach.unit > 0;
  const Scratch::Near& nc = s.near_c.box;
  if (near_collision) {
    collisionSpans(s, reach.l, reach.k);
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
      detail::acrossSums(s.turned_t, nr.g_row0, nr.g_row1, nr.f_row0, nr.f_row1, nr.c0, nr.c1,
                         -half_b, half_b, s.across_run, s.across_t);
      rowPrefixSums(s.across_t, nr.f_row0, nr.f_row1, s.p_begin, s.p_end, s.prefix_t);
    }
  } else {
    gatherNearest(m.contact, m.collision, s.mask_index, rg.g_row0, rg.g_row1, rg.g_begin, rg.g_end,
                  s.turned_t, s.turned_c);
    acrossSums(s.turned_t, rg, -half_b, half_b, s.across_run, s.across_t);
    rowPrefix(s.across_t, rg, s.prefix_t);
  }
  return near_collision;
}

/// The collision side's sums across and along per finger (s.across_c,
/// s.prefix_c; fingers of the same η range share them): on the whole
/// region, or near contact (s.near_c) with `near_collision`.
void BoxEngine::fingerSums(Scratch& s, bool near_collision, const CollisionReach& reach,
                           const TurnedGrid& g) const {
  const Region& rg = s.region;
  const Scratch::Near& nc = s.near_c.box;
  const double inv_res = g.inv_res;
  s.across_c.resize(box_.fingers.size());
  s.prefix_c.resize(box_.fingers.size());
  for (std::size_t f = 0; f < box_.fingers.size(); ++f) {
    const BoxHand::FingerBox& fb = box_.fingers[f];
    if (f > 0 && nearlySame(fb.y0, box_.fingers[0].y0) && nearlySame(fb.y1, box_.fingers[0].y1)) {
      s.across_c[f] = s.across_c[0];  // the same η range: shared
      s.prefix_c[f] = s.prefix_c[0];
      continue;
    }
    if (f > 0 && s.across_c[f].data == s.across_c[0].data) {  // shared at an earlier call
      s.across_c[f] = cv::Mat();
      s.prefix_c[f] = cv::Mat();
    }
    if (!near_collision) {
      collisionAcross(s.turned_c, rg.g_row0, rg.g_row1, rg.f_row0, rg.f_row1, 0, g.n_cols,
                      fb.y0 * inv_res, fb.y1 * inv_res, reach.unit, rg.sum_begin, rg.sum_end,
                      s.collision_window, s.across_c[f], s.prefix_c[f]);
    } else if (nc.f_row0 < nc.f_row1) {
      collisionAcross(s.turned_c, nc.g_row0, nc.g_row1, nc.f_row0, nc.f_row1, nc.c0, nc.c1,
                      fb.y0 * inv_res, fb.y1 * inv_res, reach.unit, s.near_c.begin, s.near_c.end,
                      s.collision_window, s.across_c[f], s.prefix_c[f]);
    }
  }
}

/// Per state of the angle on one level: F_t on the nodes [f_begin, f_end)
/// of each row, then T and C turned back onto the map (output.responses),
/// or B (graspableMap(), output.graspable).
void BoxEngine::deliverStates(Scratch& s, const HandState* states, const int* members,
                              int n_members, std::size_t level, const TurnedGrid& g,
                              const Output& output) const {
  const int n_rows = g.n_rows, n_cols = g.n_cols, rows = g.rows, cols = g.cols;
  const double inv_res = g.inv_res;
  for (int j = 0; j < n_members; ++j) {
    const int i = members[j];
    const double half_d = 0.5 * states[i].opening_width_m * inv_res;
    s.f_t.create(n_rows, n_cols, CV_32F);
    s.f_c.create(n_rows, n_cols, CV_32F);
    for (int k = s.region.f_row0; k < s.region.f_row1; ++k) {
      const int l0 = s.f_begin[static_cast<std::size_t>(k)];
      const int l1 = s.f_end[static_cast<std::size_t>(k)];
      if (l0 >= l1) continue;  // no map cell reads this row (or F_t is 0 on it)
      boxSums(s.across_t.ptr<float>(k), s.prefix_t.ptr<float>(k), n_cols, l0, l1, -half_d, half_d,
              false, s.f_t.ptr<float>(k));
      if (output.responses) collisionRow(s, k, l0, l1, half_d, inv_res);
    }
    if (output.responses) {
      s.t_map.create(rows, cols, CV_32F);
      s.c_map.create(rows, cols, CV_32F);
      s.lookup.sample(s.f_t, s.f_c, s.t_map, s.c_map);
      (*output.responses)(i, static_cast<int>(level), s.t_map, s.c_map);
    } else {
      thread_local GraspableMap gm;
      graspableMap(s, rows, cols, half_d, output.contact_bars[i], output.collision_tolerance, gm);
      (*output.graspable)(i, static_cast<int>(level), gm);
    }
  }
}

}  // namespace detail

bool supportsBoxEngine(const HandModel& hand) { return detail::boxHandOf(hand).has_value(); }

std::unique_ptr<ResponseEngine> makeBoxEngine(const HandModel& hand, double resolution_m) {
  std::optional<detail::BoxHand> box = detail::boxHandOf(hand);
  if (!box) {
    throw std::invalid_argument(
        "graspability::makeBoxEngine: the box-sum engine needs two facing fingers that are "
        "rectangles (a parallel hand); this " +
        hand.typeName() + " hand is not (use the FFT engine, method exact-fft)");
  }
  return std::make_unique<detail::BoxEngine>(hand, resolution_m, std::move(*box));
}

}  // namespace graspability
