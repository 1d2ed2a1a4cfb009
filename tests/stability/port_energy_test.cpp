// Port-energy test and Z-width harness (docs/stability.md). Expected values
// come from the closed-form frequency-domain analysis written out in this file
// (it does not call the harness), from the analytic lines of the literature,
// or from an independent Python implementation run during development.
#include "gearshift/stability/port_energy.hpp"

#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/stability/passivity_check.hpp"

namespace gearshift::stability {
namespace {
// Its own namespace: in a unity build this file shares a translation unit.
namespace port_energy_test {

constexpr double kPi = 3.14159265358979323846;
// thesis-akd knob-equivalent damping: 0.02 N m s/rad over (0.23 m)^2 = 0.378 N s/m.
constexpr double kKnobDamping = 0.02 / (0.23 * 0.23);
// The device of that independent Python run (whose table we can compare to).
constexpr double kNotesDamping = 0.05;
constexpr double kRateHz = 1000.0;
// Bisection tolerance in the tests: 50x finer than the 5 % acceptance band.
constexpr double kSearchTolerance = 1e-3;

AxisMethodFactory no_method() {
  return [] { return std::make_unique<NoMethod>(); };
}

AxisMethodFactory fixed_damping(double damping) {
  return [damping] { return std::make_unique<FixedDamping>(damping); };
}

PortEnergyConfig device(double b, int delay_cycles = 0) {
  PortEnergyConfig config;
  config.device_damping_n_s_per_m = b;
  config.rate_hz = kRateHz;
  config.delay_cycles = delay_cycles;
  return config;
}

double colgate_line(double b, double damping) { return 2.0 * (b - std::abs(damping)) * kRateHz; }
double gil_line(double b, double damping) { return 2.0 * (b + damping) * kRateHz; }

// Closed-form largest passive K of the wall K + B (1 - z^-1)/T behind a ZOH
// with d samples of delay, over the given frequencies (theta = w T): per
// sample, dissipation D(theta) >= Re{e^{-j d theta} (1 - e^{-j theta}) H}, with
// D = 2 b (1 - cos theta)/T for piecewise-linear motion and b theta^2 / T for a
// smooth sinusoid (derivation at the top of port_energy.cpp).
double closed_form_limit(double b, double damping, int delay, bool smooth,
                         const std::vector<double>& frequencies_hz) {
  const double period = 1.0 / kRateHz;
  double best = std::numeric_limits<double>::infinity();
  for (const double f : frequencies_hz) {
    const double theta = 2.0 * kPi * f * period;
    const std::complex<double> back = 1.0 - std::polar(1.0, -theta);
    const std::complex<double> lag = std::polar(1.0, -delay * theta);
    const double dissipation =
        smooth ? b * theta * theta / period : 2.0 * b * (1.0 - std::cos(theta)) / period;
    const double spring_gain = std::real(lag * back);
    const double damper_work = std::real(lag * back * back) * damping / period;
    if (spring_gain > 0.0) best = std::min(best, (dissipation - damper_work) / spring_gain);
  }
  return best;
}

double max_k(const PortEnergyHarness& harness, ZWidthCriterion criterion, double damping) {
  const StiffnessLimit limit = harness.max_passive_stiffness(
      criterion, damping, harness.default_stiffness_ceiling_n_per_m(), kSearchTolerance);
  EXPECT_TRUE(limit.bounded);
  EXPECT_TRUE(limit.feasible);
  return limit.stiffness_n_per_m;
}

// --- Colgate reproduction --------------------------------------------------

TEST(ColgateReproduction, PiecewiseLinearPassiveStiffnessIsWithinFivePercentOfColgateLine) {
  for (const double b : {kKnobDamping, kNotesDamping}) {
    const PortEnergyHarness harness(device(b), no_method());
    for (const double ratio : {0.0, 0.2, 0.4}) {
      const double damping = ratio * b;
      const double measured = max_k(harness, ZWidthCriterion::Passivity, damping);
      const double line = colgate_line(b, damping);
      std::printf("[colgate] b=%.4f B=%.1fb  K_max=%.2f  2(b-|B|)/T=%.2f  ratio=%.5f\n", b, ratio,
                  measured, line, measured / line);
      EXPECT_NEAR(measured / line, 1.0, 0.05) << "b = " << b << ", B = " << ratio << " b";
    }
  }
}

TEST(ColgateReproduction, SmoothExcitationStableStiffnessIsWithinFivePercentOfGilLine) {
  // B in {0, 0.2 b}; for B = 0.4 b see the next test.
  for (const double b : {kKnobDamping, kNotesDamping}) {
    const PortEnergyHarness harness(device(b), no_method());
    for (const double ratio : {0.0, 0.2}) {
      const double damping = ratio * b;
      const double measured = max_k(harness, ZWidthCriterion::Stability, damping);
      const double line = gil_line(b, damping);
      std::printf("[gil] b=%.4f B=%.1fb  K_max=%.2f  2(b+B)/T=%.2f  ratio=%.5f\n", b, ratio,
                  measured, line, measured / line);
      EXPECT_NEAR(measured / line, 1.0, 0.05) << "b = " << b << ", B = " << ratio << " b";
    }
  }
}

// 2 (b + B)/T within 5 % at B = 0.4 b, as for 0 and 0.2 b above: up to
// 0.98 Nyquist that is out of reach for any correct smooth-sinusoid test: the
// energy balance at theta = w T gives K <= [b theta^2/(1 - cos theta) + 2 B cos
// theta]/T, which equals 2 (b + B)/T at DC but has its minimum near theta =
// 1.75 rad for B = 0.4 b, 12 % lower (the Python run found 122.8,
// not 140, for b = 0.05: not a grid limit). The test pins the measured value
// to that closed form and records the shortfall.
TEST(ColgateReproduction, SmoothExcitationAtPointFourBFollowsTheClosedFormBelowGilLine) {
  for (const double b : {kKnobDamping, kNotesDamping}) {
    const PortEnergyHarness harness(device(b), no_method());
    const double damping = 0.4 * b;
    const double measured = max_k(harness, ZWidthCriterion::Stability, damping);
    const double closed_form =
        closed_form_limit(b, damping, 0, /*smooth=*/true, harness.frequencies_hz());
    const double line = gil_line(b, damping);
    std::printf("[gil 0.4b] b=%.4f K_max=%.2f closed-form=%.2f 2(b+B)/T=%.2f ratio=%.5f\n", b,
                measured, closed_form, line, measured / line);
    EXPECT_NEAR(measured / closed_form, 1.0, 0.01);
    EXPECT_LT(measured / line, 0.95);
  }
  // The Python run's own number, from an independent implementation.
  const PortEnergyHarness notes(device(kNotesDamping), no_method());
  EXPECT_NEAR(max_k(notes, ZWidthCriterion::Stability, 0.4 * kNotesDamping), 122.8, 0.02 * 122.8);
}

// Why Gil et al.'s line is a stability line: a device closes its loop on the
// wall at w = sqrt(K / m), far below Nyquist, where the smooth energy balance
// tends to 2 (b + B)/T. thesis-akd (data/devices/thesis-akd.toml, assumptions):
// J = 0.005 + 10^2 (2.2e-5 + 5e-6) = 0.0077 kg m^2 at the joint, 0.146 kg at a
// 0.23 m knob; at K = 1000 N/m, w = 83 rad/s = 13 Hz = 0.026 Nyquist at 1 kHz
// (a hand only adds mass). A band up to 0.1 Nyquist keeps a factor 4 margin.
TEST(ColgateReproduction, SmoothExcitationBelowATenthOfNyquistFollowsGilLineForAllThreeDampings) {
  for (const double b : {kKnobDamping, kNotesDamping}) {
    PortEnergyConfig config = device(b);
    config.max_fraction_of_nyquist = 0.1;
    const PortEnergyHarness harness(config, no_method());
    for (const double ratio : {0.0, 0.2, 0.4}) {
      const double damping = ratio * b;
      const double measured = max_k(harness, ZWidthCriterion::Stability, damping);
      const double line = gil_line(b, damping);
      std::printf("[gil band 0.1] b=%.4f B=%.1fb K_max=%.2f 2(b+B)/T=%.2f ratio=%.5f\n", b, ratio,
                  measured, line, measured / line);
      EXPECT_NEAR(measured / line, 1.0, 0.05);
    }
  }
}

// Within +-2 % for B < 0 too; DC binds there.
TEST(ColgateReproduction, PiecewiseLinearIsWithinTwoPercentOfColgateForNegativeDampingToo) {
  const PortEnergyHarness harness(device(kKnobDamping), no_method());
  for (const double ratio : {-0.4, -0.2, 0.0, 0.2, 0.4}) {
    const double damping = ratio * kKnobDamping;
    const double measured = max_k(harness, ZWidthCriterion::Passivity, damping);
    EXPECT_NEAR(measured / colgate_line(kKnobDamping, damping), 1.0, 0.02) << "B/b = " << ratio;
  }
}

TEST(ColgateReproduction, SmoothExcitationAllowsMoreStiffnessThanWorstCaseWhenDampingIsPositive) {
  const PortEnergyHarness harness(device(kKnobDamping), no_method());
  const double damping = 0.2 * kKnobDamping;
  EXPECT_GT(max_k(harness, ZWidthCriterion::Stability, damping),
            1.3 * max_k(harness, ZWidthCriterion::Passivity, damping));
}

// --- Energy bookkeeping ---------------------------------------------------

TEST(PortEnergy, SpringEnergyMatchesTheClosedFormOverWholePeriods) {
  // B = 0, piecewise-linear: E = (b/T - K/2) sum dx^2 exactly from reset over
  // whole periods, and sum dx^2 = L A^2 (1 - cos theta).
  const PortEnergyConfig config = device(kKnobDamping);
  const PortEnergyHarness harness(config, no_method());
  const double samples = config.samples_per_window * config.windows;
  for (const double f : {1.0, 37.0, 250.0, 490.0}) {
    for (const double k : {300.0, 756.0, 1200.0}) {
      const PortEnergyResult r = harness.energy(ZWidthCriterion::Passivity, k, 0.0, f);
      const double theta = 2.0 * kPi * f / kRateHz;
      const double sum_dx2 =
          samples * config.amplitude_m * config.amplitude_m * (1 - std::cos(theta));
      const double expected = (kKnobDamping * kRateHz - 0.5 * k) * sum_dx2;
      EXPECT_DOUBLE_EQ(r.frequency_hz, f);
      EXPECT_NEAR(r.source_energy_j, expected, 1e-9 * std::abs(r.gross_energy_j)) << f << " " << k;
      EXPECT_NEAR(r.damping_dissipation_j, kKnobDamping * kRateHz * sum_dx2,
                  1e-12 * kKnobDamping * kRateHz * sum_dx2);
    }
  }
}

TEST(PortEnergy, SmoothDampingIntegralIsExact) {
  // integral of b (A w cos w t)^2 over whole periods = b A^2 w^2 L T / 2.
  const PortEnergyConfig config = device(kKnobDamping);
  const PortEnergyHarness harness(config, no_method());
  const double duration = config.samples_per_window * config.windows / kRateHz;
  for (const double f : {3.0, 333.0, 489.0}) {
    const PortEnergyResult r = harness.energy(ZWidthCriterion::Stability, 100.0, 0.0, f);
    const double w = 2.0 * kPi * f;
    const double expected =
        kKnobDamping * config.amplitude_m * config.amplitude_m * w * w * duration / 2.0;
    EXPECT_NEAR(r.damping_dissipation_j, expected, 1e-9 * expected);
  }
}

TEST(PortEnergy, SmoothFrictionIntegralIsFourAmplitudesPerPeriod) {
  PortEnergyConfig config = device(0.0);
  config.coulomb_friction_n = 0.2;
  const PortEnergyHarness harness(config, no_method());
  const double duration = config.samples_per_window * config.windows / kRateHz;
  for (const double f : {7.0, 480.0}) {
    const PortEnergyResult r = harness.energy(ZWidthCriterion::Stability, 0.0, 0.0, f);
    const double expected = 0.2 * 4.0 * config.amplitude_m * f * duration;
    EXPECT_NEAR(r.friction_dissipation_j, expected, 1e-9 * expected);
    EXPECT_NEAR(r.source_energy_j, expected, 1e-9 * expected);  // no force: E = friction
  }
}

TEST(PortEnergy, PassiveBelowAndActiveAboveTheLineAtEveryFrequency) {
  // B = 0: the margin b - K T/2 does not depend on frequency.
  const PortEnergyHarness harness(device(kKnobDamping), no_method());
  const double line = colgate_line(kKnobDamping, 0.0);
  for (const double f : harness.frequencies_hz()) {
    EXPECT_GT(harness.energy(ZWidthCriterion::Passivity, 0.97 * line, 0.0, f).source_energy_j, 0.0);
    EXPECT_LT(harness.energy(ZWidthCriterion::Passivity, 1.03 * line, 0.0, f).source_energy_j, 0.0);
  }
  EXPECT_TRUE(harness.is_passive(ZWidthCriterion::Passivity, 0.97 * line, 0.0).passive);
  const PassivityVerdict active = harness.is_passive(ZWidthCriterion::Passivity, 1.03 * line, 0.0);
  EXPECT_FALSE(active.passive);
  EXPECT_LT(active.worst_energy_ratio, 0.0);
}

TEST(PortEnergy, PositiveDampingIsActiveNearNyquistFirst) {
  // B > 0 binds at Nyquist: just above Colgate's line the top frequency is
  // active while the lowest is still passive.
  const PortEnergyHarness harness(device(kKnobDamping), no_method());
  const double damping = 0.4 * kKnobDamping;
  const double k = 1.02 * colgate_line(kKnobDamping, damping);
  const std::vector<double> f = harness.frequencies_hz();
  EXPECT_LT(harness.energy(ZWidthCriterion::Passivity, k, damping, f.back()).source_energy_j, 0.0);
  EXPECT_GT(harness.energy(ZWidthCriterion::Passivity, k, damping, f.front()).source_energy_j, 0.0);
}

// --- The method interface ---------------------------------------------------

struct Recording {
  std::vector<AxisSample> samples;
  std::vector<double> commands;
};

// Returns F_VE plus a small per-sample offset so every command is distinct.
class SpyMethod final : public AxisMethod {
 public:
  explicit SpyMethod(Recording* recording) : recording_(recording) {}
  void reset(double /*position_m*/) noexcept override {
    recording_->samples.clear();
    recording_->commands.clear();
  }
  double apply(const AxisSample& sample) noexcept override {
    const double command =
        sample.rendered_force_n + 1e-3 * static_cast<double>(recording_->commands.size());
    recording_->samples.push_back(sample);  // capacity reserved by the test
    recording_->commands.push_back(command);
    return command;
  }
  const char* name() const noexcept override { return "spy"; }

