#include "gearshift/sim/hand.hpp"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"

namespace gearshift::sim {
namespace {

GripPreset test_grip() {
  GripPreset grip;
  grip.name = "test";
  grip.mass_kg = 0.7;
  grip.stiffness_n_per_m = 400.0;
  grip.damping_n_s_per_m = 8.0;
  grip.max_force_n = 50.0;
  return grip;
}

TEST(Hand, ForceIsTheSpringDamperLawBelowSaturation) {
  const GripPreset grip = test_grip();
  const Hand hand(grip);
  const HandTarget target{{0.010, -0.020}, {0.3, 0.1}, {2.0, -3.0}};
  const Vec2 knob_m{0.004, -0.012};
  const Vec2 knob_m_s{0.1, 0.4};
  const Vec2 force = hand.force_n(target, knob_m, knob_m_s);
  // F = F_ff + K (x_d - x) + B (v_d - v), per axis.
  EXPECT_NEAR(force.x, 2.0 + 400.0 * (0.010 - 0.004) + 8.0 * (0.3 - 0.1), 1e-12);
  EXPECT_NEAR(force.y, -3.0 + 400.0 * (-0.020 + 0.012) + 8.0 * (0.1 - 0.4), 1e-12);
  ASSERT_LT(norm(force), grip.max_force_n);
}

TEST(Hand, KnobOnTheSetPointFeelsOnlyTheFeedforward) {
  const Hand hand(test_grip());
  const HandTarget target{{0.02, 0.05}, {-0.5, 0.2}, {7.0, 11.0}};
  const Vec2 force = hand.force_n(target, target.position_m, target.velocity_m_s);
  EXPECT_DOUBLE_EQ(force.x, 7.0);
  EXPECT_DOUBLE_EQ(force.y, 11.0);
}

TEST(Hand, SaturationKeepsTheDirectionAndCapsTheMagnitude) {
  const GripPreset grip = test_grip();
  const Hand hand(grip);
  // Unsaturated law would give K * (0.3, -0.4) = (120, -160) N: 200 N.
  const HandTarget target{{0.3, -0.4}, {}, {}};
  const Vec2 force = hand.force_n(target, {}, {});
  EXPECT_NEAR(norm(force), grip.max_force_n, 1e-9);
  const Vec2 unsaturated{120.0, -160.0};
  // Same direction: zero cross product, positive dot product.
  EXPECT_NEAR(force.x * unsaturated.y - force.y * unsaturated.x, 0.0, 1e-9);
  EXPECT_GT(dot(force, unsaturated), 0.0);
}

TEST(Hand, SaturationAppliesToTheVectorNotEachAxis) {
  GripPreset grip = test_grip();
  grip.max_force_n = 100.0;
  const Hand hand(grip);
  // 80 N on each axis: each below the limit, the vector (113 N) above it.
  const HandTarget target{{}, {}, {80.0, 80.0}};
  const Vec2 force = hand.force_n(target, {}, {});
  EXPECT_NEAR(norm(force), 100.0, 1e-9);
  EXPECT_NEAR(force.x, force.y, 1e-12);
}

TEST(GripPresets, AreNamedFromFingertipToCoContracted) {
  const auto& presets = grip_presets();
  ASSERT_EQ(presets.size(), 4u);
  EXPECT_EQ(presets[0].name, "fingertip");
  EXPECT_EQ(presets[1].name, "relaxed");
  EXPECT_EQ(presets[2].name, "firm");
  EXPECT_EQ(presets[3].name, "co-contracted");
}

TEST(GripPresets, StiffnessDampingAndMassGrowWithGripTension) {
  const auto& presets = grip_presets();
  for (std::size_t i = 1; i < presets.size(); ++i) {
    EXPECT_GT(presets[i].stiffness_n_per_m, presets[i - 1].stiffness_n_per_m) << presets[i].name;
    EXPECT_GT(presets[i].damping_n_s_per_m, presets[i - 1].damping_n_s_per_m) << presets[i].name;
    EXPECT_GT(presets[i].mass_kg, presets[i - 1].mass_kg) << presets[i].name;
  }
}

TEST(GripPresets, StayInsideTheDomainRanges) {
  // Stiffness ~100 N/m to a few thousand N/m, hand force up to ~150 N; a sweep
  // set of 0.05-1.5 kg, 1-40 N s/m (assumptions; sim/hand.cpp).
  for (const GripPreset& preset : grip_presets()) {
    EXPECT_GE(preset.stiffness_n_per_m, 50.0) << preset.name;
    EXPECT_LE(preset.stiffness_n_per_m, 4000.0) << preset.name;
    EXPECT_GE(preset.damping_n_s_per_m, 1.0) << preset.name;
    EXPECT_LE(preset.damping_n_s_per_m, 40.0) << preset.name;
    EXPECT_GE(preset.mass_kg, 0.05) << preset.name;
    EXPECT_LE(preset.mass_kg, 1.5) << preset.name;
    EXPECT_GT(preset.max_force_n, 0.0) << preset.name;
    EXPECT_LE(preset.max_force_n, 150.0) << preset.name;
    EXPECT_FALSE(preset.description.empty()) << preset.name;
  }
}

TEST(GripPresets, LookupByNameReturnsThatPreset) {
  for (const GripPreset& preset : grip_presets()) {
    EXPECT_EQ(&grip_preset(preset.name), &preset);
  }
}

TEST(GripPresets, UnknownNameThrowsInputErrorListingTheValidNames) {
  try {
    grip_preset("iron-fist");
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_EQ(error.where(), "--grip");
    const std::string message = error.what();
    EXPECT_NE(message.find("'iron-fist'"), std::string::npos) << message;
    EXPECT_NE(message.find("fingertip, relaxed, firm, co-contracted"), std::string::npos)
        << message;
  }
}

TEST(GripPresets, NamesAreCaseSensitive) { EXPECT_THROW(grip_preset("Firm"), InputError); }

}  // namespace
}  // namespace gearshift::sim
