// Ripple identification (thesis 4.2.2.4; docs/ripple-compensation.md): identify the torque
// ripple and cogging map on the simulated plant with known harmonics, by
// forward/reverse constant-velocity sweeps; pass if the residual periodic
// torque with compensation is <= 20 % of the uncompensated one (target
// <= 10 %) and the map error is <= 10 % RMS of the harmonic amplitude
// (the bounds are assumptions).
//
// The plants: the thesis-akd preset (loaded through io/device_preset) and a
// test model with other orders, another ratio and an encoder register that
// wraps during the sweeps. Figures are printed and recorded as test
// properties (ctest --output-on-failure / the XML report show them).
#include "gearshift/calibration/ripple_identification.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/control/ripple_compensation.hpp"
#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/sim/simulated_lever.hpp"
#include "sim/test_models.hpp"

namespace gearshift::calibration {
namespace {

constexpr double kMapErrorBound = 0.10;   // assumption
constexpr double kResidualBound = 0.20;   // assumption (pass)
constexpr double kResidualTarget = 0.10;  // assumption (target, reported)
constexpr std::uint64_t kSeed = 20240611;

// Joint torque the simulated motor delivers for a joint torque command, from
// the model as lever_model.hpp documents it: tau_m = Kt i (1 + sum a_k
// sin(h_k theta_m + phi_k)) + sum c_k sin(h_k theta_m + phi_k), theta_m =
// ratio * theta (current loop settled, no command quantization).
double delivered_by_model(const sim::AxisModel& axis, double joint_angle_rad, double command_nm) {
  const double theta_m = axis.transmission.ratio * joint_angle_rad;
  double ripple = 0.0;
  for (const sim::Harmonic& h : axis.motor.ripple) {
    ripple += h.amplitude * std::sin(h.cycles_per_motor_rev * theta_m + h.phase_rad);
  }
  double cogging_motor_nm = 0.0;
  for (const sim::Harmonic& h : axis.motor.cogging) {
    cogging_motor_nm += h.amplitude * std::sin(h.cycles_per_motor_rev * theta_m + h.phase_rad);
  }
  return command_nm * (1.0 + ripple) + axis.transmission.ratio * cogging_motor_nm;
}

// Residual periodic torque with compensation over uncompensated, both RMS
// over a fine grid of the joint's whole range and over the torque levels.
double residual_fraction(const sim::AxisModel& axis, std::size_t index,
                         const control::RippleCompensator& compensator,
                         const std::vector<double>& torques_nm) {
  double compensated_sq = 0.0;
  double raw_sq = 0.0;
  constexpr int kPoints = 20000;
  for (const double torque : torques_nm) {
    for (int k = 0; k <= kPoints; ++k) {
      const double theta =
          axis.limits.min_rad + (axis.limits.max_rad - axis.limits.min_rad) * k / kPoints;
      kinematics::JointAngles q{};
      Vec2 desired{};
      (index == 0 ? q.theta1_rad : q.theta2_rad) = theta;
      (index == 0 ? desired.x : desired.y) = torque;
      const Vec2 command = compensator.compensate(q, desired);
      const double commanded = index == 0 ? command.x : command.y;
      const double with = delivered_by_model(axis, theta, commanded) - torque;
      const double without = delivered_by_model(axis, theta, torque) - torque;
      compensated_sq += with * with;
      raw_sq += without * without;
    }
  }
  return std::sqrt(compensated_sq / raw_sq);
}

double relative_error(const control::HarmonicSeries& identified,
                      const control::HarmonicSeries& truth) {
  return control::rms_difference(identified, truth) / truth.rms();
}

void report(const std::string& key, double value) {
  std::printf("[ T7 figure ] %s = %.2f %%\n", key.c_str(), 100.0 * value);
  ::testing::Test::RecordProperty(key, std::to_string(100.0 * value) + " %");
}

control::RippleCompensator aligned_compensator(const control::RippleMap& map,
                                               sim::SimulatedLever& lever,
                                               const control::RippleCompensatorConfig& config) {
  control::RippleCompensator compensator(map, lever.capabilities(), config);
  device::DeviceReading reading{};
  lever.read(reading);
  compensator.align(reading);
  return compensator;
}

// ---------------------------------------------------------------------------
// thesis-akd: one identification shared by the tests of the fixture.

class ThesisAkdRipple : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = new sim::LeverModel(io::load_device_preset("thesis-akd"));
    lever_ = new SimulatedBench(*model_, kSeed);
    identification_ = new RippleIdentification(identify_ripple(*lever_));
  }
  static void TearDownTestSuite() {
    delete identification_;
    delete lever_;
    delete model_;
  }
  static std::vector<double> torque_levels(std::size_t axis) {
    const auto& bias = identification_->fits[axis].bias_torque_nm;
    return {bias[0], 0.0, bias[1]};
  }

