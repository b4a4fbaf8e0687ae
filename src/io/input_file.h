#pragma once
/// @file io/input_file.h
/// @brief Private: the checks every core loader (hand files, eigen banks) runs
///        before reading a file: regular file only, size capped (not installed).

#include <cstdint>
#include <string>

namespace graspability::detail {

/// Largest hand file (YAML) read, bytes: real hand files are a few KB.
constexpr std::uintmax_t kMaxHandFileBytes = 1u << 20;  // 1 MiB
/// Largest eigen bank file read, bytes (a 0.2 mm bank of a large hand is ~1 GB).
constexpr std::uintmax_t kMaxBankFileBytes = std::uintmax_t{4} << 30;  // 4 GiB

/// Checks that `path` is an existing regular file (not a directory, device,
/// pipe or /dev/zero) of at most `max_bytes` and returns its size.
/// `what` names the file in messages ("hand file", "bank file").
/// @throws std::runtime_error "<what> '<path>': <problem>" naming the limit.
std::uintmax_t checkRegularInput(const std::string& path, const std::string& what,
                                 std::uintmax_t max_bytes);

/// checkRegularInput(), then the whole file as a string (read up to
/// `max_bytes` + 1 bytes, so a file growing meanwhile is refused too).
std::string readSmallInput(const std::string& path, const std::string& what,
                           std::uintmax_t max_bytes);

}  // namespace graspability::detail
