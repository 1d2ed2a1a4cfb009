#include "gearshift/sim/lever_model.hpp"

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"
#include "sim/test_models.hpp"

namespace gearshift::sim {
namespace {

using testing::test_lever_model;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Mutation {
  std::string key;  // the key path the error must name
  std::function<void(LeverModel&)> mutate;
};

AxisModel& selection(LeverModel& m) { return m.axes[0]; }
AxisModel& engagement(LeverModel& m) { return m.axes[1]; }

// One mutation per check category, each breaking exactly one field.
std::vector<Mutation> mutations() {
  return {
      {"name", [](LeverModel& m) { m.name.clear(); }},
      {"geometry.lever_length_m", [](LeverModel& m) { m.geometry.lever_length_m = 0.0; }},
      {"geometry.knob_height_m", [](LeverModel& m) { m.geometry.knob_height_m = -0.01; }},
      {"gravity.lever_mass_kg", [](LeverModel& m) { m.gravity.lever_mass_kg = -1.0; }},
      {"gravity.com_distance_m", [](LeverModel& m) { m.gravity.com_distance_m = kNaN; }},
      {"supported_cycle_times_s", [](LeverModel& m) { m.supported_cycle_times_s.clear(); }},
      {"supported_cycle_times_s[0]", [](LeverModel& m) { m.supported_cycle_times_s[0] = 0.0; }},
      {"supported_cycle_times_s[2]",
       [](LeverModel& m) { m.supported_cycle_times_s[2] = m.supported_cycle_times_s[1]; }},
      {"default_rate_hz", [](LeverModel& m) { m.default_rate_hz = 0.0; }},
      {"default_rate_hz", [](LeverModel& m) { m.default_rate_hz = 3000.0; }},
      {"command_delay_cycles", [](LeverModel& m) { m.command_delay_cycles = -1; }},
      {"command_delay_cycles",
       [](LeverModel& m) { m.command_delay_cycles = kMaxCommandDelayCycles + 1; }},
      {"physics_substeps", [](LeverModel& m) { m.physics_substeps = 19; }},
      {"physics_substeps", [](LeverModel& m) { m.physics_substeps = 1001; }},
      {"axis.selection", [](LeverModel& m) { selection(m).name = "x"; }},
      {"axis.engagement", [](LeverModel& m) { engagement(m).name = "Engagement"; }},
      {"axis.selection.motor.torque_constant_nm_per_a",
       [](LeverModel& m) { selection(m).motor.torque_constant_nm_per_a = 0.0; }},
      {"axis.engagement.motor.rotor_inertia_kg_m2",
       [](LeverModel& m) { engagement(m).motor.rotor_inertia_kg_m2 = -2e-5; }},
      {"axis.engagement.motor.rated_torque_nm",
       [](LeverModel& m) { engagement(m).motor.rated_torque_nm = 0.0; }},
      {"axis.selection.motor.ripple[1].cycles_per_motor_rev",
       [](LeverModel& m) { selection(m).motor.ripple[1].cycles_per_motor_rev = 6.5; }},
      {"axis.selection.motor.ripple[0].cycles_per_motor_rev",
       [](LeverModel& m) { selection(m).motor.ripple[0].cycles_per_motor_rev = 0.0; }},
      {"axis.selection.motor.ripple[1].amplitude",
       [](LeverModel& m) { selection(m).motor.ripple[1].amplitude = 0.6; }},
      {"axis.engagement.motor.ripple[0].amplitude",
       [](LeverModel& m) { engagement(m).motor.ripple[0].amplitude = -0.01; }},
      {"axis.engagement.motor.ripple[0].phase_rad",
       [](LeverModel& m) { engagement(m).motor.ripple[0].phase_rad = kNaN; }},
      {"axis.engagement.motor.cogging[1].cycles_per_motor_rev",
       [](LeverModel& m) { engagement(m).motor.cogging[1].cycles_per_motor_rev = 47.9; }},
      {"axis.selection.motor.cogging[0].amplitude",
       [](LeverModel& m) { selection(m).motor.cogging[0].amplitude = -0.001; }},
      {"axis.selection.amplifier.peak_current_a",
       [](LeverModel& m) { selection(m).amplifier.peak_current_a = 0.0; }},
      {"axis.selection.amplifier.continuous_current_a",
       [](LeverModel& m) { selection(m).amplifier.continuous_current_a = 0.0; }},
      {"axis.engagement.amplifier.continuous_current_a",
       [](LeverModel& m) { engagement(m).amplifier.continuous_current_a = 10.0; }},
      {"axis.engagement.amplifier.bandwidth_hz",
       [](LeverModel& m) { engagement(m).amplifier.bandwidth_hz = 0.0; }},
      {"axis.engagement.amplifier.command_lsb_nm",
       [](LeverModel& m) { engagement(m).amplifier.command_lsb_nm = -1e-3; }},
      {"axis.selection.transmission.ratio",
       [](LeverModel& m) { selection(m).transmission.ratio = 0.0; }},
      {"axis.selection.transmission.pulley_inertia_kg_m2",
       [](LeverModel& m) { selection(m).transmission.pulley_inertia_kg_m2 = -1e-6; }},
      {"axis.engagement.lever_inertia_kg_m2",
       [](LeverModel& m) { engagement(m).lever_inertia_kg_m2 = -1e-3; }},
      {"axis.engagement.friction.viscous_nm_s_per_rad",
       [](LeverModel& m) { engagement(m).friction.viscous_nm_s_per_rad = -0.1; }},
      {"axis.engagement.friction.coulomb_nm",
       [](LeverModel& m) { engagement(m).friction.coulomb_nm = -0.1; }},
      {"axis.engagement.friction.static_nm",
       [](LeverModel& m) { engagement(m).friction.static_nm = 0.05; }},
      {"axis.selection.friction.stick_velocity_rad_s",
       [](LeverModel& m) { selection(m).friction.stick_velocity_rad_s = 0.0; }},
      {"axis.selection.encoder.counts_per_motor_rev",
       [](LeverModel& m) { selection(m).encoder.counts_per_motor_rev = 2000.5; }},
      {"axis.selection.encoder.noise_counts_rms",
       [](LeverModel& m) { selection(m).encoder.noise_counts_rms = -1.0; }},
      {"axis.engagement.encoder.spike_probability",
       [](LeverModel& m) { engagement(m).encoder.spike_probability = 1.5; }},
      {"axis.engagement.encoder.spike_amplitude_counts",
       [](LeverModel& m) { engagement(m).encoder.spike_amplitude_counts = -5.0; }},
      {"axis.selection.limits.min_rad", [](LeverModel& m) { selection(m).limits.min_rad = 0.0; }},
      {"axis.selection.limits.max_rad", [](LeverModel& m) { selection(m).limits.max_rad = -0.1; }},
      {"axis.engagement.limits.stop_stiffness_nm_per_rad",
       [](LeverModel& m) { engagement(m).limits.stop_stiffness_nm_per_rad = 0.0; }},
      {"axis.engagement.limits.stop_damping_nm_s_per_rad",
       [](LeverModel& m) { engagement(m).limits.stop_damping_nm_s_per_rad = -0.5; }},
      {"axis.engagement.limits.stop_damping_nm_s_per_rad",
       [](LeverModel& m) {
         engagement(m).limits.stop_damping_nm_s_per_rad = std::numeric_limits<double>::infinity();
       }},
  };
}

TEST(LeverModel, TestModelIsValid) { EXPECT_NO_THROW(test_lever_model().validate()); }

TEST(LeverModel, EachInvalidFieldIsRejectedNamingItsKeyPath) {
  for (const Mutation& mutation : mutations()) {
    SCOPED_TRACE(mutation.key);
    LeverModel model = test_lever_model();
    mutation.mutate(model);
    try {
      model.validate();
      ADD_FAILURE() << "accepted an invalid " << mutation.key;
    } catch (const InputError& e) {
      EXPECT_EQ(e.where(), mutation.key);
      EXPECT_EQ(std::string(e.what()).rfind(mutation.key + ": ", 0), 0U) << e.what();
    }
  }
}

TEST(LeverModel, StaticBelowCoulombFrictionMessageNamesBothValues) {
  LeverModel model = test_lever_model();
  model.axes[1].friction.coulomb_nm = 0.02;
  model.axes[1].friction.static_nm = 0.01;
  try {
    model.validate();
    FAIL() << "accepted static_nm < coulomb_nm";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "axis.engagement.friction.static_nm: must be >= coulomb_nm (0.02), got 0.01");
  }
}

TEST(LeverModel, NotANumberIsReportedAsNotFinite) {
  LeverModel model = test_lever_model();
  model.axes[0].transmission.ratio = kNaN;
  try {
    model.validate();
    FAIL() << "accepted a NaN ratio";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("expected a finite number"), std::string::npos)
        << e.what();
  }
}

