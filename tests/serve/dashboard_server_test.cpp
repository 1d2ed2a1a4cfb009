// The dashboard's HTTP server over real loopback sockets, against a fake
// LiveControl that records every command: the token guards every write,
// malformed bodies never reach the session, status codes and headers follow
// docs/dashboard.md, reads return the documented documents.
#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fake_live_control.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/serve/api.hpp"
#include "gearshift/serve/web_assets.hpp"
#include "raw_client.hpp"

namespace gearshift::serve {
namespace {

using nlohmann::json;
using testing::FakeLiveControl;
using testing::kTestToken;
using testing::raw_exchange;
using testing::RecordedCall;
using testing::ServerHarness;

struct WriteCase {
  std::string path;
  std::string body;
  RecordedCall expected;
};

// One valid request per write path (and per operator mode), with the call
// the session must see for it.
std::vector<WriteCase> valid_writes() {
  return {
      {"/api/enable", "{}", {"enable", "", std::nullopt, control::FaultCause::None}},
      {"/api/disable", "{}", {"disable", "", std::nullopt, control::FaultCause::None}},
      {"/api/reset", "{}", {"reset", "", std::nullopt, control::FaultCause::None}},
      {"/api/gearbox",
       R"({"gearbox": "c514"})",
       {"set_gearbox", "c514", std::nullopt, control::FaultCause::None}},
      {"/api/params",
       R"({"stability": "tdpa:amax=200"})",
       {"set_stability", "tdpa:amax=200", std::nullopt, control::FaultCause::None}},
      {"/api/operator",
       R"({"mode": "pointer", "target_m": [0.01, -0.02]})",
       {"set_pointer", "", Vec2{0.01, -0.02}, control::FaultCause::None}},
      {"/api/operator",
       R"({"mode": "release"})",
       {"set_pointer", "", std::nullopt, control::FaultCause::None}},
      {"/api/operator",
       R"({"mode": "shift", "gear": "3"})",
       {"shift_to", "3", std::nullopt, control::FaultCause::None}},
      {"/api/operator",
       R"({"mode": "shift", "gear": "N"})",
       {"shift_to", "N", std::nullopt, control::FaultCause::None}},
      {"/api/test/fault",
       R"({"cause": "drive_fault"})",
       {"inject_fault", "", std::nullopt, control::FaultCause::DriveFault}},
  };
}

void expect_same_call(const RecordedCall& seen, const RecordedCall& expected,
                      const std::string& what) {
  EXPECT_EQ(seen.method, expected.method) << what;
  EXPECT_EQ(seen.text, expected.text) << what;
  EXPECT_EQ(seen.target_m.has_value(), expected.target_m.has_value()) << what;
  if (seen.target_m && expected.target_m) {
    EXPECT_DOUBLE_EQ(seen.target_m->x, expected.target_m->x) << what;
    EXPECT_DOUBLE_EQ(seen.target_m->y, expected.target_m->y) << what;
  }
  EXPECT_EQ(seen.cause, expected.cause) << what;
}

// The answer is a JSON error document: {"ok": false, "error": one line}.
void expect_json_error(const httplib::Result& res, int status, const std::string& what) {
  ASSERT_TRUE(res) << what << ": no answer (" << httplib::to_string(res.error()) << ")";
  EXPECT_EQ(res->status, status) << what << ": " << res->body;
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/json") << what;
  EXPECT_EQ(res->get_header_value("Cache-Control"), "no-store") << what;
  const json body = json::parse(res->body, nullptr, false);
  ASSERT_TRUE(body.is_object()) << what << ": " << res->body;
  EXPECT_EQ(body.value("ok", true), false) << what;
  ASSERT_TRUE(body.contains("error") && body["error"].is_string()) << what << ": " << res->body;
  const std::string error = body["error"].get<std::string>();
  EXPECT_FALSE(error.empty()) << what;
  EXPECT_EQ(error.find('\n'), std::string::npos) << what << ": " << error;
}

// ---------------------------------------------------------------- tokens

TEST(DashboardServer, EveryWriteWithoutTokenIsForbiddenAndChangesNothing) {
  ServerHarness h;
  for (const WriteCase& c : valid_writes()) {
    expect_json_error(h.post(c.path, c.body, std::nullopt), 403, c.path + " " + c.body);
  }
  EXPECT_EQ(h.fake.call_count(), 0U);
}

TEST(DashboardServer, EveryWriteWithWrongTokenIsForbiddenAndChangesNothing) {
  ServerHarness h;
  const std::string right = kTestToken;
  std::string flipped = right;
  flipped[7] = flipped[7] == 'a' ? 'b' : 'a';
  std::string upper = right;
  std::transform(upper.begin(), upper.end(), upper.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::toupper(ch)); });
  const std::vector<std::string> wrong_tokens{
      "",  "wrong",         right.substr(0, right.size() - 1), right + "0", flipped, upper,
      "0", right.substr(1),
  };
  for (const WriteCase& c : valid_writes()) {
    for (const std::string& token : wrong_tokens) {
      expect_json_error(h.post(c.path, c.body, token), 403, c.path + " token '" + token + "'");
    }
  }
  EXPECT_EQ(h.fake.call_count(), 0U);
}

