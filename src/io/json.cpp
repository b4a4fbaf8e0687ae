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
          {"quaternion_xyzw",
           nlohmann::ordered_json::array({number(q.x()), number(q.y()), number(q.z()), number(q.w())})},
          {"opening_width_m", number(g.opening_width_m)},
          {"insertion_depth_m", number(g.insertion_depth_m)},
          {"level_m", number(g.level_m)},
          {"angle_rad", number(g.angle_rad)},
          {"angle_deg", number(g.angle_rad * 180.0 / kPi)},
          {"pixel", point2(g.pixel)},
          {"fingertips_m", tips}};
}

}  // namespace

std::string graspsToJson(const std::vector<Grasp>& grasps, const HandModel& hand,
                         const std::string& input_name, const ContainerInfo* container,
                         const JsonFrame* frame) {
  const JsonFrame out_frame = frame ? *frame : JsonFrame{};
  nlohmann::ordered_json doc;
  doc["input"] = input_name;
  doc["frame"] = out_frame.description;
  doc["hand"] = handJson(hand);
  if (container) {
    using detail::kPi;
    const ContainerInfo& c = *container;
    nlohmann::ordered_json support{{"found", c.support_found}};
    if (c.support_found) {
      support["plane_camera"] = nlohmann::ordered_json::array(
          {number(c.plane_camera[0]), number(c.plane_camera[1]), number(c.plane_camera[2]),
           number(c.plane_camera[3])});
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
