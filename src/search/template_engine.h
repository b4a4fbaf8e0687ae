#pragma once
/// @file search/template_engine.h
/// @brief Private: what the two exact engines share (fft_engine.cpp,
///        box_engine.cpp): TemplateEngine, their base, which renders the
///        templates with exact area coverage (TemplateBank) and correlates
///        the refinement's windows directly with them, and nonzeroBox().

#include <graspability/hand/hand_model.h>
#include "search/level_masks.h"
#include "search/response_engine.h"
#include <graspability/templates/template_bank.h>

#include <opencv2/core.hpp>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <map>
#include <mutex>
#include <utility>
#include <vector>

namespace graspability::detail {

/// The bounding box of the cells of `m` (CV_32F) that are not 0 (NaN counts as not 0).
cv::Rect nonzeroBox(const cv::Mat& m);

/// What the exact engines share: the templates rendered with exact area
/// coverage (TemplateBank), the current batch of masks, and windows
/// correlated directly with the rendered templates (windowResponses()), so the
/// refinement's windows are exact whichever exact engine ran the search.
class TemplateEngine : public ResponseEngine {
 public:
  /// An exact engine on the templates of `bank`: `traits` are the engine's
  /// own (name, level batch), their pad_px and resolution_m the bank's.
  TemplateEngine(TemplateBank bank, EngineTraits traits);

  /// Correlates the state's templates with the masks under the window only,
  /// instead of two full-map inverse FFTs: the refinement's exact polish
  /// evaluates many single states on small windows. A template is mostly runs
  /// of one value along its rows (the inside of each region, 1) and a rim of
  /// partly covered cells, so the correlation is taken as row prefix sums of
  /// the masks over each run plus the rim's cells one by one (correlateRuns()).
  void windowResponses(const HandState& state, int level_in_batch, const cv::Rect& window,
                       cv::Mat& t, cv::Mat& c) const override;

  /// T where the template can reach a contact cell (0 elsewhere), then C only
  /// in each row's span of cells whose T reaches the bar: every cell of T and
  /// C that is computed is summed as in windowResponses() (the same runs in
  /// the same order), so B is bit for bit the binarised one.
  void windowGraspable(const HandState& state, int level_in_batch, const cv::Rect& window,
                       float contact_bar, float collision_tolerance, cv::Mat& b) const override;

  /// The gap's area in cells (the sum of the rendered contact template),
  /// remembered per state: the search asks for every state's contact bar once
  /// per level batch, and the refinement once per window.
  double contactArea(const HandState& state) const override;

 protected:
  /// The mask crops a window reads and the state's templates (rendered into
  /// per-thread scratch), after checking the arguments.
  struct WindowInput {
    cv::Mat contact, collision;
    const cv::Mat* contact_tmpl;
    const cv::Mat* collision_tmpl;
  };
  WindowInput windowInput(const char* where, const HandState& state, int level_in_batch,
                          const cv::Rect& window) const;

  /// A state's templates as bank_.render() makes them, in the calling
  /// thread's cache of the last kCachedTemplates states of any engine (keyed
  /// by the engine's id_, unique per instance, and the state's exact
  /// doubles, bit for bit): the refinement asks for a state's contact area and then its
  /// window, and comes back to a state for other levels and candidates. An
  /// entry stays valid until kCachedTemplates other states are rendered by the
  /// thread. Non-finite states are not cached (render() refuses them).
  struct CachedTemplates {
    std::uint64_t engine = 0;  // 0: empty
    double width_m = 0, angle_rad = 0;
    cv::Mat contact, collision;
  };
  static constexpr int kCachedTemplates = 8;
  static bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
  const CachedTemplates& templatesOf(const HandState& state) const;

  static constexpr std::size_t kMaxCachedAreas = 1 << 16;
  mutable std::mutex area_mutex_;
  mutable std::map<std::pair<double, double>, double> areas_;
  TemplateBank bank_;
  static inline std::atomic<std::uint64_t> next_id_{1};
  const std::uint64_t id_;         ///< this instance's key in templatesOf()'s caches
  std::vector<LevelMasks> masks_;  // the current batch (shallow: cv::Mat shares the data)
};

}  // namespace graspability::detail
