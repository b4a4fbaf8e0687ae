// --hand FILE.yaml or a hand's name: the installed share/graspability/hands/
// (next to the binary's bin/) or, for a binary in the build tree, the source
// tree's hands/.
#include "commands.h"

#include <graspability/hand/hand_model.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace graspability::cli {
namespace {

namespace fs = std::filesystem;

/// Folders that hold the shipped hands, in search order.
std::vector<fs::path> handFolders() {
  std::vector<fs::path> out;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) out.push_back(exe.parent_path().parent_path() / "share" / "graspability" / "hands");
#ifdef GRASPABILITY_SOURCE_HANDS_DIR
  out.emplace_back(GRASPABILITY_SOURCE_HANDS_DIR);
#endif
  return out;
}

}  // namespace

HandModel loadHandArgument(const std::string& arg) {
  std::error_code ec;
  const bool name_only = arg.find('/') == std::string::npos && !arg.empty();
  if (!name_only || fs::exists(arg, ec)) return HandModel::fromFile(arg);
  const std::string file =
      arg.size() > 5 && arg.compare(arg.size() - 5, 5, ".yaml") == 0 ? arg : arg + ".yaml";
  std::vector<std::string> names;
  std::string searched;
  for (const fs::path& dir : handFolders()) {
    if (!fs::is_directory(dir, ec)) continue;
    const fs::path candidate = dir / file;
    if (fs::is_regular_file(candidate, ec)) return HandModel::fromFile(candidate.string());
    searched += (searched.empty() ? "" : ", ") + dir.string();
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      if (entry.path().extension() == ".yaml") names.push_back(entry.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  names.erase(std::unique(names.begin(), names.end()), names.end());
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  throw std::runtime_error(
      "hand file '" + arg + "' does not exist, and no shipped hand has that name" +
      (list.empty() ? std::string(" (no hands folder found next to the binary)")
                    : " (shipped hands in " + searched + ": " + list + ")") +
      "; give a path to a hand YAML file or one of those names");
}

}  // namespace graspability::cli
