/// @file scene/map_coverage.cpp
/// @brief measureCoverage(), sparseMapWarning().

#include <graspability/scene/map_coverage.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace graspability {

MapCoverage measureCoverage(const HeightMap& map) {
  MapCoverage out;
  const int rows = map.rows(), cols = map.cols();
  auto known = [&](int r, int c) {
    return r >= 0 && r < rows && c >= 0 && c < cols && std::isfinite(map.height_m.at<float>(r, c));
  };
  for (int r = 0; r < rows; ++r) {
    const float* h = map.height_m.ptr<float>(r);
    for (int c = 0; c < cols; ++c) {
      if (std::isfinite(h[c])) {
        ++out.known;
      } else if ((known(r, c - 1) && known(r, c + 1)) || (known(r - 1, c) && known(r + 1, c))) {
        ++out.gaps;
      }
    }
  }
  return out;
}

std::string sparseMapWarning(const MapCoverage& coverage, double resolution_m) {
  if (coverage.gapFraction() <= kSparseGapFraction) return "";
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "%zu of the %zu cells inside the cloud's footprint (%.0f %%) are empty between "
                "known neighbours: the point spacing is larger than the %.3g mm cells, and "
                "unknown cells block the fingers; use a coarser resolution (--resolution-mm) or "
                "fill one-cell holes (--fill-holes 1 / setFillHoles(1))",
                coverage.gaps, coverage.known + coverage.gaps, 100.0 * coverage.gapFraction(),
                resolution_m * 1000.0);
  return buf;
}

}  // namespace graspability
