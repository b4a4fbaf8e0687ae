/// @file eval/eval_run.cpp
/// @brief The detection runs of `graspability eval` (eval/eval_run.h).

#include "eval/eval_run.h"

#include <graspability/graspability_estimation.h>
#include <graspability/io/io.h>
#include <graspability/ranking/grasp_verifier.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <functional>
#include <locale>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability::eval {
namespace {

/// Parses one value of a flag; `fail` throws the flag's message.
class FlagValue {
 public:
  FlagValue(std::string context, std::string flag, std::string value)
      : context_(std::move(context)), flag_(std::move(flag)), value_(std::move(value)) {}
  [[noreturn]] void fail(const std::string& expected) const {
    throw std::runtime_error(context_ + ": detect flag '" + flag_ + "': '" + value_ + "' is not " +
                             expected);
  }
  std::vector<double> numbers(std::size_t count, const std::string& expected) const {
    std::vector<double> out;
    std::stringstream in(value_);
    in.imbue(std::locale::classic());
    std::string tok;
    while (std::getline(in, tok, ',')) {
      std::istringstream t(tok);
      t.imbue(std::locale::classic());
      double v = 0;
      t >> v;
      if (t.fail() || !(t >> std::ws).eof() || !std::isfinite(v)) fail(expected);
      out.push_back(v);
    }
    if (out.size() != count) fail(expected);
    return out;
  }
  double number() const { return numbers(1, "a number")[0]; }
  int integer() const {
    const double v = number();
    if (v != std::floor(v) || std::fabs(v) > 1e9) fail("an integer");
    return static_cast<int>(v);
  }
  bool boolean() const {
    if (value_ == "true" || value_ == "on" || value_ == "yes" || value_ == "1") return true;
    if (value_ == "false" || value_ == "off" || value_ == "no" || value_ == "0") return false;
    fail("true or false");
  }
  const std::string& text() const { return value_; }

