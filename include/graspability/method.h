#pragma once
/// @file method.h
/// @brief The response engines by name (`detect --method`) and the factory
///        of every engine: exact (search/exact_engine.h) and the eigen
///        engines (eigen/eigen_engine.h).

#include <graspability/eigen/eigen_engine.h>
#include <graspability/hand/hand_model.h>
#include <graspability/progress.h>
#include <graspability/search/exact_engine.h>
#include <graspability/search/response_engine.h>

#include <memory>
#include <string>

namespace graspability {

/// The engines `detect --method` offers.
enum class Method { Exact, EigenGrid, EigenLinear, EigenFit };

/// "exact", "eigen-grid", "eigen-linear", "eigen-fit".
std::string toString(Method method);
/// @throws std::invalid_argument naming the value and the choices.
Method methodFromString(const std::string& name);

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
