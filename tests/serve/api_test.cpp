// The dashboard API's pure functions (serve/api.hpp), without sockets: the
// limits and edge cases of body validation, the trace query, token
// comparison and one-line messages.
#include "gearshift/serve/api.hpp"

#include <string>
#include <variant>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fake_live_control.hpp"

namespace gearshift::serve {
namespace {

using nlohmann::json;

WriteContext context_with_gears() {
  WriteContext context;
  context.selection_range_m = {-0.05, 0.05};
  context.engagement_range_m = {-0.07, 0.07};
  context.gearboxes = {"c510", "c514", "c635"};
  context.gears = {"1", "2", "3", "4", "5", "6", "R"};
  return context;
}

// `inner` wrapped in `levels` arrays, as the value of an ignored field.
std::string nested_field(int levels) {
  return R"({"gearbox": "c514", "extra": )" + std::string(static_cast<std::size_t>(levels), '[') +
         std::string(static_cast<std::size_t>(levels), ']') + "}";
}

TEST(DashboardApi, NestingUpToTheLimitIsAcceptedAndOneLevelDeeperIsRefused) {
  // The object itself is one level: the field adds the rest.
  const ParsedWrite at_limit =
      parse_write(WritePath::Gearbox, nested_field(kMaxJsonDepth - 1), context_with_gears());
  EXPECT_TRUE(at_limit.command.has_value()) << at_limit.error;
  const ParsedWrite deeper =
      parse_write(WritePath::Gearbox, nested_field(kMaxJsonDepth), context_with_gears());
  EXPECT_FALSE(deeper.command.has_value());
  EXPECT_NE(deeper.error.find("nested"), std::string::npos) << deeper.error;
}

TEST(DashboardApi, BracketsInsideStringsDoNotCountAsNesting) {
  const std::string body =
      R"({"gearbox": "c514", "note": ")" + std::string(200, '[') + R"(\"{{{"})";
  const ParsedWrite parsed = parse_write(WritePath::Gearbox, body, context_with_gears());
  EXPECT_TRUE(parsed.command.has_value()) << parsed.error;
}

TEST(DashboardApi, IntegerAndFloatTargetsAreBothNumbers) {
  const ParsedWrite parsed = parse_write(
      WritePath::Operator, R"({"mode": "pointer", "target_m": [0, 0.01]})", context_with_gears());
  ASSERT_TRUE(parsed.command.has_value()) << parsed.error;
  const auto& pointer = std::get<command::SetPointer>(*parsed.command);
  ASSERT_TRUE(pointer.target_m.has_value());
  EXPECT_EQ(pointer.target_m->x, 0.0);
  EXPECT_EQ(pointer.target_m->y, 0.01);
}

TEST(DashboardApi, OverflowingNumbersAreRefusedAsNotFinite) {
  for (const std::string number : {"1e999", "-1e999", "1e400"}) {
    const ParsedWrite parsed =
        parse_write(WritePath::Operator, R"({"mode": "pointer", "target_m": [)" + number + ", 0]}",
                    context_with_gears());
    EXPECT_FALSE(parsed.command.has_value()) << number;
  }
}

TEST(DashboardApi, ClampingWorksWhateverTheOrderOfTheRange) {
  WriteContext context = context_with_gears();
  context.selection_range_m = {0.05, -0.05};
  const ParsedWrite parsed =
      parse_write(WritePath::Operator, R"({"mode": "pointer", "target_m": [-1, 1]})", context);
  ASSERT_TRUE(parsed.command.has_value()) << parsed.error;
  const auto& pointer = std::get<command::SetPointer>(*parsed.command);
  EXPECT_EQ(pointer.target_m->x, -0.05);
  EXPECT_EQ(pointer.target_m->y, 0.07);
}

TEST(DashboardApi, GearIsLeftToTheSessionWhenTheProfileIsNotKnown) {
  WriteContext context = context_with_gears();
  context.gears.clear();
  const ParsedWrite parsed =
      parse_write(WritePath::Operator, R"({"mode": "shift", "gear": "7"})", context);
  ASSERT_TRUE(parsed.command.has_value()) << parsed.error;
  EXPECT_EQ(std::get<command::ShiftTo>(*parsed.command).gear, "7");
}