TEST(DashboardServer, EveryWriteWithTheTokenReachesTheSessionWithItsArguments) {
  ServerHarness h;
  for (const WriteCase& c : valid_writes()) {
    h.fake.clear_calls();
    const httplib::Result res = h.post(c.path, c.body);
    ASSERT_TRUE(res) << c.path;
    EXPECT_EQ(res->status, 200) << c.path << " " << c.body << ": " << res->body;
    EXPECT_EQ(res->get_header_value("Content-Type"), "application/json");
    EXPECT_EQ(res->get_header_value("Cache-Control"), "no-store");
    EXPECT_EQ(json::parse(res->body, nullptr, false), json({{"ok", true}})) << res->body;
    const std::vector<RecordedCall> calls = h.fake.calls();
    ASSERT_EQ(calls.size(), 1U) << c.path << " " << c.body;
    expect_same_call(calls.front(), c.expected, c.path + " " + c.body);
  }
}

TEST(DashboardServer, BodylessWritesTakeAnEmptyBodyAsAnEmptyObject) {
  ServerHarness h;
  for (const std::string path : {"/api/enable", "/api/disable", "/api/reset"}) {
    const httplib::Result res = h.post(path, "");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 200) << path << ": " << res->body;
  }
  EXPECT_EQ(h.fake.call_count(), 3U);
}

TEST(DashboardServer, UnknownFieldsAreIgnored) {
  ServerHarness h;
  const httplib::Result res =
      h.post("/api/operator", R"({"mode": "shift", "gear": "2", "extra": [1, {"x": null}]})");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << res->body;
  ASSERT_EQ(h.fake.call_count(), 1U);
  EXPECT_EQ(h.fake.calls().front().text, "2");
}

TEST(DashboardServer, PointerTargetIsClampedToTheDeviceWorkspace) {
  ServerHarness h;
  const httplib::Result res =
      h.post("/api/operator", R"({"mode": "pointer", "target_m": [1.0, -5]})");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << res->body;
  const std::vector<RecordedCall> calls = h.fake.calls();
  ASSERT_EQ(calls.size(), 1U);
  ASSERT_TRUE(calls.front().target_m.has_value());
  EXPECT_DOUBLE_EQ(calls.front().target_m->x, FakeLiveControl::kSelectionRangeM[1]);
  EXPECT_DOUBLE_EQ(calls.front().target_m->y, FakeLiveControl::kEngagementRangeM[0]);
}

TEST(DashboardServer, TestFaultDoesNotExistWithoutTestHooks) {
  ServerHarness h(/*test_hooks=*/false);
  expect_json_error(h.post("/api/test/fault", R"({"cause": "drive_fault"})"), 404,
                    "POST with token");
  expect_json_error(h.get("/api/test/fault"), 404, "GET");
  EXPECT_EQ(h.fake.call_count(), 0U);
}

// ---------------------------------------------------------------- malformed bodies

struct BadBody {
  std::string path;
  std::string body;
};

