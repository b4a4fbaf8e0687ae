/// @file search/template_engine.cpp
/// @brief TemplateEngine (template_engine.h): the exact engines' windows,
///        contact areas and template cache; nonzeroBox(); isExactEngine().

#include "search/template_engine.h"

#include "search/exact_engine.h"

#include "search/box_kernels.h"
#include "search/engine_checks.h"
#include "search/scoring.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <utility>
#include <vector>

namespace graspability {
namespace detail {

cv::Rect nonzeroBox(const cv::Mat& m) {
  int r_min = m.rows, r_max = -1, c_min = m.cols, c_max = -1;
  for (int r = 0; r < m.rows; ++r) {
    const float* row = m.ptr<float>(r);
    const float* end = row + m.cols;
    const float* first = std::find_if(row, end, [](float v) { return v != 0.0f; });
    if (first == end) continue;
    const float* last = end;
    while (*(last - 1) == 0.0f) --last;
    r_min = std::min(r_min, r);
    r_max = r;
    c_min = std::min(c_min, static_cast<int>(first - row));
    c_max = std::max(c_max, static_cast<int>(last - row) - 1);
  }
  return r_max < 0 ? cv::Rect() : cv::Rect(c_min, r_min, c_max - c_min + 1, r_max - r_min + 1);
}

namespace {

/// `traits` with the template radius and resolution of `bank`.
EngineTraits withBank(EngineTraits traits, const TemplateBank& bank) {
  traits.pad_px = bank.radius_px();
  traits.resolution_m = bank.resolution_m();
  return traits;
}

}  // namespace

TemplateEngine::TemplateEngine(TemplateBank bank, EngineTraits traits)
    : ResponseEngine(withBank(std::move(traits), bank)),
      bank_(std::move(bank)),
      id_(next_id_.fetch_add(1, std::memory_order_relaxed)) {}

void TemplateEngine::windowResponses(const HandState& state, int level_in_batch,
                                     const cv::Rect& window, cv::Mat& t, cv::Mat& c) const {
  const WindowInput in =
      windowInput("graspability::ExactEngine::windowResponses", state, level_in_batch, window);
  correlateRuns(in.contact, *in.contact_tmpl, window.size(), t, nullptr);
  correlateRuns(in.collision, *in.collision_tmpl, window.size(), c, nullptr);
}

void TemplateEngine::windowGraspable(const HandState& state, int level_in_batch,
                                     const cv::Rect& window, float contact_bar,
                                     float collision_tolerance, cv::Mat& b) const {
  const WindowInput in =
      windowInput("graspability::ExactEngine::windowGraspable", state, level_in_batch, window);
  thread_local cv::Mat t, c;
  thread_local std::vector<std::pair<int, int>> spans;
  b.create(window.size(), CV_32FC1);
  b.setTo(0.0f);
  // T(i, j) reads the contact crop at (i + u, j + v) for the template's
  // nonzero cells (u, v): away from the crop's nonzero box every term is
  // an exact 0 (0 · h, and differences of equal prefix sums), so T = 0
  // there and, with a bar above 0, B = 0. T is summed near contact only.
  const cv::Rect contact_box = nonzeroBox(in.contact);
  const cv::Rect tmpl_box = nonzeroBox(*in.contact_tmpl);
  if (contact_bar > 0.0f && (contact_box.empty() || tmpl_box.empty())) return;
  spans.assign(static_cast<std::size_t>(window.height), {0, window.width});
  if (contact_bar > 0.0f) {
    const int i0 = std::max(0, contact_box.y - (tmpl_box.y + tmpl_box.height - 1));
    const int i1 = std::min(window.height, contact_box.y + contact_box.height - tmpl_box.y);
    const int j0 = std::max(0, contact_box.x - (tmpl_box.x + tmpl_box.width - 1));
    const int j1 = std::min(window.width, contact_box.x + contact_box.width - tmpl_box.x);
    if (i0 >= i1 || j0 >= j1) return;
    for (int i = 0; i < window.height; ++i)
      spans[static_cast<std::size_t>(i)] =
          i >= i0 && i < i1 ? std::make_pair(j0, j1) : std::make_pair(0, 0);
  }
  correlateRuns(in.contact, *in.contact_tmpl, window.size(), t, &spans);
  bool any = false;
  // Then each row's span of cells whose T reaches the bar (within the
  // computed span: the rest of T is 0, below the bar).
  for (int i = 0; i < window.height; ++i) {
    auto& [j0, j1] = spans[static_cast<std::size_t>(i)];
    const float* tr = t.ptr<float>(i);
    while (j0 < j1 && !(tr[j0] >= contact_bar)) ++j0;
    while (j1 > j0 && !(tr[j1 - 1] >= contact_bar)) --j1;
    any = any || j0 < j1;
  }
  if (!any) return;
  correlateRuns(in.collision, *in.collision_tmpl, window.size(), c, &spans);
  for (int i = 0; i < window.height; ++i) {
    const auto [j0, j1] = spans[static_cast<std::size_t>(i)];
    const float* tr = t.ptr<float>(i);
    const float* cr = c.ptr<float>(i);
    float* br = b.ptr<float>(i);
    for (int j = j0; j < j1; ++j)
      br[j] = detail::graspableCell(tr[j], cr[j], contact_bar, collision_tolerance) ? 1.0f : 0.0f;
  }
}

double TemplateEngine::contactArea(const HandState& state) const {
  const std::pair<double, double> key(state.opening_width_m, state.angle_rad);
  const bool cacheable = std::isfinite(key.first) && std::isfinite(key.second);
  if (cacheable) {
    std::lock_guard<std::mutex> lock(area_mutex_);
    const auto it = areas_.find(key);
    if (it != areas_.end()) return it->second;
  }
  const double area = cv::sum(templatesOf(state).contact)[0];
  if (cacheable) {
    std::lock_guard<std::mutex> lock(area_mutex_);
    if (areas_.size() >= kMaxCachedAreas) areas_.clear();  // bounded in long-lived engines
    areas_.emplace(key, area);
  }
  return area;
}

TemplateEngine::WindowInput TemplateEngine::windowInput(const char* where, const HandState& state,
                                                        int level_in_batch,
                                                        const cv::Rect& window) const {
  const int size = bank_.size_px();
  const int n_levels = static_cast<int>(masks_.size());
  const int cols = n_levels > 0 ? masks_.front().contact.cols - size + 1 : 0;
  const int rows = n_levels > 0 ? masks_.front().contact.rows - size + 1 : 0;
  detail::checkWindowArguments(where, level_in_batch, n_levels, window, cols, rows);
  const LevelMasks& level = masks_[level_in_batch];
  const CachedTemplates& t = templatesOf(state);
  // Map cell p looks at padded cells p .. p + size − 1: the crop covers the
  // window plus the template's extent, and T(p) = Σ_t H(t) O(p + t).
  const cv::Rect crop(window.x, window.y, window.width + size - 1, window.height + size - 1);
  return {level.contact(crop), level.collision(crop), &t.contact, &t.collision};
}

const TemplateEngine::CachedTemplates& TemplateEngine::templatesOf(const HandState& state) const {
  struct Cache {
    CachedTemplates entries[kCachedTemplates];
    int next = 0;
  };
  thread_local Cache cache;
  for (const CachedTemplates& e : cache.entries) {
    if (e.engine == id_ && sameBits(e.width_m, state.opening_width_m) &&
        sameBits(e.angle_rad, state.angle_rad))
      return e;
  }
  CachedTemplates& e = cache.entries[cache.next];
  e.engine = 0;  // empty unless the render succeeds
  bank_.render(state, e.contact, e.collision);
  e.engine = id_;
  e.width_m = state.opening_width_m;
  e.angle_rad = state.angle_rad;
  cache.next = (cache.next + 1) % kCachedTemplates;
  return e;
}

}  // namespace detail

bool isExactEngine(const ResponseEngine& engine) {
  return dynamic_cast<const detail::TemplateEngine*>(&engine) != nullptr;
}

}  // namespace graspability
