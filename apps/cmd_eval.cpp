// `graspability eval`: run detection (the detect defaults, plus any flags of
// the manifest or --detect) over a manifest of labelled captures and report
// precision@1/@5 on the ground-truth objects, collisions with the raw input
// points and the time, per capture, per family and overall (docs/eval.md).
//
// Exit codes: 0 every capture ran, 1 a bad manifest or a capture that failed
// (the reports are still written, the failure named in them), 2 usage error.

#include "commands.h"

#include <graspability/eval/eval.h>
#include <graspability/hand/hand_model.h>
#include <graspability/io/atomic_file.h>
#include <graspability/io/io.h>

#include "eval/eval_run.h"

#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability::cli {
namespace {

struct EvalOptions {
  std::string manifest;
  std::string data_root;
  std::vector<std::string> detect;  ///< FLAG=VALUE
  std::string hand_path;
  std::string csv_path;
  std::string json_path;
  std::string montage_path;
  int montage_columns = 4;
};

eval::DetectFlags parseDetectArguments(const std::vector<std::string>& args) {
  eval::DetectFlags flags;
  for (const std::string& a : args) {
    const std::size_t eq = a.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw CLI::ValidationError("--detect",
                                 "'" + a + "' is not FLAG=VALUE (e.g. method=eigen-grid)");
    }
    std::string key = a.substr(0, eq);
    while (!key.empty() && key.front() == '-') key.erase(key.begin());
    flags.emplace_back(key, a.substr(eq + 1));
  }
  // Unknown flags and bad values are usage errors, found before any capture runs.
  DetectValues probe;
  try {
    eval::applyDetectFlags(probe, flags, "--detect");
  } catch (const std::runtime_error& e) {
    throw CLI::ValidationError(e.what());
  }
  return flags;
}

std::string caption(const eval::CaptureResult& r) {
  if (!r.error.empty()) return r.name + ": failed";
  return r.name + "  top1 " + (r.hitsAt(1) ? "hit" : "miss") + "  top5 " +
         std::to_string(r.hitsAt(5)) + "/5";
}

void runEval(const EvalOptions& o, const GlobalOptions& global) {
  const eval::DetectFlags global_flags = parseDetectArguments(o.detect);
  if (!o.csv_path.empty()) checkOutputPath(o.csv_path, "CSV file");
  if (!o.json_path.empty()) checkOutputPath(o.json_path, "JSON file");
  if (!o.montage_path.empty()) checkImageOutputPath(o.montage_path);
  const eval::Manifest manifest = eval::loadManifest(o.manifest, o.data_root);
  // Each entry's own flags are checked before the first detection, too.
  for (const eval::ManifestEntry& e : manifest.entries) {
    DetectValues probe;
    eval::applyDetectFlags(probe, manifest.detect, "manifest '" + manifest.path + "' detect");
    eval::applyDetectFlags(probe, e.detect,
                           "manifest '" + manifest.path + "', capture '" + e.name + "'");
  }
  const HandModel hand =
      o.hand_path.empty() ? defaultParallelHand() : loadHandArgument(o.hand_path);
  eval::DetectFlags flags = manifest.detect;
  flags.insert(flags.end(), global_flags.begin(), global_flags.end());

  std::vector<eval::CaptureResult> results;
  std::vector<cv::Mat> overlays;
  std::vector<std::string> captions;
  const bool montage = !o.montage_path.empty();
  for (std::size_t i = 0; i < manifest.entries.size(); ++i) {
    const eval::ManifestEntry& e = manifest.entries[i];
    if (!global.quiet) {
      std::cerr << "graspability: eval [" << i + 1 << "/" << manifest.entries.size() << "] "
                << e.name << "\n";
    }
    cv::Mat overlay;
    results.push_back(eval::evaluateCapture(e, flags, hand, montage ? &overlay : nullptr));
    if (!results.back().error.empty()) {
      std::cerr << "graspability: error: capture '" << e.name << "': " << results.back().error
                << "\n";
    }
    if (montage) {
      overlays.push_back(overlay);
      captions.push_back(caption(results.back()));
    }
  }
  const std::vector<eval::Summary> summaries = eval::summarize(results);
  std::cout << eval::formatTable(results, summaries);
  if (!o.csv_path.empty()) {
    writeFileAtomic(o.csv_path, eval::formatCsv(results, summaries), "CSV file");
  }
  if (!o.json_path.empty()) {
    writeFileAtomic(o.json_path, eval::formatJson(manifest.path, flags, results, summaries),
                    "JSON file");
  }
  if (montage) {
    writeImage(o.montage_path, eval::composeMontage(overlays, captions, 320, o.montage_columns));
  }
  if (summaries.back().failed > 0) {
    throw std::runtime_error(std::to_string(summaries.back().failed) + " of " +
                             std::to_string(results.size()) + " captures failed (see above)");
  }
}

}  // namespace

void addEvalCommand(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand(
      "eval",
      "Measure detection against ground truth: precision@1/@5 of grasps on the objects, "
      "collisions with the input points and time, over a manifest of labelled captures");
  cmd->add_option("manifest", o->manifest, "Manifest (YAML; docs/eval.md)")
      ->required()
      ->type_name("MANIFEST.yaml");
  cmd->add_option("--data-root", o->data_root,
                  "Folder the manifest's paths are relative to, instead of its data_root")
      ->type_name("DIR");
  cmd->add_option("--detect", o->detect,
                  "Extra detect flag for every capture, FLAG=VALUE (repeatable; after the "
                  "manifest's detect block, before each capture's own). Flags: " +
                      eval::detectFlagNames())
      ->type_name("FLAG=VALUE")
      ->allow_extra_args(false);
  cmd->add_option("--hand", o->hand_path, "Hand file or shipped hand name (default: parallel)")
      ->type_name("FILE.yaml");
  cmd->add_option("--csv", o->csv_path, "Write the table as CSV")->type_name("FILE.csv");
  cmd->add_option("--json", o->json_path, "Write the results (every grasp's hit) as JSON")
      ->type_name("FILE.json");
  cmd->add_option("--montage", o->montage_path,
                  "Write a grid of the captures' overlays (as detect --camera-image), each "
                  "captioned with its name and hits; the truth's object pixels are tinted blue")
      ->type_name("FILE.png");
  cmd->add_option("--montage-columns", o->montage_columns, "Overlays per row of the montage")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  cmd->callback([o, &global]() { runEval(*o, global); });
}

}  // namespace graspability::cli
