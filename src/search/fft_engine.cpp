/// @file search/fft_engine.cpp
/// @brief The FFT engine (Domae et al. 2014; makeExactEngine(),
///        search/exact_engine.h): every state's contact and collision
///        templates are rendered and correlated with the level masks by
///        FFT; each mask is transformed once per batch of levels. Its
///        windows (the refinement) are TemplateEngine's (template_engine.h).

#include "search/exact_engine.h"
#include <graspability/templates/template_bank.h>

#include "search/engine_checks.h"
#include "search/fft_correlator.h"
#include "search/scoring.h"
#include "search/template_engine.h"

#include <opencv2/core.hpp>

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace graspability {
namespace {

using detail::FftCorrelator;
using detail::nonzeroBox;
using detail::TemplateEngine;

/// FFT engine: every state's templates transformed and multiplied with the
/// shared transform of each mask.
class ExactEngine final : public TemplateEngine {
 public:
  ExactEngine(const HandModel& hand, double resolution_m)
      : TemplateEngine(TemplateBank(hand, resolution_m), fftTraits()) {}

  void setLevels(const std::vector<LevelMasks>& levels) override {
    const int size = bank_.size_px();
    const cv::Size padded = detail::checkLevelBatch("ExactEngine", levels, size, padPx());
    if (levels.empty()) {
      contact_spectra_.clear();
      collision_spectra_.clear();
      contact_empty_.clear();
      masks_.clear();
      return;
    }
    if (!correlator_ || correlator_->paddedSize() != padded) {
      // FFTW_ESTIMATE: plans (and so the float results) do not depend on timing measurements.
      correlator_ = std::make_unique<FftCorrelator>(padded, size);
    }
    contact_spectra_.resize(levels.size());
    collision_spectra_.resize(levels.size());
    masks_.assign(levels.begin(), levels.end());
    contact_empty_.resize(levels.size());
    for (std::size_t i = 0; i < levels.size(); ++i)
      contact_empty_[i] = nonzeroBox(levels[i].contact).empty() ? 1 : 0;
    for (std::size_t i = 0; i < levels.size(); ++i) {
      correlator_->transformImage(levels[i].contact, contact_spectra_[i]);
      correlator_->transformImage(levels[i].collision, collision_spectra_[i]);
    }
  }

  void responses(
      const HandState& state,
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

  /// The default's B (responses() binarised), but C's inverse transform only
  /// for the maps where some cell's T reaches the bar (elsewhere B is empty
  /// whatever C is), and T's not on a level without a contact cell (T is 0
  /// there: the transform of a zero mask is exactly zero) when the bar is
  /// above 0. The maps computed are those of responses(), so B is too.
  void graspableBatch(
      const HandState* states, int count, const float* contact_bars, float collision_tolerance,
      const std::function<void(int, int, const GraspableMap&)>& sink) const override {
    if (contact_spectra_.empty()) return;
    thread_local cv::Mat contact_tmpl, collision_tmpl, t_map, c_map, binary;
    thread_local FftCorrelator::Spectrum contact_spec, collision_spec;
    GraspableMap empty;
    empty.size = masks_.front().contact.size() - cv::Size(bank_.size_px() - 1, bank_.size_px() - 1);
    for (int s = 0; s < count; ++s) {
      const float bar = contact_bars[s];
      bank_.render(states[s], contact_tmpl, collision_tmpl);
      correlator_->transformTemplate(contact_tmpl, contact_spec);
      bool collision_ready = false;
      for (std::size_t i = 0; i < contact_spectra_.size(); ++i) {
        if (bar > 0.0f && contact_empty_[i]) {
          sink(s, static_cast<int>(i), empty);
          continue;
        }
        correlator_->correlate(contact_spectra_[i], contact_spec, t_map);
        bool reaches = false;
        for (int r = 0; r < t_map.rows && !reaches; ++r) {
          const float* t = t_map.ptr<float>(r);
          for (int k = 0; k < t_map.cols; ++k) reaches |= t[k] >= bar;
        }
        if (!reaches) {
          sink(s, static_cast<int>(i), empty);
          continue;
        }
        if (!collision_ready) {
          correlator_->transformTemplate(collision_tmpl, collision_spec);
          collision_ready = true;
        }
        correlator_->correlate(collision_spectra_[i], collision_spec, c_map);
        GraspableMap map;
        detail::binariseMap(t_map, c_map, bar, collision_tolerance, binary, map);
        sink(s, static_cast<int>(i), map);
      }
    }
  }

 private:
  /// Six levels per batch (EngineTraits' default): the masks and their spectra, 16 bytes per
  /// padded cell and level.
  static EngineTraits fftTraits() {
    EngineTraits t;
    t.name = "exact";
    return t;
  }

  std::unique_ptr<FftCorrelator> correlator_;
  std::vector<FftCorrelator::Spectrum> contact_spectra_, collision_spectra_;
  std::vector<char> contact_empty_;  ///< per level of the batch: no contact cell at all
};

}  // namespace

std::unique_ptr<ResponseEngine> makeExactEngine(const HandModel& hand, double resolution_m) {
  return std::make_unique<ExactEngine>(hand, resolution_m);
}

}  // namespace graspability
