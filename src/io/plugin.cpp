/// @file io/plugin.cpp
/// @brief Plugin: dlopen() next to this library, then on the loader's path,
///        with the ABI check (plugin.h).

#include "io/plugin.h"

#include <dlfcn.h>

#include <stdexcept>
#include <vector>

namespace graspability::io_detail {
namespace {

/// The folder of the shared object (or executable) this function is in.
std::string ownFolder() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<const void*>(&ownFolder), &info) == 0 || !info.dli_fname)
    return std::string();
  const std::string file = info.dli_fname;
  const std::size_t slash = file.find_last_of('/');
  return slash == std::string::npos ? std::string() : file.substr(0, slash + 1);
}

}  // namespace

Plugin::Plugin(const PluginSpec& spec) : file_name_(spec.file_name) {
  std::vector<std::string> candidates;
  const std::string folder = ownFolder();
  if (!folder.empty()) candidates.push_back(folder + spec.file_name);
  candidates.push_back(
      spec.file_name);  // the loader's search path (RPATH, LD_LIBRARY_PATH, ld.so.cache)
  std::string errors;
  for (const std::string& path : candidates) {
    handle_ = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle_) break;
    const char* e = dlerror();
    errors += "\n  " + path + ": " + (e ? e : "unknown error");
  }
  if (!handle_) {
    throw std::runtime_error("cannot load " + spec.what + " (" + spec.file_name + ", needed " +
                             spec.needed_for +
                             "; it is built and installed next to libgraspability_io):" + errors);
  }
  using AbiFn = const char* (*)();
  const char* have = nullptr;
  try {
    have = function<AbiFn>(spec.abi_symbol.c_str())();
  } catch (...) {
    dlclose(handle_);
    throw;
  }
  if (!have || spec.abi != have) {
    dlclose(handle_);
    throw std::runtime_error(spec.what + " plugin " + spec.file_name + " was built for " +
                             (have ? have : "an unknown version") + ", not " + spec.abi +
                             " (a plugin of another install on the loader's path?)");
  }
}

void* Plugin::symbol(const char* name) const {
  dlerror();
  void* p = dlsym(handle_, name);
  if (!p) {
    const char* e = dlerror();
    throw std::runtime_error("the plugin " + file_name_ + " lacks " + name +
                             " (a plugin of another version?): " + (e ? e : "not found"));
  }
  return p;
}

}  // namespace graspability::io_detail