std::vector<BadBody> malformed_bodies() {
  std::vector<BadBody> cases;
  const std::vector<std::string> write_paths{"/api/enable",    "/api/disable", "/api/reset",
                                             "/api/gearbox",   "/api/params",  "/api/operator",
                                             "/api/test/fault"};
  // Not a JSON object, on every path.
  const std::vector<std::string> not_objects{"not json",
                                             "[]",
                                             "[{}]",
                                             "\"a string\"",
                                             "42",
                                             "null",
                                             "true",
                                             "{",
                                             "}",
                                             "{\"a\":}",
                                             "{\"a\" 1}",
                                             "{'a': 1}",
                                             "{\"a\": 1,}",
                                             "{} {}",
                                             "\xff\xfe",
                                             std::string("{\0}", 3),
                                             "[" + std::string(2000, '[') + std::string(2001, ']'),
                                             std::string(60000, '['),
                                             std::string(40000, '{')};
  for (const std::string& path : write_paths) {
    for (const std::string& body : not_objects) {
      cases.push_back({path, body});
    }
  }
  const std::string huge(5000, 'x');
  const std::string deep_value = std::string(100, '[') + std::string(100, ']');
  for (const char* key : {"gearbox", "stability", "cause"}) {
    const std::string path = std::string(key) == "gearbox"     ? "/api/gearbox"
                             : std::string(key) == "stability" ? "/api/params"
                                                               : "/api/test/fault";
    const std::string k = std::string("\"") + key + "\"";
    for (const std::string& value :
         {std::string("5"), std::string("null"), std::string("true"), std::string("[\"c514\"]"),
          std::string("{\"name\": \"c514\"}"), std::string("\"\""), "\"" + huge + "\"",
          std::string("\"c5\\u0000\""), std::string("\"c514\\n\""), std::string("\"c5\xff\""),
          std::string("\"\xc0\xaf\""), std::string("\"\\ud800\""), std::string("\"\xed\xa0\x80\""),
          deep_value, std::string("1e999"), std::string("-0")}) {
      cases.push_back({path, "{" + k + ": " + value + "}"});
    }
    cases.push_back({path, "{}"});
    cases.push_back({path, "{\"other\": \"c514\"}"});
  }
  // Known types, unknown values.
  cases.push_back({"/api/gearbox", R"({"gearbox": "nonesuch"})"});
  cases.push_back({"/api/params", R"({"stability": "bogus"})"});
  cases.push_back({"/api/params", R"({"stability": "tdpa:amax=abc"})"});
  cases.push_back({"/api/params", R"({"stability": "tdpa:nosuchkey=1"})"});
  cases.push_back({"/api/test/fault", R"({"cause": "none"})"});
  cases.push_back({"/api/test/fault", R"({"cause": "DRIVE_FAULT"})"});
  cases.push_back({"/api/test/fault", R"({"cause": "bogus"})"});
  // The operator: modes, targets, gears.
  for (const std::string& body : {
           std::string(R"({})"),
           std::string(R"({"mode": 1})"),
           std::string(R"({"mode": null})"),
           std::string(R"({"mode": "fly"})"),
           std::string(R"({"mode": "Pointer", "target_m": [0, 0]})"),
           std::string(R"({"mode": "pointer"})"),
           std::string(R"({"mode": "pointer", "target_m": null})"),
           std::string(R"({"mode": "pointer", "target_m": [0.01]})"),
           std::string(R"({"mode": "pointer", "target_m": [0.01, 0.02, 0.03]})"),
           std::string(R"({"mode": "pointer", "target_m": ["0.01", "0.02"]})"),
           std::string(R"({"mode": "pointer", "target_m": [true, false]})"),
           std::string(R"({"mode": "pointer", "target_m": [null, 0]})"),
           std::string(R"({"mode": "pointer", "target_m": [[0.01], 0]})"),
           std::string(R"({"mode": "pointer", "target_m": {"x": 0, "y": 0}})"),
           std::string(R"({"mode": "pointer", "target_m": "0.01,0.02"})"),
           std::string(R"({"mode": "pointer", "target_m": [1e999, 0]})"),
           std::string(R"({"mode": "pointer", "target_m": [0, -1e400]})"),
           std::string(R"({"mode": "pointer", "target_m": [NaN, 0]})"),
           std::string(R"({"mode": "pointer", "target_m": [Infinity, 0]})"),
           std::string(R"({"mode": "pointer", "target_m": [0x10, 0]})"),
           std::string(R"({"mode": "shift"})"),
           std::string(R"({"mode": "shift", "gear": 3})"),
           std::string(R"({"mode": "shift", "gear": ""})"),
           std::string(R"({"mode": "shift", "gear": "9"})"),
           std::string(R"({"mode": "shift", "gear": "n"})"),
           std::string(R"({"mode": "shift", "gear": "3 "})"),
           std::string("{\"mode\": \"shift\", \"gear\": \"\xff\"}"),
           "{\"mode\": \"shift\", \"gear\": \"" + huge + "\"}",
           "{\"mode\": \"" + huge + "\"}",
       }) {
    cases.push_back({"/api/operator", body});
  }
  return cases;
}

