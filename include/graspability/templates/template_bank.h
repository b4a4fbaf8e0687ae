#pragma once
/// @file templates/template_bank.h
/// @brief Rasterises the contact (H_t) and collision (H_c) templates of any
///        hand state (d, θ) at a metric resolution, with exact area coverage
///        (anti-aliasing), so templates change smoothly with d and θ.

#include <graspability/hand/hand_model.h>

#include <opencv2/core/mat.hpp>

#include <vector>

namespace graspability {

/// A contact/collision template pair of one state. Both are CV_32F, square,
/// `TemplateBank::size_px()` on a side, values in [0, 1] = fraction of the
/// cell covered. Template pixel (col, row) is centred at hand-frame point
/// ((col − R)·res, (row − R)·res) with R = radius_px().
struct TemplatePair {
  cv::Mat contact;    ///< H_t
  cv::Mat collision;  ///< H_c
};

/// @brief Rasteriser of one hand's templates at one resolution. Thread-safe (const).
class TemplateBank {
 public:
  /// @param resolution_m  cell size of the height map, metres per cell (> 0)
  /// @throws std::invalid_argument if resolution_m is not positive and finite,
  ///         or the templates would exceed 4097 px on a side.
  TemplateBank(const HandModel& hand, double resolution_m);

  const HandModel& hand() const { return hand_; }        ///< the hand rendered
  double resolution_m() const { return resolution_m_; }  ///< metres per template pixel
  /// R: half size; the hand centre is pixel (R, R). Covers maxRadius_m() plus one cell.
  int radius_px() const { return radius_px_; }
  /// 2R + 1.
  int size_px() const { return 2 * radius_px_ + 1; }

  /// Renders the state's templates (allocates). State in metres / radians.
  /// @throws std::invalid_argument for a non-finite state.
  TemplatePair render(const HandState& state) const;
  /// Renders into caller-owned matrices (re-allocated only if size/type differ).
  /// @throws std::invalid_argument for a non-finite state.
  void render(const HandState& state, cv::Mat& contact, cv::Mat& collision) const;

 private:
  HandModel hand_;
  double resolution_m_;
  int radius_px_;
};

/// Adds the exact area coverage of `polygon_px` (vertices in pixel units,
/// pixel (c, r) spanning [c − 0.5, c + 0.5] × [r − 0.5, r + 0.5]) to `image`
/// (CV_32F), clamping each cell to at most 1. Coverage is in pixel areas.
/// @throws std::invalid_argument for an image that is not CV_32FC1 or a
///         non-finite vertex.
void rasterizePolygon(const Polygon2d& polygon_px, cv::Mat& image);

}  // namespace graspability
