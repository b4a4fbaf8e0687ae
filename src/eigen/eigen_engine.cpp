/// @file eigen/eigen_engine.cpp
/// @brief Eigen-template response engine (paper §3.3, eqs. 7 and 10).
///
/// setLevels(): each level's masks are transformed once and correlated with
/// every eigen template, q_i = O ⋆ u_i (FFT; the eigen templates' spectra are
/// computed once per padded size). The q_i of one level and one matrix are the
/// columns of a (rows·cols) × N matrix Q, so responses() is one matrix-vector
/// product per level and matrix: T' = Q_t δ_t(d, θ), C' = Q_c δ_c(d, θ).

#include "eigen/eigen_engine.h"
#include <graspability/method.h>

#include "eigen/describe.h"
#include "detail/thread_pool.h"
#include "search/engine_checks.h"
#include "search/fft_correlator.h"

#include <opencv2/core.hpp>

#ifdef GRASPABILITY_HAVE_BLIS
#include <blis.h>
#endif

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability {
namespace {

using detail::FftCorrelator;

Method methodOf(EigenfunctionKind kind) {
  switch (kind) {
    case EigenfunctionKind::Grid:
      return Method::EigenGrid;
    case EigenfunctionKind::Bilinear:
      return Method::EigenLinear;
    case EigenfunctionKind::Continuous:
      return Method::EigenFit;
  }
  return Method::EigenFit;
}

class EigenEngine final : public ResponseEngine {
 public:
  EigenEngine(std::shared_ptr<const EigenBank> bank, EigenfunctionKind kind, int fit_order_j,
              int fit_order_k)
      : bank_(std::move(bank)), kind_(kind) {
    model_t_ = makeEigenfunctionModel(kind, bank_->contact().delta, bank_->grid(), fit_order_j,
                                      fit_order_k);
    model_c_ = makeEigenfunctionModel(kind, bank_->collision().delta, bank_->grid(), fit_order_j,
                                      fit_order_k);
    template_sums_t_ = bank_->contact().templates.colwise().sum().transpose();
  }

  std::string name() const override { return toString(methodOf(kind_)); }
  int padPx() const override { return bank_->radius_px(); }
  double resolution_m() const override { return bank_->resolution_m(); }

  void setLevels(const std::vector<LevelMasks>& levels) override {
    const int size = bank_->size_px();
    const cv::Size padded = detail::checkLevelBatch("EigenEngine", levels, size, padPx());
    q_t_.clear();
    q_c_.clear();
    if (levels.empty()) return;

    if (!correlator_ || correlator_->paddedSize() != padded) {
      correlator_.reset();
      correlator_ = std::make_unique<FftCorrelator>(padded, size);
      const EigenSet& ct = bank_->contact();
      const EigenSet& cc = bank_->collision();
      spectra_t_.assign(ct.count(), {});
      spectra_c_.assign(cc.count(), {});
      const int nt = ct.count();
      detail::parallelFor(nt + cc.count(), threads(), [&](int j) {
        const bool contact = j < nt;
        const int i = contact ? j : j - nt;
        const EigenSet& s = contact ? ct : cc;
        const cv::Mat u(size, size, CV_32FC1, const_cast<float*>(s.templates.col(i).data()));
        correlator_->transformTemplate(u, contact ? spectra_t_[i] : spectra_c_[i]);
      });
    }
    const cv::Size valid = correlator_->validSize();
    rows_ = valid.height;
    cols_ = valid.width;
    const Eigen::Index pixels = static_cast<Eigen::Index>(rows_) * cols_;
    const int n_levels = static_cast<int>(levels.size());
    const int nt = bank_->contact().count();
    const int nc = bank_->collision().count();

    std::vector<FftCorrelator::Spectrum> mask_t(n_levels), mask_c(n_levels);
    detail::parallelFor(2 * n_levels, threads(), [&](int j) {
      const int l = j / 2;
      if (j % 2 == 0)
        correlator_->transformImage(levels[l].contact, mask_t[l]);
      else
        correlator_->transformImage(levels[l].collision, mask_c[l]);
    });
    q_t_.assign(n_levels, Eigen::MatrixXf(pixels, nt));
    q_c_.assign(n_levels, Eigen::MatrixXf(pixels, nc));
    const int per_level = nt + nc;
    detail::parallelFor(n_levels * per_level, threads(), [&](int j) {
      const int l = j / per_level;
      const int k = j % per_level;
      const bool contact = k < nt;
      const int i = contact ? k : k - nt;
      Eigen::MatrixXf& q = contact ? q_t_[l] : q_c_[l];
      cv::Mat out(rows_, cols_, CV_32FC1, q.col(i).data());  // correlate() writes in place
      correlator_->correlate(contact ? mask_t[l] : mask_c[l],
                             contact ? spectra_t_[i] : spectra_c_[i], out);
      if (out.data != reinterpret_cast<uchar*>(q.col(i).data()))
        throw std::logic_error("graspability::EigenEngine: correlator reallocated its output");
    });
  }

  void responses(
      const HandState& state,
      const std::function<void(int, const cv::Mat&, const cv::Mat&)>& sink) const override {
    if (q_t_.empty()) return;
    // Per-thread scratch: responses() runs concurrently for different states.
    thread_local Eigen::VectorXf delta_t, delta_c;
    thread_local cv::Mat t_map, c_map;
    model_t_->evaluate(state.opening_width_m, state.angle_rad, delta_t);
    model_c_->evaluate(state.opening_width_m, state.angle_rad, delta_c);
    const Eigen::Index pixels = static_cast<Eigen::Index>(rows_) * cols_;
    for (std::size_t l = 0; l < q_t_.size(); ++l) {
      t_map.create(rows_, cols_, CV_32FC1);
      c_map.create(rows_, cols_, CV_32FC1);
      // The hot loop (eq. 10): one matrix-vector product per matrix and level.
      Eigen::Map<Eigen::VectorXf>(t_map.ptr<float>(), pixels).noalias() = q_t_[l] * delta_t;
      Eigen::Map<Eigen::VectorXf>(c_map.ptr<float>(), pixels).noalias() = q_c_[l] * delta_c;
      sink(static_cast<int>(l), t_map, c_map);
    }
  }

  /// States per responsesBatch(): Q (pixels × N, tens of MB) is read once per
  /// batch instead of once per state. Up to 64 states (measured on a 214×160
  /// map: 0.83 ms per state and level at 16, 0.51 at 64), fewer on big maps so
  /// that the per-thread results (2 × pixels × batch floats) stay near 32 MB.
  int batchSize() const override {
    const double pixels = std::max(1.0, static_cast<double>(rows_) * cols_);
    return static_cast<int>(std::clamp(32.0 * (1 << 20) / (8.0 * pixels), 4.0, 64.0));
  }

  /// T' = Q_t Δ_t and C' = Q_c Δ_c for a batch: one matrix-matrix product
  /// (BLIS sgemm, or Eigen's blocked product without it) per level and matrix; column s of the
  /// result is state s's map (pixels in row-major order, so it is wrapped, not copied).
  void responsesBatch(
      const HandState* states, int count,
      const std::function<void(int, int, const cv::Mat&, const cv::Mat&)>& sink) const override {
    if (q_t_.empty() || count <= 0) return;
    thread_local Eigen::VectorXf delta;
    thread_local Eigen::MatrixXf delta_t, delta_c, r_t, r_c;
    const int nt = bank_->contact().count(), nc = bank_->collision().count();
    delta_t.resize(nt, count);
    delta_c.resize(nc, count);
    for (int i = 0; i < count; ++i) {
      model_t_->evaluate(states[i].opening_width_m, states[i].angle_rad, delta);
      delta_t.col(i) = delta;
      model_c_->evaluate(states[i].opening_width_m, states[i].angle_rad, delta);
      delta_c.col(i) = delta;
    }
    const Eigen::Index pixels = static_cast<Eigen::Index>(rows_) * cols_;
    r_t.resize(pixels, count);
    r_c.resize(pixels, count);
    for (std::size_t l = 0; l < q_t_.size(); ++l) {
      multiply(q_t_[l], delta_t, r_t);  // eq. 10 for the whole batch
      multiply(q_c_[l], delta_c, r_c);
      for (int i = 0; i < count; ++i) {
        const cv::Mat t_map(rows_, cols_, CV_32FC1, r_t.col(i).data());
        const cv::Mat c_map(rows_, cols_, CV_32FC1, r_c.col(i).data());
        sink(i, static_cast<int>(l), t_map, c_map);
      }
    }
  }

  /// r = q · delta (all column-major, r already sized).
  static void multiply(const Eigen::MatrixXf& q, const Eigen::MatrixXf& delta, Eigen::MatrixXf& r) {
#ifdef GRASPABILITY_HAVE_BLIS
    // BLIS's typed API (thread-safe; strides: row 1, column = leading dimension).
    // It takes non-const pointers but reads a, b, alpha and beta only.
    float one = 1.0f, zero = 0.0f;
    bli_sgemm(BLIS_NO_TRANSPOSE, BLIS_NO_TRANSPOSE, static_cast<dim_t>(q.rows()),
              static_cast<dim_t>(delta.cols()), static_cast<dim_t>(q.cols()), &one,
              const_cast<float*>(q.data()), 1, static_cast<inc_t>(q.rows()),
              const_cast<float*>(delta.data()), 1, static_cast<inc_t>(delta.rows()), &zero,
              r.data(), 1, static_cast<inc_t>(r.rows()));
#else
    r.noalias() = q * delta;
#endif
  }

  /// Reconstructs the window only: one small matrix-vector product per window row.
  void windowResponses(const HandState& state, int level_in_batch, const cv::Rect& window,
                       cv::Mat& t, cv::Mat& c) const override {
    detail::checkWindowArguments("graspability::EigenEngine::windowResponses", level_in_batch,
                                 static_cast<int>(q_t_.size()), window, cols_, rows_);
    thread_local Eigen::VectorXf delta_t, delta_c;
    model_t_->evaluate(state.opening_width_m, state.angle_rad, delta_t);
    model_c_->evaluate(state.opening_width_m, state.angle_rad, delta_c);
    t.create(window.height, window.width, CV_32FC1);
    c.create(window.height, window.width, CV_32FC1);
    const Eigen::MatrixXf& qt = q_t_[level_in_batch];
    const Eigen::MatrixXf& qc = q_c_[level_in_batch];
    for (int r = 0; r < window.height; ++r) {
      const Eigen::Index first = static_cast<Eigen::Index>(window.y + r) * cols_ + window.x;
      Eigen::Map<Eigen::VectorXf>(t.ptr<float>(r), window.width).noalias() =
          qt.middleRows(first, window.width) * delta_t;
      Eigen::Map<Eigen::VectorXf>(c.ptr<float>(r), window.width).noalias() =
          qc.middleRows(first, window.width) * delta_c;
    }
  }

  double contactArea(const HandState& state) const override {
    Eigen::VectorXf delta;
    model_t_->evaluate(state.opening_width_m, state.angle_rad, delta);
    return static_cast<double>(template_sums_t_.dot(delta));
  }

 private:
  std::shared_ptr<const EigenBank> bank_;
  EigenfunctionKind kind_;
  std::unique_ptr<EigenfunctionModel> model_t_, model_c_;
  Eigen::VectorXf template_sums_t_;  // Σ_pixels u_ti
  std::unique_ptr<FftCorrelator> correlator_;
  std::vector<FftCorrelator::Spectrum> spectra_t_,
      spectra_c_;                           // eigen templates, current padded size
  std::vector<Eigen::MatrixXf> q_t_, q_c_;  // per level: (rows·cols) × N
  int rows_ = 0, cols_ = 0;
};

}  // namespace

std::unique_ptr<ResponseEngine> makeEigenEngine(std::shared_ptr<const EigenBank> bank,
                                                EigenfunctionKind kind, int fit_order_j,
                                                int fit_order_k) {
  if (!bank) throw std::invalid_argument("graspability::makeEigenEngine: the bank is null");
  return std::make_unique<EigenEngine>(std::move(bank), kind, fit_order_j, fit_order_k);
}

}  // namespace graspability
