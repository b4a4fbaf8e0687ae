// The `graspability` command-line tool: subcommands detect, synth and bank.
//
// Exit codes: 0 success, 1 runtime error ("graspability: error: ..." on
// stderr), 2 usage error (CLI11 message and a hint to run --help).

#include "commands.h"

#include <exception>
#include <iostream>
#include <string>

// Set by CMakeLists.txt from project(VERSION): the one place the version is kept.
#ifndef GRASPABILITY_VERSION
#error "GRASPABILITY_VERSION is not defined: build the CLI with CMake (it sets it from project(VERSION))"
#endif

int main(int argc, char** argv) {
  CLI::App app{"Robot grasp detection on organized point clouds, depth images and bin height "
               "maps (Fast Graspability Evaluation with eigen templates)",
               "graspability"};
  app.set_version_flag("--version", std::string("graspability ") + GRASPABILITY_VERSION);
  graspability::cli::GlobalOptions global;
  CLI::Option* quiet = app.add_flag("-q,--quiet", global.quiet, "No progress messages on stderr");
  CLI::Option* verbose = app.add_flag("-v,--verbose", global.verbose, "Stage timings on stderr");
  quiet->excludes(verbose);
  app.require_subcommand(1);
  app.fallthrough();  // global flags may also follow the subcommand

  graspability::cli::addDetectCommand(app, global);
  graspability::cli::addSynthCommand(app, global);
  graspability::cli::addBankCommand(app, global);
  graspability::cli::addBenchCommand(app, global);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help, version or the usage error
    return code == 0 ? 0 : 2;
  } catch (const std::exception& e) {
    std::cerr << "graspability: error: " << e.what() << "\n";
    return 1;
  } catch (...) {
    std::cerr << "graspability: error: unknown exception\n";
    return 1;
  }
  return 0;
}