 private:
  Recording* recording_;
};

TEST(PortEnergy, MethodSeesQuantizedPositionBackwardDifferenceAndTheDelayedHeldForce) {
  for (const int delay : {0, 1, 3}) {
    Recording recording;
    recording.samples.reserve(4096);
    recording.commands.reserve(4096);
    PortEnergyConfig config = device(kKnobDamping, delay);
    config.resolution_m = 1e-4;
    const PortEnergyHarness harness(
        config, [&recording] { return std::make_unique<SpyMethod>(&recording); });
    EXPECT_EQ(harness.method_name(), "spy");
    const double k = 500.0;
    const double damping = 0.1;
    harness.energy(ZWidthCriterion::Passivity, k, damping, 40.0);
    const std::vector<AxisSample>& s = recording.samples;
    ASSERT_EQ(s.size(), static_cast<std::size_t>(config.samples_per_window * config.windows));
    for (std::size_t n = 0; n < s.size(); ++n) {
      const double counts = s[n].position_m / config.resolution_m;
      EXPECT_NEAR(counts, std::round(counts), 1e-6);
      const double expected_velocity =
          n == 0 ? 0.0 : (s[n].position_m - s[n - 1].position_m) * kRateHz;
      EXPECT_DOUBLE_EQ(s[n].velocity_m_s, expected_velocity);
      EXPECT_DOUBLE_EQ(s[n].rendered_force_n, -k * s[n].position_m - damping * expected_velocity);
      // Held over [n-1, n]: the command of sample n-1-d (none yet: 0).
      const long long source = static_cast<long long>(n) - 1 - delay;
      const double expected_held =
          source >= 0 ? recording.commands[static_cast<std::size_t>(source)] : 0.0;
      EXPECT_DOUBLE_EQ(s[n].held_force_n, expected_held) << "n = " << n << ", d = " << delay;
      EXPECT_DOUBLE_EQ(s[n].dt_s, 1.0 / kRateHz);
      EXPECT_EQ(s[n].context, -1);
    }
  }
}

TEST(PortEnergy, FixedDampingReproducesTheWallsOwnDampingLines) {
  const PortEnergyHarness plain(device(kKnobDamping), no_method());
  for (const double ratio : {0.2, 0.4}) {
    const double damping = ratio * kKnobDamping;
    const PortEnergyHarness fixed(device(kKnobDamping), fixed_damping(damping));
    EXPECT_STREQ(fixed.method_name().c_str(), "fixed");
    for (const ZWidthCriterion criterion :
         {ZWidthCriterion::Passivity, ZWidthCriterion::Stability}) {
      const double with_method = max_k(fixed, criterion, 0.0);
      const double with_wall = max_k(plain, criterion, damping);
      EXPECT_NEAR(with_method, with_wall, kSearchTolerance * with_wall)
          << criterion_name(criterion) << " B = " << ratio << " b";
    }
    const PortEnergyResult a = fixed.energy(ZWidthCriterion::Passivity, 400.0, 0.0, 450.0);
    const PortEnergyResult b = plain.energy(ZWidthCriterion::Passivity, 400.0, damping, 450.0);
    EXPECT_NEAR(a.source_energy_j, b.source_energy_j, 1e-12 * b.gross_energy_j);
  }
}

// --- Delay --------------------------------------------------------------------

TEST(PortEnergy, OneCycleOfDelayLowersThePassiveStiffness) {
  const PortEnergyHarness undelayed(device(kKnobDamping, 0), no_method());
  const PortEnergyHarness delayed(device(kKnobDamping, 1), no_method());
  for (const double ratio : {0.0, 0.2, 0.4}) {
    const double damping = ratio * kKnobDamping;
    const double k0 = max_k(undelayed, ZWidthCriterion::Passivity, damping);
    const double k1 = max_k(delayed, ZWidthCriterion::Passivity, damping);
    PassivityQuery query{kKnobDamping, kRateHz, 0.0, damping};
    query.delay_cycles = 1;
    const double rule_of_thumb = check_passivity(query).delay_max_stiffness_n_per_m;
    const double closed_form =
        closed_form_limit(kKnobDamping, damping, 1, false, delayed.frequencies_hz());
    std::printf(
        "[delay d=1] B=%.1fb K_max=%.2f (d=0: %.2f, ratio %.4f) rule of thumb %.2f "
        "(measured/rule %.4f) closed form %.2f\n",
        ratio, k1, k0, k1 / k0, rule_of_thumb, k1 / rule_of_thumb, closed_form);
    EXPECT_LT(k1, k0);
    EXPECT_NEAR(k1 / closed_form, 1.0, 0.01);
    // The rule of thumb never overstates the delayed passive K here.
    EXPECT_GE(k1, 0.99 * rule_of_thumb);
  }
  // With B = 0 the delayed limit binds at DC, where the rule of thumb
  // b > K (T/2 + d T) is exact: (cos d theta - cos (d+1) theta)/(1 - cos
  // theta) -> 2 d + 1 as theta -> 0.
  const double k1 = max_k(delayed, ZWidthCriterion::Passivity, 0.0);
  EXPECT_NEAR(k1 / (kKnobDamping / (1.5 / kRateHz)), 1.0, 0.02);
}

// --- Quantization and Coulomb friction (Abbott & Okamura 2005) --------------

TEST(PortEnergy, QuantizationDitherChangesSignAtTwiceFrictionOverResolution) {
  // b = 0, f_c = 0.1 N, Delta = 0.1 mm: a dither of half a count across the
  // count boundary at x = 0 (floor quantization). Abbott & Okamura: K < 2 f_c/Delta = 2000 N/m.
  PortEnergyConfig config = device(0.0);
  config.coulomb_friction_n = 0.1;
  config.resolution_m = 1e-4;
  config.amplitude_m = 0.5e-4;
  config.center_m = 0.0;
  const PortEnergyHarness harness(config, no_method());
  PassivityQuery query{0.0, kRateHz, 0.0, 0.0, config.coulomb_friction_n, config.resolution_m};
  const double bound = check_passivity(query).quantization_max_stiffness_n_per_m;
  EXPECT_DOUBLE_EQ(bound, 2000.0);
  const double measured = max_k(harness, ZWidthCriterion::Passivity, 0.0);
  std::printf("[quantization] K_max=%.2f  2 f_c/Delta=%.2f ratio=%.5f\n", measured, bound,
              measured / bound);
  EXPECT_NEAR(measured / bound, 1.0, 0.05);
  EXPECT_TRUE(harness.is_passive(ZWidthCriterion::Passivity, 0.95 * bound, 0.0).passive);
  EXPECT_FALSE(harness.is_passive(ZWidthCriterion::Passivity, 1.05 * bound, 0.0).passive);
}

// --- Search edge cases --------------------------------------------------------

class ZeroForceMethod final : public AxisMethod {
 public:
  void reset(double /*position_m*/) noexcept override {}
  double apply(const AxisSample& /*sample*/) noexcept override { return 0.0; }
  const char* name() const noexcept override { return "zero"; }
};

TEST(PortEnergy, MethodPassiveAtEveryStiffnessReportsTheCeilingUnbounded) {
  const PortEnergyHarness harness(device(kKnobDamping),
                                  [] { return std::make_unique<ZeroForceMethod>(); });
  const StiffnessLimit limit =
      harness.max_passive_stiffness(ZWidthCriterion::Passivity, 0.0, 5.0e4, kSearchTolerance);
  EXPECT_FALSE(limit.bounded);
  EXPECT_TRUE(limit.feasible);
  EXPECT_DOUBLE_EQ(limit.stiffness_n_per_m, 5.0e4);
  ZWidthOptions options;
  options.criterion = ZWidthCriterion::Stability;
  options.damping_values_n_s_per_m = {0.0, 0.1};
  options.stiffness_ceiling_n_per_m = 5.0e4;
  for (const ZWidthPoint& p : harness.zwidth(options)) EXPECT_FALSE(p.bounded);
}

TEST(PortEnergy, DampingAboveDeviceDampingIsActiveEvenWithoutStiffness) {
  const PortEnergyHarness harness(device(kKnobDamping), no_method());
  const StiffnessLimit limit = harness.max_passive_stiffness(
      ZWidthCriterion::Passivity, 1.5 * kKnobDamping, 1.0e4, kSearchTolerance);
  EXPECT_FALSE(limit.feasible);
  EXPECT_DOUBLE_EQ(limit.stiffness_n_per_m, 0.0);
}

// Pushes 1 N along the motion during the second sample only: a bounded leak
// of one sample's work, like a TDPA observer that learns a sample's work late.
class OneKickMethod final : public AxisMethod {
 public:
  void reset(double /*position_m*/) noexcept override { samples_ = 0; }
  double apply(const AxisSample& sample) noexcept override {
    return sample.rendered_force_n + (samples_++ == 1 ? 1.0 : 0.0);
  }
  const char* name() const noexcept override { return "kick"; }

