#pragma once
/// @file hand/hand_model.h
/// @brief Metric hand models: parallel two-finger, three-finger and user-defined
///        polygon hands (Domae et al. 2014, "general grippers").
///
/// Frames and units. A hand lives in a 2D *hand frame* in the plane orthogonal
/// to the approach axis: x is the closing axis of finger 0 at angle 0, y the
/// finger-breadth axis; metres. A hand *state* (d, θ) opens the fingers to
/// width d and rotates the whole hand by θ (radians) about the approach axis,
/// counter-clockwise from +x towards +y. In a height map x maps to columns and
/// y to rows (rows grow downwards, like the camera image).

#include <Eigen/Core>

#include <string>
#include <algorithm>
#include <vector>

namespace graspability {

/// A simple polygon given by its vertices in order (either orientation), metres.
using Polygon2d = std::vector<Eigen::Vector2d>;

/// One state of a hand: opening width and rotation.
struct HandState {
  double opening_width_m = 0.0;  ///< distance between opposite contact faces (parallel) or
                                 ///< diameter of the contact circle (three-finger), metres
  double angle_rad = 0.0;        ///< rotation about the approach axis, radians
};

/// One finger of a hand.
///
/// The finger's own frame has its x axis along `direction_rad` (outwards, the way
/// the finger moves as the hand opens) and its origin on the finger's contact
/// (inner) face. At opening d the finger frame's origin sits at distance d/2
/// from the hand centre along `direction_rad`.
struct Finger {
  double direction_rad = 0.0;  ///< outward direction of motion in the hand frame, radians
  Polygon2d polygon_m;  ///< cross-section in the finger frame (x >= 0 is outside the gap), metres
  double contact_breadth_m = 0;  ///< length of the contact edge on x = 0, centred on y = 0, metres
};

/// The kinds of hands this module knows.
enum class HandType { Parallel, ThreeFinger, Polygon };

/// @brief A metric hand model. Immutable once built; cheap to copy.
///
/// The collision region H_c at a state is the union of the finger polygons;
/// the contact region H_t is the convex hull of the fingers' contact edges
/// (for a parallel hand: the d × breadth rectangle between the fingers; for a
/// three-finger hand: the hexagon their contact faces enclose).
class HandModel {
 public:
  /// Parallel two-finger hand, 180° symmetric. Fingers are rectangles
  /// `finger_width_m` (along the closing axis) × `finger_breadth_m` (across it),
  /// metres; the opening d ranges over [opening_min_m, opening_max_m], metres;
  /// `insertion_depth_m` is w, how far the fingertips go below the grasp
  /// level, metres.
  /// @throws std::invalid_argument naming the parameter when a value is not
  ///         finite, not positive, or when opening_min_m > opening_max_m.
  static HandModel parallel(double finger_width_m, double finger_breadth_m, double opening_min_m,
                            double opening_max_m, double insertion_depth_m);

  /// Three fingers 120° apart on a circle whose diameter is the opening; 120° symmetric.
  /// Each finger is a `finger_width_m` (radial) × `finger_breadth_m` (tangential)
  /// rectangle; all lengths in metres as for parallel().
  /// @throws std::invalid_argument as for parallel().
  static HandModel threeFinger(double finger_width_m, double finger_breadth_m, double opening_min_m,
                               double opening_max_m, double insertion_depth_m);

  /// User-defined hand from finger polygons (metres, finger frames; see
  /// Finger). `symmetry_period_rad` is the smallest rotation that maps the hand
  /// onto itself (2π if none), radians; it must divide 2π and the hand must
  /// map onto itself under it. Caps: at most 64 fingers, at most 1000
  /// vertices per polygon and 4096 in total (they bound the simplicity check
  /// and the template rendering).
  /// @throws std::invalid_argument naming the finger and the problem for an
  ///         empty finger list, more than 64 fingers, a polygon with fewer than
  ///         3 or more than 1000 vertices, more than 4096 in all, a non-simple polygon (crossing
  ///         edges), zero area, non-finite vertices or a vertex at x < 0, a
  ///         non-positive contact breadth, a bad symmetry period, or bad
  ///         ranges (as for parallel()).
  static HandModel polygon(std::vector<Finger> fingers, double opening_min_m, double opening_max_m,
                           double insertion_depth_m, double symmetry_period_rad);

