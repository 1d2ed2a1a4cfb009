// The plausible range of a physical value, and the one way every reader of
// user input (TOML files, method and estimator specs, CLI options) says that a
// value is outside it: "expected a number in [1, 100] motor rad per joint rad,
// got 1e+308". The ranges themselves live next to what they bound, each with
// its reason; the format documents list them. Off the tick only (strings).
#pragma once

#include <charconv>
#include <cmath>
#include <span>
#include <string>
#include <string_view>

namespace gearshift {

// Largest whole number a double holds exactly (2^53).
inline constexpr double kMaxWholeNumber = 9007199254740992.0;

struct ValueRange {
  double min{0.0};
  double max{0.0};
  std::string_view unit{};    // "N*m/A"; empty for a plain number
  bool min_exclusive{false};  // (min, ...: a quantity that must be positive
  bool max_exclusive{false};  // ..., max): one that must be negative
  bool whole{false};          // integer-valued (6 or 6.0)
  std::string_view kind{};    // what the value is ("a probability"); empty: a number

  bool contains(double value) const noexcept {
    const bool above = min_exclusive ? value > min : value >= min;
    const bool below = max_exclusive ? value < max : value <= max;
    if (!above || !below) {
      return false;  // also NaN
    }
    return !whole || std::floor(value) == value;
  }
};

// The plausible range of a numeric key of a file format, by key path with
// the array indices left out, relative to the innermost table that makes it
// unique ("transmission.ratio" for axis.selection.transmission.ratio,
// "gears.push.force_n" for gears[2].push.force_n[5]). The formats' documents
// list them with their reasons.
struct KeyRange {
  std::string_view key;
  ValueRange range;
};
using RangeTable = std::span<const KeyRange>;

// The entry of `table` for exactly `key`, or null.
inline const ValueRange* find_key_range(RangeTable table, std::string_view key) {
  for (const KeyRange& entry : table) {
    if (entry.key == key) {
      return &entry.range;
    }
  }
  return nullptr;
}

// A quantity that must be positive: (0, max].
constexpr ValueRange positive_up_to(double max, std::string_view unit) {
  return {.min = 0.0, .max = max, .unit = unit, .min_exclusive = true};
}

// A number as error messages print it: the shortest text that reads back as
// the same double, in plain notation where that is short ("0.001", "500000",
// "1e+308", "1e-09", "nan", "inf").
inline std::string number_text(double value) {
  if (std::isnan(value)) {
    return "nan";
  }
  if (std::isinf(value)) {
    return value > 0.0 ? "inf" : "-inf";
  }
  const double magnitude = std::abs(value);
  const bool plain = magnitude == 0.0 || (magnitude >= 1e-4 && magnitude < 1e15);
  char buffer[64];
  const auto result =
      std::to_chars(buffer, buffer + sizeof buffer, value,
                    plain ? std::chars_format::fixed : std::chars_format::scientific);
  return std::string(buffer, result.ptr);
}

// "a number in [1, 100] motor rad per joint rad", "a whole number in [4, 4294967296] counts".
inline std::string describe(const ValueRange& range) {
  std::string text = !range.kind.empty() ? std::string(range.kind)
                     : range.whole       ? std::string("a whole number")
                                         : std::string("a number");
  text += " in ";
  text += range.min_exclusive ? "(" : "[";
  text += number_text(range.min) + ", " + number_text(range.max);
  text += range.max_exclusive ? ")" : "]";
  if (!range.unit.empty()) {
    text += " ";
    text += range.unit;
  }
  return text;
}

// "expected a number in [1, 100] motor rad per joint rad, got 1e+308".
inline std::string out_of_range(const ValueRange& range, double value) {
  return "expected " + describe(range) + ", got " + number_text(value);
}

}  // namespace gearshift
