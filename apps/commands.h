#pragma once
// Subcommands of the `graspability` tool. Each adds itself to the CLI11 app;
// its callback throws std::exception on failure (main prints
// "graspability: error: ..." and exits 1; CLI11 usage errors exit 2).
#include <CLI/CLI.hpp>

namespace graspability::cli {

/// Common flags of every subcommand.
struct GlobalOptions {
  bool quiet = false;    ///< no progress on stderr
  bool verbose = false;  ///< stage timings on stderr
};

void addDetectCommand(CLI::App& app, const GlobalOptions& global);
void addSynthCommand(CLI::App& app, const GlobalOptions& global);
void addBankCommand(CLI::App& app, const GlobalOptions& global);
void addBenchCommand(CLI::App& app, const GlobalOptions& global);

}  // namespace graspability::cli
