// The keyword options of the `graspability` Python module (options.h).

#include "options.h"

#include "conversions.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cctype>
#include <cmath>
#include <functional>
#include <map>
#include <regex>
#include <stdexcept>
#include <utility>
#include <vector>

namespace graspability::python {
namespace {

double toNumber(const std::string& key, const py::handle& v) {
  if (py::isinstance<py::bool_>(v) ||
      !(py::isinstance<py::int_>(v) || py::isinstance<py::float_>(v) ||
        py::hasattr(v, "__float__"))) {
    throw py::type_error(key + "= must be a number; got " +
                         py::str(py::type::of(v).attr("__name__")).cast<std::string>());
  }
  try {
    return v.cast<double>();
  } catch (const py::cast_error&) {
    throw py::type_error(key + "= must be a number");
  } catch (const py::error_already_set&) {
    throw py::type_error(key + "= must be a number");
  }
}

double number(const std::string& key, const py::handle& v, double min, double max,
              const std::string& unit) {
  const double x = toNumber(key, v);
  if (!(x >= min && x <= max)) {
    throw py::value_error(key + "=" + shortNumber(x) + " is outside [" + shortNumber(min) + ", " +
                          shortNumber(max) + "]" + (unit.empty() ? "" : " " + unit));
  }
  return x;
}

int integer(const std::string& key, const py::handle& v, double min, double max) {
  const double x = toNumber(key, v);
  if (x != std::floor(x)) throw py::value_error(key + "=" + shortNumber(x) + " is not an integer");
  return static_cast<int>(number(key, v, min, max, ""));
}

bool boolean(const std::string& key, const py::handle& v) {
  if (!py::isinstance<py::bool_>(v)) throw py::type_error(key + "= must be True or False");
  return v.cast<bool>();
}

std::string choice(const std::string& key, const py::handle& v,
                   const std::vector<std::string>& names) {
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "'" : ", '") + n + "'";
  if (!py::isinstance<py::str>(v)) throw py::type_error(key + "= must be one of " + list);
  const std::string s = v.cast<std::string>();
  for (const std::string& n : names) {
    if (s == n) return s;
  }
  throw py::value_error(key + "='" + s + "' is not one of " + list);
}

std::vector<double> numbers(const std::string& key, const py::handle& v, std::size_t count,
                            const std::string& form) {
  const py::array a = py::array::ensure(v);
  if (py::isinstance<py::str>(v) || !a ||
      (a.dtype().kind() != 'f' && a.dtype().kind() != 'i' && a.dtype().kind() != 'u')) {
    throw py::type_error(key + "= must be " + form);
  }
  const auto d = numericArray<double>(a, key + "=");
  if (d.ndim() != 1 || static_cast<std::size_t>(d.size()) != count) {
    throw py::value_error(key + "= must be " + form + " (" + std::to_string(count) +
                          " numbers); got shape " + shapeText(d));
  }
  std::vector<double> out(d.data(), d.data() + count);
  for (double x : out) {
    if (!std::isfinite(x)) throw py::value_error(key + "= must be " + form + " (finite numbers)");
  }
  return out;
}

/// Reads the keywords whose values the module converts itself (arrays, file
/// names, tuples); the table gives their names, help and defaults.
using Reader = std::function<void(const py::handle&, Request&)>;

const std::map<std::string, Reader>& customReaders() {
  static const std::map<std::string, Reader> readers = {
      {"approach",
       [](const py::handle& v, Request& r) {
         if (py::isinstance<py::str>(v)) {
           const std::string s = choice("approach", v, detectOption("approach").choices);
           approachModeNamed(s, r.values.approach_mode);
           r.values.approach = Eigen::Vector3d(0, 0, 1);
           return;
         }
         const std::vector<double> a = numbers(
             "approach", v, 3, "'default', 'camera', 'auto', 'gravity' or an (x, y, z) axis");
         const Eigen::Vector3d axis(a[0], a[1], a[2]);
         if (!(axis.norm() > 1e-9)) throw py::value_error("approach= is the zero vector");
         r.values.approach_mode = ApproachMode::Fixed;
         r.values.approach = axis;
       }},
      {"sensor_origin",
       [](const py::handle& v, Request& r) {
         if (v.is_none()) {
           r.values.sensor_origin_m.reset();
           return;
         }
         const std::vector<double> o =
             numbers("sensor_origin", v, 3, "an (x, y, z) position in metres");
         r.values.sensor_origin_m = Eigen::Vector3d(o[0], o[1], o[2]);
       }},
      {"fit_order",
       [](const py::handle& v, Request& r) {
         if (v.is_none()) {
           r.fit_order_j.reset();
           r.fit_order_k.reset();
           return;
         }
         const std::vector<double> jk = numbers("fit_order", v, 2, "(J, K)");
         const ValueRange& j = limits::kFitOrderJ;
         const ValueRange& k = limits::kFitOrderK;
         if (jk[0] != std::floor(jk[0]) || jk[1] != std::floor(jk[1]) || !j.contains(jk[0]) ||
             !k.contains(jk[1])) {
           throw py::value_error("fit_order=: J must be an integer in [" + shortNumber(j.min) +
                                 ", " + shortNumber(j.max) + "] and K an integer in [" +
                                 shortNumber(k.min) + ", " + shortNumber(k.max) + "]");
         }
         r.fit_order_j = static_cast<int>(jk[0]);
         r.fit_order_k = static_cast<int>(jk[1]);
       }},
      {"roi",
       [](const py::handle& v, Request& r) {
         if (v.is_none()) {
           r.roi.reset();
           return;
         }
         const std::vector<double> b = numbers("roi", v, 6, "(x0, y0, z0, x1, y1, z1) in metres");
         for (int i = 0; i < 3; ++i) {
           if (!(b[i] < b[i + 3])) {
             const char axis = static_cast<char>('x' + i);
             throw py::value_error(std::string("roi=: ") + axis + "0 = " + shortNumber(b[i]) +
                                   " must be smaller than " + axis +
                                   "1 = " + shortNumber(b[i + 3]));
           }
         }
         r.roi = std::array<double, 6>{b[0], b[1], b[2], b[3], b[4], b[5]};
       }},
      {"mask",
       [](const py::handle& v, Request& r) { r.mask = py::reinterpret_borrow<py::object>(v); }},
      {"background", [](const py::handle& v,
                        Request& r) { r.background = py::reinterpret_borrow<py::object>(v); }},
      {"camera_pose", [](const py::handle& v,
                         Request& r) { r.camera_pose = py::reinterpret_borrow<py::object>(v); }},
  };
  return readers;
}

/// Whether the option has no value of its own by default (Python: None).
bool noneByDefault(const DetectOption& o) { return o.defaultText().empty(); }

/// Sets `r` from the value `v` of keyword option `o`.
void readOption(const DetectOption& o, const py::handle& v, Request& r) {
  const std::string& key = o.keyword;
  DetectValues& values = r.values;
  switch (o.type) {
    case OptionType::Number:
      values.*o.number = v.is_none() && noneByDefault(o)
                             ? o.unset
                             : number(key, v, o.range.min, o.range.max, o.unit);
      return;
    case OptionType::Integer:
      values.*o.integer = v.is_none() && noneByDefault(o)
                              ? static_cast<int>(o.unset)
                              : integer(key, v, o.range.min, o.range.max);
      return;
    case OptionType::Switch:
      values.*o.flag_field = boolean(key, v);
      return;
    case OptionType::Choice:
      o.choose(values, choice(key, v, o.choices));
      return;
    case OptionType::Text:
      if (v.is_none()) {
        (values.*o.text).clear();
        return;
      }
      if (!py::isinstance<py::str>(v)) throw py::type_error(key + "= must be a file name");
      values.*o.text = v.cast<std::string>();
      return;
    case OptionType::Object:
      customReaders().at(key)(v, r);
      return;
  }
}

/// The keyword options, in the table's order.
const std::vector<const DetectOption*>& keywordOptions() {
  static const std::vector<const DetectOption*> list = [] {
    std::vector<const DetectOption*> out;
    for (const DetectOption& o : detectOptions()) {
      if (!o.keyword.empty()) out.push_back(&o);
    }
    return out;
  }();
  return list;
}

/// The default as Python code ("5", "'exact'", "True", "None").
std::string pythonDefault(const DetectOption& o) {
  const std::string text = o.defaultText();
  if (text.empty()) return "None";
  switch (o.type) {
    case OptionType::Switch:
      return text == "true" ? "True" : "False";
    case OptionType::Choice:
    case OptionType::Text:
    case OptionType::Object:
      return "'" + text + "'";
    default:
      return text;
  }
}

/// The default as a Python value.
py::object pythonDefaultValue(const DetectOption& o) {
  const DetectValues d;
  if (o.defaultText().empty()) return py::none();
  switch (o.type) {
    case OptionType::Number:
      return py::float_(d.*o.number);
    case OptionType::Integer:
      return py::int_(d.*o.integer);
    case OptionType::Switch:
      return py::bool_(d.*o.flag_field);
    default:
      return py::str(o.defaultText());
  }
}

const char* typeName(OptionType t) {
  switch (t) {
    case OptionType::Number:
      return "number";
    case OptionType::Integer:
      return "integer";
    case OptionType::Switch:
      return "switch";
    case OptionType::Choice:
      return "choice";
    case OptionType::Text:
      return "text";
    case OptionType::Object:
      return "object";
  }
  return "?";
}

/// `text` with each match of `re` replaced by `with(match)`.
std::string replaceEach(const std::string& text, const std::regex& re,
                        const std::function<std::string(const std::smatch&)>& with) {
  std::string out;
  auto from = text.cbegin();
  for (std::sregex_iterator it(text.cbegin(), text.cend(), re), end; it != end; ++it) {
    out.append(from, (*it)[0].first);
    out += with(*it);
    from = (*it)[0].second;
  }
  out.append(from, text.cend());
  return out;
}

std::string regexQuoted(const std::string& s) {
  static const std::regex special(R"([.^$|()\[\]{}*+?\\])");
  return std::regex_replace(s, special, R"(\$&)");
}

/// The flag names of an option ("--refine", "!--no-refine" of "--refine,!--no-refine").
std::vector<std::string> flagNames(const DetectOption& o) {
  std::vector<std::string> out;
  std::size_t from = 0;
  while (from <= o.flag.size()) {
    const std::size_t comma = o.flag.find(',', from);
    const std::size_t to = comma == std::string::npos ? o.flag.size() : comma;
    if (to > from) out.push_back(o.flag.substr(from, to - from));
    from = to + 1;
  }
  return out;
}

/// `text` with the flags and library names of option `o` as its keyword.
std::string keywordTerms(const std::string& text, const DetectOption& o) {
  std::string out = text;
  for (std::string flag : flagNames(o)) {
    const bool negated = flag[0] == '!';
    if (negated) flag.erase(0, 1);
    // The flag, then its value when the message gives one ("--fill-holes 1", "--approach auto").
    const std::regex re(regexQuoted(flag) +
                        R"((?![A-Za-z0-9-])(?: ([-+]?[0-9][0-9.eE+-]*|[a-z][a-z-]*))?)");
    out = replaceEach(out, re, [&](const std::smatch& m) {
      if (negated) return o.keyword + "=False" + (m[1].matched ? " " + m[1].str() : "");
      if (!m[1].matched) return o.keyword + "=";
      const std::string value = m[1].str();
      if (std::isdigit(static_cast<unsigned char>(value.back()))) return o.keyword + "=" + value;
      for (const std::string& c : o.choices) {
        if (c == value) return o.keyword + "='" + value + "'";
      }
      return o.keyword + "= " + value;
    });
  }
  for (const std::string& name : o.library_names) {
    // "setMaxWork()", "setFillHoles(1)", "SearchParams::threads".
    const std::regex re(regexQuoted(name) + R"((?![A-Za-z0-9_])(?:\(([^()]*)\))?)");
    out = replaceEach(out, re, [&](const std::smatch& m) { return o.keyword + "=" + m[1].str(); });
  }
  return out;
}

}  // namespace

