// libFuzzer target: the depth-image loader, graspability::loadDepthImage(),
// on .npy files (the loader picks the format by extension).
// Contract (io.h): any file either gives a CV_32F image in metres whose pixels
// are NaN or finite and > 0, with at least one valid pixel, or throws
// std::runtime_error naming the file.
#include <graspability/io/io.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace gr = graspability;
  static const std::string path = gr::fuzz::tempPath("depth", ".npy");
  gr::fuzz::writeFile(path, data, size);
  try {
    const cv::Mat depth = gr::loadDepthImage(path);
    if (depth.empty() || depth.type() != CV_32FC1)
      gr::fuzz::violated("loadDepthImage() did not return a non-empty CV_32FC1 image");
    int valid = 0;
    for (int r = 0; r < depth.rows; ++r) {
      const float* row = depth.ptr<float>(r);
      for (int c = 0; c < depth.cols; ++c) {
        if (std::isnan(row[c])) continue;
        if (!(std::isfinite(row[c]) && row[c] > 0))
          gr::fuzz::violated("loadDepthImage(): a pixel is neither NaN nor finite and > 0");
        ++valid;
      }
    }
    if (valid == 0) gr::fuzz::violated("loadDepthImage() returned an image without valid pixel");
  } catch (const std::runtime_error&) {
    // Documented outcome for a bad depth image.
  }
  return 0;
}