TEST(LeverModel, ChecksRunInDocumentedOrderFirstFailureWins) {
  LeverModel model = test_lever_model();
  model.geometry.lever_length_m = -1.0;
  model.axes[0].motor.torque_constant_nm_per_a = -1.0;
  try {
    model.validate();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "geometry.lever_length_m");
  }
}

TEST(LeverModel, DefaultRateMatchesASupportedCycleTimeWithinRelativeTolerance) {
  LeverModel model = test_lever_model();
  model.supported_cycle_times_s = {1.0 / 3000.0, 0.001};
  model.default_rate_hz = 3000.0 * (1.0 + 1e-12);
  EXPECT_NO_THROW(model.validate());
  model.default_rate_hz = 3000.0 * (1.0 + 1e-6);
  EXPECT_THROW(model.validate(), InputError);
}

TEST(LeverModel, AxisWithoutRippleOrCoggingIsValid) {
  LeverModel model = test_lever_model();
  for (AxisModel& axis : model.axes) {
    axis.motor.ripple.clear();
    axis.motor.cogging.clear();
    axis.friction = {};
  }
  EXPECT_NO_THROW(model.validate());
}

TEST(AxisModel, JointInertiaAddsReflectedMotorSideInertia) {
  AxisModel axis = testing::test_axis("selection", 0.3);
  axis.lever_inertia_kg_m2 = 0.004;
  axis.motor.rotor_inertia_kg_m2 = 3e-5;
  axis.transmission.pulley_inertia_kg_m2 = 1e-5;
  axis.transmission.ratio = 8.0;
  // J = J_lever + n^2 (J_rotor + J_pulley) = 0.004 + 64 * 4e-5
  EXPECT_NEAR(axis.joint_inertia_kg_m2(), 0.00656, 1e-15);
}

