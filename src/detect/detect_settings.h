#pragma once
/// @file detect/detect_settings.h
/// @brief The options of `graspability detect` that configure a
///        GraspabilityEstimation, in the flags' units (mm, degrees, MiB), and
///        the one function that applies them. Shared by the CLI and the Python
///        bindings, so that both run the same search on the same options.

#include "eigen/eigen_engine.h"
#include <graspability/graspability_estimation.h>
#include <graspability/io/io.h>
#include <graspability/method.h>
#include "pipeline.h"
#include <graspability/ranking/grasp.h>
#include "search/evaluator.h"
#include "search/work_budget.h"

#include "detail/angles.h"

#include <Eigen/Core>
#include <pcl/point_types.h>

#include <optional>
#include <string>

namespace graspability {

/// Estimator options of `graspability detect`; each default is the flag's
/// default. Field names are the flags' names (`width_step_mm` is
/// --width-step-mm), units are the flags' units. The option table
/// (detect/detect_options.h) names the flag, keyword, range and help of each.
struct DetectSettings {
  Method method = Method::Exact;                                ///< --method
  double resolution_mm = 2.0;                                   ///< --resolution-mm, mm per cell
  double width_step_mm = SearchParams{}.width_step_m * 1000.0;  ///< --width-step-mm
  double angle_step_deg =
      SearchParams{}.angle_step_rad * 180.0 / detail::kPi;            ///< --angle-step-deg
  double level_step_mm = SearchParams{}.level_step_m * 1000.0;        ///< --level-step-mm
  int max_levels = SearchParams{}.max_levels;                         ///< --max-levels
  int threads = 0;                                                    ///< --threads (0 = all cores)
  UnknownCells unknown = UnknownCells::ShadowCeiling;                 ///< --unknown
  double min_contact_mm2 = SearchParams{}.min_contact_area_m2 * 1e6;  ///< --min-contact-mm2
  double min_contact_ratio = SearchParams{}.min_contact_ratio;        ///< --min-contact-ratio
  bool container = true;  ///< --container auto (true) or none (false)
  bool workspace = true;  ///< --workspace auto (true) or none (false)
  /// How the input was seen: Orthographic for --heightmap images without --sensor-origin.
  SensorView sensor_view = SensorView::Perspective;
  std::optional<Eigen::Vector3d> sensor_origin_m;  ///< --sensor-origin, metres
  int top = RankingParams{}.top_k;                 ///< --top
  double nms_distance_mm = 0.0;  ///< --nms-distance-mm (0 = half the smallest opening)
  ApproachMode approach_mode = ApproachMode::ByView;    ///< --approach (approachModeNamed())
  Eigen::Vector3d approach = Eigen::Vector3d(0, 0, 1);  ///< --approach X,Y,Z (camera: 0,0,1)
  int fill_holes = 0;                                   ///< --fill-holes, passes
  /// Eigen methods: fit orders (--fit-order); bank_path, bank.resolution_m and the
  /// kept templates are set by configureEstimation() from the fields below.
  EigenEngineOptions eigen;
  std::string bank;                       ///< --bank (empty: build the bank)
  double contribution_ratio = 0.0;        ///< --contribution-ratio (0: the bank's default)
  int eigen_count = 0;                    ///< --eigen-count (0: by contribution ratio)
  bool refine = PipelineParams{}.refine;  ///< --refine / --no-refine
  double refine_width_mm = 1.0;           ///< --refine-width-mm
  double refine_angle_deg = 1.0;          ///< --refine-angle-deg
  double max_work = kDefaultMaxWork;      ///< --max-work, cell-evaluations
  double max_memory_mb = kDefaultMaxMemory_bytes / (1024.0 * 1024.0);  ///< --max-memory-mb, MiB
};

/// Applies `settings` to `est` (resolution, search and ranking parameters,
/// unknown cells, container mode, sensor origin, approach, hole filling,
/// method, refinement, budgets). Leaves the input, hand, background, mask,
/// indices and sensor pose alone.
/// @throws std::invalid_argument from the estimator's setters for a value
///         outside their ranges (limits.h), naming the library's parameter.
void configureEstimation(GraspabilityEstimation<pcl::PointXYZ>& est,
                         const DetectSettings& settings);

/// The JSON's "parameters" block (DetectionRecord): what `est` ran with, read
/// back from it after compute(); `version` is the library version to record.
DetectionRecord describeDetection(const GraspabilityEstimation<pcl::PointXYZ>& est,
                                  const std::string& version);

}  // namespace graspability
