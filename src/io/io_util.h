#pragma once
/// @file io/io_util.h
/// @brief Private helpers shared by the src/io/*.cpp files (not installed).

#include "detail/format.h"

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace graspability::io_detail {

/// Checks that `path` names an existing, readable, non-empty regular file and
/// returns its size in bytes. `what` describes the file in messages
/// ("point cloud", "depth image", ...).
/// @throws std::runtime_error naming the file, the problem and a fix.
std::uintmax_t checkInputFile(const std::string& path, const std::string& what);

/// Splits text on commas and blanks and parses every token as a double
/// (classic locale); false if a token is not a number (intrinsics.cpp).
bool parseNumberList(const std::string& text, std::vector<double>& out);

/// Lower-case extension of `path` including the dot (".pcd"), or "" if none.
std::string lowerExtension(const std::string& path);

/// `path` in single quotes for messages.
inline std::string quoted(const std::string& path) { return "'" + path + "'"; }

/// A number as the io messages print it (6 significant digits, the stream default).
inline std::string formatNumber(double v) { return detail::formatNumber(v, 6); }

/// Reads a NumPy .npy depth array of `file_size` bytes (npy.cpp): float or
/// unsigned 2-D (or H×W×1) arrays, either byte order. `kind` receives 'f' or 'u'.
/// @throws std::runtime_error naming the file for anything else or a bad header.
cv::Mat readNpy(const std::string& path, std::uintmax_t file_size, char& kind);

/// Reads the header of a PNG or TIFF file (image_header.cpp) and refuses
/// images the file cannot hold or that exceed the loader's limits, before a
/// decoder allocates anything. `what` describes the file in messages.
/// @throws std::runtime_error naming the file and the problem.
void checkImageHeader(const std::string& path, std::uintmax_t file_size, const std::string& what);

}  // namespace graspability::io_detail
