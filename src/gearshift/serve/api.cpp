#include "gearshift/serve/api.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <exception>
#include <filesystem>
#include <memory>
#include <set>
#include <type_traits>
#include <utility>

#include <fmt/format.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/stability/method_factory.hpp"

namespace gearshift::serve {
namespace {

using nlohmann::json;

// Deepest nesting of arrays/objects in `body` (strings skipped), stopping as
// soon as it exceeds `limit`: the parser then never sees a deep body.
int nesting_depth(std::string_view body, int limit) noexcept {
  int depth = 0;
  int deepest = 0;
  bool in_string = false;
  bool escaped = false;
  for (const char c : body) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
      if (deepest > limit) {
        break;
      }
    } else if (c == ']' || c == '}') {
      depth = std::max(0, depth - 1);
    }
  }
  return deepest;
}

// Watches the parser's events for a key that an object already has (the
// parser itself would keep the last value silently): the keys of every
// object being parsed, innermost last (depth bounded by nesting_depth()).
class DuplicateKeyFinder {
 public:
  bool operator()(int /*depth*/, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        open_.emplace_back();
        break;
      case json::parse_event_t::object_end:
        if (!open_.empty()) {
          open_.pop_back();
        }
        break;
      case json::parse_event_t::key:
        if (!open_.empty() && parsed.is_string() && !duplicate_) {
          const auto& key = parsed.get_ref<const std::string&>();
          if (!open_.back().insert(key).second) {
            duplicate_ = key;
          }
        }
        break;
      default:
        break;
    }
    return true;
  }
  const std::optional<std::string>& duplicate() const noexcept { return duplicate_; }

 private:
  std::vector<std::set<std::string>> open_;
  std::optional<std::string> duplicate_;
};

// The body as a JSON object, or the reason it is not one.
std::variant<json, std::string> parse_object(std::string_view body, bool empty_is_object) {
  if (body.empty() && empty_is_object) {
    return json::object();
  }
  if (nesting_depth(body, kMaxJsonDepth) > kMaxJsonDepth) {
    return fmt::format("body: nested deeper than {} levels", kMaxJsonDepth);
  }
  json document;
  // Shared: the parser takes its callback by value.
  const auto finder = std::make_shared<DuplicateKeyFinder>();
  try {
    document = json::parse(body.begin(), body.end(),
                           [finder](int depth, json::parse_event_t event, json& parsed) {
                             return (*finder)(depth, event, parsed);
                           });
  } catch (const json::parse_error& e) {
    return fmt::format("body: not valid JSON (at byte {})", e.byte);
  } catch (const json::exception& e) {
    return fmt::format("body: not valid JSON (error {})", e.id);
  }
  if (finder->duplicate()) {
    return fmt::format("body: the key '{}' appears twice in one object",
                       printable(*finder->duplicate()));
  }
  if (!document.is_object()) {
    return std::string("body: expected a JSON object, got ") + document.type_name();
  }
  return document;
}

bool has_control_character(std::string_view text) noexcept {
  return std::any_of(text.begin(), text.end(), [](char c) {
    const auto byte = static_cast<unsigned char>(c);
    return byte < 0x20 || byte == 0x7f;
  });
}

// The string field `key` of `object`, or the reason it is missing or unfit.
std::variant<std::string, std::string> string_field(const json& object, const char* key) {
  using Result = std::variant<std::string, std::string>;
  const auto it = object.find(key);
  if (it == object.end()) {
    return Result(std::in_place_index<1>, fmt::format("{}: missing (expected a string)", key));
  }
  if (!it->is_string()) {
    return Result(std::in_place_index<1>,
                  fmt::format("{}: expected a string, got {}", key, it->type_name()));
  }
  const auto& text = it->get_ref<const std::string&>();
  if (text.empty()) {
    return Result(std::in_place_index<1>, fmt::format("{}: expected a non-empty string", key));
  }
  if (text.size() > kMaxStringBytes) {
    return Result(std::in_place_index<1>, fmt::format("{}: longer than {} bytes ({} bytes)", key,
                                                      kMaxStringBytes, text.size()));
  }
  if (has_control_character(text)) {
    return Result(std::in_place_index<1>, fmt::format("{}: contains control characters", key));
  }
  return Result(std::in_place_index<0>, text);
}

std::string joined(const std::vector<std::string>& names) {
  return fmt::format("{}", fmt::join(names, ", "));
}