 private:
  int samples_{0};
};

TEST(PortEnergy, WorkAllowanceForgivesOneSamplesLeakButNotAGrowingDeficit) {
  PortEnergyConfig config = device(0.0);  // no dissipation: the kick is all that counts
  const auto kick = [] { return std::make_unique<OneKickMethod>(); };
  EXPECT_FALSE(
      PortEnergyHarness(config, kick).is_passive(ZWidthCriterion::Passivity, 0, 0).passive);
  config.work_allowance_samples = 1.0;
  EXPECT_TRUE(PortEnergyHarness(config, kick).is_passive(ZWidthCriterion::Passivity, 0, 0).passive);
  // A plain wall 5 % above Colgate's line loses energy every period: still active.
  PortEnergyConfig damped = device(kKnobDamping);
  damped.work_allowance_samples = 1.0;
  const PortEnergyHarness plain(damped, no_method());
  EXPECT_FALSE(plain.is_passive(ZWidthCriterion::Passivity, 1.05 * colgate_line(kKnobDamping, 0), 0)
                   .passive);
}

// --- Z-width --------------------------------------------------------------------

TEST(ZWidth, DefaultGridHasSixteenDampingsFromZeroAndFollowsTheClosedForm) {
  const PortEnergyHarness harness(device(kKnobDamping), no_method());
  for (const ZWidthCriterion criterion : {ZWidthCriterion::Passivity, ZWidthCriterion::Stability}) {
    ZWidthOptions options;
    options.criterion = criterion;
    options.relative_tolerance = kSearchTolerance;
    const std::vector<ZWidthPoint> points = harness.zwidth(options);
    ASSERT_GE(points.size(), 15u);
    EXPECT_DOUBLE_EQ(points.front().damping_n_s_per_m, 0.0);
    const bool smooth = criterion == ZWidthCriterion::Stability;
    for (const ZWidthPoint& p : points) {
      const double b = p.damping_n_s_per_m;
      EXPECT_NEAR(p.passivity_line_n_per_m, colgate_line(kKnobDamping, b), 1e-9);
      EXPECT_NEAR(p.stability_line_n_per_m, gil_line(kKnobDamping, b), 1e-9);
      EXPECT_DOUBLE_EQ(p.analytic_stiffness_n_per_m,
                       smooth ? p.stability_line_n_per_m : p.passivity_line_n_per_m);
      EXPECT_TRUE(p.bounded);
      const double expected =
          closed_form_limit(kKnobDamping, b, 0, smooth, harness.frequencies_hz());
      // Absolute band: near B = b the line itself goes to 0.
      EXPECT_NEAR(p.max_stiffness_n_per_m, expected, 0.005 * colgate_line(kKnobDamping, 0.0))
          << criterion_name(criterion) << " B = " << b;
    }
  }
}

TEST(ZWidth, FifteenByTenGridClassificationAgreesWithColgatesCondition) {
  const PortEnergyHarness harness(device(kKnobDamping), no_method());
  const std::vector<double> dampings = default_damping_grid(kKnobDamping, 15, 1.0);
  const double line0 = colgate_line(kKnobDamping, 0.0);
  const std::vector<double> stiffnesses = log_spaced(0.05 * line0, 2.0 * line0, 10);
  const std::vector<GridPoint> grid =
      harness.classify_grid(ZWidthCriterion::Passivity, stiffnesses, dampings);
  ASSERT_EQ(grid.size(), 150u);
  int passive = 0;
  int checked = 0;
  for (const GridPoint& p : grid) {
    // b >= K T/2 + B |cos theta_max|; skip points within 1 % of 2 b / T of the line.
    const double limit =
        closed_form_limit(kKnobDamping, p.damping_n_s_per_m, 0, false, harness.frequencies_hz());
    if (std::abs(p.stiffness_n_per_m - limit) < 0.01 * line0) continue;
    ++checked;
    EXPECT_EQ(p.passive, p.stiffness_n_per_m < limit)
        << "K = " << p.stiffness_n_per_m << ", B = " << p.damping_n_s_per_m;
    EXPECT_EQ(p.passive, p.worst_energy_ratio >= 0.0);
    passive += p.passive ? 1 : 0;
  }
  EXPECT_GT(checked, 140);
  EXPECT_GT(passive, 20);  // both classes are populated
  EXPECT_LT(passive, checked - 20);
}

// --- CSV ----------------------------------------------------------------------

std::filesystem::path scratch(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "gearshift_port_energy_test";
  std::filesystem::create_directories(dir);
  return dir / name;
}

TEST(ZWidthCsv, WritesCommentedHeaderAndOneRowPerPointWithoutLeavingAPartialFile) {
  const PortEnergyHarness harness(device(kKnobDamping), no_method());
  ZWidthTable table;
  table.method = harness.method_name();
  table.criterion = ZWidthCriterion::Passivity;
  table.config = harness.config();
  ZWidthOptions options;
  options.criterion = ZWidthCriterion::Passivity;
  options.damping_values_n_s_per_m = {0.0, 0.1};
  options.relative_tolerance = 1e-2;
  table.boundary = harness.zwidth(options);
  table.grid = harness.classify_grid(ZWidthCriterion::Passivity, {100.0, 1000.0}, {0.0, 0.1});
  const std::filesystem::path path = scratch("zwidth.csv");
  std::filesystem::remove(path);
  write_zwidth_csv(path.string(), table);
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".partial"));
  std::ifstream in(path);
  std::string line;
  int comments = 0;
  int boundary = 0;
  int grid = 0;
  bool header = false;
  while (std::getline(in, line)) {
    if (line.rfind("#", 0) == 0) {
      EXPECT_FALSE(header) << "comment after the header row";
      ++comments;
    } else if (line.rfind("kind,", 0) == 0) {
      header = true;
    } else if (line.rfind("boundary,", 0) == 0) {
      ++boundary;
    } else if (line.rfind("grid,", 0) == 0) {
      ++grid;
    } else {
      ADD_FAILURE() << "unexpected line: " << line;
    }
  }
  EXPECT_TRUE(header);
  EXPECT_GT(comments, 5);
  EXPECT_EQ(boundary, 2);
  EXPECT_EQ(grid, 4);
  std::filesystem::remove(path);
}

TEST(ZWidthCsv, UnwritablePathThrowsInputErrorNamingThePath) {
  ZWidthTable table;
  table.config = device(kKnobDamping);
  const std::string missing_dir = scratch("no_such_dir").string() + "/zwidth.csv";
  try {
    write_zwidth_csv(missing_dir, table);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& error) {
    EXPECT_EQ(error.where(), missing_dir);
  }
  // A directory in the way: the rename fails and the partial file is removed.
  const std::filesystem::path blocked = scratch("blocked.csv");
  std::filesystem::create_directories(blocked / "child");
  EXPECT_THROW(write_zwidth_csv(blocked.string(), table), InputError);
  EXPECT_FALSE(std::filesystem::exists(blocked.string() + ".partial"));
  EXPECT_TRUE(std::filesystem::is_directory(blocked));
  std::filesystem::remove_all(blocked);
}

// --- Validation -------------------------------------------------------------------

std::string where_of_config(const PortEnergyConfig& config) {
  try {
    const PortEnergyHarness harness(config, no_method());
  } catch (const InputError& error) {
    return error.where();
  }
  return "(no error)";
}

TEST(PortEnergy, RejectsBadConfigNamingTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const PortEnergyConfig good = device(kKnobDamping);
  EXPECT_EQ(where_of_config(good), "(no error)");
  PortEnergyConfig c = good;
  c.device_damping_n_s_per_m = -1.0;
  EXPECT_EQ(where_of_config(c), "device_damping_n_s_per_m");
  c = good;
  c.rate_hz = nan;
  EXPECT_EQ(where_of_config(c), "rate_hz");
  c = good;
  c.coulomb_friction_n = -0.1;
  EXPECT_EQ(where_of_config(c), "coulomb_friction_n");
  c = good;
  c.resolution_m = -1e-6;
  EXPECT_EQ(where_of_config(c), "resolution_m");
  c = good;
  c.delay_cycles = -1;
  EXPECT_EQ(where_of_config(c), "delay_cycles");
  c = good;
  c.amplitude_m = 0.0;
  EXPECT_EQ(where_of_config(c), "amplitude_m");
  c = good;
  c.samples_per_window = 2;
  EXPECT_EQ(where_of_config(c), "samples_per_window");
  c = good;
  c.windows = 0;
  EXPECT_EQ(where_of_config(c), "windows");
  c = good;
  c.max_fraction_of_nyquist = 1.0;
  EXPECT_EQ(where_of_config(c), "max_fraction_of_nyquist");
  c = good;
  c.energy_relative_tolerance = 0.1;
  EXPECT_EQ(where_of_config(c), "energy_relative_tolerance");
  c = good;
  c.work_allowance_samples = -1.0;
  EXPECT_EQ(where_of_config(c), "work_allowance_samples");

  try {
    const PortEnergyHarness harness(good, AxisMethodFactory{});
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& error) {
    EXPECT_EQ(error.where(), "method_factory");
  }
  try {
    const PortEnergyHarness harness(good, [] { return std::unique_ptr<AxisMethod>{}; });
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& error) {
    EXPECT_EQ(error.where(), "method_factory");
  }
}

TEST(PortEnergy, RejectsBadQueriesNamingTheField) {
  const PortEnergyHarness harness(device(kKnobDamping), no_method());
  const auto where = [](auto&& call) -> std::string {
    try {
      call();
    } catch (const InputError& error) {
      return error.where();
    }
    return "(no error)";
  };
  EXPECT_EQ(where([&] { harness.energy(ZWidthCriterion::Passivity, 100, 0, 600.0); }),
            "frequency_hz");
  EXPECT_EQ(where([&] { harness.energy(ZWidthCriterion::Passivity, 100, 0, 0.2); }),
            "frequency_hz");
  EXPECT_EQ(where([&] { harness.energy(ZWidthCriterion::Passivity, -1, 0, 10.0); }),
            "stiffness_n_per_m");
  EXPECT_EQ(where([&] {
              harness.is_passive(ZWidthCriterion::Passivity, 1.0,
                                 std::numeric_limits<double>::infinity());
            }),
            "damping_n_s_per_m");
  EXPECT_EQ(where([&] { harness.max_passive_stiffness(ZWidthCriterion::Passivity, 0.0, 0.0); }),
            "stiffness_ceiling_n_per_m");
  EXPECT_EQ(where([&] { parse_criterion("stable", "--criterion"); }), "--criterion");
  EXPECT_EQ(parse_criterion("passivity", "--criterion"), ZWidthCriterion::Passivity);
  EXPECT_EQ(parse_criterion("stability", "--criterion"), ZWidthCriterion::Stability);
  const PortEnergyHarness undamped(device(0.0), no_method());
  EXPECT_EQ(where([&] { undamped.default_stiffness_ceiling_n_per_m(); }),
            "stiffness_ceiling_n_per_m");
}

TEST(PortEnergy, FrequencyGridIsAscendingAndEndsAtNinetyEightPercentOfNyquist) {
  const PortEnergyHarness harness(device(kKnobDamping), no_method());
  const std::vector<double> f = harness.frequencies_hz();
  ASSERT_GE(f.size(), 20u);
  for (std::size_t i = 1; i < f.size(); ++i) EXPECT_GT(f[i], f[i - 1]);
  EXPECT_DOUBLE_EQ(f.front(), 1.0);  // rate / N
  EXPECT_DOUBLE_EQ(f.back(), 490.0);
}

}  // namespace port_energy_test
}  // namespace
}  // namespace gearshift::stability
