/// @file io/input_file.cpp
/// @brief checkRegularInput(), readSmallInput().

#include "io/input_file.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability::detail {
namespace {

std::string bytesText(std::uintmax_t bytes) {
  if (bytes >= (std::uintmax_t{1} << 30) && bytes % (std::uintmax_t{1} << 30) == 0)
    return std::to_string(bytes >> 30) + " GiB";
  if (bytes >= (std::uintmax_t{1} << 20) && bytes % (std::uintmax_t{1} << 20) == 0)
    return std::to_string(bytes >> 20) + " MiB";
  return std::to_string(bytes) + " bytes";
}

[[noreturn]] void fail(const std::string& what, const std::string& path, const std::string& why) {
  throw std::runtime_error(what + " '" + path + "': " + why);
}

}  // namespace

std::uintmax_t checkRegularInput(const std::string& path, const std::string& what,
                                 std::uintmax_t max_bytes) {
  if (path.empty()) throw std::runtime_error("no " + what + " name given");
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    fail(what, path,
         err == ENOENT ? std::string("does not exist (check the path)")
                       : "cannot open: " + std::string(std::strerror(err)));
  }
  if (S_ISDIR(st.st_mode)) fail(what, path, "is a directory, not a file (give the file inside it)");
  if (!S_ISREG(st.st_mode)) {
    fail(what, path, "is not a regular file (a device, pipe or socket); give a file");
  }
  const auto size = static_cast<std::uintmax_t>(st.st_size);
  if (size > max_bytes) {
    fail(what, path,
         "is " + std::to_string(size) + " bytes, more than the " + bytesText(max_bytes) + " a " +
             what + " may have");
  }
  return size;
}

std::string readSmallInput(const std::string& path, const std::string& what,
                           std::uintmax_t max_bytes) {
  checkRegularInput(path, what, max_bytes);
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(what, path, "cannot open: " + std::string(std::strerror(errno)));
  std::string text;
  std::vector<char> buffer(1 << 16);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    text.append(buffer.data(), static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes) {
      fail(what, path, "grew beyond the " + bytesText(max_bytes) + " a " + what + " may have");
    }
  }
  if (in.bad()) fail(what, path, "read error");
  return text;
}

}  // namespace graspability::detail
