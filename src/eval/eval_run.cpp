/// @file eval/eval_run.cpp
/// @brief The detection runs of `graspability eval` (eval/eval_run.h).

#include "eval/eval_run.h"

#include "detail/format.h"
#include "detect/detect_options.h"
#include "ranking/grasp_verifier.h"

#include <graspability/graspability_estimation.h>
#include <graspability/io/io.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <locale>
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
    if (!detail::parseFiniteNumbers(value_, count, out)) fail(expected);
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

/// Options of the table that are not estimator settings, and why eval refuses them.
const char* refusalOf(const std::string& keyword) {
  if (keyword == "mask" || keyword == "background") {
    return "the ground truth is never an input of detection, and eval gives none";
  }
  if (keyword == "roi" || keyword == "camera_pose" || keyword == "tcp_offset_mm" ||
      keyword == "pregrasp_mm") {
    return "eval measures camera-frame grasps on the whole capture";
  }
  if (keyword.empty())
    return "an input or output flag of detect (a manifest entry's key sets "
           "intrinsics and depth_scale)";
  return nullptr;
}

/// The option of a flag name as the manifest or --detect gives it: "top",
/// "resolution-mm", "resolution_mm" or "--resolution-mm".
const DetectOption* findOption(std::string name) {
  while (!name.empty() && name.front() == '-') name.erase(name.begin());
  for (const std::string& candidate : {"--" + name, name}) {
    try {
      return &detectOption(candidate);
    } catch (const std::out_of_range&) {
    }
  }
  return nullptr;
}

/// Sets one Object option eval accepts (approach, sensor origin, fit order).
void setObject(DetectValues& v, const DetectOption& option, const FlagValue& value) {
  if (option.keyword == "approach") {
    if (approachModeNamed(value.text(), v.approach_mode)) {
      v.approach = Eigen::Vector3d(0, 0, 1);
    } else {
      const std::vector<double> a = value.numbers(3, "default, camera, auto, gravity or X,Y,Z");
      v.approach_mode = ApproachMode::Fixed;
      v.approach = Eigen::Vector3d(a[0], a[1], a[2]);
      if (!(v.approach.norm() > 1e-9)) value.fail("a non-zero vector");
    }
  } else if (option.keyword == "sensor_origin") {
    const std::vector<double> p = value.numbers(3, "X,Y,Z in metres");
    v.sensor_origin_m = Eigen::Vector3d(p[0], p[1], p[2]);
  } else if (option.keyword == "fit_order") {
    const std::vector<double> jk = value.numbers(2, "J,K");
    if (jk[0] != std::floor(jk[0]) || jk[1] != std::floor(jk[1]) || jk[0] < 0 || jk[0] > 20 ||
        jk[1] < 0 || jk[1] > 60) {
      value.fail("J,K with integers J in [0, 20] and K in [0, 60]");
    }
    v.eigen.fit_order_j = static_cast<int>(jk[0]);
    v.eigen.fit_order_k = static_cast<int>(jk[1]);
  } else {
    value.fail("a value eval can set");
  }
}

void setOption(DetectValues& v, const DetectOption& option, const FlagValue& value) {
  const std::string range = "in [" + optionNumber(option.range.min) + ", " +
                            optionNumber(option.range.max) + "]" +
                            (option.unit.empty() ? "" : " " + option.unit);
  switch (option.type) {
    case OptionType::Number: {
      const double x = value.number();
      if (!option.range.contains(x)) value.fail("a number " + range);
      v.*option.number = x;
      break;
    }
    case OptionType::Integer: {
      const int x = value.integer();
      if (!option.range.contains(x)) value.fail("an integer " + range);
      v.*option.integer = x;
      break;
    }
    case OptionType::Switch:
      v.*option.flag_field = value.boolean();
      break;
    case OptionType::Choice: {
      std::string names;
      for (const std::string& c : option.choices) {
        if (c == value.text()) return option.choose(v, c);
        names += (names.empty() ? "" : ", ") + c;
      }
      value.fail("one of " + names);
    }
    case OptionType::Text:
      if (!option.text) value.fail("a value eval can set");
      v.*option.text = value.text();
      break;
    case OptionType::Object:
      setObject(v, option, value);
      break;
  }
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
  for (const DetectOption& o : detectOptions()) {
    if (refusalOf(o.keyword)) continue;
    names += (names.empty() ? "" : ", ") + o.flagName().substr(2);
  }
  return names;
}

void applyDetectFlags(DetectValues& values, const DetectFlags& flags, const std::string& context) {
  std::vector<std::string> given;
  for (const auto& [flag, value] : flags) {
    std::string name = flag;
    std::string text = value;
    if (name == "no-refine" || name == "--no-refine") {  // the negated switch of --refine
      name = "refine";
      text = FlagValue(context, flag, value).boolean() ? "false" : "true";
    }
    const DetectOption* option = findOption(name);
    if (!option) {
      throw std::runtime_error(context + ": unknown detect flag '" + flag +
                               "' (eval accepts: " + detectFlagNames() + ")");
    }
    if (const char* why = refusalOf(option->keyword)) {
      throw std::runtime_error(context + ": detect flag '" + flag + "' is not accepted by eval (" +
                               why + ")");
    }
    setOption(values, *option, FlagValue(context, flag, text));
    given.push_back(option->flagName());
  }
  if (const DetectOption* misplaced = firstMisplacedOption(values.method, given)) {
    throw std::runtime_error(context + ": detect flag '" + misplaced->flagName().substr(2) +
                             "' does not apply to method " + toString(values.method));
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
    DetectValues settings;
    applyDetectFlags(settings, global, "detect flags");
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
      const GraspCheck check = verifier.check(grasps[i]);
      result.grasps[i].finger_points = check.finger_points;
      result.grasps[i].gap_points = check.gap_points;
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
