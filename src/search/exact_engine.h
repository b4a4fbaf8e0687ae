#pragma once
/// @file search/exact_engine.h
/// @brief The exact engine (Domae et al. 2014) and its factory.

#include <graspability/hand/hand_model.h>
#include "search/response_engine.h"

#include <memory>

namespace graspability {

/// Exact FGE engine: every template rendered and transformed by FFT
/// (real-to-complex, FFTW), multiplied with the shared transform of each mask.
std::unique_ptr<ResponseEngine> makeExactEngine(const HandModel& hand, double resolution_m);

/// Whether makeBoxEngine() accepts `hand`: two fingers facing each other
/// (directions φ and φ + π), each an axis-aligned rectangle in its own frame
/// outside the gap, with equal contact breadths (HandModel::parallel() and
/// hand files of that shape).
bool supportsBoxEngine(const HandModel& hand);

/// Exact FGE by box sums (integral images) on masks turned once per angle:
/// for hands of supportsBoxEngine(), T and C of every opening are a few
/// lookups per cell, independent of the template size. Agrees with the FFT
/// engine within the rasterisation difference (the masks are resampled onto
/// the turned grid, nearest cell; equal at angles that are multiples of 90°);
/// windowResponses() (the refinement) is exact like the FFT engine's.
/// @throws std::invalid_argument for a hand supportsBoxEngine() refuses.
std::unique_ptr<ResponseEngine> makeBoxEngine(const HandModel& hand, double resolution_m);

/// Whether `engine` is an exact engine (FFT or box sums; by type, not by name()).
bool isExactEngine(const ResponseEngine& engine);

}  // namespace graspability