TEST(DashboardServer, MalformedBodiesAreRejectedAndNeverReachTheSession) {
  ServerHarness h;
  httplib::Client client = h.client();
  client.set_keep_alive(true);
  httplib::Headers headers{{"X-Gearshift-Token", kTestToken}};
  const std::vector<BadBody> cases = malformed_bodies();
  for (const BadBody& c : cases) {
    const std::size_t calls_before = h.fake.call_count();
    const httplib::Result res = client.Post(c.path, headers, c.body, "application/json");
    expect_json_error(res, 400, c.path + " " + c.body.substr(0, 80));
    EXPECT_EQ(h.fake.call_count(), calls_before) << c.path << " " << c.body.substr(0, 80);
  }
  EXPECT_GT(cases.size(), 200U);
  EXPECT_EQ(h.fake.call_count(), 0U);
}

TEST(DashboardServer, RefusedCommandIsAConflictWithTheSessionsReason) {
  ServerHarness h;
  h.fake.answer_with(session::CommandResult::refused("a fault is latched: reset first"));
  const httplib::Result res = h.post("/api/operator", R"({"mode": "shift", "gear": "1"})");
  expect_json_error(res, 409, "refused shift");
  EXPECT_NE(res->body.find("a fault is latched: reset first"), std::string::npos) << res->body;
}

TEST(DashboardServer, InvalidCommandIsABadRequestWithTheSessionsReason) {
  ServerHarness h;
  h.fake.answer_with(session::CommandResult::invalid("x.toml: no such file"));
  const httplib::Result res = h.post("/api/gearbox", R"({"gearbox": "x.toml"})");
  expect_json_error(res, 400, "invalid gearbox");
  EXPECT_NE(res->body.find("x.toml: no such file"), std::string::npos) << res->body;
  ASSERT_EQ(h.fake.call_count(), 1U);
  EXPECT_EQ(h.fake.calls().front().text, "x.toml");
}

// ---------------------------------------------------------------- paths, methods, sizes

TEST(DashboardServer, UnknownPathsAreNotFound) {
  ServerHarness h;
  for (const std::string path : {"/api/nope", "/api/", "/api", "/api/info/", "/api/enable/x",
                                 "/nope.js", "/..%2f..%2fetc"}) {
    expect_json_error(h.get(path), 404, "GET " + path);
    expect_json_error(h.post(path, "{}"), 404, "POST " + path);
  }
  EXPECT_EQ(h.fake.call_count(), 0U);
}

TEST(DashboardServer, WrongMethodIsNotAllowedAndChangesNothing) {
  ServerHarness h;
  for (const std::string path : {"/api/enable", "/api/disable", "/api/reset", "/api/params",
                                 "/api/operator", "/api/test/fault"}) {
    const httplib::Result res = h.get(path);
    expect_json_error(res, 405, "GET " + path);
    EXPECT_EQ(res->get_header_value("Allow"), "POST");
  }
  for (const std::string path : {"/api/info", "/api/state", "/api/trace"}) {
    const httplib::Result res = h.post(path, "{}");
    expect_json_error(res, 405, "POST " + path);
    EXPECT_EQ(res->get_header_value("Allow"), "GET");
  }
  httplib::Client client = h.client();
  const httplib::Headers headers{{"X-Gearshift-Token", kTestToken}};
  expect_json_error(client.Put("/api/enable", headers, "{}", "application/json"), 405, "PUT");
  expect_json_error(client.Delete("/api/gearbox", headers), 405, "DELETE");
  expect_json_error(client.Patch("/api/operator", headers, "{}", "application/json"), 405, "PATCH");
  EXPECT_EQ(h.fake.call_count(), 0U);
}

TEST(DashboardServer, BodyLargerThan64KiBIsTooLargeAndChangesNothing) {
  ServerHarness h;
  const std::string small = R"({"gearbox": "c514"})";
  std::string at_limit = small;
  at_limit.insert(1, std::string(64 * 1024 - small.size(), ' '));
  ASSERT_EQ(at_limit.size(), 64U * 1024U);
  const std::string over_limit = " " + at_limit;

  expect_json_error(h.post("/api/gearbox", over_limit), 413, "64 KiB + 1");
  expect_json_error(h.post("/api/gearbox", std::string(1024 * 1024, ' ')), 413, "1 MiB");
  EXPECT_EQ(h.fake.call_count(), 0U);

  const httplib::Result res = h.post("/api/gearbox", at_limit);
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << "exactly 64 KiB is allowed: " << res->body.substr(0, 100);
  EXPECT_EQ(h.fake.call_count(), 1U);
}

