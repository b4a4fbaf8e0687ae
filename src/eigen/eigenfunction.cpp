/// @file eigen/eigenfunction.cpp
/// @brief Grid, bilinear and continuous (eq. 8) models of the eigenfunctions δ_i(d, θ).

#include <graspability/eigen/eigenfunction.h>

#include "detail/angles.h"

#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace graspability {
namespace {

// Automatic fit orders. The paper (§3.2) uses J = 4, K = 12. K = 12 is kept
// (K = 8..12 give the same off-grid error here). J is raised to 6: measured on
// the built-in hands at 2 mm and 1 mm cells with a 5 mm / 5° training grid,
// the off-grid eigenfunction error (the model's error against the projection
// of the directly rendered template onto the kept eigen templates, 40 random
// states) of J = 4 is about twice that of bilinear interpolation for N = 16..30
// components, while J = 6 is 2–5x below bilinear for the parallel hand (e.g.
// N = 16 contact at 2 mm: bilinear 0.18, J = 4 0.39, J = 6 0.08 cells of area).
// J = 7..8 nearly interpolate 9 widths and overshoot between them for N >= 30.
constexpr int kDefaultFitOrderJ = 6;
constexpr int kDefaultFitOrderK = 12;

std::string gridText(const TrainingGrid& g) {
  std::ostringstream s;
  s << g.n_widths << " widths x " << g.n_angles << " angles (" << g.width_min_m * 1e3 << "–"
    << g.widthMax_m() * 1e3 << " mm by " << g.width_step_m * 1e3 << " mm, 0–"
    << g.period_rad * 180.0 / detail::kPi << "° by " << g.angle_step_rad * 180.0 / detail::kPi
    << "°)";
  return s.str();
}

void checkState(const char* who, double opening_width_m, double angle_rad) {
  if (!std::isfinite(opening_width_m) || !std::isfinite(angle_rad)) {
    std::ostringstream s;
    s << "graspability::" << who << "::evaluate: opening width " << opening_width_m
      << " m and angle " << angle_rad << " rad must be finite";
    throw std::invalid_argument(s.str());
  }
}

using detail::wrapAngle;  // θ modulo the period, in [0, P)

/// Fractional width index in [0, n_widths − 1].
double widthIndex(const TrainingGrid& g, double opening_width_m) {
  if (g.n_widths <= 1) return 0.0;
  const double t = (opening_width_m - g.width_min_m) / g.width_step_m;
  return std::clamp(t, 0.0, static_cast<double>(g.n_widths - 1));
}

/// Common part: the training values, column s = state s.
class GridBase : public EigenfunctionModel {
 public:
  GridBase(const Eigen::MatrixXf& delta, const TrainingGrid& grid) : delta_(delta), grid_(grid) {}
  int count() const override { return static_cast<int>(delta_.rows()); }

 protected:
  Eigen::MatrixXf delta_;
  TrainingGrid grid_;
};

class GridModel final : public GridBase {
 public:
  using GridBase::GridBase;
  EigenfunctionKind kind() const override { return EigenfunctionKind::Grid; }
  void evaluate(double opening_width_m, double angle_rad, Eigen::VectorXf& out) const override {
    checkState("GridEigenfunctionModel", opening_width_m, angle_rad);
    const int a = static_cast<int>(std::lround(widthIndex(grid_, opening_width_m)));
    const double u = wrapAngle(angle_rad, grid_.period_rad) / grid_.angle_step_rad;
    const int b = static_cast<int>(std::lround(u)) % grid_.n_angles;
    out = delta_.col(a * grid_.n_angles + b);
  }
};

class BilinearModel final : public GridBase {
 public:
  using GridBase::GridBase;
  EigenfunctionKind kind() const override { return EigenfunctionKind::Bilinear; }
  void evaluate(double opening_width_m, double angle_rad, Eigen::VectorXf& out) const override {
    checkState("BilinearEigenfunctionModel", opening_width_m, angle_rad);
    const double t = widthIndex(grid_, opening_width_m);
    int a0 = static_cast<int>(std::floor(t));
    if (a0 > grid_.n_widths - 2) a0 = std::max(0, grid_.n_widths - 2);
    const int a1 = std::min(a0 + 1, grid_.n_widths - 1);
    const float fa = static_cast<float>(t - a0);

    const double u = wrapAngle(angle_rad, grid_.period_rad) / grid_.angle_step_rad;
    int b0 = static_cast<int>(std::floor(u));
    const float fb = static_cast<float>(u - b0);
    b0 %= grid_.n_angles;
    const int b1 =
        (b0 + 1) % grid_.n_angles;  // periodic: the last angle interpolates towards 0 ≡ P

    const int n = grid_.n_angles;
    out = ((1 - fa) * (1 - fb)) * delta_.col(a0 * n + b0) +
          ((1 - fa) * fb) * delta_.col(a0 * n + b1) + (fa * (1 - fb)) * delta_.col(a1 * n + b0) +
          (fa * fb) * delta_.col(a1 * n + b1);
  }
};

/// γ_i of eq. 8 with a Legendre basis in the normalised width d̂ ∈ [−1, 1] and a
/// Fourier basis periodic in the hand's symmetry period P.
class ContinuousModel final : public EigenfunctionModel {
 public:
  ContinuousModel(const Eigen::MatrixXf& delta, const TrainingGrid& grid, int j, int k,
                  double* fit_rms)
      : grid_(grid), j_(j), k_(k) {
    const int n_states = grid.states();
    const int n_basis = (j_ + 1) * (2 * k_ + 1);
    Eigen::MatrixXd design(n_states, n_basis);
    Eigen::VectorXd phi(n_basis);
    for (int a = 0; a < grid.n_widths; ++a) {
      for (int b = 0; b < grid.n_angles; ++b) {
        basis(grid.width_m(a), grid.angle_rad(b), phi);
        design.row(a * grid.n_angles + b) = phi.transpose();
      }
    }
    const Eigen::MatrixXd rhs = delta.transpose().cast<double>();  // F × N
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(design);
    if (qr.rank() < n_basis) {
      std::ostringstream s;
      s << "graspability::makeEigenfunctionModel: the continuous fit with J = " << j_
        << ", K = " << k_ << " (" << n_basis << " coefficients) is rank deficient (rank "
        << qr.rank() << ") on the training grid of " << gridText(grid);
      throw std::invalid_argument(s.str());
    }
    coefficients_ = qr.solve(rhs).transpose();  // N × B
    if (fit_rms) {
      const double sq = (design * coefficients_.transpose() - rhs).squaredNorm();
      *fit_rms = rhs.size() > 0 ? std::sqrt(sq / static_cast<double>(rhs.size())) : 0.0;
    }
  }

