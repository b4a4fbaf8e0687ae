#pragma once
/// @file graspability.h
/// @brief Umbrella header of the graspability core library's public API: the
///        PCL class, hands, templates, eigen banks, the scene stage (height
///        maps, support and container), the parameter structs and grasps. The
///        engines, the search and the pipeline are internal (src/). The io
///        library (io/io.h) and the synthetic scenes (synthetic/synthetic.h)
///        have their own targets and headers.
#include <graspability/eigen/eigen_bank.h>
#include <graspability/eigen/eigen_options.h>
#include <graspability/eigen/eigenfunction.h>
#include <graspability/estimation_core.h>
#include <graspability/graspability_estimation.h>
#include <graspability/hand/hand_lookup.h>
#include <graspability/hand/hand_model.h>
#include <graspability/scene/height_map.h>
#include <graspability/scene/container.h>
#include <graspability/scene/height_map_projection.h>
#include <graspability/scene/map_coverage.h>
#include <graspability/method.h>
#include <graspability/progress.h>
#include <graspability/ranking/grasp.h>
#include <graspability/ranking/metrics.h>
#include <graspability/scene/scene.h>
#include <graspability/scene/scene_params.h>
#include <graspability/search/search_params.h>
#include <graspability/search/work_estimate.h>
#include <graspability/templates/template_bank.h>
