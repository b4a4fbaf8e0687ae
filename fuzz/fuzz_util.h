#pragma once
// Helpers shared by the libFuzzer targets: the loaders under test take a
// path, so each input is written to a per-process temporary file first.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace graspability::fuzz {

/// A per-process temporary path ending in `extension` (".pcd", ".npy", ...),
/// under $TMPDIR, else /dev/shm (memory: ~25× more executions per second than
/// a disk-backed /tmp), else /tmp. The loaders pick their format by extension.
inline std::string tempPath(const char* stem, const char* extension) {
  const char* dir = std::getenv("TMPDIR");
  std::string path = (dir && *dir) ? dir : (::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp");
  path += "/graspability_fuzz_";
  path += stem;
  path += "_" + std::to_string(static_cast<long>(::getpid())) + extension;
  return path;
}

/// Writes the bytes to `path` (truncating); aborts if the file system fails,
/// because then the fuzzer would test nothing.
inline void writeFile(const std::string& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write the temporary file %s\n", path.c_str());
    std::abort();
  }
}

/// A violated property: prints it and aborts, which libFuzzer reports as a crash.
[[noreturn]] inline void violated(const char* what) {
  std::fprintf(stderr, "fuzz: property violated: %s\n", what);
  std::abort();
}

}  // namespace graspability::fuzz
