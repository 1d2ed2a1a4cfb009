// A LiveControl that records every command it is given (thread-safe: the
// server calls it from its event thread and its worker) and answers reads from fixed,
// recognisable data; plus a harness that runs a DashboardServer over it on a
// free loopback port, and an HTTP client for it.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "gearshift/control/fault.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/serve/dashboard_server.hpp"
#include "gearshift/session/live_session.hpp"
#include "serve/httplib_abi.hpp"

namespace gearshift::serve::testing {

// One command as the fake received it.
struct RecordedCall {
  std::string method;  // "enable", "set_gearbox", ...
  std::string text;    // gearbox, spec or gear
  std::optional<Vec2> target_m;
  control::FaultCause cause{control::FaultCause::None};
};

class FakeLiveControl final : public session::LiveControl {
 public:
  static constexpr std::array<double, 2> kSelectionRangeM{-0.05, 0.05};
  static constexpr std::array<double, 2> kEngagementRangeM{-0.07, 0.07};

  FakeLiveControl()
      : profile_(
            std::make_shared<const gearbox::GearboxProfile>(io::load_gearbox_profile("c635"))) {
    frame_.tick = 123456;
    frame_.time_s = 123.456;
    frame_.lifecycle = "running";
    frame_.fault = "none";
    frame_.knob_position_m = {0.011, -0.022};
    frame_.knob_velocity_m_s = {0.1, -0.2};
    frame_.rendered_force_n = {1.5, -2.5};
    frame_.commanded_force_n = {1.25, -2.25};
    frame_.operator_force_n = {-3.0, 4.0};
    frame_.ramp_scale = 0.75;
    frame_.gear = "3";
    frame_.selection_state = "in_gate";
    frame_.engagement_state = "engaged";
    frame_.gearbox_generation = 7;
    frame_.last_tick_duration_s = 12e-6;
    frame_.max_tick_duration_s = 80e-6;
    frame_.last_wakeup_latency_s = 5e-6;
    frame_.max_wakeup_latency_s = 40e-6;
    frame_.overruns = 2;
    frame_.missed_deadlines = 1;
    frame_.telemetry_dropped = 3;
    frame_.operator_mode = session::OperatorMode::Pointer;
    frame_.operator_target_m = {0.004, 0.03};
    for (std::uint64_t i = 1; i <= 50; ++i) {
      session::TracePoint p;
      p.tick = i * 10;
      p.time_s = static_cast<double>(i) * 0.01;
      p.knob_position_m = {static_cast<double>(i) * 1e-3, -static_cast<double>(i) * 1e-3};
      p.commanded_force_n = {static_cast<double>(i), 2.0 * static_cast<double>(i)};
      p.operator_force_n = {-static_cast<double>(i), 0.5};
      trace_.push_back(p);
    }
  }

  // ---- reads
  session::LiveInfo info() const override {
    session::LiveInfo info;
    info.device = "fake-device";
    info.device_description = "a fake for the server's tests";
    info.control_rate_hz = 1000.0;
    info.trace_interval_s = 0.01;
    info.simulated = true;
    info.test_hooks = true;
    info.gearboxes = {"c510", "c514", "c635"};
    info.stability_methods = {"none", "fixed", "tdpa"};
    info.selection_range_m = kSelectionRangeM;
    info.engagement_range_m = kEngagementRangeM;
    return info;
  }
  session::LiveFrame latest() const override {
    if (throw_on_read_) {
      throw std::runtime_error("the fake was told to fail");
    }
    return frame_;
  }
  std::vector<session::TracePoint> trace_since(std::uint64_t since_tick,
                                               std::size_t max_points) const override {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      last_trace_query_ = {since_tick, max_points};
    }
    std::vector<session::TracePoint> out;
    for (const session::TracePoint& p : trace_) {
      if (p.tick > since_tick) {
        out.push_back(p);
      }
    }
    if (out.size() > max_points) {
      out.erase(out.begin(), out.end() - static_cast<std::ptrdiff_t>(max_points));
    }
    return out;
  }
  std::shared_ptr<const gearbox::GearboxProfile> gearbox() const override { return profile_; }
  std::string stability() const override { return "tdpa:amax=200"; }

