#pragma once
/// @file scene/map_coverage.h
/// @brief How well the points fill the height map: cells left empty between
///        known neighbours, the sign of a point spacing larger than the cell
///        (e.g. clouds/box.pcd, ~1.3 mm spacing, at 1 mm cells). No PCL.

#include <graspability/scene/height_map.h>

#include <cstddef>
#include <string>

namespace graspability {

/// Counts of measureCoverage().
struct MapCoverage {
  std::size_t known = 0;  ///< cells holding a point
  /// Unknown cells inside the footprint: both horizontal or both vertical
  /// neighbours known (a one-cell gap in a row or column of points).
  std::size_t gaps = 0;
  /// gaps / (known + gaps); 0 for an empty map.
  double gapFraction() const {
    return known + gaps == 0 ? 0.0 : static_cast<double>(gaps) / static_cast<double>(known + gaps);
  }
};

/// Share of gaps above which sparseMapWarning() warns (sensor dropouts are ~1 %).
constexpr double kSparseGapFraction = 0.05;

/// Counts the known cells and the one-cell gaps of `map`. O(cells).
MapCoverage measureCoverage(const HeightMap& map);

/// "" when the gap share is at most kSparseGapFraction; otherwise a warning
/// with the counts and the fixes (a coarser resolution or fill_holes /
/// --fill-holes 1). Unknown cells count as obstacles by default, so such gaps
/// can hide every grasp of a well-measured object.
std::string sparseMapWarning(const MapCoverage& coverage, double resolution_m);

}  // namespace graspability
