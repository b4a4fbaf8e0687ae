#pragma once
/// @file detect/detect_options.h
/// @brief The option table of `graspability detect` and of the Python
///        module's detect()/detect_depth(): every option declared once, with
///        its flag and keyword, unit, range, default, help, the field it sets
///        and the JSON "parameters" key that records it. The CLI builds its
///        CLI11 flags from it (apps/cmd_detect.cpp), the Python module its
///        keyword arguments and their docs (python/options.cpp); both check
///        values against its ranges (limits.h) and its method restrictions.

#include <graspability/limits.h>

#include "detect/detect_settings.h"

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace graspability {

/// The values of the detect options: the estimator's (DetectSettings), the
/// JSON frame's and the CLI's input-format flags, each in its option's unit.
/// The options' defaults are the defaults of these fields.
struct DetectValues : DetectSettings {
  double tcp_offset_mm = 0.0;                                     ///< --tcp-offset-mm
  double pregrasp_mm = JsonFrame{}.pregrasp_distance_m * 1000.0;  ///< --pregrasp-mm
  double depth_scale = 0.0;      ///< --depth-scale, metres per unit (0: the format's default)
  bool heightmap = false;        ///< --heightmap
  double pixel_mm = 0.0;         ///< --pixel-mm
  double height_step_mm = 0.0;   ///< --height-step-mm
  bool zero_is_unknown = false;  ///< --zero-is-unknown
  bool no_bank_cache = false;    ///< --no-bank-cache
};

/// What an option's value is.
enum class OptionType {
  Number,   ///< a real number in `range` (`number` field)
  Integer,  ///< an integer in `range` (`integer` field)
  Switch,   ///< on or off (`flag` field; CLI: a flag, Python: True/False)
  Choice,   ///< one of `choices` (set by `choose`)
  Text,     ///< a file name or text the surface reads (`text` field when set)
  Object,   ///< a value the surface reads: comma-separated numbers, a file (CLI) or an array
            ///< (Python)
};

/// Which methods an option applies to.
enum class OptionMethods { All, Eigen, EigenFit };

/// One option of detect. Built with option() and the setters below.
struct DetectOption {
  std::string flag;     ///< CLI flag(s), CLI11 syntax: "--width-step-mm", "--refine,!--no-refine"
  std::string keyword;  ///< Python keyword argument ("width_step_mm"); empty: CLI only
  OptionType type = OptionType::Text;
  std::string unit;  ///< unit of the value in messages and help ("mm", "degrees"; "": none)
  ValueRange range{0.0, 0.0};  ///< Number, Integer: accepted values, in `unit`
  /// Number, Integer: the field's value that means "not given" (Python None, no CLI
  /// default shown), e.g. 0 for --contribution-ratio; NaN when every value is a value.
  double unset = std::numeric_limits<double>::quiet_NaN();
  bool cli_shows_default = true;     ///< the CLI help shows "=default"
  std::vector<std::string> choices;  ///< Choice: accepted names
  std::string default_text;          ///< Text, Object: the default as shown ("camera"; "": None)
  std::string type_name;             ///< CLI type name of Text and Object options ("FILE", "X,Y,Z")
  std::string help;                  ///< CLI help
  std::string keyword_help;          ///< Python docs (the flag is appended in brackets)
  OptionMethods methods = OptionMethods::All;
  /// The key of the JSON "parameters" block that records the option ("" : none),
  /// the factor from the option's unit to the record's and, for a choice, the
  /// record's name of each choice. `record_resolved`: the record holds the value
  /// the search resolved (e.g. the threads started for threads 0), not the option's.
  std::string record_key;
  double record_scale = 1.0;
  std::vector<std::string> record_choices;
  bool record_resolved = false;
  /// The library's names of what the option sets, as its messages name them
  /// ("HeightMapParams::resolution_m", "setMaxWork"): a surface rewrites them
  /// into its own terms (the Python module: into the keyword).
  std::vector<std::string> library_names;

  double DetectValues::*number = nullptr;
  int DetectValues::*integer = nullptr;
  bool DetectValues::*flag_field = nullptr;
  std::string DetectValues::*text = nullptr;
  /// Choice: sets the field from a name of `choices`; `chosen`: the field's name.
  void (*choose)(DetectValues&, const std::string&) = nullptr;
  std::string (*chosen)(const DetectValues&) = nullptr;

  /// The first flag name ("--refine" of "--refine,!--no-refine").
  std::string flagName() const;
  /// The flags as help text names them ("--refine / --no-refine").
  std::string flagText() const;
  /// The default as text: "5", "exact"; "" when the option has none.
  std::string defaultText() const;
  /// Whether `values` holds a value other than the option's "not given" one
  /// (Number and Integer with `unset`, Text with a field; other types: false).
  bool given(const DetectValues& values) const;
};

/// The options in the order the CLI help and the Python docs list them.
const std::vector<DetectOption>& detectOptions();

/// The option of a flag ("--top") or keyword ("top").
/// @throws std::out_of_range for a name that is no option.
const DetectOption& detectOption(const std::string& flag_or_keyword);

/// The first option of `given` (flags or keywords, in table order) that does
/// not apply to `method` (e.g. --bank without an eigen method), or null.
const DetectOption* firstMisplacedOption(Method method, const std::vector<std::string>& given);

/// The mode of a named --approach / approach= value ("default", "camera",
/// "auto", "gravity"; camera is ApproachMode::Fixed along +z); false for any
/// other text (an X,Y,Z axis).
bool approachModeNamed(const std::string& name, ApproachMode& mode);
/// The JSON "parameters" record of a mode: "by_view", "fixed", "support_plane", "gravity".
std::string approachModeRecord(ApproachMode mode);

/// "%g" text of a number, as help texts and messages show ranges and defaults.
std::string optionNumber(double v);

}  // namespace graspability