TEST(DashboardServer, ChunkedBodyIsRefusedAndChangesNothing) {
  ServerHarness h;
  const std::string body = R"({"gearbox": "c514"})";
  const std::string request = "POST /api/gearbox HTTP/1.1\r\nHost: " + h.host() +
                              "\r\nX-Gearshift-Token: " + std::string(kTestToken) +
                              "\r\nContent-Type: application/json\r\n"
                              "Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n" +
                              fmt::format("{:x}\r\n", body.size()) + body + "\r\n0\r\n\r\n";
  const std::string answer = raw_exchange(h.server.port(), request);
  EXPECT_EQ(answer.rfind("HTTP/1.1 411", 0), 0U) << answer;
  EXPECT_NE(answer.find("\"ok\":false"), std::string::npos) << answer;
  EXPECT_EQ(h.fake.call_count(), 0U);
}

TEST(DashboardServer, PostWithoutContentLengthHasAnEmptyBody) {
  ServerHarness h;
  const std::string head = "Host: " + h.host() +
                           "\r\nX-Gearshift-Token: " + std::string(kTestToken) +
                           "\r\nConnection: close\r\n\r\n";
  const std::string enable = raw_exchange(h.server.port(), "POST /api/enable HTTP/1.1\r\n" + head);
  EXPECT_EQ(enable.rfind("HTTP/1.1 200", 0), 0U) << enable;
  const std::string gearbox =
      raw_exchange(h.server.port(), "POST /api/gearbox HTTP/1.1\r\n" + head);
  EXPECT_EQ(gearbox.rfind("HTTP/1.1 400", 0), 0U) << gearbox;
  ASSERT_EQ(h.fake.call_count(), 1U);
  EXPECT_EQ(h.fake.calls().front().method, "enable");
}

TEST(DashboardServer, GarbageRequestIsAnsweredAndTheServerKeepsAnswering) {
  ServerHarness h;
  const std::string answer =
      raw_exchange(h.server.port(), std::string("\x16\x03\x01\x02\x01 garbage\r\n\r\n"));
  EXPECT_EQ(answer.rfind("HTTP/1.1 400", 0), 0U) << answer;
  const httplib::Result res = h.get("/api/state");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
}

TEST(DashboardServer, ExceptionInTheSessionIsAnInternalErrorAndTheServerKeepsAnswering) {
  ServerHarness h;
  h.fake.throw_on_read(true);
  const httplib::Result failed = h.get("/api/state");
  expect_json_error(failed, 500, "throwing latest()");
  EXPECT_NE(failed->body.find("the fake was told to fail"), std::string::npos) << failed->body;
  h.fake.throw_on_read(false);
  const httplib::Result res = h.get("/api/state");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
}

// ---------------------------------------------------------------- reads

json get_json(const ServerHarness& h, const std::string& path) {
  const httplib::Result res = h.get(path);
  if (!res) {
    ADD_FAILURE() << path << ": no answer";
    return {};
  }
  EXPECT_EQ(res->status, 200) << path << ": " << res->body;
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/json") << path;
  EXPECT_EQ(res->get_header_value("Cache-Control"), "no-store") << path;
  return json::parse(res->body, nullptr, false);
}

TEST(DashboardServer, InfoDescribesTheSession) {
  ServerHarness h;
  const json info = get_json(h, "/api/info");
  const session::LiveInfo expected = h.fake.info();
  EXPECT_EQ(info["device"], expected.device);
  EXPECT_EQ(info["device_description"], expected.device_description);
  EXPECT_EQ(info["control_rate_hz"], expected.control_rate_hz);
  EXPECT_EQ(info["trace_interval_s"], expected.trace_interval_s);
  EXPECT_EQ(info["simulated"], expected.simulated);
  EXPECT_EQ(info["test_hooks"], expected.test_hooks);
  EXPECT_EQ(info["gearboxes"], json(expected.gearboxes));
  EXPECT_EQ(info["stability_methods"], json(expected.stability_methods));
  EXPECT_EQ(info["selection_range_m"], json::array({-0.05, 0.05}));
  EXPECT_EQ(info["engagement_range_m"], json::array({-0.07, 0.07}));
}