TEST(LeverModel, CapabilitiesReportTheModelsFigures) {
  const LeverModel model = test_lever_model();
  const device::DeviceCapabilities caps = model.capabilities();
  EXPECT_EQ(caps.name, model.name);
  EXPECT_EQ(caps.description, model.description);
  EXPECT_DOUBLE_EQ(caps.geometry.radius_m(), 0.23);
  EXPECT_EQ(caps.supported_cycle_times_s, model.supported_cycle_times_s);
  EXPECT_TRUE(caps.has_knob_force_sensor);
  EXPECT_TRUE(caps.supports_cycle_time(0.001));
  EXPECT_FALSE(caps.supports_cycle_time(0.002));
  ASSERT_EQ(caps.axes.size(), 2U);
  EXPECT_EQ(caps.axes[0].name, "selection");
  EXPECT_EQ(caps.axes[1].name, "engagement");
  for (const device::AxisCapabilities& axis : caps.axes) {
    SCOPED_TRACE(axis.name);
    EXPECT_DOUBLE_EQ(axis.transmission_ratio, 10.0);
    EXPECT_DOUBLE_EQ(axis.rated_motor_torque_nm, 1.2);
    // Peak = Kt * I_peak = 0.5 N*m/A * 9 A, times the 10:1 capstan at the joint.
    EXPECT_DOUBLE_EQ(axis.peak_motor_torque_nm, 4.5);
    EXPECT_DOUBLE_EQ(axis.peak_joint_torque_nm(), 45.0);
    EXPECT_DOUBLE_EQ(axis.rated_joint_torque_nm(), 12.0);
    EXPECT_DOUBLE_EQ(axis.encoder_counts_per_motor_rev, 1048576.0);
    EXPECT_DOUBLE_EQ(axis.joint_resolution_rad(), kTwoPi / (1048576.0 * 10.0));
  }
  EXPECT_DOUBLE_EQ(caps.axes[0].joint_min_rad, -0.30);
  EXPECT_DOUBLE_EQ(caps.axes[0].joint_max_rad, 0.30);
  EXPECT_DOUBLE_EQ(caps.axes[1].joint_min_rad, -0.35);
  EXPECT_DOUBLE_EQ(caps.axes[1].joint_max_rad, 0.35);
}

}  // namespace
}  // namespace gearshift::sim
