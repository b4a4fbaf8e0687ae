#pragma once
/// @file method.h
/// @brief The response engines by name (`detect --method`) and the factory
///        of every engine: exact (search/exact_engine.h) and the eigen
///        engines (eigen/eigen_engine.h).

#include <graspability/eigen/eigen_options.h>
#include <graspability/progress.h>

#include <memory>
#include <string>
#include <vector>

namespace graspability {

class HandModel;
class ResponseEngine;

/// The engines `detect --method` offers. Exact: the fastest exact engine for
/// the hand (box sums for a hand of supportsBoxEngine(), else FFT); ExactFft:
/// the FFT engine whatever the hand (Domae et al.), e.g. to compare the two.
enum class Method { Exact, ExactFft, EigenGrid, EigenLinear, EigenFit };

/// "exact", "exact-fft", "eigen-grid", "eigen-linear", "eigen-fit".
std::string toString(Method method);
/// The names toString() gives, in the enum's order (CLI and Python choices).
std::vector<std::string> methodNames();
/// Whether `method` runs an eigen-template engine (needs a bank).
bool isEigenMethod(Method method);
/// @throws std::invalid_argument naming the value and the choices.
Method methodFromString(const std::string& name);

/// The default on-disk folder of the bank cache: $GRASPABILITY_CACHE_DIR if
/// set, else $XDG_CACHE_HOME/graspability/banks, else
/// $HOME/.cache/graspability/banks; "" when none of them is set.
std::string bankCacheFolder();

/// What the bank cache did since the process started (or clearBankCache()).
struct BankCacheStats {
  int memory_hits = 0;     ///< banks reused from memory
  int disk_hits = 0;       ///< banks loaded from the cache folder (checksum verified)
  int builds = 0;          ///< banks built (a miss, or a cache file that failed to load)
  int rejected_files = 0;  ///< cache files that failed to load or did not match, rebuilt
};
BankCacheStats bankCacheStats();
/// Forgets the in-memory banks and the statistics (the files stay).
void clearBankCache();

/// Any engine: Exact ignores `eigen`; the eigen methods load `eigen.bank_path`
/// or get a bank for (hand, resolution_m, eigen.bank's training grid and
/// ratio): from the process's memory, else from the cache folder
/// (`<key>.bank`, key = a hash of the hand's YAML, those options, the bank
/// format and the library version; a file whose checksum, hand or resolution does not match is
/// rebuilt and replaced), else built, then kept in both. eigen.use_cache =
/// false always builds.
/// @throws std::runtime_error if a bank file does not match the hand or resolution
///         (the message names both), or cannot be loaded.
/// `progress`, if set, receives EigenBank::build()'s stage "bank" when an
/// eigen engine builds its bank (not for a bank file or the exact engine).
std::unique_ptr<ResponseEngine> makeEngine(Method method, const HandModel& hand,
                                           double resolution_m,
                                           const EigenEngineOptions& eigen = {},
                                           const ProgressCallback& progress = {});

}  // namespace graspability
