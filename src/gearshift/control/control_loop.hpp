// The control cycle: read -> estimate -> render -> stability -> safety envelope
// -> write, then one telemetry sample into the SPSC ring. The same object is
// driven by simulated time or by the wall clock (control/drivers.hpp). Nothing
// in tick() allocates, locks, logs, throws or waits (tests/control/
// control_loop_alloc_test.cpp counts allocations).
//
// Lifecycle (ros2_control, CiA 402; docs/safety.md): Unconfigured ->
// configure() -> Inactive -> enable() -> Active; any fault -> Fault, which
// only an explicit reset() leaves. Torque commands are dead (zero is written)
// unless Active. A fault writes zero torque first, then latches its cause and
// freezes the last kFaultHistoryCycles cycles for the dump.
//
// Threads: tick() runs on the control thread. The request_*() methods, the
// swaps and the state/fault/history accessors may be called from any other
// (one) thread; they never block the tick, which takes them at the next cycle
// boundary. The direct enable()/disable()/reset()/trip() are for the thread
// that ticks (or before/after the ticking thread runs).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "gearshift/control/fault.hpp"
#include "gearshift/control/ripple_compensation.hpp"
#include "gearshift/control/safety_envelope.hpp"
#include "gearshift/control/telemetry.hpp"
#include "gearshift/core/triple_buffer.hpp"
#include "gearshift/device/device.hpp"
#include "gearshift/estimation/velocity_estimator.hpp"
#include "gearshift/kinematics/spherical_lever.hpp"
#include "gearshift/render/renderer.hpp"
#include "gearshift/stability/stability_filter.hpp"

namespace gearshift::control {

// Sized for the largest command delay a device may report (sim/lever_model.hpp).
inline constexpr std::size_t kCommandHistorySlots = 18;
// Cycles of state and command kept for the fault dump (0.5 s at 1 kHz).
inline constexpr std::size_t kFaultHistoryCycles = 512;

enum class LifecycleState : std::uint8_t { Unconfigured, Inactive, Active, Fault };
const char* to_string(LifecycleState state) noexcept;

struct GravityCompensation {
  bool enabled{false};
  double lever_mass_kg{0.0};
  double com_distance_m{0.0};
};

// The device watchdogs (beside the envelope's velocity and workspace ones).
struct WatchdogConfig {
  // No fresh reading for longer than this: DeviceTimeout. Cycles without one
  // write zero torque meanwhile (never the last command). Assumption: 10 ms,
  // libfranka allows 20 lost packets at 1 kHz.
  double communication_timeout_s{0.010};
  // This many readings in a row with the same sequence number: StaleData.
  int stale_readings{10};
  // The knob moving further than this between two readings is an encoder
  // spike, not motion (assumption: 3 cycles at the 3 m/s velocity watchdog
  // at 1 kHz; the simulated encoder's spikes are far smaller).
  double max_position_step_m{0.009};
};

struct ControlConfig {
  double rate_hz{1000.0};
  // With a renderer that splits off its stiff part (walls, end stops), run
  // the stability method on that part only and display the rest as rendered
  // (docs/stability.md); false: the method sees the whole rendered force.
  bool stabilize_stiff_part_only{true};
  SafetyLimits limits{};
  WatchdogConfig watchdog{};
  GravityCompensation gravity{};
  // Motor torque ripple and cogging feed-forward; the default is the identity.
  RippleCompensator ripple{};
  // Per joint, the torque the drive applies per N*m commanded, as
  // calibrated (gearshift calibrate torque): every command is divided by it
  // before the clamp. 1: the preset's torque constant is right.
  std::array<double, device::kAxisCount> torque_coefficient{1.0, 1.0};
  // A renderer swap blends the old force into the new one over this time.
  double swap_blend_s{0.05};
};

struct LoopCounters {
  std::uint64_t ticks{0};  // cycles ticked
  std::uint64_t telemetry_dropped{0};
  std::uint64_t missed_readings{0};   // cycles without fresh data (zero torque written)
  std::uint64_t enabling_cycles{0};   // active cycles spent waiting for the drives to enable
  std::uint64_t swaps{0};             // renderer swaps completed
  double max_commanded_force_n{0.0};  // largest |F| written, knob space
  Vec2 last_knob_position_m{};        // measured, {selection, engagement}
  Vec2 last_commanded_force_n{};      // knob force the last command represents
};

class ControlLoop {
 public:
  // References must outlive the loop. telemetry may be null (no logging).
  ControlLoop(device::Device& device, render::Renderer& renderer,
              stability::StabilityFilter& stability,
              std::array<estimation::VelocityEstimator*, device::kAxisCount> estimators,
              const ControlConfig& config, TelemetryRing* telemetry);

