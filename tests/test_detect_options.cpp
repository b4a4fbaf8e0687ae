// The option table of `graspability detect` (detect/detect_options.h) against
// the CLI's real output: --help lists exactly the table's flags with its ranges
// and defaults, and the JSON "parameters" of a default run record the table's
// options at their defaults. tests/python/test_options.py checks the Python
// keywords against the same CLI output.

#include "detect/detect_options.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
namespace gr = graspability;

namespace {

std::string cliPath() {
  const char* p = std::getenv("GRASPABILITY_CLI");
  return p ? std::string(p) : std::string();
}

#define REQUIRE_CLI()                                                           \
  do {                                                                          \
    if (cliPath().empty() || !fs::exists(cliPath()))                            \
      GTEST_SKIP() << "GRASPABILITY_CLI is not set to the graspability binary"; \
  } while (0)

/// stdout of the CLI run with `args` in the source folder.
std::string runCli(const std::string& args) {
  const std::string command =
      "cd '" GRASPABILITY_SOURCE_DIR "' && '" + cliPath() + "' " + args + " 2>/dev/null";
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return out;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) out.append(buffer, n);
  const int status = pclose(pipe);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << args;
  return out;
}

/// The names of a CLI11 flag specification ("--refine,!--no-refine": --refine, --no-refine).
std::vector<std::string> flagNames(const std::string& spec) {
  std::vector<std::string> names;
  std::stringstream in(spec);
  std::string name;
  while (std::getline(in, name, ',')) names.push_back(name[0] == '!' ? name.substr(1) : name);
  return names;
}

/// The help line of `flag` ("  --top INT:FLOAT in [1 - 100000]=10"), up to the help text.
std::string helpSpec(const std::string& help, const std::string& flag) {
  std::smatch m;
  const std::regex line("\n  (?:[^\\s]*,)?" + flag + "([ ,{][^\n]*)?\n");
  if (!std::regex_search(help, m, line)) return "";
  const std::string rest = m[1].str();
  const std::size_t gap = rest.find("  ");
  return flag + rest.substr(0, gap);
}

}  // namespace

TEST(DetectOptions, KeywordsAreTheFlagsSpelledWithUnderscores) {
  std::set<std::string> names;
  for (const gr::DetectOption& o : gr::detectOptions()) {
    for (const std::string& name : flagNames(o.flag))
      EXPECT_TRUE(names.insert(name).second) << name;
    if (o.keyword.empty()) continue;
    std::string flag = "--" + o.keyword;
    for (char& c : flag) c = c == '_' ? '-' : c;
    EXPECT_EQ(o.flagName(), flag);
    EXPECT_FALSE(o.keyword_help.empty()) << o.keyword;
    EXPECT_EQ(&gr::detectOption(o.keyword), &o);
  }
}

TEST(DetectOptions, HelpListsExactlyTheTableWithItsRangesAndDefaults) {
  REQUIRE_CLI();
  const std::string help = runCli("detect --help");
  std::set<std::string> table{"--help"};
  for (const gr::DetectOption& o : gr::detectOptions()) {
    for (const std::string& name : flagNames(o.flag)) table.insert(name);
    const std::string spec = helpSpec(help, o.flagName());
    ASSERT_FALSE(spec.empty()) << o.flag << " is not in the help:\n" << help;
    if (o.type == gr::OptionType::Number || o.type == gr::OptionType::Integer) {
      const std::string range =
          " in [" + gr::optionNumber(o.range.min) + " - " + gr::optionNumber(o.range.max) + "]";
      EXPECT_NE(spec.find(range), std::string::npos) << spec << " lacks" << range;
    }
    const std::string shown = o.cli_shows_default ? o.defaultText() : "";
    if (o.type == gr::OptionType::Switch) continue;  // a flag shows no value
    if (!shown.empty()) {
      EXPECT_NE(spec.find("=" + shown), std::string::npos) << spec << " lacks =" << shown;
    } else {
      EXPECT_EQ(spec.find('='), std::string::npos) << spec << " shows a default";
    }
  }
  // Every flag of the help is one of the table's.
  const std::regex flag("(?:\n  |,)(--[a-z0-9-]+)");
  EXPECT_EQ(
      std::distance(std::sregex_iterator(help.begin(), help.end(), flag), std::sregex_iterator()),
      static_cast<std::ptrdiff_t>(table.size()))
      << help;
  for (auto it = std::sregex_iterator(help.begin(), help.end(), flag); it != std::sregex_iterator();
       ++it) {
    EXPECT_EQ(table.count((*it)[1].str()), 1u) << (*it)[1].str() << " is not in the table";
  }
}

TEST(DetectOptions, JsonParametersRecordTheOptionsAtTheirDefaults) {
  REQUIRE_CLI();
  const nlohmann::json doc = nlohmann::json::parse(runCli("-q detect clouds/box.pcd --json -"));
  const nlohmann::json& parameters = doc.at("parameters");
  // Keys that record no option of their own (as in tests/python/test_options.py).
  std::set<std::string> expected{"library_version", "angle_step_rad", "levels_searched",
                                 "min_score",       "sensor_view",    "approach_axis",
                                 "approach_source", "approach_reason"};
  for (const gr::DetectOption& o : gr::detectOptions()) {
    if (o.record_key.empty()) continue;
    expected.insert(o.record_key);
    ASSERT_TRUE(parameters.contains(o.record_key)) << o.record_key;
    const nlohmann::json& value = parameters.at(o.record_key);
    if (o.record_resolved) continue;  // what the search used (threads started, NMS distance)
    const gr::DetectValues d;
    switch (o.type) {
      case gr::OptionType::Number:
        EXPECT_NEAR(value.get<double>(), d.*o.number * o.record_scale,
                    1e-12 * std::abs(d.*o.number * o.record_scale))
            << o.record_key;
        break;
      case gr::OptionType::Integer:
        EXPECT_EQ(value.get<int>(), d.*o.integer) << o.record_key;
        break;
      case gr::OptionType::Switch:
        EXPECT_EQ(value.get<bool>(), d.*o.flag_field) << o.record_key;
        break;
      default: {
        std::string name = o.defaultText();
        for (std::size_t c = 0; c < o.record_choices.size(); ++c) {
          if (o.choices[c] == name) name = o.record_choices[c];
        }
        EXPECT_EQ(value.get<std::string>(), name) << o.record_key;
      }
    }
  }
  std::set<std::string> keys;
  for (const auto& [key, value] : parameters.items()) keys.insert(key);
  EXPECT_EQ(keys, expected);
}
