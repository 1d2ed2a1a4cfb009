// A haptic session on a device behind a fieldbus (`gearshift run`): the
// control stack of the built-in session (renderer, stability method,
// estimators, safety envelope, loop) on the bus device, with a person, or a
// simulated rig, at the knob. The bus cycle paces the loop: one exchange per
// tick on a real-time control thread at absolute deadlines; enabling,
// disabling and faults go through the drives' state machines and the loop's
// lifecycle. A stop (SIGINT, SIGTERM, the stop flag) puts zero torque on the
// wire first, then the drives go to their disabled state, then the bus to
// PREOP; the log is flushed on every exit path.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gearshift/calibration/calibration.hpp"
#include "gearshift/render/gearbox_renderer.hpp"
#include "gearshift/session/bus_device.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "gearshift/sim/lever_model.hpp"

namespace gearshift::session {

// "ethercat:IFNAME": the interface name, else nothing.
std::optional<std::string> ethercat_interface(const std::string& device_spec);
// The preset a bus device runs with when none is given.
inline constexpr const char* kDefaultBusPreset = "thesis-akd";

struct DeviceSessionOptions {
  std::string device;                     // "ethercat:IFNAME"
  std::string preset{kDefaultBusPreset};  // name or TOML: geometry, transmission, limits
  std::string gearbox;                    // name or TOML path (required)
  std::optional<double> rate_hz;          // default: the preset's
  std::optional<double> duration_s;       // default: until stopped
  std::string log_path;
  std::string fault_dump_path;
  std::string command_line;  // for the log's provenance lines (log_provenance)
  std::string stability{"auto"};
  std::string selection_stability;
  std::string engagement_stability;
  std::string estimator{"bd"};
  // "off", "model" (the preset's map), "calibration" (the calibration's
  // map) or "auto" (the calibration's when it has one, else off); the
  // identification sweeps of `simulate` run on the simulated lever only.
  std::string ripple_compensation{"auto"};
  // The device's calibration (SimulationOptions::calibration); null: none.
  std::shared_ptr<const calibration::Calibration> calibration;
  std::string calibration_path;
  // The drives' torque limit (0x6072) and the envelope's, as a fraction of
  // the preset's peak torque: a first enable on a new rig at 0.1.
  double torque_limit{1.0};
  int realtime_priority{80};
  int realtime_cpu{-1};
  double stall_limit_s{0.010};
  int max_consecutive_overruns{5};
  // No fresh reading for longer than this latches device_timeout
  // (control::WatchdogConfig); check_communication_timeout says what is valid.
  double communication_timeout_s{control::WatchdogConfig{}.communication_timeout_s};
  // Tests: opens the device instead of the EtherCAT backend (null: open
  // `device` as an EtherCAT interface).
  BusDeviceFactory open_device;
};

struct DeviceSessionResult {
  std::string device;
  std::string preset;
  std::string gearbox;
  std::string selection_stability;
  std::string engagement_stability;
  double control_rate_hz{0.0};
  double torque_limit{1.0};
  std::uint64_t ticks{0};
  double wall_time_s{0.0};
  std::uint64_t overruns{0};
  std::uint64_t missed_deadlines{0};
  control::CycleTimingSummary timing{};
  realtime::RealtimeReport realtime_report{};
  // The control thread's CPU time (tick and bus exchange) per cycle.
  double cpu_time_per_cycle_us{0.0};
  std::uint64_t missed_readings{0};
  std::uint64_t enabling_cycles{0};
  std::uint64_t telemetry_dropped{0};
  std::uint64_t samples_logged{0};
  double max_knob_force_n{0.0};
  Vec2 final_knob_position_m{};
  std::string fault{"none"};
  std::string fault_detail;  // the device's own words (an AKD fault text), empty if none
  bool stopped_early{false};
  std::string log_path;
  std::string fault_dump_path;
  std::vector<std::string> gears_reached;
  std::vector<GearPeak> peak_engagement_force_n;
  // Gears whose shift lost readings, or began just after a silence: their
  // peaks are partly the silence's (session/penetration_attribution.hpp).
  std::vector<std::string> gears_with_missed_readings;
  render::GearboxViolations violations{};
  SessionChecks checks{};
  BusReport bus{};  // at the end of the control run, before shutdown
  BusReport bus_after_shutdown{};
};

// Validates the options (InputError naming the option), opens the device,
// runs until `duration_s` or `stop`, shuts the device down.
DeviceSessionResult run_device_session(const DeviceSessionOptions& options,
                                       const std::atomic<bool>* stop = nullptr);

nlohmann::json to_json(const DeviceSessionResult& result);
nlohmann::json to_json(const BusReport& report);

}  // namespace gearshift::session
