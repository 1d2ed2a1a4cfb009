// The dashboard's HTTP API (docs/dashboard.md) as pure functions, testable
// without sockets: which path is which, request bodies validated into
// commands (or a one-line reason), and the session's state turned into the
// documented JSON documents. The server (dashboard_server.hpp) only glues
// these to the HTTP server (http_server.hpp) and to a session::LiveControl.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "gearshift/control/fault.hpp"
#include "gearshift/core/vec.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/serve/printable.hpp"
#include "gearshift/session/live_session.hpp"

namespace gearshift::serve {

inline constexpr std::size_t kMaxBodyBytes = std::size_t{64} * 1024;  // larger: 413
// Longest string field (a gearbox path, a stability spec, a gear name).
inline constexpr std::size_t kMaxStringBytes = std::size_t{4} * 1024;
// Deepest nesting of arrays and objects a body may have (the valid ones
// have 2); deeper bodies are refused before they are parsed.
inline constexpr int kMaxJsonDepth = 32;
inline constexpr std::size_t kDefaultTracePoints = 2000;
inline constexpr std::size_t kMaxTracePoints = 10000;
inline constexpr std::string_view kTokenHeader = "X-Gearshift-Token";

enum class ReadPath : std::uint8_t { Info, Gearbox, State, Trace };
enum class WritePath : std::uint8_t {
  Enable,
  Disable,
  Reset,
  Gearbox,
  Params,
  Operator,
  Record,
  TestFault
};

// "/api/info" -> Info, ...; nothing for any other path.
std::optional<ReadPath> read_path(std::string_view url_path) noexcept;
// "/api/enable" -> Enable, ..., "/api/test/fault" -> TestFault.
std::optional<WritePath> write_path(std::string_view url_path) noexcept;

namespace command {
struct Enable {};
struct Disable {};
struct Reset {};
struct SetGearbox {
  std::string name;
};
struct SetStability {
  std::string spec;
};
struct SetPointer {
  std::optional<Vec2> target_m;  // nullopt: let go
};
struct ShiftTo {
  std::string gear;
};
struct InjectFault {
  control::FaultCause cause{control::FaultCause::ExternalFault};
};
struct Record {
  bool on{false};  // true: start a recording, false: stop it
};
}  // namespace command

using WriteCommand = std::variant<command::Enable, command::Disable, command::Reset,
                                  command::SetGearbox, command::SetStability, command::SetPointer,
                                  command::ShiftTo, command::Record, command::InjectFault>;

// What validating a write needs to know about the running session.
struct WriteContext {
  std::array<double, 2> selection_range_m{};  // pointer targets are clamped into these
  std::array<double, 2> engagement_range_m{};
  std::vector<std::string> gearboxes;  // shipped profile names
  // Gear names of the profile being rendered ("N" is always valid); empty:
  // not known, the session checks the name itself.
  std::vector<std::string> gears;
};

// A validated command, or the one-line reason the body was refused (400).
struct ParsedWrite {
  std::optional<WriteCommand> command;
  std::string error;
};

// Validates a request body for `path` completely: JSON that parses (valid
// UTF-8, at most kMaxJsonDepth deep, no key twice in one object), an object,
// the documented fields with the right types, finite numbers, strings of at
// most kMaxStringBytes without control characters, known values (gear,
// fault cause, operator mode, stability spec, a shipped gearbox name or the
// name of a .toml file without a directory, which the session looks for in
// its gearbox directory). An empty body counts as {} for enable, disable and
// reset. Unknown fields are ignored.
ParsedWrite parse_write(WritePath path, std::string_view body, const WriteContext& context);

// Hands a validated command to the session.
session::CommandResult apply(session::LiveControl& control, const WriteCommand& command);

// GET /api/trace's query parameters (absent: nullopt): since = a tick (a
// non-negative decimal integer), max = a point count (likewise, at most
// kMaxTracePoints is returned). Either the query or a one-line reason.
struct TraceQuery {
  std::uint64_t since_tick{0};
  std::size_t max_points{kDefaultTracePoints};
};
std::variant<TraceQuery, std::string> parse_trace_query(const std::optional<std::string>& since,
                                                        const std::optional<std::string>& max);

// The read documents of docs/dashboard.md.
nlohmann::json info_json(const session::LiveInfo& info);
nlohmann::json state_json(const session::LiveFrame& frame, const gearbox::GearboxProfile* profile,
                          const std::string& stability,
                          const session::RecordingStatus& recording = {});
nlohmann::json gearbox_json(const gearbox::GearboxProfile& profile, std::uint32_t generation);
// `points`: every point after `since_tick` the history holds, oldest first;
// the answer has the newest `max_points` of them and, as "skipped", how many
// older ones it left out. `since_tick` is its last_tick when there are none.
nlohmann::json trace_json(const std::vector<session::TracePoint>& points, std::uint64_t since_tick,
                          std::size_t max_points);

// {"ok": true} / {"ok": false, "error": error}.
nlohmann::json ok_json();
nlohmann::json error_json(std::string_view error);
// Serializes for the wire: compact, invalid UTF-8 replaced (never throws on
// a string that came from outside).
std::string to_body(const nlohmann::json& document);

// Compares a presented token with the expected one in time that depends only
// on the expected token's length (no early exit at the first difference).
// An empty expected token matches nothing.
bool tokens_equal(std::string_view expected, std::string_view presented) noexcept;

// Content-Type for an embedded asset, by the file's extension.
std::string_view content_type_for(std::string_view file_path) noexcept;

}  // namespace gearshift::serve
