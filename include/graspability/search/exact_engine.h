#pragma once
/// @file search/exact_engine.h
/// @brief The exact engine (Domae et al. 2014) and its factory.

#include <graspability/hand/hand_model.h>
#include <graspability/search/response_engine.h>

#include <memory>

namespace graspability {

/// Exact FGE engine: every template rendered and transformed by FFT
/// (real-to-complex, FFTW), multiplied with the shared transform of each mask.
std::unique_ptr<ResponseEngine> makeExactEngine(const HandModel& hand, double resolution_m);

/// Whether `engine` is the exact engine (by type, not by name()).
bool isExactEngine(const ResponseEngine& engine);

}  // namespace graspability
