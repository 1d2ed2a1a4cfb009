// A control session that runs until it is stopped, on the wall clock, and
// takes commands while it runs: the engine behind `gearshift serve` and its
// dashboard (docs/dashboard.md).
//
// Threads. The control thread runs the closed loop of SimulationRig (device,
// renderer, stability, safety envelope) at absolute deadlines and, after each
// cycle, publishes a LiveFrame into a triple buffer and a trace point into a
// lock-free ring; it never waits for anyone. A pump thread drains the ring
// into the trace history. Every other method may be called from any number
// of other threads (the HTTP server's); they serialize among themselves on
// the non-real-time side only, and hand their changes to the control thread
// through the loop's requests and swaps (ControlLoop, real-time safe).
//
// LiveControl is the interface the dashboard server sees, so the server can be
// tested against a fake; LiveSession is the real one.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gearshift/calibration/calibration.hpp"
#include "gearshift/control/fault.hpp"
#include "gearshift/control/timing_stats.hpp"
#include "gearshift/core/vec.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/realtime/realtime_thread.hpp"
#include "gearshift/session/bus_device.hpp"

namespace gearshift::session {

// What the simulated operator's hand is doing.
enum class OperatorMode : std::uint8_t {
  Idle,      // hands off the knob (zero force)
  Pointer,   // a spring from the dashboard's pointer to the knob
  Maneuver,  // shifting along a compiled maneuver plan
};
const char* to_string(OperatorMode mode) noexcept;

// One snapshot of the running session, plain data (copied out of the control
// thread's triple buffer). Names are static strings.
struct LiveFrame {
  std::uint64_t tick{0};
  double time_s{0.0};
  const char* lifecycle{"unconfigured"};  // control::to_string(LifecycleState)
  const char* fault{"none"};              // control::to_string(FaultCause)
  Vec2 knob_position_m{};                 // measured {selection, engagement}
  Vec2 knob_velocity_m_s{};
  Vec2 rendered_force_n{};   // renderer output
  Vec2 commanded_force_n{};  // after stability and the envelope
  Vec2 operator_force_n{};   // the simulated hand's force on the knob
  double ramp_scale{0.0};    // soft start 0..1
  // The gearbox state machines (gearbox/state_machines.hpp).
  const char* gear{nullptr};  // engaged gear's name, null in neutral
  const char* selection_state{"free-in-lane"};
  const char* engagement_state{"neutral"};
  std::uint32_t gearbox_generation{0};  // +1 for every gearbox change taken
  // Cycle timing so far (wall clock).
  double last_tick_duration_s{0.0};
  double max_tick_duration_s{0.0};
  double last_wakeup_latency_s{0.0};
  double max_wakeup_latency_s{0.0};
  std::uint64_t overruns{0};
  std::uint64_t missed_deadlines{0};
  std::uint64_t telemetry_dropped{0};
  OperatorMode operator_mode{OperatorMode::Idle};
  Vec2 operator_target_m{};  // the pointer or plan set-point
};

// A point of the force and position traces (decimated from the 1 kHz loop).
struct TracePoint {
  std::uint64_t tick{0};
  double time_s{0.0};
  Vec2 knob_position_m{};
  Vec2 commanded_force_n{};
  Vec2 operator_force_n{};
};

// Fixed facts of the session, for the page's set-up.
struct LiveInfo {
  std::string device;
  std::string device_description;
  double control_rate_hz{0.0};
  double trace_interval_s{0.0};
  bool simulated{true};
  bool test_hooks{false};                      // POST /api/test/* allowed
  std::vector<std::string> gearboxes;          // shipped profile names
  std::vector<std::string> stability_methods;  // stability::method_names()
  std::array<double, 2> selection_range_m{};   // device workspace at the knob
  std::array<double, 2> engagement_range_m{};
};

// A recording of the session: every control cycle's telemetry, written to a
// CSV log (docs/telemetry.md) off the control thread. The pump thread that
// drains the loop's telemetry ring hands each sample to the recording's own
// ring and logger thread; the control thread does nothing it did not do
// before. The file is written as PATH.partial and renamed when the recording
// stops, so a log that exists is complete.
struct RecordingStatus {
  bool active{false};
  std::string path;          // the file being written, else the last one finished (empty: none)
  std::uint64_t rows{0};     // rows written so far, or in the finished file
  std::uint64_t dropped{0};  // samples the recording could not keep up with (0 expected)
  std::string error;         // why the last recording could not be written, empty if it was
  // The loop's tick counter of the first and the last cycle handed to the
  // recording: every cycle the loop ran in between is in the file when
  // rows == last_tick - first_tick + 1 (a missed deadline is no cycle).
  std::uint64_t first_tick{0};
  std::uint64_t last_tick{0};
};

// The result of a command: ok, or a one-line reason (bad value, refused in
// this state) that the server turns into a 400 / 409.
struct CommandResult {
  bool ok{true};
  bool conflict{false};  // valid, but refused in the current state (409)
  std::string error;
  static CommandResult success() { return {}; }
  static CommandResult invalid(std::string why) { return {false, false, std::move(why)}; }
  static CommandResult refused(std::string why) { return {false, true, std::move(why)}; }
};

class LiveControl {
 public:
  virtual ~LiveControl() = default;

