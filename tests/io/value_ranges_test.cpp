// Every numeric key of the three file formats (device presets, gearbox
// profiles, gearbox models) has a plausible range, and a value outside it is
// refused with one line naming the file, the line and the key:
// "FILE:LINE: key.path: expected a number in [LO, HI] UNIT, got VALUE".
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>
#include <toml++/toml.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/value_range.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/embedded_presets.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/gearbox_model_loader.hpp"
#include "gearshift/io/toml_input.hpp"
#include "input_error_text.hpp"
#include "shipped_files.hpp"
#include "source_tree.hpp"

namespace gearshift::io {
// Named, not anonymous: the io tests build in one unity batch, whose other
// files have helpers of the same names.
namespace value_ranges_test {

using testing_support::line_of;

// `text` with the first line starting with `key = ` set to `key = value`.
std::string with_value(const std::string& text, const std::string& key, const std::string& value) {
  const std::size_t at = text.find("\n" + key + " = ");
  EXPECT_NE(at, std::string::npos) << key;
  const std::size_t end = text.find('\n', at + 1);
  return text.substr(0, at + 1) + key + " = " + value + text.substr(end);
}

// The one-line message `parse` throws, or "" if it accepts.
std::string error_of(const std::function<void()>& parse) {
  try {
    parse();
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

// ---- The failures a probe of the release build found, each refused now ----

TEST(ValueRanges, ATransmissionRatioOf1e308IsRefusedWithFileLineAndKey) {
  const std::string text =
      with_value(testing_support::shipped_text(embedded_presets(), "thesis-akd"), "ratio", "1e308");
  const std::string message = error_of([&] { parse_device_preset(text, "rig.toml"); });
  EXPECT_EQ(message, "rig.toml:" + std::to_string(line_of(text, "ratio = 1e308")) +
                         ": axis.selection.transmission.ratio: expected a number in [1, 100] motor "
                         "rad per joint rad, got 1e+308");
}

TEST(ValueRanges, ATorqueConstantOrAPeakCurrentOf1e308IsRefused) {
  const std::string akd = testing_support::shipped_text(embedded_presets(), "thesis-akd");
  const std::string kt = with_value(akd, "torque_constant_nm_per_a", "1e308");
  EXPECT_EQ(error_of([&] { parse_device_preset(kt, "rig.toml"); }),
            "rig.toml:" + std::to_string(line_of(kt, "torque_constant_nm_per_a = 1e308")) +
                ": axis.selection.motor.torque_constant_nm_per_a: expected a number in [0.001, "
                "10] N*m/A, got 1e+308");
  const std::string current = with_value(akd, "peak_current_a", "1e308");
  EXPECT_EQ(error_of([&] { parse_device_preset(current, "rig.toml"); }),
            "rig.toml:" + std::to_string(line_of(current, "peak_current_a = 1e308")) +
                ": axis.selection.amplifier.peak_current_a: expected a number in [0.01, 100] A, "
                "got 1e+308");
}

TEST(ValueRanges, AKnobForceBudgetOutsideOneToAThousandNewtonsIsRefused) {
  // Each value in its range, together a device that pushes 0.03 N or 43 kN.
  const std::string akd = testing_support::shipped_text(embedded_presets(), "thesis-akd");
  std::string weak = with_value(akd, "torque_constant_nm_per_a", "0.001");
  weak = with_value(with_value(weak, "command_lsb_nm", "0"), "ratio", "1");
  EXPECT_NE(error_of([&] {
              parse_device_preset(weak, "rig.toml");
            }).find("axis.selection.transmission.ratio: gives a peak knob force"),
            std::string::npos);
  std::string strong =
      with_value(with_value(akd, "torque_constant_nm_per_a", "10"), "peak_current_a", "100");
  strong = with_value(strong, "ratio", "10");
  const std::string message = error_of([&] { parse_device_preset(strong, "rig.toml"); });
  EXPECT_NE(message.find("of 4.348e+04 N, expected one in [1, 1000] N"), std::string::npos)
      << message;
}

TEST(ValueRanges, AWallStiffnessOf1e308IsRefused) {
  const std::string text = with_value(testing_support::shipped_text(embedded_gearboxes(), "c635"),
                                      "wall_stiffness_n_per_m", "1e308");
  EXPECT_EQ(error_of([&] { parse_gearbox_profile(text, "box.toml"); }),
            "box.toml:" + std::to_string(line_of(text, "wall_stiffness_n_per_m = 1e308")) +
                ": grid.wall_stiffness_n_per_m: expected a number in [1000, 500000] N/m, got "
                "1e+308");
}

TEST(ValueRanges, ForceKnotsOf1e101AreRefusedNamingTheKnot) {
  std::string text = testing_support::shipped_text(embedded_gearboxes(), "c635");
  const std::size_t at = text.find("93.0, 93.0");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 4, "1.5e101");
  const std::string message = error_of([&] { parse_gearbox_profile(text, "box.toml"); });
  EXPECT_EQ(message, "box.toml:" + std::to_string(line_of(text, "1.5e101")) +
                         ": gears[0].push.force_n[6]: expected a number in [-300, 300] N, got "
                         "1.5e+101");
}

TEST(ValueRanges, AModelKeyOutOfRangeNamesItsLine) {
  const std::string text = with_value(
      testing_support::shipped_text(embedded_gearbox_models(), "c635"), "mass_kg", "1e308");
  EXPECT_EQ(error_of([&] { parse_gearbox_model(text, "model.toml"); }),
            "model.toml:" + std::to_string(line_of(text, "mass_kg = 1e308")) +
                ": knob.mass_kg: expected a number in [0.05, 5] kg, got 1e+308");
}

// ---- Table-driven: every numeric key of a shipped file, five values ----

struct Format {
  const char* label;
  const std::vector<EmbeddedPreset>& files;
  std::string_view richest;  // the shipped file that has every key of the format
  RangeTable ranges;
  std::function<void(std::string_view, const std::string&)> parse;
  // Integer keys with their own checks (not in the range table): the values
  // each accepts.
  std::map<std::string, std::pair<double, double>> integer_keys;
};

std::vector<Format> formats() {
  const std::pair<double, double> one{1.0, 1.0};
  const std::pair<double, double> sign{-1.0, 1.0};  // +1 or -1, never 0
  return {
      {"device preset",
       embedded_presets(),
       "thesis-akd",
       device_preset_ranges(),
       [](std::string_view text, const std::string& origin) { parse_device_preset(text, origin); },
       {{"version", one},
        {"command_delay_cycles", {0.0, 16.0}},
        {"physics_substeps", {20.0, 1000.0}},
        {"initial_count", {-2147483648.0, 2147483647.0}}}},
      {"gearbox profile",
       embedded_gearboxes(),
       "c635",
       gearbox_profile_ranges(),
       [](std::string_view text, const std::string& origin) {
         parse_gearbox_profile(text, origin);
       },
       {{"version", one}, {"direction", sign}, {"side", sign}}},
      {"gearbox model",
       embedded_gearbox_models(),
       "c635",
       gearbox_model_ranges(),
       [](std::string_view text, const std::string& origin) { parse_gearbox_model(text, origin); },
       {{"version", one}, {"direction", sign}}},
  };
}

// A numeric value of the document: where it is, as the loaders name it, and
// how to put another value there (in its table by key, or its array by index).
struct NumericLeaf {
  std::string path;  // "gears[0].push.force_n[0]"
  toml::table* table{nullptr};
  std::string key;
  toml::array* array{nullptr};
  std::size_t index{0};
};

// Every numeric value, but only the first of each key (the first gear, the
// first knot of a curve): one case per key keeps the test quick.
void collect(toml::node& node, const std::string& path, toml::table* table, std::string key,
             toml::array* array, std::size_t index, std::set<std::string>& seen_keys,
             std::vector<NumericLeaf>& out) {
  if (auto* sub = node.as_table()) {
    for (auto&& [name, child] : *sub) {
      const std::string child_key(name.str());
      collect(child, path.empty() ? child_key : path + "." + child_key, sub, child_key, nullptr, 0,
              seen_keys, out);
    }
  } else if (auto* items = node.as_array()) {
    for (std::size_t i = 0; i < items->size(); ++i) {
      collect(*items->get(i), path + "[" + std::to_string(i) + "]", nullptr, "", items, i,
              seen_keys, out);
    }
  } else if (node.is_integer() || node.is_floating_point()) {
    std::string plain;
    for (const char c : path) {
      plain += (c >= '0' && c <= '9') ? '#' : c;  // the key without its indices
    }
    if (seen_keys.insert(plain).second) {
      out.push_back({path, table, std::move(key), array, index});
    }
  }
}

// Puts `value` at the leaf and returns the document's text.
template <typename Value>
std::string text_with(toml::table& document, const NumericLeaf& leaf, Value value) {
  if (leaf.array != nullptr) {
    leaf.array->replace(leaf.array->cbegin() + static_cast<std::ptrdiff_t>(leaf.index), value);
  } else {
    leaf.table->insert_or_assign(leaf.key, value);
  }
  std::ostringstream text;
  text << document;
  return text.str();
}

std::string leaf_name(const std::string& path) {
  std::string leaf = path.substr(path.rfind('.') + 1);
  return leaf.substr(0, leaf.find('['));
}

TEST(ValueRanges, EveryNumericKeyOfEveryFormatRefusesHugeNegativeZeroNanAndInfUnlessInItsRange) {
  const double huge = 1e308;
  const std::vector<double> values = {huge, -huge, 0.0, std::numeric_limits<double>::quiet_NaN(),
                                      std::numeric_limits<double>::infinity()};
  int cases = 0;
  for (const Format& format : formats()) {
    for (const EmbeddedPreset& file : format.files) {
      // One file per format: the others have the same keys (the shipped
      // files all load, and every value of theirs is inside its range).
      if (file.name != format.richest) {
        continue;
      }
      SCOPED_TRACE(std::string(format.label) + " " + std::string(file.name));
      toml::table document = toml::parse(file.toml, std::string(file.origin));
      std::set<std::string> seen;
      std::vector<NumericLeaf> leaves;
      collect(document, "", nullptr, "", nullptr, 0, seen, leaves);
      ASSERT_GT(leaves.size(), 10u);
      for (const NumericLeaf& leaf : leaves) {
        const KeyRange* ranged = toml_input::find_range(format.ranges, leaf.path);
        const auto integer = format.integer_keys.find(leaf_name(leaf.path));
        ASSERT_TRUE(ranged != nullptr || integer != format.integer_keys.end())
            << leaf.path << " has no documented range";
        // The original value, to put back after the five cases.
        const toml::node& original =
            leaf.array != nullptr ? *leaf.array->get(leaf.index) : *leaf.table->get(leaf.key);
        const bool was_integer = original.is_integer();
        const auto original_integer = original.value<std::int64_t>().value_or(0);
        const double original_number = original.value<double>().value_or(0.0);
        for (const double value : values) {
          const bool inside = ranged != nullptr
                                  ? ranged->range.contains(value)
                                  : value >= integer->second.first &&
                                        value <= integer->second.second &&
                                        (integer->second.first != -1.0 || value != 0.0);
          if (inside) {
            continue;  // accepted, or refused by a check between keys: both fine
          }
          const std::string text = text_with(document, leaf, value);
          ++cases;
          const std::string message = error_of([&] { format.parse(text, "case.toml"); });
          EXPECT_FALSE(message.empty()) << leaf.path << " = " << value << " accepted";
          EXPECT_NE(message.find(leaf.path), std::string::npos)
              << leaf.path << " = " << value << ": " << message;
          EXPECT_EQ(message.find('\n'), std::string::npos) << message;
        }
        if (was_integer) {
          text_with(document, leaf, original_integer);
        } else {
          text_with(document, leaf, original_number);
        }
      }
      // Put back, the document is the shipped file again.
      std::ostringstream restored;
      restored << document;
      EXPECT_NO_THROW(format.parse(restored.str(), "restored.toml"));
    }
  }
  RecordProperty("cases", cases);
}

// ---- The ranges are documented next to the keys ----

TEST(ValueRanges, EveryRangeIsInTheFormatsDocumentNextToItsKey) {
  const std::string source = testing_support::source_dir();
  std::ifstream probe(source + "/docs/device-format.md");
  if (!probe) {
    GTEST_SKIP() << "GEARSHIFT_SOURCE_DIR is set by ctest";
  }
  const std::vector<std::pair<std::string, RangeTable>> documents = {
      {"docs/device-format.md", device_preset_ranges()},
      {"docs/gearbox-format.md", gearbox_profile_ranges()},
      {"docs/recorder.md", gearbox_model_ranges()},
  };
  for (const auto& [document, ranges] : documents) {
    std::ifstream in(source + "/" + document);
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) {
      lines.push_back(line);
    }
    for (const KeyRange& entry : ranges) {
      const std::string key(entry.key);
      const std::string leaf = "`" + key.substr(key.rfind('.') + 1) + "`";
      const std::string range = describe(entry.range);
      // The interval and its unit: "[1, 100] motor rad per joint rad".
      const std::string interval = range.substr(range.find(" in ") + 4);
      bool found = false;
      for (const std::string& line : lines) {
        found = found ||
                (line.find(leaf) != std::string::npos && line.find(interval) != std::string::npos);
      }
      EXPECT_TRUE(found) << document << " has no line with " << leaf << " and " << interval;
    }
  }
}

}  // namespace value_ranges_test
}  // namespace gearshift::io
