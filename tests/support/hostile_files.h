#pragma once
// Test-only helpers of the hostile-input tests (test_hostile_*.cpp): files
// written to a scratch folder, the message of the exception a call throws,
// a PCD header, and the fuzz reproducers' paths.
#include <gtest/gtest.h>

#include <exception>
#include <filesystem>
#include <string>

namespace graspability::test {

// A fresh directory per test binary run for the files written here.
const std::filesystem::path& scratch();

/// Writes `bytes` to the file `name` in scratch(); returns its path.
std::string writeFile(const std::string& name, const std::string& bytes);

std::string readFile(const std::string& path);

// Runs `fn`, expects exception E, and returns its message ("" if none/other).
template <typename E, typename Fn>
std::string messageOf(Fn&& fn) {
  try {
    fn();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no exception";
  return "";
}

/// A PCD header of float x y z fields with the given WIDTH, HEIGHT, POINTS
/// and DATA values (as written, forged or not).
std::string pcdHeader(const std::string& width, const std::string& height,
                      const std::string& points, const std::string& data);

/// The path of a fuzz reproducer, fuzz/regressions/<target>/<name>.
std::string regression(const std::string& target, const std::string& name);

}  // namespace graspability::test

#define EXPECT_CONTAINS(text, fragment)                          \
  EXPECT_NE(std::string(text).find(fragment), std::string::npos) \
      << "'" << (fragment) << "' not in: " << (text)
#define EXPECT_NOT_CONTAINS(text, fragment)                      \
  EXPECT_EQ(std::string(text).find(fragment), std::string::npos) \
      << "'" << (fragment) << "' in: " << (text)
