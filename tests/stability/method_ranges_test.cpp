// Every parameter of a stability method spec has a plausible range: a value
// outside it is refused naming the spec, the key and the range, and the
// ranges are documented in docs/stability.md.
#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/value_range.hpp"
#include "gearshift/stability/method_factory.hpp"
#include "source_tree.hpp"

namespace gearshift::stability {
namespace {

// "fixed:b" -> the spec text "fixed:b=VALUE"; "adaptive:gN" stands for g0..g15.
std::string spec_with(const std::string& parameter, const std::string& value) {
  std::string spec = parameter;
  if (spec == "adaptive:gN") {
    spec = "adaptive:g3";
  }
  return spec + "=" + value;
}

TEST(MethodRanges, AFixedDampingOf1e4IsRefusedAsTheDashboardWouldSendIt) {
  try {
    parse_method_spec("fixed:b=1e4", "stability");
    ADD_FAILURE() << "fixed:b=1e4 accepted";
  } catch (const InputError& error) {
    EXPECT_STREQ(error.what(),
                 "stability: 'fixed:b=1e4': b: expected a number in [0, 200] N s/m, got 10000");
  }
  EXPECT_DOUBLE_EQ(parse_method_spec("fixed:b=200", "stability").fixed_damping_n_s_per_m, 200.0);
}

TEST(MethodRanges, EveryParameterRefusesHugeNegativeZeroNanAndInfUnlessInItsRange) {
  const std::vector<std::pair<std::string, double>> values = {
      {"1e308", 1e308},
      {"-1e308", -1e308},
      {"0", 0.0},
      {"nan", std::numeric_limits<double>::quiet_NaN()},
      {"inf", std::numeric_limits<double>::infinity()}};
  for (const KeyRange& entry : method_parameter_ranges()) {
    const std::string parameter(entry.key);
    const std::string key = parameter.substr(parameter.find(':') + 1);
    for (const auto& [text, value] : values) {
      const std::string spec = spec_with(parameter, text);
      SCOPED_TRACE(spec);
      if (entry.range.contains(value)) {
        EXPECT_NO_THROW(parse_method_spec(spec, "--method"));
        continue;
      }
      try {
        parse_method_spec(spec, "--method");
        ADD_FAILURE() << "accepted";
      } catch (const InputError& error) {
        const std::string message = error.what();
        EXPECT_NE(message.find(": " + (key == "gN" ? std::string("g3") : key) + ": " +
                               out_of_range(entry.range, value)),
                  std::string::npos)
            << message;
      }
    }
  }
}

TEST(MethodRanges, EveryRangeIsInDocsStabilityNextToItsKey) {
  std::ifstream in(testing_support::source_dir() + "/docs/stability.md");
  if (!in) {
    GTEST_SKIP() << "GEARSHIFT_SOURCE_DIR is set by ctest";
  }
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    lines.push_back(line);
  }
  for (const KeyRange& entry : method_parameter_ranges()) {
    const std::string parameter(entry.key);
    std::string key = parameter.substr(parameter.find(':') + 1);
    key = key == "gN" ? "g0" : key;
    const std::string range = describe(entry.range);
    const std::string interval = range.substr(range.find(" in ") + 4);
    bool found = false;
    for (const std::string& line : lines) {
      found = found || (line.find("`" + key + "`") != std::string::npos &&
                        line.find(interval) != std::string::npos);
    }
    EXPECT_TRUE(found) << "docs/stability.md has no line with `" << key << "` and " << interval;
  }
}

}  // namespace
}  // namespace gearshift::stability
