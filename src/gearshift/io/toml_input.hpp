// Reading user TOML files with one-line errors: the house style shared by the
// device-preset, gearbox-profile and gearbox-model loaders. Every table is
// read through a Section that knows its allowed keys (a typo is reported as an
// unknown key, with the closest valid one, before the then-missing required
// key) and its format's range table (every number is read inside the range of
// its key, core/value_range.hpp), and every error names the file, the line of
// the key when it is in the file, the full key path and what was expected:
// "FILE:LINE: key.path: expected a number in [LO, HI] UNIT, got VALUE".
// Internal to io/: not a public API.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/text.hpp"
#include "gearshift/core/value_range.hpp"
#include "gearshift/io/embedded_presets.hpp"
#include "gearshift/io/input_file.hpp"

namespace gearshift::io::toml_input {

using gearshift::one_line;

inline std::string in_quotes(std::string_view text) { return "\"" + one_line(text) + "\""; }

inline std::string describe_type(toml::node_type type) {
  switch (type) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a floating-point number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    case toml::node_type::none:
      break;
  }
  return "nothing";
}

// Edit distance, for "did you mean" on unknown keys. Keys are short.
inline std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) {
    row[j] = j;
  }
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      const std::size_t substitution = diagonal + (a[i - 1] == b[j - 1] ? 0 : 1);
      row[j] = std::min({above + 1, row[j - 1] + 1, substitution});
      diagonal = above;
    }
  }
  return row[b.size()];
}

template <typename Strings>
inline std::string join(const Strings& items, std::string_view separator) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) {
      out += separator;
    }
    out += items[i];
  }
  return out;
}

// A value as an error message names it: a string with its text, else its type.
inline std::string describe_value(const toml::node& node) {
  if (const auto* text = node.as_string()) {
    return "the string " + in_quotes(text->get());
  }
  return describe_type(node.type());
}

// The key path without array indices: "gears[2].push.x_m[0]" -> "gears.push.x_m".
inline std::string without_indices(std::string_view path) {
  std::string out;
  bool in_index = false;
  for (const char c : path) {
    if (c == '[') {
      in_index = true;
    } else if (c == ']') {
      in_index = false;
    } else if (!in_index) {
      out += c;
    }
  }
  return out;
}

// The entry whose key is the longest suffix of `path` at a '.' boundary, or
// null: every numeric key a loader reads must have one.
inline const KeyRange* find_range(RangeTable table, std::string_view path) {
  const std::string plain = without_indices(path);
  const std::string_view key_path(plain);
  const KeyRange* best = nullptr;
  for (const KeyRange& entry : table) {
    const std::string_view key = entry.key;
    const bool suffix =
        key_path.ends_with(key) &&
        (key_path.size() == key.size() || key_path[key_path.size() - key.size() - 1] == '.');
    if (suffix && (best == nullptr || key.size() > best->key.size())) {
      best = &entry;
    }
  }
  return best;
}

// Where a file's error points: "FILE:LINE: key.path" for a key present in
// the file, "FILE: key.path" for one that is missing.
inline std::string location(const std::string& origin, const toml::node* node,
                            std::string_view key_path) {
  std::string where = origin;
  if (node != nullptr && node->source().begin.line > 0) {
    where += ":" + std::to_string(node->source().begin.line);
  }
  return where + ": " + std::string(key_path);
}

// One TOML table at a known key path, with the set of keys it may contain and
// the ranges of its format's numeric keys.
class Section {
 public:
  Section(const toml::table& table, std::string path, const std::string& origin, RangeTable ranges,
          std::initializer_list<std::string_view> allowed_keys)
      : table_(table),
        path_(std::move(path)),
        origin_(origin),
        ranges_(ranges),
        allowed_(allowed_keys) {
    reject_unknown_keys();
  }

  // The table at `key` (required; `meaning` says what it holds).
  Section child(std::string_view key, std::string_view meaning,
                std::initializer_list<std::string_view> allowed_keys) const {
    return {table(key, meaning), key_path(key), origin_, ranges_, allowed_keys};
  }
  // A table of this file at `path` (an element of an array of tables).
  Section nested(const toml::table& table, std::string path,
                 std::initializer_list<std::string_view> allowed_keys) const {
    return {table, std::move(path), origin_, ranges_, allowed_keys};
  }

  std::string key_path(std::string_view key) const {
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  }

