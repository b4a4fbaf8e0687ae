/// @file scene/scene.cpp
/// @brief buildScene() (scene.h): the scene stage's steps in their order.

#include <graspability/scene/scene.h>

#include <graspability/scene/height_map_projection.h>

#include "detail/clock.h"

#include <algorithm>
#include <chrono>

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

}  // namespace

Scene buildScene(const SceneInput& input, const SceneParams& params) {
  Scene scene;
  Clock::time_point t = Clock::now();
  HeightMapParams map_params = params.map;
  if (params.approach_mode == ApproachMode::SupportPlane)
    map_params.approach = estimateSupportApproach(input.points);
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
  }
  scene.times.container_s = secondsSince(t);
  scene.coverage = measureCoverage(scene.map);
  return scene;
}

}  // namespace graspability
