#include "gearshift/session/live_session.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <deque>
#include <filesystem>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>

#include <fmt/format.h>

#include "gearshift/control/clock.hpp"
#include "gearshift/control/control_loop.hpp"
#include "gearshift/control/drivers.hpp"
#include "gearshift/control/timing_stats.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/triple_buffer.hpp"
#include "gearshift/device/fault_injector.hpp"
#include "gearshift/gearbox/state_machines.hpp"
#include "gearshift/io/csv_logger.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/fault_dump.hpp"
#include "gearshift/io/gearbox_choices.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/realtime/realtime_thread.hpp"
#include "gearshift/render/gearbox_renderer.hpp"
#include "gearshift/session/device_session.hpp"
#include "gearshift/session/ethercat_bus_device.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "gearshift/sim/hand.hpp"
#include "gearshift/sim/maneuver.hpp"
#include "gearshift/sim/simulated_operator.hpp"
#include "gearshift/stability/method_factory.hpp"

namespace gearshift::session {

const char* to_string(OperatorMode mode) noexcept {
  switch (mode) {
    case OperatorMode::Idle:
      return "idle";
    case OperatorMode::Pointer:
      return "pointer";
    case OperatorMode::Maneuver:
      return "maneuver";
  }
  return "idle";
}

namespace {

// Trace points every 5 ms (200 Hz: smooth at the page's 30-60 Hz), 10 s kept.
constexpr double kTraceIntervalS = 0.005;
constexpr double kTraceHistoryS = 10.0;
// How often the pump thread drains the telemetry ring and takes back what
// the control thread retired. The ring holds 8 s at 1 kHz: 5 ms is far inside.
constexpr auto kPumpPeriod = std::chrono::milliseconds(5);
// A command waits this long for the loop to take an earlier swap (a renderer
// blend lasts 50 ms) before it is refused as a conflict.
constexpr auto kSwapWait = std::chrono::milliseconds(500);
// Gearbox changes kept addressable by generation (their gear names).
constexpr std::size_t kMaxGearboxChanges = 10000;
// Numbered fault dumps looked for past existing files before one is replaced.
constexpr std::size_t kMaxFaultDumpNumber = 10000;
// Numbered recording names tried in the record directory before giving up.
constexpr std::size_t kMaxRecordingNumber = 1000;

// How a profile is named in a recording's provenance (log_provenance): a
// shipped one by its name, a file by its absolute path.
std::string gearbox_source(const std::string& given, const std::string& directory) {
  const std::vector<std::string> shipped = io::embedded_gearbox_names();
  if (std::find(shipped.begin(), shipped.end(), given) != shipped.end()) {
    return given;
  }
  const std::filesystem::path path =
      directory.empty() ? std::filesystem::path(given) : std::filesystem::path(directory) / given;
  return std::filesystem::absolute(path).lexically_normal().string();
}

// The button's file name: the UTC time it started.
std::string recording_file_name(std::size_t n) {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::array<char, 32> stamp{};
  std::strftime(stamp.data(), stamp.size(), "%Y%m%d-%H%M%S", &utc);
  return n == 0 ? fmt::format("gearshift-session-{}.csv", stamp.data())
                : fmt::format("gearshift-session-{}-{}.csv", stamp.data(), n + 1);
}

// A recording in progress: its own ring (filled by the pump thread) and the
// logger thread that writes it.
struct ActiveRecording {
  std::string path;
  std::unique_ptr<control::TelemetryRing> ring;
  std::unique_ptr<io::CsvTelemetryLogger> logger;
  std::uint64_t dropped{0};  // pump thread, under recording_mutex
  std::uint64_t handed{0};   // likewise: samples handed to the ring
  std::uint64_t first_tick{0};
  std::uint64_t last_tick{0};
};

// The pointer's spring: a hand holding the knob while the mouse drags it.
// Assumptions: 5 N/mm pushes through c635's 80 N synchronizer with 16 mm of
// lag, and 150 N s/m keeps the knob under 1 m/s even at the grip's 150 N
// limit (a pointer jump must not reach the 3 m/s velocity watchdog); with the
// hand's 0.3 kg that is overdamped (critical: 2 sqrt(k m) = 77 N s/m).
sim::GripPreset pointer_grip() {
  sim::GripPreset grip;
  grip.name = "pointer";
  grip.description = "the dashboard's pointer through a spring";
  grip.mass_kg = 0.3;
  grip.stiffness_n_per_m = 5000.0;
  grip.damping_n_s_per_m = 150.0;
  grip.max_force_n = 150.0;
  return grip;
}

// What the operator does from a given moment: made on a command thread,
// handed to the physics (control thread), retired back. A shift carries its
// own plan, expectation and profile.
struct OperatorCommand {
  OperatorMode mode{OperatorMode::Idle};
  Vec2 target_m{};
  std::shared_ptr<const gearbox::GearboxProfile> profile;
  std::unique_ptr<sim::ForceExpectation> expectation;
  std::unique_ptr<sim::SimulatedOperator> shift;
  double start_time_s{std::numeric_limits<double>::quiet_NaN()};  // set by the physics
};

// The simulated operator of a live session: the knob load the plant asks at
// every physics sub-step (control thread). Commands arrive through a single
// pending slot and leave through a single retired slot, both exchanged
// atomically, so whoever holds a pointer owns it: the physics never frees
// and never waits; the command side frees what it took back.
class LiveOperator final : public sim::KnobLoad {
 public:
  LiveOperator() : pointer_hand_(pointer_grip()) {}
  LiveOperator(const LiveOperator&) = delete;
  LiveOperator& operator=(const LiveOperator&) = delete;
  ~LiveOperator() override {
    delete pending_.exchange(nullptr);
    delete retired_.exchange(nullptr);
    delete current_;
  }

