#pragma once
/// @file limits.h
/// @brief The value ranges GraspabilityEstimation's setters accept: one
///        home for the library's checks and the ranges of the detect options
///        (the CLI's flags and the Python keywords, which convert them to the
///        options' units), beside the ranges of the options no setter checks.

#include <limits>

namespace graspability {

/// A closed range [min, max] of a parameter, in the parameter's unit.
struct ValueRange {
  double min;
  double max;
  /// Whether min <= v <= max (false for NaN).
  constexpr bool contains(double v) const { return v >= min && v <= max; }
};

/// Ranges of the PCL-facing class (field names and units as in the structs).
namespace limits {
constexpr ValueRange kResolution_m{0.0002, 0.05};       ///< setResolution(), metres per cell
constexpr ValueRange kFillHoles_px{0, 50};              ///< setFillHoles(), passes
constexpr ValueRange kBackgroundTolerance_m{0.0, 0.1};  ///< setBackgroundCloud(), metres
constexpr ValueRange kWidthStep_m{1e-5, 1.0};           ///< SearchParams::width_step_m
constexpr ValueRange kAngleStep_rad{1e-4,
                                    2 * 3.14159265358979323846};  ///< SearchParams::angle_step_rad
constexpr ValueRange kLevelStep_m{1e-5, 1.0};                     ///< SearchParams::level_step_m
constexpr ValueRange kMaxLevels{1, 1000};                         ///< SearchParams::max_levels
constexpr ValueRange kMinContactArea_m2{0.0, 0.01};  ///< SearchParams::min_contact_area_m2, m²
constexpr ValueRange kMinContactRatio{0.0, 1.0};     ///< SearchParams::min_contact_ratio
constexpr ValueRange kCollisionTolerance_cells{0.0,
                                               1e6};  ///< SearchParams::collision_tolerance_cells
constexpr ValueRange kSmoothingSigma_m{-1.0, 1.0};    ///< SearchParams::smoothing_sigma_m
constexpr ValueRange kMinScore{0.0, 1.0};             ///< SearchParams::min_score
constexpr ValueRange kMaxPeaksPerMap{1, 100000};      ///< SearchParams::max_peaks_per_map
constexpr ValueRange kStopScore{-1.0, 1.0};           ///< SearchParams::stop_score
constexpr ValueRange kThreads{0, 1024};               ///< SearchParams::threads (0 = all)
constexpr ValueRange kTopK{1, 100000};                ///< RankingParams::top_k
constexpr ValueRange kNmsDistance_m{-1.0, 10.0};      ///< RankingParams::nms_distance_m
/// setMaxWork(), cell-evaluations (infinity: no limit; default kDefaultMaxWork in work_budget.h)
constexpr ValueRange kMaxWork{1.0, std::numeric_limits<double>::infinity()};
/// setMaxMemory(), bytes (infinity: no limit; default kDefaultMaxMemory_bytes in work_budget.h)
constexpr ValueRange kMaxMemory_bytes{1.0, std::numeric_limits<double>::infinity()};

// Ranges of detect options in the options' units (mm, degrees, ...), where
// the option's range is not a setter's range converted.
/// --nms-distance-mm: RankingParams::nms_distance_m without its negative values, mm
constexpr ValueRange kNmsDistanceOption_mm{0.0, kNmsDistance_m.max * 1000.0};
constexpr ValueRange kRefineWidthStep_mm{0.01, 100.0};   ///< --refine-width-mm
constexpr ValueRange kRefineAngleStep_deg{0.01, 90.0};   ///< --refine-angle-deg
constexpr ValueRange kContributionRatio{1e-6, 1.0};      ///< --contribution-ratio
constexpr ValueRange kEigenCount{1, 10000};              ///< --eigen-count, templates
constexpr ValueRange kFitOrderJ{0, 20};                  ///< --fit-order J
constexpr ValueRange kFitOrderK{0, 60};                  ///< --fit-order K
constexpr ValueRange kTcpOffset_mm{0.0, 2000.0};         ///< --tcp-offset-mm
constexpr ValueRange kPregrasp_mm{0.0, 2000.0};          ///< --pregrasp-mm
constexpr ValueRange kDepthScale_m_per_unit{1e-9, 1.0};  ///< --depth-scale (Python depth_scale=)
constexpr ValueRange kHeightMapPixel_mm{0.001, 1000.0};  ///< --pixel-mm
constexpr ValueRange kHeightMapStep_mm{0.0001, 1000.0};  ///< --height-step-mm
}  // namespace limits

}  // namespace graspability
