#include "support/io_files.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

namespace fs = std::filesystem;

namespace graspability::test {
namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

}  // namespace

bool finite(const pcl::PointXYZ& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

TempDir::TempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  path_ = fs::temp_directory_path() /
          (std::string("graspability_test_io_") + info->test_suite_name() + "_" + info->name());
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void expectRuntimeError(const std::function<void()>& fn, const std::string& path,
                        const std::string& needle) {
  try {
    fn();
    ADD_FAILURE() << "no exception for " << path;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << "message does not name the file: " << what;
    if (!needle.empty()) {
      EXPECT_NE(what.find(needle), std::string::npos)
          << "message lacks '" << needle << "': " << what;
    }
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type for " << path << ": " << e.what();
  }
}

pcl::PointCloud<pcl::PointXYZ> smallCloud(int w, int h) {
  pcl::PointCloud<pcl::PointXYZ> c(static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h));
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (i % 7 == 3) {
      c[i].x = c[i].y = c[i].z = kNaN;
    } else {
      c[i].x = u(rng);
      c[i].y = u(rng);
      c[i].z = 1.f + u(rng);
    }
  }
  c.is_dense = false;
  return c;
}

}  // namespace graspability::test
