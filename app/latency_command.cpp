// gearshift latency: how late the real-time control thread wakes on this
// machine. The thread is the one `simulate --realtime` runs: made real-time
// (realtime/realtime_thread.hpp), sleeping on absolute deadlines (SteadyClock)
// through the WallClockDriver, and each cycle ticks the control loop on the
// built-in simulated thesis-akd (physics included) with nothing rendered, so
// the cycle's work is the real tick and the measured figure is the wake-up
// latency the loop sees, comparable to cyclictest's (docs/realtime.md).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gearshift/control/clock.hpp"
#include "gearshift/control/drivers.hpp"
#include "gearshift/control/timing_stats.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/realtime/realtime_thread.hpp"
#include "gearshift/session/simulation_session.hpp"

namespace gearshift::app {
namespace {

constexpr double kMaxDurationS = 3600.0;

struct LatencyArgs {
  double rate_hz{1000.0};
  double duration_s{10.0};
  int priority{80};
  int cpu{-1};
  bool json{false};
};

// The plant's physics after each tick, as the simulated-time driver does,
// so the loop reads fresh data every cycle (no watchdog trips).
class PhysicsHook final : public control::CycleHook {
 public:
  explicit PhysicsHook(session::SimulationRig& rig) noexcept : rig_(rig) {}
  void after_cycle(std::uint64_t /*cycle*/, double /*time_s*/) noexcept override {
    rig_.plant().advance(rig_.period_s());
  }