  virtual LiveInfo info() const = 0;
  virtual LiveFrame latest() const = 0;
  // Trace points with tick > since_tick, oldest first, at most `max_points`
  // (the newest ones when more are available). The history keeps 10 s.
  virtual std::vector<TracePoint> trace_since(std::uint64_t since_tick,
                                              std::size_t max_points) const = 0;
  // The profile being rendered (shared: it stays valid while the caller
  // holds it, across gearbox changes).
  virtual std::shared_ptr<const gearbox::GearboxProfile> gearbox() const = 0;
  // The stability method spec in force (stability/method_factory.hpp).
  virtual std::string stability() const = 0;

  virtual CommandResult enable() = 0;
  virtual CommandResult disable() = 0;
  virtual CommandResult reset() = 0;
  // A shipped name, or the file name of a .toml in the session's gearbox
  // directory (LiveOptions::gearbox_dir; io/gearbox_choices.hpp), never any
  // other path; loaded, checked against the device and swapped in with the
  // loop's blend.
  virtual CommandResult set_gearbox(const std::string& name) = 0;
  // A method spec ("tdpa", "fixed:b=20", ...), for both knob axes.
  virtual CommandResult set_stability(const std::string& spec) = 0;
  // The pointer grabs the knob through a spring toward `target_m`
  // {selection, engagement}; nullopt lets go (Idle).
  virtual CommandResult set_pointer(std::optional<Vec2> target_m) = 0;
  // The simulated operator shifts into `gear` (a gear name of the profile,
  // or "N") from wherever the knob is.
  virtual CommandResult shift_to(const std::string& gear) = 0;
  // Test hook: latch a fault as if the device had reported it.
  virtual CommandResult inject_fault(control::FaultCause cause) = 0;
  // Starts recording into a new file of the session's record directory
  // (LiveOptions::record_dir), named for the time; refused while one runs.
  virtual CommandResult start_recording() = 0;
  // Stops the recording: the file is complete when this returns.
  virtual CommandResult stop_recording() = 0;
  virtual RecordingStatus recording() const = 0;
};

struct LiveOptions {
  // A preset name or TOML path (the built-in simulated lever), or
  // ethercat:IFNAME (drives on a bus, with `preset` for the lever's
  // geometry, transmission and limits); empty = the default preset.
  std::string device;
  std::string preset;  // with ethercat:IFNAME; empty = thesis-akd
  // Tests: opens the bus device instead of the EtherCAT backend.
  BusDeviceFactory open_device;
  // With a bus device: no fresh reading for longer than this latches
  // device_timeout (control::WatchdogConfig).
  double communication_timeout_s{0.010};
  std::string gearbox{"c635"};  // name or TOML path
  // The directory whose .toml files set_gearbox() may load by file name
  // (serve --gearbox-dir); empty: the shipped gearboxes only.
  std::string gearbox_dir;
  std::string stability{"tdpa"};
  std::string grip{"firm"};  // the operator's grip when it shifts
  std::uint64_t seed{1};
  std::optional<double> rate_hz;
  // SCHED_FIFO and mlockall when the process may (realtime/realtime_thread.hpp);
  // false: an ordinary thread.
  bool realtime{true};
  int realtime_priority{80};
  int realtime_cpu{-1};
  bool test_hooks{false};
  // This many overruns in a row latch OverrunBurst (control/drivers.hpp);
  // 0: never. Tests on a loaded machine without real-time scheduling turn it
  // off: an ordinary thread there misses whole bursts of deadlines.
  int max_consecutive_overruns{5};
  // A command held longer than this latches ControlStall (control/drivers.hpp);
  // 0: never (the same tests; session::check_stall_limit says what is valid).
  double stall_limit_s{0.010};
  // Enable the drives (soft start) as soon as the loop runs.
  bool enable_on_start{true};
  // A flag the control thread checks at the top of every cycle besides its
  // own (e.g. the process's Ctrl-C/SIGTERM flag, control/stop_signal.hpp):
  // set, the thread writes zero torque at once, disables the drives and ends
  // its run, without waiting for stop() or for any other thread. May be null.
  const std::atomic<bool>* stop_signal{nullptr};
  // Every fault latched while the session runs leaves a dump of its last
  // cycles here (io/fault_dump.hpp), written by the pump thread: the first
  // at this path, later ones numbered (FILE-2.csv, FILE-3.csv, ...). A
  // numbered file that exists already is skipped unless replace_fault_dumps.
  // The stop that ends the session (StopRequested) leaves none. Empty: none.
  // The device's calibration (SimulationOptions::calibration); null: none.
  std::shared_ptr<const calibration::Calibration> calibration;
  std::string calibration_path;
  std::string fault_dump_path;
  bool replace_fault_dumps{false};
  // Copied into each dump's header (e.g. "serve").
  std::string fault_dump_origin{"live session"};
  // Where start_recording() writes (gearshift-session-YYYYMMDD-HHMMSS.csv,
  // numbered when that exists; never a file that exists); empty: the
  // current directory. Checked to be a directory when the session is made.
  std::string record_dir;
  // The command that started the session, for the recordings' provenance
  // lines (docs/telemetry.md); empty: not written.
  std::string command_line;
};

// A fault dump the session wrote (or failed to write: `error` says why).
struct FaultDumpRecord {
  std::string path;
  control::FaultCause cause{control::FaultCause::None};
  std::string error;  // empty: written
};

class LiveSession final : public LiveControl {
 public:
  // Loads and checks everything (InputError naming the option); starts nothing.
  explicit LiveSession(const LiveOptions& options);
  LiveSession(const LiveSession&) = delete;
  LiveSession& operator=(const LiveSession&) = delete;
  ~LiveSession() override;  // stops and joins

