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

bool imencodeImage(const std::string& ext, const cv::Mat& image, std::vector<unsigned char>& bytes) {
  return cv::imencode(ext, image, bytes);
}

bool haveImageWriter(const std::string& path) { return cv::haveImageWriter(path); }

}  // namespace graspability::io_detail

#else
#include <graspability/version.h>

#include <opencv2/core/version.hpp>

#include <dlfcn.h>

#include <stdexcept>

#ifndef GRASPABILITY_IMGCODECS_PLUGIN
#error "GRASPABILITY_IMGCODECS_PLUGIN (the plugin's file name) must be defined by the build"
#endif

namespace graspability::io_detail {
namespace {

using AbiFn = const char* (*)();

using ImreadFn = void (*)(const std::string&, int, cv::Mat&);
using ImencodeFn = bool (*)(const std::string&, const cv::Mat&, std::vector<unsigned char>&);
using HaveWriterFn = bool (*)(const std::string&);

struct Codecs {
  ImreadFn imread = nullptr;
  ImencodeFn imencode = nullptr;
  HaveWriterFn have_writer = nullptr;
};

/// The folder of the shared object (or executable) this function is in.
std::string ownFolder() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<const void*>(&ownFolder), &info) == 0 || !info.dli_fname)
    return std::string();
  const std::string file = info.dli_fname;
  const std::size_t slash = file.find_last_of('/');
  return slash == std::string::npos ? std::string() : file.substr(0, slash + 1);
}

Codecs load() {
  const std::string name = GRASPABILITY_IMGCODECS_PLUGIN;
  std::vector<std::string> candidates;
  const std::string folder = ownFolder();
  if (!folder.empty()) candidates.push_back(folder + name);
  candidates.push_back(name);  // the loader's search path (RPATH, LD_LIBRARY_PATH, ld.so.cache)
  std::string errors;
  void* handle = nullptr;
  for (const std::string& path : candidates) {
    handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle) break;
    const char* e = dlerror();
    errors += "\n  " + path + ": " + (e ? e : "unknown error");
  }
  if (!handle) {
    throw std::runtime_error(
        "cannot load graspability's image codecs (" + name +
        ", needed to read and write PNG/TIFF images; it is built and installed next to "
        "libgraspability_io):" + errors);
  }
  auto fail = [&](const std::string& why) {
    dlclose(handle);
    throw std::runtime_error("graspability's image codecs plugin " + name + " " + why);
  };
  auto symbol = [&](const char* sym) {
    dlerror();
    void* p = dlsym(handle, sym);
    if (!p) {
      const char* e = dlerror();
      fail(std::string("lacks ") + sym + " (a plugin of another version?): " +
           (e ? e : "not found"));
    }
    return p;
  };
  // std::string and cv::Mat cross the boundary: the plugin must be this
  // build's (the same graspability and OpenCV versions).
  const std::string want = "graspability " GRASPABILITY_VERSION ", OpenCV " CV_VERSION;
  const char* have = reinterpret_cast<AbiFn>(symbol("graspability_imgcodecs_abi"))();
  if (!have || want != have) {
    fail(std::string("was built for ") + (have ? have : "an unknown version") + ", not " + want +
         " (a plugin of another install on the loader's path?)");
  }
  Codecs c;
  c.imread = reinterpret_cast<ImreadFn>(symbol("graspability_imgcodecs_imread"));
  c.imencode = reinterpret_cast<ImencodeFn>(symbol("graspability_imgcodecs_imencode"));
  c.have_writer = reinterpret_cast<HaveWriterFn>(symbol("graspability_imgcodecs_have_writer"));
  return c;  // the handle stays open for the process's life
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

bool imencodeImage(const std::string& ext, const cv::Mat& image, std::vector<unsigned char>& bytes) {
  return codecs().imencode(ext, image, bytes);
}

bool haveImageWriter(const std::string& path) { return codecs().have_writer(path); }

}  // namespace graspability::io_detail

#endif  // GRASPABILITY_IMGCODECS_DIRECT