ParsedWrite refused(std::string why) { return {std::nullopt, std::move(why)}; }
ParsedWrite accepted(WriteCommand command) { return {std::move(command), {}}; }

// The name of a .toml file alone: no directory, nothing that climbs out.
bool is_toml_file_name(std::string_view text) noexcept {
  constexpr std::string_view kExtension = ".toml";
  return text.size() > kExtension.size() && text.ends_with(kExtension) &&
         text.find_first_of("/\\") == std::string_view::npos &&
         text.find("..") == std::string_view::npos;
}

double clamp_to(double value, const std::array<double, 2>& range) noexcept {
  if (!std::isfinite(range[0]) || !std::isfinite(range[1])) {
    return value;
  }
  const double low = std::min(range[0], range[1]);
  const double high = std::max(range[0], range[1]);
  return std::clamp(value, low, high);
}

std::vector<std::string> fault_cause_names() {
  std::vector<std::string> names;
  for (int value = 1; value < 256; ++value) {
    const auto cause = static_cast<control::FaultCause>(value);
    const std::string_view name = control::to_string(cause);
    if (name == "unknown") {
      break;
    }
    names.emplace_back(name);
  }
  return names;
}

ParsedWrite parse_gearbox(const json& body, const WriteContext& context) {
  auto field = string_field(body, "gearbox");
  if (field.index() == 1) {
    return refused(std::get<1>(std::move(field)));
  }
  std::string name = std::get<0>(std::move(field));
  const bool shipped = std::find(context.gearboxes.begin(), context.gearboxes.end(), name) !=
                       context.gearboxes.end();
  if (!shipped && !is_toml_file_name(name)) {
    return refused(
        fmt::format("gearbox: unknown '{}' (expected one of {} or the name of a .toml "
                    "file of the gearbox directory, without a directory)",
                    printable(name), joined(context.gearboxes)));
  }
  return accepted(command::SetGearbox{std::move(name)});
}

ParsedWrite parse_params(const json& body) {
  auto field = string_field(body, "stability");
  if (field.index() == 1) {
    return refused(std::get<1>(std::move(field)));
  }
  std::string spec = std::get<0>(std::move(field));
  try {
    (void)stability::parse_method_spec(spec, "stability");
  } catch (const InputError& e) {
    return refused(printable(e.what(), 240));
  }
  return accepted(command::SetStability{std::move(spec)});
}

ParsedWrite parse_pointer(const json& body, const WriteContext& context) {
  const auto it = body.find("target_m");
  if (it == body.end()) {
    return refused("target_m: missing (expected [selection_m, engagement_m])");
  }
  if (!it->is_array() || it->size() != 2) {
    return refused(fmt::format("target_m: expected an array of 2 numbers, got {}{}",
                               it->type_name(),
                               it->is_array() ? fmt::format(" of {}", it->size()) : ""));
  }
  std::array<double, 2> target{};
  for (std::size_t axis = 0; axis < 2; ++axis) {
    const json& value = (*it)[axis];
    if (!value.is_number()) {
      return refused(
          fmt::format("target_m[{}]: expected a number, got {}", axis, value.type_name()));
    }
    target[axis] = value.get<double>();
    if (!std::isfinite(target[axis])) {
      return refused(fmt::format("target_m[{}]: expected a finite number", axis));
    }
  }
  const Vec2 clamped{clamp_to(target[0], context.selection_range_m),
                     clamp_to(target[1], context.engagement_range_m)};
  return accepted(command::SetPointer{clamped});
}

ParsedWrite parse_shift(const json& body, const WriteContext& context) {
  auto field = string_field(body, "gear");
  if (field.index() == 1) {
    return refused(std::get<1>(std::move(field)));
  }
  std::string gear = std::get<0>(std::move(field));
  const bool known =
      gear == "N" || context.gears.empty() ||
      std::find(context.gears.begin(), context.gears.end(), gear) != context.gears.end();
  if (!known) {
    return refused(fmt::format("gear: '{}' is not a gear of the profile (expected one of {}, N)",
                               printable(gear), joined(context.gears)));
  }
  return accepted(command::ShiftTo{std::move(gear)});
}

