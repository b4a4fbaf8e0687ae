#pragma once
/// @file eigen_engine.h
/// @brief The eigen-template engine (paper §3.3, eq. 10): each level's masks
///        are correlated once with every eigen template (q_i), and any state's
///        T', C' is the weighted sum Σ δ_i(d, θ) q_i. Plus the engine factory.

#include <graspability/eigen_bank.h>
#include <graspability/eigenfunction.h>
#include <graspability/evaluator.h>
#include <graspability/progress.h>

#include <memory>
#include <string>

namespace graspability {

/// The engines `detect --method` offers.
enum class Method { Exact, EigenGrid, EigenLinear, EigenFit };

/// "exact", "eigen-grid", "eigen-linear", "eigen-fit".
std::string toString(Method method);
/// @throws std::invalid_argument naming the value and the choices.
Method methodFromString(const std::string& name);

/// Options of the eigen engines.
struct EigenEngineOptions {
  /// Used when no bank file is given. Its resolution_m is ignored: makeEngine()
  /// builds the bank at the resolution it is asked for.
  EigenBankOptions bank;
  std::string bank_path;        ///< load this bank file instead of building (must match hand and resolution)
  int fit_order_j = kAutoFitOrder;  ///< J of eq. 8; kAutoFitOrder: 6 (paper: 4; see eigenfunction.h) or less if the grid has fewer widths
  int fit_order_k = kAutoFitOrder;  ///< K of eq. 8; kAutoFitOrder: 12 (paper) or ⌊(n_angles−1)/2⌋ if less
};

/// Eigen engine on a bank with the given eigenfunction model. Its name() is
/// toString() of the matching Method ("eigen-grid", "eigen-linear", "eigen-fit").
/// contactArea() is the area of the reconstructed contact template Σ δ_i Σ u_i,
/// so the contact bar is on the same scale as T'.
/// @throws std::invalid_argument for a null bank or bad fit orders (see
///         makeEigenfunctionModel()).
std::unique_ptr<ResponseEngine> makeEigenEngine(std::shared_ptr<const EigenBank> bank,
                                                EigenfunctionKind kind,
                                                int fit_order_j = kAutoFitOrder,
                                                int fit_order_k = kAutoFitOrder);

/// Any engine: Exact ignores `eigen`; the eigen methods load `eigen.bank_path`
/// or build a bank for (hand, resolution_m).
/// @throws std::runtime_error if a bank file does not match the hand or resolution
///         (the message names both), or cannot be loaded.
/// `progress`, if set, receives EigenBank::build()'s stage "bank" when an
/// eigen engine builds its bank (not for a bank file or the exact engine).
std::unique_ptr<ResponseEngine> makeEngine(Method method, const HandModel& hand,
                                           double resolution_m,
                                           const EigenEngineOptions& eigen = {},
                                           const ProgressCallback& progress = {});

}  // namespace graspability
