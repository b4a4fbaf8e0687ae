// `graspability synth`: render a named synthetic scene (synthetic.h) into an
// organized binary-compressed PCD.

#include "commands.h"

#include <graspability/io/io.h>
#include <graspability/synthetic/synthetic.h>

#include <cmath>
#include <cstdint>
#include <iostream>
#include <memory>
#include <string>

namespace graspability::cli {
namespace {

struct SynthOptions {
  std::string scene;
  std::uint32_t seed = 1;
  std::string out;
  double noise_mm = 0.5;
  double dropout = 0.01;
};

void runSynth(const SynthOptions& o, const GlobalOptions& global) {
  SyntheticScene scene = makeNamedScene(o.scene, o.seed);
  scene.camera.noise_sigma_m = o.noise_mm / 1000.0;
  scene.camera.dropout_fraction = o.dropout;
  const pcl::PointCloud<pcl::PointXYZ>::Ptr cloud = renderScene(scene, o.seed);
  savePcd(o.out, *cloud);  // atomic: a failed write leaves no 0-byte or partial PCD
  if (!global.quiet) {
    std::size_t finite = 0;
    for (const auto& p : *cloud) {
      if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) ++finite;
    }
    std::cerr << "graspability: wrote '" << o.out << "': scene " << o.scene << ", seed " << o.seed
              << ", " << cloud->width << " x " << cloud->height << " points, " << finite
              << " finite\n";
  }
}

}  // namespace

void addSynthCommand(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<SynthOptions>();
  CLI::App* cmd = app.add_subcommand(
      "synth", "Render a synthetic organized cloud with known geometry into a PCD file");
  cmd->add_option("--scene", o->scene, "Scene name")
      ->required()
      ->check(CLI::IsMember(namedSceneNames()));
  cmd->add_option("--seed", o->seed, "Random seed (noise, dropouts, bin parts)")
      ->capture_default_str();
  cmd->add_option("--noise-mm", o->noise_mm, "Gaussian depth noise sigma, mm")
      ->check(CLI::Range(0.0, 50.0))
      ->capture_default_str();
  cmd->add_option("--dropout", o->dropout, "Fraction of pixels dropped (NaN) at random")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Output PCD file (binary compressed)")
      ->required()
      ->type_name("FILE.pcd");
  cmd->callback([o, &global]() { runSynth(*o, global); });
}

}  // namespace graspability::cli