  // Command side (serialized by the caller).
  void command(std::unique_ptr<OperatorCommand> next) {
    reclaim();
    // An earlier command the physics never took is dropped (the newest wins).
    delete pending_.exchange(next.release(), std::memory_order_acq_rel);
  }
  // Frees a command the physics has retired.
  void reclaim() { delete retired_.exchange(nullptr, std::memory_order_acq_rel); }

  // Physics side.
  Vec2 knob_force_n(const sim::KnobKinematics& knob) noexcept override {
    take_pending(knob.time_s);
    if (current_ == nullptr) {
      return {};
    }
    switch (current_->mode) {
      case OperatorMode::Idle:
        return {};
      case OperatorMode::Pointer:
        return pointer_hand_.force_n({current_->target_m, {}, {}}, knob.position_m,
                                     knob.velocity_m_s);
      case OperatorMode::Maneuver: {
        sim::KnobKinematics shifted = knob;
        shifted.time_s = knob.time_s - current_->start_time_s;
        const Vec2 force_n = current_->shift->knob_force_n(shifted);
        target_m_ = current_->shift->last_target().position_m;
        return force_n;
      }
    }
    return {};
  }
  double attached_mass_kg() const noexcept override {
    if (current_ == nullptr) {
      return 0.0;
    }
    switch (current_->mode) {
      case OperatorMode::Idle:
        return 0.0;
      case OperatorMode::Pointer:
        return pointer_hand_.grip().mass_kg;
      case OperatorMode::Maneuver:
        return current_->shift->attached_mass_kg();
    }
    return 0.0;
  }
  OperatorMode mode() const noexcept {
    return current_ != nullptr ? current_->mode : OperatorMode::Idle;
  }
  Vec2 target_m() const noexcept {
    if (current_ == nullptr) {
      return {};
    }
    return current_->mode == OperatorMode::Maneuver ? target_m_ : current_->target_m;
  }

 private:
  void take_pending(double time_s) noexcept {
    if (retired_.load(std::memory_order_acquire) != nullptr) {
      return;  // the last one has not been taken back: keep going, take it later
    }
    OperatorCommand* next = pending_.exchange(nullptr, std::memory_order_acq_rel);
    if (next == nullptr) {
      return;
    }
    next->start_time_s = time_s;
    OperatorCommand* previous = current_;
    current_ = next;
    if (previous != nullptr) {
      retired_.store(previous, std::memory_order_release);
    }
  }

  sim::Hand pointer_hand_;
  OperatorCommand* current_{nullptr};  // physics side only
  Vec2 target_m_{};
  std::atomic<OperatorCommand*> pending_{nullptr};
  std::atomic<OperatorCommand*> retired_{nullptr};
};

// What the control thread publishes after every cycle (plain data).
struct RtFrame {
  control::TelemetrySample sample{};
  gearbox::SelectionState selection{gearbox::SelectionState::FreeInLane};
  gearbox::EngagementState engagement{gearbox::EngagementState::Neutral};
  int engaged_gear{gearbox::kNoGear};
  std::uint32_t generation{0};
  std::int64_t last_tick_ns{0};
  std::int64_t max_tick_ns{0};
  std::int64_t last_wakeup_ns{0};
  std::int64_t max_wakeup_ns{0};
  std::uint64_t overruns{0};
  std::uint64_t missed_deadlines{0};
  std::uint64_t telemetry_dropped{0};
  OperatorMode operator_mode{OperatorMode::Idle};
  Vec2 operator_target_m{};
};

}  // namespace

struct LiveSession::Impl {
  // After every cycle, on the control thread: the plant's physics, then the
  // frame for the page. Nothing here allocates, locks or waits.
  class Hook final : public control::CycleHook {
   public:
    explicit Hook(Impl& impl) noexcept : impl_(impl) {}
    void after_cycle(std::uint64_t /*cycle*/, double /*time_s*/) noexcept override {
      Impl& s = impl_;
      if (s.rig) {
        s.rig->plant().advance(s.rig->period_s());
      }
      RtFrame frame{};
      frame.sample = s.loop().last_sample();
      const render::Renderer* renderer = &s.loop().renderer();
      if (renderer != current_renderer_) {
        if (current_renderer_ != nullptr) {
          ++generation_;
        }
        current_renderer_ = renderer;
      }
      // Every renderer of a live session is a GearboxRenderer (the rig's and
      // the ones set_gearbox swaps in).
      const auto* gearbox = static_cast<const render::GearboxRenderer*>(renderer);
      const gearbox::GearboxState& state = gearbox->state();
      frame.selection = state.selection;
      frame.engagement = state.engagement;
      frame.engaged_gear = state.engaged_gear;
      frame.generation = generation_;
      if (timing_ != nullptr) {
        frame.last_tick_ns = timing_->tick_duration.last_ns();
        frame.max_tick_ns = timing_->tick_duration.max_ns();
        frame.last_wakeup_ns = timing_->wakeup_latency.last_ns();
        frame.max_wakeup_ns = timing_->wakeup_latency.max_ns();
        frame.overruns = timing_->overruns;
        frame.missed_deadlines = timing_->missed_deadlines;
      }
      frame.telemetry_dropped = s.loop().counters().telemetry_dropped;
      frame.operator_mode = s.live_operator.mode();
      frame.operator_target_m = s.live_operator.target_m();
      s.frames.publish(frame);
    }
    void set_timing(const control::CycleTiming* timing) noexcept { timing_ = timing; }
    bool stop_requested() const noexcept override {
      const std::atomic<bool>* signal = impl_.options.stop_signal;
      return signal != nullptr && signal->load(std::memory_order_acquire);
    }