TEST(DashboardServer, StateIsTheLatestFrameWithTimingInMicroseconds) {
  ServerHarness h;
  const json state = get_json(h, "/api/state");
  const session::LiveFrame& f = h.fake.frame();
  EXPECT_EQ(state["tick"], f.tick);
  EXPECT_EQ(state["time_s"], f.time_s);
  EXPECT_EQ(state["lifecycle"], "running");
  EXPECT_EQ(state["fault"], "none");
  EXPECT_EQ(state["knob_m"], json::array({0.011, -0.022}));
  EXPECT_EQ(state["velocity_m_s"], json::array({0.1, -0.2}));
  EXPECT_EQ(state["rendered_force_n"], json::array({1.5, -2.5}));
  EXPECT_EQ(state["commanded_force_n"], json::array({1.25, -2.25}));
  EXPECT_EQ(state["operator_force_n"], json::array({-3.0, 4.0}));
  EXPECT_EQ(state["ramp"], 0.75);
  EXPECT_EQ(state["gear"], "3");
  EXPECT_EQ(state["selection_state"], "in_gate");
  EXPECT_EQ(state["engagement_state"], "engaged");
  EXPECT_EQ(state["gearbox"], h.fake.profile().name);
  EXPECT_EQ(state["gearbox_generation"], 7);
  EXPECT_EQ(state["stability"], "tdpa:amax=200");
  EXPECT_EQ(state["operator"]["mode"], "pointer");
  EXPECT_EQ(state["operator"]["target_m"], json::array({0.004, 0.03}));
  const json& timing = state["timing"];
  EXPECT_NEAR(timing["last_tick_us"].get<double>(), 12.0, 1e-9);
  EXPECT_NEAR(timing["max_tick_us"].get<double>(), 80.0, 1e-9);
  EXPECT_NEAR(timing["last_wakeup_us"].get<double>(), 5.0, 1e-9);
  EXPECT_NEAR(timing["max_wakeup_us"].get<double>(), 40.0, 1e-9);
  EXPECT_EQ(timing["overruns"], 2);
  EXPECT_EQ(timing["missed_deadlines"], 1);
  EXPECT_EQ(timing["telemetry_dropped"], 3);
}

TEST(DashboardServer, GearboxDescribesTheRenderedProfileForDrawing) {
  ServerHarness h;
  const json doc = get_json(h, "/api/gearbox");
  const gearbox::GearboxProfile& p = h.fake.profile();
  EXPECT_EQ(doc["name"], p.name);
  EXPECT_EQ(doc["description"], p.description);
  EXPECT_EQ(doc["generation"], 7);
  ASSERT_EQ(doc["planes"].size(), p.planes.size());
  for (std::size_t i = 0; i < p.planes.size(); ++i) {
    EXPECT_EQ(doc["planes"][i]["name"], p.planes[i].name);
    EXPECT_EQ(doc["planes"][i]["selection_m"], p.planes[i].selection_m);
  }
  ASSERT_EQ(doc["gears"].size(), p.gears.size());
  for (std::size_t i = 0; i < p.gears.size(); ++i) {
    const json& g = doc["gears"][i];
    const gearbox::GearProfile& expected = p.gears[i];
    EXPECT_EQ(g["name"], expected.name);
    EXPECT_EQ(g["plane"], p.planes[expected.plane].name);
    EXPECT_EQ(g["selection_m"], p.planes[expected.plane].selection_m);
    EXPECT_EQ(g["direction"], expected.direction);
    EXPECT_EQ(g["engaged_m"], expected.engaged_m);
    EXPECT_EQ(g["end_stop_m"], expected.end_stop_m);
    EXPECT_EQ(g["sync_start_m"], expected.sync_start_m);
    EXPECT_EQ(g["sync_end_m"], expected.sync_end_m);
    EXPECT_EQ(g["push"]["s_m"], json(expected.push.x()));
    EXPECT_EQ(g["push"]["force_n"], json(expected.push.y()));
    EXPECT_EQ(g["pull"]["s_m"], json(expected.pull.x()));
    EXPECT_EQ(g["pull"]["force_n"], json(expected.pull.y()));
  }
  EXPECT_EQ(doc["grid"]["neutral_lane_half_width_m"], p.grid.neutral_lane_half_width_m);
  EXPECT_EQ(doc["grid"]["gate_half_width_m"], p.grid.gate_half_width_m);
  EXPECT_EQ(doc["grid"]["selection_min_m"], p.grid.selection_min_m);
  EXPECT_EQ(doc["grid"]["selection_max_m"], p.grid.selection_max_m);
}

