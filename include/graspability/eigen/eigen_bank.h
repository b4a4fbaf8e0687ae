#pragma once
/// @file eigen/eigen_bank.h
/// @brief Eigen templates (paper §3.1): the contact and collision templates
///        of a training grid stacked as M_t, M_c (pixels × states), decomposed
///        by SVD, truncated by cumulative contribution ratio or explicit count;
///        versioned binary bank files.

#include <graspability/eigen/eigenfunction.h>
#include <graspability/eigen/eigen_options.h>
#include <graspability/hand/hand_model.h>
#include <graspability/io/atomic_file.h>
#include <graspability/progress.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace graspability {

/// The two template matrices of a hand.
enum class TemplateMatrix { Contact, Collision };

/// One decomposed matrix (contact or collision).
struct EigenSet {
  Eigen::MatrixXf
      templates;  ///< U' : pixels × N, columns are the eigen templates u_i (row-major S×S images)
  Eigen::MatrixXf delta;  ///< S'V'ᵀ : N × F, the eigenfunctions on the training grid
  Eigen::VectorXf
      singular_values;  ///< all singular values s_i, descending (min(pixels, F) of them)
  int count() const { return static_cast<int>(templates.cols()); }  ///< N, eigen templates kept
};

/// @brief SVD-compressed template bank of one hand at one resolution.
class EigenBank {
 public:
  /// Renders the training grid with TemplateBank, takes the SVDs (Eigen BDCSVD,
  /// double precision, thin U) and truncates each matrix.
  /// `progress`, if set, is called with stage "bank" and (done, total) in work
  /// units: one per rendered training state (F = grid().states() of them),
  /// then F for each of the two SVDs (total 3F; an SVD gives no progress of
  /// its own, so the line advances by a third when one ends). An exception
  /// thrown by it abandons the build and propagates.
  /// @throws std::invalid_argument naming the field for bad options (non-positive
  ///         or non-finite resolution/steps, ratio outside [0, 1], negative or too
  ///         large eigen_count, a training matrix above 10^8 entries).
  static EigenBank build(const HandModel& hand, const EigenBankOptions& options,
                         const ProgressCallback& progress = {});
  /// Loads a bank file. @throws std::runtime_error naming the file for a
  /// missing, truncated, foreign (bad magic), unsupported-version, corrupted
  /// (checksum) or inconsistent file.
  static EigenBank load(const std::string& path);
  /// Writes a bank file (versioned header, hand, resolution, grid, ranks,
  /// checksum; little-endian float32 matrices) with writeFileAtomic(): a
  /// failed write leaves the previous file intact.
  /// `non_regular`: what an existing non-regular `path` gets (see writeFileAtomic()).
  /// @throws std::runtime_error naming the file if it cannot be written.
  void save(const std::string& path,
            NonRegularTarget non_regular = NonRegularTarget::WriteInPlace) const;

  const HandModel& hand() const { return hand_; }        ///< the hand the bank was built for
  double resolution_m() const { return resolution_m_; }  ///< metres per template pixel
  int radius_px() const { return radius_px_; }           ///< R: the hand centre is pixel (R, R)
  int size_px() const { return 2 * radius_px_ + 1; }     ///< S, side of the eigen templates, pixels
  const TrainingGrid& grid() const { return grid_; }     ///< training grid (d metres, θ radians)
  const EigenSet& contact() const { return contact_; }   ///< decomposition of M_t
  const EigenSet& collision() const { return collision_; }  ///< decomposition of M_c
  /// contact() or collision().
  const EigenSet& set(TemplateMatrix which) const {
    return which == TemplateMatrix::Contact ? contact_ : collision_;
  }
  /// Ratio the ranks were chosen with (0 if eigen_count was given).
  double contributionRatio() const { return contribution_ratio_; }
  /// The explicit eigen_count the bank was built with (0 if the ratio chose the ranks).
  int requestedEigenCount() const { return requested_count_; }

  /// Eq. 12 for every training template of `which`: the Frobenius norm of
  /// H − m, m = Σ_{i≤n} δ_i u_i (the projection on the first n eigen
  /// templates), with H re-rendered by TemplateBank. n in [0, count()];
  /// n < 0 means count(). Element s = training state s. Cells of area.
  /// @throws std::invalid_argument for n > count().
  Eigen::VectorXd approximationErrors(TemplateMatrix which, int n = -1) const;

 private:
  HandModel hand_ = defaultParallelHand();
  double resolution_m_ = 0;
  int radius_px_ = 0;
  TrainingGrid grid_;
  EigenSet contact_, collision_;
  double contribution_ratio_ = 0;
  int requested_count_ = 0;
};

/// Smallest N with Σ_{i≤N} s_i / Σ s_i >= ratio (ratio in (0, 1]).
/// @throws std::invalid_argument for a ratio outside (0, 1], an empty spectrum,
///         negative or non-finite values, or an all-zero spectrum.
int rankForContributionRatio(const Eigen::VectorXf& singular_values, double ratio);

/// Cumulative contribution ratio Σ_{i≤n} s_i / Σ s_i of the first n values (n in [0, size]).
double contributionRatioOf(const Eigen::VectorXf& singular_values, int n);

/// The default contribution ratio of a hand type: 0.7 (the paper's 0.4 / 0.5 keep
/// too few of our templates' components; see eigen_bank.cpp for the measurements).
double defaultContributionRatio(HandType type);

/// RMS over the F training templates of eq. 12 when n components are kept,
/// for n = 0 .. size: sqrt(Σ_{i>n} s_i² / F) (Eckart–Young: exact for the SVD
/// of the training matrix). Cells of area. Used for the paper's Figs. 8/9.
Eigen::VectorXd rmsApproximationErrorCurve(const Eigen::VectorXf& singular_values, int states);

}  // namespace graspability
