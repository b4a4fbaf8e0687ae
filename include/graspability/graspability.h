#pragma once
/// @file graspability.h
/// @brief Umbrella header of the graspability core library (the PCL class,
///        hands, templates, eigen banks, height maps, search, ranking and the
///        pipeline). The io library (io/io.h) and the synthetic scenes
///        (synthetic/synthetic.h) have their own targets and headers.
#include <graspability/eigen/eigen_bank.h>
#include <graspability/eigen/eigen_engine.h>
#include <graspability/eigen/eigen_options.h>
#include <graspability/eigen/eigenfunction.h>
#include <graspability/estimation_core.h>
#include <graspability/graspability_estimation.h>
#include <graspability/hand/hand_model.h>
#include <graspability/height_map/height_map.h>
#include <graspability/height_map/container.h>
#include <graspability/height_map/height_map_projection.h>
#include <graspability/height_map/map_coverage.h>
#include <graspability/method.h>
#include <graspability/pipeline.h>
#include <graspability/progress.h>
#include <graspability/ranking/candidates.h>
#include <graspability/ranking/grasp.h>
#include <graspability/ranking/grasp_verifier.h>
#include <graspability/ranking/metrics.h>
#include <graspability/search/evaluator.h>
#include <graspability/search/exact_engine.h>
#include <graspability/search/level_masks.h>
#include <graspability/search/refine.h>
#include <graspability/scene/scene.h>
#include <graspability/scene/scene_params.h>
#include <graspability/search/response_engine.h>
#include <graspability/search/search_params.h>
#include <graspability/search/work_budget.h>
#include <graspability/templates/template_bank.h>