 private:
  std::string context_, flag_, value_;
};

using Setter = std::function<void(DetectSettings&, const FlagValue&)>;

const std::map<std::string, Setter>& setters() {
  static const std::map<std::string, Setter> table = {
      {"method",
       [](DetectSettings& s, const FlagValue& v) {
         try {
           s.method = methodFromString(v.text());
         } catch (const std::exception&) {
           v.fail("a method (exact, exact-fft, eigen-grid, eigen-linear, eigen-fit)");
         }
       }},
      {"resolution-mm",
       [](DetectSettings& s, const FlagValue& v) { s.resolution_mm = v.number(); }},
      {"width-step-mm",
       [](DetectSettings& s, const FlagValue& v) { s.width_step_mm = v.number(); }},
      {"angle-step-deg",
       [](DetectSettings& s, const FlagValue& v) { s.angle_step_deg = v.number(); }},
      {"level-step-mm",
       [](DetectSettings& s, const FlagValue& v) { s.level_step_mm = v.number(); }},
      {"max-levels", [](DetectSettings& s, const FlagValue& v) { s.max_levels = v.integer(); }},
      {"threads", [](DetectSettings& s, const FlagValue& v) { s.threads = v.integer(); }},
      {"unknown",
       [](DetectSettings& s, const FlagValue& v) {
         if (v.text() == "ceiling") {
           s.unknown = UnknownCells::ShadowCeiling;
         } else if (v.text() == "obstacle") {
           s.unknown = UnknownCells::Obstacle;
         } else if (v.text() == "free") {
           s.unknown = UnknownCells::Free;
         } else {
           v.fail("ceiling, obstacle or free");
         }
       }},
      {"min-contact-mm2",
       [](DetectSettings& s, const FlagValue& v) { s.min_contact_mm2 = v.number(); }},
      {"min-contact-ratio",
       [](DetectSettings& s, const FlagValue& v) { s.min_contact_ratio = v.number(); }},
      {"container",
       [](DetectSettings& s, const FlagValue& v) {
         if (v.text() != "auto" && v.text() != "none") v.fail("auto or none");
         s.container = v.text() == "auto";
       }},
      {"sensor-origin",
       [](DetectSettings& s, const FlagValue& v) {
         const std::vector<double> p = v.numbers(3, "X,Y,Z in metres");
         s.sensor_origin_m = Eigen::Vector3d(p[0], p[1], p[2]);
       }},
      {"top", [](DetectSettings& s, const FlagValue& v) { s.top = v.integer(); }},
      {"nms-distance-mm",
       [](DetectSettings& s, const FlagValue& v) { s.nms_distance_mm = v.number(); }},
      {"approach",
       [](DetectSettings& s, const FlagValue& v) {
         if (v.text() == "auto") {
           s.approach_mode = ApproachMode::SupportPlane;
         } else if (v.text() == "camera") {
           s.approach_mode = ApproachMode::Fixed;
           s.approach = Eigen::Vector3d(0, 0, 1);
         } else {
           const std::vector<double> a = v.numbers(3, "camera, auto or X,Y,Z");
           s.approach_mode = ApproachMode::Fixed;
           s.approach = Eigen::Vector3d(a[0], a[1], a[2]);
           if (!(s.approach.norm() > 1e-9)) v.fail("a non-zero vector");
         }
       }},
      {"fill-holes", [](DetectSettings& s, const FlagValue& v) { s.fill_holes = v.integer(); }},
      {"refine", [](DetectSettings& s, const FlagValue& v) { s.refine = v.boolean(); }},
      {"refine-width-mm",
       [](DetectSettings& s, const FlagValue& v) { s.refine_width_mm = v.number(); }},
      {"refine-angle-deg",
       [](DetectSettings& s, const FlagValue& v) { s.refine_angle_deg = v.number(); }},
      {"max-work", [](DetectSettings& s, const FlagValue& v) { s.max_work = v.number(); }},
      {"max-memory-mb",
       [](DetectSettings& s, const FlagValue& v) { s.max_memory_mb = v.number(); }},
      {"bank", [](DetectSettings& s, const FlagValue& v) { s.bank = v.text(); }},
      {"contribution-ratio",
       [](DetectSettings& s, const FlagValue& v) { s.contribution_ratio = v.number(); }},
      {"eigen-count", [](DetectSettings& s, const FlagValue& v) { s.eigen_count = v.integer(); }},
  };
  return table;
}

/// Tints the object pixels of `truth` blue on `overlay` (an integer
/// up-scaling of the truth's image), so that misses can be told at a glance.
void tintTruth(cv::Mat& overlay, const cv::Mat& truth) {
  if (overlay.empty() || truth.empty()) return;
  cv::Mat big;
  cv::resize(truth, big, overlay.size(), 0, 0, cv::INTER_NEAREST);
  cv::Mat tinted;
  cv::addWeighted(overlay, 0.65, cv::Mat(overlay.size(), overlay.type(), cv::Scalar(255, 120, 0)),
                  0.35, 0.0, tinted);
  tinted.copyTo(overlay, big);
}

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::string detectFlagNames() {
  std::string names;
  for (const auto& [name, setter] : setters()) names += (names.empty() ? "" : ", ") + name;
  return names;
}

void applyDetectFlags(DetectSettings& settings, const DetectFlags& flags,
                      const std::string& context) {
  for (const auto& [flag, value] : flags) {
    const auto it = setters().find(flag);
    if (it == setters().end()) {
      throw std::runtime_error(context + ": unknown detect flag '" + flag +
                               "' (eval accepts: " + detectFlagNames() + ")");
    }
    it->second(settings, FlagValue(context, flag, value));
  }
}

CaptureResult evaluateCapture(const ManifestEntry& entry, const DetectFlags& global,
                              const HandModel& hand, cv::Mat* overlay) {
  const auto t0 = std::chrono::steady_clock::now();
  CaptureResult result;
  result.name = entry.name;
  result.family = entry.family;
  result.input = entry.input;
  if (overlay) *overlay = cv::Mat();
  try {
    DetectSettings settings;
    applyDetectFlags(settings, global, "eval --detect");
    applyDetectFlags(settings, entry.detect, "capture '" + entry.name + "'");
    const pcl::PointCloud<pcl::PointXYZ>::Ptr cloud =
        loadCloud(entry.input, entryInputOptions(entry));
    const cv::Mat truth = loadTruthMask(entry, *cloud);
    result.truth_pixels = cv::countNonZero(truth);
    const ImageProjection projection = entryProjection(entry, *cloud);

    GraspabilityEstimation<pcl::PointXYZ> est;
    est.setInputCloud(cloud);
    est.setHand(hand);
    configureEstimation(est, settings);
    std::vector<Grasp> grasps;
    const auto t_detect = std::chrono::steady_clock::now();
    const bool ok = est.compute(grasps);
    result.detect_s = secondsSince(t_detect);
    result.threads = est.getWorkEstimate().threads;
    if (!ok) throw std::runtime_error("detection failed on '" + entry.input + "'");

    result.grasps = countHits(grasps, projection, truth);
    const GraspVerifier verifier(cloud, nullptr, hand, 0.0);
    for (std::size_t i = 0; i < grasps.size(); ++i) {
      result.grasps[i].finger_points = verifier.check(grasps[i]).finger_points;
    }
    if (overlay && projection.valid()) {
      *overlay = renderCameraOverlay(*cloud, projection, grasps, hand);
      tintTruth(*overlay, truth);
    }
  } catch (const std::exception& e) {
    result.error = e.what();
    result.grasps.clear();
  }
  result.total_s = secondsSince(t0);
  return result;
}

}  // namespace graspability::eval
