/// @file search/exact_engine.cpp
/// @brief Exact FGE engine (Domae et al. 2014): every state's contact and
///        collision templates are rendered and correlated with the level
///        masks by FFT; each mask is transformed once per batch of levels.

#include <graspability/search/exact_engine.h>
#include <graspability/templates/template_bank.h>

#include "search/engine_checks.h"
#include "search/fft_correlator.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability {
namespace {

using detail::FftCorrelator;

class ExactEngine final : public ResponseEngine {
 public:
  ExactEngine(const HandModel& hand, double resolution_m) : bank_(hand, resolution_m) {}

  std::string name() const override { return "exact"; }
  int padPx() const override { return bank_.radius_px(); }
  double resolution_m() const override { return bank_.resolution_m(); }

  void setLevels(const std::vector<LevelMasks>& levels) override {
    const int size = bank_.size_px();
    const cv::Size padded = detail::checkLevelBatch("ExactEngine", levels, size, padPx());
    if (levels.empty()) {
      contact_spectra_.clear();
      collision_spectra_.clear();
      masks_.clear();
      return;
    }
    if (!correlator_ || correlator_->paddedSize() != padded) {
      // FFTW_ESTIMATE: plans (and so the float results) do not depend on timing measurements.
      correlator_ = std::make_unique<FftCorrelator>(padded, size);
    }
    contact_spectra_.resize(levels.size());
    collision_spectra_.resize(levels.size());
    masks_.assign(levels.begin(), levels.end());  // shallow: cv::Mat shares the data
    for (std::size_t i = 0; i < levels.size(); ++i) {
      correlator_->transformImage(levels[i].contact, contact_spectra_[i]);
      correlator_->transformImage(levels[i].collision, collision_spectra_[i]);
    }
  }

  void responses(const HandState& state,
                 const std::function<void(int, const cv::Mat&, const cv::Mat&)>& sink) const override {
    if (contact_spectra_.empty()) return;
    // Per-thread scratch: responses() runs concurrently for different states.
    thread_local cv::Mat contact_tmpl, collision_tmpl, t_map, c_map;
    thread_local FftCorrelator::Spectrum contact_spec, collision_spec;
    bank_.render(state, contact_tmpl, collision_tmpl);
    correlator_->transformTemplate(contact_tmpl, contact_spec);
    correlator_->transformTemplate(collision_tmpl, collision_spec);
    for (std::size_t i = 0; i < contact_spectra_.size(); ++i) {
      correlator_->correlate(contact_spectra_[i], contact_spec, t_map);
      correlator_->correlate(collision_spectra_[i], collision_spec, c_map);
      sink(static_cast<int>(i), t_map, c_map);
    }
  }

  /// Correlates the state's templates with the masks under the window only
  /// (cv::filter2D on the window plus the template's extent; OpenCV switches to
  /// a DFT for large kernels), instead of two full-map inverse FFTs: the
  /// refinement's exact polish evaluates many single states on small windows.
  void windowResponses(const HandState& state, int level_in_batch, const cv::Rect& window,
                       cv::Mat& t, cv::Mat& c) const override {
    const int size = bank_.size_px();
    const int n_levels = static_cast<int>(masks_.size());
    const int cols = n_levels > 0 ? masks_.front().contact.cols - size + 1 : 0;
    const int rows = n_levels > 0 ? masks_.front().contact.rows - size + 1 : 0;
    detail::checkWindowArguments("graspability::ExactEngine::windowResponses", level_in_batch,
                                 n_levels, window, cols, rows);
    const LevelMasks& level = masks_[level_in_batch];
    thread_local cv::Mat contact_tmpl, collision_tmpl, full;
    bank_.render(state, contact_tmpl, collision_tmpl);
    // Map cell p looks at padded cells p .. p + size − 1: the crop covers the
    // window plus the template's extent, and an anchor at the kernel's corner
    // makes filter2D's output (i, j) = Σ K(u, v) crop(i + u, j + v) — the
    // correlation T(p) = Σ_t H(t) O(p + t) — without touching the border.
    const cv::Rect crop(window.x, window.y, window.width + size - 1, window.height + size - 1);
    const cv::Rect out(0, 0, window.width, window.height);
    cv::filter2D(level.contact(crop), full, CV_32F, contact_tmpl, cv::Point(0, 0), 0.0,
                 cv::BORDER_CONSTANT);
    full(out).copyTo(t);
    cv::filter2D(level.collision(crop), full, CV_32F, collision_tmpl, cv::Point(0, 0), 0.0,
                 cv::BORDER_CONSTANT);
    full(out).copyTo(c);
  }

  double contactArea(const HandState& state) const override {
    const TemplatePair pair = bank_.render(state);
    return cv::sum(pair.contact)[0];
  }

 private:
  TemplateBank bank_;
  std::unique_ptr<FftCorrelator> correlator_;
  std::vector<FftCorrelator::Spectrum> contact_spectra_, collision_spectra_;
  std::vector<LevelMasks> masks_;  // the current batch (for windowResponses)
};

}  // namespace

std::unique_ptr<ResponseEngine> makeExactEngine(const HandModel& hand, double resolution_m) {
  return std::make_unique<ExactEngine>(hand, resolution_m);
}

bool isExactEngine(const ResponseEngine& engine) {
  return dynamic_cast<const ExactEngine*>(&engine) != nullptr;
}

}  // namespace graspability