  // Unconfigured -> Inactive once the configuration is valid (finite, positive
  // rate and limits). False leaves the loop Unconfigured.
  bool configure() noexcept;
  // Inactive -> Active (configures first if needed): enable the drives, prime
  // the estimators from a fresh read, arm the soft start. Refused in Fault.
  device::IoResult enable(double time_s) noexcept;
  // Active -> Inactive: zero torque, drives off. A Fault stays latched.
  // Between cycles, on the ticking thread (or while none ticks): when it
  // ends an Active loop, the zero it wrote is logged as a row of its own
  // (see trip()).
  void disable() noexcept;

  // One control cycle at time_s.
  void tick(double time_s) noexcept;

  // Latch a fault from the ticking thread (e.g. the driver's overrun
  // watchdog, a stop request): zero torque is written at once. The zero is
  // then logged as a telemetry row of its own (the next tick number, the
  // last cycle's time plus one period, the knob where it was last measured,
  // no command), also the last row of the fault history, so the log and the
  // dump end with the stop itself, not with the last command before it.
  // (The row is numbered as the cycles are, but it is no cycle:
  // counters().ticks does not count it.)
  void trip(FaultCause cause) noexcept;
  // Explicit reset after a fault: clears the latch, re-primes from the
  // measured position and restarts the soft start (Fault -> Active).
  void reset(double time_s) noexcept;

  // From another thread, taken at the next cycle boundary.
  void request_enable() noexcept { pending_request_.store(kRequestEnable); }
  void request_disable() noexcept { pending_request_.store(kRequestDisable); }
  void request_reset() noexcept {
    // Until the tick has taken it, fault_history() answers empty: the reset
    // clears the history the other thread might be reading.
    reset_requested_.store(true, std::memory_order_release);
    pending_request_.store(kRequestReset);
  }
  void request_trip(FaultCause cause) noexcept {
    pending_trip_.store(static_cast<std::uint8_t>(cause));
  }
  // A prepared renderer takes over at the next cycle boundary, its force
  // blended in over swap_blend_s. False while an earlier swap is pending,
  // blending, or its retired renderer has not been taken back: try again.
  // `next` must stay alive until take_retired_renderer() returns it.
  bool request_renderer_swap(render::Renderer* next) noexcept;
  // The renderer a finished swap replaced (null if none yet): the caller may
  // destroy it now.
  render::Renderer* take_retired_renderer() noexcept;
  // A prepared stability filter takes over at the next cycle boundary, reset
  // to the last measured knob position: its energy books start empty, the
  // conservative start (docs/stability.md); the torque slew limit smooths the
  // change of the method's correction. False while an earlier swap is
  // pending or its retired filter has not been taken back: try again. `next`
  // must stay alive until take_retired_stability() returns it.
  bool request_stability_swap(stability::StabilityFilter* next) noexcept;
  // The filter a finished stability swap replaced (null if none yet).
  stability::StabilityFilter* take_retired_stability() noexcept;
  // New limits, taken at the next cycle boundary (wait-free).
  void publish_limits(const SafetyLimits& limits) { limits_update_.publish(limits); }

  LifecycleState state() const noexcept { return state_.load(std::memory_order_acquire); }
  FaultCause fault() const noexcept { return fault_.load(std::memory_order_acquire); }
  // How many times a fault has latched since construction (each latch from a
  // fault-free loop counts once): another thread can tell a new fault from
  // the one it has already handled (e.g. written a dump of).
  std::uint32_t faults_latched() const noexcept {
    return faults_latched_.load(std::memory_order_acquire);
  }
  // The cycles up to and including the one that faulted, oldest first; empty
  // unless a fault is latched (the history is frozen then) and no reset is
  // pending. A direct reset() on the ticking thread must not run while
  // another thread may be reading it (request_reset() is the safe way).
  std::vector<TelemetrySample> fault_history() const;

