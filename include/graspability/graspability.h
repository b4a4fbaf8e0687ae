#pragma once
/// @file graspability.h
/// @brief Umbrella header of the graspability core library.
#include <graspability/eigen_bank.h>
#include <graspability/eigen_engine.h>
#include <graspability/eigenfunction.h>
#include <graspability/evaluator.h>
#include <graspability/grasp.h>
#include <graspability/grasp_verifier.h>
#include <graspability/graspability_estimation.h>
#include <graspability/hand_model.h>
#include <graspability/height_map.h>
#include <graspability/height_map_projection.h>
#include <graspability/synthetic.h>
#include <graspability/template_bank.h>