 private:
  session::SimulationRig& rig_;
};

// No force anywhere: the knob rests at neutral, held by the operator.
render::SpringWallParams no_force() {
  render::SpringWallParams params{};
  params.spring_n_per_m = 0.0;
  params.spring_damping_n_s_per_m = 0.0;
  params.wall_enabled = false;
  return params;
}

struct LatencyResult {
  double rate_hz{0.0};
  double duration_s{0.0};
  realtime::RealtimeSettings settings{};
  realtime::RealtimeReport report{};
  control::RunStats stats{};
  std::string fault;
};

nlohmann::json histogram_json(const control::HistogramSummary& h) {
  return {{"samples", h.count}, {"min_us", h.min_us},    {"mean_us", h.mean_us},
          {"p50_us", h.p50_us}, {"p99_us", h.p99_us},    {"p999_us", h.p999_us},
          {"max_us", h.max_us}, {"overflow", h.overflow}};
}

nlohmann::json to_json(const LatencyResult& r) {
  const control::CycleTimingSummary& t = r.stats.timing;
  const realtime::RealtimeReport& rt = r.report;
  return {{"rate_hz", r.rate_hz},
          {"duration_s", r.duration_s},
          {"priority", r.settings.priority},
          {"cpu", r.settings.cpu},
          {"cycles", r.stats.cycles},
          {"samples", t.wakeup_latency.count},
          {"p50_us", t.wakeup_latency.p50_us},
          {"p99_us", t.wakeup_latency.p99_us},
          {"p999_us", t.wakeup_latency.p999_us},
          {"max_us", t.wakeup_latency.max_us},
          {"mean_us", t.wakeup_latency.mean_us},
          {"overruns", t.overruns},
          {"missed_deadlines", t.missed_deadlines},
          {"longest_overrun_run", t.longest_overrun_run},
          {"wakeup_latency", histogram_json(t.wakeup_latency)},
          {"tick_duration", histogram_json(t.tick_duration)},
          {"period", histogram_json(t.period)},
          {"realtime",
           {{"obtained",
             {{"sched_fifo", rt.sched_fifo},
              {"priority", rt.priority},
              {"memory_locked", rt.memory_locked},
              {"cpu", rt.cpu},
              {"prefaulted_stack_bytes", rt.prefaulted_stack_bytes}}},
            {"complete", rt.complete()},
            {"messages", rt.messages},
            {"kernel", rt.kernel},
            {"preempt_rt", rt.preempt_rt_kernel}}},
          {"workload", "control tick + physics on the simulated thesis-akd, no rendered force"},
          {"fault", r.fault},
          {"stopped_early", r.stats.stopped_early}};
}

void print_histogram(const char* name, const control::HistogramSummary& h) {
  fmt::print(
      "  {:<20} p50 {:8.1f}  p99 {:8.1f}  p99.9 {:8.1f}  max {:8.1f}  mean {:8.1f}  ({} samples)\n",
      name, h.p50_us, h.p99_us, h.p999_us, h.max_us, h.mean_us, h.count);
}

void print_summary(const LatencyResult& r) {
  const control::CycleTimingSummary& t = r.stats.timing;
  fmt::print(
      "gearshift latency: {} cycles at {:.0f} Hz ({:.1f} s), control tick on the simulated "
      "thesis-akd, no force\n",
      r.stats.cycles, r.rate_hz, r.stats.wall_time_s);
  fmt::print("control thread: {}\n\n", realtime::describe(r.report));
  fmt::print("  [us]\n");
  print_histogram("wake-up latency", t.wakeup_latency);
  print_histogram("tick duration", t.tick_duration);
  print_histogram("period", t.period);
  fmt::print("\noverruns {} (missed deadlines {}, longest run {}), fault: {}{}\n", t.overruns,
             t.missed_deadlines, t.longest_overrun_run, r.fault,
             r.stats.stopped_early ? ", stopped early" : "");
}

LatencyResult measure(const LatencyArgs& args) {
  if (!std::isfinite(args.duration_s) || args.duration_s <= 0.0 ||
      args.duration_s > kMaxDurationS) {
    throw InputError("--duration", "expected a duration in (0, 3600] seconds");
  }
  LatencyResult result{};
  result.settings.priority = args.priority;
  result.settings.cpu = args.cpu;
  realtime::validate(result.settings);

  const sim::LeverModel model = io::load_device_preset(std::string(io::kDefaultDevicePreset));
  result.rate_hz = session::resolve_control_rate(model, args.rate_hz);
  result.duration_s = args.duration_s;
  session::SimulationOptions options{};
  options.maneuver = {"hold:1"};
  options.ripple_compensation = "off";
  options.spring_wall = no_force();
  session::SimulationRig rig(model, options, result.rate_hz);
  PhysicsHook hook(rig);
  control::SteadyClock clock;
  control::WallClockDriver driver(rig.loop(), clock, &hook);
  const auto cycles = static_cast<std::uint64_t>(std::llround(args.duration_s * result.rate_hz));

  rig.loop().enable(0.0);
  result.report = realtime::run_on_realtime_thread(
      result.settings, [&] { result.stats = driver.run(cycles, &g_stop_requested); },
      [](const realtime::RealtimeReport& report) {
        // Said once, from this (non-real-time) thread, while the loop runs.
        for (const std::string& message : report.messages) {
          std::fprintf(stderr, "gearshift latency: warning: %s\n", message.c_str());
        }
      });
  // Torque to zero on every exit path (the driver latched a stop request).
  rig.loop().disable();
  result.fault = control::to_string(rig.loop().fault());
  return result;
}

}  // namespace

void add_latency_command(CLI::App& parent, Action& action) {
  auto args = std::make_shared<LatencyArgs>();
  CLI::App* cmd = parent.add_subcommand(
      "latency",
      "Measure the wake-up latency of the real-time control thread on this machine "
      "(p50/p99/p99.9/max, overruns); compare with cyclictest (make bench)");
  cmd->add_option("--rate", args->rate_hz,
                  "Control rate in Hz (a cycle time thesis-akd supports: 250 ... 4000 Hz)")
      ->default_str("1000");
  cmd->add_option("--duration", args->duration_s, "Seconds to measure, at most 3600")
      ->default_str("10");
  cmd->add_option("--priority", args->priority, "SCHED_FIFO priority of the control thread, 1..99")
      ->default_str("80");
  cmd->add_option("--cpu", args->cpu, "Pin the control thread to this CPU (default: any)");
  cmd->add_flag("--json", args->json, "Print one JSON object on stdout instead of the summary");
  cmd->callback([args, &action]() {
    action = [args]() {
      const LatencyResult result = measure(*args);
      if (args->json) {
        std::puts(to_json(result).dump(2).c_str());
      } else {
        print_summary(result);
      }
      std::fflush(stdout);
      // A latched fault (an overrun burst on a loaded machine) is a
      // measurement result here, not a failure of the command.
      return result.stats.stopped_early ? kExitInterrupted : kExitOk;
    };
  });
}

}  // namespace gearshift::app