  /// Loads a YAML hand file (see README "Hand files"). Keys carry their unit
  /// (`finger_width_mm`, `direction_deg`, ...). Unknown keys are refused (the
  /// message lists the valid ones), and so are duplicate keys (yaml-cpp alone
  /// would keep the first and silently drop the value edited last). The caps
  /// of polygon() apply (64 fingers, 1000 vertices per polygon, 4096 in all).
  /// The file must be a regular file of at most 1 MiB holding one YAML document.
  /// @throws std::runtime_error naming the file and the key for a missing file,
  ///         a directory, device or pipe, a file over 1 MiB, bad YAML, a second
  ///         YAML document, unknown type, a missing, unknown or duplicate key, or a
  ///         bad value (including every check of the constructors).
  static HandModel fromFile(const std::string& path);
  /// Same as fromFile() on YAML text; `source_name` is used in error messages.
  /// @throws std::runtime_error as fromFile().
  static HandModel fromYamlString(const std::string& yaml_text,
                                  const std::string& source_name = "<string>");
  /// YAML text that fromYamlString() reads back to an equal hand (units mm/deg).
  std::string toYamlString() const;

  /// Which constructor built the hand.
  HandType type() const { return type_; }
  /// "parallel", "three_finger" or "polygon".
  std::string typeName() const;
  /// The fingers, each in its own finger frame (metres; see Finger).
  const std::vector<Finger>& fingers() const { return fingers_; }
  double openingMin_m() const { return opening_min_m_; }  ///< smallest opening, m
  double openingMax_m() const { return opening_max_m_; }  ///< largest opening, m
  double insertionDepth_m() const {
    return insertion_depth_m_;
  }  ///< w: how far fingertips go below the level h, m
  /// Least depth of the fingers below the grasp level h that still grips,
  /// metres (0 < value <= w). Near a support surface the fingertips may stop
  /// short of w (they stop above the floor), down to this depth; parts lower
  /// than it cannot be grasped from the floor. Default min(w, 10 mm); hand-file
  /// key `min_grip_depth_mm`.
  double minGripDepth_m() const {
    return min_grip_depth_m_ > 0 ? min_grip_depth_m_
                                 : std::min(insertion_depth_m_, kDefaultMinGripDepth_m);
  }
  /// A copy with minGripDepth_m() = `depth_m` (metres, in (0, w]); 0 restores the default.
  /// @throws std::invalid_argument for a value outside (0, w] other than 0.
  HandModel withMinGripDepth(double depth_m) const;
  /// Default of minGripDepth_m() before clamping to w, metres.
  static constexpr double kDefaultMinGripDepth_m = 0.010;
  double symmetryPeriod_rad() const { return symmetry_period_rad_; }  ///< P: π, 2π/3, or user value
  /// Finger width (radial thickness) of a built-in hand; for polygon hands the
  /// largest radial extent of any finger polygon. Metres.
  double fingerWidth_m() const { return finger_width_m_; }
  /// Finger breadth of a built-in hand; for polygon hands the largest contact breadth. Metres.
  double fingerBreadth_m() const { return finger_breadth_m_; }

  /// Finger polygons in the hand frame at state `s` (translated by d/2 along
  /// each finger's direction, then rotated by θ). Metres.
  std::vector<Polygon2d> fingerPolygons(const HandState& s) const;
  /// Contact region H_t at state `s`: the convex hull of the contact edges
  /// (counter-clockwise). Metres.
  Polygon2d contactPolygon(const HandState& s) const;
  /// Centre of each finger's contact edge at state `s` (the finger positions of
  /// the paper's eq. 13). Metres, hand frame.
  std::vector<Eigen::Vector2d> fingertipPositions(const HandState& s) const;
  /// Radius of the smallest disc about the hand centre holding every finger
  /// polygon at the largest opening. Metres.
  double maxRadius_m() const;

  /// Compares type, ranges, symmetry, widths and every finger (direction,
  /// breadth, vertices in order). Numbers are equal when they agree to a
  /// relative 1e-12 (so a hand equals itself after a mm/deg YAML round trip,
  /// whose unit conversions may move a value by an ulp).
  bool operator==(const HandModel& other) const;
  /// Negation of operator==().
  bool operator!=(const HandModel& other) const { return !(*this == other); }

 private:
  /// parallel() and threeFinger(): `fingers` rectangles at directions i·2π/n.
  static HandModel rectangularFingers(const char* where, HandType type, int fingers,
                                      double finger_width_m, double finger_breadth_m,
                                      double opening_min_m, double opening_max_m,
                                      double insertion_depth_m);

  HandModel() = default;
  HandType type_ = HandType::Parallel;
  std::vector<Finger> fingers_;
  double opening_min_m_ = 0, opening_max_m_ = 0, insertion_depth_m_ = 0;
  double symmetry_period_rad_ = 0, finger_width_m_ = 0, finger_breadth_m_ = 0;
  double min_grip_depth_m_ = 0;  ///< 0: default (see minGripDepth_m())
};

/// Signed area of a polygon (positive when counter-clockwise), m².
double polygonArea(const Polygon2d& polygon);

/// A parallel hand like the paper's: 10 mm fingers, 20 mm breadth, 20–60 mm opening, 30 mm
/// insertion (HandModel::parallel(0.010, 0.020, 0.020, 0.060, 0.030), metres).
HandModel defaultParallelHand();

}  // namespace graspability
