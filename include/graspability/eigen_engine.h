#pragma once
/// @file eigen_engine.h
/// @brief The eigen-template engine (paper §3.3, eq. 10): each level's masks
///        are correlated once with every eigen template (q_i), and any state's
///        T', C' is the weighted sum Σ δ_i(d, θ) q_i. Plus the engine factory.

#include <graspability/eigen_bank.h>
#include <graspability/eigenfunction.h>
#include <graspability/evaluator.h>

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
  EigenBankOptions bank;        ///< used when no bank is given
  std::string bank_path;        ///< load this bank file instead of building (must match hand and resolution)
  int fit_order_j = 4;          ///< J of eq. 8
  int fit_order_k = 12;         ///< K of eq. 8
};

/// Eigen engine on a bank with the given eigenfunction model.
std::unique_ptr<ResponseEngine> makeEigenEngine(std::shared_ptr<const EigenBank> bank,
                                                EigenfunctionKind kind, int fit_order_j = 4,
                                                int fit_order_k = 12);

/// Any engine: Exact ignores `eigen`; the eigen methods load `eigen.bank_path`
/// or build a bank for (hand, resolution_m).
/// @throws std::runtime_error if a bank file does not match the hand or resolution.
std::unique_ptr<ResponseEngine> makeEngine(Method method, const HandModel& hand,
                                           double resolution_m,
                                           const EigenEngineOptions& eigen = {});

}  // namespace graspability
