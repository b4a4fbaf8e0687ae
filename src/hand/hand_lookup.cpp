/// @file hand/hand_lookup.cpp
/// @brief Hands by file or by the name of a shipped hand (hand/hand_lookup.h).

#include <graspability/hand/hand_lookup.h>

#include <dlfcn.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace graspability {

namespace fs = std::filesystem;

std::vector<std::string> shippedHandFolders() {
  std::vector<std::string> out;
  const auto add = [&out](const fs::path& dir) {
    const std::string s = dir.lexically_normal().string();
    if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
  };
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) add(exe.parent_path().parent_path() / "share" / "graspability" / "hands");
#ifdef GRASPABILITY_LIB_TO_HANDS_DIR
  // The library's own file: <prefix>/<libdir>/libgraspability.so.
  Dl_info info{};
  if (dladdr(reinterpret_cast<const void*>(&shippedHandFolders), &info) != 0 && info.dli_fname) {
    const fs::path lib = fs::weakly_canonical(info.dli_fname, ec);
    if (!ec) add(lib.parent_path() / GRASPABILITY_LIB_TO_HANDS_DIR);
  }
#endif
#ifdef GRASPABILITY_SOURCE_HANDS_DIR
  add(GRASPABILITY_SOURCE_HANDS_DIR);
#endif
  return out;
}

std::string resolveHandFile(const std::string& arg) {
  std::error_code ec;
  const bool name_only = arg.find('/') == std::string::npos && !arg.empty();
  if (!name_only || fs::exists(arg, ec)) return arg;
  const std::string file =
      arg.size() > 5 && arg.compare(arg.size() - 5, 5, ".yaml") == 0 ? arg : arg + ".yaml";
  std::vector<std::string> names;
  std::string searched;
  for (const std::string& folder : shippedHandFolders()) {
    const fs::path dir(folder);
    if (!fs::is_directory(dir, ec)) continue;
    const fs::path candidate = dir / file;
    if (fs::is_regular_file(candidate, ec)) return candidate.string();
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

HandModel loadHandByNameOrFile(const std::string& arg) {
  return HandModel::fromFile(resolveHandFile(arg));
}

}  // namespace graspability