// The server asks the session for every point after `since` (the history
// holds 10 s, far less than kMaxTracePoints), answers the newest `max` of
// them and says how many older ones it left out.
TEST(DashboardServer, TraceReturnsTheNewestPointsAfterSinceAtMostMaxAndCountsTheOthers) {
  ServerHarness h;
  const json all = get_json(h, "/api/trace");
  EXPECT_EQ(h.fake.last_trace_query(), std::make_pair(std::uint64_t{0}, kMaxTracePoints));
  ASSERT_EQ(all["points"].size(), h.fake.trace().size());
  EXPECT_EQ(all["skipped"], 0) << "fewer than the default max of " << kDefaultTracePoints;
  const session::TracePoint& first = h.fake.trace().front();
  EXPECT_EQ(all["points"][0],
            json::array({first.tick, first.time_s, first.knob_position_m.x, first.knob_position_m.y,
                         first.commanded_force_n.x, first.commanded_force_n.y,
                         first.operator_force_n.x, first.operator_force_n.y}));
  EXPECT_EQ(all["last_tick"], h.fake.trace().back().tick);

  // The fake's points are at ticks 10, 20, ..., 500: 30 after tick 200.
  const json some = get_json(h, "/api/trace?since=200&max=5");
  EXPECT_EQ(h.fake.last_trace_query(), std::make_pair(std::uint64_t{200}, kMaxTracePoints));
  ASSERT_EQ(some["points"].size(), 5U);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(some["points"][i][0].get<std::uint64_t>(), 460U + 10U * i) << "the newest five";
  }
  EXPECT_EQ(some["skipped"], 25) << "30 points after tick 200, 5 answered";
  EXPECT_EQ(some["last_tick"], h.fake.trace().back().tick);

  const json none = get_json(h, "/api/trace?since=99999");
  EXPECT_TRUE(none["points"].empty());
  EXPECT_EQ(none["skipped"], 0);
  EXPECT_EQ(none["last_tick"], 99999) << "the page keeps its position when nothing is new";

  const json capped = get_json(h, "/api/trace?max=1000000");
  EXPECT_EQ(capped["points"].size(), h.fake.trace().size());
  EXPECT_EQ(capped["skipped"], 0);
  EXPECT_EQ(h.fake.last_trace_query().second, kMaxTracePoints);
}

TEST(DashboardServer, TraceWithABadQueryIsABadRequest) {
  ServerHarness h;
  for (const std::string query :
       {"since=abc", "since=-1", "since=1e3", "since=", "since=0x10",
        "since=99999999999999999999999", "since=1.5", "max=abc", "max=-5", "max=", "since=%2B5"}) {
    expect_json_error(h.get("/api/trace?" + query), 400, query);
  }
}

TEST(DashboardServer, ReadsNeedNoToken) {
  ServerHarness h;
  for (const std::string path : {"/api/info", "/api/gearbox", "/api/state", "/api/trace"}) {
    const httplib::Result res = h.get(path);
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 200) << path;
  }
  EXPECT_EQ(h.fake.call_count(), 0U);
}

// ---------------------------------------------------------------- the page

TEST(DashboardServer, PageAndAssetsAreServedWithTheirContentTypes) {
  const std::vector<EmbeddedFile> assets{{"index.html", "<!doctype html><title>t</title>"},
                                         {"dashboard.js", "console.log(1);"},
                                         {"dashboard.css", "body{}"}};
  ServerHarness h(true, &assets);
  const std::vector<std::pair<std::string, std::string>> expected{
      {"/", "text/html"},
      {"/index.html", "text/html"},
      {"/dashboard.js", "text/javascript"},
      {"/dashboard.css", "text/css"}};
  for (const auto& [path, type] : expected) {
    const httplib::Result res = h.get(path);
    ASSERT_TRUE(res) << path;
    EXPECT_EQ(res->status, 200) << path;
    EXPECT_EQ(res->get_header_value("Content-Type").rfind(type, 0), 0U)
        << path << ": " << res->get_header_value("Content-Type");
    EXPECT_EQ(res->get_header_value("Referrer-Policy"), "no-referrer") << path;
  }
  EXPECT_EQ(h.get("/")->body, assets[0].content);
  EXPECT_EQ(h.get("/dashboard.js")->body, assets[1].content);
  expect_json_error(h.post("/dashboard.js", "{}"), 405, "POST on an asset");
  expect_json_error(h.get("/other.js"), 404, "an asset that is not there");
}