  // Starts the control and pump threads.
  void start();
  // Zero torque, stops and joins the threads; idempotent.
  void stop();
  bool running() const noexcept;
  // After stop(): the cycle timing of the whole run, and its cycle count.
  control::CycleTimingSummary timing_summary() const;
  std::uint64_t ticks() const noexcept;
  // What the control thread obtained of its real-time settings (after start()
  // has returned and the thread has set itself up; complete after stop()).
  realtime::RealtimeReport realtime_report() const;
  // After stop(): when the control thread wrote the zero torque of the stop
  // that ended its run, on CLOCK_MONOTONIC (control::SteadyClock); 0 when
  // the run did not end on a stop request.
  std::int64_t stopped_at_ns() const noexcept;
  // The fault dumps written so far (any thread), in order.
  std::vector<FaultDumpRecord> fault_dumps() const;
  // Records into `path` (serve --log): before start() the recording begins
  // with the first cycle, and stop() ends it with the last (the zero torque
  // of the stop). InputError("--log", ...) if the file cannot be opened;
  // refused while another recording runs.
  CommandResult record_to(const std::string& path, const std::string& how = "serve --log");

  LiveInfo info() const override;
  LiveFrame latest() const override;
  std::vector<TracePoint> trace_since(std::uint64_t since_tick,
                                      std::size_t max_points) const override;
  std::shared_ptr<const gearbox::GearboxProfile> gearbox() const override;
  std::string stability() const override;
  CommandResult enable() override;
  CommandResult disable() override;
  CommandResult reset() override;
  CommandResult set_gearbox(const std::string& name) override;
  CommandResult set_stability(const std::string& spec) override;
  CommandResult set_pointer(std::optional<Vec2> target_m) override;
  CommandResult shift_to(const std::string& gear) override;
  CommandResult inject_fault(control::FaultCause cause) override;
  CommandResult start_recording() override;
  CommandResult stop_recording() override;
  RecordingStatus recording() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gearshift::session