ParsedWrite parse_operator(const json& body, const WriteContext& context) {
  auto field = string_field(body, "mode");
  if (field.index() == 1) {
    return refused(std::get<1>(std::move(field)));
  }
  const std::string mode = std::get<0>(std::move(field));
  if (mode == "pointer") {
    return parse_pointer(body, context);
  }
  if (mode == "release") {
    return accepted(command::SetPointer{std::nullopt});
  }
  if (mode == "shift") {
    return parse_shift(body, context);
  }
  return refused(
      fmt::format("mode: unknown '{}' (expected pointer, release or shift)", printable(mode)));
}

ParsedWrite parse_fault(const json& body) {
  auto field = string_field(body, "cause");
  if (field.index() == 1) {
    return refused(std::get<1>(std::move(field)));
  }
  const std::string name = std::get<0>(std::move(field));
  const std::optional<control::FaultCause> cause = control::fault_cause_from_string(name);
  if (!cause || *cause == control::FaultCause::None) {
    return refused(fmt::format("cause: unknown fault cause '{}' (expected one of {})",
                               printable(name), joined(fault_cause_names())));
  }
  return accepted(command::InjectFault{*cause});
}

ParsedWrite parse_record(const json& body) {
  const auto on = body.find("on");
  if (on == body.end() || !on->is_boolean()) {
    return refused("on: expected true (start recording) or false (stop)");
  }
  return accepted(command::Record{on->get<bool>()});
}

json pair(const Vec2& v) { return json::array({v.x, v.y}); }
json pair(const std::array<double, 2>& v) { return json::array({v[0], v[1]}); }
json text_or_null(const char* text) { return text == nullptr ? json(nullptr) : json(text); }

json curve_json(const gearbox::Curve& curve) {
  return {{"s_m", curve.x()}, {"force_n", curve.y()}};
}

std::variant<std::uint64_t, std::string> parse_count(const std::string& text, const char* name) {
  using Result = std::variant<std::uint64_t, std::string>;
  const bool digits_only = !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
    return c >= '0' && c <= '9';
  });
  std::uint64_t value = 0;
  if (digits_only) {
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error == std::errc() && end == text.data() + text.size()) {
      return Result(std::in_place_index<0>, value);
    }
  }
  return Result(std::in_place_index<1>, fmt::format("{}: expected a non-negative integer, got '{}'",
                                                    name, printable(text)));
}

}  // namespace

std::optional<ReadPath> read_path(std::string_view url_path) noexcept {
  if (url_path == "/api/info") {
    return ReadPath::Info;
  }
  if (url_path == "/api/gearbox") {
    return ReadPath::Gearbox;
  }
  if (url_path == "/api/state") {
    return ReadPath::State;
  }
  if (url_path == "/api/trace") {
    return ReadPath::Trace;
  }
  return std::nullopt;
}

std::optional<WritePath> write_path(std::string_view url_path) noexcept {
  if (url_path == "/api/enable") {
    return WritePath::Enable;
  }
  if (url_path == "/api/disable") {
    return WritePath::Disable;
  }
  if (url_path == "/api/reset") {
    return WritePath::Reset;
  }
  if (url_path == "/api/gearbox") {
    return WritePath::Gearbox;
  }
  if (url_path == "/api/params") {
    return WritePath::Params;
  }
  if (url_path == "/api/operator") {
    return WritePath::Operator;
  }
  if (url_path == "/api/record") {
    return WritePath::Record;
  }
  if (url_path == "/api/test/fault") {
    return WritePath::TestFault;
  }
  return std::nullopt;
}

ParsedWrite parse_write(WritePath path, std::string_view body, const WriteContext& context) {
  const bool bodyless =
      path == WritePath::Enable || path == WritePath::Disable || path == WritePath::Reset;
  std::variant<json, std::string> parsed = parse_object(body, bodyless);
  if (parsed.index() == 1) {
    return refused(std::get<1>(std::move(parsed)));
  }
  const json& object = std::get<0>(parsed);
  switch (path) {
    case WritePath::Enable:
      return accepted(command::Enable{});
    case WritePath::Disable:
      return accepted(command::Disable{});
    case WritePath::Reset:
      return accepted(command::Reset{});
    case WritePath::Gearbox:
      return parse_gearbox(object, context);
    case WritePath::Params:
      return parse_params(object);
    case WritePath::Operator:
      return parse_operator(object, context);
    case WritePath::Record:
      return parse_record(object);
    case WritePath::TestFault:
      return parse_fault(object);
  }
  return refused("no such write");
}

