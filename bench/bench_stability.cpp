// Tick cost of each stability method:
//  - StabilityMethod/<name>: AxisMethod::apply alone on a press-release
//    path through a stiff wall (ideal position source), ns per sample.
//  - ControlTickWall/<name>: the whole control tick with the wall rig of
//    `gearshift stability wall` and that method on the engagement axis, ns;
//    the last one also with the anti-spike + best-fit FOAW estimator.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "gearshift/io/device_preset.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "gearshift/stability/method_factory.hpp"

namespace {

using namespace gearshift;

constexpr double kPeriodS = 1e-3;
constexpr double kStiffness = 3780.0;  // 5 x Colgate's 2b/T on thesis-akd at 1 kHz

stability::AxisContext axis_context() {
  stability::AxisContext axis;
  axis.rate_hz = 1000.0;
  axis.command_delay_cycles = 1;
  axis.device_damping_n_s_per_m = 0.378;
  axis.resolution_m = 1.4e-7;
  return axis;
}

void StabilityMethod(benchmark::State& state, const std::string& spec) {
  const auto method =
      stability::make_axis_method(stability::parse_method_spec(spec, "bench"), axis_context());
  // 400 samples: in, hold, out, free; repeated.
  std::vector<double> path;
  for (int n = 0; n < 400; ++n) {
    path.push_back(-1e-3 + 5e-3 * 0.5 * (1.0 - std::cos(2.0 * 3.141592653589793 * n / 400.0)));
  }
  method->reset(path.front());
  double previous_x = path.front();
  double sent = 0.0;
  double held = 0.0;
  std::size_t n = 0;
  for (auto _ : state) {
    const double x = path[n];
    const double v = (x - previous_x) / kPeriodS;
    const double rendered = x > 0.0 ? -kStiffness * x : 0.0;
    const stability::AxisSample sample{x, v, rendered, held, kPeriodS, x > 0.0 ? 0 : -1};
    held = sent;
    sent = method->apply(sample);
    benchmark::DoNotOptimize(sent);
    previous_x = x;
    n = n + 1 == path.size() ? 0 : n + 1;
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(method->name());
}

void ControlTickWall(benchmark::State& state, const std::string& spec,
                     const std::string& estimator) {
  session::SimulationOptions options;
  options.engagement_stability = spec;
  options.estimator = estimator;
  render::SpringWallParams wall{};
  wall.spring_n_per_m = 0.0;
  wall.spring_damping_n_s_per_m = 0.0;
  wall.wall_on_engagement_axis = true;
  wall.wall_position_m = 0.02;
  wall.wall_stiffness_n_per_m = kStiffness;
  options.spring_wall = wall;
  options.maneuver = {"move:0,0.02:0.2", "press:engagement:20:600"};
  const sim::LeverModel model = io::load_device_preset("thesis-akd");
  session::SimulationRig rig(model, options, model.default_rate_hz);
  rig.loop().enable(0.0);
  // Into the wall first, so the timed ticks run the method in contact.
  for (int n = 0; n < 1000; ++n) {
    rig.cycle(n * rig.period_s());
  }
  control::TelemetrySample sample{};
  std::int64_t cycle = 1000;
  for (auto _ : state) {
    // Manual time: only the tick is measured, the physics runs outside.
    const auto start = std::chrono::steady_clock::now();
    rig.loop().tick(static_cast<double>(cycle) * rig.period_s());
    const auto stop = std::chrono::steady_clock::now();
    state.SetIterationTime(std::chrono::duration<double>(stop - start).count());
    rig.plant().advance(rig.period_s());
    if ((++cycle & 1023) == 0) {
      while (rig.telemetry().try_pop(sample)) {
      }
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(spec + " " + estimator);
}

}  // namespace

BENCHMARK_CAPTURE(StabilityMethod, none, std::string("none"));
BENCHMARK_CAPTURE(StabilityMethod, fixed, std::string("fixed"));
BENCHMARK_CAPTURE(StabilityMethod, adaptive, std::string("adaptive:g0=5"));
BENCHMARK_CAPTURE(StabilityMethod, tdpa, std::string("tdpa"));
BENCHMARK_CAPTURE(StabilityMethod, mbpa, std::string("mbpa"));
BENCHMARK_CAPTURE(StabilityMethod, mmbpa, std::string("mmbpa"));
BENCHMARK_CAPTURE(ControlTickWall, none, std::string("none"), std::string("bd"))->UseManualTime();
BENCHMARK_CAPTURE(ControlTickWall, tdpa, std::string("tdpa"), std::string("bd"))->UseManualTime();
BENCHMARK_CAPTURE(ControlTickWall, mmbpa, std::string("mmbpa"), std::string("bd"))->UseManualTime();
BENCHMARK_CAPTURE(ControlTickWall, tdpa_foaw, std::string("tdpa"),
                  std::string("antispike+foaw-best:n=20"))
    ->UseManualTime();
