/// @file method.cpp
/// @brief Method names and the engine factory (method.h).

#include <graspability/method.h>

#include <graspability/eigen/eigen_bank.h>

#include "eigen/describe.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

namespace graspability {

std::string toString(Method method) {
  switch (method) {
    case Method::Exact: return "exact";
    case Method::EigenGrid: return "eigen-grid";
    case Method::EigenLinear: return "eigen-linear";
    case Method::EigenFit: return "eigen-fit";
  }
  return "unknown";
}

Method methodFromString(const std::string& name) {
  if (name == "exact") return Method::Exact;
  if (name == "eigen-grid") return Method::EigenGrid;
  if (name == "eigen-linear") return Method::EigenLinear;
  if (name == "eigen-fit") return Method::EigenFit;
  throw std::invalid_argument("graspability: unknown method '" + name +
                              "' (choices: exact, eigen-grid, eigen-linear, eigen-fit)");
}

std::unique_ptr<ResponseEngine> makeEngine(Method method, const HandModel& hand, double resolution_m,
                                           const EigenEngineOptions& eigen,
                                           const ProgressCallback& progress) {
  EigenfunctionKind kind = EigenfunctionKind::Continuous;
  switch (method) {
    case Method::Exact: return makeExactEngine(hand, resolution_m);
    case Method::EigenGrid: kind = EigenfunctionKind::Grid; break;
    case Method::EigenLinear: kind = EigenfunctionKind::Bilinear; break;
    case Method::EigenFit: kind = EigenfunctionKind::Continuous; break;
  }
  std::shared_ptr<const EigenBank> bank;
  if (eigen.bank_path.empty()) {
    EigenBankOptions options = eigen.bank;
    options.resolution_m = resolution_m;
    bank = std::make_shared<const EigenBank>(EigenBank::build(hand, options, progress));
  } else {
    auto loaded = std::make_shared<const EigenBank>(EigenBank::load(eigen.bank_path));
    if (loaded->hand() != hand) {
      throw std::runtime_error("graspability: bank file '" + eigen.bank_path + "' was built for a " +
                               detail::describeHand(loaded->hand()) + ", but the requested hand is a " +
                               detail::describeHand(hand));
    }
    if (!(std::abs(loaded->resolution_m() - resolution_m) <= 1e-9 * std::max(1.0, resolution_m) &&
          std::abs(loaded->resolution_m() - resolution_m) <= 1e-6 * resolution_m)) {
      std::ostringstream s;
      s << "graspability: bank file '" << eigen.bank_path << "' was built at a resolution of "
        << loaded->resolution_m() * 1e3 << " mm/cell, but " << resolution_m * 1e3
        << " mm/cell is requested (rebuild it with `graspability bank build --resolution-mm "
        << resolution_m * 1e3 << "`)";
      throw std::runtime_error(s.str());
    }
    bank = std::move(loaded);
  }
  return makeEigenEngine(std::move(bank), kind, eigen.fit_order_j, eigen.fit_order_k);
}

}  // namespace graspability