TEST(DashboardApi, GearboxFileNamesAreLeftToTheSessionAndPathsAndUnknownNamesAreRefused) {
  const WriteContext context = context_with_gears();
  for (const std::string name : {"c514", "mine.toml", "c510-stiff.toml", "a b.toml"}) {
    EXPECT_TRUE(parse_write(WritePath::Gearbox, R"({"gearbox": ")" + name + "\"}", context)
                    .command.has_value())
        << name;
  }
  for (const std::string name :
       {"c999", "data/gearboxes/c510.toml", "/abs/x.toml", "/abs/x", "../x.toml", "..toml",
        "sub\\\\x.toml", "x..toml", ".toml", "x.toml/", "mine.TOML"}) {
    const ParsedWrite refused =
        parse_write(WritePath::Gearbox, R"({"gearbox": ")" + name + "\"}", context);
    EXPECT_FALSE(refused.command.has_value()) << name;
    EXPECT_NE(refused.error.find("c514"), std::string::npos)
        << name << ": lists the choices: " << refused.error;
  }
}

TEST(DashboardApi, DuplicateKeysAreRefusedNamingTheKey) {
  const WriteContext context = context_with_gears();
  const struct {
    WritePath path;
    std::string body;
    std::string key;
  } cases[] = {
      {WritePath::Gearbox, R"({"gearbox": "c514", "gearbox": "c635"})", "gearbox"},
      {WritePath::Operator, R"({"mode": "shift", "gear": "1", "mode": "release"})", "mode"},
      {WritePath::Operator, R"({"mode": "release", "extra": {"a": 1, "a": 2}})", "a"},
      {WritePath::Disable, R"({"x": [{"y": 1, "y": 1}]})", "y"},
  };
  for (const auto& c : cases) {
    const ParsedWrite parsed = parse_write(c.path, c.body, context);
    EXPECT_FALSE(parsed.command.has_value()) << c.body;
    EXPECT_NE(parsed.error.find("'" + c.key + "'"), std::string::npos) << parsed.error;
    EXPECT_NE(parsed.error.find("twice"), std::string::npos) << parsed.error;
  }
  // The same key in two different objects is no duplicate.
  const ParsedWrite fine =
      parse_write(WritePath::Operator,
                  R"({"mode": "release", "a": {"mode": 1}, "b": [{"a": 1}, {"a": 2}]})", context);
  EXPECT_TRUE(fine.command.has_value()) << fine.error;
}

TEST(DashboardApi, TraceDocumentHasTheNewestPointsAndCountsTheOnesLeftOut) {
  std::vector<session::TracePoint> points(7);
  for (std::size_t i = 0; i < points.size(); ++i) {
    points[i].tick = 100 + i;
  }
  const json doc = trace_json(points, 99, 3);
  ASSERT_EQ(doc["points"].size(), 3U);
  EXPECT_EQ(doc["points"][0][0], 104);
  EXPECT_EQ(doc["points"][2][0], 106);
  EXPECT_EQ(doc["skipped"], 4);
  EXPECT_EQ(doc["last_tick"], 106);
  const json whole = trace_json(points, 99, 7);
  EXPECT_EQ(whole["points"].size(), 7U);
  EXPECT_EQ(whole["skipped"], 0);
  const json empty = trace_json({}, 5, 3);
  EXPECT_EQ(empty["skipped"], 0);
  EXPECT_EQ(empty["last_tick"], 5);
}

TEST(DashboardApi, EveryErrorIsOneLineEvenWhenTheValueIsNot) {
  const WriteContext context = context_with_gears();
  for (const std::string& body :
       {std::string(R"({"mode": "fly\nhigh"})"),
        std::string(R"({"mode": "shift", "gear": "x\ny"})"),
        std::string(R"({"stability": "tdpa:amax=\n1"})"), std::string(R"({"cause": "a\rb"})"),
        std::string("{\n\"gearbox\": 1\n}"), std::string("{\n\n\n")}) {
    for (const WritePath path :
         {WritePath::Operator, WritePath::Params, WritePath::TestFault, WritePath::Gearbox}) {
      const ParsedWrite parsed = parse_write(path, body, context);
      ASSERT_FALSE(parsed.command.has_value()) << body;
      EXPECT_FALSE(parsed.error.empty());
      EXPECT_EQ(parsed.error.find_first_of("\r\n"), std::string::npos) << parsed.error;
    }
  }
}

