#pragma once
/// @file eval/eval_run.h
/// @brief Private: the detection runs of `graspability eval`: the manifest's
///        detect flags as DetectSettings (detect/detect_settings.h) and one
///        capture loaded, detected with those settings, its grasps checked
///        against the truth mask and the raw input points.

#include <graspability/eval/eval.h>
#include <graspability/hand/hand_model.h>

#include "detect/detect_options.h"

#include <opencv2/core/mat.hpp>

#include <string>

namespace graspability::eval {

/// The detect flags eval accepts (without dashes): the estimator's options of
/// the detect option table (detect/detect_options.h), not its input and
/// output flags, --roi, --camera-pose, nor --mask and --background (the
/// ground truth is never an input of detection).
std::string detectFlagNames();

/// `flags` applied in order to `values` by the detect option table: a flag's
/// name with or without dashes or its Python keyword ("top", "resolution-mm",
/// "resolution_mm"), its value in the flag's unit and checked against the
/// flag's range ("method: eigen-grid", "approach: auto", "refine: false",
/// "no-refine: true"). `context` names where the flags come from in messages.
/// @throws std::runtime_error naming `context`, the flag and the value for an
///         unknown or refused flag, a value out of its range or not of its
///         kind, or a flag of another method (bank without an eigen method).
void applyDetectFlags(DetectValues& values, const DetectFlags& flags, const std::string& context);

/// One capture: loads the input with the library's loaders (loadCloud(),
/// the entry's intrinsics and depth scale), its truth mask, runs the
/// detection with DetectSettings{} + `global` + the entry's detect flags
/// (the truth is never given to it), and checks every returned grasp on the
/// truth (countHits()) and against every input point (GraspVerifier, margin 0).
/// A failing capture gives a result with `error` set instead of throwing.
/// `overlay` (optional) receives renderCameraOverlay() of the grasps with the
/// truth's object pixels tinted blue (empty when the capture has no image
/// projection or failed).
CaptureResult evaluateCapture(const ManifestEntry& entry, const DetectFlags& global,
                              const HandModel& hand, cv::Mat* overlay = nullptr);

}  // namespace graspability::eval