  // ---- commands
  session::CommandResult enable() override { return record({"enable", {}, {}, {}}); }
  session::CommandResult disable() override { return record({"disable", {}, {}, {}}); }
  session::CommandResult reset() override { return record({"reset", {}, {}, {}}); }
  session::CommandResult set_gearbox(const std::string& name) override {
    return record({"set_gearbox", name, {}, {}});
  }
  session::CommandResult set_stability(const std::string& spec) override {
    return record({"set_stability", spec, {}, {}});
  }
  session::CommandResult set_pointer(std::optional<Vec2> target_m) override {
    return record({"set_pointer", {}, target_m, {}});
  }
  session::CommandResult shift_to(const std::string& gear) override {
    return record({"shift_to", gear, {}, {}});
  }
  session::CommandResult inject_fault(control::FaultCause cause) override {
    return record({"inject_fault", {}, {}, cause});
  }
  session::CommandResult start_recording() override {
    return record({"start_recording", {}, {}, {}});
  }
  session::CommandResult stop_recording() override {
    return record({"stop_recording", {}, {}, {}});
  }
  session::RecordingStatus recording() const override {
    return {true, "/some/where/gearshift-session-20261224-093000.csv", 1234, 0, {}, 100, 1333};
  }

  // ---- for the tests
  std::vector<RecordedCall> calls() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return calls_;
  }
  std::size_t call_count() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return calls_.size();
  }
  void clear_calls() {
    const std::lock_guard<std::mutex> lock(mutex_);
    calls_.clear();
  }
  // What every command answers from now on.
  void answer_with(session::CommandResult result) {
    const std::lock_guard<std::mutex> lock(mutex_);
    answer_ = std::move(result);
  }
  void throw_on_read(bool on) { throw_on_read_ = on; }
  std::pair<std::uint64_t, std::size_t> last_trace_query() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return last_trace_query_;
  }
  const session::LiveFrame& frame() const { return frame_; }
  const std::vector<session::TracePoint>& trace() const { return trace_; }
  const gearbox::GearboxProfile& profile() const { return *profile_; }

 private:
  session::CommandResult record(RecordedCall call) {
    const std::lock_guard<std::mutex> lock(mutex_);
    calls_.push_back(std::move(call));
    return answer_;
  }

  mutable std::mutex mutex_;
  std::vector<RecordedCall> calls_;
  session::CommandResult answer_{session::CommandResult::success()};
  mutable std::pair<std::uint64_t, std::size_t> last_trace_query_{0, 0};
  std::atomic<bool> throw_on_read_{false};
  session::LiveFrame frame_;
  std::vector<session::TracePoint> trace_;
  std::shared_ptr<const gearbox::GearboxProfile> profile_;
};

inline constexpr const char* kTestToken = "0123456789abcdef0123456789abcdef";

// A DashboardServer over a FakeLiveControl on 127.0.0.1, any free port.
struct ServerHarness {
  explicit ServerHarness(bool test_hooks = true, const std::vector<EmbeddedFile>* assets = nullptr)
      : server(fake, make_options(test_hooks, assets)) {
    server.start();
  }

  static DashboardServerOptions make_options(bool test_hooks,
                                             const std::vector<EmbeddedFile>* assets) {
    DashboardServerOptions options;
    options.token = kTestToken;
    options.test_hooks = test_hooks;
    options.assets = assets;
    return options;
  }

  httplib::Client client() const {
    httplib::Client c("127.0.0.1", server.port());
    c.set_connection_timeout(5, 0);
    c.set_read_timeout(10, 0);
    // Without it, Nagle's algorithm holds the body back behind the headers
    // until the server's delayed ACK (40 ms a request on Linux).
    c.set_tcp_nodelay(true);
    return c;
  }

  httplib::Result post(const std::string& path, const std::string& body,
                       std::optional<std::string> token = std::string(kTestToken)) const {
    httplib::Client c = client();
    httplib::Headers headers;
    if (token) {
      headers.emplace("X-Gearshift-Token", *token);
    }
    return c.Post(path.c_str(), headers, body, "application/json");
  }

  httplib::Result get(const std::string& path) const {
    httplib::Client c = client();
    return c.Get(path.c_str());
  }

  // The Host header a client of this server sends ("127.0.0.1:PORT").
  std::string host() const { return "127.0.0.1:" + std::to_string(server.port()); }

  FakeLiveControl fake;
  DashboardServer server;
};

}  // namespace gearshift::serve::testing
