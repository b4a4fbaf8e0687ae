#pragma once
/// @file io_util.h
/// @brief Private helpers shared by the src/io_*.cpp files (not installed).

#include <cstdint>
#include <string>

namespace graspability::io_detail {

/// Checks that `path` names an existing, readable, non-empty regular file and
/// returns its size in bytes. `what` describes the file in messages
/// ("point cloud", "depth image", ...).
/// @throws std::runtime_error naming the file, the problem and a fix.
std::uintmax_t checkInputFile(const std::string& path, const std::string& what);

/// Lower-case extension of `path` including the dot (".pcd"), or "" if none.
std::string lowerExtension(const std::string& path);

/// `path` in single quotes for messages.
inline std::string quoted(const std::string& path) { return "'" + path + "'"; }

}  // namespace graspability::io_detail
