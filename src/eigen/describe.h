#pragma once
/// @file eigen/describe.h
/// @brief Private helpers of the eigen-template module (eigen_bank.cpp,
///        eigen_engine.cpp, apps/cmd_bank.cpp): one-line descriptions for
///        error messages and reports.

#include <graspability/eigen/eigenfunction.h>
#include <graspability/hand/hand_model.h>

#include "detail/angles.h"

#include <cmath>
#include <sstream>
#include <string>

namespace graspability::detail {

/// "parallel hand (fingers 10 x 20 mm, opening 20–60 mm, insertion 30 mm)".
inline std::string describeHand(const HandModel& hand) {
  std::ostringstream s;
  s << hand.typeName() << " hand (";
  if (hand.type() == HandType::Polygon) {
    s << hand.fingers().size() << " finger polygons, symmetry "
      << hand.symmetryPeriod_rad() * 180.0 / kPi << "°";
  } else {
    s << "fingers " << hand.fingerWidth_m() * 1e3 << " x " << hand.fingerBreadth_m() * 1e3 << " mm";
  }
  s << ", opening " << hand.openingMin_m() * 1e3 << "–" << hand.openingMax_m() * 1e3
    << " mm, insertion " << hand.insertionDepth_m() * 1e3 << " mm)";
  return s.str();
}

/// "9 widths 20–60 mm by 5 mm x 36 angles 0–180° by 5° (324 states)".
inline std::string describeGrid(const TrainingGrid& g) {
  std::ostringstream s;
  s << g.n_widths << " widths " << g.width_min_m * 1e3 << "–" << g.widthMax_m() * 1e3 << " mm by "
    << g.width_step_m * 1e3 << " mm x " << g.n_angles << " angles 0–" << g.period_rad * 180.0 / kPi
    << "° by " << g.angle_step_rad * 180.0 / kPi << "° (" << g.states() << " states)";
  return s.str();
}

}  // namespace graspability::detail