session::CommandResult apply(session::LiveControl& control, const WriteCommand& command) {
  return std::visit(
      [&control](const auto& c) -> session::CommandResult {
        using C = std::decay_t<decltype(c)>;
        if constexpr (std::is_same_v<C, command::Enable>) {
          return control.enable();
        } else if constexpr (std::is_same_v<C, command::Disable>) {
          return control.disable();
        } else if constexpr (std::is_same_v<C, command::Reset>) {
          return control.reset();
        } else if constexpr (std::is_same_v<C, command::SetGearbox>) {
          return control.set_gearbox(c.name);
        } else if constexpr (std::is_same_v<C, command::SetStability>) {
          return control.set_stability(c.spec);
        } else if constexpr (std::is_same_v<C, command::SetPointer>) {
          return control.set_pointer(c.target_m);
        } else if constexpr (std::is_same_v<C, command::ShiftTo>) {
          return control.shift_to(c.gear);
        } else if constexpr (std::is_same_v<C, command::Record>) {
          return c.on ? control.start_recording() : control.stop_recording();
        } else {
          static_assert(std::is_same_v<C, command::InjectFault>);
          return control.inject_fault(c.cause);
        }
      },
      command);
}

std::variant<TraceQuery, std::string> parse_trace_query(const std::optional<std::string>& since,
                                                        const std::optional<std::string>& max) {
  TraceQuery query;
  if (since) {
    auto value = parse_count(*since, "since");
    if (value.index() == 1) {
      return std::get<1>(std::move(value));
    }
    query.since_tick = std::get<0>(value);
  }
  if (max) {
    auto value = parse_count(*max, "max");
    if (value.index() == 1) {
      return std::get<1>(std::move(value));
    }
    query.max_points = static_cast<std::size_t>(
        std::min<std::uint64_t>(std::get<0>(value), std::uint64_t{kMaxTracePoints}));
  }
  return query;
}

json info_json(const session::LiveInfo& info) {
  return {{"device", info.device},
          {"device_description", info.device_description},
          {"control_rate_hz", info.control_rate_hz},
          {"trace_interval_s", info.trace_interval_s},
          {"simulated", info.simulated},
          {"test_hooks", info.test_hooks},
          {"gearboxes", info.gearboxes},
          {"stability_methods", info.stability_methods},
          {"selection_range_m", pair(info.selection_range_m)},
          {"engagement_range_m", pair(info.engagement_range_m)}};
}

json state_json(const session::LiveFrame& frame, const gearbox::GearboxProfile* profile,
                const std::string& stability, const session::RecordingStatus& recording) {
  constexpr double kMicroseconds = 1e6;
  // The file's name only: the page needs no more of the machine's layout.
  const std::string file = std::filesystem::path(recording.path).filename().string();
  return {
      {"tick", frame.tick},
      {"time_s", frame.time_s},
      {"lifecycle", text_or_null(frame.lifecycle)},
      {"fault", text_or_null(frame.fault)},
      {"knob_m", pair(frame.knob_position_m)},
      {"velocity_m_s", pair(frame.knob_velocity_m_s)},
      {"rendered_force_n", pair(frame.rendered_force_n)},
      {"commanded_force_n", pair(frame.commanded_force_n)},
      {"operator_force_n", pair(frame.operator_force_n)},
      {"ramp", frame.ramp_scale},
      {"gear", text_or_null(frame.gear)},
      {"selection_state", text_or_null(frame.selection_state)},
      {"engagement_state", text_or_null(frame.engagement_state)},
      {"gearbox", profile == nullptr ? json(nullptr) : json(profile->name)},
      {"gearbox_generation", frame.gearbox_generation},
      {"stability", stability},
      {"operator",
       {{"mode", session::to_string(frame.operator_mode)},
        {"target_m", pair(frame.operator_target_m)}}},
      {"timing",
       {{"last_tick_us", frame.last_tick_duration_s * kMicroseconds},
        {"max_tick_us", frame.max_tick_duration_s * kMicroseconds},
        {"last_wakeup_us", frame.last_wakeup_latency_s * kMicroseconds},
        {"max_wakeup_us", frame.max_wakeup_latency_s * kMicroseconds},
        {"overruns", frame.overruns},
        {"missed_deadlines", frame.missed_deadlines},
        {"telemetry_dropped", frame.telemetry_dropped}}},
      {"recording",
       {{"active", recording.active},
        {"file", file.empty() ? json(nullptr) : json(file)},
        {"rows", recording.rows},
        {"dropped", recording.dropped},
        {"first_tick", recording.first_tick},
        {"last_tick", recording.last_tick},
        {"error", recording.error.empty() ? json(nullptr) : json(recording.error)}}},
  };
}

