// Analytic passivity limits (stability/passivity_check.hpp) on hand-computed
// cases. All expected values below are worked out by hand in the comments.
#include "gearshift/stability/passivity_check.hpp"

#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"

namespace gearshift::stability {
namespace {

// thesis-akd knob-equivalent damping: 0.02 N m s/rad over (0.23 m)^2.
constexpr double kKnobDamping = 0.02 / (0.23 * 0.23);

PassivityQuery query(double b, double k, double damping) {
  return PassivityQuery{b, 1000.0, k, damping};
}

TEST(PassivityCheck, ColgateHoldsBelowTheLineAndNamesItBinding) {
  // b = 0.378, T = 1 ms, K = 500, B = 0.1: K T/2 + |B| = 0.25 + 0.1 = 0.35 < 0.378.
  const PassivityReport r = check_passivity(query(0.378, 500.0, 0.1));
  EXPECT_DOUBLE_EQ(r.sample_period_s, 1e-3);
  EXPECT_TRUE(r.colgate_holds);
  EXPECT_NEAR(r.colgate_max_stiffness_n_per_m, 556.0, 1e-9);    // 2 (0.378 - 0.1) / 1e-3
  EXPECT_NEAR(r.stability_max_stiffness_n_per_m, 956.0, 1e-9);  // 2 (0.378 + 0.1) / 1e-3
  EXPECT_TRUE(r.stability_holds);
  EXPECT_TRUE(std::isinf(r.quantization_max_stiffness_n_per_m));
  EXPECT_TRUE(r.quantization_holds);
  EXPECT_NEAR(r.delay_max_stiffness_n_per_m, 556.0, 1e-9);  // d = 0: Colgate's line
  EXPECT_TRUE(r.delay_line_is_rule_of_thumb);
  EXPECT_EQ(r.binding_limit, PassivityLimit::Colgate);
  EXPECT_STREQ(r.binding_limit_name, "colgate");
  EXPECT_NEAR(r.binding_max_stiffness_n_per_m, 556.0, 1e-9);
  EXPECT_TRUE(r.passive);
}

TEST(PassivityCheck, ColgateFailsAboveTheLineWhileGilStabilityStillHolds) {
  // K = 600, B = 0.1: 0.3 + 0.1 = 0.4 > 0.378, yet 600 < 956.
  const PassivityReport r = check_passivity(query(0.378, 600.0, 0.1));
  EXPECT_FALSE(r.colgate_holds);
  EXPECT_TRUE(r.stability_holds);
  EXPECT_FALSE(r.passive);
}

TEST(PassivityCheck, NegativeDampingGivesTheSameColgateLineButALowerStabilityLine) {
  // B = -0.1: |B| = 0.1, so 2 (0.378 - 0.1)/T = 556; Gil: 2 (0.378 - 0.1)/T = 556.
  const PassivityReport r = check_passivity(query(0.378, 500.0, -0.1));
  EXPECT_NEAR(r.colgate_max_stiffness_n_per_m, 556.0, 1e-9);
  EXPECT_NEAR(r.stability_max_stiffness_n_per_m, 556.0, 1e-9);
  EXPECT_TRUE(r.colgate_holds);
}

TEST(PassivityCheck, DampingAtLeastDeviceDampingLeavesNoPassiveStiffness) {
  // |B| = 0.5 > b: b > K T/2 + |B| fails even at K = 0; the line clamps at 0.
  const PassivityReport r = check_passivity(query(0.378, 0.0, 0.5));
  EXPECT_FALSE(r.colgate_holds);
  EXPECT_DOUBLE_EQ(r.colgate_max_stiffness_n_per_m, 0.0);
  EXPECT_DOUBLE_EQ(r.delay_max_stiffness_n_per_m, 0.0);
  EXPECT_NEAR(r.stability_max_stiffness_n_per_m, 1756.0, 1e-9);  // 2 (0.878)/1e-3
  EXPECT_FALSE(r.passive);
}

TEST(PassivityCheck, DelayRuleOfThumbBindsWithOneCycleOfDelay) {
  // d = 1: (b - |B|)/(T (1/2 + 1)) = 0.278 / 1.5e-3 = 185.33...
  PassivityQuery q = query(0.378, 500.0, 0.1);
  q.delay_cycles = 1;
  const PassivityReport r = check_passivity(q);
  EXPECT_NEAR(r.delay_max_stiffness_n_per_m, 0.278 / 1.5e-3, 1e-9);
  EXPECT_FALSE(r.delay_holds);
  EXPECT_TRUE(r.colgate_holds);
  EXPECT_TRUE(r.delay_line_is_rule_of_thumb);
  EXPECT_EQ(r.binding_limit, PassivityLimit::DelayRuleOfThumb);
  EXPECT_STREQ(r.binding_limit_name, "delay_rule_of_thumb");
  EXPECT_NEAR(r.binding_max_stiffness_n_per_m, 0.278 / 1.5e-3, 1e-9);
  EXPECT_FALSE(r.passive);
}

TEST(PassivityCheck, QuantizationFrictionBoundBindsWhenBelowColgate) {
  // f_c = 0.05 N, Delta = 2e-4 m: 2 f_c / Delta = 500 < 2 b / T = 756.
  PassivityQuery q = query(0.378, 600.0, 0.0);
  q.coulomb_friction_n = 0.05;
  q.resolution_m = 2e-4;
  const PassivityReport r = check_passivity(q);
  EXPECT_NEAR(r.quantization_max_stiffness_n_per_m, 500.0, 1e-9);
  EXPECT_FALSE(r.quantization_holds);
  EXPECT_TRUE(r.colgate_holds);  // 0.3 < 0.378
  EXPECT_EQ(r.binding_limit, PassivityLimit::QuantizationFriction);
  EXPECT_STREQ(r.binding_limit_name, "quantization_friction");
  EXPECT_NEAR(r.binding_max_stiffness_n_per_m, 500.0, 1e-9);
  EXPECT_FALSE(r.passive);
}

TEST(PassivityCheck, QuantizationBoundAboveColgateLeavesColgateBinding) {
  // Delta = 1e-4 m: 2 f_c / Delta = 1000 > 756.
  PassivityQuery q = query(0.378, 700.0, 0.0);
  q.coulomb_friction_n = 0.05;
  q.resolution_m = 1e-4;
  const PassivityReport r = check_passivity(q);
  EXPECT_NEAR(r.quantization_max_stiffness_n_per_m, 1000.0, 1e-9);
  EXPECT_EQ(r.binding_limit, PassivityLimit::Colgate);
  EXPECT_NEAR(r.binding_max_stiffness_n_per_m, 756.0, 1e-9);
  EXPECT_TRUE(r.passive);
}

TEST(PassivityCheck, QuantizationWithoutFrictionAllowsNoPositiveStiffness) {
  PassivityQuery q = query(0.378, 1.0, 0.0);
  q.resolution_m = 1e-4;
  const PassivityReport at_one = check_passivity(q);
  EXPECT_DOUBLE_EQ(at_one.quantization_max_stiffness_n_per_m, 0.0);
  EXPECT_FALSE(at_one.quantization_holds);
  EXPECT_EQ(at_one.binding_limit, PassivityLimit::QuantizationFriction);
  q.stiffness_n_per_m = 0.0;
  EXPECT_TRUE(check_passivity(q).quantization_holds);
}

TEST(PassivityCheck, HigherRateRaisesTheColgateLineInProportion) {
  PassivityQuery q = query(kKnobDamping, 0.0, 0.0);
  q.rate_hz = 4000.0;
  EXPECT_NEAR(check_passivity(q).colgate_max_stiffness_n_per_m, 2.0 * kKnobDamping * 4000.0, 1e-9);
}

std::string where_of(const PassivityQuery& q) {
  try {
    check_passivity(q);
  } catch (const InputError& error) {
    return error.where();
  }
  return "(no error)";
}

TEST(PassivityCheck, RejectsBadInputsNamingTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const PassivityQuery good = query(0.378, 500.0, 0.1);
  PassivityQuery q = good;
  q.device_damping_n_s_per_m = -0.1;
  EXPECT_EQ(where_of(q), "device_damping_n_s_per_m");
  q = good;
  q.device_damping_n_s_per_m = nan;
  EXPECT_EQ(where_of(q), "device_damping_n_s_per_m");
  q = good;
  q.rate_hz = 0.0;
  EXPECT_EQ(where_of(q), "rate_hz");
  q = good;
  q.rate_hz = inf;
  EXPECT_EQ(where_of(q), "rate_hz");
  q = good;
  q.stiffness_n_per_m = -1.0;
  EXPECT_EQ(where_of(q), "stiffness_n_per_m");
  q = good;
  q.damping_n_s_per_m = nan;
  EXPECT_EQ(where_of(q), "damping_n_s_per_m");
  q = good;
  q.coulomb_friction_n = -0.01;
  EXPECT_EQ(where_of(q), "coulomb_friction_n");
  q = good;
  q.resolution_m = inf;
  EXPECT_EQ(where_of(q), "resolution_m");
  q = good;
  q.delay_cycles = -1;
  EXPECT_EQ(where_of(q), "delay_cycles");
  EXPECT_EQ(where_of(good), "(no error)");
}

TEST(SmoothExcitationLimit, EqualsGilLineWhileDcBinds) {
  // For B <= b/6 the minimum over frequency is the DC limit 2 (b + B)/T.
  for (const double ratio : {0.0, 0.1, 1.0 / 6.0 - 1e-3, -0.3}) {
    const double damping = ratio * kKnobDamping;
    const double gil = 2.0 * (kKnobDamping + damping) * 1000.0;
    EXPECT_NEAR(smooth_excitation_stiffness_limit(kKnobDamping, 1000.0, damping, 0.98), gil,
                1e-6 * gil)
        << "B/b = " << ratio;
  }
}

TEST(SmoothExcitationLimit, FallsBelowGilLineAtPointFourB) {
  // The closed form of port_energy_test.cpp (also an independent Python run,
  // b = 0.05, T = 1 ms): smooth-sinusoid K_max = 122.8 at B = 0.02 (Gil's line
  // would be 140).
  EXPECT_NEAR(smooth_excitation_stiffness_limit(0.05, 1000.0, 0.02, 0.98), 122.8, 0.05);
  // ... and 119.4 at B = 0.01.
  EXPECT_NEAR(smooth_excitation_stiffness_limit(0.05, 1000.0, 0.01, 0.98), 119.4, 0.05);
}

TEST(SmoothExcitationLimit, RejectsBadBand) {
  EXPECT_THROW(smooth_excitation_stiffness_limit(0.05, 1000.0, 0.0, 0.0), InputError);
  EXPECT_THROW(smooth_excitation_stiffness_limit(0.05, 1000.0, 0.0, 1.5), InputError);
  EXPECT_THROW(smooth_excitation_stiffness_limit(0.05, -1.0, 0.0, 0.5), InputError);
}

}  // namespace
}  // namespace gearshift::stability
