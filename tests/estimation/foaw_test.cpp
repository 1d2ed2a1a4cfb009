// FOAW (estimation/foaw.hpp; docs/stability.md): on quantized signals FOAW beats both
// backward difference and a 20-sample moving average; its window follows
// sqrt(8 d / |a|) / T; it settles quickly after a velocity step.
#include "gearshift/estimation/foaw.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/random.hpp"
#include "gearshift/estimation/velocity_estimator.hpp"

namespace gearshift::estimation {
namespace {
// Its own namespace: in a unity build this file shares a translation unit.
namespace foaw_test {

// Assumption: a test encoder with 1e-4 rad per count (Delta).
constexpr double kCount = 1e-4;
constexpr std::size_t kMaxWindow = 25;      // the thesis used n in [20, 25]
constexpr std::size_t kAverageLength = 20;  // the moving average FOAW must beat
constexpr std::size_t kWarmup = 64;         // samples left out of every RMS

enum class Quantizer { Floor, Round };

double quantize(double position, Quantizer quantizer) {
  const double counts = position / kCount;
  return kCount * (quantizer == Quantizer::Floor ? std::floor(counts) : std::round(counts));
}

struct Trajectory {
  std::function<double(double)> position;  // rad at time t (s)
  std::function<double(double)> velocity;  // rad/s at time t
};

struct Sampled {
  std::vector<double> position;  // quantized, sample k at t = k T
  std::vector<double> velocity;  // true velocity at the sample instants
};

Sampled sample(const Trajectory& trajectory, double period_s, std::size_t samples,
               Quantizer quantizer = Quantizer::Floor) {
  Sampled out;
  for (std::size_t k = 0; k < samples; ++k) {
    const double t = static_cast<double>(k) * period_s;
    out.position.push_back(quantize(trajectory.position(t), quantizer));
    out.velocity.push_back(trajectory.velocity(t));
  }
  return out;
}

std::vector<double> run(VelocityEstimator& estimator, const std::vector<double>& positions,
                        double period_s) {
  std::vector<double> out{0.0};
  estimator.reset(positions.front());
  for (std::size_t k = 1; k < positions.size(); ++k) {
    out.push_back(estimator.update(positions[k], period_s));
  }
  return out;
}

// The comparison baseline: the mean of the last 20 backward differences
// (fewer while the record is shorter).
std::vector<double> moving_average(const std::vector<double>& positions, double period_s) {
  std::vector<double> differences{0.0};
  std::vector<double> out{0.0};
  for (std::size_t k = 1; k < positions.size(); ++k) {
    differences.push_back((positions[k] - positions[k - 1]) / period_s);
    const std::size_t first = k >= kAverageLength ? k - kAverageLength + 1 : 1;
    double sum = 0.0;
    for (std::size_t i = first; i <= k; ++i) {
      sum += differences[i];
    }
    out.push_back(sum / static_cast<double>(k - first + 1));
  }
  return out;
}

// Squared errors accumulated over several runs, warm-up left out.
struct ErrorPool {
  double sum_squares{0.0};
  std::size_t count{0};
  void add(const std::vector<double>& estimate, const std::vector<double>& truth) {
    for (std::size_t k = kWarmup; k < estimate.size(); ++k) {
      sum_squares += (estimate[k] - truth[k]) * (estimate[k] - truth[k]);
      ++count;
    }
  }
  double rms() const { return std::sqrt(sum_squares / static_cast<double>(count)); }
};

FoawEstimator make_foaw(FoawFit fit, std::size_t max_window = kMaxWindow,
                        std::size_t min_window = 1, double noise_bound = kCount) {
  return FoawEstimator(FoawConfig{fit, max_window, min_window, noise_bound});
}

// The estimator's own name ("foaw-end", "foaw-best", "foaw-anchored"): string
// literals, which outlive the estimator.
const char* fit_name(FoawFit fit) { return make_foaw(fit).name(); }

struct Case {
  FoawFit fit;
  double rate_hz;
};

std::string case_name(const testing::TestParamInfo<Case>& info) {
  return std::string(info.param.fit == FoawFit::EndFit ? "EndFit" : "BestFit") + "At" +
         std::to_string(static_cast<int>(info.param.rate_hz)) + "Hz";
}

const std::vector<Case> kCases = {{FoawFit::EndFit, 1000.0},
                                  {FoawFit::BestFit, 1000.0},
                                  {FoawFit::EndFit, 4000.0},
                                  {FoawFit::BestFit, 4000.0}};

// ---------------------------------------------------------------------------
// (a) RMS error against backward difference and the moving average.
// ---------------------------------------------------------------------------

class FoawAccuracy : public testing::TestWithParam<Case> {
 protected:
  struct Pools {
    ErrorPool foaw, backward, average;
  };