std::string pythonTerms(const std::string& message) {
  // C++ advice of library messages that no option stands for, as Python code.
  static const std::pair<const char*, const char*> kPhrases[] = {
      {"pcl::transformPointCloud with Eigen::Affine3f(Eigen::Scaling(0.001f))",
       "points * 0.001 (detect_depth(): depth_scale=)"},
  };
  std::string out = message;
  for (const auto& [cpp, python] : kPhrases) {
    for (std::size_t at = out.find(cpp); at != std::string::npos; at = out.find(cpp, at)) {
      out.replace(at, std::char_traits<char>::length(cpp), python);
      at += std::char_traits<char>::length(python);
    }
  }
  for (const DetectOption* o : keywordOptions()) out = keywordTerms(out, *o);
  // What the CLI calls the same settings is no help in Python.
  out = std::regex_replace(out, std::regex(R"( \(CLI: [^()]*\))"), "");
  // "threads=, threads=" (two library names of one keyword) said once.
  static const std::regex repeated(R"(\b([a-z_]+=[^\s,/()]*)((, | / )\1(?![^\s,/()]))+)");
  return std::regex_replace(out, repeated, "$1");
}

std::string optionsDoc() {
  std::string doc;
  for (const DetectOption* o : keywordOptions()) {
    doc += "    " + o->keyword + "=" + pythonDefault(*o) + ": " + o->keyword_help + " (" +
           o->flagText() + ")\n";
  }
  return doc;
}

