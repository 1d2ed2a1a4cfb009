#include "gearshift/core/random.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <set>
#include <vector>

#include <gtest/gtest.h>

namespace gearshift {
namespace {

// Statistical tests use kSamples draws and accept 6 standard errors either
// side: a correct generator fails one with probability ~2e-9, while any real
// bias larger than the bound fails every time (the seeds are fixed, so each
// test is deterministic).
constexpr std::size_t kSamples = 100'000;
constexpr double kSigmas = 6.0;

struct Moments {
  double mean;
  double variance;  // unbiased sample variance
};

template <typename Draw>
Moments moments_of(Draw draw, std::size_t count) {
  // Welford's update: no cancellation for the variance.
  double mean = 0.0;
  double sum_squares = 0.0;
  for (std::size_t i = 1; i <= count; ++i) {
    const double x = draw();
    const double delta = x - mean;
    mean += delta / static_cast<double>(i);
    sum_squares += delta * (x - mean);
  }
  return {mean, sum_squares / static_cast<double>(count - 1)};
}

// The published xoshiro256** reference code (Blackman & Vigna,
// prng.di.unimi.it/xoshiro256starstar.c), seeded as that page recommends with
// splitmix64 (prng.di.unimi.it/splitmix64.c), gives these first outputs for
// seed 0. They were computed with an independent transcription of both
// reference programs that also reproduces the widely published xoshiro256**
// vector for the state {1, 2, 3, 4} (11520, 0, 1509978240,
// 1215971899390074240, ...) and splitmix64's first output for seed 0,
// 0xe220a8397b1dcdaf.
TEST(Random, MatchesTheXoshiro256StarStarReferenceSeededBySplitmix64) {
  constexpr std::array<std::uint64_t, 5> kSeedZeroReference = {
      0x99ec5f36cb75f2b4ULL, 0xbf6e1f784956452aULL, 0x1a5f849d4933e6e0ULL, 0x6aa594f1262d2d2cULL,
      0xbba5ad4a1f842e59ULL};
  Random random(0);
  for (std::size_t i = 0; i < kSeedZeroReference.size(); ++i) {
    EXPECT_EQ(random.next_u64(), kSeedZeroReference[i]) << "output " << i;
  }
}

TEST(Random, SameSeedGivesTheSameSequence) {
  Random a(20240611);
  Random b(20240611);
  for (int i = 0; i < 1000; ++i) {
    ASSERT_EQ(a.next_u64(), b.next_u64()) << "draw " << i;
  }
  for (int i = 0; i < 1000; ++i) {
    ASSERT_EQ(a.normal(), b.normal()) << "normal " << i;
  }
}

TEST(Random, DifferentSeedsGiveDifferentSequences) {
  // Neighbouring seeds too: splitmix64 must spread them apart. Two correct
  // 64-bit streams collide on the first draw with probability ~2^-64.
  std::set<std::uint64_t> first_draws;
  constexpr std::uint64_t kSeeds = 1000;
  for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
    Random random(seed);
    first_draws.insert(random.next_u64());
  }
  EXPECT_EQ(first_draws.size(), kSeeds);