   private:
    Impl& impl_;
    const render::Renderer* current_renderer_{nullptr};
    std::uint32_t generation_{0};
    const control::CycleTiming* timing_{nullptr};
  };

  LiveOptions options;
  io::GearboxChoices gearbox_choices;  // what set_gearbox() may load
  sim::LeverModel model;
  double rate_hz{0.0};
  std::array<Vec2, 2> workspace{};
  realtime::RealtimeSettings realtime_settings{};

  // The profile of every gearbox generation (0: the one the rig started with),
  // under its own mutex so that reads never wait for a command.
  mutable std::mutex profiles_mutex;
  std::vector<std::shared_ptr<const gearbox::GearboxProfile>> profiles;
  std::vector<std::string> profile_sources;  // gearbox_source() of each generation
  // The simulated rig (plant, operator, control stack), or a bus device
  // with a fault injector in front of it and the control stack on that.
  std::unique_ptr<SimulationRig> rig;
  std::unique_ptr<BusDevice> bus;
  std::unique_ptr<device::FaultInjector> bus_injector;
  std::unique_ptr<ControlStack> stack;
  LiveOperator live_operator;

  control::ControlLoop& loop() const { return rig ? rig->loop() : stack->loop(); }
  control::TelemetryRing& telemetry() const { return rig ? rig->telemetry() : stack->telemetry(); }
  device::FaultInjector& injector() const { return rig ? rig->fault_injector() : *bus_injector; }
  const device::DeviceCapabilities& device_capabilities() const {
    return injector().capabilities();
  }
  mutable TripleBuffer<RtFrame> frames;  // reader side under frame_mutex
  Hook hook{*this};

  // Renderers and stability filters made by commands, until the loop retires them.
  std::vector<std::unique_ptr<render::GearboxRenderer>> renderers;
  std::vector<std::unique_ptr<stability::StabilityFilter>> filters;
  std::string stability_spec;

  // Non-real-time side: commands serialize on command_mutex, held only
  // briefly (a dashboard answers reads and disables on one thread, which
  // must never wait behind a swap); a gearbox or stability change holds
  // swap_mutex while it waits for the loop to take it, so changes come one
  // at a time; frame reads and the trace history have mutexes of their own.
  // The control thread takes none.
  mutable std::mutex command_mutex;
  std::mutex swap_mutex;
  mutable std::mutex frame_mutex;
  mutable RtFrame last_frame{};
  // The trace history: a ring of fixed size, oldest at trace_first (the pump
  // allocates nothing once running).
  mutable std::mutex trace_mutex;
  std::vector<TracePoint> trace;
  std::size_t trace_first{0};
  std::size_t trace_count{0};
  std::uint64_t trace_stride{5};
  // Gear names interned for the life of the session (LiveFrame::gear).
  mutable std::mutex names_mutex;
  mutable std::deque<std::string> gear_names;

  std::atomic<bool> stop_flag{false};
  std::atomic<bool> control_done{false};  // the control thread has written its last row
  std::atomic<bool> running{false};
  std::thread control_thread;
  std::thread pump_thread;
  control::RunStats stats{};
  control::CycleTimingSummary timing_summary{};
  mutable std::mutex realtime_mutex;  // realtime_report: written once by the control thread
  realtime::RealtimeReport realtime_report{};
  std::int64_t stopped_at_ns{0};  // written by the control thread before it ends
  // Fault dumps (pump thread); the latch count of the last fault handled.
  mutable std::mutex dumps_mutex;
  std::vector<FaultDumpRecord> dumps;
  std::uint32_t faults_handled{0};
  std::size_t dumps_attempted{0};  // numbered paths used or skipped
  // The recording, if one runs: filled by the pump thread, started and
  // stopped by commands; recording_mutex is taken after trace_mutex.
  // recording_command_mutex serializes the starts and stops (two at once
  // would pick the same file name) and is taken before recording_mutex.
  std::mutex recording_command_mutex;
  mutable std::mutex recording_mutex;
  std::unique_ptr<ActiveRecording> active_recording;
  RecordingStatus last_recording;

  const char* intern_gear_name(const std::string& name) const {
    const std::lock_guard<std::mutex> lock(names_mutex);
    for (const std::string& known : gear_names) {
      if (known == name) {
        return known.c_str();
      }
    }
    gear_names.push_back(name);
    return gear_names.back().c_str();
  }