  // "FILE:LINE: path.key" (the line when the key is in the file).
  std::string where(std::string_view key) const {
    return location(origin_, find(key), key_path(key));
  }

  [[noreturn]] void fail(std::string_view key, const std::string& message) const {
    throw InputError(where(key), message);
  }

  const toml::node* find(std::string_view key) const { return table_.get(key); }

  // The range of a numeric key of this section (by its path).
  const ValueRange& range_of(std::string_view key) const { return range_at(key_path(key)); }

  double number(std::string_view key) const {
    const toml::node* node = find(key);
    if (node == nullptr) {
      fail(key, "missing (expected " + describe(range_of(key)) + ")");
    }
    return checked_number(*node, key_path(key));
  }

  double number_or(std::string_view key, double fallback) const {
    const toml::node* node = find(key);
    return node == nullptr ? fallback : checked_number(*node, key_path(key));
  }

  // A direction along an axis: +1 or -1 (`meaning` says of what).
  int direction(std::string_view key, std::string_view meaning) const {
    const toml::node* node = find(key);
    if (node == nullptr) {
      fail(key, fmt::format("missing (expected +1 or -1: {})", meaning));
    }
    const std::optional<double> value = numeric(*node);
    if (value != 1.0 && value != -1.0) {
      fail(key, "expected +1 or -1, got " + (value ? number_text(*value) : describe_value(*node)));
    }
    return *value > 0.0 ? 1 : -1;
  }

  // An integer key within [min, max] (`meaning` says what it counts).
  std::int64_t integer_or(std::string_view key, std::int64_t min, std::int64_t max,
                          std::string_view meaning, std::int64_t fallback) const {
    const toml::node* node = find(key);
    if (node == nullptr) {
      return fallback;
    }
    const std::string expected = fmt::format("an integer in [{}, {}] ({})", min, max, meaning);
    const auto* integer = node->as_integer();
    if (integer == nullptr) {
      fail(key, "expected " + expected + ", got " + describe_value(*node));
    }
    const std::int64_t value = integer->get();
    if (value < min || value > max) {
      fail(key, fmt::format("expected {}, got {}", expected, value));
    }
    return value;
  }

  std::string string(std::string_view key, bool required, std::string_view meaning) const {
    const toml::node* node = find(key);
    if (node == nullptr) {
      if (required) {
        fail(key, "missing (expected a string: " + std::string(meaning) + ")");
      }
      return {};
    }
    const auto* text = node->as_string();
    if (text == nullptr) {
      fail(key, "expected a string (" + std::string(meaning) + "), got " + describe_value(*node));
    }
    return text->get();
  }

  bool boolean_or(std::string_view key, bool fallback) const {
    const toml::node* node = find(key);
    if (node == nullptr) {
      return fallback;
    }
    const auto* flag = node->as_boolean();
    if (flag == nullptr) {
      fail(key, "expected true or false, got " + describe_value(*node));
    }
    return flag->get();
  }

  const toml::table& table(std::string_view key, std::string_view meaning) const {
    const toml::node* node = find(key);
    if (node == nullptr) {
      fail(key, "missing (expected a table: " + std::string(meaning) + ")");
    }
    const auto* sub = node->as_table();
    if (sub == nullptr) {
      fail(key, "expected a table (" + std::string(meaning) + "), got " + describe_value(*node));
    }
    return *sub;
  }

  // nullptr when absent.
  const toml::array* array(std::string_view key, std::string_view meaning) const {
    const toml::node* node = find(key);
    if (node == nullptr) {
      return nullptr;
    }
    const auto* items = node->as_array();
    if (items == nullptr) {
      fail(key, "expected an array (" + std::string(meaning) + "), got " + describe_value(*node));
    }
    return items;
  }

  // A number at `path` (a key of this section or an element of one of its
  // arrays) inside the range its format gives that path.
  double checked_number(const toml::node& node, const std::string& path) const {
    const ValueRange& range = range_at(path);
    const std::optional<double> value = numeric(node);
    if (!value) {
      throw InputError(location(origin_, &node, path),
                       "expected " + describe(range) + ", got " + describe_value(node));
    }
    if (!range.contains(*value)) {
      throw InputError(location(origin_, &node, path), out_of_range(range, *value));
    }
    return *value;
  }