  static inline sim::LeverModel* model_ = nullptr;
  static inline SimulatedBench* lever_ = nullptr;
  static inline RippleIdentification* identification_ = nullptr;
};

TEST_F(ThesisAkdRipple, IdentifiedMapMatchesThePresetsHarmonicsWithinTenPercentRms) {
  const control::RippleMap truth = ripple_map_from_model(*model_);
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const std::string axis = model_->axes[i].name;
    const control::AxisRippleMap& identified = identification_->map.axes[i];
    ASSERT_FALSE(truth.axes[i].cogging_nm.empty());
    ASSERT_FALSE(truth.axes[i].ripple.empty());
    const double cogging_error = relative_error(identified.cogging_nm, truth.axes[i].cogging_nm);
    const double ripple_error = relative_error(identified.ripple, truth.axes[i].ripple);
    report("thesis-akd." + axis + ".cogging_map_error", cogging_error);
    report("thesis-akd." + axis + ".ripple_map_error", ripple_error);
    EXPECT_LE(cogging_error, kMapErrorBound) << axis;
    EXPECT_LE(ripple_error, kMapErrorBound) << axis;
    // The averaging cancelled the friction the sweeps met: Coulomb plus
    // viscous at the sweep speed.
    const sim::FrictionParams& friction = model_->axes[i].friction;
    const double expected_friction_nm =
        friction.coulomb_nm +
        friction.viscous_nm_s_per_rad * identification_->fits[i].sweep_speed_rad_s;
    std::printf("[ T7 figure ] thesis-akd.%s.friction_nm = %.4f (model %.4f)\n", axis.c_str(),
                identification_->fits[i].friction_nm, expected_friction_nm);
    EXPECT_NEAR(identification_->fits[i].friction_nm, expected_friction_nm,
                0.1 * expected_friction_nm)
        << axis;
    // The fit is indexed as the compensator looks it up: the rotor offset it
    // measured is the simulated encoder's.
    EXPECT_NEAR(
        std::remainder(identification_->rotor_offset_rad[i] - rotor_offsets_from_model(*model_)[i],
                       kTwoPi),
        0.0, 1e-9);
  }
}

TEST_F(ThesisAkdRipple, CompensationLeavesAtMostTwentyPercentOfThePeriodicTorque) {
  control::RippleCompensator compensator = aligned_compensator(
      identification_->map, lever_->lever(), control::RippleCompensatorConfig{});
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const double residual = residual_fraction(model_->axes[i], i, compensator, torque_levels(i));
    report("thesis-akd." + model_->axes[i].name + ".residual_periodic_torque", residual);
    EXPECT_LE(residual, kResidualBound) << model_->axes[i].name;
    EXPECT_LE(residual, kResidualTarget) << model_->axes[i].name << " (target)";
  }
}

