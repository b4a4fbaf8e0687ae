#pragma once
/// @file hand/hand_lookup.h
/// @brief Hands by file or by the name of a shipped hand ("parallel_wide"):
///        the lookup behind the CLI's `--hand` and the Python module's `hand=`.

#include <graspability/hand/hand_model.h>

#include <string>
#include <vector>

namespace graspability {

/// Folders that hold the shipped hands (hands/*.yaml), in search order:
/// share/graspability/hands of the prefix of the running executable (its
/// bin/'s parent), the same folder of the prefix of the installed library
/// (for a host program outside the prefix, e.g. a Python interpreter), and the
/// source tree's hands/ (for the build tree). Folders that do not exist are
/// listed too; the lookup skips them.
std::vector<std::string> shippedHandFolders();

/// The file a hand argument names: `arg` itself when it holds a '/' or is an
/// existing file, else NAME.yaml (".yaml" added unless `arg` ends with it) of
/// the first folder of shippedHandFolders() that has it.
/// @throws std::runtime_error naming `arg`, the folders searched and the
///         shipped names when `arg` is neither a file nor a shipped name.
std::string resolveHandFile(const std::string& arg);

/// HandModel::fromFile(resolveHandFile(arg)).
/// @throws std::runtime_error as resolveHandFile() and HandModel::fromFile().
HandModel loadHandByNameOrFile(const std::string& arg);

}  // namespace graspability