py::list optionTable() {
  py::list out;
  for (const DetectOption* o : keywordOptions()) {
    py::dict d;
    d["keyword"] = o->keyword;
    d["flag"] = o->flagName();
    d["type"] = typeName(o->type);
    d["unit"] = o->unit;
    const bool ranged = o->type == OptionType::Number || o->type == OptionType::Integer;
    d["min"] = ranged ? py::object(py::float_(o->range.min)) : py::object(py::none());
    d["max"] = ranged ? py::object(py::float_(o->range.max)) : py::object(py::none());
    d["default"] = pythonDefaultValue(*o);
    d["choices"] = o->choices;
    d["record_key"] = o->record_key.empty() ? py::object(py::none()) : py::str(o->record_key);
    d["record_scale"] = o->record_scale;
    d["record_choices"] = o->record_choices;
    d["record_resolved"] = o->record_resolved;
    out.append(d);
  }
  return out;
}

Request readOptions(const py::kwargs& kwargs) {
  Request r;
  for (const auto& [key, value] : kwargs) {
    const std::string name = py::str(key).cast<std::string>();
    const DetectOption* found = nullptr;
    for (const DetectOption* o : keywordOptions()) {
      if (name == o->keyword) found = o;
    }
    if (!found) {
      std::string list;
      for (const DetectOption* o : keywordOptions())
        list += (list.empty() ? "" : ", ") + o->keyword;
      throw py::type_error("unknown option " + name + "= (options: " + list + ")");
    }
    readOption(*found, value, r);
  }
  std::vector<std::string> given;
  for (const DetectOption* o : keywordOptions()) {
    if (o->given(r.values)) given.push_back(o->keyword);
  }
  if (r.fit_order_j) given.push_back("fit_order");
  const Method method = r.values.method;
  if (const DetectOption* misplaced = firstMisplacedOption(method, given)) {
    if (!isEigenMethod(method)) {
      throw py::value_error(misplaced->keyword +
                            "= applies to the eigen methods only (add "
                            "method='eigen-grid', 'eigen-linear' or 'eigen-fit')");
    }
    throw py::value_error(misplaced->keyword + "= applies to method='eigen-fit' only");
  }
  if (r.values.contribution_ratio > 0 && r.values.eigen_count > 0) {
    throw py::value_error("give either contribution_ratio= or eigen_count=, not both");
  }
  if (r.fit_order_j) {
    r.values.eigen.fit_order_j = *r.fit_order_j;
    r.values.eigen.fit_order_k = *r.fit_order_k;
  }
  return r;
}

}  // namespace graspability::python
