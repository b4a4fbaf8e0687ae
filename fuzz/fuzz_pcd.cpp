// libFuzzer target: the PCD loader, graspability::loadPcd().
// Contract (io.h): any file either loads as a cloud with width × height points
// or throws std::runtime_error naming the file; the header is checked before
// PCL allocates, so a forged POINTS count must not exhaust memory.
#include <graspability/io/io.h>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace gr = graspability;
  static const std::string path = gr::fuzz::tempPath("cloud", ".pcd");
  gr::fuzz::writeFile(path, data, size);
  try {
    const auto cloud = gr::loadPcd(path);
    if (!cloud) gr::fuzz::violated("loadPcd() returned a null cloud");
    if (static_cast<std::size_t>(cloud->width) * cloud->height != cloud->size())
      gr::fuzz::violated("loadPcd(): width × height differs from the number of points");
    if (cloud->empty()) gr::fuzz::violated("loadPcd() returned an empty cloud");
  } catch (const std::runtime_error&) {
    // Documented outcome for a bad PCD file.
  }
  return 0;
}
