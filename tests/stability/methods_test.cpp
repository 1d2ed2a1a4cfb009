// The stability methods on one axis, driven by an ideal position source (the
// knob follows a given path exactly; the method sees the sampled position,
// its backward difference and the force the drive held over the last
// interval), so the energy books can be checked to the joule.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/random.hpp"
#include "gearshift/stability/adaptive_damping.hpp"
#include "gearshift/stability/mbpa.hpp"
#include "gearshift/stability/method_factory.hpp"
#include "gearshift/stability/stability_filter.hpp"
#include "gearshift/stability/tdpa.hpp"

namespace gearshift::stability {
namespace {

constexpr double kPeriodS = 1e-3;
constexpr double kDeviceDamping = 0.378;                      // thesis-akd, knob-equivalent
constexpr double kColgate = 2.0 * kDeviceDamping / kPeriodS;  // 756 N/m

// A one-sided wall at x = 0 (penetration x > 0): F = -K x - B v inside.
double wall_force(double stiffness, double damping, double x, double v) {
  if (x <= 0.0) {
    return 0.0;
  }
  return -std::max(0.0, stiffness * x + damping * v);
}

struct Trace {
  std::vector<double> port_energy_j;  // -sum F_held dx, cumulative (display absorbed)
  std::vector<double> command_n;
  std::vector<double> rendered_n;
  std::vector<double> position_m;
  double max_sample_work_j{0.0};
};

// Runs `method` along the path with a drive that holds each command for
// `delay` + 1 samples later (ZOH after `delay` samples of latency).
Trace run_path(AxisMethod& method, const std::vector<double>& path_m, double stiffness,
               double damping = 0.0, int delay = 0, double period_s = kPeriodS) {
  Trace trace;
  method.reset(path_m.front());
  std::vector<double> sent(path_m.size() + 1, 0.0);
  double previous = path_m.front();
  double energy = 0.0;
  for (std::size_t n = 0; n < path_m.size(); ++n) {
    const double x = path_m[n];
    const double v = n == 0 ? 0.0 : (x - previous) / period_s;
    // Held over [n-1, n]: the command of sample n - 1 - delay.
    const long held_index = static_cast<long>(n) - 1 - delay;
    const double held = held_index >= 0 ? sent[static_cast<std::size_t>(held_index)] : 0.0;
    const double work = held * (x - previous);
    energy -= work;
    trace.max_sample_work_j = std::max(trace.max_sample_work_j, std::abs(work));
    const double rendered = wall_force(stiffness, damping, x, v);
    const AxisSample sample{x, v, rendered, held, period_s, -1};
    sent[n] = method.apply(sample);
    trace.port_energy_j.push_back(energy);
    trace.command_n.push_back(sent[n]);
    trace.rendered_n.push_back(rendered);
    trace.position_m.push_back(x);
    previous = x;
  }
  return trace;
}

// Press into the wall and back out along a raised cosine of depth `depth`
// taking `samples` samples.
std::vector<double> press_release(double depth_m, int samples) {
  std::vector<double> path;
  path.push_back(-1e-4);
  for (int n = 0; n <= samples; ++n) {
    const double phase = kTwoPi * static_cast<double>(n) / samples;
    path.push_back(-1e-4 + (depth_m + 1e-4) * 0.5 * (1.0 - std::cos(phase)));
  }
  path.push_back(-2e-4);
  return path;
}

double min_of(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

TEST(MethodSpec, EveryDocumentedNameParses) {
  for (const std::string& name : method_names()) {
    const MethodSpec spec = parse_method_spec(name, "--method");
    EXPECT_STREQ(to_string(spec.kind), name.c_str());
  }
  EXPECT_DOUBLE_EQ(parse_method_spec("fixed:b=7.5", "--method").fixed_damping_n_s_per_m, 7.5);
  const MethodSpec tdpa =
      parse_method_spec("tdpa:amax=30,vmin=0.002,cap=0.01,credit=0.3,ref=zero", "--method");
  EXPECT_DOUBLE_EQ(tdpa.tdpa.max_damping_n_s_per_m, 30.0);
  EXPECT_DOUBLE_EQ(tdpa.tdpa.velocity_floor_m_s, 0.002);
  EXPECT_DOUBLE_EQ(tdpa.tdpa.energy_cap_j, 0.01);
  EXPECT_DOUBLE_EQ(tdpa.tdpa.damping_credit_n_s_per_m, 0.3);
  EXPECT_EQ(tdpa.tdpa.reference, EnergyReference::Zero);
  const MethodSpec adaptive = parse_method_spec("adaptive:free=1,g3=9", "--method");
  EXPECT_DOUBLE_EQ(adaptive.adaptive.at(-1), 1.0);
  EXPECT_DOUBLE_EQ(adaptive.adaptive.at(3), 9.0);
  EXPECT_DOUBLE_EQ(parse_method_spec("mmbpa:cell=2e-5", "--method").mbpa.cell_width_m, 2e-5);
}

TEST(MethodSpec, BadSpecsNameTheSpecAndWhatWasExpected) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"tdp", "expected one of none, fixed, adaptive, tdpa, mbpa, mmbpa"},
      {"none:b=1", "takes no parameters"},
      {"fixed:b=-1", "b: expected a number in [0, 200] N s/m, got -1"},
      {"fixed:b=1e4", "b: expected a number in [0, 200] N s/m, got 10000"},
      {"fixed:b=nan", "b: expected a number in [0, 200] N s/m, got nan"},
      {"adaptive:g2=1e308", "g2: expected a number in [0, 200] N s/m, got 1e+308"},
      {"tdpa:amax=0", "amax: expected a number in (0, 1000] N s/m, got 0"},
      {"tdpa:credit=1e308", "credit: expected a number in [0, 10] N s/m"},
      {"tdpa:stepfrac=2", "stepfrac: expected a number in (0, 1], got 2"},
      {"fixed:c=1", "unknown key 'c'"},
      {"tdpa:amax=abc", "amax: expected a number in (0, 1000] N s/m, got 'abc'"},
      {"tdpa:ref=up", "ref must be 've' or 'zero'"},
      {"adaptive:g99=1", "g0..g15"},
      {"mmbpa:cell=0", "cell: expected a number in (0, 0.001] m, got 0"},
      {"mbpa:", "expected key=value"},
  };
  for (const auto& [spec, message] : cases) {
    try {
      parse_method_spec(spec, "--method");
      ADD_FAILURE() << spec << " was accepted";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("--method"), std::string::npos) << what;
      EXPECT_NE(what.find(message), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
}

TEST(Tdpa, ObserverOfAPassiveSpringNeverGoesNegativeAndTheControllerStaysOff) {
  // Below Colgate's stiffness with the device's damping credited, a sampled
  // spring is passive: the port energy never dips below zero, the observed
  // deficit never appears and the controller never acts.
  TdpaParams params;
  params.damping_credit_n_s_per_m = kDeviceDamping;
  Tdpa tdpa(params);
  Random rng(7);
  for (int run = 0; run < 20; ++run) {
    const double depth = rng.uniform(1e-4, 5e-3);
    const int samples = static_cast<int>(rng.uniform(20.0, 400.0));
    const Trace trace = run_path(tdpa, press_release(depth, samples), 0.9 * kColgate);
    double credited = 0.0;
    for (std::size_t n = 1; n < trace.position_m.size(); ++n) {
      const double dx = trace.position_m[n] - trace.position_m[n - 1];
      credited += kDeviceDamping * dx * dx / kPeriodS;
      EXPECT_GE(trace.port_energy_j[n] + credited, -1e-15) << "run " << run << " n " << n;
      EXPECT_DOUBLE_EQ(trace.command_n[n], trace.rendered_n[n]) << "run " << run << " n " << n;
    }
  }
}

// The controller learns of a sample's work only once the sample is over and
// acts through the drive's d cycles of latency, so against a position source
// that ignores it the port is passive up to (1 + d) samples' work (in closed
// loop the knob responds and the session tests hold it to one sample).
// The controller's slew limit (against chatter) needs a few samples to build
// its force up: contacts here last at least 40 samples. A brief impact is
// covered by the next test, without the slew limit.
TEST(Tdpa, StiffWallWithoutCreditStaysPassiveUpToTheWorkOfTheLatency) {
  Tdpa tdpa(TdpaParams{});
  Random rng(11);
  for (int run = 0; run < 50; ++run) {
    const double depth = rng.uniform(1e-4, 5e-3);
    const int samples = static_cast<int>(rng.uniform(40.0, 400.0));
    const int delay = static_cast<int>(rng.uniform(0.0, 2.99));
    const Trace trace = run_path(tdpa, press_release(depth, samples), 10.0 * kColgate, 0.0, delay);
    const double allowance = (1.0 + delay) * trace.max_sample_work_j;
    EXPECT_GE(min_of(trace.port_energy_j), -allowance) << "run " << run;
  }
}

TEST(Tdpa, BriefImpactsStayPassiveWhenTheSlewLimitIsLifted) {
  TdpaParams params;
  params.max_force_step_fraction = 1e6;
  Tdpa tdpa(params);
  Random rng(13);
  for (int run = 0; run < 50; ++run) {
    const double depth = rng.uniform(1e-4, 5e-3);
    const int samples = static_cast<int>(rng.uniform(8.0, 40.0));
    const int delay = static_cast<int>(rng.uniform(0.0, 2.99));
    const Trace trace = run_path(tdpa, press_release(depth, samples), 10.0 * kColgate, 0.0, delay);
    EXPECT_GE(min_of(trace.port_energy_j), -(1.0 + delay) * trace.max_sample_work_j)
        << "run " << run;
  }
}

TEST(Tdpa, PlainCouplingOfTheSameWallGeneratesEnergy) {
  // The control for the test above: without a method the delayed, sampled
  // wall gives back more than it took.
  NoMethod none;
  const Trace trace = run_path(none, press_release(3e-3, 100), 10.0 * kColgate, 0.0, 1);
  EXPECT_LT(trace.port_energy_j.back(), -trace.max_sample_work_j);
}

TEST(Tdpa, ActiveEnvironmentIsHeldPassiveUpToTheWorkOfTheLatency) {
  // A wall with negative damping is active by itself.
  Tdpa tdpa(TdpaParams{});
  const Trace trace =
      run_path(tdpa, press_release(4e-3, 200), 2.0 * kColgate, -0.5 * kDeviceDamping * 20.0, 1);
  EXPECT_GE(min_of(trace.port_energy_j), -2.0 * trace.max_sample_work_j);  // d = 1
  NoMethod none;
  const Trace plain =
      run_path(none, press_release(4e-3, 200), 2.0 * kColgate, -0.5 * kDeviceDamping * 20.0, 1);
  EXPECT_LT(plain.port_energy_j.back(), -plain.max_sample_work_j);
}

TEST(Tdpa, ControllerForceStepsAreBoundedBySlew) {
  TdpaParams params;
  Tdpa tdpa(params);
  const Trace trace = run_path(tdpa, press_release(4e-3, 60), 20.0 * kColgate, 0.0, 1);
  double peak = 0.0;
  for (std::size_t n = 0; n < trace.command_n.size(); ++n) {
    peak = std::max(peak, std::abs(trace.rendered_n[n]));
  }
  for (std::size_t n = 1; n < trace.command_n.size(); ++n) {
    const double pc_now = trace.command_n[n] - trace.rendered_n[n];
    const double pc_before = trace.command_n[n - 1] - trace.rendered_n[n - 1];
    const double limit = std::max(params.max_force_step_n, params.max_force_step_fraction * peak);
    EXPECT_LE(std::abs(pc_now - pc_before), limit + 1e-12) << "n " << n;
  }
}

TEST(Mbpa, PointwiseReleaseNeverExceedsThePressMemoryOfItsCell) {
  // Slow enough to cross at most one memory cell per sample: the original
  // MBPA's regime.
  MbpaParams params;
  params.modified = false;
  params.cell_width_m = 1e-5;
  params.deadband_m = 0.0;
  Mbpa mbpa(params);
  const double stiffness = 10.0 * kColgate;
  const Trace trace = run_path(mbpa, press_release(2e-3, 1200), stiffness, 0.0, 0);
  // Memory per cell: the held force when the press first entered it.
  // Cells count from the first sample in contact.
  std::size_t first = 0;
  while (trace.rendered_n[first] == 0.0) {
    ++first;
  }
  const double origin = trace.position_m[first];
  std::vector<double> memory(400, -1.0);
  double deepest = origin - 1.0;
  // The first sample in contact is depth 0; the interval after it is the
  // first to cross cells.
  for (std::size_t n = first + 1; n < trace.position_m.size(); ++n) {
    const double x = trace.position_m[n];
    const double held = -trace.command_n[n - 1];
    const auto cell = static_cast<std::size_t>(std::max(0.0, x - origin) / params.cell_width_m);
    if (x > deepest) {
      // Press branch unchanged.
      EXPECT_DOUBLE_EQ(trace.command_n[n], trace.rendered_n[n]) << "n " << n;
      if (memory[cell] < 0.0) {
        memory[cell] = held;
      }
      deepest = x;
    } else if (trace.rendered_n[n] != 0.0 && x < trace.position_m[n - 1] && memory[cell] >= 0.0) {
      EXPECT_LE(-trace.command_n[n], memory[cell] + 1e-12) << "n " << n;
    }
  }
}

TEST(Mbpa, ModifiedFormStaysPassiveWhenManyCellsAreCrossedPerSample) {
  // Random press / partial release / re-press paths at 0.1 to 20 cells per
  // sample, with one sample of command delay.
  MbpaParams params;
  params.modified = true;
  params.delay_cycles = 1;
  Random rng(5);
  for (int run = 0; run < 200; ++run) {
    Mbpa mbpa(params);
    std::vector<double> path{-1e-5};
    double x = -1e-5;
    for (int leg = 0; leg < 5; ++leg) {
      const double target = leg == 4 ? -1e-4 : rng.uniform(2e-4, 4e-3);
      const double cells_per_sample = std::exp(rng.uniform(std::log(0.1), std::log(20.0)));
      const double step = cells_per_sample * params.cell_width_m;
      while (std::abs(target - x) > step) {
        x += target > x ? step : -step;
        path.push_back(x);
      }
    }
    const double stiffness = rng.uniform(2.0, 40.0) * kColgate;
    const Trace trace = run_path(mbpa, path, stiffness, 0.0, 1);
    EXPECT_GE(min_of(trace.port_energy_j), -trace.max_sample_work_j) << "run " << run;
  }
}

TEST(Mbpa, ModifiedFormLeavesTheFirstPressUnchanged) {
  MbpaParams params;
  params.delay_cycles = 1;
  Mbpa mbpa(params);
  const Trace trace = run_path(mbpa, press_release(3e-3, 80), 10.0 * kColgate, 0.0, 1);
  double deepest = -1.0;
  for (std::size_t n = 0; n < trace.position_m.size(); ++n) {
    if (trace.position_m[n] > deepest) {
      EXPECT_DOUBLE_EQ(trace.command_n[n], trace.rendered_n[n]) << "n " << n;
      deepest = trace.position_m[n];
    }
  }
}

TEST(Mbpa, MemoryClearsWhenTheContactEnds) {
  Mbpa mbpa(MbpaParams{});
  run_path(mbpa, press_release(2e-3, 100), 5.0 * kColgate);
  EXPECT_FALSE(mbpa.in_contact());
  EXPECT_DOUBLE_EQ(mbpa.memory_n(1e-3), 0.0);
}

TEST(AdaptiveDamping, UsesTheDampingOfTheRenderersContext) {
  AdaptiveDampingTable table;
  table.free_n_s_per_m = 1.0;
  table.per_context_n_s_per_m[2] = 8.0;
  AdaptiveDamping method(table);
  EXPECT_DOUBLE_EQ(method.apply({0.0, 0.1, 3.0, 0.0, kPeriodS, 2}), 3.0 - 0.8);
  EXPECT_DOUBLE_EQ(method.apply({0.0, 0.1, 3.0, 0.0, kPeriodS, -1}), 3.0 - 0.1);
  EXPECT_DOUBLE_EQ(method.apply({0.0, 0.1, 3.0, 0.0, kPeriodS, 99}), 3.0 - 0.1);
}

TEST(DampingFit, RecoversDampingAndStiffnessFromNoisyDifferences) {
  Random rng(3);
  std::vector<double> x;
  std::vector<double> v;
  std::vector<double> f;
  const double damping = 6.5;
  const double stiffness = 2500.0;
  for (int n = 0; n < 3000; ++n) {
    const double t = n * kPeriodS;
    const double position = 0.004 * std::sin(7.0 * t) + 0.001 * std::sin(31.0 * t);
    const double velocity = 0.028 * std::cos(7.0 * t) + 0.031 * std::cos(31.0 * t);
    x.push_back(position);
    v.push_back(velocity);
    f.push_back(-stiffness * position - damping * velocity + rng.uniform(-0.002, 0.002));
  }
  const DampingFit fit = fit_damping(x, v, f);
  EXPECT_NEAR(fit.damping_n_s_per_m, damping, 0.02 * damping);
  EXPECT_NEAR(fit.stiffness_n_per_m, stiffness, 0.02 * stiffness);
  EXPECT_GT(fit.r_squared, 0.9);
  EXPECT_EQ(
      fit_damping(std::vector<double>{1.0}, std::vector<double>{1.0}, std::vector<double>{1.0})
          .samples,
      0U);
}

TEST(AxisStabilityFilter, RunsAnIndependentMethodOnEachAxis) {
  auto filter = make_stability_filter(parse_method_spec("none", "--method"),
                                      parse_method_spec("fixed:b=10", "--method"), {}, {});
  EXPECT_STREQ(filter->name(), "none/fixed");
  StabilityInput input;
  input.knob.velocity_m_s = {0.2, 0.3};
  input.rendered_force_n = {1.0, 1.0};
  const Vec2 out = filter->apply(input);
  EXPECT_DOUBLE_EQ(out.x, 1.0);
  EXPECT_DOUBLE_EQ(out.y, 1.0 - 3.0);
  auto same = make_stability_filter(parse_method_spec("tdpa", "--method"),
                                    parse_method_spec("tdpa", "--method"), {}, {});
  EXPECT_STREQ(same->name(), "tdpa");
}

}  // namespace
}  // namespace gearshift::stability
