/// @file io/image_codecs.cpp
/// @brief OpenCV's image codecs through the plugin libgraspability_imgcodecs,
///        opened on first use (see image_codecs.h).

#include "io/image_codecs.h"

#include <string>
#include <vector>

#if defined(GRASPABILITY_IMGCODECS_DIRECT)
// A static graspability_io links imgcodecs (no library folder to find a plugin in).
#include <opencv2/imgcodecs.hpp>

namespace graspability::io_detail {

cv::Mat imreadImage(const std::string& path, int flags) { return cv::imread(path, flags); }

bool imencodeImage(const std::string& ext, const cv::Mat& image,
                   std::vector<unsigned char>& bytes) {
  return cv::imencode(ext, image, bytes);
}

bool haveImageWriter(const std::string& path) { return cv::haveImageWriter(path); }

}  // namespace graspability::io_detail

#else
#include "io/plugin.h"

#include <graspability/version.h>

#include <opencv2/core/version.hpp>

#ifndef GRASPABILITY_IMGCODECS_PLUGIN
#error "GRASPABILITY_IMGCODECS_PLUGIN (the plugin's file name) must be defined by the build"
#endif

namespace graspability::io_detail {
namespace {

using ImreadFn = void (*)(const std::string&, int, cv::Mat&);
using ImencodeFn = bool (*)(const std::string&, const cv::Mat&, std::vector<unsigned char>&);
using HaveWriterFn = bool (*)(const std::string&);

struct Codecs {
  ImreadFn imread = nullptr;
  ImencodeFn imencode = nullptr;
  HaveWriterFn have_writer = nullptr;
};

Codecs load() {
  // std::string and cv::Mat cross the boundary: the plugin must be this
  // build's (the same graspability and OpenCV versions).
  const Plugin plugin(PluginSpec{GRASPABILITY_IMGCODECS_PLUGIN, "graspability_imgcodecs_abi",
                                 "graspability " GRASPABILITY_VERSION ", OpenCV " CV_VERSION,
                                 "graspability's image codecs",
                                 "to read and write PNG/TIFF images"});
  Codecs c;
  c.imread = plugin.function<ImreadFn>("graspability_imgcodecs_imread");
  c.imencode = plugin.function<ImencodeFn>("graspability_imgcodecs_imencode");
  c.have_writer = plugin.function<HaveWriterFn>("graspability_imgcodecs_have_writer");
  return c;
}

const Codecs& codecs() {
  static const Codecs c = load();  // thread-safe; a failed load is retried on the next call
  return c;
}

}  // namespace

cv::Mat imreadImage(const std::string& path, int flags) {
  cv::Mat out;
  codecs().imread(path, flags, out);
  return out;
}

bool imencodeImage(const std::string& ext, const cv::Mat& image,
                   std::vector<unsigned char>& bytes) {
  return codecs().imencode(ext, image, bytes);
}

bool haveImageWriter(const std::string& path) { return codecs().have_writer(path); }

}  // namespace graspability::io_detail

#endif  // GRASPABILITY_IMGCODECS_DIRECT