TEST(DashboardApi, UnknownFaultCauseListsTheKnownOnes) {
  const ParsedWrite parsed =
      parse_write(WritePath::TestFault, R"({"cause": "gremlins"})", context_with_gears());
  ASSERT_FALSE(parsed.command.has_value());
  for (const char* cause : {"drive_fault", "velocity_limit", "external_fault"}) {
    EXPECT_NE(parsed.error.find(cause), std::string::npos) << parsed.error;
  }
  EXPECT_EQ(parsed.error.find("none,"), std::string::npos)
      << "'none' is no fault: " << parsed.error;
}

TEST(DashboardApi, EveryKnownFaultCauseButNoneIsAccepted) {
  int accepted = 0;
  for (int value = 1; value < 256; ++value) {
    const auto cause = static_cast<control::FaultCause>(value);
    const std::string name = control::to_string(cause);
    if (name == "unknown") {
      break;
    }
    const ParsedWrite parsed =
        parse_write(WritePath::TestFault, R"({"cause": ")" + name + "\"}", context_with_gears());
    ASSERT_TRUE(parsed.command.has_value()) << name << ": " << parsed.error;
    EXPECT_EQ(std::get<command::InjectFault>(*parsed.command).cause, cause);
    ++accepted;
  }
  EXPECT_GE(accepted, 10);
}

TEST(DashboardApi, ApplyCallsTheMatchingSessionMethod) {
  testing::FakeLiveControl fake;
  (void)apply(fake, command::Enable{});
  (void)apply(fake, command::Disable{});
  (void)apply(fake, command::Reset{});
  (void)apply(fake, command::SetGearbox{"c510"});
  (void)apply(fake, command::SetStability{"none"});
  (void)apply(fake, command::SetPointer{Vec2{0.001, 0.002}});
  (void)apply(fake, command::ShiftTo{"R"});
  (void)apply(fake, command::InjectFault{control::FaultCause::TorqueLimit});
  (void)apply(fake, command::Record{true});
  (void)apply(fake, command::Record{false});
  const std::vector<testing::RecordedCall> calls = fake.calls();
  ASSERT_EQ(calls.size(), 10U);
  EXPECT_EQ(calls[0].method, "enable");
  EXPECT_EQ(calls[1].method, "disable");
  EXPECT_EQ(calls[2].method, "reset");
  EXPECT_EQ(calls[3].method, "set_gearbox");
  EXPECT_EQ(calls[3].text, "c510");
  EXPECT_EQ(calls[4].method, "set_stability");
  EXPECT_EQ(calls[4].text, "none");
  EXPECT_EQ(calls[5].method, "set_pointer");
  EXPECT_EQ(calls[5].target_m, (Vec2{0.001, 0.002}));
  EXPECT_EQ(calls[6].method, "shift_to");
  EXPECT_EQ(calls[6].text, "R");
  EXPECT_EQ(calls[7].method, "inject_fault");
  EXPECT_EQ(calls[7].cause, control::FaultCause::TorqueLimit);
  EXPECT_EQ(calls[8].method, "start_recording");
  EXPECT_EQ(calls[9].method, "stop_recording");
}

TEST(DashboardApi, RecordTakesOnTrueOrFalseAndNothingElse) {
  ASSERT_EQ(write_path("/api/record"), WritePath::Record);
  for (const bool on : {true, false}) {
    const ParsedWrite parsed =
        parse_write(WritePath::Record, on ? R"({"on": true})" : R"({"on": false})", {});
    ASSERT_TRUE(parsed.command.has_value()) << parsed.error;
    EXPECT_EQ(std::get<command::Record>(*parsed.command).on, on);
  }
  for (const char* body : {"{}", R"({"on": 1})", R"({"on": "true"})", R"({"on": null})", ""}) {
    const ParsedWrite parsed = parse_write(WritePath::Record, body, {});
    EXPECT_FALSE(parsed.command.has_value()) << body;
    EXPECT_FALSE(parsed.error.empty()) << body;
    EXPECT_EQ(parsed.error.find('\n'), std::string::npos) << body;
  }
}

