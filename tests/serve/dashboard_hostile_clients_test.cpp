// The dashboard's server against clients that do not play along: slow ones
// that trickle a request a byte at a time, stalled ones, more connections
// than it keeps, requests whose head is ambiguous (a NUL in the token, two
// Content-Lengths, a key twice in the body), and requests that name another
// host or come from another site's page (DNS rebinding). Disabling must
// always get through, stop() must return at once, and nothing ambiguous or
// misdirected may reach the session.
#include <chrono>
#include <future>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fake_live_control.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/serve/dashboard_server.hpp"
#include "raw_client.hpp"

namespace gearshift::serve {
namespace {

using nlohmann::json;
using std::chrono::milliseconds;
using testing::FakeLiveControl;
using testing::kTestToken;
using testing::raw_exchange;
using testing::ServerHarness;
using testing::SlowClients;
using Clock = std::chrono::steady_clock;

// Generous for a loaded 2-core machine under a sanitizer; the server that
// held a worker per connection never answered at all.
constexpr auto kAnswerBound = std::chrono::seconds(2);

// The status of a raw HTTP answer ("HTTP/1.1 421 ..." -> 421; 0: none).
int status_of(const std::string& answer) {
  constexpr std::string_view kPrefix = "HTTP/1.1 ";
  if (answer.rfind(kPrefix, 0) != 0 || answer.size() < kPrefix.size() + 3) {
    return 0;
  }
  return std::stoi(answer.substr(kPrefix.size(), 3));
}

// The answer is a one-line JSON error.
void expect_one_line_error(const std::string& answer, const std::string& what) {
  const std::size_t body_at = answer.find("\r\n\r\n");
  ASSERT_NE(body_at, std::string::npos) << what << ": " << answer;
  const json body = json::parse(answer.substr(body_at + 4), nullptr, false);
  ASSERT_TRUE(body.is_object()) << what << ": " << answer;
  EXPECT_EQ(body.value("ok", true), false) << what;
  ASSERT_TRUE(body.contains("error") && body["error"].is_string()) << what;
  EXPECT_EQ(body["error"].get<std::string>().find('\n'), std::string::npos) << what;
}

std::string request(const std::string& method, const std::string& path, const std::string& host,
                    const std::string& extra_headers = "", const std::string& body = "") {
  return method + " " + path + " HTTP/1.1\r\nHost: " + host + "\r\n" + extra_headers +
         "Content-Length: " + std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n" + body;
}

std::string token_header() { return "X-Gearshift-Token: " + std::string(kTestToken) + "\r\n"; }

// ---------------------------------------------------------------- slow clients

TEST(DashboardServer, DisableGetsThroughWhileSixtyFourClientsTrickleTheirRequests) {
  ServerHarness h;
  SlowClients crowd(h.server.port(), 64, milliseconds(300));
  ASSERT_EQ(crowd.connected(), 64U);
  std::this_thread::sleep_for(milliseconds(400));  // all taken in, all mid-request

  httplib::Client client = h.client();
  client.set_connection_timeout(2, 0);
  client.set_read_timeout(2, 0);
  client.set_write_timeout(2, 0);
  const httplib::Headers headers{{"X-Gearshift-Token", kTestToken}};
  const auto started = Clock::now();
  const httplib::Result res = client.Post("/api/disable", headers, "{}", "application/json");
  const auto took = Clock::now() - started;
  ASSERT_TRUE(res) << "POST /api/disable got no answer within 2 s behind 64 slow clients ("
                   << httplib::to_string(res.error()) << ")";
  EXPECT_EQ(res->status, 200) << res->body;
  EXPECT_LT(took, kAnswerBound);
  ASSERT_EQ(h.fake.call_count(), 1U);
  EXPECT_EQ(h.fake.calls().front().method, "disable");

  const httplib::Result page = h.get("/api/state");
  ASSERT_TRUE(page) << "the page's reads get through as well";
  EXPECT_EQ(page->status, 200);
}

TEST(DashboardServer, StopReturnsAtOnceWhileEightClientsStallMidRequest) {
  FakeLiveControl fake;
  DashboardServer server(fake, ServerHarness::make_options(true, nullptr));
  server.start();
  std::optional<SlowClients> trickling(std::in_place, server.port(), 4, milliseconds(500));
  std::optional<SlowClients> silent(std::in_place, server.port(), 4, milliseconds(0));
  ASSERT_EQ(trickling->connected() + silent->connected(), 8U);
  std::this_thread::sleep_for(milliseconds(300));

  auto stopped = std::async(std::launch::async, [&server] {
    const auto started = Clock::now();
    server.stop();
    return Clock::now() - started;
  });
  const bool returned = stopped.wait_for(std::chrono::seconds(3)) == std::future_status::ready;
  if (!returned) {
    trickling.reset();  // let a server that waits for its clients finish
    silent.reset();
  }
  ASSERT_TRUE(returned) << "stop() had not returned after 3 s with 8 stalled clients";
  const auto took = stopped.get();
  EXPECT_LT(took, std::chrono::seconds(1));
  RecordProperty("stop_ms",
                 static_cast<int>(std::chrono::duration_cast<milliseconds>(took).count()));
  for (const SlowClients* crowd : {&*trickling, &*silent}) {
    for (const int sock : crowd->sockets()) {
      EXPECT_TRUE(testing::closed_by_server(sock, milliseconds(1000)))
          << "a stalled client's connection is closed by stop()";
    }
  }
}

TEST(DashboardServer, DisableGetsThroughWhenEveryConnectionIsTakenBySilentClients) {
  FakeLiveControl fake;
  DashboardServerOptions options = ServerHarness::make_options(true, nullptr);
  options.max_connections = 16;
  DashboardServer server(fake, options);
  server.start();
  SlowClients silent(server.port(), 16, milliseconds(0));
  ASSERT_EQ(silent.connected(), 16U);
  std::this_thread::sleep_for(milliseconds(200));

  const auto started = Clock::now();
  const std::string answer = raw_exchange(
      server.port(), request("POST", "/api/disable", "127.0.0.1:" + std::to_string(server.port()),
                             token_header(), "{}"));
  EXPECT_EQ(status_of(answer), 200) << answer;
  EXPECT_LT(Clock::now() - started, kAnswerBound);
  ASSERT_EQ(fake.call_count(), 1U);
  EXPECT_TRUE(testing::closed_by_server(silent.sockets().front(), milliseconds(1000)))
      << "the connection that waited longest made room";
}

// ---------------------------------------------------------------- ambiguous heads and bodies

TEST(DashboardServer, ANulInTheTokenHeaderIsRefusedAndChangesNothing) {
  ServerHarness h;
  for (const std::string& after : {std::string(1, '\0'), std::string("\0junk", 5),
                                   std::string("\0", 1) + std::string(kTestToken)}) {
    const std::string answer = raw_exchange(
        h.server.port(), request("POST", "/api/disable", h.host(),
                                 "X-Gearshift-Token: " + std::string(kTestToken) + after + "\r\n"));
    EXPECT_EQ(status_of(answer), 400) << answer;
    expect_one_line_error(answer, "NUL in the token");
  }
  EXPECT_EQ(h.fake.call_count(), 0U);
}

TEST(DashboardServer, TwoDifferentContentLengthsAreRefusedAndChangeNothing) {
  ServerHarness h;
  const std::string body = R"({"gearbox": "c514"})";
  const std::string host = "Host: " + h.host() + "\r\n" + token_header();
  for (const std::string& lengths :
       {"Content-Length: 2\r\nContent-Length: " + std::to_string(body.size()) + "\r\n",
        "Content-Length: " + std::to_string(body.size()) + "\r\nContent-Length: 2\r\n",
        "Content-Length: " + std::to_string(body.size()) + ", 2\r\n",
        std::string("Content-Length: +19\r\n")}) {
    const std::string answer =
        raw_exchange(h.server.port(), "POST /api/gearbox HTTP/1.1\r\n" + host + lengths +
                                          "Connection: close\r\n\r\n" + body);
    EXPECT_EQ(status_of(answer), 400) << lengths << answer;
    expect_one_line_error(answer, lengths);
  }
  EXPECT_EQ(h.fake.call_count(), 0U);
  // The same length twice is one length.
  const std::string same = "Content-Length: " + std::to_string(body.size()) + "\r\n";
  const std::string answer =
      raw_exchange(h.server.port(), "POST /api/gearbox HTTP/1.1\r\n" + host + same + same +
                                        "Connection: close\r\n\r\n" + body);
  EXPECT_EQ(status_of(answer), 200) << answer;
}

TEST(DashboardServer, AKeyTwiceInTheBodyIsRefusedNamingItAndChangesNothing) {
  ServerHarness h;
  const httplib::Result res = h.post("/api/gearbox", R"({"gearbox": "c514", "gearbox": "c635"})");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 400) << res->body;
  EXPECT_NE(res->body.find("'gearbox'"), std::string::npos) << res->body;
  const httplib::Result shift =
      h.post("/api/operator", R"({"mode": "shift", "gear": "1", "gear": "R"})");
  ASSERT_TRUE(shift);
  EXPECT_EQ(shift->status, 400) << shift->body;
  EXPECT_EQ(h.fake.call_count(), 0U);
}

// ---------------------------------------------------------------- Host and Origin

TEST(DashboardServer, RequestsNamingAnotherHostAreMisdirectedOnEveryPathAndChangeNothing) {
  ServerHarness h;
  const std::string port = std::to_string(h.server.port());
  const std::string other_port = std::to_string(h.server.port() == 65535 ? 1 : h.server.port() + 1);
  for (const std::string& host :
       {"evil.example:" + port, std::string("evil.example"), "127.0.0.1:" + other_port,
        std::string("127.0.0.1"), "127.0.0.2:" + port, "[::1]:" + port, "127.0.0.1.evil:" + port,
        std::string("")}) {
    for (const auto& [method, path] :
         std::vector<std::pair<std::string, std::string>>{{"GET", "/"},
                                                          {"GET", "/api/state"},
                                                          {"GET", "/api/gearbox"},
                                                          {"POST", "/api/disable"},
                                                          {"GET", "/nonesuch"}}) {
      const std::string answer =
          raw_exchange(h.server.port(), request(method, path, host, token_header()));
      EXPECT_EQ(status_of(answer), 421) << method << " " << path << " Host: " << host << "\n"
                                        << answer;
      expect_one_line_error(answer, "Host " + host);
    }
  }
  const std::string no_host = raw_exchange(h.server.port(), "GET /api/state HTTP/1.0\r\n\r\n");
  EXPECT_EQ(status_of(no_host), 421) << no_host;
  EXPECT_EQ(h.fake.call_count(), 0U);

  for (const std::string& host : {h.host(), "localhost:" + port, "LocalHost:" + port}) {
    EXPECT_EQ(status_of(raw_exchange(h.server.port(), request("GET", "/api/state", host))), 200)
        << host;
  }
}

TEST(DashboardServer, RequestsFromAnotherSitesPageAreForbiddenOnEveryPathAndChangeNothing) {
  ServerHarness h;
  const std::string port = std::to_string(h.server.port());
  for (const std::string& origin :
       {std::string("http://evil.example"), "http://evil.example:" + port, std::string("null"),
        "https://127.0.0.1:" + port, "http://127.0.0.1:" + port + "/", "http://127.0.0.2:" + port,
        std::string("127.0.0.1:") + port}) {
    for (const auto& [method, path] : std::vector<std::pair<std::string, std::string>>{
             {"GET", "/"}, {"GET", "/api/state"}, {"POST", "/api/disable"}}) {
      const std::string answer = raw_exchange(
          h.server.port(),
          request(method, path, h.host(), "Origin: " + origin + "\r\n" + token_header()));
      EXPECT_EQ(status_of(answer), 403) << method << " " << path << " Origin: " << origin << "\n"
                                        << answer;
      expect_one_line_error(answer, "Origin " + origin);
    }
  }
  EXPECT_EQ(h.fake.call_count(), 0U);
  // What a browser sends from the page itself.
  for (const std::string& origin : {"http://" + h.host(), "http://localhost:" + port}) {
    const std::string answer =
        raw_exchange(h.server.port(), request("POST", "/api/disable", h.host(),
                                              "Origin: " + origin + "\r\n" + token_header(), "{}"));
    EXPECT_EQ(status_of(answer), 200) << origin << "\n" << answer;
  }
  EXPECT_EQ(h.fake.call_count(), 2U);
}

TEST(DashboardServer, AllowedHostsAreAnsweredOnTheirPorts) {
  FakeLiveControl fake;
  DashboardServerOptions options = ServerHarness::make_options(true, nullptr);
  options.allowed_hosts = {"Gearshift.local", "tunnel.example:9000"};
  DashboardServer server(fake, options);
  server.start();
  const std::string port = std::to_string(server.port());
  const auto status = [&server](const std::string& host, const std::string& headers = "") {
    return status_of(raw_exchange(server.port(), request("GET", "/api/state", host, headers)));
  };
  EXPECT_EQ(status("gearshift.local:" + port), 200);
  EXPECT_EQ(status("tunnel.example:9000"), 200);
  EXPECT_EQ(status("tunnel.example:9000", "Origin: http://tunnel.example:9000\r\n"), 200);
  EXPECT_EQ(status("tunnel.example:" + port), 421) << "that name only on its own port";
  EXPECT_EQ(status("other.local:" + port), 421);
}

TEST(DashboardServer, AnAllowedHostThatIsNoHostNameIsAnInputErrorNamingItsOption) {
  FakeLiveControl fake;
  for (const std::string bad : {"two words", "host:0", "host:99999", "http://host", "", "a/b"}) {
    DashboardServerOptions options = ServerHarness::make_options(true, nullptr);
    options.allowed_hosts = {bad};
    DashboardServer server(fake, options);
    try {
      server.start();
      ADD_FAILURE() << "'" << bad << "' was taken";
    } catch (const InputError& e) {
      EXPECT_EQ(e.where(), "--allow-host") << bad;
    }
  }
}

}  // namespace
}  // namespace gearshift::serve
