#pragma once
/// @file io/plugin.h
/// @brief Private: the loader of graspability_io's plugins, the shared
///        objects it opens on first use so that a run that needs neither
///        does not load their dependencies (image_codecs.h: OpenCV's
///        imgcodecs; pcl_io_codecs.h: PCL's io and VTK).
///
/// A plugin's file name carries the version. It is looked for next to the
/// library that holds this code (the build folder, or the installed library
/// folder), then on the loader's search path, and used only if its ABI
/// function answers the text this build expects (C++ types such as
/// std::string, cv::Mat and pcl::PCLPointCloud2 cross the boundary).

#include <string>

namespace graspability::io_detail {

/// What to open and how to describe it in messages.
struct PluginSpec {
  std::string file_name;   ///< e.g. "libgraspability_imgcodecs-0.1.0.so"
  std::string abi_symbol;  ///< unmangled `const char* f()` answering the ABI text
  std::string abi;         ///< the text it must answer, e.g. "graspability 0.1.0, OpenCV 4.6.0"
  std::string what;        ///< "graspability's image codecs"
  std::string needed_for;  ///< "to read and write PNG/TIFF images"
};

/// An open plugin; the handle stays open for the process's life.
class Plugin {
 public:
  /// Opens the plugin and checks its ABI text.
  /// @throws std::runtime_error naming the plugin, every path tried and why
  ///         it failed, or the ABI it answered.
  explicit Plugin(const PluginSpec& spec);

  /// The unmangled function `name`, cast to `Fn`.
  /// @throws std::runtime_error naming the plugin and the symbol.
  template <typename Fn>
  Fn function(const char* name) const {
    return reinterpret_cast<Fn>(symbol(name));
  }

 private:
  void* symbol(const char* name) const;

  std::string file_name_;
  void* handle_ = nullptr;
};

}  // namespace graspability::io_detail
