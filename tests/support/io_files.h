#pragma once
// Test-only helpers of the io tests (test_io_*.cpp): a temporary folder per
// test, raw file bytes, a small cloud with NaNs, and the check of a loader's
// error message.
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <filesystem>
#include <functional>
#include <string>

namespace graspability::test {

bool finite(const pcl::PointXYZ& p);

/// A fresh temporary folder per test.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

void writeBytes(const std::string& path, const std::string& bytes);

std::string readBytes(const std::string& path);

/// Expects `fn` to throw std::runtime_error whose message names `path` and
/// contains `needle` (if not empty).
void expectRuntimeError(const std::function<void()>& fn, const std::string& path,
                        const std::string& needle = "");

/// A small organized cloud with a NaN pattern, fixed seed.
pcl::PointCloud<pcl::PointXYZ> smallCloud(int w, int h);

}  // namespace graspability::test
