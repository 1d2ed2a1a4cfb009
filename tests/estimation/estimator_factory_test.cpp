// Estimator specs and the factory (estimation/estimator_factory.hpp): every
// documented spec parses; bad specs give an
// InputError naming the spec and what was expected.
#include "gearshift/estimation/estimator_factory.hpp"

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/estimation/anti_spike.hpp"
#include "gearshift/estimation/foaw.hpp"

namespace gearshift::estimation {
namespace {
// Its own namespace: in a unity build this file shares a translation unit.
namespace estimator_factory_test {

constexpr double kResolution = 2.5e-5;  // rad per count, arbitrary but not 1
constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr const char* kWhere = "--estimator";

EstimatorConfig parse(const std::string& spec) {
  return parse_estimator_spec(spec, kWhere, kResolution);
}

TEST(EstimatorSpec, DefaultsAreTwentySamplesOneCountAndNoLimits) {
  const EstimatorConfig config = parse("foaw-best");
  EXPECT_EQ(config.kind, EstimatorKind::FoawBestFit);
  EXPECT_FALSE(config.anti_spike);
  EXPECT_EQ(config.n_max, 20U);
  EXPECT_EQ(config.n_min, 1U);
  EXPECT_DOUBLE_EQ(config.noise_bound, kResolution);
  EXPECT_EQ(config.max_velocity, kInfinity);
  EXPECT_EQ(config.max_acceleration, kInfinity);
  EXPECT_EQ(config.wrap_modulus, 0.0);
}

// The examples and every key of the grammar in the header.
TEST(EstimatorSpec, EveryDocumentedSpecParses) {
  EXPECT_EQ(parse("bd").kind, EstimatorKind::BackwardDifference);
  EXPECT_EQ(parse("foaw-end").kind, EstimatorKind::FoawEndFit);
  EXPECT_EQ(parse("foaw-end:n=25").n_max, 25U);
  EXPECT_EQ(parse("foaw-anchored").kind, EstimatorKind::FoawAnchoredFit);

  const EstimatorConfig documented = parse("antispike+foaw-best:n=25,d=6");
  EXPECT_TRUE(documented.anti_spike);
  EXPECT_EQ(documented.kind, EstimatorKind::FoawBestFit);
  EXPECT_EQ(documented.n_max, 25U);
  EXPECT_DOUBLE_EQ(documented.noise_bound, 6.0 * kResolution);

  const EstimatorConfig limits = parse("antispike+bd:vmax=20,amax=5000,wrap=65536");
  EXPECT_TRUE(limits.anti_spike);
  EXPECT_EQ(limits.kind, EstimatorKind::BackwardDifference);
  EXPECT_DOUBLE_EQ(limits.max_velocity, 20.0);
  EXPECT_DOUBLE_EQ(limits.max_acceleration, 5000.0);
  EXPECT_DOUBLE_EQ(limits.wrap_modulus, 65536.0 * kResolution);

  const EstimatorConfig all =
      parse("antispike+foaw-end:nmin=3,n=64,d=0.5,vmax=2.5,amax=1e3,wrap=4096");
  EXPECT_EQ(all.n_min, 3U);
  EXPECT_EQ(all.n_max, 64U);
  EXPECT_DOUBLE_EQ(all.noise_bound, 0.5 * kResolution);
  EXPECT_DOUBLE_EQ(all.max_velocity, 2.5);
  EXPECT_DOUBLE_EQ(all.max_acceleration, 1000.0);
  EXPECT_DOUBLE_EQ(all.wrap_modulus, 4096.0 * kResolution);

  EXPECT_EQ(parse("foaw-best:n=1,nmin=1").n_max, 1U);
  EXPECT_DOUBLE_EQ(parse("antispike+bd:d=2").noise_bound, 2.0 * kResolution);
}

TEST(EstimatorSpec, FactoryBuildsWhatTheSpecNames) {
  const struct {
    const char* spec;
    const char* name;
  } cases[] = {{"bd", "backward-difference"},
               {"foaw-end", "foaw-end"},
               {"foaw-best:n=25", "foaw-best"},
               {"foaw-anchored:n=25,nmin=2", "foaw-anchored"},
               {"antispike+foaw-anchored", "antispike+foaw-anchored"},
               {"antispike+bd", "antispike+backward-difference"},
               {"antispike+foaw-best:n=25,d=6", "antispike+foaw-best"},
               {"antispike+foaw-end:vmax=10,amax=1000,wrap=65536", "antispike+foaw-end"}};
  for (const auto& c : cases) {
    const std::unique_ptr<VelocityEstimator> estimator = make_velocity_estimator(parse(c.spec));
    ASSERT_NE(estimator, nullptr) << c.spec;
    EXPECT_STREQ(estimator->name(), c.name) << c.spec;
  }
}

// The parsed parameters reach the estimator: a spec-built FOAW gives the same
// estimates and windows as one configured directly.
TEST(EstimatorSpec, SpecBuiltFoawMatchesADirectlyConfiguredOne) {
  const std::unique_ptr<VelocityEstimator> from_spec =
      make_velocity_estimator(parse("foaw-end:n=12,nmin=2,d=2"));
  FoawEstimator direct(FoawConfig{FoawFit::EndFit, 12, 2, 2.0 * kResolution});
  auto* foaw = dynamic_cast<FoawEstimator*>(from_spec.get());
  ASSERT_NE(foaw, nullptr);
  from_spec->reset(0.0);
  direct.reset(0.0);
  for (int k = 1; k < 200; ++k) {
    const double t = k * 1e-3;
    const double position = kResolution * std::floor((0.2 * t + 3.0 * t * t) / kResolution);
    EXPECT_EQ(from_spec->update(position, 1e-3), direct.update(position, 1e-3));
    EXPECT_EQ(foaw->last_window(), direct.last_window());
  }
}

TEST(EstimatorSpec, AntiSpikeLimitsReachTheStage) {
  const std::unique_ptr<VelocityEstimator> estimator =
      make_velocity_estimator(parse("antispike+foaw-best:vmax=3,amax=200,wrap=4096,d=2"));
  auto* decorated = dynamic_cast<AntiSpikeEstimator*>(estimator.get());
  ASSERT_NE(decorated, nullptr);
  const AntiSpikeConfig& stage = decorated->filter().config();
  EXPECT_DOUBLE_EQ(stage.max_velocity, 3.0);
  EXPECT_DOUBLE_EQ(stage.max_acceleration, 200.0);
  EXPECT_DOUBLE_EQ(stage.wrap_modulus, 4096.0 * kResolution);
  EXPECT_DOUBLE_EQ(stage.noise_bound, 2.0 * kResolution);
}

// Each bad spec with a fragment the message must contain (what was expected).
TEST(EstimatorSpec, BadSpecsGiveAnInputErrorNamingTheSpecAndWhatWasExpected) {
  const struct {
    const char* spec;
    const char* expected;
  } cases[] = {
      {"", "expected bd, foaw-end, foaw-best or foaw-anchored"},
      {"kalman", "expected bd, foaw-end, foaw-best or foaw-anchored"},
      {"FOAW-best", "expected bd, foaw-end, foaw-best or foaw-anchored"},
      {"antispike+", "expected bd, foaw-end, foaw-best or foaw-anchored"},
      {"foaw-best+antispike", "expected bd, foaw-end, foaw-best or foaw-anchored"},
      {"foaw-best:", "expected key=value"},
      {"foaw-best:n", "expected key=value"},
      {"foaw-best:=5", "expected key=value"},
      {"foaw-best:n=25,", "expected key=value"},
      {"foaw-best:window=25", "expected n, nmin, d, vmax, amax or wrap"},
      {"foaw-best:N=25", "expected n, nmin, d, vmax, amax or wrap"},
      {"foaw-best:n=abc", "expected an integer from 1 to 64"},
      {"foaw-best:n=", "expected an integer from 1 to 64"},
      {"foaw-best:n=2.5", "expected an integer from 1 to 64"},
      {"foaw-best:n=0", "expected an integer from 1 to 64"},
      {"foaw-best:n=65", "expected an integer from 1 to 64"},
      {"foaw-best:n=-3", "expected an integer from 1 to 64"},
      {"foaw-best:n=99999999999999999999999", "expected an integer from 1 to 64"},
      {"foaw-end:nmin=0", "expected an integer from 1 to 64"},
      {"foaw-end:nmin=21", "expected 1 <= nmin <= n"},
      {"foaw-end:n=5,nmin=6", "expected 1 <= nmin <= n"},
      {"foaw-best:d=0", "d: expected a number in (0, 1000] encoder counts, got 0"},
      {"foaw-best:d=-1", "d: expected a number in (0, 1000] encoder counts, got -1"},
      {"foaw-best:d=one", "d: expected a number in (0, 1000] encoder counts, got \"one\""},
      {"foaw-best:d=1x", "d: expected a number in (0, 1000] encoder counts, got \"1x\""},
      {"foaw-best:d=nan", "got nan"},
      {"foaw-best:d=inf", "got inf"},
      {"foaw-best:d=1e308", "got 1e+308"},
      {"antispike+bd:vmax=0", "vmax: expected a number in (0, 1000] position units/s, got 0"},
      {"antispike+bd:vmax=1e308", "vmax: expected a number in (0, 1000]"},
      {"antispike+bd:amax=fast", "amax: expected a number in (0, 1000000] position units/s^2"},
      {"antispike+bd:wrap=-65536", "wrap: expected a number in (0, 4294967296] encoder counts"},
      {"foaw-best:n=10,n=12", "expected each key at most once"},
      {"bd:n=10", "applies to foaw-end, foaw-best and foaw-anchored only"},
      {"bd:d=1", "applies to foaw-end, foaw-best, foaw-anchored or the antispike+ prefix only"},
      {"foaw-best:vmax=10", "needs the antispike+ prefix"},
      {"bd:wrap=65536", "needs the antispike+ prefix"},
  };
  for (const auto& c : cases) {
    try {
      parse(c.spec);
      ADD_FAILURE() << "accepted \"" << c.spec << "\"";
    } catch (const InputError& error) {
      const std::string message = error.what();
      EXPECT_EQ(error.where(), kWhere) << c.spec;
      EXPECT_NE(message.find("\"" + std::string(c.spec) + "\""), std::string::npos)
          << "message does not name the spec: " << message;
      EXPECT_NE(message.find(c.expected), std::string::npos)
          << "for \"" << c.spec << "\" expected \"" << c.expected << "\" in: " << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  }
}

TEST(EstimatorSpec, ControlCharactersInASpecAreNotEchoed) {
  try {
    parse("foaw\n-best");
    ADD_FAILURE() << "accepted a spec with a newline";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()).find('\n'), std::string::npos) << error.what();
  }
}

TEST(EstimatorSpec, NonPositiveResolutionIsAProgrammingError) {
  EXPECT_THROW(parse_estimator_spec("bd", kWhere, 0.0), std::invalid_argument);
  EXPECT_THROW(parse_estimator_spec("bd", kWhere, -1e-4), std::invalid_argument);
}

TEST(EstimatorFactory, RejectsAFoawWithoutANoiseBound) {
  EstimatorConfig config{};
  config.kind = EstimatorKind::FoawBestFit;  // noise_bound left at 0
  EXPECT_THROW(make_velocity_estimator(config), std::invalid_argument);
}

}  // namespace estimator_factory_test
}  // namespace
}  // namespace gearshift::estimation
