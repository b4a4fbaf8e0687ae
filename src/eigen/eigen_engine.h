#pragma once
/// @file eigen/eigen_engine.h
/// @brief The eigen-template engine (paper §3.3, eq. 10): each level's masks
///        are correlated once with every eigen template (q_i), and any state's
///        T', C' is the weighted sum Σ δ_i(d, θ) q_i. The factory of every
///        engine by Method is makeEngine() in method.h.

#include <graspability/eigen/eigen_bank.h>
#include <graspability/eigen/eigen_options.h>
#include <graspability/eigen/eigenfunction.h>
#include "search/response_engine.h"

#include <memory>
#include <string>

namespace graspability {

/// Eigen engine on a bank with the given eigenfunction model. Its name() is
/// toString() of the matching Method (method.h) ("eigen-grid", "eigen-linear", "eigen-fit").
/// contactArea() is the area of the reconstructed contact template Σ δ_i Σ u_i,
/// so the contact bar is on the same scale as T'.
/// @throws std::invalid_argument for a null bank or bad fit orders (see
///         makeEigenfunctionModel()).
std::unique_ptr<ResponseEngine> makeEigenEngine(std::shared_ptr<const EigenBank> bank,
                                                EigenfunctionKind kind,
                                                int fit_order_j = kAutoFitOrder,
                                                int fit_order_k = kAutoFitOrder);

}  // namespace graspability