  const std::string& origin() const { return origin_; }
  const std::string& path() const { return path_; }
  RangeTable ranges() const { return ranges_; }

 private:
  // An integer or a floating-point number as a double; nothing otherwise.
  static std::optional<double> numeric(const toml::node& node) {
    if (const auto* integer = node.as_integer()) {
      return static_cast<double>(integer->get());
    }
    if (const auto* floating = node.as_floating_point()) {
      return floating->get();
    }
    return std::nullopt;
  }

  const ValueRange& range_at(const std::string& path) const {
    const KeyRange* entry = find_range(ranges_, path);
    if (entry == nullptr) {
      throw std::logic_error("no range for key " + path);
    }
    return entry->range;
  }

  void reject_unknown_keys() const {
    for (const auto& [key, node] : table_) {
      const std::string_view name = key.str();
      if (std::find(allowed_.begin(), allowed_.end(), name) != allowed_.end()) {
        continue;
      }
      std::string_view closest;
      std::size_t best = std::numeric_limits<std::size_t>::max();
      for (const std::string_view candidate : allowed_) {
        const std::size_t distance = edit_distance(name, candidate);
        if (distance < best) {
          best = distance;
          closest = candidate;
        }
      }
      const std::string where = location(origin_, &node, key_path(one_line(name)));
      if (best <= 3 && !closest.empty()) {
        throw InputError(where, "unknown key (did you mean '" + std::string(closest) + "'?)");
      }
      throw InputError(where, "unknown key (expected one of " + join(allowed_, ", ") + ")");
    }
  }

  const toml::table& table_;
  std::string path_;
  const std::string& origin_;
  RangeTable ranges_;
  std::vector<std::string_view> allowed_;
};

// Fails unless `value` (read from `key`) is at most `bound` (named
// `bound_name` in the message, in `unit`): a cross check between keys.
inline void require_at_most(const Section& section, std::string_view key, double value,
                            double bound, std::string_view bound_name, std::string_view unit) {
  if (!(value <= bound)) {
    section.fail(key, fmt::format("expected at most {} ({:.6g} {}), got {} {}", bound_name, bound,
                                  unit, number_text(value), unit));
  }
}

// A length in an error message: nine significant digits, so a sum of
// positions prints as 0.019, not 0.019000000000000003, and two lengths that
// differ in a loaded file still print apart.
inline std::string metres(double value) { return fmt::format("{:.9g} m", value); }

// Fails unless `value` (read from `key`) is more than `bound` (named
// `bound_name` in the message); `or_equal` also accepts equality.
inline void require_above(const Section& section, std::string_view key, double value, double bound,
                          std::string_view bound_name, bool or_equal = false) {
  const bool ok = or_equal ? value >= bound : value > bound;
  if (!ok) {
    section.fail(key,
                 fmt::format("expected {} {} ({}), got {}", or_equal ? "at least" : "more than",
                             bound_name, metres(bound), metres(value)));
  }
}

// The tables of a required, non-empty array of tables ([[planes]], [[gears]]).
inline std::vector<const toml::table*> table_array(const Section& root, std::string_view key,
                                                   std::string_view meaning) {
  const toml::array* items = root.array(key, meaning);
  if (items == nullptr) {
    root.fail(key, "missing (expected [[" + std::string(key) +
                       "]] tables: " + std::string(meaning) + ")");
  }
  if (items->empty()) {
    root.fail(key, "expected at least one [[" + std::string(key) + "]] table, got []");
  }
  std::vector<const toml::table*> tables;
  tables.reserve(items->size());
  for (std::size_t i = 0; i < items->size(); ++i) {
    const toml::node& item = *items->get(i);
    const auto* table = item.as_table();
    if (table == nullptr) {
      root.fail(fmt::format("{}[{}]", key, i),
                "expected a table (" + std::string(meaning) + "), got " + describe_value(item));
    }
    tables.push_back(table);
  }
  return tables;
}

// An optional array of strings (`notes`, each `meaning`); absent is empty.
inline std::vector<std::string> string_array(const Section& root, std::string_view key,
                                             std::string_view meaning) {
  std::vector<std::string> strings;
  const toml::array* items = root.array(key, "of strings");
  if (items == nullptr) {
    return strings;
  }
  strings.reserve(items->size());
  for (std::size_t i = 0; i < items->size(); ++i) {
    const toml::node& item = *items->get(i);
    const auto* text = item.as_string();
    if (text == nullptr) {
      root.fail(fmt::format("{}[{}]", key, i),
                "expected a string (" + std::string(meaning) + "), got " + describe_value(item));
    }
    strings.push_back(text->get());
  }
  return strings;
}