  const LoopCounters& counters() const noexcept { return counters_; }
  // The telemetry of the last cycle, for the ticking thread (e.g. a cycle
  // hook publishing a live frame).
  const TelemetrySample& last_sample() const noexcept { return last_sample_; }
  double period_s() const noexcept { return period_s_; }
  double rate_hz() const noexcept { return config_.rate_hz; }
  const kinematics::SphericalLever& lever() const noexcept { return lever_; }
  const render::Renderer& renderer() const noexcept { return *renderer_; }
  // For the ticking thread (or while no thread ticks).
  const stability::StabilityFilter& stability() const noexcept { return *stability_; }

 private:
  static constexpr std::uint8_t kRequestNone = 0;
  static constexpr std::uint8_t kRequestEnable = 1;
  static constexpr std::uint8_t kRequestDisable = 2;
  static constexpr std::uint8_t kRequestReset = 3;

  void take_requests(double time_s) noexcept;
  // The time between this fresh reading and the previous one, in whole
  // periods (at least one), for the velocity estimators.
  double sample_interval_s() noexcept;
  void take_renderer_swap(double time_s) noexcept;
  void take_stability_swap() noexcept;
  void write_zero() noexcept;
  void latch(FaultCause cause) noexcept;
  // The row for a zero written between cycles (trip(), disable()).
  void record_zero_between_cycles() noexcept;
  // A telemetry row at time_s with the next row number and the last
  // reading's counts and angles; end_row() adds the fault and hands it to
  // the fault history, last_sample() and the telemetry ring.
  TelemetrySample begin_row(double time_s) noexcept;
  void end_row(TelemetrySample& sample) noexcept;
  void remember(const TelemetrySample& sample) noexcept;

  device::Device& device_;
  render::Renderer* renderer_;
  render::Renderer* blend_from_{nullptr};  // the renderer being blended out
  double blend_start_s_{0.0};
  stability::StabilityFilter* stability_;
  std::array<estimation::VelocityEstimator*, device::kAxisCount> estimators_;
  ControlConfig config_;
  TelemetryRing* telemetry_;
  kinematics::SphericalLever lever_;
  SafetyEnvelope envelope_;
  double period_s_;
  std::atomic<LifecycleState> state_{LifecycleState::Unconfigured};
  std::atomic<FaultCause> fault_{FaultCause::None};
  std::atomic<std::uint32_t> faults_latched_{0};
  std::atomic<std::uint8_t> pending_request_{kRequestNone};
  std::atomic<std::uint8_t> pending_trip_{0};
  std::atomic<render::Renderer*> pending_renderer_{nullptr};
  std::atomic<render::Renderer*> retired_renderer_{nullptr};
  std::atomic<stability::StabilityFilter*> pending_stability_{nullptr};
  std::atomic<stability::StabilityFilter*> retired_stability_{nullptr};
  TripleBuffer<SafetyLimits> limits_update_;
  LoopCounters counters_{};
  TelemetrySample last_sample_{};
  double last_tick_time_s_{0.0};
  bool ticked_{false};
  bool in_tick_{false};
  // The telemetry rows' numbers (TelemetrySample::tick): one per cycle, and
  // one for each zero written between cycles.
  std::uint64_t next_row_{0};
  device::DeviceReading reading_{};
  // Watchdog state.
  double last_fresh_s_{0.0};
  std::uint64_t last_sequence_{0};
  double last_sample_stamp_s_{0.0};  // DeviceReading::timestamp_s of the last fresh reading
  int repeated_readings_{0};
  Vec2 previous_knob_m_{};
  // The commanded knob forces of the part the stability method controls
  // (the command less what bypassed the method), newest first: entry d is
  // what the drives held over the interval that just ended (d = command
  // delay), as the method's energy books need it.
  std::array<Vec2, kCommandHistorySlots> method_history_{};
  int command_delay_cycles_{0};
  // The last cycles for the fault dump: a ring, frozen once a fault latches.
  std::array<TelemetrySample, kFaultHistoryCycles> history_{};
  std::size_t history_next_{0};
  std::size_t history_count_{0};
  std::atomic<bool> history_frozen_{false};
  std::atomic<bool> reset_requested_{false};
};

}  // namespace gearshift::control