TEST(DashboardApi, TheStateNamesTheRecordingsFileButNotItsDirectory) {
  const session::RecordingStatus recording{
      true, "/home/someone/runs/gearshift-session-1.csv", 1234, 2, {}, 100, 1335};
  const nlohmann::json state = state_json(session::LiveFrame{}, nullptr, "tdpa", recording);
  EXPECT_EQ(state["recording"]["active"], true);
  EXPECT_EQ(state["recording"]["file"], "gearshift-session-1.csv");
  EXPECT_EQ(state["recording"]["rows"], 1234);
  EXPECT_EQ(state["recording"]["dropped"], 2);
  EXPECT_EQ(state["recording"]["first_tick"], 100);
  EXPECT_EQ(state["recording"]["last_tick"], 1335);
  EXPECT_TRUE(state["recording"]["error"].is_null());
  EXPECT_EQ(state.dump().find("/home/someone"), std::string::npos);
  const nlohmann::json idle = state_json(session::LiveFrame{}, nullptr, "tdpa");
  EXPECT_EQ(idle["recording"]["active"], false);
  EXPECT_TRUE(idle["recording"]["file"].is_null());
}

TEST(DashboardApi, TraceQueryTakesDecimalCountsAndCapsMax) {
  const auto defaults = parse_trace_query(std::nullopt, std::nullopt);
  ASSERT_EQ(defaults.index(), 0U);
  EXPECT_EQ(std::get<0>(defaults).since_tick, 0U);
  EXPECT_EQ(std::get<0>(defaults).max_points, kDefaultTracePoints);

  const auto given = parse_trace_query("18446744073709551615", "7");
  ASSERT_EQ(given.index(), 0U);
  EXPECT_EQ(std::get<0>(given).since_tick, 18446744073709551615ULL);
  EXPECT_EQ(std::get<0>(given).max_points, 7U);

  const auto capped = parse_trace_query(std::nullopt, "10001");
  ASSERT_EQ(capped.index(), 0U);
  EXPECT_EQ(std::get<0>(capped).max_points, kMaxTracePoints);

  for (const std::string bad :
       {"", "-1", "+1", " 1", "1 ", "0x1", "1e3", "18446744073709551616", "1.0", "abc"}) {
    EXPECT_EQ(parse_trace_query(bad, std::nullopt).index(), 1U) << "since=" << bad;
    EXPECT_EQ(parse_trace_query(std::nullopt, bad).index(), 1U) << "max=" << bad;
  }
}

TEST(DashboardApi, TokensMatchOnlyWhenEqual) {
  const std::string token = "0123456789abcdef0123456789abcdef";
  EXPECT_TRUE(tokens_equal(token, token));
  EXPECT_FALSE(tokens_equal(token, ""));
  EXPECT_FALSE(tokens_equal(token, token.substr(0, 31)));
  EXPECT_FALSE(tokens_equal(token, token + "0"));
  EXPECT_FALSE(tokens_equal(token, token + std::string(1, '\0')));
  std::string last_differs = token;
  last_differs.back() = 'e';
  EXPECT_FALSE(tokens_equal(token, last_differs));
  EXPECT_FALSE(tokens_equal("", "")) << "an empty expected token matches nothing";
}

TEST(DashboardApi, PrintableReplacesControlCharactersAndCutsAtCharacterBoundaries) {
  EXPECT_EQ(printable("a\nb\tc\x7f"), "a?b?c?");
  const std::string umlauts = "\xc3\xa4\xc3\xa4\xc3\xa4";  // three 2-byte characters
  EXPECT_EQ(printable(umlauts, 3), "\xc3\xa4...");
  EXPECT_EQ(printable(umlauts, 4), "\xc3\xa4\xc3\xa4...");
  EXPECT_EQ(printable("short", 64), "short");
}

TEST(DashboardApi, ContentTypesFollowTheExtension) {
  EXPECT_EQ(content_type_for("index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(content_type_for("dashboard.js"), "text/javascript; charset=utf-8");
  EXPECT_EQ(content_type_for("dashboard.css"), "text/css; charset=utf-8");
  EXPECT_EQ(content_type_for("img/icon.svg"), "image/svg+xml");
  EXPECT_EQ(content_type_for("LICENSE"), "application/octet-stream");
}

TEST(DashboardApi, TheWireFormatNeverThrowsOnBadUtf8) {
  const std::string body = to_body(error_json("bad \xff byte"));
  const json parsed = json::parse(body, nullptr, false);
  ASSERT_TRUE(parsed.is_object()) << body;
  EXPECT_EQ(parsed["ok"], false);
}

}  // namespace
}  // namespace gearshift::serve