  EigenfunctionKind kind() const override { return EigenfunctionKind::Continuous; }
  int count() const override { return static_cast<int>(coefficients_.rows()); }

  void evaluate(double opening_width_m, double angle_rad, Eigen::VectorXf& out) const override {
    checkState("ContinuousEigenfunctionModel", opening_width_m, angle_rad);
    Eigen::VectorXd phi(coefficients_.cols());
    basis(opening_width_m, angle_rad, phi);
    out = (coefficients_ * phi).cast<float>();
  }

 private:
  /// φ(d, θ): index j·(2K+1) + m, m ≤ K → P_j(d̂) cos(2πmθ/P), m > K → P_j(d̂) sin(2π(m−K)θ/P).
  void basis(double opening_width_m, double angle_rad, Eigen::VectorXd& phi) const {
    double x = 0.0;  // d̂
    if (grid_.n_widths > 1) {
      const double range = grid_.widthMax_m() - grid_.width_min_m;
      const double d = std::clamp(opening_width_m, grid_.width_min_m, grid_.widthMax_m());
      x = 2.0 * (d - grid_.width_min_m) / range - 1.0;
    }
    // Legendre recurrence: (n+1) P_{n+1} = (2n+1) x P_n − n P_{n−1}.
    double legendre[32];
    legendre[0] = 1.0;
    if (j_ >= 1) legendre[1] = x;
    for (int n = 1; n < j_; ++n)
      legendre[n + 1] = ((2 * n + 1) * x * legendre[n] - n * legendre[n - 1]) / (n + 1);
    const double w = 2.0 * detail::kPi * wrapAngle(angle_rad, grid_.period_rad) / grid_.period_rad;
    double trig[2 * 64 + 1];
    trig[0] = 1.0;
    for (int k = 1; k <= k_; ++k) {
      trig[k] = std::cos(k * w);
      trig[k_ + k] = std::sin(k * w);
    }
    const int stride = 2 * k_ + 1;
    for (int j = 0; j <= j_; ++j)
      for (int m = 0; m < stride; ++m) phi[j * stride + m] = legendre[j] * trig[m];
  }

  TrainingGrid grid_;
  int j_, k_;
  Eigen::MatrixXd coefficients_;  // N × (J+1)(2K+1)
};

constexpr int kMaxOrderJ = 31;  // size of the Legendre scratch above
constexpr int kMaxOrderK = 64;  // size of the trig scratch above

}  // namespace

std::string toString(EigenfunctionKind kind) {
  switch (kind) {
    case EigenfunctionKind::Grid:
      return "grid";
    case EigenfunctionKind::Bilinear:
      return "bilinear";
    case EigenfunctionKind::Continuous:
      return "continuous";
  }
  return "unknown";
}

EigenfunctionKind eigenfunctionKindFromString(const std::string& name) {
  if (name == "grid") return EigenfunctionKind::Grid;
  if (name == "bilinear" || name == "linear") return EigenfunctionKind::Bilinear;
  if (name == "continuous" || name == "fit") return EigenfunctionKind::Continuous;
  throw std::invalid_argument(
      "graspability::eigenfunctionKindFromString: unknown eigenfunction model '" + name +
      "' (choices: grid, bilinear, linear, continuous, fit)");
}

