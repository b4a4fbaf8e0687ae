/// @file io/atomic_file.cpp
/// @brief writeFileAtomic() and checkOutputPath(): temporary file in the
///        target's folder, checked writes, fsync, rename.

#include <graspability/io/atomic_file.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const std::string& what, const std::string& path, const std::string& why) {
  throw std::runtime_error("cannot write " + what + " '" + path + "': " + why);
}

std::string errnoText(int err) { return std::strerror(err); }

/// The process umask, read without changing it (Linux /proc; 022 if unknown).
mode_t currentUmask() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("Umask:", 0) == 0) {
      char* end = nullptr;
      const long mask = std::strtol(line.c_str() + 6, &end, 8);
      if (end != line.c_str() + 6 && mask >= 0 && mask <= 0777) return static_cast<mode_t>(mask);
    }
  }
  return 022;
}

/// write() of every byte, retrying on EINTR and short writes; 0 or the errno.
int writeAll(int fd, std::string_view bytes) {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (n == 0) return EIO;
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return 0;
}

/// The file the name refers to: a symbolic link is followed (its target is replaced).
fs::path resolveTarget(const std::string& path) {
  std::error_code ec;
  const fs::path p(path);
  if (fs::is_symlink(fs::symlink_status(p, ec))) {
    const fs::path target = fs::canonical(p, ec);
    if (!ec) return target;
  }
  return p;
}

fs::path folderOf(const fs::path& p) {
  const fs::path parent = p.parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

/// Creates an empty temporary file next to `target`; returns its fd and name, or throws.
int makeTemp(const fs::path& target, const std::string& what, const std::string& path,
             std::string& temp_name) {
  const fs::path folder = folderOf(target);
  std::string pattern = (folder / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  const int fd = ::mkostemp(buf.data(), O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    std::error_code ec;
    if (!fs::exists(folder, ec))
      fail(what, path, "folder '" + folder.string() + "' does not exist (create it first)");
    if (!fs::is_directory(folder, ec))
      fail(what, path, "'" + folder.string() + "' is not a folder");
    fail(what, path,
         "cannot create a file in folder '" + folder.string() + "': " + errnoText(err) +
             " (check the folder's permissions and free space)");
  }
  temp_name.assign(buf.data());
  return fd;
}

void writeInPlace(const std::string& path, std::string_view content, const std::string& what) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) fail(what, path, errnoText(errno));
  const int err = writeAll(fd, content);
  const int close_rc = ::close(fd);
  const int close_err = errno;
  if (err != 0) fail(what, path, errnoText(err));
  if (close_rc != 0) fail(what, path, errnoText(close_err));
}

}  // namespace

void writeFileAtomic(const std::string& path, std::string_view content, const std::string& what,
                     NonRegularTarget non_regular) {
  if (path.empty()) fail(what, path, "empty file name");
  const bool replace = non_regular == NonRegularTarget::Replace;
  const fs::path target = replace ? fs::path(path) : resolveTarget(path);
  struct stat st {};
  mode_t mode = 0666 & ~currentUmask();
  if ((replace ? ::lstat(target.c_str(), &st) : ::stat(target.c_str(), &st)) == 0) {
    if (S_ISDIR(st.st_mode)) fail(what, path, "it is a folder (give a file name)");
    if (S_ISREG(st.st_mode)) {
      mode = st.st_mode & 07777;
    } else if (!replace) {  // terminal, pipe, /dev/null, /dev/stdout: written in place
      writeInPlace(path, content, what);
      return;
    }
  }
  std::string temp;
  const int fd = makeTemp(target, what, path, temp);
  auto abandon = [&](int fd_or_minus1, const std::string& why) {
    if (fd_or_minus1 >= 0) ::close(fd_or_minus1);
    ::unlink(temp.c_str());
    fail(what, path, why + " (the previous file, if any, is unchanged)");
  };
  if (::fchmod(fd, mode) != 0) abandon(fd, "cannot set the permissions: " + errnoText(errno));
  if (const int err = writeAll(fd, content); err != 0) abandon(fd, errnoText(err));
  if (::fsync(fd) != 0) abandon(fd, errnoText(errno));
  if (::close(fd) != 0) abandon(-1, errnoText(errno));
  if (::rename(temp.c_str(), target.c_str()) != 0) abandon(-1, errnoText(errno));
  // Make the rename itself durable (best effort: some file systems refuse fsync on folders).
  const int dir = ::open(folderOf(target).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
}

void checkOutputPath(const std::string& path, const std::string& what) {
  if (path.empty()) fail(what, path, "empty file name");
  const fs::path target = resolveTarget(path);
  struct stat st {};
  if (::stat(target.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) fail(what, path, "it is a folder (give a file name)");
    if (::access(target.c_str(), W_OK) != 0)
      fail(what, path, errnoText(errno) + " (the file is not writable; check its permissions)");
    if (!S_ISREG(st.st_mode)) return;  // written in place
  }
  std::string temp;
  const int fd = makeTemp(target, what, path, temp);
  ::close(fd);
  ::unlink(temp.c_str());
}

}  // namespace graspability
