#pragma once
/// @file eigen_bank.h
/// @brief Eigen templates (paper §3.1): the contact and collision templates
///        of a training grid stacked as M_t, M_c (pixels × states), decomposed
///        by SVD, truncated by cumulative contribution ratio or explicit count;
///        versioned binary bank files.

#include <graspability/eigenfunction.h>
#include <graspability/hand_model.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace graspability {

/// Options for building a bank.
struct EigenBankOptions {
  double resolution_m = 0.002;        ///< cell size of the templates, metres
  double width_step_m = 0.005;        ///< training grid step in d (paper: 5 mm)
  double angle_step_rad = 0.0872664626; ///< training grid step in θ (paper: 5°)
  /// Keep the smallest N with Σ_{i≤N} s_i / Σ s_i >= ratio (per matrix).
  double contribution_ratio = 0.0;    ///< 0: use the default chosen in eigen_bank.cpp
  int eigen_count = 0;                ///< > 0: keep exactly this many (overrides the ratio)
};

/// One decomposed matrix (contact or collision).
struct EigenSet {
  Eigen::MatrixXf templates;      ///< U' : pixels × N, columns are the eigen templates u_i (row-major S×S images)
  Eigen::MatrixXf delta;          ///< S'V'ᵀ : N × F, the eigenfunctions on the training grid
  Eigen::VectorXf singular_values;///< all singular values s_i, descending
  int count() const { return static_cast<int>(templates.cols()); }
};

/// @brief SVD-compressed template bank of one hand at one resolution.
class EigenBank {
 public:
  /// Renders the training grid with TemplateBank, takes the SVDs and truncates.
  static EigenBank build(const HandModel& hand, const EigenBankOptions& options);
  /// Loads a bank file. @throws std::runtime_error naming the file for a
  /// missing, truncated, foreign or corrupted (checksum) file.
  static EigenBank load(const std::string& path);
  /// Writes a bank file (versioned header, hand, resolution, grid, ranks, checksum).
  void save(const std::string& path) const;

  const HandModel& hand() const { return hand_; }
  double resolution_m() const { return resolution_m_; }
  int radius_px() const { return radius_px_; }
  const TrainingGrid& grid() const { return grid_; }
  const EigenSet& contact() const { return contact_; }
  const EigenSet& collision() const { return collision_; }
  double contributionRatio() const { return contribution_ratio_; }

 private:
  HandModel hand_ = HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
  double resolution_m_ = 0;
  int radius_px_ = 0;
  TrainingGrid grid_;
  EigenSet contact_, collision_;
  double contribution_ratio_ = 0;
};

/// Smallest N with Σ_{i≤N} s_i / Σ s_i >= ratio (ratio in (0, 1]).
int rankForContributionRatio(const Eigen::VectorXf& singular_values, double ratio);

}  // namespace graspability
