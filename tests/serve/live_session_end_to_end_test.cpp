// The dashboard server in front of a real LiveSession (the simulated lever
// with the c635 gearbox, an ordinary control thread): what the page does
// reaches the control loop and comes back in /api/state.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/stat.h>
#include <unistd.h>

#include "fake_live_control.hpp"
#include "gearshift/io/embedded_presets.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/serve/dashboard_server.hpp"
#include "gearshift/session/live_session.hpp"
#include "serve/httplib_abi.hpp"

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
    httplib::Client c = client();
    c.set_read_timeout(3, 0);
    return c.Post(path, headers, body, "application/json");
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

std::string shipped_text(std::string_view name) {
  for (const io::EmbeddedPreset& preset : io::embedded_gearboxes()) {
    if (preset.name == name) {
      return std::string(preset.toml);
    }
  }
  return {};
}

// A gearbox directory (choices/) with a profile, a FIFO and symlinks that
// lead out, beside a valid profile outside it (outside/secret.toml).
struct GearboxDirectory {
  GearboxDirectory() {
    namespace fs = std::filesystem;
    root = fs::temp_directory_path() / ("gearshift-serve-dir-" + std::to_string(::getpid()));
    fs::remove_all(root);
    fs::create_directories(root / "choices");
    fs::create_directories(root / "outside");
    std::ofstream(root / "choices" / "good.toml") << shipped_text("c514");
    std::ofstream(root / "outside" / "secret.toml") << shipped_text("c510");
    ::mkfifo((root / "choices" / "pipe.toml").c_str(), 0600);
    fs::create_symlink(root / "outside" / "secret.toml", root / "choices" / "out.toml");
    fs::create_symlink(root / "outside" / "nonesuch.toml", root / "choices" / "nowhere.toml");
  }
  ~GearboxDirectory() {
    // Should a server have opened the FIFO after all, a writer lets it go.
    const int writer = ::open(fifo().c_str(), O_WRONLY | O_NONBLOCK);
    if (writer >= 0) {
      ::close(writer);
    }
    std::filesystem::remove_all(root);
  }
  GearboxDirectory(const GearboxDirectory&) = delete;
  GearboxDirectory& operator=(const GearboxDirectory&) = delete;

  std::string dir() const { return (root / "choices").string(); }
  std::string fifo() const { return (root / "choices" / "pipe.toml").string(); }
  std::string secret() const { return (root / "outside" / "secret.toml").string(); }

  std::filesystem::path root;
};

TEST(DashboardEndToEnd, GearboxChangesTakeShippedNamesAndFilesOfTheGearboxDirectoryOnly) {
  const GearboxDirectory files;
  session::LiveOptions options = c635_without_realtime();
  options.gearbox_dir = files.dir();
  LiveHarness h(options);
  (void)h.poll_state([](const json& s) { return s["tick"].get<std::uint64_t>() > 0; });

  // What each refusal says, with the name asked for taken out: it must not
  // tell whether anything outside the directory exists.
  const auto refusal = [&](const std::string& name) {
    const auto started = std::chrono::steady_clock::now();
    const httplib::Result res = h.post("/api/gearbox", json({{"gearbox", name}}).dump());
    if (!res) {
      ADD_FAILURE() << name << ": no answer within 3 s (" << httplib::to_string(res.error()) << ")";
      return std::string();
    }
    EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(2)) << name;
    EXPECT_EQ(res->status, 400) << name << ": " << res->body;
    const json body = json::parse(res->body, nullptr, false);
    std::string error = body.value("error", std::string());
    EXPECT_FALSE(error.empty()) << res->body;
    EXPECT_EQ(error.find('\n'), std::string::npos) << error;
    for (std::size_t at = error.find(name); at != std::string::npos; at = error.find(name)) {
      error.erase(at, name.size());
    }
    EXPECT_EQ(error.find(files.root.string()), std::string::npos) << name << ": " << error;
    EXPECT_EQ(error.find("secret"), std::string::npos) << name << ": " << error;
    EXPECT_EQ(error.find("nonesuch"), std::string::npos) << name << ": " << error;
    return error;
  };
  for (const std::string& name :
       {std::string("../outside/secret.toml"), files.secret(), std::string("sub/good.toml"),
        std::string("..%2Foutside%2Fsecret.toml"), std::string("nonesuch.toml")}) {
    (void)refusal(name);
  }
  const std::string fifo = refusal("pipe.toml");
  EXPECT_NE(fifo.find("not a regular file"), std::string::npos) << fifo;
  EXPECT_EQ(refusal("out.toml"), refusal("nowhere.toml"))
      << "a symlink out is refused alike whether its target exists or not";
  EXPECT_EQ(h.state()["gearbox_generation"], 0) << "nothing was swapped in";

  const httplib::Result good = h.post("/api/gearbox", R"({"gearbox": "good.toml"})");
  ASSERT_TRUE(good);
  ASSERT_EQ(good->status, 200) << good->body;
  const json swapped = h.poll_state([](const json& s) { return s["gearbox_generation"] == 1; });
  EXPECT_EQ(swapped["gearbox"], io::load_gearbox_profile("c514").name) << swapped.dump();
}

TEST(DashboardEndToEnd, WithoutAGearboxDirectoryNoFileIsLoaded) {
  const GearboxDirectory files;
  LiveHarness h(c635_without_realtime());
  for (const std::string& name : {std::string("good.toml"), files.dir() + "/good.toml"}) {
    const httplib::Result res = h.post("/api/gearbox", json({{"gearbox", name}}).dump());
    ASSERT_TRUE(res) << name;
    EXPECT_EQ(res->status, 400) << name << ": " << res->body;
  }
  const httplib::Result shipped = h.post("/api/gearbox", R"({"gearbox": "c514"})");
  ASSERT_TRUE(shipped);
  EXPECT_EQ(shipped->status, 200) << shipped->body;
}

}  // namespace
}  // namespace gearshift::serve