TEST(DashboardServer, EveryEmbeddedAssetIsServedAsEmbedded) {
  ServerHarness h;  // the real web/dashboard/ files
  for (const EmbeddedFile& file : web_assets()) {
    const httplib::Result res = h.get("/" + std::string(file.path));
    ASSERT_TRUE(res) << file.path;
    EXPECT_EQ(res->status, 200) << file.path;
    EXPECT_EQ(res->body, file.content) << file.path;
  }
  const bool has_index = std::any_of(web_assets().begin(), web_assets().end(),
                                     [](const EmbeddedFile& f) { return f.path == "index.html"; });
  const httplib::Result root = h.get("/");
  ASSERT_TRUE(root);
  EXPECT_EQ(root->status, has_index ? 200 : 404);
}

// ---------------------------------------------------------------- lifecycle

TEST(DashboardServer, PortInUseIsAnInputErrorNamingThePortOption) {
  ServerHarness first;
  FakeLiveControl fake;
  DashboardServerOptions options;
  options.port = first.server.port();
  DashboardServer second(fake, options);
  try {
    second.start();
    FAIL() << "a second server bound port " << options.port;
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "--port");
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  const httplib::Result res = first.get("/api/state");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << "the first server still answers";
}

TEST(DashboardServer, AddressNotOfThisMachineIsAnInputErrorNamingTheBindOption) {
  FakeLiveControl fake;
  DashboardServerOptions options;
  options.bind_address = "203.0.113.7";  // TEST-NET-3 (RFC 5737): never a local address
  DashboardServer server(fake, options);
  try {
    server.start();
    FAIL() << "bound " << options.bind_address;
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "--bind");
  }
}

TEST(DashboardServer, StopIsIdempotentAndClosesThePort) {
  FakeLiveControl fake;
  DashboardServer server(fake, DashboardServerOptions{});
  server.start();
  const int port = server.port();
  EXPECT_GT(port, 0);
  EXPECT_EQ(server.token().size(), 32U) << "no token given: a fresh one";
  server.stop();
  server.stop();
  httplib::Client client("127.0.0.1", port);
  client.set_connection_timeout(1, 0);
  EXPECT_FALSE(client.Get("/api/state")) << "still answering after stop()";
}

TEST(DashboardServer, StopRightAfterStartReturns) {
  FakeLiveControl fake;
  for (int i = 0; i < 20; ++i) {
    DashboardServer server(fake, DashboardServerOptions{});
    server.start();
    server.stop();
  }
  SUCCEED();
}

TEST(DashboardServer, TokensAre128RandomBitsInHex) {
  const std::string a = DashboardServer::make_token();
  const std::string b = DashboardServer::make_token();
  EXPECT_EQ(a.size(), 32U);
  EXPECT_EQ(a.find_first_not_of("0123456789abcdef"), std::string::npos) << a;
  EXPECT_NE(a, b);
}

TEST(DashboardServer, ConcurrentReadsAndWritesAreAllAnswered) {
  ServerHarness h;
  constexpr int kThreads = 4;
  constexpr int kRequestsPerThread = 25;
  std::vector<std::thread> threads;
  std::atomic<int> answered{0};
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&h, &answered, t] {
      httplib::Client client = h.client();
      client.set_keep_alive(true);
      const httplib::Headers headers{{"X-Gearshift-Token", kTestToken}};
      for (int i = 0; i < kRequestsPerThread; ++i) {
        const httplib::Result res =
            (t % 2 == 0) ? client.Get("/api/state")
                         : client.Post("/api/operator", headers,
                                       R"({"mode": "pointer", "target_m": [0.01, 0.02]})",
                                       "application/json");
        if (res && res->status == 200) {
          ++answered;
        }
      }
    });
  }
  for (std::thread& t : threads) {
    t.join();
  }
  EXPECT_EQ(answered.load(), kThreads * kRequestsPerThread);
  EXPECT_EQ(h.fake.call_count(), static_cast<std::size_t>(kThreads / 2 * kRequestsPerThread));
}

}  // namespace
}  // namespace gearshift::serve