json gearbox_json(const gearbox::GearboxProfile& profile, std::uint32_t generation) {
  json planes = json::array();
  for (const gearbox::Plane& plane : profile.planes) {
    planes.push_back({{"name", plane.name}, {"selection_m", plane.selection_m}});
  }
  json gears = json::array();
  for (const gearbox::GearProfile& gear : profile.gears) {
    const bool plane_known = gear.plane < profile.planes.size();
    gears.push_back({
        {"name", gear.name},
        {"plane", plane_known ? json(profile.planes[gear.plane].name) : json(nullptr)},
        {"selection_m", plane_known ? json(profile.planes[gear.plane].selection_m) : json(nullptr)},
        {"direction", gear.direction},
        {"engaged_m", gear.engaged_m},
        {"end_stop_m", gear.end_stop_m},
        {"sync_start_m", gear.sync_start_m},
        {"sync_end_m", gear.sync_end_m},
        {"push", curve_json(gear.push)},
        {"pull", curve_json(gear.pull)},
    });
  }
  return {{"name", profile.name},
          {"description", profile.description},
          {"generation", generation},
          {"planes", std::move(planes)},
          {"gears", std::move(gears)},
          {"grid",
           {{"neutral_lane_half_width_m", profile.grid.neutral_lane_half_width_m},
            {"gate_half_width_m", profile.grid.gate_half_width_m},
            {"selection_min_m", profile.grid.selection_min_m},
            {"selection_max_m", profile.grid.selection_max_m}}}};
}

json trace_json(const std::vector<session::TracePoint>& points, std::uint64_t since_tick,
                std::size_t max_points) {
  json rows = json::array();
  std::uint64_t last_tick = since_tick;
  // The newest max_points: the ones before them are counted, not dropped silently.
  const std::size_t skipped = points.size() > max_points ? points.size() - max_points : 0;
  for (std::size_t i = skipped; i < points.size(); ++i) {
    const session::TracePoint& p = points[i];
    rows.push_back(json::array({p.tick, p.time_s, p.knob_position_m.x, p.knob_position_m.y,
                                p.commanded_force_n.x, p.commanded_force_n.y, p.operator_force_n.x,
                                p.operator_force_n.y}));
    last_tick = std::max(last_tick, p.tick);
  }
  return {{"points", std::move(rows)}, {"last_tick", last_tick}, {"skipped", skipped}};
}

json ok_json() { return {{"ok", true}}; }

json error_json(std::string_view error) { return {{"ok", false}, {"error", error}}; }

std::string to_body(const json& document) {
  return document.dump(-1, ' ', false, json::error_handler_t::replace);
}

bool tokens_equal(std::string_view expected, std::string_view presented) noexcept {
  if (expected.empty()) {
    return false;
  }
  // Every byte of the expected token is compared, whatever the presented
  // one holds; a length difference is folded in, not returned early.
  unsigned difference = expected.size() == presented.size() ? 0U : 1U;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const auto given = i < presented.size() ? static_cast<unsigned char>(presented[i]) : 0U;
    difference |= static_cast<unsigned char>(expected[i]) ^ given;
  }
  return difference == 0U;
}

std::string_view content_type_for(std::string_view file_path) noexcept {
  const auto dot = file_path.rfind('.');
  const std::string_view extension =
      dot == std::string_view::npos ? std::string_view() : file_path.substr(dot + 1);
  if (extension == "html" || extension == "htm") {
    return "text/html; charset=utf-8";
  }
  if (extension == "js" || extension == "mjs") {
    return "text/javascript; charset=utf-8";
  }
  if (extension == "css") {
    return "text/css; charset=utf-8";
  }
  if (extension == "json") {
    return "application/json";
  }
  if (extension == "svg") {
    return "image/svg+xml";
  }
  if (extension == "png") {
    return "image/png";
  }
  if (extension == "ico") {
    return "image/x-icon";
  }
  if (extension == "txt" || extension == "md") {
    return "text/plain; charset=utf-8";
  }
  return "application/octet-stream";
}

}  // namespace gearshift::serve
