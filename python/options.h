#pragma once
// The keyword options of detect() and detect_depth(), read and documented
// from the option table of `graspability detect` (detect/detect_options.h):
// the same names (--width-step-mm is width_step_mm=), units, ranges and defaults.

#include "detect/detect_options.h"

#include <pybind11/pybind11.h>

#include <array>
#include <optional>
#include <string>

namespace graspability::python {

namespace py = pybind11;

/// What detect() and detect_depth() set up: the option values and the options
/// the module reads itself (arrays or file names).
struct Request {
  DetectValues values;                       ///< estimator settings, tcp and pre-grasp
  std::optional<std::array<double, 6>> roi;  ///< camera-frame box, metres
  py::object mask = py::none();              ///< (H, W) array or PNG file name
  py::object background = py::none();        ///< same kind as the input
  py::object camera_pose = py::none();       ///< 4x4 / 3x4 array or text file name
  std::optional<int> fit_order_j, fit_order_k;
};

/// The Request of the keyword arguments; TypeError for an unknown keyword or
/// a value of the wrong type, ValueError for a value out of range.
Request readOptions(const py::kwargs& kwargs);

/// A library message in the module's terms: the flags (--resolution-mm 2) and
/// library names (HeightMapParams::resolution_m, setMaxWork()) the option
/// table knows for a keyword option become the keyword (resolution_mm=2,
/// max_work=), "(CLI: ...)" asides are dropped and the C++ example of the
/// scale check is given in Python.
std::string pythonTerms(const std::string& message);

/// One line per keyword: "    name=default: help (--flag)".
std::string optionsDoc();

/// The keyword options as dicts (keyword, flag, type, unit, min, max, default,
/// choices, record_key, record_scale, record_choices, record_resolved): the
/// table behind detect()'s keywords, the CLI's flags and the JSON "parameters".
py::list optionTable();

}  // namespace graspability::python