  void add_run(Pools& pools, const Sampled& signal) const {
    const double period_s = 1.0 / GetParam().rate_hz;
    FoawEstimator foaw = make_foaw(GetParam().fit);
    BackwardDifference backward;
    pools.foaw.add(run(foaw, signal.position, period_s), signal.velocity);
    pools.backward.add(run(backward, signal.position, period_s), signal.velocity);
    pools.average.add(moving_average(signal.position, period_s), signal.velocity);
  }

  static void expect_foaw_best(const Pools& pools, const char* signal) {
    std::printf(
        "[ figures  ] %s %s %.0f Hz: RMS foaw %.4f, backward difference %.4f, "
        "moving average %.4f rad/s\n",
        signal, fit_name(GetParam().fit), GetParam().rate_hz, pools.foaw.rms(),
        pools.backward.rms(), pools.average.rms());
    EXPECT_LT(pools.foaw.rms(), pools.backward.rms()) << signal;
    EXPECT_LT(pools.foaw.rms(), pools.average.rms()) << signal;
  }
};

// 64 velocities: at constant velocity the quantization error of a difference
// over n samples depends on frac(n v T / Delta), so a single velocity can favour
// one window length by number theory alone.
TEST_P(FoawAccuracy, BeatsBackwardDifferenceAndMovingAverageAtConstantVelocity) {
  const double period_s = 1.0 / GetParam().rate_hz;
  Random random(41);
  Pools pools;
  for (int trial = 0; trial < 64; ++trial) {
    const double speed = random.uniform(0.05, 2.0) * (random.uniform() < 0.5 ? -1.0 : 1.0);
    const double offset = random.uniform(0.0, kCount);
    const Trajectory ramp{[=](double t) { return offset + speed * t; },
                          [=](double) { return speed; }};
    add_run(pools, sample(ramp, period_s, 400));
  }
  expect_foaw_best(pools, "constant velocity");
}

// The acceleration is set in counts per sample^2 (a T^2 / Delta = 0.04, i.e.
// 4 rad/s^2 at 1 kHz, 64 rad/s^2 at 4 kHz), where sqrt(8 d / |a|) / T ~ 14
// samples: the regime FOAW adapts in. Far below, FOAW and the average both use
// their full windows; far above, FOAW's bias sqrt(2 d |a|) exceeds backward
// difference's quantization noise (numbers in the issue report).
TEST_P(FoawAccuracy, BeatsBackwardDifferenceAndMovingAverageAtConstantAcceleration) {
  const double period_s = 1.0 / GetParam().rate_hz;
  const double acceleration = 0.04 * kCount / (period_s * period_s);
  const std::size_t samples = 1000;
  const double duration_s = static_cast<double>(samples) * period_s;
  Random random(42);
  Pools pools;
  for (int trial = 0; trial < 8; ++trial) {
    const double offset = random.uniform(0.0, kCount);
    const double start_velocity = -acceleration * duration_s * random.uniform(0.3, 0.7);
    const Trajectory parabola{
        [=](double t) { return offset + start_velocity * t + 0.5 * acceleration * t * t; },
        [=](double t) { return start_velocity + acceleration * t; }};
    add_run(pools, sample(parabola, period_s, samples));
  }
  expect_foaw_best(pools, "constant acceleration");
}

Trajectory velocity_step(double offset, double before, double after, double step_time_s) {
  return Trajectory{[=](double t) {
                      return offset + (t < step_time_s
                                           ? before * t
                                           : before * step_time_s + after * (t - step_time_s));
                    },
                    [=](double t) { return t < step_time_s ? before : after; }};
}

TEST_P(FoawAccuracy, BeatsBackwardDifferenceAndMovingAverageOnAVelocityStep) {
  const double period_s = 1.0 / GetParam().rate_hz;
  const std::size_t samples = 600;
  Random random(43);
  Pools pools;
  for (int trial = 0; trial < 16; ++trial) {
    const double before = random.uniform(-2.0, 2.0);
    double after = random.uniform(-2.0, 2.0);
    if (std::abs(after - before) < 0.5) {
      after = before + (after >= before ? 0.5 : -0.5);
    }
    // The step falls between two samples, in the middle of the record.
    const double step_time_s = (300.0 + random.uniform()) * period_s;
    add_run(pools, sample(velocity_step(random.uniform(0.0, kCount), before, after, step_time_s),
                          period_s, samples));
  }
  expect_foaw_best(pools, "velocity step");
}

INSTANTIATE_TEST_SUITE_P(QuantizedSignals, FoawAccuracy, testing::ValuesIn(kCases), case_name);

// ---------------------------------------------------------------------------
// (b) Window length.
// ---------------------------------------------------------------------------

class FoawWindow : public testing::TestWithParam<Case> {};

// A parabola sags |a| (nT)^2 / 8 below its chord,
// so the band d is left when nT ~ sqrt(8 d / |a|). n_max is the full capacity so
// the window is never capped; accelerations span predicted windows of 5..60.
TEST_P(FoawWindow, FollowsTheCurvatureRuleAtConstantAcceleration) {
  const double period_s = 1.0 / GetParam().rate_hz;
  const double t2 = period_s * period_s;
  for (const double counts_per_sample2 : {0.003, 0.01, 0.03, 0.1, 0.3}) {
    const double acceleration = counts_per_sample2 * kCount / t2;
    const double predicted = std::sqrt(8.0 * kCount / acceleration) / period_s;
    Random random(44);
    const double offset = random.uniform(0.0, kCount);
    const Trajectory parabola{[=](double t) { return offset + 0.5 * acceleration * t * t; },
                              [=](double t) { return acceleration * t; }};
    const Sampled signal = sample(parabola, period_s, 1200);
    FoawEstimator foaw = make_foaw(GetParam().fit, kFoawMaxWindow);
    foaw.reset(signal.position.front());
    double window_sum = 0.0;
    std::size_t count = 0;
    for (std::size_t k = 1; k < signal.position.size(); ++k) {
      foaw.update(signal.position[k], period_s);
      if (k > 200) {
        window_sum += static_cast<double>(foaw.last_window());
        ++count;
      }
    }
    const double mean_window = window_sum / static_cast<double>(count);
    std::printf(
        "[ figures  ] %s %.0f Hz a = %.1f rad/s^2: mean window %.1f, "
        "sqrt(8d/|a|)/T = %.1f, ratio %.2f\n",
        fit_name(GetParam().fit), GetParam().rate_hz, acceleration, mean_window, predicted,
        mean_window / predicted);
    EXPECT_GE(mean_window, 0.6 * predicted) << "a = " << acceleration;
    EXPECT_LE(mean_window, 1.4 * predicted) << "a = " << acceleration;
  }
}

// With d = one count the quantization error of any sample differs from any
// other's by less than d, so a straight ramp never leaves the band, with floor
// or rounding quantization.
TEST_P(FoawWindow, ReachesMaxWindowAtConstantVelocity) {
  const double period_s = 1.0 / GetParam().rate_hz;
  Random random(45);
  for (const Quantizer quantizer : {Quantizer::Floor, Quantizer::Round}) {
    for (int trial = 0; trial < 16; ++trial) {
      const double speed = random.uniform(-2.0, 2.0);
      const double offset = random.uniform(0.0, kCount);
      const Trajectory ramp{[=](double t) { return offset + speed * t; },
                            [=](double) { return speed; }};
      const Sampled signal = sample(ramp, period_s, 300, quantizer);
      FoawEstimator foaw = make_foaw(GetParam().fit);
      foaw.reset(signal.position.front());
      for (std::size_t k = 1; k < signal.position.size(); ++k) {
        foaw.update(signal.position[k], period_s);
        ASSERT_EQ(foaw.last_window(), std::min(k, kMaxWindow))
            << "speed " << speed << " rad/s, sample " << k;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(QuantizedSignals, FoawWindow, testing::ValuesIn(kCases), case_name);

// Why d is one count and not the paper's ||e||_inf = half a count with rounding:
// the end-fit line passes through two samples whose errors differ by up to a
// count, so a half-count band fails on noise alone.
TEST(FoawNoiseBound, HalfCountBandCollapsesTheEndFitWindowWithRounding) {
  const double period_s = 1e-3;
  const Trajectory ramp{[](double t) { return 0.37 * t; }, [](double) { return 0.37; }};
  const Sampled signal = sample(ramp, period_s, 400, Quantizer::Round);
  FoawEstimator foaw = make_foaw(FoawFit::EndFit, kMaxWindow, 1, 0.5 * kCount);
  foaw.reset(signal.position.front());
  double window_sum = 0.0;
  for (std::size_t k = 1; k < signal.position.size(); ++k) {
    foaw.update(signal.position[k], period_s);
    window_sum += static_cast<double>(foaw.last_window());
  }
  EXPECT_LT(window_sum / static_cast<double>(signal.position.size() - 1),
            0.5 * static_cast<double>(kMaxWindow));
}

// ---------------------------------------------------------------------------
// (d) Velocity step: settling.
// ---------------------------------------------------------------------------

// Settling is counted from the first sample after the step (its interval
// straddles the step, so no causal estimator can be right there). Bound: the
// window needs r = ceil(10 Delta / (|dv| T)) post-step intervals before the
// quantization error Delta / (r T) of a difference falls below 10 % of the step
// (one interval when |dv| T >= 10 Delta), or n_min if that is larger, plus the
// straddling sample and one sample for the band test to see the kink:
// max(n_min, r) + 2; for a step one sample resolves, n_min + 2.
class FoawStep : public testing::TestWithParam<Case> {};

TEST_P(FoawStep, ErrorBelowTenPercentWithinBoundedSamplesAfterAVelocityStep) {
  const double period_s = 1.0 / GetParam().rate_hz;
  const double steps[][2] = {{0.53, 2.17}, {2.17, 0.53}, {1.3, -1.1}, {-0.2, 0.9},
                             {0.0, 0.35},  {0.35, 0.0},  {0.0, 1.0},  {0.5, 0.9}};
  for (const std::size_t min_window : {std::size_t{1}, std::size_t{3}}) {
    Random random(46);
    for (const auto& step : steps) {
      const double change = std::abs(step[1] - step[0]);
      const auto resolution_samples =
          static_cast<std::size_t>(std::ceil(10.0 * kCount / (change * period_s)));
      const std::size_t bound = std::max(min_window, resolution_samples) + 2;
      std::size_t worst = 0;
      for (int trial = 0; trial < 24; ++trial) {
        const std::size_t step_sample = 2 * kMaxWindow;  // the window is full by then
        const double step_time_s =
            (static_cast<double>(step_sample - 1) + random.uniform()) * period_s;
        const Sampled signal =
            sample(velocity_step(random.uniform(0.0, kCount), step[0], step[1], step_time_s),
                   period_s, step_sample + 80);
        FoawEstimator foaw = make_foaw(GetParam().fit, kMaxWindow, min_window);
        const std::vector<double> estimate = run(foaw, signal.position, period_s);
        std::size_t settled = 0;  // samples from step_sample until the error stays small
        for (std::size_t k = step_sample; k < estimate.size(); ++k) {
          if (std::abs(estimate[k] - step[1]) > 0.1 * change) {
            settled = k - step_sample + 1;
          }
        }
        worst = std::max(worst, settled);
      }
      std::printf(
          "[ figures  ] %s %.0f Hz n_min %zu step %.2f -> %.2f rad/s: settled after "
          "%zu samples (bound %zu)\n",
          fit_name(GetParam().fit), GetParam().rate_hz, min_window, step[0], step[1], worst, bound);
      EXPECT_LE(worst, bound) << step[0] << " -> " << step[1] << " rad/s, n_min " << min_window;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(QuantizedSignals, FoawStep, testing::ValuesIn(kCases), case_name);

// ---------------------------------------------------------------------------
// The fits themselves, against independent formulas.
// ---------------------------------------------------------------------------

// A band far wider than the data makes every window pass, so the estimate is
// the fit over exactly n_max + 1 samples.
TEST(Foaw, EndFitSlopeIsTheChordOfTheFullWindow) {
  const double period_s = 1e-3;
  FoawEstimator foaw = make_foaw(FoawFit::EndFit, kMaxWindow, 1, 1e9);
  Random random(47);
  std::vector<double> y{0.0};
  foaw.reset(y.front());
  for (std::size_t k = 1; k < 200; ++k) {
    y.push_back(y.back() + random.uniform(-0.01, 0.03));
    const double estimate = foaw.update(y.back(), period_s);
    const std::size_t n = std::min(k, kMaxWindow);
    ASSERT_EQ(foaw.last_window(), n);
    EXPECT_NEAR(estimate, (y[k] - y[k - n]) / (static_cast<double>(n) * period_s), 1e-9);
  }
}

// Paper (Janabi-Sharifi et al. 2000): b_n = [n sum y_{k-i} - 2 sum i y_{k-i}] /
// (T n(n+1)(n+2)/6), i = 0..n.
void expect_papers_least_squares_slope(FoawFit fit);

TEST(Foaw, BestAndAnchoredFitSlopeIsThePapersLeastSquaresFormula) {
  for (const FoawFit fit : {FoawFit::BestFit, FoawFit::AnchoredFit}) {
    SCOPED_TRACE(fit_name(fit));
    expect_papers_least_squares_slope(fit);
  }
}

// A flat signal whose newest sample jumps by 2.5 d: the full least-squares
// line of the last three samples stays within d of each (residuals 0.42 d,
// -0.83 d, 0.42 d), the line through the newest sample with that slope does
// not (-1.25 d at the middle one), so the anchored fit falls back to
// backward difference where the best fit keeps a longer window.
TEST(Foaw, AnchoredFitTestsTheBandAgainstTheLineThroughTheNewestSample) {
  const double period_s = 1e-3;
  FoawEstimator best = make_foaw(FoawFit::BestFit);
  FoawEstimator anchored = make_foaw(FoawFit::AnchoredFit);
  best.reset(0.0);
  anchored.reset(0.0);
  for (int k = 0; k < 30; ++k) {
    best.update(0.0, period_s);
    anchored.update(0.0, period_s);
  }
  EXPECT_EQ(anchored.last_window(), kMaxWindow);
  const double jump = 2.5 * kCount;
  best.update(jump, period_s);
  const double estimate = anchored.update(jump, period_s);
  EXPECT_EQ(anchored.last_window(), 1U);
  EXPECT_NEAR(estimate, jump / period_s, 1e-9);
  EXPECT_GE(best.last_window(), 2U);
}

void expect_papers_least_squares_slope(FoawFit fit) {
  const double period_s = 1e-3;
  FoawEstimator foaw = make_foaw(fit, kMaxWindow, 1, 1e9);
  Random random(48);
  std::vector<double> y{5.0};
  foaw.reset(y.front());
  for (std::size_t k = 1; k < 200; ++k) {
    y.push_back(y.back() + random.uniform(-0.01, 0.03));
    const double estimate = foaw.update(y.back(), period_s);
    const std::size_t n = std::min(k, kMaxWindow);
    double sum = 0.0;
    double weighted = 0.0;
    for (std::size_t i = 0; i <= n; ++i) {
      sum += y[k - i];
      weighted += static_cast<double>(i) * y[k - i];
    }
    const double nd = static_cast<double>(n);
    const double expected =
        (nd * sum - 2.0 * weighted) / (period_s * nd * (nd + 1.0) * (nd + 2.0) / 6.0);
    ASSERT_EQ(foaw.last_window(), n);
    EXPECT_NEAR(estimate, expected, 1e-7 * (1.0 + std::abs(expected)));
  }
}

TEST(Foaw, NoiseFreeRampIsExactWithIrregularSamplePeriods) {
  for (const FoawFit fit : {FoawFit::EndFit, FoawFit::BestFit, FoawFit::AnchoredFit}) {
    FoawEstimator foaw = make_foaw(fit);
    Random random(49);
    double t = 0.0;
    foaw.reset(1.0);
    for (int k = 1; k < 100; ++k) {
      const double dt_s = random.uniform(0.5e-3, 1.5e-3);
      t += dt_s;
      EXPECT_NEAR(foaw.update(1.0 - 0.8 * t, dt_s), -0.8, 1e-9) << fit_name(fit);
    }
    EXPECT_EQ(foaw.last_window(), kMaxWindow) << fit_name(fit);
  }
}

// Random walk with jumps of many counts: the band fails often, yet the window
// stays within [min(n_min, samples), n_max].
TEST(Foaw, WindowStaysBetweenMinimumAndMaximum) {
  for (const FoawFit fit : {FoawFit::EndFit, FoawFit::BestFit, FoawFit::AnchoredFit}) {
    FoawEstimator foaw = make_foaw(fit, 12, 5);
    Random random(50);
    double y = 0.0;
    foaw.reset(y);
    for (std::size_t k = 1; k < 500; ++k) {
      y += kCount * std::round(random.uniform(-30.0, 30.0));
      foaw.update(y, 1e-3);
      EXPECT_GE(foaw.last_window(), std::min<std::size_t>(5, k)) << fit_name(fit);
      EXPECT_LE(foaw.last_window(), std::size_t{12}) << fit_name(fit);
    }
  }
}

TEST(Foaw, IgnoresNonFiniteSamplesAndNonPositivePeriods) {
  FoawEstimator foaw = make_foaw(FoawFit::BestFit);
  foaw.reset(0.0);
  for (int k = 1; k <= 30; ++k) {
    foaw.update(0.002 * k, 1e-3);
  }
  const double before = foaw.update(0.002 * 31, 1e-3);
  EXPECT_NEAR(before, 2.0, 1e-9);
  EXPECT_EQ(foaw.update(std::numeric_limits<double>::quiet_NaN(), 1e-3), before);
  EXPECT_EQ(foaw.update(std::numeric_limits<double>::infinity(), 1e-3), before);
  EXPECT_EQ(foaw.update(5.0, 0.0), before);
  EXPECT_EQ(foaw.update(5.0, -1e-3), before);
  EXPECT_EQ(foaw.update(5.0, std::numeric_limits<double>::quiet_NaN()), before);
  // The stream continues as if the bad samples never came.
  EXPECT_NEAR(foaw.update(0.002 * 32, 1e-3), 2.0, 1e-9);
}

TEST(Foaw, FirstSampleWithoutResetGivesZeroThenDifferentiates) {
  FoawEstimator foaw = make_foaw(FoawFit::EndFit);
  EXPECT_EQ(foaw.update(3.0, 1e-3), 0.0);
  EXPECT_NEAR(foaw.update(3.001, 1e-3), 1.0, 1e-9);
}

TEST(Foaw, RejectsConfigurationsOutsideTheDocumentedRanges) {
  EXPECT_THROW(make_foaw(FoawFit::EndFit, 0), std::invalid_argument);
  EXPECT_THROW(make_foaw(FoawFit::EndFit, kFoawMaxWindow + 1), std::invalid_argument);
  EXPECT_THROW(make_foaw(FoawFit::EndFit, 10, 0), std::invalid_argument);
  EXPECT_THROW(make_foaw(FoawFit::EndFit, 10, 11), std::invalid_argument);
  EXPECT_THROW(make_foaw(FoawFit::BestFit, 10, 1, 0.0), std::invalid_argument);
  EXPECT_THROW(make_foaw(FoawFit::BestFit, 10, 1, -kCount), std::invalid_argument);
  EXPECT_THROW(make_foaw(FoawFit::BestFit, 10, 1, std::numeric_limits<double>::quiet_NaN()),
               std::invalid_argument);
  EXPECT_NO_THROW(make_foaw(FoawFit::BestFit, kFoawMaxWindow, kFoawMaxWindow));
}

TEST(Foaw, NamesItsVariant) {
  EXPECT_STREQ(make_foaw(FoawFit::EndFit).name(), "foaw-end");
  EXPECT_STREQ(make_foaw(FoawFit::BestFit).name(), "foaw-best");
}

}  // namespace foaw_test
}  // namespace
}  // namespace gearshift::estimation
