/// @file io/json.cpp
/// @brief graspsToJson(): the JSON document of a detection. Every key carries
///        its unit (_m, _rad, _deg); directions and rotations are unitless.

#include <graspability/io/io.h>

#include "detail/angles.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace graspability {
namespace {

/// A number, or null when it is not finite (JSON has no NaN).
nlohmann::ordered_json number(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

nlohmann::ordered_json vec(const Eigen::Vector3d& v) {
  return nlohmann::ordered_json::array({number(v.x()), number(v.y()), number(v.z())});
}

nlohmann::ordered_json point2(const Eigen::Vector2d& v) {
  return nlohmann::ordered_json::array({number(v.x()), number(v.y())});
}

nlohmann::ordered_json handJson(const HandModel& hand) {
  nlohmann::ordered_json fingers = nlohmann::ordered_json::array();
  for (const Finger& f : hand.fingers()) {
    nlohmann::ordered_json polygon = nlohmann::ordered_json::array();
    for (const Eigen::Vector2d& p : f.polygon_m) polygon.push_back(point2(p));
    fingers.push_back({{"direction_rad", number(f.direction_rad)},
                       {"contact_breadth_m", number(f.contact_breadth_m)},
                       {"polygon_m", polygon}});
  }
  return {{"type", hand.typeName()},
          {"finger_width_m", number(hand.fingerWidth_m())},
          {"finger_breadth_m", number(hand.fingerBreadth_m())},
          {"opening_min_m", number(hand.openingMin_m())},
          {"opening_max_m", number(hand.openingMax_m())},
          {"insertion_depth_m", number(hand.insertionDepth_m())},
          {"symmetry_period_rad", number(hand.symmetryPeriod_rad())},
          {"fingers", fingers}};
}

/// [u, v] of the grasp's position in the input image, or null.
nlohmann::ordered_json imagePixel(const Grasp& g, const JsonFrame& frame) {
  Eigen::Vector2d uv;
  if (!frame.image.project(frame.to_cloud * g.position_m, uv)) return nullptr;
  return point2(uv);
}

nlohmann::ordered_json parametersJson(const DetectionRecord& r) {
  using detail::kPi;
  return {{"library_version", r.version},
          {"method", r.method},
          {"resolution_m", number(r.resolution_m)},
          {"width_step_m", number(r.width_step_m)},
          {"angle_step_rad", number(r.angle_step_rad)},
          {"angle_step_deg", number(r.angle_step_rad * 180.0 / kPi)},
          {"level_step_m", number(r.level_step_m)},
          {"max_levels", r.max_levels},
          {"levels_searched", r.levels_searched},
          {"refine", r.refine},
          {"refine_width_step_m", number(r.refine_width_step_m)},
          {"refine_angle_step_rad", number(r.refine_angle_step_rad)},
          {"min_contact_area_m2", number(r.min_contact_area_m2)},
          {"min_contact_ratio", number(r.min_contact_ratio)},
          {"min_score", number(r.min_score)},
          {"unknown_cells", r.unknown_cells},
          {"sensor_view", r.sensor_view},
          {"approach_mode", r.approach_mode},
          {"approach_axis", vec(r.approach_axis)},
          {"approach_source", r.approach_source},
          {"approach_reason", r.approach_reason},
          {"container_mode", r.container_mode},
          {"workspace_mode", r.workspace_mode},
          {"top_k", r.top_k},
          {"nms_distance_m", number(r.nms_distance_m)},
          {"threads", r.threads}};
}

nlohmann::ordered_json graspJson(const Grasp& g, const HandModel& hand, const JsonFrame& frame) {
  nlohmann::ordered_json rotation = nlohmann::ordered_json::array();
  for (int r = 0; r < 3; ++r) {
    rotation.push_back(nlohmann::ordered_json::array(
        {number(g.rotation(r, 0)), number(g.rotation(r, 1)), number(g.rotation(r, 2))}));
  }
  const Eigen::Quaterniond q = g.quaternion();
  nlohmann::ordered_json tips = nlohmann::ordered_json::array();
  for (const Eigen::Vector3d& t : g.fingertips(hand)) tips.push_back(vec(t));
  using detail::kPi;
  return {{"rank", g.rank},
          {"score", number(g.score)},
          {"position_m", vec(g.position_m)},
          {"tcp_position_m", vec(g.tcpPosition_m(frame.tcp_offset_m))},
          {"pregrasp_position_m",
           vec(g.pregraspPosition_m(frame.tcp_offset_m, frame.pregrasp_distance_m))},
          {"approach", vec(g.approach())},
          {"closing", vec(g.closing())},
          {"breadth", vec(g.breadth())},
          {"rotation", rotation},
          {"quaternion_xyzw", nlohmann::ordered_json::array(
                                  {number(q.x()), number(q.y()), number(q.z()), number(q.w())})},
          {"opening_width_m", number(g.opening_width_m)},
          {"insertion_depth_m", number(g.insertion_depth_m)},
          {"level_m", number(g.level_m)},
          {"angle_rad", number(g.angle_rad)},
          {"angle_deg", number(g.angle_rad * 180.0 / kPi)},
          {"pixel", point2(g.pixel)},
          {"image_pixel", imagePixel(g, frame)},
          {"fingertips_m", tips}};
}

}  // namespace

std::string graspsToJson(const std::vector<Grasp>& grasps, const HandModel& hand,
                         const std::string& input_name, const ContainerInfo* container,
                         const JsonFrame* frame, const DetectionRecord* record) {
  const JsonFrame out_frame = frame ? *frame : JsonFrame{};
  nlohmann::ordered_json doc;
  doc["schema_version"] = kJsonSchemaVersion;
  doc["input"] = input_name;
  doc["frame"] = out_frame.description;
  if (record) doc["parameters"] = parametersJson(*record);
  doc["hand"] = handJson(hand);
  if (container) {
    using detail::kPi;
    const ContainerInfo& c = *container;
    nlohmann::ordered_json support{{"found", c.support_found}};
    if (c.support_found) {
      support["plane_camera"] =
          nlohmann::ordered_json::array({number(c.plane_camera[0]), number(c.plane_camera[1]),
                                         number(c.plane_camera[2]), number(c.plane_camera[3])});
      support["tilt_deg"] = number(c.tilt_rad * 180.0 / kPi);
      support["ripple_m"] = number(c.ripple_m);
    }
    doc["support"] = support;
    nlohmann::ordered_json box{{"found", c.container_found}};
    if (c.container_found) {
      box["wall_cells"] = c.wall_cells;
      box["wall_height_m"] = number(c.wall_height_m);
      box["excluded_cells"] = c.container_cells;
      nlohmann::ordered_json outline = nlohmann::ordered_json::array();
      for (const auto& p : c.floor_outline_cells) outline.push_back(point2(p));
      box["floor_outline_cells"] = outline;
    }
    doc["container"] = box;
  }
  doc["grasp_count"] = grasps.size();
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const Grasp& g : grasps) list.push_back(graspJson(g, hand, out_frame));
  doc["grasps"] = list;
  // Replace invalid UTF-8 in file names instead of throwing.
  return doc.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

}  // namespace graspability
