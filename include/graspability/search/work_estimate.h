#pragma once
/// @file search/work_estimate.h
/// @brief What a search will cost (WorkEstimate, GraspabilityEstimation's
///        getWorkEstimate()) and the default budgets of the PCL class and the CLI.

#include <cstddef>

namespace graspability {

/// Default work budget, cell-evaluations (states × levels × padded cells):
/// 2e10, about 6 min of the exact engine on 2 cores on large maps (measured
/// 2.6e7 cell-evaluations per core-second on clouds/bin_01.pcd at 0.4 mm,
/// 1.1e8 at 2 mm). The default detection of clouds/bin_01.pcd (2 mm cells)
/// needs 6.7e8; at 0.2 mm it would need 6.3e10 (refused).
constexpr double kDefaultMaxWork = 2e10;
/// Default memory budget of the search, bytes (2 GiB): threads beyond it are
/// not started, so peak memory does not grow with --threads.
constexpr double kDefaultMaxMemory_bytes = 2.0 * 1024 * 1024 * 1024;

/// What a search on a map will cost, from the map size, the state grid, the
/// levels and the threads (estimateSearchWork()).
struct WorkEstimate {
  std::size_t states = 0;        ///< hand states (widths × angles)
  std::size_t levels = 0;        ///< levels searched at most
  std::size_t cells = 0;         ///< map cells (rows × cols)
  std::size_t padded_cells = 0;  ///< cells of the masks padded by the template radius
  int radius_px = 0;             ///< template radius R, cells
  double work = 0;               ///< states × levels × padded cells (cell-evaluations)
  double shared_bytes = 0;       ///< memory shared by the workers (masks, level spectra), bytes
  double per_thread_bytes = 0;   ///< memory of one worker (template spectra, responses), bytes
  int threads_requested = 1;     ///< workers asked for (0 resolved to the hardware threads)
  int threads = 1;               ///< workers the memory budget allows (<= threads_requested)
  /// shared + threads × per-thread, bytes.
  double memoryBytes() const { return shared_bytes + threads * per_thread_bytes; }
};

}  // namespace graspability