TEST_F(ThesisAkdRipple, CompensatedSweepsNeedAtMostTwentyPercentOfThePeriodicEffort) {
  // Closed loop on the plant: sweep again with the identified map feeding
  // forward (looked up one command delay ahead) and identify what the loop
  // still has to fight.
  control::RippleCompensatorConfig config;
  config.lookahead_s = control::recommended_lookahead_s(lever_->lever().capabilities(),
                                                        1.0 / model_->default_rate_hz);
  const control::RippleCompensator compensator =
      aligned_compensator(identification_->map, lever_->lever(), config);
  const RippleIdentification residual = identify_ripple(*lever_, {}, &compensator);
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    double residual_sq = 0.0;
    double raw_sq = 0.0;
    for (const double torque : torque_levels(i)) {
      residual_sq += std::pow(periodic_rms(residual.map.axes[i], torque), 2);
      raw_sq += std::pow(periodic_rms(identification_->map.axes[i], torque), 2);
    }
    const double fraction = std::sqrt(residual_sq / raw_sq);
    report("thesis-akd." + model_->axes[i].name + ".closed_loop_residual_effort", fraction);
    EXPECT_LE(fraction, kResidualBound) << model_->axes[i].name;
  }
}

TEST_F(ThesisAkdRipple, CompensatorAlignedToAnyReadingFindsTheIdentificationsRotorOffset) {
  // Align from a reading at another pose: the offset is a property of the
  // encoder, not of where the lever happens to be.
  sim::SimulatedLever lever(*model_, kSeed + 1);
  lever.set_state({0.123, -0.211}, {});
  control::RippleCompensator compensator(identification_->map, lever.capabilities());
  device::DeviceReading reading{};
  lever.read(reading);
  compensator.align(reading);
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    EXPECT_NEAR(std::remainder(
                    compensator.frames()[i].rotor_offset_rad - identification_->rotor_offset_rad[i],
                    kTwoPi),
                0.0, 1e-9);
  }
}

// ---------------------------------------------------------------------------

TEST(RippleIdentification, CompensatingWithTheModelsOwnMapLeavesNoPeriodicEffort) {
  // Cross-check of the conventions against the plant itself (phases, rotor
  // offset, cogging scaled to the joint): the model's exact map, fed
  // forward, must leave only the identification's own error floor.
  const sim::LeverModel model = io::load_device_preset("thesis-akd");
  SimulatedBench bench(model, kSeed + 2);
  sim::SimulatedLever& lever = bench.lever();
  const control::RippleMap truth = ripple_map_from_model(model);
  control::RippleCompensatorConfig config;
  config.lookahead_s =
      control::recommended_lookahead_s(lever.capabilities(), 1.0 / model.default_rate_hz);
  const control::RippleCompensator compensator = aligned_compensator(truth, lever, config);
  const RippleIdentification residual = identify_ripple(bench, {}, &compensator);
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const double bias = residual.fits[i].bias_torque_nm[1];
    const double fraction =
        periodic_rms(residual.map.axes[i], bias) / periodic_rms(truth.axes[i], bias);
    report("thesis-akd." + model.axes[i].name + ".residual_with_exact_map", fraction);
    EXPECT_LE(fraction, 0.05) << model.axes[i].name;
  }
}

