#pragma once
/// @file eigen/eigenfunction.h
/// @brief Models of the eigenfunctions δ_i(d, θ) (paper §3.2): the discrete
///        values on the training grid, bilinear interpolation, and the
///        continuous least-squares fit γ_i (eq. 8).

#include <graspability/eigen/eigen_options.h>

#include <Eigen/Core>

#include <memory>
#include <string>

namespace graspability {

/// How δ_i(d, θ) is evaluated between training states.
enum class EigenfunctionKind {
  Grid,      ///< nearest training state (exact on the grid)
  Bilinear,  ///< linear in d, periodic-linear in θ
  Continuous  ///< γ_i = Σ_j Σ_k α_jk P_j(d̂) cos(2πkθ/P) + β_jk P_j(d̂) sin(2πkθ/P), d̂ ∈ [−1, 1]
};

/// "grid", "bilinear" or "continuous".
std::string toString(EigenfunctionKind kind);
/// Parses "grid" / "bilinear" / "linear" / "continuous" / "fit".
/// @throws std::invalid_argument naming the value and the choices.
EigenfunctionKind eigenfunctionKindFromString(const std::string& name);

/// Training grid of states: widths d_0 + a·Δd (a < n_widths), angles b·Δθ (b < n_angles),
/// angles periodic with period P. State index = a·n_angles + b.
///
/// The models require a periodic angle grid (n_angles·Δθ = P) and, when
/// n_widths > 1, Δd > 0. EigenBank::build() makes such grids (it shrinks the
/// requested steps to the nearest ones that divide the width range and the period).
struct TrainingGrid {
  double width_min_m = 0, width_step_m = 0;
  int n_widths = 0;
  double angle_step_rad = 0;
  int n_angles = 0;
  double period_rad = 0;  ///< symmetry period P of the hand
  int states() const { return n_widths * n_angles; }
  double widthMax_m() const {
    return width_min_m + (n_widths - 1) * width_step_m;
  }                                                                       ///< last width, m
  double width_m(int a) const { return width_min_m + a * width_step_m; }  ///< d_a, m
  double angle_rad(int b) const { return b * angle_step_rad; }            ///< θ_b, rad
  bool operator==(const TrainingGrid& o) const {
    return width_min_m == o.width_min_m && width_step_m == o.width_step_m &&
           n_widths == o.n_widths && angle_step_rad == o.angle_step_rad && n_angles == o.n_angles &&
           period_rad == o.period_rad;
  }
  bool operator!=(const TrainingGrid& o) const { return !(*this == o); }
};

/// Checks that `grid` is usable by the models (positive counts, finite positive
/// steps, n_angles·Δθ = P to 1e-6 relative).
/// @throws std::invalid_argument naming the field and its value.
void validateTrainingGrid(const TrainingGrid& grid);

/// Resolves kAutoFitOrder to the automatic orders and checks explicit orders:
/// the least-squares design of eq. 8 has full column rank iff J + 1 <= n_widths
/// and 2K + 1 <= n_angles.
/// @throws std::invalid_argument naming J, K and the grid when the fit would be
///         underdetermined, or for orders < −1.
void resolveFitOrders(const TrainingGrid& grid, int& fit_order_j, int& fit_order_k);

/// @brief Evaluates the N eigenfunctions of one matrix (contact or collision).
/// Thread-safe (const).
class EigenfunctionModel {
 public:
  virtual ~EigenfunctionModel() = default;
  virtual EigenfunctionKind kind() const = 0;
  virtual int count() const = 0;  ///< N
  /// Writes δ_i(d, θ), i < N, into `out` (resized to N). The width is clamped
  /// to the training range; the angle is taken modulo the period.
  /// @throws std::invalid_argument for a non-finite width or angle.
  virtual void evaluate(double opening_width_m, double angle_rad, Eigen::VectorXf& out) const = 0;
};

/// Builds a model from the training-grid values `delta` (N × F, row i = δ_i,
/// column = training state index). J, K only matter for Continuous
/// (kAutoFitOrder: see there). `fit_rms` (optional) receives the RMS residual
/// of the continuous fit over all N × F training values (0 for the other kinds).
/// @throws std::invalid_argument for a bad grid, delta.cols() != grid.states(),
///         non-finite values, or an underdetermined fit (message names J, K and the grid).
std::unique_ptr<EigenfunctionModel> makeEigenfunctionModel(
    EigenfunctionKind kind, const Eigen::MatrixXf& delta, const TrainingGrid& grid,
    int fit_order_j = kAutoFitOrder, int fit_order_k = kAutoFitOrder, double* fit_rms = nullptr);

}  // namespace graspability