void validateTrainingGrid(const TrainingGrid& g) {
  std::ostringstream s;
  s << "graspability::TrainingGrid: ";
  if (g.n_widths < 1) {
    s << "n_widths must be >= 1, got " << g.n_widths;
  } else if (g.n_angles < 1) {
    s << "n_angles must be >= 1, got " << g.n_angles;
  } else if (!std::isfinite(g.width_min_m) || g.width_min_m < 0) {
    s << "width_min_m must be finite and >= 0, got " << g.width_min_m;
  } else if (g.n_widths > 1 && !(std::isfinite(g.width_step_m) && g.width_step_m > 0)) {
    s << "width_step_m must be finite and > 0 with " << g.n_widths << " widths, got "
      << g.width_step_m;
  } else if (!(std::isfinite(g.period_rad) && g.period_rad > 0 &&
               g.period_rad <= 2 * detail::kPi + 1e-9)) {
    s << "period_rad must be in (0, 2π], got " << g.period_rad;
  } else if (!(std::isfinite(g.angle_step_rad) && g.angle_step_rad > 0)) {
    s << "angle_step_rad must be finite and > 0, got " << g.angle_step_rad;
  } else if (std::abs(g.n_angles * g.angle_step_rad - g.period_rad) > 1e-6 * g.period_rad) {
    s << "the angle grid must be periodic: n_angles (" << g.n_angles << ") × angle_step_rad ("
      << g.angle_step_rad << ") must equal period_rad (" << g.period_rad << ")";
  } else if (static_cast<long long>(g.n_widths) * g.n_angles > (1LL << 30)) {
    s << "too many states (" << g.n_widths << " x " << g.n_angles << ")";
  } else {
    return;
  }
  throw std::invalid_argument(s.str());
}

void resolveFitOrders(const TrainingGrid& grid, int& fit_order_j, int& fit_order_k) {
  if (fit_order_j < kAutoFitOrder || fit_order_k < kAutoFitOrder || fit_order_j > kMaxOrderJ ||
      fit_order_k > kMaxOrderK) {
    std::ostringstream s;
    s << "graspability::makeEigenfunctionModel: fit orders must be -1 (automatic) or J in [0, "
      << kMaxOrderJ << "], K in [0, " << kMaxOrderK << "]; got J = " << fit_order_j
      << ", K = " << fit_order_k;
    throw std::invalid_argument(s.str());
  }
  if (fit_order_j == kAutoFitOrder) fit_order_j = std::min(kDefaultFitOrderJ, grid.n_widths - 1);
  if (fit_order_k == kAutoFitOrder)
    fit_order_k = std::min(kDefaultFitOrderK, (grid.n_angles - 1) / 2);
  if (fit_order_j + 1 > grid.n_widths || 2 * fit_order_k + 1 > grid.n_angles) {
    std::ostringstream s;
    s << "graspability::makeEigenfunctionModel: the continuous fit with J = " << fit_order_j
      << ", K = " << fit_order_k << " is underdetermined on the training grid of " << gridText(grid)
      << ": it needs J + 1 <= " << grid.n_widths << " widths and 2K + 1 <= " << grid.n_angles
      << " angles (use J <= " << grid.n_widths - 1 << ", K <= " << (grid.n_angles - 1) / 2
      << ", -1 for automatic, or a finer training grid)";
    throw std::invalid_argument(s.str());
  }
}

std::unique_ptr<EigenfunctionModel> makeEigenfunctionModel(EigenfunctionKind kind,
                                                           const Eigen::MatrixXf& delta,
                                                           const TrainingGrid& grid,
                                                           int fit_order_j, int fit_order_k,
                                                           double* fit_rms) {
  validateTrainingGrid(grid);
  if (delta.cols() != grid.states() || delta.rows() < 1) {
    std::ostringstream s;
    s << "graspability::makeEigenfunctionModel: delta must be N x " << grid.states()
      << " (N >= 1, one column per training state), got " << delta.rows() << " x " << delta.cols();
    throw std::invalid_argument(s.str());
  }
  if (!delta.allFinite())
    throw std::invalid_argument(
        "graspability::makeEigenfunctionModel: delta has non-finite values");
  if (fit_rms) *fit_rms = 0.0;
  switch (kind) {
    case EigenfunctionKind::Grid:
      return std::make_unique<GridModel>(delta, grid);
    case EigenfunctionKind::Bilinear:
      return std::make_unique<BilinearModel>(delta, grid);
    case EigenfunctionKind::Continuous:
      resolveFitOrders(grid, fit_order_j, fit_order_k);
      return std::make_unique<ContinuousModel>(delta, grid, fit_order_j, fit_order_k, fit_rms);
  }
  throw std::invalid_argument("graspability::makeEigenfunctionModel: unknown kind");
}

}  // namespace graspability
