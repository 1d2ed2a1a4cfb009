// Speed of the closed loop on the simulated lever (make bench). Figures go
// into the README's performance section.
//  - ClosedLoop: tick + 20-sub-step physics + operator, reported as a
//    real-time factor (simulated seconds per wall second); goal >= 200x.
//  - ControlTick: one read -> estimate -> render -> stability -> envelope ->
//    write cycle, in ns.
//  - PlantAdvance: the physics of one control period alone.
//  - ClosedLoopGearbox / ControlTickGearbox: the same with the C635 gearbox
//    rendered (state machines, force structure, walls); the tick's median and
//    p99.9 in ns go into the README.
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/kinematics/spherical_lever.hpp"
#include "gearshift/render/gearbox_renderer.hpp"
#include "gearshift/session/simulation_session.hpp"

namespace {

using gearshift::session::SimulationOptions;
using gearshift::session::SimulationRig;

std::unique_ptr<SimulationRig> make_rig(const std::string& device) {
  SimulationOptions options{};
  options.device = device;
  const gearshift::sim::LeverModel model = gearshift::io::load_device_preset(device);
  auto rig = std::make_unique<SimulationRig>(model, options, model.default_rate_hz);
  rig->loop().enable(0.0);
  return rig;
}

// A rig rendering the gearbox `profile` (which must outlive it) whose
// operator repeats the profile's full shift sequence (N,1,..,N,R,N) for at
// least `min_duration_s`, so the knob keeps moving through every state.
std::unique_ptr<SimulationRig> make_gearbox_rig(const std::string& device,
                                                const gearshift::gearbox::GearboxProfile& profile,
                                                const std::string& gearbox, double min_duration_s) {
  SimulationOptions options{};
  options.device = device;
  options.gearbox = gearbox;
  const gearshift::sim::LeverModel model = gearshift::io::load_device_preset(device);
  const std::vector<std::string> sequence = gearshift::session::default_gearbox_maneuver(profile);
  options.maneuver = sequence;
  const double sequence_s =
      gearshift::sim::ManeuverPlan::compile(
          sequence, gearshift::session::shift_pattern_from(profile), gearshift::Vec2{})
          .duration_s();
  while (static_cast<double>(options.maneuver.size() / sequence.size()) * sequence_s <
         min_duration_s) {
    options.maneuver.insert(options.maneuver.end(), sequence.begin(), sequence.end());
  }
  auto rig = std::make_unique<SimulationRig>(model, options, model.default_rate_hz, &profile);
  rig->loop().enable(0.0);
  return rig;
}

void drain(SimulationRig& rig) {
  gearshift::control::TelemetrySample sample{};
  while (rig.telemetry().try_pop(sample)) {
  }
}

// Runs tick + physics cycles and reports them as a real-time factor.
void run_closed_loop(benchmark::State& state, SimulationRig& rig, const std::string& label) {
  const double period = rig.period_s();
  std::int64_t cycle = 0;
  for (auto _ : state) {
    rig.cycle(static_cast<double>(cycle) * period);
    ++cycle;
    if ((cycle & 1023) == 0) {
      drain(rig);
    }
  }
  state.SetItemsProcessed(cycle);
  state.counters["realtime_factor"] =
      benchmark::Counter(static_cast<double>(cycle) * period, benchmark::Counter::kIsRate);
  state.counters["substeps"] = rig.plant().model().physics_substeps;
  state.SetLabel(label);
}

void ClosedLoop(benchmark::State& state, const std::string& device) {
  auto rig = make_rig(device);
  run_closed_loop(state, *rig, device);
}

void ControlTick(benchmark::State& state, const std::string& device) {
  auto rig = make_rig(device);
  rig->plant().advance(0.5);  // somewhere into the maneuver, with a real hand force
  const double period = rig->period_s();
  std::int64_t cycle = 0;
  for (auto _ : state) {
    rig->loop().tick(static_cast<double>(cycle) * period);
    ++cycle;
    if ((cycle & 1023) == 0) {
      drain(*rig);
    }
  }
  state.SetItemsProcessed(cycle);
  state.SetLabel(device);
}

// Simulated time both gearbox benchmarks cover: ~50 full sequences.
constexpr double kGearboxRunS = 262.144;
constexpr std::int64_t kGearboxTicks = 262144;  // kGearboxRunS at 1 kHz

void ClosedLoopGearbox(benchmark::State& state, const std::string& device) {
  const gearshift::gearbox::GearboxProfile profile = gearshift::io::load_gearbox_profile("c635");
  auto rig = make_gearbox_rig(device, profile, "c635", kGearboxRunS);
  run_closed_loop(state, *rig, device + " c635");
}

// The control tick alone with full gearbox rendering, timed tick by tick
// (manual time) so the distribution can be reported: median and p99.9 in ns.
// The physics runs between ticks but outside the timed region, so the lever
// moves through ~50 full shift sequences (every state of both machines, the
// walls, the synchronizer) while only the tick is measured. A fixed count of
// ticks (one per simulated millisecond of kGearboxRunS) keeps the figure
// comparable between runs.
void ControlTickGearbox(benchmark::State& state, const std::string& device) {
  const gearshift::gearbox::GearboxProfile profile = gearshift::io::load_gearbox_profile("c635");
  auto rig = make_gearbox_rig(device, profile, "c635", kGearboxRunS);
  const double period = rig->period_s();
  // Reserved up front so recording never allocates inside the loop.
  std::vector<double> tick_ns;
  tick_ns.reserve(static_cast<std::size_t>(kGearboxTicks));
  std::int64_t cycle = 0;
  for (auto _ : state) {
    const double time_s = static_cast<double>(cycle) * period;
    const auto start = std::chrono::steady_clock::now();
    rig->loop().tick(time_s);
    const auto stop = std::chrono::steady_clock::now();
    const double elapsed_ns = std::chrono::duration<double, std::nano>(stop - start).count();
    state.SetIterationTime(elapsed_ns * 1e-9);
    if (tick_ns.size() < tick_ns.capacity()) {
      tick_ns.push_back(elapsed_ns);
    }
    rig->plant().advance(period);
    ++cycle;
    if ((cycle & 1023) == 0) {
      drain(*rig);
    }
  }
  state.SetItemsProcessed(cycle);
  if (!tick_ns.empty()) {
    const auto quantile = [&](double q) {
      const auto k = static_cast<std::size_t>(q * static_cast<double>(tick_ns.size() - 1));
      std::nth_element(tick_ns.begin(), tick_ns.begin() + static_cast<std::ptrdiff_t>(k),
                       tick_ns.end());
      return tick_ns[k];
    };
    state.counters["p50_ns"] = quantile(0.5);
    state.counters["p999_ns"] = quantile(0.999);
    state.counters["ticks_timed"] = static_cast<double>(tick_ns.size());
  }
  state.SetLabel(device + " c635");
}

void PlantAdvance(benchmark::State& state, const std::string& device) {
  auto rig = make_rig(device);
  rig->loop().tick(0.0);
  const double period = rig->period_s();
  for (auto _ : state) {
    rig->plant().advance(period);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(device);
}

void Kinematics(benchmark::State& state) {
  const gearshift::kinematics::SphericalLever lever({0.20, 0.03});
  gearshift::kinematics::JointAngles q{0.1, -0.2};
  for (auto _ : state) {
    const gearshift::Vec2 knob = lever.knob_coordinates(q);
    const gearshift::Vec2 tau = lever.joint_torque_from_knob_force(q, {10.0, 20.0});
    benchmark::DoNotOptimize(knob);
    benchmark::DoNotOptimize(tau);
    q.theta1_rad += 1e-9;
  }
}

// One gearbox render (state machines + force structure) on a knob walking
// into first gear and back, 0.05 mm per call.
void GearboxRender(benchmark::State& state) {
  const gearshift::gearbox::GearboxProfile profile = gearshift::io::load_gearbox_profile("c635");
  gearshift::render::GearboxRenderer renderer(profile);
  const double plane = profile.planes[profile.find_gear("1")->plane].selection_m;
  double engagement = 0.0;
  double step = 5e-5;
  for (auto _ : state) {
    engagement += step;
    if (engagement > 0.052 || engagement < 0.0) {
      step = -step;
    }
    const gearshift::Vec2 force = renderer.render({0.0, {plane, engagement}, {0.0, step * 1e3}});
    benchmark::DoNotOptimize(force);
  }
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK_CAPTURE(ClosedLoop, akd, std::string("thesis-akd"))->MinTime(2.0);
BENCHMARK_CAPTURE(ClosedLoop, dc, std::string("thesis-dc"))->MinTime(2.0);
BENCHMARK_CAPTURE(ControlTick, akd, std::string("thesis-akd"));
BENCHMARK_CAPTURE(PlantAdvance, akd, std::string("thesis-akd"));
BENCHMARK_CAPTURE(ClosedLoopGearbox, akd, std::string("thesis-akd"))->MinTime(2.0);
BENCHMARK_CAPTURE(ControlTickGearbox, akd, std::string("thesis-akd"))
    ->UseManualTime()
    ->Repetitions(1)
    ->Iterations(kGearboxTicks);
BENCHMARK(Kinematics);
BENCHMARK(GearboxRender);

}  // namespace

BENCHMARK_MAIN();