TEST(RippleIdentification, RecoversATestModelWithOtherOrdersRatioAndAWrappingRegister) {
  // The simulator tests' model (ripple at 6 and 12, cogging at 24 and 48 per
  // turn), changed to a 8:1 transmission, no command delay, one count of
  // encoder noise and a register that crosses the 32-bit wrap during the
  // sweeps; the orders come as a plain list that includes 18, which the
  // motor does not have.
  sim::LeverModel model = sim::testing::test_lever_model();
  for (sim::AxisModel& axis : model.axes) {
    axis.transmission.ratio = 8.0;
    axis.encoder.noise_counts_rms = 1.0;
  }
  model.axes[0].encoder.initial_count = 2147483647LL - 20000;  // wraps at +0.015 rad
  model.axes[1].encoder.initial_count = -5000;                 // negative register values
  SimulatedBench bench(model, kSeed + 3);
  sim::SimulatedLever& lever = bench.lever();
  RippleSweepOptions options;
  options.orders = {6.0, 12.0, 18.0, 24.0, 48.0};
  const RippleIdentification identification = identify_ripple(bench, options);
  // The lever is handed back switched off, without the bias fixture.
  device::DeviceReading after{};
  lever.read(after);
  EXPECT_FALSE(after.axes[0].status.enabled);
  lever.advance(0.01);
  EXPECT_EQ(lever.truth().load_force_n, Vec2{});
  const control::RippleMap truth = ripple_map_from_model(model);
  const control::RippleCompensator compensator =
      aligned_compensator(identification.map, lever, control::RippleCompensatorConfig{});
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const std::string axis = "test-model." + model.axes[i].name;
    const control::AxisRippleMap& identified = identification.map.axes[i];
    const double cogging_error = relative_error(identified.cogging_nm, truth.axes[i].cogging_nm);
    const double ripple_error = relative_error(identified.ripple, truth.axes[i].ripple);
    report(axis + ".cogging_map_error", cogging_error);
    report(axis + ".ripple_map_error", ripple_error);
    EXPECT_LE(cogging_error, kMapErrorBound) << axis;
    EXPECT_LE(ripple_error, kMapErrorBound) << axis;
    // The absent order comes out small against the motor's harmonics.
    EXPECT_LE(identified.ripple.term_of_order(18.0).amplitude(), 0.1 * truth.axes[i].ripple.rms());
    EXPECT_LE(identified.cogging_nm.term_of_order(18.0).amplitude(),
              0.1 * truth.axes[i].cogging_nm.rms());

    const auto& bias = identification.fits[i].bias_torque_nm;
    const double residual =
        residual_fraction(model.axes[i], i, compensator, {bias[0], 0.0, bias[1]});
    report(axis + ".residual_periodic_torque", residual);
    EXPECT_LE(residual, kResidualBound) << axis;
  }
}

TEST(RippleIdentification, RejectsOptionsThatCannotIdentifyTheMapWithInputError) {
  const sim::LeverModel model = io::load_device_preset("thesis-akd");
  SimulatedBench lever(model, kSeed);
  const auto rejects = [&](const RippleSweepOptions& options, const std::string& key) {
    try {
      identify_ripple(lever, options);
      ADD_FAILURE() << "accepted options with a bad " << key;
    } catch (const InputError& error) {
      EXPECT_EQ(error.where(), "ripple identification");
      EXPECT_NE(std::string(error.what()).find(key), std::string::npos) << error.what();
    }
  };
  RippleSweepOptions one_level;
  one_level.bias_fraction_of_rated = {0.3, 0.3};  // ripple and cogging inseparable
  rejects(one_level, "bias_fraction_of_rated");
  for (const double order : {0.0, 2.5, -6.0, std::nan("")}) {
    RippleSweepOptions bad_order;
    bad_order.orders = {18.0, order};
    rejects(bad_order, "orders[1]");
  }
  RippleSweepOptions repeated;
  repeated.orders = {18.0, 36.0, 18.0};
  rejects(repeated, "orders[2]");
  RippleSweepOptions too_many;
  for (int h = 1; h <= static_cast<int>(control::kMaxRippleHarmonics) + 1; ++h) {
    too_many.orders.push_back(h);
  }
  rejects(too_many, "orders");
  RippleSweepOptions no_range;
  no_range.range_fraction = 0.0;
  rejects(no_range, "range_fraction");
  // Nothing ran: the lever was never enabled.
  device::DeviceReading reading{};
  lever.device().read(reading);
  EXPECT_FALSE(reading.axes[0].status.enabled);
}

}  // namespace
}  // namespace gearshift::calibration
