#include "gearshift/session/device_session.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <fmt/format.h>
#include <time.h>

#include "gearshift/control/clock.hpp"
#include "gearshift/control/drivers.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/io/csv_logger.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/fault_dump.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/session/ethercat_bus_device.hpp"
#include "gearshift/session/session_tracker.hpp"
#include "gearshift/sim/simulated_lever.hpp"

namespace gearshift::session {
namespace {

constexpr double kMaxSessionS = 24.0 * 3600.0;
constexpr double kMinTorqueLimit = 0.01;

double thread_cpu_time_s() noexcept {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

// After every tick, on the control thread: the session's bookkeeping, and
// the process-wide stop flag. Real-time safe.
class DeviceSessionHook final : public control::CycleHook {
 public:
  DeviceSessionHook(ControlStack& stack, std::size_t gear_count, const std::atomic<bool>* stop)
      : tracker(gear_count), stack_(stack), stop_(stop) {}
  void after_cycle(std::uint64_t /*cycle*/, double /*time_s*/) noexcept override {
    tracker.after_tick(stack_.loop(), stack_.gearbox_renderer());
  }
  bool stop_requested() const noexcept override {
    return stop_ != nullptr && stop_->load(std::memory_order_relaxed);
  }
  SessionTracker tracker;

 private:
  ControlStack& stack_;
  const std::atomic<bool>* stop_;
};

// The preset with its drives limited to `torque_limit` of their peak: the
// capabilities the loop, the envelope and the drives' own limit (0x6072)
// then all agree on.
sim::LeverModel limited(sim::LeverModel model, double torque_limit) {
  for (sim::AxisModel& axis : model.axes) {
    axis.amplifier.peak_current_a *= torque_limit;
  }
  return model;
}

void validate(const DeviceSessionOptions& options) {
  if (!options.open_device) {
    const std::optional<std::string> interface = ethercat_interface(options.device);
    if (!interface) {
      throw InputError("--device",
                       "expected ethercat:IFNAME (a network interface with the "
                       "drives behind it), got '" +
                           options.device + "'");
    }
  }
  if (options.gearbox.empty()) {
    throw InputError("--gearbox", "expected a gearbox profile name or TOML file to render");
  }
  if (options.duration_s && (!std::isfinite(*options.duration_s) || *options.duration_s <= 0.0 ||
                             *options.duration_s > kMaxSessionS)) {
    throw InputError("--duration", fmt::format("expected a duration in (0, {:g}] seconds, got {:g}",
                                               kMaxSessionS, *options.duration_s));
  }
  if (!std::isfinite(options.torque_limit) || options.torque_limit < kMinTorqueLimit ||
      options.torque_limit > 1.0) {
    throw InputError("--torque-limit",
                     fmt::format("expected a fraction of the drives' peak torque in [{:g}, 1], "
                                 "got {:g}",
                                 kMinTorqueLimit, options.torque_limit));
  }
  if (options.max_consecutive_overruns < 0) {
    throw InputError("--overrun-limit", "expected 0 (never) or a positive number of overruns");
  }
  const std::string& ripple = options.ripple_compensation;
  if (ripple != "off" && ripple != "model" && ripple != "calibration" && ripple != "auto") {
    throw InputError("--ripple-compensation",
                     "expected off, model, calibration or auto on a bus device (identification "
                     "runs on the simulated lever only), got '" +
                         ripple + "'");
  }
  resolve_ripple_mode(ripple, options.calibration.get(), true, false);
}

SimulationOptions control_options(const DeviceSessionOptions& options) {
  SimulationOptions out;
  out.stability = options.stability;
  out.selection_stability = options.selection_stability;
  out.engagement_stability = options.engagement_stability;
  out.estimator = options.estimator;
  out.ripple_compensation = resolve_ripple_mode(
      options.ripple_compensation, options.calibration.get(), true, /*simulated=*/false);
  out.calibration = options.calibration;
  out.calibration_path = options.calibration_path;
  out.communication_timeout_s = options.communication_timeout_s;
  out.gearbox = options.gearbox;
  out.command_line = options.command_line;
  return out;
}

// A bus session's provenance: the session's, on the bus cycle's wall clock
// and without a simulated hand (a person holds the knob), with the bus and
// the torque limit.
io::LogMetadata device_session_provenance(const DeviceSessionOptions& options,
                                          const SimulationOptions& control,
                                          const sim::LeverModel& model, double rate_hz,
                                          const gearbox::GearboxProfile& profile) {
  SimulationOptions on_the_bus = control;
  on_the_bus.realtime = true;
  io::LogMetadata lines = log_provenance(on_the_bus, model, rate_hz, &profile, nullptr);
  lines.emplace_back("bus", options.device);
  lines.emplace_back("torque_limit",
                     fmt::format("{:g} of the preset's peak torque", options.torque_limit));
  return lines;
}

}  // namespace

std::optional<std::string> ethercat_interface(const std::string& device_spec) {
  constexpr std::string_view kPrefix = "ethercat:";
  if (device_spec.rfind(kPrefix, 0) != 0 || device_spec.size() == kPrefix.size()) {
    return std::nullopt;
  }
  return device_spec.substr(kPrefix.size());
}

DeviceSessionResult run_device_session(const DeviceSessionOptions& options,
                                       const std::atomic<bool>* stop) {
  validate(options);
  const sim::LeverModel preset = io::load_device_preset(options.preset, "--preset");
  const double rate_hz = resolve_control_rate(preset, options.rate_hz);
  realtime::RealtimeSettings realtime_settings{};
  realtime_settings.priority = options.realtime_priority;
  realtime_settings.cpu = options.realtime_cpu;
  realtime::validate(realtime_settings);
  check_stall_limit(options.stall_limit_s, rate_hz);
  const gearbox::GearboxProfile profile = io::load_gearbox_profile(options.gearbox, "--gearbox");
  check_gearbox_fits_device(profile, preset);
  const sim::LeverModel model = limited(preset, options.torque_limit);

  check_communication_timeout(options.communication_timeout_s, rate_hz);
  const SimulationOptions control = control_options(options);
  // A bad --method or --estimator is its one line before the bus is brought
  // up, not after.
  check_control_options(control, model.capabilities(), true);
  const BusDeviceSettings bus_settings{rate_hz, options.communication_timeout_s};
  // Everything that can fail on bad input has been checked: now the bus.
  std::unique_ptr<BusDevice> bus =
      options.open_device
          ? options.open_device(model, bus_settings)
          : open_ethercat_bus_device(*ethercat_interface(options.device), model, bus_settings);
  device::Device& device = bus->device();

  ControlStack stack(device, model, control, rate_hz, &profile);
  std::unique_ptr<io::CsvTelemetryLogger> logger;
  if (!options.log_path.empty()) {
    logger = std::make_unique<io::CsvTelemetryLogger>(
        options.log_path, stack.telemetry(),
        device_session_provenance(options, control, model, rate_hz, profile));
  }
  DeviceSessionHook hook(stack, profile.gears.size(), stop);

  DeviceSessionResult result{};
  result.device = options.open_device ? options.device : device.capabilities().name;
  result.preset = preset.name;
  result.gearbox = profile.name;
  result.selection_stability = axis_method_spec(control, control.selection_stability, true);
  result.engagement_stability = axis_method_spec(control, control.engagement_stability, true);
  result.control_rate_hz = rate_hz;
  result.torque_limit = options.torque_limit;
  result.log_path = options.log_path;

  const std::uint64_t cycles =
      options.duration_s ? static_cast<std::uint64_t>(std::llround(*options.duration_s * rate_hz))
                         : std::numeric_limits<std::uint64_t>::max();
  control::RunStats stats{};
  double cpu_s = 0.0;
  control::SteadyClock clock;
  control::DriverSettings driver_settings{};
  driver_settings.stall_limit_s = options.stall_limit_s;
  driver_settings.max_consecutive_overruns = options.max_consecutive_overruns;
  control::WallClockDriver driver(stack.loop(), clock, &hook, driver_settings);
  control::ControlLoop& loop = stack.loop();
  loop.configure();
  // Taken by the first tick, on the control thread: the drives walk to
  // Operation enabled while the loop writes zero, then the forces ramp in.
  loop.request_enable();
  bus->start_control();
  result.realtime_report = realtime::run_on_realtime_thread(
      realtime_settings,
      [&] {
        const double cpu_start_s = thread_cpu_time_s();
        stats = driver.run(cycles, nullptr);
        cpu_s = thread_cpu_time_s() - cpu_start_s;
        // Still on the control thread, before anything else: zero torque
        // and the drives' disable on the wire (a stop has latched already,
        // with its zero sent by the trip).
        loop.disable();
        device.exchange();
      },
      [](const realtime::RealtimeReport& report) {
        for (const std::string& message : report.messages) {
          std::fprintf(stderr, "gearshift: warning: %s\n", message.c_str());
        }
      });
  bus->stop_control();
  result.bus = bus->report();
  result.timing = stats.timing;
  if (loop.fault() != control::FaultCause::None &&
      loop.fault() != control::FaultCause::StopRequested) {
    result.fault_detail = device.describe_fault();
  }
  std::exception_ptr shutdown_error;
  try {
    bus->shutdown();
  } catch (...) {
    shutdown_error = std::current_exception();  // after the log is safe
  }
  result.bus_after_shutdown = bus->report();
  if (logger) {
    if (!logger->stop()) {
      throw InputError("--log", "could not write '" + options.log_path + "'");
    }
    result.samples_logged = logger->samples_written();
  }
  if (loop.fault() != control::FaultCause::None && !options.fault_dump_path.empty()) {
    io::DumpMetadata metadata{{"device", result.device},
                              {"preset", preset.name},
                              {"gearbox", profile.name},
                              {"control_rate_hz", fmt::format("{:g}", rate_hz)}};
    if (!result.fault_detail.empty()) {
      metadata.emplace_back("fault_detail", result.fault_detail);
    }
    io::write_fault_dump(options.fault_dump_path, loop.fault(), loop.fault_history(), metadata);
    result.fault_dump_path = options.fault_dump_path;
  }
  if (shutdown_error) {
    std::rethrow_exception(shutdown_error);
  }

  const control::LoopCounters& counters = loop.counters();
  result.ticks = counters.ticks;
  result.wall_time_s = stats.wall_time_s;
  result.overruns = stats.overruns;
  result.missed_deadlines = stats.missed_deadlines;
  result.cpu_time_per_cycle_us =
      stats.cycles > 0 ? 1e6 * cpu_s / static_cast<double>(stats.cycles) : 0.0;
  result.missed_readings = counters.missed_readings;
  result.enabling_cycles = counters.enabling_cycles;
  result.telemetry_dropped = counters.telemetry_dropped;
  result.max_knob_force_n = counters.max_commanded_force_n;
  result.final_knob_position_m = counters.last_knob_position_m;
  result.fault = control::to_string(loop.fault());
  result.stopped_early = stats.stopped_early;
  for (const int gear : hook.tracker.engaged_sequence()) {
    result.gears_reached.push_back(profile.gears[static_cast<std::size_t>(gear)].name);
  }
  for (std::size_t g = 0; g < profile.gears.size(); ++g) {
    result.peak_engagement_force_n.push_back(
        {profile.gears[g].name, hook.tracker.peak_engagement_force_n()[g]});
    if (hook.tracker.gears_with_missed_readings()[g] != 0) {
      result.gears_with_missed_readings.push_back(profile.gears[g].name);
    }
  }
  result.violations = stack.gearbox_renderer()->violations();
  result.checks =
      judge_session(hook.tracker.max_requested_force_n(), result.max_knob_force_n,
                    profile_peak_force_n(profile), &result.violations,
                    hook.tracker.wall_penetration_below_limit(), hook.tracker.max_ramp_scale());
  result.checks.wall_penetration_after_missed_readings =
      hook.tracker.wall_penetration_after_missed_readings();
  return result;
}

nlohmann::json to_json(const BusReport& report) {
  nlohmann::json drives = nlohmann::json::array();
  for (const DriveReport& d : report.drives) {
    drives.push_back({{"axis", d.axis},
                      {"state", d.state},
                      {"condition", d.condition},
                      {"statusword", fmt::format("0x{:04X}", d.statusword)},
                      {"error_code", fmt::format("0x{:04X}", d.error_code)}});
  }
  return {{"cycles", report.cycles},
          {"frames_lost", report.frames_lost},
          {"frames_late", report.frames_late},
          {"wkc_mismatches", report.wkc_mismatches},
          {"round_trip_us",
           {{"p50", report.round_trip_p50_us},
            {"p99", report.round_trip_p99_us},
            {"max", report.round_trip_max_us}}},
          {"bus_fault", report.bus_fault},
          {"drives", drives}};
}

nlohmann::json to_json(const DeviceSessionResult& r) {
  nlohmann::json peaks = nlohmann::json::object();
  for (const GearPeak& peak : r.peak_engagement_force_n) {
    peaks[peak.gear] = peak.peak_engagement_force_n;
  }
  nlohmann::json bus = to_json(r.bus);
  bus["after_shutdown"] = to_json(r.bus_after_shutdown);
  return {
      {"device", r.device},
      {"preset", r.preset},
      {"gearbox", r.gearbox},
      {"stability", {{"selection", r.selection_stability}, {"engagement", r.engagement_stability}}},
      {"control_rate_hz", r.control_rate_hz},
      {"torque_limit", r.torque_limit},
      {"ticks", r.ticks},
      {"wall_time_s", r.wall_time_s},
      {"overruns", r.overruns},
      {"missed_deadlines", r.missed_deadlines},
      {"timing", to_json(r.timing)},
      {"realtime", to_json(r.realtime_report)},
      {"cpu_time_per_cycle_us", r.cpu_time_per_cycle_us},
      {"missed_readings", r.missed_readings},
      {"enabling_cycles", r.enabling_cycles},
      {"telemetry_dropped", r.telemetry_dropped},
      {"samples_logged", r.samples_logged},
      {"max_knob_force_n", r.max_knob_force_n},
      {"final_knob_position_m",
       {{"selection", r.final_knob_position_m.x}, {"engagement", r.final_knob_position_m.y}}},
      {"fault", r.fault},
      {"fault_detail", r.fault_detail},
      {"stopped_early", r.stopped_early},
      {"log", r.log_path.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.log_path)},
      {"fault_dump",
       r.fault_dump_path.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.fault_dump_path)},
      {"gears_reached", r.gears_reached},
      {"peak_engagement_force_n", peaks},
      {"gears_with_missed_readings", r.gears_with_missed_readings},
      {"violations", r.violations.total()},
      {"violation_counts", violation_counts_json(r.violations)},
      {"wall_penetration_after_missed_readings", r.checks.wall_penetration_after_missed_readings},
      {"checks", to_json(r.checks)},
      {"frames_lost", r.bus.frames_lost},
      {"wkc_mismatches", r.bus.wkc_mismatches},
      {"round_trip_us", bus["round_trip_us"]},
      {"drives", bus["drives"]},
      {"bus", bus}};
}

}  // namespace gearshift::session
