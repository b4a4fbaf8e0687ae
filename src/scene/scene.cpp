/// @file scene/scene.cpp
/// @brief buildScene() (scene.h): the scene stage's steps in their order.

#include <graspability/scene/scene.h>

#include <graspability/scene/height_map_projection.h>
#include <graspability/scene/workspace.h>

#include "detail/clock.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace graspability {
namespace {

using detail::Clock;
using detail::secondsSince;

/// The background and object-mask labels, then the ceiling of the unknown cells.
void labelAndBound(Scene& scene, const SceneInput& input, const SceneParams& params) {
  if (input.background) {
    const HeightMap background_map = projectIntoFrame(*input.background, scene.map);
    markBackground(scene.map, background_map, params.background_tolerance_m);
  }
  if (input.object_points) {
    const HeightMap object_map = projectIntoFrame(*input.object_points, scene.map);
    markOutsideMask(scene.map, object_map);
  }
  if (params.unknown != UnknownCells::ShadowCeiling) return;
  const int hole_passes = std::max(2, params.map.fill_holes_px);
  if (params.view == SensorView::Orthographic) {
    computeOrthographicCeiling(scene.map, hole_passes);
  } else {
    computeShadowCeiling(scene.map, input.points, input.sensor_origin_m, hole_passes,
                         params.threads);
  }
}

std::string degrees(double rad) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << rad * 180.0 / M_PI << " deg";
  return s.str();
}

/// The approach axis of params.approach_mode, and why it was taken.
ApproachChoice chooseApproach(const SceneInput& input, const SceneParams& params) {
  ApproachChoice choice;
  const Eigen::Vector3d fixed = params.map.approach.normalized();
  choice.axis = fixed;
  switch (params.approach_mode) {
    case ApproachMode::Fixed:
      choice.reason = "the given axis";
      return choice;
    case ApproachMode::SupportPlane:
      choice.axis = estimateSupportApproach(input.points);
      choice.source = "support_normal";
      choice.reason = "the dominant plane's normal (approach auto)";
      return choice;
    case ApproachMode::Gravity:
    case ApproachMode::ByView:
      break;
  }
  if (params.down_camera) {
    choice.axis = params.down_camera->normalized();
    choice.source = "gravity";
    choice.reason = "the world's down direction (camera pose)";
    return choice;
  }
  if (params.approach_mode == ApproachMode::Gravity) {
    throw std::invalid_argument(
        "graspability::buildScene: ApproachMode::Gravity needs the world's down direction "
        "(SceneParams::down_camera, set from the camera pose: setSensorPose(), --camera-pose)");
  }
  Eigen::Vector3d normal;
  try {
    normal = estimateSupportApproach(input.points);
  } catch (const std::runtime_error&) {
    choice.source = "camera";
    choice.reason = "no dominant plane to take the normal of: the given axis";
    return choice;
  }
  choice.view_tilt_rad = std::acos(std::clamp(normal.dot(fixed), -1.0, 1.0));
  if (choice.view_tilt_rad > params.oblique_view_rad) {
    choice.axis = normal;
    choice.source = "support_normal";
    choice.reason = "an oblique view: the dominant plane's normal is " +
                    degrees(choice.view_tilt_rad) + " from the given axis (over " +
                    degrees(params.oblique_view_rad) + ")";
  } else {
    choice.source = "camera";
    choice.reason = "a view along the support's normal: it is " + degrees(choice.view_tilt_rad) +
                    " from the given axis (at most " + degrees(params.oblique_view_rad) + ")";
  }
  return choice;
}

}  // namespace

Scene buildScene(const SceneInput& input, const SceneParams& params) {
  Scene scene;
  Clock::time_point t = Clock::now();
  HeightMapParams map_params = params.map;
  scene.approach = chooseApproach(input, params);
  map_params.approach = scene.approach.axis;
  scene.times.approach_s = secondsSince(t);

  scene.map = projectHeightMap(input.points, map_params);
  labelAndBound(scene, input, params);
  scene.times.height_map_s = secondsSince(t);

  if (params.detect_support) {
    // A background capture or an object mask already says what may be grasped.
    const bool label_container =
        params.container == ContainerMode::Auto && !input.background && !input.object_points;
    scene.container =
        detectSupportAndContainer(scene.map, params.container_params, label_container);
    // The workspace too: the background and the mask say what may be grasped.
    if (params.workspace.enabled && !input.background && !input.object_points)
      delimitWorkspace(scene.map, scene.container, input.view_edge_points, params.workspace);
  }
  scene.times.container_s = secondsSince(t);
  scene.coverage = measureCoverage(scene.map);
  return scene;
}

}  // namespace graspability
