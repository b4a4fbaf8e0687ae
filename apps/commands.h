#pragma once
// Subcommands of the `graspability` tool. Each adds itself to the CLI11 app;
// its callback throws std::exception on failure (main prints
// "graspability: error: ..." and exits 1; CLI11 usage errors exit 2).
#include <CLI/CLI.hpp>

#include <cstddef>
#include <map>
#include <string>

namespace graspability {
class HandModel;
}

namespace graspability::cli {

/// Common flags of every subcommand.
struct GlobalOptions {
  bool quiet = false;    ///< no progress on stderr
  bool verbose = false;  ///< stage timings on stderr
};

/// `--hand` values: a hand YAML file, or the name of a shipped hand
/// ("parallel_wide", "parallel_wide.yaml") looked up in the installed
/// share/graspability/hands (next to the binary's bin/) and, for a build-tree
/// binary, the source tree's hands/: loadHandByNameOrFile() of
/// hand/hand_lookup.h, which the Python module's hand= shares.
/// @throws std::runtime_error naming the value and the shipped names.
HandModel loadHandArgument(const std::string& arg);

/// What one `detect` run measured (for `bench --latency`), in seconds.
struct DetectTimes {
  double load_s = 0;     ///< reading the input (and any background), fitting its image projection
  double compute_s = 0;  ///< GraspabilityEstimation::compute(): projection to ranking
  double output_s = 0;   ///< the JSON and the other outputs asked for, written
  std::map<std::string, double> stages;  ///< GraspabilityEstimation::getStageTimes()
  std::size_t grasps = 0;
};

/// `times`: where each run of the command records its times (the grasp
/// table is then not printed); null for the command line.
void addDetectCommand(CLI::App& app, const GlobalOptions& global, DetectTimes* times = nullptr);
void addSynthCommand(CLI::App& app, const GlobalOptions& global);
void addBankCommand(CLI::App& app, const GlobalOptions& global);
void addBenchCommand(CLI::App& app, const GlobalOptions& global);
void addEvalCommand(CLI::App& app, const GlobalOptions& global);

}  // namespace graspability::cli
