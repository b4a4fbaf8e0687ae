#pragma once
/// @file eigen/eigen_options.h
/// @brief Options of the eigen bank build (EigenBankOptions) and of the eigen
///        engines (EigenEngineOptions).

#include <string>

namespace graspability {

/// Fit order argument meaning "automatic": J = min(6, n_widths − 1) and
/// K = min(12, ⌊(n_angles − 1)/2⌋). The paper uses J = 4, K = 12; J = 6 is
/// used because J = 4 interpolates our anti-aliased templates worse than
/// bilinear interpolation does off the training grid (measurements in
/// eigenfunction.cpp). K is reduced to what the grid can resolve: a 3-finger
/// hand on a 5° grid has only 24 angles per 120° period, so K = 12 would make
/// sin(2π·12·θ/P) vanish on the grid (K = 11 is used).
constexpr int kAutoFitOrder = -1;

/// Options for building a bank.
struct EigenBankOptions {
  double resolution_m = 0.002;  ///< cell size of the templates, metres
  /// Training grid step in d (paper: 5 mm), metres. Shrunk to the nearest step
  /// that divides the hand's opening range (so the grid ends on openingMax).
  double width_step_m = 0.005;
  /// Training grid step in θ (paper: 5°), radians. Shrunk to the nearest step
  /// that divides the hand's symmetry period (the grid is periodic).
  double angle_step_rad = 0.0872664626;
  /// Keep the smallest N with Σ_{i≤N} s_i / Σ s_i >= ratio (per matrix), ratio in (0, 1].
  double contribution_ratio = 0.0;  ///< 0: defaultContributionRatio(hand type)
  int eigen_count = 0;  ///< > 0: keep exactly this many per matrix (overrides the ratio)
};

/// Options of the eigen engines.
struct EigenEngineOptions {
  /// Used when no bank file is given. Its resolution_m is ignored: makeEngine() (method.h)
  /// builds the bank at the resolution it is asked for.
  EigenBankOptions bank;
  std::string
      bank_path;  ///< load this bank file instead of building (must match hand and resolution)
  /// Without bank_path, banks are cached (see bankCacheFolder()): in memory for
  /// the process, and on disk as checksummed bank files. false: always build.
  bool use_cache = true;
  /// The on-disk cache folder; empty: bankCacheFolder() (XDG). "-": memory only.
  std::string cache_dir;
  int fit_order_j = kAutoFitOrder;  ///< J of eq. 8; kAutoFitOrder: 6 (paper: 4; see
                                    ///< eigenfunction.h) or less if the grid has fewer widths
  int fit_order_k =
      kAutoFitOrder;  ///< K of eq. 8; kAutoFitOrder: 12 (paper) or ⌊(n_angles−1)/2⌋ if less
};

}  // namespace graspability
