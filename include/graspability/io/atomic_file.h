#pragma once
/// @file io/atomic_file.h
/// @brief The one writer of every output file (JSON, overlay PNG, eigen bank,
///        PCD, bench tables): all-or-nothing replacement of the target, and a
///        writability check to run before a long computation. No PCL, no OpenCV.

#include <string>
#include <string_view>

namespace graspability {

/// What writeFileAtomic() does with an existing target that is not a regular file.
enum class NonRegularTarget {
  /// Written in place: the terminals, pipes and /dev/stdout a user names as an output.
  WriteInPlace,
  /// Replaced by the rename, as a regular file is, and the name itself (a
  /// symbolic link is replaced, not followed): files nobody names, such as a
  /// cache's, where a FIFO put in their place would block the writer for ever.
  Replace
};

/// Writes `content` to `path` so that the target is either the complete new
/// file or left exactly as it was:
///  - a regular file (or a missing one) is written to a temporary file in the
///    same folder (".NAME.tmp-XXXXXX"), every write() checked, fsync()ed,
///    closed, then rename()d over `path` (a symbolic link is followed: its
///    target is replaced). The new file gets the permissions of the file it
///    replaces, or 0666 minus the umask for a new one. On any failure (ENOSPC,
///    EFBIG under `ulimit -f`, EIO, ...) the temporary file is removed and the
///    old `path` is untouched.
///  - an existing non-regular file (a terminal, pipe, /dev/stdout, /dev/null)
///    is opened and written in place, every write and the close checked; with
///    NonRegularTarget::Replace it is replaced like a regular file instead.
/// `what` names the file in messages ("JSON file", "bank file", ...).
/// Under `ulimit -f` a process must ignore SIGXFSZ to get the error instead of
/// being killed (the graspability CLI does); this function does not change
/// signal dispositions.
/// @throws std::runtime_error "cannot write <what> '<path>': <reason>" naming
///         the system error; the old file is intact.
void writeFileAtomic(const std::string& path, std::string_view content, const std::string& what,
                     NonRegularTarget non_regular = NonRegularTarget::WriteInPlace);

/// Checks, without changing anything visible, that writeFileAtomic() could
/// write `path`: it is not a directory, its folder exists and is a directory,
/// and a file can be created there (a temporary file is created and removed
/// at once); an existing non-regular file must be writable. Run it before a
/// long computation so a bad output path fails in milliseconds, not after the
/// search. It cannot foresee a disk that fills up later (writeFileAtomic()
/// then keeps the old file).
/// @throws std::runtime_error "cannot write <what> '<path>': <reason and fix>".
void checkOutputPath(const std::string& path, const std::string& what);

}  // namespace graspability
