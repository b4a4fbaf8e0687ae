/// @file io/imgcodecs_plugin.cpp
/// @brief The plugin libgraspability_imgcodecs: OpenCV's image codecs behind
///        three unmangled entry points, opened by image_codecs.cpp on first
///        use so that a run without images does not load imgcodecs' ~140
///        shared libraries.

#include <graspability/version.h>

#include <opencv2/core/version.hpp>
#include <opencv2/imgcodecs.hpp>

#include <string>
#include <vector>

#define GRASPABILITY_PLUGIN_EXPORT extern "C" __attribute__((visibility("default")))

/// What the plugin was built with: graspability's version and OpenCV's, as
/// "graspability X.Y.Z, OpenCV A.B.C". The loader uses the plugin only if it
/// matches its own (std::string and cv::Mat cross the boundary).
GRASPABILITY_PLUGIN_EXPORT const char* graspability_imgcodecs_abi() {
  return "graspability " GRASPABILITY_VERSION ", OpenCV " CV_VERSION;
}

GRASPABILITY_PLUGIN_EXPORT void graspability_imgcodecs_imread(const std::string& path, int flags,
                                                              cv::Mat& out) {
  out = cv::imread(path, flags);
}

GRASPABILITY_PLUGIN_EXPORT bool graspability_imgcodecs_imencode(const std::string& ext,
                                                                const cv::Mat& image,
                                                                std::vector<unsigned char>& bytes) {
  return cv::imencode(ext, image, bytes);
}

GRASPABILITY_PLUGIN_EXPORT bool graspability_imgcodecs_have_writer(const std::string& path) {
  return cv::haveImageWriter(path);
}
