// Anti-spike stage and decorator (estimation/anti_spike.hpp): a one-sample
// glitch of many counts never produces a velocity above the physical maximum,
// and the counter's wrap-around never produces a spike (docs/stability.md).
#include "gearshift/estimation/anti_spike.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/constants.hpp"
#include "gearshift/core/random.hpp"
#include "gearshift/estimation/foaw.hpp"
#include "gearshift/estimation/velocity_estimator.hpp"

namespace gearshift::estimation {
namespace {

constexpr double kCount = 1e-4;  // assumption: test encoder, rad per count
constexpr double kInfinity = std::numeric_limits<double>::infinity();

// A lever swinging 0.3 rad at 1.5 Hz: |v| <= 2.83 rad/s, |a| <= 26.6 rad/s^2.
constexpr double kAmplitude = 0.3;
constexpr double kFrequencyHz = 1.5;
constexpr double kOmega = kTwoPi * kFrequencyHz;
constexpr double kSignalMaxVelocity = kAmplitude * kOmega;
constexpr double kSignalMaxAcceleration = kAmplitude * kOmega * kOmega;
// Assumption: the device's physical maxima sit above what the motion uses.
constexpr double kPhysicalMaxVelocity = 5.0;
constexpr double kPhysicalMaxAcceleration = 100.0;

std::int64_t counts_at(double t, double count = kCount) {
  return static_cast<std::int64_t>(std::floor((0.1 + kAmplitude * std::sin(kOmega * t)) / count));
}
double true_velocity(double t) { return kAmplitude * kOmega * std::cos(kOmega * t); }

AntiSpikeConfig physical_limits() {
  AntiSpikeConfig config{};
  config.max_velocity = kPhysicalMaxVelocity;
  config.max_acceleration = kPhysicalMaxAcceleration;
  config.noise_bound = kCount;
  return config;
}

std::unique_ptr<VelocityEstimator> make_foaw(FoawFit fit) {
  return std::make_unique<FoawEstimator>(FoawConfig{fit, 25, 1, kCount});
}

// ---------------------------------------------------------------------------
// The position stage.
// ---------------------------------------------------------------------------

// No false alarms: motion within the physical limits, quantized, with a
// sample period jittering by +-20 %, is never rejected, and without the median
// it passes through unchanged.
TEST(AntiSpikeFilter, MotionWithinThePhysicalLimitsPassesUnchanged) {
  AntiSpikeConfig config = physical_limits();
  config.median_of_3 = false;
  // The motion uses 90 % of both limits.
  config.max_velocity = kSignalMaxVelocity / 0.9;
  config.max_acceleration = kSignalMaxAcceleration / 0.9;
  for (const double nominal_s : {1e-3, 2.5e-4}) {
    AntiSpikeFilter filter(config);
    Random random(60);
    double t = 0.0;
    filter.reset(kCount * static_cast<double>(counts_at(t)));
    for (int k = 0; k < 4000; ++k) {
      const double dt_s = nominal_s * random.uniform(0.8, 1.2);
      t += dt_s;
      const double position = kCount * static_cast<double>(counts_at(t));
      EXPECT_EQ(filter.filter(position, dt_s), position) << "t = " << t;
    }
    EXPECT_EQ(filter.rejected_samples(), 0U) << "T = " << nominal_s;
  }
}

TEST(AntiSpikeFilter, ImpossibleJumpIsReplacedByTheExtrapolation) {
  AntiSpikeConfig config = physical_limits();
  config.median_of_3 = false;
  AntiSpikeFilter filter(config);
  const double period_s = 1e-3;
  const double speed = 1.23;  // rad/s
  filter.reset(0.0);
  for (int k = 1; k < 50; ++k) {
    filter.filter(kCount * std::floor(speed * k * period_s / kCount), period_s);
  }
  for (const double glitch_counts : {300.0, -300.0, 10000.0, 40.0}) {
    filter.filter(kCount * std::floor(speed * 50 * period_s / kCount), period_s);
    const double truth = speed * 51 * period_s;
    const double cleaned =
        filter.filter(kCount * (std::floor(truth / kCount) + glitch_counts), period_s);
    EXPECT_EQ(filter.last_outcome(), SampleOutcome::Rejected) << glitch_counts;
    // Extrapolated from the last accepted pair: off by at most the quantization
    // of the three samples involved.
    EXPECT_NEAR(cleaned, truth, 3.0 * kCount) << glitch_counts;
    filter.reset(0.0);
    for (int k = 1; k < 50; ++k) {
      filter.filter(kCount * std::floor(speed * k * period_s / kCount), period_s);
    }
  }
}

// A real, lasting jump (here 500 counts, far beyond v_max T) is held off for
// max_consecutive_rejections samples, then accepted as the new level.
TEST(AntiSpikeFilter, LastingJumpIsAcceptedAfterTheBoundedNumberOfRejections) {
  for (const int allowed : {0, 1, 3, 6}) {
    AntiSpikeConfig config = physical_limits();
    config.median_of_3 = false;
    config.max_consecutive_rejections = allowed;
    AntiSpikeFilter filter(config);
    filter.reset(0.2);
    const double level = 0.2 + 500 * kCount;
    int rejected = 0;
    for (int k = 0; k < allowed; ++k) {
      filter.filter(level, 1e-3);
      rejected += filter.last_outcome() == SampleOutcome::Rejected ? 1 : 0;
    }
    EXPECT_EQ(rejected, allowed);
    EXPECT_EQ(filter.filter(level, 1e-3), level);
    EXPECT_EQ(filter.last_outcome(), SampleOutcome::Restarted);
    for (int k = 0; k < 10; ++k) {
      EXPECT_EQ(filter.filter(level, 1e-3), level);
      EXPECT_EQ(filter.last_outcome(), SampleOutcome::Accepted);
    }
  }
}

// With no limits at all a single-sample glitch still cannot pass: the median
// of three never selects a lone outlier, so the output differs from that on
// the clean signal by at most one sample's travel.
TEST(AntiSpikeFilter, MedianOfThreeRemovesASingleSampleGlitchBelowTheLimits) {
  const AntiSpikeConfig no_limits{};  // infinite v_max and a_max: nothing is rejected
  AntiSpikeFilter on_clean(no_limits);
  AntiSpikeFilter on_glitched(no_limits);
  const double period_s = 1e-3;
  std::vector<double> clean;
  for (int k = 0; k < 60; ++k) {
    clean.push_back(kCount * std::floor(0.7 * k * period_s / kCount));
  }
  double travel = 0.0;
  for (std::size_t k = 1; k < clean.size(); ++k) {
    travel = std::max(travel, std::abs(clean[k] - clean[k - 1]));
  }
  for (const double glitch_counts : {10000.0, -10000.0, 300.0}) {
    std::vector<double> glitched = clean;
    glitched[30] += glitch_counts * kCount;
    on_clean.reset(clean.front());
    on_glitched.reset(glitched.front());
    for (std::size_t k = 1; k < clean.size(); ++k) {
      EXPECT_LE(
          std::abs(on_glitched.filter(glitched[k], period_s) - on_clean.filter(clean[k], period_s)),
          travel)
          << glitch_counts << " counts, sample " << k;
    }
    EXPECT_EQ(on_glitched.rejected_samples(), 0U);
  }
}

// An 8-bit counter (256 counts) read while the lever swings through dozens of
// wraps: the unwrapped output equals the continuous position. (v_max T is 50
// counts, below half the modulus.)
TEST(AntiSpikeFilter, CounterWrapIsUndone) {
  AntiSpikeConfig config = physical_limits();
  config.median_of_3 = false;
  constexpr std::int64_t kModulusCounts = 256;
  config.wrap_modulus = kModulusCounts * kCount;
  AntiSpikeFilter filter(config);
  const double period_s = 1e-3;
  auto raw = [&](std::int64_t counts) {
    const std::int64_t wrapped = ((counts % kModulusCounts) + kModulusCounts) % kModulusCounts;
    return kCount * static_cast<double>(wrapped);
  };
  filter.reset(raw(counts_at(0.0)));
  const double origin = kCount * static_cast<double>(counts_at(0.0)) - raw(counts_at(0.0));
  int wraps = 0;
  for (int k = 1; k < 2000; ++k) {
    const std::int64_t counts = counts_at(k * period_s);
    wraps += std::abs(raw(counts) - raw(counts_at((k - 1) * period_s))) > 0.5 * config.wrap_modulus
                 ? 1
                 : 0;
    EXPECT_NEAR(filter.filter(raw(counts), period_s) + origin, kCount * static_cast<double>(counts),
                1e-9)
        << "sample " << k;
  }
  EXPECT_EQ(filter.rejected_samples(), 0U);
  EXPECT_GE(wraps, 10);
}

TEST(AntiSpikeFilter, NonFiniteSamplesAreRejectedAndARunOfThemHoldsThePosition) {
  AntiSpikeConfig config = physical_limits();
  config.median_of_3 = false;
  AntiSpikeFilter filter(config);
  filter.reset(0.5);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < 20; ++k) {
    const double cleaned = filter.filter(k % 2 == 0 ? nan : kInfinity, 1e-3);
    EXPECT_TRUE(std::isfinite(cleaned));
    EXPECT_NEAR(cleaned, 0.5, 1e-12);  // at rest before the dropout
  }
  EXPECT_EQ(filter.filter(0.5 + kCount, 1e-3), 0.5 + kCount);
}

TEST(AntiSpikeFilter, SampleWithABadPeriodIsIgnored) {
  AntiSpikeFilter filter(physical_limits());
  filter.reset(0.5);
  const double before = filter.filter(0.5, 1e-3);
  EXPECT_EQ(filter.filter(9.0, 0.0), before);
  EXPECT_EQ(filter.last_outcome(), SampleOutcome::Ignored);
  EXPECT_EQ(filter.filter(9.0, -1e-3), before);
  EXPECT_EQ(filter.filter(9.0, std::numeric_limits<double>::quiet_NaN()), before);
  EXPECT_EQ(filter.rejected_samples(), 0U);
}

TEST(AntiSpikeFilter, RejectsInvalidConfiguration) {
  AntiSpikeConfig config{};
  config.max_velocity = 0.0;
  EXPECT_THROW(AntiSpikeFilter{config}, std::invalid_argument);
  config = AntiSpikeConfig{};
  config.max_acceleration = -1.0;
  EXPECT_THROW(AntiSpikeFilter{config}, std::invalid_argument);
  config = AntiSpikeConfig{};
  config.noise_bound = -kCount;
  EXPECT_THROW(AntiSpikeFilter{config}, std::invalid_argument);
  config = AntiSpikeConfig{};
  config.wrap_modulus = -1.0;
  EXPECT_THROW(AntiSpikeFilter{config}, std::invalid_argument);
  config = AntiSpikeConfig{};
  config.max_consecutive_rejections = -1;
  EXPECT_THROW(AntiSpikeFilter{config}, std::invalid_argument);
  EXPECT_THROW(AntiSpikeEstimator(AntiSpikeConfig{}, nullptr), std::invalid_argument);
}

// ---------------------------------------------------------------------------
// The decorator: anti-spike stage + inner estimator + clamp.
// ---------------------------------------------------------------------------

struct Case {
  FoawFit fit;
  double rate_hz;
};

std::string case_name(const testing::TestParamInfo<Case>& info) {
  return std::string(info.param.fit == FoawFit::EndFit ? "EndFit" : "BestFit") + "At" +
         std::to_string(static_cast<int>(info.param.rate_hz)) + "Hz";
}

class AntiSpikeFoaw : public testing::TestWithParam<Case> {
 protected:
  double period_s() const { return 1.0 / GetParam().rate_hz; }
  std::size_t samples() const { return static_cast<std::size_t>(0.8 / period_s()); }
  std::vector<double> clean_positions() const {
    std::vector<double> out;
    for (std::size_t k = 0; k < samples(); ++k) {
      out.push_back(kCount * static_cast<double>(counts_at(static_cast<double>(k) * period_s())));
    }
    return out;
  }
  std::vector<double> run(VelocityEstimator& estimator,
                          const std::vector<double>& positions) const {
    std::vector<double> out{0.0};
    estimator.reset(positions.front());
    for (std::size_t k = 1; k < positions.size(); ++k) {
      out.push_back(estimator.update(positions[k], period_s()));
    }
    return out;
  }
  double max_error(const std::vector<double>& estimate) const {
    double worst = 0.0;
    for (std::size_t k = 64; k < estimate.size(); ++k) {
      worst = std::max(worst,
                       std::abs(estimate[k] - true_velocity(static_cast<double>(k) * period_s())));
    }
    return worst;
  }
};

// Isolated one-sample glitches of +-300 and +-10000 counts at random samples.
// Besides the hard limit, the estimate stays as good as on the clean signal up
// to what replacing one sample by the extrapolation can cost: that sample may
// be off by 2 counts (its own and the previous pair's quantization), which a
// window-1 estimate turns into 2 Delta / T.
TEST_P(AntiSpikeFoaw, OneSampleGlitchNeverProducesAVelocityAboveThePhysicalMaximum) {
  const std::vector<double> clean = clean_positions();
  AntiSpikeEstimator clean_estimator(physical_limits(), make_foaw(GetParam().fit));
  const double clean_error = max_error(run(clean_estimator, clean));
  for (const double glitch_counts : {300.0, 10000.0}) {
    std::vector<double> glitched = clean;
    Random random(61);
    for (std::size_t k = 80; k + 40 < glitched.size(); k += 40 + random.next_u64() % 40) {
      glitched[k] += kCount * glitch_counts * (random.uniform() < 0.5 ? -1.0 : 1.0);
    }
    AntiSpikeEstimator estimator(physical_limits(), make_foaw(GetParam().fit));
    const std::vector<double> estimate = run(estimator, glitched);
    double peak = 0.0;
    for (const double v : estimate) {
      peak = std::max(peak, std::abs(v));
    }
    const double glitch_error = max_error(estimate);
    std::printf(
        "[ figures  ] antispike+%s %.0f Hz glitch %.0f counts: peak |v| %.3f rad/s "
        "(limit %.1f), max error %.4f (clean %.4f) rad/s, %llu samples rejected\n",
        estimator.inner().name(), GetParam().rate_hz, glitch_counts, peak, kPhysicalMaxVelocity,
        glitch_error, clean_error,
        static_cast<unsigned long long>(estimator.filter().rejected_samples()));
    EXPECT_LE(peak, kPhysicalMaxVelocity) << glitch_counts << " counts";
    EXPECT_LE(glitch_error, clean_error + 2.0 * kCount / period_s()) << glitch_counts << " counts";
    EXPECT_EQ(estimator.filter().restarts(), 0U);

    // The same glitches without the stage do break the limit: the test is not
    // vacuous.
    FoawEstimator plain(FoawConfig{GetParam().fit, 25, 1, kCount});
    double plain_peak = 0.0;
    for (const double v : run(plain, glitched)) {
      plain_peak = std::max(plain_peak, std::abs(v));
    }
    EXPECT_GT(plain_peak, kPhysicalMaxVelocity) << glitch_counts << " counts";
  }
}

// The counter wraps every 256 counts; with the modulus configured the
// estimate is the one on the continuous position: no spike at any wrap. The
// count is a power of two here so that wrapped + modulus is exactly the
// continuous position and the two runs can be compared sample by sample.
TEST_P(AntiSpikeFoaw, CounterWrapNeverProducesASpike) {
  constexpr std::int64_t kModulusCounts = 256;
  constexpr double kBinaryCount = 0x1p-13;  // 1.22e-4 rad
  std::vector<double> continuous;
  std::vector<double> wrapped;
  for (std::size_t k = 0; k < samples(); ++k) {
    const std::int64_t counts = counts_at(static_cast<double>(k) * period_s(), kBinaryCount);
    continuous.push_back(kBinaryCount * static_cast<double>(counts));
    wrapped.push_back(
        kBinaryCount *
        static_cast<double>(((counts % kModulusCounts) + kModulusCounts) % kModulusCounts));
  }
  AntiSpikeConfig config = physical_limits();
  config.noise_bound = kBinaryCount;
  config.wrap_modulus = kModulusCounts * kBinaryCount;
  AntiSpikeEstimator on_continuous(config, make_foaw(GetParam().fit));
  AntiSpikeEstimator on_wrapped(config, make_foaw(GetParam().fit));
  const std::vector<double> expected = run(on_continuous, continuous);
  const std::vector<double> estimate = run(on_wrapped, wrapped);
  int wraps = 0;
  for (std::size_t k = 1; k < wrapped.size(); ++k) {
    wraps += std::abs(wrapped[k] - wrapped[k - 1]) > 0.5 * kModulusCounts * kBinaryCount ? 1 : 0;
    EXPECT_NEAR(estimate[k], expected[k], 1e-9) << "sample " << k;
  }
  EXPECT_GE(wraps, 10);
  EXPECT_EQ(on_wrapped.filter().rejected_samples(), 0U);

  // Unhandled, each wrap is a spike of a whole modulus in one sample.
  FoawEstimator plain(FoawConfig{GetParam().fit, 25, 1, kBinaryCount});
  double plain_peak = 0.0;
  for (const double v : run(plain, wrapped)) {
    plain_peak = std::max(plain_peak, std::abs(v));
  }
  EXPECT_GT(plain_peak, kPhysicalMaxVelocity);
}

INSTANTIATE_TEST_SUITE_P(Glitches, AntiSpikeFoaw,
                         testing::Values(Case{FoawFit::EndFit, 1000.0},
                                         Case{FoawFit::BestFit, 1000.0},
                                         Case{FoawFit::EndFit, 4000.0},
                                         Case{FoawFit::BestFit, 4000.0}),
                         case_name);

// Quantization lets a backward difference of motion at v_max read up to one
// count per sample faster; the clamp keeps the output at the physical maximum.
TEST(AntiSpikeEstimator, OutputIsClampedToThePhysicalMaximum) {
  AntiSpikeConfig config = physical_limits();
  AntiSpikeEstimator estimator(config, std::make_unique<BackwardDifference>());
  const double period_s = 1e-3;
  estimator.reset(0.0);
  double peak = 0.0;
  for (int k = 1; k < 500; ++k) {
    const double t = k * period_s;
    peak = std::max(peak,
                    std::abs(estimator.update(
                        kCount * std::floor(kPhysicalMaxVelocity * t / kCount + 0.37), period_s)));
  }
  EXPECT_LE(peak, kPhysicalMaxVelocity);
  EXPECT_GT(peak, 0.9 * kPhysicalMaxVelocity);
}

// After a lasting jump the inner estimator restarts at the new level, so the
// jump itself never shows as velocity and the estimate returns to the true
// velocity.
TEST(AntiSpikeEstimator, LastingJumpRestartsTheInnerEstimatorWithoutASpike) {
  AntiSpikeEstimator estimator(physical_limits(), make_foaw(FoawFit::BestFit));
  const double period_s = 1e-3;
  const double speed = 0.8;
  estimator.reset(0.0);
  double peak_after_jump = 0.0;
  double last = 0.0;
  for (int k = 1; k < 300; ++k) {
    const double offset = k >= 100 ? 0.3 : 0.0;  // 3000 counts, stays
    last =
        estimator.update(kCount * std::floor((speed * k * period_s + offset) / kCount), period_s);
    if (k >= 100) {
      peak_after_jump = std::max(peak_after_jump, std::abs(last));
    }
  }
  EXPECT_EQ(estimator.filter().restarts(), 1U);
  EXPECT_LE(peak_after_jump, speed + kCount / period_s);
  EXPECT_NEAR(last, speed, 0.1 * speed);
}

TEST(AntiSpikeEstimator, IgnoredSampleRepeatsTheLastEstimate) {
  AntiSpikeEstimator estimator(physical_limits(), make_foaw(FoawFit::EndFit));
  estimator.reset(0.0);
  double last = 0.0;
  for (int k = 1; k < 40; ++k) {
    last = estimator.update(0.001 * k, 1e-3);
  }
  EXPECT_EQ(estimator.update(0.5, 0.0), last);
  EXPECT_EQ(estimator.update(0.5, -1.0), last);
}

TEST(AntiSpikeEstimator, NameShowsTheInnerEstimator) {
  EXPECT_STREQ(AntiSpikeEstimator(AntiSpikeConfig{}, make_foaw(FoawFit::BestFit)).name(),
               "antispike+foaw-best");
  EXPECT_STREQ(AntiSpikeEstimator(AntiSpikeConfig{}, std::make_unique<BackwardDifference>()).name(),
               "antispike+backward-difference");
}

}  // namespace
}  // namespace gearshift::estimation