// Checks `format` and `version` first: a file of another format would
// otherwise be reported key by key.
// Checks `format` and `version` (oldest..newest) and returns the version.
inline std::int64_t read_header(const toml::table& root, const std::string& origin,
                                std::string_view format_tag, std::int64_t oldest_version,
                                std::int64_t newest_version) {
  const auto fail = [&origin, &root](std::string_view key, const std::string& message) {
    throw InputError(location(origin, root.get(key), key), message);
  };
  const toml::node* format = root.get("format");
  if (format == nullptr) {
    fail("format", "missing (expected format = " + in_quotes(format_tag) + ")");
  }
  const auto* format_text = format->as_string();
  if (format_text == nullptr || format_text->get() != format_tag) {
    fail("format", "expected " + in_quotes(format_tag) + ", got " +
                       (format_text != nullptr ? in_quotes(format_text->get())
                                               : describe_type(format->type())));
  }
  const toml::node* version = root.get("version");
  if (version == nullptr) {
    fail("version", fmt::format("missing (expected version = {})", newest_version));
  }
  const auto* version_number = version->as_integer();
  if (version_number == nullptr) {
    fail("version", "expected an integer, got " + describe_type(version->type()));
  }
  const std::int64_t given = version_number->get();
  if (given < oldest_version || given > newest_version) {
    fail("version", oldest_version == newest_version
                        ? fmt::format("unknown format version {} (this build reads version {})",
                                      given, newest_version)
                        : fmt::format("unknown format version {} (this build reads versions "
                                      "{} to {})",
                                      given, oldest_version, newest_version));
  }
  return given;
}

inline void read_header(const toml::table& root, const std::string& origin,
                        std::string_view format_tag, std::int64_t format_version) {
  read_header(root, origin, format_tag, format_version, format_version);
}

inline bool names_a_file(std::string_view name_or_path) {
  return name_or_path.find('/') != std::string_view::npos || name_or_path.ends_with(".toml");
}

// Parses TOML text; a syntax error names origin:line:column.
inline toml::table parse_document(std::string_view toml_text, const std::string& origin) {
  try {
    return toml::parse(toml_text, origin);
  } catch (const toml::parse_error& error) {
    const toml::source_position& at = error.source().begin;
    throw InputError(fmt::format("{}:{}:{}", origin, at.line, at.column),
                     "TOML syntax error: " + one_line(error.description()));
  }
}

// The embedded names of one kind (devices or gearboxes), sorted.
inline std::vector<std::string> sorted_names(const std::vector<EmbeddedPreset>& presets) {
  std::vector<std::string> names;
  names.reserve(presets.size());
  for (const EmbeddedPreset& preset : presets) {
    names.emplace_back(preset.name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

// A file when `name_or_path` looks like one, else an embedded entry by name;
// `parse(text, origin)` builds the result. `what` names the kind in the
// unknown-name error ("gearbox"), `file_kind` in the file-size error
// ("gearbox profile").
template <typename Parse>
auto load_named(const std::string& name_or_path, const std::vector<EmbeddedPreset>& embedded,
                std::uintmax_t max_bytes, std::string_view what, std::string_view file_kind,
                Parse&& parse, const std::string& option = "") {
  if (names_a_file(name_or_path)) {
    return parse(read_input_file(name_or_path, max_bytes, file_kind), name_or_path);
  }
  for (const EmbeddedPreset& preset : embedded) {
    if (preset.name == name_or_path) {
      return parse(preset.toml, std::string(preset.origin));
    }
  }
  // A file named without a directory or the .toml suffix ("myfile"): a
  // shipped name above wins over a file of the same name here.
  std::error_code ignored;
  if (!name_or_path.empty() && std::filesystem::exists(name_or_path, ignored)) {
    return parse(read_input_file(name_or_path, max_bytes, file_kind), name_or_path);
  }
  throw InputError(option, "unknown " + std::string(what) + " '" + one_line(name_or_path) +
                               "': expected one of " + join(sorted_names(embedded), ", ") +
                               " or a path to a .toml file");
}

}  // namespace gearshift::io::toml_input
