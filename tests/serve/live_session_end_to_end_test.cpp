// The dashboard server in front of a real LiveSession (the simulated lever
// with the c635 gearbox, an ordinary control thread): what the page does
// reaches the control loop and comes back in /api/state.
#include <chrono>
#include <functional>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fake_live_control.hpp"
#include "serve/dashboard_server.hpp"
#include "serve/httplib_abi.hpp"
#include "session/live_session.hpp"

namespace gearshift::serve {
namespace {

using nlohmann::json;

constexpr auto kPollTimeout = std::chrono::seconds(10);

struct LiveHarness {
  explicit LiveHarness(const session::LiveOptions& options)
      : live(options), server(live, server_options()) {
    live.start();
    server.start();
  }

  static DashboardServerOptions server_options() {
    DashboardServerOptions options;
    options.token = testing::kTestToken;
    options.test_hooks = true;
    return options;
  }

  httplib::Client client() const {
    httplib::Client c("127.0.0.1", server.port());
    c.set_connection_timeout(5, 0);
    c.set_read_timeout(10, 0);
    c.set_tcp_nodelay(true);
    return c;
  }

  httplib::Result post(const std::string& path, const std::string& body) const {
    const httplib::Headers headers{{"X-Gearshift-Token", testing::kTestToken}};
    return client().Post(path, headers, body, "application/json");
  }

  json state() const {
    const httplib::Result res = client().Get("/api/state");
    if (!res || res->status != 200) {
      return {};
    }
    return json::parse(res->body, nullptr, false);
  }

  // Polls /api/state (every 20 ms) until `done` holds for it or the time is
  // up; returns the last state seen.
  json poll_state(const std::function<bool(const json&)>& done) const {
    const auto give_up = std::chrono::steady_clock::now() + kPollTimeout;
    json last;
    while (std::chrono::steady_clock::now() < give_up) {
      last = state();
      if (last.is_object() && done(last)) {
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return last;
  }

  session::LiveSession live;
  DashboardServer server;
};

session::LiveOptions c635_without_realtime() {
  session::LiveOptions options;
  options.gearbox = "c635";
  options.realtime = false;
  // Sanitizer builds on a loaded 2-core runner miss deadline bursts on an
  // ordinary thread: no overrun_burst latch in these tests.
  options.max_consecutive_overruns = 0;
  options.stall_limit_s = 0.0;
  options.test_hooks = true;
  return options;
}

TEST(DashboardEndToEnd, ShiftRequestedOverHttpEngagesTheGearOfTheRealSession) {
  LiveHarness h(c635_without_realtime());
  const json running =
      h.poll_state([](const json& s) { return s["tick"].get<std::uint64_t>() > 0; });
  ASSERT_GT(running.value("tick", std::uint64_t{0}), 0U) << running.dump();

  const httplib::Result res = h.post("/api/operator", R"({"mode": "shift", "gear": "1"})");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;

  const json engaged = h.poll_state([](const json& s) { return s["gear"] == "1"; });
  EXPECT_EQ(engaged["gear"], "1") << engaged.dump();
  EXPECT_EQ(engaged["fault"], "none") << engaged.dump();

  // The trace the page draws has followed the knob there.
  const httplib::Result trace = h.client().Get("/api/trace?since=0&max=50");
  ASSERT_TRUE(trace);
  ASSERT_EQ(trace->status, 200);
  const json points = json::parse(trace->body)["points"];
  EXPECT_FALSE(points.empty());
  EXPECT_LE(points.size(), 50U);
}

TEST(DashboardEndToEnd, InjectedFaultRefusesShiftsUntilResetOverHttp) {
  LiveHarness h(c635_without_realtime());
  (void)h.poll_state([](const json& s) { return s["tick"].get<std::uint64_t>() > 0; });

  const httplib::Result inject = h.post("/api/test/fault", R"({"cause": "drive_fault"})");
  ASSERT_TRUE(inject);
  ASSERT_EQ(inject->status, 200) << inject->body;
  const json faulted = h.poll_state([](const json& s) { return s["fault"] == "drive_fault"; });
  ASSERT_EQ(faulted["fault"], "drive_fault") << faulted.dump();

  const httplib::Result shift = h.post("/api/operator", R"({"mode": "shift", "gear": "2"})");
  ASSERT_TRUE(shift);
  EXPECT_EQ(shift->status, 409) << "refused while the fault is latched: " << shift->body;

  const httplib::Result reset = h.post("/api/reset", "");
  ASSERT_TRUE(reset);
  EXPECT_EQ(reset->status, 200) << reset->body;
  const json cleared = h.poll_state([](const json& s) { return s["fault"] == "none"; });
  EXPECT_EQ(cleared["fault"], "none") << cleared.dump();
}

}  // namespace
}  // namespace gearshift::serve
