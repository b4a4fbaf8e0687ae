#pragma once
/// @file search/box_engine.h
/// @brief Private: the box-sum exact engine (makeBoxEngine(),
///        search/exact_engine.h), declared for its two files:
///        box_engine.cpp (the level batch; per angle the turned grid, the
///        masks turned onto it and their sums; T and C) and box_graspable.cpp
///        (B near contact: graspableMap() and the spans it works on). Its
///        loops over rows of nodes are box_kernels.h's.

#include <graspability/hand/hand_model.h>
#include "search/level_masks.h"
#include "search/response_engine.h"

#include "search/box_kernels.h"
#include "search/template_engine.h"

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

namespace graspability::detail {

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

/// Whether a and b are equal up to 1e-9 relative (and absolute below 1).
bool nearlySame(double a, double b);

/// The BoxHand of `hand`, if its regions are rectangles in one frame: two
/// fingers at directions φ and φ + π, each an axis-aligned rectangle in its
/// frame that stays outside the gap (x >= 0), with equal contact breadths.
std::optional<BoxHand> boxHandOf(const HandModel& hand);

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
  BoxEngine(const HandModel& hand, double resolution_m, BoxHand box);

  int batchSize() const override { return 64; }
  void setLevels(const std::vector<LevelMasks>& levels) override;
  void responses(
      const HandState& state,
      const std::function<void(int, const cv::Mat&, const cv::Mat&)>& sink) const override;
  void responsesBatch(
      const HandState* states, int count,
      const std::function<void(int, int, const cv::Mat&, const cv::Mat&)>& sink) const override;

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
      const std::function<void(int, int, const GraspableMap&)>& sink) const override;

 private:
  /// Per level the masks and their 0/1 byte copies only (10 bytes per padded
  /// cell; the FFT engine keeps their spectra too, 16), and per batch their
  /// bits (8 bytes per padded cell, packed_; work_budget.cpp). The turned
  /// grid of each angle is built, and the packed masks gathered to it, once
  /// per batch: up to 32 levels (kCollisionBit), while their masks take at
  /// most 64 MB (EngineTraits::level_batch_by_memory, detail::boxLevelBatch()).
  static EngineTraits boxTraits();

  /// Where angleGroup() delivers: T and C maps (`responses`), or B (`graspable`).
  struct Output {
    const std::function<void(int, int, const cv::Mat&, const cv::Mat&)>* responses;
    const float* contact_bars;
    float collision_tolerance;
    const std::function<void(int, int, const GraspableMap&)>* graspable;
  };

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
    void build(const TurnedLookup& lookup, int n_rows, int n_cols, int reach);
  };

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

  /// The geometry of one angle's turned grid (turnGrid()).
  struct TurnedGrid {
    double inv_res = 0;          ///< cells per metre
    int pad = 0;                 ///< padPx()
    int rows = 0, cols = 0;      ///< the map's
    int n_rows = 0, n_cols = 0;  ///< the turned grid's
    double ux = 1, uy = 0;       ///< ξ axis in (col, row) pixel units
    double xi0 = 0, eta0 = 0;    ///< node (0, 0) at ξ = ξ0, η = η0
    double half_b = 0;           ///< half the contact breadth, cells
  };
  /// The collision side's reach from a node (collisionReach()).
  struct CollisionReach {
    int l = 0, k = 0;  ///< along ξ and across η, cells
    double unit = 0;   ///< collisionUnit() of the grid and the fingers' rows
  };
  /// One map cell's T, and C where B can be 1: the visit of graspableMap()'s
  /// cell searches (box_graspable.cpp).
  struct CellVisit;

  // box_engine.cpp: the batch, the turned grid and its sums.
  void takeLevels(const std::vector<LevelMasks>& levels);
  void forEachAngle(const HandState* states, int count, const Output& output) const;
  void angleGroup(const HandState* states, const int* members, int n_members,
                  const Output& output) const;
  TurnedGrid turnGrid(Scratch& s, double angle_rad) const;
  CollisionReach collisionReach(double half_d_max, const TurnedGrid& g) const;
  void noContact(const int* members, int n_members, std::size_t level, const TurnedGrid& g,
                 const Output& output) const;
  bool turnLevel(Scratch& s, std::size_t level, const TurnedGrid& g, bool near_contact,
                 double half_d_max, const CollisionReach& reach) const;
  void fingerSums(Scratch& s, bool near_collision, const CollisionReach& reach,
                  const TurnedGrid& g) const;
  void deliverStates(Scratch& s, const HandState* states, const int* members, int n_members,
                     std::size_t level, const TurnedGrid& g, const Output& output) const;

  /// Sum over η ∈ [node + lo, node + hi] of `turned` (cells), for the nodes
  /// of the region's F rows (turned is 0 outside its rows' ranges).
  static void acrossSums(const cv::Mat& turned, const Region& region, double lo, double hi,
                         cv::Mat& run, cv::Mat& out);

  /// The unit collisionAcross() snaps to: the finest power of two, at most
  /// 2^-24 cell, for which a prefix along a row of `n_cols` nodes of sums
  /// across at most `across_rows` mask rows stays exact in double (below
  /// 2^52 units). The edges move by at most half of it: 2^-25 cell while
  /// (n_cols + 1) · (across_rows + 2) ≤ 2^28, e.g. rows of a million nodes and
  /// rectangles of 250 cells. 0 when no unit of at most one cell is exact
  /// (beyond 2^52 cells of sums: not on any map the limits allow); the sums
  /// are then not snapped, and graspableBatch() takes them on the whole grid.
  static double collisionUnit(int n_cols, int across_rows);

  /// Prefix sums along ξ of `in` on each F row's nodes [sum_begin, sum_end):
  /// out(k, l) = Σ_{sum_begin ≤ c < l} in(k, c) for l in [sum_begin, sum_end]
  /// (differences, all the box sums use, are those of the full prefix).
  template <typename Out = float, typename In = float>
  static void rowPrefix(const cv::Mat& in, const Region& region, cv::Mat& out) {
    rowPrefixSums<Out, In>(in, region.f_row0, region.f_row1, region.sum_begin, region.sum_end, out);
  }

  /// The calling thread's scratch. Not inlined, so that the compiler cannot
  /// specialise the functions taking it for the thread-local's address and
  /// recompute that address (__tls_get_addr) at each use.
  [[gnu::noinline]] static Scratch& threadScratch();

  /// gatherNearest() of one level's contact or collision mask into `dst`
  /// (rows [k0, k1), there the nodes [max(begin[k], c0), min(end[k], c1)); 0
  /// on the rest of [c0, c1)): from the packed masks gathered to the turned
  /// grid (each row's gathered span grown to the nodes asked for) where the
  /// mask is packed, else from the mask itself.
  void gatherLevelMask(Scratch& s, std::size_t level, bool collision, int k0, int k1,
                       const std::vector<int>& begin, const std::vector<int>& end, int c0, int c1,
                       cv::Mat& dst) const;

  // box_graspable.cpp: B near contact.

  /// Whether one of the eight quads at `q` is visited by graspableMap()'s
  /// node search: one with bit 0 (T at the bar), or once a cell's T reached
  /// the bar, one with both bits (3).
  static bool anyQuadToVisit(const unsigned char* q, bool any_contact);

  /// How far the node flags reach below the bar and above the tolerance.
  float flagSlack() const;

  /// The quads (top-left nodes l) of row k that can hold a node of rows k
  /// and k + 1 with bit 0: [first, second), from one before the rows' first
  /// such node to their last.
  static std::pair<int, int> quadSpan(const Scratch& s, int k);

  /// B of one state on one level from its F_t (s.f_begin/f_end) and the
  /// per-finger sums; computes F_c where B needs it (graspableBatch()).
  void graspableMap(Scratch& s, int rows, int cols, double half_d, float bar, float tol,
                    GraspableMap& out) const;
  /// graspableMap()'s contact flags: bit 0 of s.flags where F_t >= t_flag
  /// on each row's nodes [f_begin, f_end), and per row the span [t_lo, t_hi)
  /// of those nodes. Whether there are any.
  static bool flagContactNodes(Scratch& s, float t_flag);
  /// Its collision flags: F_c (collisionRow()) on the nodes within one row
  /// and one node of a node with bit 0, and there bit 1 where F_c <= c_flag.
  void flagCollisionNodes(Scratch& s, double half_d, float c_flag) const;
  /// Per cell's top-left node the flags of its four nodes, or-ed, in s.quad
  /// (only for quads that can hold bit 0: the others are 0, and without bit
  /// 0 a quad is never read further). Returns the count of quads with bit 0.
  static std::size_t formQuads(Scratch& s);
  /// The cells whose top-left node is one of few flagged nodes, found from
  /// the nodes (they lie in the map-frame image of its unit square), not by
  /// a pass over every cell.
  static void cellsFromNodes(const Scratch& s, int rows, int cols, CellVisit& visit);
  /// The cells of s.t_cells, one by one (`off_grid_*`: T at the bar, and B,
  /// of the cells off the turned grid, whose T and C are 0).
  static void cellsByPass(const Scratch& s, int cols, bool off_grid_contact,
                          bool off_grid_graspable, CellVisit& visit);
  /// out.box and out.b from the graspable cells s.cells (not empty).
  static void boxOfCells(Scratch& s, int rows, int cols, GraspableMap& out);

  /// F_c of one turned row on the nodes [l0, l1): the sum of the fingers' rectangles.
  void collisionRow(Scratch& s, int k, int l0, int l1, double half_d, double inv_res) const;

  /// Where graspableMap() can take F_c (collisionRow()): within one row and
  /// one node of the nodes [f_begin, f_end) on which F_t can reach the bar
  /// (contactSpans()). Per such F row the prefix along on [begin, end): those
  /// nodes plus the fingers' reach `reach_l` along (within the region's
  /// sums); the nodes of all of them (box.c0, box.c1); and the mask rows of
  /// their sums across, `reach_k` beyond the F rows. The sums there are the
  /// full grid's (collisionAcross(), boxSumsAnchorFree()).
  void collisionSpans(Scratch& s, int reach_l, int reach_k) const;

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
                    int pad, int rows, int cols, double reach_l, double reach_k) const;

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

}  // namespace graspability::detail
