#pragma once
/// @file io/image_codecs.h
/// @brief Private: OpenCV's image codecs (cv::imread, cv::imencode,
///        cv::haveImageWriter), loaded on first use.
///
/// Debian's libopencv_imgcodecs pulls in some 140 shared libraries (GDAL,
/// GDCM, OpenEXR, HEIF, ...): loading and relocating them takes about 75 % of
/// the process start of `graspability` when it links them (0.37 G of 0.49 G
/// instructions, valgrind --tool=callgrind). So graspability_io does not link it; the calls
/// go through a small plugin, libgraspability_imgcodecs (imgcodecs_plugin.cpp),
/// opened with dlopen() the first time an image is read or written: a run on a
/// .npy or .pcd without image outputs never loads it.
///
/// The plugin (its file name carries the version) is looked for next to the
/// library that holds this code (the build folder, or the installed library
/// folder), then on the loader's search path, and used only if it reports the
/// graspability and OpenCV versions of this build (std::string and cv::Mat
/// cross the boundary). The functions throw what OpenCV throws
/// (cv::Exception), and std::runtime_error naming the plugin when it cannot be
/// loaded. A static graspability_io (GRASPABILITY_IMGCODECS_DIRECT) links
/// imgcodecs and calls it directly.

#include <opencv2/core/mat.hpp>

#include <string>
#include <vector>

namespace graspability::io_detail {

/// cv::imread(path, flags).
cv::Mat imreadImage(const std::string& path, int flags);
/// cv::imencode(ext, image, bytes).
bool imencodeImage(const std::string& ext, const cv::Mat& image, std::vector<unsigned char>& bytes);
/// cv::haveImageWriter(path).
bool haveImageWriter(const std::string& path);

}  // namespace graspability::io_detail
