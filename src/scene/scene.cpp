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
#include <vector>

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
  // ApproachMode::ByView: decided in buildScene() from the support found
  // along the given axis (chooseByView()).
  choice.source = "camera";
  return choice;
}

/// ApproachMode::ByView without a camera pose: the support found in `probe`
/// (the map along the given axis) decides; its normal is taken when it is more
/// than params.oblique_view_rad from the axis. `probe` keeps its heights.
ApproachChoice chooseByView(HeightMap& probe, const std::vector<Eigen::Vector3f>& points,
                            const SceneParams& params) {
  ApproachChoice choice;
  choice.axis = probe.frame.approach;
  choice.source = "camera";
  const ContainerInfo support =
      detectSupportAndContainer(probe, params.container_params, /*label_container=*/false);
  probe.support_m.release();
  probe.background.release();
  Eigen::Vector3d normal;
  if (support.support_found) {
    normal = support.plane_camera.head<3>().normalized();
  } else {
    // Seen too obliquely for the map's support (steep floors lose their
    // cells): the dominant plane of a regular subsample of the points.
    constexpr std::size_t kSample = 20000;
    const std::size_t stride = std::max<std::size_t>(1, points.size() / kSample);
    std::vector<Eigen::Vector3f> sample;
    sample.reserve(points.size() / stride + 1);
    for (std::size_t i = 0; i < points.size(); i += stride) sample.push_back(points[i]);
    try {
      normal = estimateSupportApproach(sample);
    } catch (const std::runtime_error&) {
      choice.reason = "no support plane found: the given axis";
      return choice;
    }
  }
  choice.view_tilt_rad = std::acos(std::clamp(normal.dot(choice.axis), -1.0, 1.0));
  if (choice.view_tilt_rad > params.oblique_view_rad) {
    choice.axis = normal;
    choice.source = "support_normal";
    choice.reason = "an oblique view: the support's normal is " + degrees(choice.view_tilt_rad) +
                    " from the given axis (over " + degrees(params.oblique_view_rad) + ")";
  } else {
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
  const bool by_view = params.approach_mode == ApproachMode::ByView && !params.down_camera;
  if (by_view) {
    // The map along the given axis decides; it is kept when the view is not oblique.
    scene.map = projectHeightMap(input.points, map_params);
    scene.approach = chooseByView(scene.map, input.points, params);
    if (scene.approach.source == "support_normal") {
      map_params.approach = scene.approach.axis;
      scene.map = projectHeightMap(input.points, map_params);
    }
  }
  scene.times.approach_s = secondsSince(t);

  if (!by_view) scene.map = projectHeightMap(input.points, map_params);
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
