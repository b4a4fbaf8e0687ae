#pragma once
/// @file search/scoring.h
/// @brief Private: the pieces of G (eq. 3) that the grid search
///        (evaluator.cpp) and the refinement (refine.cpp) must compute the
///        same way: the contact bar, the graspable test B and the truncated
///        Gaussian g.

#include <graspability/hand/hand_model.h>
#include <graspability/search/evaluator.h>
#include <graspability/search/response_engine.h>

#include <algorithm>
#include <cmath>

namespace graspability::detail {

/// The contact bar of `state` in cells of area (contactBarCells(): the
/// minimum contact area, and optionally a fraction of the engine's gap area),
/// in the float precision of the responses.
inline float contactBar(const SearchParams& params, const ResponseEngine& engine,
                        const HandState& state, double resolution_m) {
  return static_cast<float>(contactBarCells(params, engine.contactArea(state), resolution_m));
}

/// B of one cell: T >= the contact bar and C <= the collision tolerance.
inline bool graspableCell(float t, float c, float contact_bar, float collision_tolerance) {
  return t >= contact_bar && c <= collision_tolerance;
}

/// The Gaussian g of eq. 3 on the cell grid: σ in cells, truncated at
/// `half` = max(1, ⌈3σ⌉) cells, normalised over the integer offsets
/// −half..half of one axis (as cv::GaussianBlur normalises its kernel).
struct SmoothingKernel {
  double sigma_cells = 1;
  int half = 1;
  double norm = 1;
  /// Weight of an offset (cells, any real) along one axis.
  double weight(double offset) const {
    return std::exp(-offset * offset / (2.0 * sigma_cells * sigma_cells)) / norm;
  }
};

/// The kernel for smoothingSigma_m(params, hand) on a map of `resolution_m`.
inline SmoothingKernel smoothingKernel(const SearchParams& params, const HandModel& hand,
                                       double resolution_m) {
  SmoothingKernel g;
  g.sigma_cells = smoothingSigma_m(params, hand) / resolution_m;
  g.half = std::max(1, static_cast<int>(std::ceil(3.0 * g.sigma_cells)));
  double sum = 0;
  for (int k = -g.half; k <= g.half; ++k)
    sum += std::exp(-k * k / (2.0 * g.sigma_cells * g.sigma_cells));
  g.norm = sum;
  return g;
}

}  // namespace graspability::detail