  Random a(1);
  Random b(2);
  int equal_draws = 0;
  for (int i = 0; i < 1000; ++i) {
    equal_draws += a.next_u64() == b.next_u64() ? 1 : 0;
  }
  EXPECT_EQ(equal_draws, 0);
}

TEST(Random, ReseedRestartsTheSequence) {
  Random random(99);
  std::vector<std::uint64_t> first;
  for (int i = 0; i < 100; ++i) {
    first.push_back(random.next_u64());
  }
  random.reseed(99);
  for (int i = 0; i < 100; ++i) {
    ASSERT_EQ(random.next_u64(), first[static_cast<std::size_t>(i)]) << "draw " << i;
  }
}

// Box-Muller makes normals in pairs; a spare left over from before reseed()
// must not leak into the restarted sequence.
TEST(Random, ReseedDiscardsTheSpareNormal) {
  Random fresh(7);
  Random reused(123);
  static_cast<void>(reused.normal());  // leaves a spare behind
  reused.reseed(7);
  for (int i = 0; i < 10; ++i) {
    ASSERT_EQ(reused.normal(), fresh.normal()) << "normal " << i;
  }
}

TEST(Random, UniformStaysInTheHalfOpenUnitIntervalAndReachesBothEnds) {
  Random random(3);
  double lowest = 1.0;
  double highest = 0.0;
  for (std::size_t i = 0; i < kSamples; ++i) {
    const double u = random.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    lowest = std::min(lowest, u);
    highest = std::max(highest, u);
  }
  // Missing either end by more than 1e-4 has probability (1 - 1e-4)^1e5 ~ 5e-5.
  EXPECT_LT(lowest, 1e-4);
  EXPECT_GT(highest, 1.0 - 1e-4);
}

TEST(Random, UniformMeanAndVarianceMatchTheUnitInterval) {
  Random random(11);
  const Moments m = moments_of([&] { return random.uniform(); }, kSamples);
  const double n = static_cast<double>(kSamples);
  // U(0,1): mean 1/2, variance 1/12, fourth central moment 1/80; the sample
  // variance has standard error sqrt((mu4 - sigma^4) / n).
  const double mean_error = std::sqrt(1.0 / 12.0 / n);
  const double variance_error = std::sqrt((1.0 / 80.0 - 1.0 / 144.0) / n);
  EXPECT_NEAR(m.mean, 0.5, kSigmas * mean_error);
  EXPECT_NEAR(m.variance, 1.0 / 12.0, kSigmas * variance_error);
}

TEST(Random, UniformFillsEqualBinsEvenly) {
  constexpr std::size_t kBins = 100;
  std::array<double, kBins> counts{};
  Random random(5);
  for (std::size_t i = 0; i < kSamples; ++i) {
    counts[static_cast<std::size_t>(random.uniform() * kBins)] += 1.0;
  }
  const double expected = static_cast<double>(kSamples) / kBins;
  double chi_square = 0.0;
  for (const double count : counts) {
    chi_square += (count - expected) * (count - expected) / expected;
  }
  // Chi-square with k - 1 = 99 degrees of freedom: mean 99, variance 2 * 99.
  constexpr double kDegrees = kBins - 1.0;
  EXPECT_LT(chi_square, kDegrees + kSigmas * std::sqrt(2.0 * kDegrees));
}

TEST(Random, ConsecutiveUniformsAreUncorrelated) {
  Random random(17);
  double previous = random.uniform() - 0.5;
  double sum_products = 0.0;
  for (std::size_t i = 0; i < kSamples; ++i) {
    const double current = random.uniform() - 0.5;
    sum_products += previous * current;
    previous = current;
  }
  // Lag-1 correlation of independent draws: mean 0, standard error 1/sqrt(n).
  const double correlation = sum_products / static_cast<double>(kSamples) * 12.0;
  EXPECT_NEAR(correlation, 0.0, kSigmas / std::sqrt(static_cast<double>(kSamples)));
}

TEST(Random, UniformRangeMapsOntoTheRequestedInterval) {
  Random random(23);
  constexpr double kLo = -3.0;
  constexpr double kHi = 5.0;
  const Moments m = moments_of(
      [&] {
        const double x = random.uniform(kLo, kHi);
        EXPECT_GE(x, kLo);
        EXPECT_LT(x, kHi);
        return x;
      },
      kSamples);
  const double width = kHi - kLo;
  const double mean_error = width * std::sqrt(1.0 / 12.0 / static_cast<double>(kSamples));
  EXPECT_NEAR(m.mean, 0.5 * (kLo + kHi), kSigmas * mean_error);
}

TEST(Random, NormalMeanAndVarianceMatchTheStandardNormal) {
  Random random(29);
  const Moments m = moments_of([&] { return random.normal(); }, kSamples);
  const double n = static_cast<double>(kSamples);
  // N(0,1): the mean has standard error 1/sqrt(n), the sample variance
  // sqrt(2/n) (fourth moment 3).
  EXPECT_NEAR(m.mean, 0.0, kSigmas / std::sqrt(n));
  EXPECT_NEAR(m.variance, 1.0, kSigmas * std::sqrt(2.0 / n));
}

TEST(Random, NormalPutsTheGaussianShareWithinOneSigma) {
  // Catches a wrong shape with the right variance. P(|Z| < 1) = erf(1/sqrt 2).
  Random random(31);
  std::size_t inside = 0;
  for (std::size_t i = 0; i < kSamples; ++i) {
    inside += std::abs(random.normal()) < 1.0 ? 1U : 0U;
  }
  const double p = std::erf(1.0 / std::sqrt(2.0));
  const double n = static_cast<double>(kSamples);
  EXPECT_NEAR(static_cast<double>(inside) / n, p, kSigmas * std::sqrt(p * (1.0 - p) / n));
}

TEST(Random, NormalPairsFromBoxMullerAreUncorrelated) {
  // The two variates of a pair share one radius; their product must still
  // average zero (standard error 1/sqrt(pairs) for unit normals).
  Random random(37);
  constexpr std::size_t kPairs = kSamples / 2;
  double sum_products = 0.0;
  for (std::size_t i = 0; i < kPairs; ++i) {
    const double first = random.normal();
    const double second = random.normal();
    sum_products += first * second;
  }
  const double pairs = static_cast<double>(kPairs);
  EXPECT_NEAR(sum_products / pairs, 0.0, kSigmas / std::sqrt(pairs));
}

TEST(Random, NormalWithParametersShiftsAndScales) {
  Random random(41);
  constexpr double kMean = 2.5;
  constexpr double kStddev = 0.3;
  const Moments m = moments_of([&] { return random.normal(kMean, kStddev); }, kSamples);
  const double n = static_cast<double>(kSamples);
  EXPECT_NEAR(m.mean, kMean, kSigmas * kStddev / std::sqrt(n));
  EXPECT_NEAR(m.variance, kStddev * kStddev, kSigmas * kStddev * kStddev * std::sqrt(2.0 / n));
}

}  // namespace
}  // namespace gearshift