  // Tries `hand_over` (a swap request to the loop) until the loop takes it
  // or kSwapWait has passed, taking back what the loop retires meanwhile;
  // swap_mutex held, command_mutex only around each take-back, so other
  // commands and reads go on while it waits.
  template <typename HandOver>
  bool wait_to_hand_over(HandOver&& hand_over) {
    const auto deadline = std::chrono::steady_clock::now() + kSwapWait;
    while (!hand_over()) {
      {
        const std::lock_guard<std::mutex> lock(command_mutex);
        reclaim_locked();
      }
      if (std::chrono::steady_clock::now() > deadline) {
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return true;
  }

  // Takes back what the loop has retired; command_mutex held.
  void reclaim_locked() {
    if (render::Renderer* retired = loop().take_retired_renderer()) {
      std::erase_if(renderers, [&](const auto& owned) { return owned.get() == retired; });
    }
    if (stability::StabilityFilter* retired = loop().take_retired_stability()) {
      std::erase_if(filters, [&](const auto& owned) { return owned.get() == retired; });
    }
    live_operator.reclaim();
  }

  RtFrame newest_frame() const {
    const std::lock_guard<std::mutex> lock(frame_mutex);
    frames.take(last_frame);
    return last_frame;
  }

  // Runs until the control thread has ended (not merely been asked to), so
  // that its last rows (the zero torque of the stop) reach the trace, and
  // every fault it latched reaches a dump.
  void pump() {
    control::TelemetryRing& ring = telemetry();
    while (!control_done.load(std::memory_order_acquire)) {
      drain(ring);
      {
        const std::lock_guard<std::mutex> lock(command_mutex);
        reclaim_locked();
      }
      dump_new_fault();
      std::this_thread::sleep_for(kPumpPeriod);
    }
    drain(ring);
    dump_new_fault();
  }

  // The dump of a fault latched since the last one handled, once the loop
  // has frozen its history (the cycle after the latch at the latest).
  void dump_new_fault() {
    const control::ControlLoop& loop = this->loop();
    const std::uint32_t latched = loop.faults_latched();
    if (latched == faults_handled || options.fault_dump_path.empty()) {
      return;
    }
    const control::FaultCause cause = loop.fault();
    if (cause == control::FaultCause::None || cause == control::FaultCause::StopRequested) {
      // Reset before the pump saw it (its history is gone), or the stop
      // that ends the session: nothing to dump.
      faults_handled = latched;
      return;
    }
    const std::vector<control::TelemetrySample> history = loop.fault_history();
    if (history.empty()) {
      return;  // not frozen yet, or a reset is on its way: look again
    }
    faults_handled = latched;
    FaultDumpRecord record;
    record.cause = cause;
    const std::shared_ptr<const gearbox::GearboxProfile> profile = current_profile();
    try {
      record.path = next_fault_dump_path();
      io::DumpMetadata metadata{{"origin", options.fault_dump_origin},
                                {"device", device_capabilities().name},
                                {"gearbox", profile ? profile->name : std::string("none")},
                                {"seed", std::to_string(options.seed)},
                                {"control_rate_hz", std::to_string(rate_hz)}};
      // The device's own words (an AKD fault number and text), asked now.
      const std::string detail = injector().describe_fault();
      if (!detail.empty()) {
        metadata.emplace_back("fault_detail", detail);
      }
      io::write_fault_dump(record.path, cause, history, metadata);
    } catch (const std::exception& error) {
      record.error = error.what();
    }
    const std::lock_guard<std::mutex> lock(dumps_mutex);
    dumps.push_back(std::move(record));
  }

  // The n-th dump's path (0: the one given; n >= 1: FILE-(n+1).EXT).
  std::string fault_dump_path_for(std::size_t n) const {
    const std::string& path = options.fault_dump_path;
    if (n == 0 || path.empty()) {
      return path;
    }
    const std::filesystem::path given(path);
    std::filesystem::path numbered = given;
    numbered.replace_filename(given.stem().string() + "-" + std::to_string(n + 1) +
                              given.extension().string());
    return numbered.string();
  }

  // The first dump goes to the path given; each later one to the next
  // numbered path that is free (or any, with replace_fault_dumps).
  std::string next_fault_dump_path() {
    std::size_t n = dumps_attempted++;
    if (n == 0) {
      return fault_dump_path_for(0);
    }
    std::string path = fault_dump_path_for(n);
    std::error_code ignored;
    while (!options.replace_fault_dumps && std::filesystem::exists(path, ignored) &&
           n < kMaxFaultDumpNumber) {
      n = dumps_attempted++;
      path = fault_dump_path_for(n);
    }
    return path;
  }

  std::shared_ptr<const gearbox::GearboxProfile> current_profile() const {
    const std::uint32_t generation = newest_frame().generation;
    const std::lock_guard<std::mutex> lock(profiles_mutex);
    return profiles[std::min<std::size_t>(generation, profiles.size() - 1)];
  }

  void drain(control::TelemetryRing& ring) {
    control::TelemetrySample sample{};
    const std::lock_guard<std::mutex> lock(trace_mutex);
    const std::lock_guard<std::mutex> recording_lock(recording_mutex);
    ActiveRecording* recording = active_recording.get();
    while (ring.try_pop(sample)) {
      if (recording != nullptr) {
        if (recording->handed++ == 0) {
          recording->first_tick = sample.tick;
        }
        recording->last_tick = sample.tick;
        if (!recording->ring->try_push(sample)) {
          ++recording->dropped;  // its logger fell behind by a whole ring
        }
      }
      if (sample.tick % trace_stride != 0) {
        continue;
      }
      const TracePoint point{sample.tick, sample.time_s, sample.knob_position_m,
                             sample.commanded_force_n, sample.sensor_force_n};
      if (trace_count < trace.size()) {
        trace[(trace_first + trace_count) % trace.size()] = point;
        ++trace_count;
      } else {
        trace[trace_first] = point;
        trace_first = (trace_first + 1) % trace.size();
      }
    }
  }

  const TracePoint& trace_at(std::size_t i) const {
    return trace[(trace_first + i) % trace.size()];
  }

  // The provenance of a recording (docs/telemetry.md): the session's
  // device, the gearbox rendered when it starts, the stability method in
  // force, the rate and the clock, and how the recording was started.
  io::LogMetadata recording_provenance(const std::string& how) const {
    SimulationOptions described;
    described.command_line = options.command_line;
    {
      const std::lock_guard<std::mutex> lock(command_mutex);
      described.stability = stability_spec;
    }
    described.ripple_compensation =
        resolve_ripple_mode("auto", options.calibration.get(), true, rig != nullptr);
    described.calibration_path = options.calibration_path;
    described.realtime = true;  // the wall clock
    std::shared_ptr<const gearbox::GearboxProfile> profile;
    {
      const std::uint32_t generation = newest_frame().generation;
      const std::lock_guard<std::mutex> lock(profiles_mutex);
      const std::size_t g = std::min<std::size_t>(generation, profiles.size() - 1);
      profile = profiles[g];
      described.gearbox = profile_sources[g];
    }
    // log_provenance tells a file from a shipped name by the origin the
    // loader gave the profile: a file's is the path it was read from, and
    // gearbox_source() made every file's source its absolute path.
    gearbox::GearboxProfile named = *profile;
    if (std::filesystem::path(described.gearbox).is_absolute()) {
      named.origin = described.gearbox;
    }
    io::LogMetadata lines = log_provenance(described, model, rate_hz, &named, nullptr);
    lines.emplace_back("session", rig ? "live: gearshift serve on the simulated lever"
                                      : "live: gearshift serve on a bus");
    lines.emplace_back("recording", how);
    if (rig) {
      lines.emplace_back("grip", options.grip);
      lines.emplace_back("seed", std::to_string(options.seed));
    }
    return lines;
  }

  // Opens the recording's file and starts its logger; the pump hands it
  // every sample from the next drain on. InputError("--log", ...) when the
  // file cannot be opened.
  // Caller holds recording_command_mutex.
  CommandResult begin_recording_locked(const std::string& path, const std::string& how) {
    {
      const std::lock_guard<std::mutex> lock(recording_mutex);
      if (active_recording) {
        return CommandResult::refused("a recording is already running into " +
                                      active_recording->path);
      }
    }
    auto recording = std::make_unique<ActiveRecording>();
    recording->path = path;
    recording->ring = std::make_unique<control::TelemetryRing>();
    recording->logger =
        std::make_unique<io::CsvTelemetryLogger>(path, *recording->ring, recording_provenance(how));
    const std::lock_guard<std::mutex> lock(recording_mutex);
    active_recording = std::move(recording);
    last_recording = RecordingStatus{true, path, 0, 0, {}, 0, 0};
    return CommandResult::success();
  }

  // Ends the recording after what the pump has handed it: drained,
  // flushed and renamed. False when none runs.
  bool end_recording() {
    const std::lock_guard<std::mutex> command_lock(recording_command_mutex);
    std::unique_ptr<ActiveRecording> done;
    {
      const std::lock_guard<std::mutex> lock(recording_mutex);
      done = std::move(active_recording);
    }
    if (!done) {
      return false;
    }
    const bool written = done->logger->stop();
    const std::lock_guard<std::mutex> lock(recording_mutex);
    last_recording =
        RecordingStatus{false,
                        done->path,
                        done->logger->samples_written(),
                        done->dropped,
                        written ? std::string() : "could not write '" + done->path + "'",
                        done->first_tick,
                        done->last_tick};
    return true;
  }

  void run_control() {
    if (options.realtime) {
      realtime::RealtimeReport report = realtime::make_current_thread_realtime(realtime_settings);
      const std::lock_guard<std::mutex> lock(realtime_mutex);
      realtime_report = std::move(report);
    }
    control::SteadyClock clock;
    control::DriverSettings settings{};
    settings.max_consecutive_overruns = options.max_consecutive_overruns;
    settings.stall_limit_s = options.stall_limit_s;
    control::WallClockDriver driver(loop(), clock, &hook, settings);
    hook.set_timing(&driver.timing());
    if (options.enable_on_start) {
      loop().enable(0.0);
    }
    stats = driver.run(std::numeric_limits<std::uint64_t>::max(), &stop_flag);
    // The driver wrote zero torque as it saw the stop; now the drives go
    // off, from the thread that ticks (on a bus: on the wire at once).
    loop().disable();
    if (bus) {
      bus->device().exchange();
    }
    stopped_at_ns = stats.stopped_at_ns;
    timing_summary = stats.timing;
    control_done.store(true, std::memory_order_release);
  }
};

LiveSession::LiveSession(const LiveOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.options = options;
  const std::optional<std::string> interface = ethercat_interface(options.device);
  const bool on_bus = interface.has_value() || options.open_device;
  if (on_bus) {
    s.model = io::load_device_preset(
        options.preset.empty() ? std::string(kDefaultBusPreset) : options.preset, "--preset");
  } else {
    s.model = io::load_device_preset(options.device.empty() ? std::string(io::kDefaultDevicePreset)
                                                            : options.device);
  }
  s.rate_hz = resolve_control_rate(s.model, options.rate_hz);
  check_stall_limit(options.stall_limit_s, s.rate_hz);
  s.workspace = knob_workspace(s.model);
  s.realtime_settings.priority = options.realtime_priority;
  s.realtime_settings.cpu = options.realtime_cpu;
  if (options.realtime) {
    realtime::validate(s.realtime_settings);
  }
  sim::grip_preset(options.grip);  // InputError("--grip") when unknown
  // InputError("--gearbox-dir") when it is not a directory.
  s.gearbox_choices = io::GearboxChoices(options.gearbox_dir);
  if (options.gearbox.empty()) {
    throw InputError("--gearbox", "expected a gearbox name or profile file");
  }
  auto profile = std::make_shared<gearbox::GearboxProfile>(
      io::load_gearbox_profile(options.gearbox, "--gearbox"));
  check_gearbox_fits_device(*profile, s.model);
  s.profiles.push_back(profile);
  s.profile_sources.push_back(gearbox_source(options.gearbox, ""));
  if (!options.record_dir.empty()) {
    std::error_code ignored;
    if (!std::filesystem::is_directory(options.record_dir, ignored)) {
      throw InputError("--record-dir", "'" + options.record_dir + "' is not a directory");
    }
  }

  SimulationOptions rig_options{};
  rig_options.device = options.device;
  rig_options.grip = options.grip;
  rig_options.seed = options.seed;
  rig_options.stability = options.stability;  // InputError("--method") when bad
  rig_options.calibration = options.calibration;
  rig_options.calibration_path = options.calibration_path;
  rig_options.gearbox = options.gearbox;
  if (on_bus) {
    // A person (or a rig) holds the knob; the preset's map is the only
    // ripple compensation a bus device has (identification needs the plant).
    rig_options.ripple_compensation =
        resolve_ripple_mode("auto", options.calibration.get(), true, /*simulated=*/false);
    stability::parse_method_spec(options.stability, "--method");
    check_communication_timeout(options.communication_timeout_s, s.rate_hz);
    rig_options.communication_timeout_s = options.communication_timeout_s;
    const BusDeviceSettings bus_settings{s.rate_hz, options.communication_timeout_s};
    s.bus = options.open_device ? options.open_device(s.model, bus_settings)
                                : open_ethercat_bus_device(*interface, s.model, bus_settings);
    s.bus_injector = std::make_unique<device::FaultInjector>(s.bus->device());
    s.stack = std::make_unique<ControlStack>(*s.bus_injector, s.model, rig_options, s.rate_hz,
                                             profile.get());
  } else {
    // The rig's own operator is compiled but never attached: the live one is.
    rig_options.maneuver = {"hold:1"};
    s.rig = std::make_unique<SimulationRig>(s.model, rig_options, s.rate_hz, profile.get());
    s.rig->plant().attach_load(&s.live_operator);
  }
  s.stability_spec = options.stability;
  s.trace_stride = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::llround(kTraceIntervalS * s.rate_hz)));
  s.trace.resize(static_cast<std::size_t>(
      std::llround(kTraceHistoryS * s.rate_hz / static_cast<double>(s.trace_stride))));
  if (!s.loop().configure()) {
    throw InputError("--device", "the control loop's configuration is not valid");
  }
}

LiveSession::~LiveSession() { stop(); }

void LiveSession::start() {
  Impl& s = *impl_;
  if (s.running.exchange(true)) {
    return;
  }
  s.stop_flag.store(false);
  s.control_done.store(false);
  if (s.bus) {
    s.bus->start_control();  // the control thread's ticks run the bus cycle from now on
  }
  s.control_thread = std::thread([&s] { s.run_control(); });
  s.pump_thread = std::thread([&s] { s.pump(); });
}

void LiveSession::stop() {
  Impl& s = *impl_;
  if (!s.running.exchange(false)) {
    return;
  }
  s.stop_flag.store(true, std::memory_order_release);
  if (s.control_thread.joinable()) {
    s.control_thread.join();
  }
  if (s.pump_thread.joinable()) {
    s.pump_thread.join();
  }
  // The pump drained the last rows (the stop's zero torque) into it.
  s.end_recording();
  if (s.bus) {
    // The drives are disabled and the zero is on the wire (run_control):
    // the device's own cycle keeps the bus alive, then the drives go to
    // their disabled state and the bus to PREOP.
    s.bus->stop_control();
    try {
      s.bus->shutdown();
    } catch (const std::exception& error) {
      std::fprintf(stderr, "gearshift: warning: bus shutdown: %s\n", error.what());
    }
  }
  const std::lock_guard<std::mutex> lock(s.command_mutex);
  s.reclaim_locked();
}

bool LiveSession::running() const noexcept { return impl_->running.load(); }

control::CycleTimingSummary LiveSession::timing_summary() const { return impl_->timing_summary; }

std::uint64_t LiveSession::ticks() const noexcept { return impl_->stats.cycles; }

std::int64_t LiveSession::stopped_at_ns() const noexcept { return impl_->stopped_at_ns; }

std::vector<FaultDumpRecord> LiveSession::fault_dumps() const {
  const std::lock_guard<std::mutex> lock(impl_->dumps_mutex);
  return impl_->dumps;
}

realtime::RealtimeReport LiveSession::realtime_report() const {
  const std::lock_guard<std::mutex> lock(impl_->realtime_mutex);
  return impl_->realtime_report;
}

LiveInfo LiveSession::info() const {
  const Impl& s = *impl_;
  LiveInfo info;
  info.device = s.device_capabilities().name;
  info.device_description = s.device_capabilities().description;
  info.control_rate_hz = s.rate_hz;
  info.trace_interval_s = static_cast<double>(s.trace_stride) / s.rate_hz;
  info.simulated = s.rig != nullptr;
  info.test_hooks = s.options.test_hooks;
  info.gearboxes = io::embedded_gearbox_names();
  info.stability_methods = stability::method_names();
  info.selection_range_m = {s.workspace[0].x, s.workspace[0].y};
  info.engagement_range_m = {s.workspace[1].x, s.workspace[1].y};
  return info;
}

LiveFrame LiveSession::latest() const {
  const Impl& s = *impl_;
  const RtFrame rt = s.newest_frame();
  LiveFrame frame;
  frame.tick = rt.sample.tick;
  frame.time_s = rt.sample.time_s;
  frame.lifecycle = control::to_string(s.loop().state());
  frame.fault = control::to_string(s.loop().fault());
  frame.knob_position_m = rt.sample.knob_position_m;
  frame.knob_velocity_m_s = rt.sample.knob_velocity_m_s;
  frame.rendered_force_n = rt.sample.rendered_force_n;
  frame.commanded_force_n = rt.sample.commanded_force_n;
  frame.operator_force_n = rt.sample.sensor_force_n;
  frame.ramp_scale = rt.sample.ramp_scale;
  frame.selection_state = gearbox::to_string(rt.selection);
  frame.engagement_state = gearbox::to_string(rt.engagement);
  frame.gearbox_generation = rt.generation;
  std::shared_ptr<const gearbox::GearboxProfile> profile;
  {
    const std::lock_guard<std::mutex> lock(s.profiles_mutex);
    if (rt.generation < s.profiles.size()) {
      profile = s.profiles[rt.generation];
    }
  }
  if (profile && rt.engaged_gear >= 0 &&
      static_cast<std::size_t>(rt.engaged_gear) < profile->gears.size()) {
    frame.gear = s.intern_gear_name(profile->gears[static_cast<std::size_t>(rt.engaged_gear)].name);
  }
  frame.last_tick_duration_s = static_cast<double>(rt.last_tick_ns) * 1e-9;
  frame.max_tick_duration_s = static_cast<double>(rt.max_tick_ns) * 1e-9;
  frame.last_wakeup_latency_s = static_cast<double>(rt.last_wakeup_ns) * 1e-9;
  frame.max_wakeup_latency_s = static_cast<double>(rt.max_wakeup_ns) * 1e-9;
  frame.overruns = rt.overruns;
  frame.missed_deadlines = rt.missed_deadlines;
  frame.telemetry_dropped = rt.telemetry_dropped;
  frame.operator_mode = rt.operator_mode;
  frame.operator_target_m = rt.operator_target_m;
  return frame;
}

std::vector<TracePoint> LiveSession::trace_since(std::uint64_t since_tick,
                                                 std::size_t max_points) const {
  const Impl& s = *impl_;
  const std::lock_guard<std::mutex> lock(s.trace_mutex);
  // Ticks grow along the ring: binary search for the first one after since_tick.
  std::size_t low = 0;
  std::size_t high = s.trace_count;
  while (low < high) {
    const std::size_t mid = low + (high - low) / 2;
    if (s.trace_at(mid).tick <= since_tick) {
      low = mid + 1;
    } else {
      high = mid;
    }
  }
  const std::size_t available = s.trace_count - low;
  const std::size_t first = available > max_points ? s.trace_count - max_points : low;
  std::vector<TracePoint> out;
  out.reserve(s.trace_count - first);
  for (std::size_t i = first; i < s.trace_count; ++i) {
    out.push_back(s.trace_at(i));
  }
  return out;
}

std::shared_ptr<const gearbox::GearboxProfile> LiveSession::gearbox() const {
  return impl_->current_profile();
}

std::string LiveSession::stability() const {
  const std::lock_guard<std::mutex> lock(impl_->command_mutex);
  return impl_->stability_spec;
}

CommandResult LiveSession::enable() {
  Impl& s = *impl_;
  if (s.loop().state() == control::LifecycleState::Fault) {
    return CommandResult::refused("a fault is latched (" +
                                  std::string(control::to_string(s.loop().fault())) +
                                  "): reset first");
  }
  s.loop().request_enable();
  return CommandResult::success();
}

CommandResult LiveSession::disable() {
  impl_->loop().request_disable();
  return CommandResult::success();
}

CommandResult LiveSession::reset() {
  Impl& s = *impl_;
  if (s.loop().state() != control::LifecycleState::Fault) {
    return CommandResult::refused("no fault is latched");
  }
  // The bus must be healthy again before the loop re-enables from it.
  s.injector().clear();
  if (s.bus && s.bus->bus_faulted()) {
    try {
      s.bus->recover();
    } catch (const std::exception& error) {
      return CommandResult::refused(std::string("the bus could not be recovered: ") + error.what());
    }
  }
  s.loop().request_reset();
  return CommandResult::success();
}

CommandResult LiveSession::set_gearbox(const std::string& name) {
  Impl& s = *impl_;
  std::shared_ptr<gearbox::GearboxProfile> profile;
  try {
    profile = std::make_shared<gearbox::GearboxProfile>(s.gearbox_choices.load(name));
    check_gearbox_fits_device(*profile, s.model);
  } catch (const InputError& error) {
    return CommandResult::invalid(error.what());
  }
  const std::lock_guard<std::mutex> swap_lock(s.swap_mutex);
  auto renderer = std::make_unique<render::GearboxRenderer>(*profile);
  // Start the new state machines where the knob is (ControlLoop swap rule).
  renderer->reset(s.newest_frame().sample.knob_position_m);
  // The profile is addressable by its generation before the loop can take it.
  {
    const std::lock_guard<std::mutex> profiles_lock(s.profiles_mutex);
    if (s.profiles.size() >= kMaxGearboxChanges) {
      return CommandResult::refused("too many gearbox changes in one session");
    }
    s.profiles.push_back(profile);
    s.profile_sources.push_back(gearbox_source(name, s.options.gearbox_dir));
  }
  if (!s.wait_to_hand_over([&] { return s.loop().request_renderer_swap(renderer.get()); })) {
    const std::lock_guard<std::mutex> profiles_lock(s.profiles_mutex);
    s.profiles.pop_back();
    s.profile_sources.pop_back();
    return CommandResult::refused("an earlier gearbox change is still blending in");
  }
  const std::lock_guard<std::mutex> lock(s.command_mutex);
  s.renderers.push_back(std::move(renderer));
  return CommandResult::success();
}

CommandResult LiveSession::set_stability(const std::string& spec) {
  Impl& s = *impl_;
  std::unique_ptr<stability::StabilityFilter> filter;
  try {
    const stability::MethodSpec method = stability::parse_method_spec(spec, "stability");
    const std::array<stability::AxisContext, 2> contexts =
        stability_axis_contexts(s.device_capabilities(), s.rate_hz);
    filter = stability::make_stability_filter(method, method, contexts[0], contexts[1]);
  } catch (const InputError& error) {
    return CommandResult::invalid(error.what());
  }
  const std::lock_guard<std::mutex> swap_lock(s.swap_mutex);
  if (!s.wait_to_hand_over([&] { return s.loop().request_stability_swap(filter.get()); })) {
    return CommandResult::refused("an earlier stability change is still pending");
  }
  const std::lock_guard<std::mutex> lock(s.command_mutex);
  s.filters.push_back(std::move(filter));
  s.stability_spec = spec;
  return CommandResult::success();
}

CommandResult LiveSession::set_pointer(std::optional<Vec2> target_m) {
  Impl& s = *impl_;
  if (s.bus) {
    return CommandResult::refused("the knob of " + s.device_capabilities().name +
                                  " is in a person's hand: no simulated hand to move it");
  }
  auto command = std::make_unique<OperatorCommand>();
  if (target_m) {
    if (!std::isfinite(target_m->x) || !std::isfinite(target_m->y)) {
      return CommandResult::invalid("target_m: expected two finite numbers");
    }
    command->mode = OperatorMode::Pointer;
    command->target_m = {std::clamp(target_m->x, s.workspace[0].x, s.workspace[0].y),
                         std::clamp(target_m->y, s.workspace[1].x, s.workspace[1].y)};
  }
  const std::lock_guard<std::mutex> lock(s.command_mutex);
  s.live_operator.command(std::move(command));
  return CommandResult::success();
}

CommandResult LiveSession::shift_to(const std::string& gear) {
  Impl& s = *impl_;
  const std::shared_ptr<const gearbox::GearboxProfile> profile = gearbox();
  if (gear != "N" && profile->find_gear(gear) == nullptr) {
    std::string names;
    for (const gearbox::GearProfile& g : profile->gears) {
      names += (names.empty() ? "" : ", ") + g.name;
    }
    return CommandResult::invalid("gear: '" + gear + "' is not a gear of " + profile->name +
                                  " (expected N, " + names + ")");
  }
  if (s.bus) {
    return CommandResult::refused("the knob of " + s.device_capabilities().name +
                                  " is in a person's hand: no simulated hand to shift it");
  }
  if (s.loop().state() == control::LifecycleState::Fault) {
    return CommandResult::refused("a fault is latched: reset first");
  }
  auto command = std::make_unique<OperatorCommand>();
  command->mode = OperatorMode::Maneuver;
  command->profile = profile;
  command->expectation = make_gearbox_expectation(*profile, false);
  try {
    sim::ManeuverPlan plan =
        sim::ManeuverPlan::compile({"sequence:" + gear}, shift_pattern_from(*profile),
                                   s.newest_frame().sample.knob_position_m);
    command->shift = std::make_unique<sim::SimulatedOperator>(
        sim::grip_preset(s.options.grip), std::move(plan), command->expectation.get());
  } catch (const InputError& error) {
    return CommandResult::invalid(error.what());
  }
  const std::lock_guard<std::mutex> lock(s.command_mutex);
  s.live_operator.command(std::move(command));
  return CommandResult::success();
}

CommandResult LiveSession::inject_fault(control::FaultCause cause) {
  Impl& s = *impl_;
  if (!s.options.test_hooks) {
    return CommandResult::refused("test hooks are off (serve --test-hooks)");
  }
  if (cause == control::FaultCause::None) {
    return CommandResult::invalid("cause: expected a fault cause, not none");
  }
  // Device-level causes go in where the device would raise them (between
  // the plant and the loop), so the loop's own watchdog names them; the rest
  // are latched as the loop would.
  constexpr int kUntilReset = 1 << 30;  // reset() clears the injector
  device::FaultInjector& injector = s.injector();
  switch (cause) {
    case control::FaultCause::DriveFault:
      injector.inject(device::Injection::DriveFault, kUntilReset);
      break;
    case control::FaultCause::DeviceTimeout:
      injector.inject(device::Injection::Timeout, kUntilReset);
      break;
    case control::FaultCause::StaleData:
      injector.inject(device::Injection::Stale, kUntilReset);
      break;
    case control::FaultCause::DeviceReadFailed:
      injector.inject(device::Injection::CommunicationError, kUntilReset);
      break;
    case control::FaultCause::EncoderSpike:
      injector.inject(device::Injection::EncoderSpike, 1, 0.15);
      break;
    default:
      s.loop().request_trip(cause);
      break;
  }
  return CommandResult::success();
}

CommandResult LiveSession::record_to(const std::string& path, const std::string& how) {
  const std::lock_guard<std::mutex> lock(impl_->recording_command_mutex);
  return impl_->begin_recording_locked(path, how);
}

CommandResult LiveSession::start_recording() {
  Impl& s = *impl_;
  // Checked under the lock: stop() clears `running` before it ends the
  // recording under the same lock, so none can start after that.
  const std::lock_guard<std::mutex> lock(s.recording_command_mutex);
  if (!s.running.load()) {
    return CommandResult::refused("the session is not running");
  }
  const std::filesystem::path directory = s.options.record_dir.empty()
                                              ? std::filesystem::path(".")
                                              : std::filesystem::path(s.options.record_dir);
  for (std::size_t n = 0; n < kMaxRecordingNumber; ++n) {
    const std::filesystem::path path = directory / recording_file_name(n);
    std::error_code ignored;
    if (std::filesystem::exists(path, ignored) ||
        std::filesystem::exists(path.string() + ".partial", ignored)) {
      continue;  // never a file that exists
    }
    try {
      return s.begin_recording_locked(path.string(), "the dashboard's record button");
    } catch (const InputError& error) {
      return CommandResult::invalid(error.what());
    }
  }
  return CommandResult::refused("no free recording name left in " + directory.string());
}

CommandResult LiveSession::stop_recording() {
  if (!impl_->end_recording()) {
    return CommandResult::refused("no recording is running");
  }
  return CommandResult::success();
}

RecordingStatus LiveSession::recording() const {
  const Impl& s = *impl_;
  const std::lock_guard<std::mutex> lock(s.recording_mutex);
  if (s.active_recording) {
    const ActiveRecording& r = *s.active_recording;
    return RecordingStatus{true,         r.path,     r.logger->samples_written(), r.dropped, {},
                           r.first_tick, r.last_tick};
  }
  return s.last_recording;
}

}  // namespace gearshift::session
