/// @file ranking/metrics.cpp
/// @brief Eq. 13 (ranking/metrics.h): one implementation for 2D and 3D fingertips.

#include <graspability/ranking/metrics.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace graspability {
namespace {

/// sqrt(min over cyclic shifts of Σ_i |R_i − A_(i+shift)|²); `who` and
/// `what` name the caller and the items in the error message.
template <typename Vector>
double cyclicError(const std::vector<Vector>& r, const std::vector<Vector>& a,
                   const std::string& problem) {
  const std::size_t n = r.size();
  if (n == 0 || a.size() != n) throw std::invalid_argument(problem);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t shift = 0; shift < n; ++shift) {
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) sum += (r[i] - a[(i + shift) % n]).squaredNorm();
    best = std::min(best, sum);
  }
  return std::sqrt(best);
}

std::string countProblem(std::size_t n_ref, std::size_t n_det) {
  return "graspability::detectionError: need the same non-zero number of fingertips, got " +
         std::to_string(n_ref) + " reference and " + std::to_string(n_det) + " detected";
}

}  // namespace

double detectionError(const std::vector<Eigen::Vector2d>& reference_fingertips,
                      const std::vector<Eigen::Vector2d>& detected_fingertips) {
  return cyclicError(reference_fingertips, detected_fingertips,
                     countProblem(reference_fingertips.size(), detected_fingertips.size()));
}

double detectionError(const std::vector<Eigen::Vector3d>& reference_fingertips,
                      const std::vector<Eigen::Vector3d>& detected_fingertips) {
  return cyclicError(reference_fingertips, detected_fingertips,
                     countProblem(reference_fingertips.size(), detected_fingertips.size()));
}

double detectionError_m(const Grasp& reference, const Grasp& detected, const HandModel& hand) {
  const std::vector<Eigen::Vector3d> r = reference.fingertips(hand);
  const std::vector<Eigen::Vector3d> a = detected.fingertips(hand);
  return cyclicError(r, a,
                     "graspability::detectionError_m: the grasps have " + std::to_string(r.size()) +
                         " and " + std::to_string(a.size()) + " fingertips");
}

}  // namespace graspability
