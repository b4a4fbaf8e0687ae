#pragma once
/// @file eigenfunction.h
/// @brief Models of the eigenfunctions δ_i(d, θ) (paper §3.2): the discrete
///        values on the training grid, bilinear interpolation, and the
///        continuous least-squares fit γ_i (eq. 8).

#include <Eigen/Core>

#include <memory>
#include <string>

namespace graspability {

/// How δ_i(d, θ) is evaluated between training states.
enum class EigenfunctionKind {
  Grid,       ///< nearest training state (exact on the grid)
  Bilinear,   ///< linear in d, periodic-linear in θ
  Continuous  ///< γ_i = Σ_j Σ_k α_jk P_j(d̂) cos(2πkθ/P) + β_jk P_j(d̂) sin(2πkθ/P), d̂ ∈ [−1, 1]
};

/// "grid", "bilinear" or "continuous".
std::string toString(EigenfunctionKind kind);
/// Parses "grid" / "bilinear" / "linear" / "continuous" / "fit".
/// @throws std::invalid_argument naming the value and the choices.
EigenfunctionKind eigenfunctionKindFromString(const std::string& name);

/// Training grid of states: widths d_0 + a·Δd (a < n_widths), angles b·Δθ (b < n_angles),
/// angles periodic with period P. State index = a·n_angles + b.
struct TrainingGrid {
  double width_min_m = 0, width_step_m = 0;
  int n_widths = 0;
  double angle_step_rad = 0;
  int n_angles = 0;
  double period_rad = 0;  ///< symmetry period P of the hand
  int states() const { return n_widths * n_angles; }
};

/// @brief Evaluates the N eigenfunctions of one matrix (contact or collision).
class EigenfunctionModel {
 public:
  virtual ~EigenfunctionModel() = default;
  virtual EigenfunctionKind kind() const = 0;
  virtual int count() const = 0;  ///< N
  /// Writes δ_i(d, θ), i < N, into `out` (resized to N).
  virtual void evaluate(double opening_width_m, double angle_rad, Eigen::VectorXf& out) const = 0;
};

/// Builds a model from the training-grid values `delta` (N × F, row i = δ_i,
/// column = training state index). J, K only matter for Continuous.
/// `fit_rms` (optional) receives the RMS residual of the continuous fit over
/// the training grid (0 for the other kinds).
std::unique_ptr<EigenfunctionModel> makeEigenfunctionModel(EigenfunctionKind kind,
                                                           const Eigen::MatrixXf& delta,
                                                           const TrainingGrid& grid,
                                                           int fit_order_j = 4,
                                                           int fit_order_k = 12,
                                                           double* fit_rms = nullptr);

}  // namespace graspability
