#include "gearshift/sim/simulated_lever.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"
#include "sim/test_models.hpp"

namespace gearshift::sim {
namespace {

using device::DeviceReading;
using device::IoResult;
using device::TorqueCommand;
using kinematics::JointAngles;
using testing::test_lever_model;

constexpr double kCycleS = 0.001;  // 1 kHz control

// The test model without the effects that blur a single-effect test: no
// ripple, no cogging, an exact torque reference.
LeverModel ideal_model() {
  LeverModel model = test_lever_model();
  for (AxisModel& axis : model.axes) {
    axis.motor.ripple.clear();
    axis.motor.cogging.clear();
    axis.amplifier.command_lsb_nm = 0.0;
  }
  return model;
}

PlantOptions frictionless_without_gravity() {
  PlantOptions options;
  options.gravity = false;
  options.friction = false;
  return options;
}

void run_cycles(SimulatedLever& plant, int cycles, double dt_s = kCycleS) {
  for (int k = 0; k < cycles; ++k) {
    plant.advance(dt_s);
  }
}

double joint_resolution_rad(const LeverModel& model, std::size_t axis) {
  return kTwoPi /
         (model.axes[axis].encoder.counts_per_motor_rev * model.axes[axis].transmission.ratio);
}

double kinetic_energy_j(const SimulatedLever& plant) {
  double energy_j = 0.0;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const double w = plant.truth().axes[i].velocity_rad_s;
    energy_j += 0.5 * plant.model().axes[i].joint_inertia_kg_m2() * w * w;
  }
  return energy_j;
}

// A load that pushes with a constant force and records what the plant told it.
class ConstantForceLoad final : public KnobLoad {
 public:
  ConstantForceLoad(Vec2 force_n, double mass_kg) : force_n_(force_n), mass_kg_(mass_kg) {}
  Vec2 knob_force_n(const KnobKinematics& knob) noexcept override {
    last_ = knob;
    ++calls_;
    return force_n_;
  }
  double attached_mass_kg() const noexcept override { return mass_kg_; }
  const KnobKinematics& last() const { return last_; }
  int calls() const { return calls_; }

 private:
  Vec2 force_n_;
  double mass_kg_;
  KnobKinematics last_{};
  int calls_{0};
};

// ---------------------------------------------------------------- energy ---

TEST(SimulatedLever, VelocityVerletConservesEnergyThroughGravityCoggingAndEndStops) {
  const LeverModel model = test_lever_model();  // two cogging harmonics per axis
  ASSERT_EQ(model.axes[0].motor.cogging.size(), 2U);
  PlantOptions options;
  options.gravity = true;
  options.friction = false;
  options.end_stop_damping = false;
  SimulatedLever plant(model, 1, options);
  plant.set_state({0.05, -0.10}, {2.0, -2.5});

  const double initial_energy_j = plant.mechanical_energy_j();
  const double initial_kinetic_j = kinetic_energy_j(plant);
  double max_error_j = 0.0;
  std::array<double, 2> max_penetration_rad{};
  std::array<int, 2> stop_entries{};
  std::array<bool, 2> was_in_stop{};
  const int cycles = 10000;  // 10 s
  for (int k = 0; k < cycles; ++k) {
    plant.advance(kCycleS);
    max_error_j = std::max(max_error_j, std::abs(plant.mechanical_energy_j() - initial_energy_j));
    for (std::size_t i = 0; i < 2; ++i) {
      const double angle = plant.truth().axes[i].angle_rad;
      const double penetration =
          std::max(angle - model.axes[i].limits.max_rad, model.axes[i].limits.min_rad - angle);
      max_penetration_rad[i] = std::max(max_penetration_rad[i], penetration);
      const bool in_stop = penetration > 0.0;
      stop_entries[i] += (in_stop && !was_in_stop[i]) ? 1 : 0;
      was_in_stop[i] = in_stop;
    }
  }
  const double drift_of_total = max_error_j / initial_energy_j;
  const double drift_of_kinetic = max_error_j / initial_kinetic_j;
  RecordProperty("max_energy_error_j", std::to_string(max_error_j));
  RecordProperty("relative_drift_of_initial_energy", std::to_string(drift_of_total));
  RecordProperty("relative_drift_of_initial_kinetic_energy", std::to_string(drift_of_kinetic));
  std::printf(
      "energy drift over 10 s: max|E-E0| = %.3e J, /E0 = %.3e, /KE0 = %.3e; stop impacts %d, %d\n",
      max_error_j, drift_of_total, drift_of_kinetic, stop_entries[0], stop_entries[1]);

  // The run must exercise what it claims: repeated impacts on both axes.
  EXPECT_GE(stop_entries[0], 10);
  EXPECT_GE(stop_entries[1], 10);
  EXPECT_GT(max_penetration_rad[0], 0.005);
  EXPECT_GT(max_penetration_rad[1], 0.005);
  // Acceptance criterion: 0.1 % of E0. The potential's zero (pivot height) is
  // arbitrary, so also hold the error to 0.1 % of the initial kinetic energy.
  EXPECT_LE(drift_of_total, 1e-3);
  EXPECT_LE(drift_of_kinetic, 1e-3);
  // Time is kept as epoch + n h: ten seconds of 1 ms cycles without round-off drift.
  EXPECT_NEAR(plant.time_s(), 10.0, 1e-12);
}

TEST(SimulatedLever, EnergyIncludesTheLoadsAttachedMass) {
  const LeverModel model = ideal_model();
  SimulatedLever plant(model, 1, frictionless_without_gravity());
  plant.set_state({0.0, 0.0}, {1.0, 0.5});
  const double bare_j = plant.mechanical_energy_j();
  ConstantForceLoad hand({0.0, 0.0}, 0.5);
  plant.attach_load(&hand);
  const double r = model.geometry.radius_m();
  EXPECT_NEAR(plant.mechanical_energy_j() - bare_j, 0.5 * 0.5 * r * r * (1.0 + 0.25), 1e-15);
}

// -------------------------------------------------------------- friction ---

TEST(SimulatedLever, StictionHoldsBelowBreakawayTorqueAndReleasesAbove) {
  const LeverModel model = ideal_model();
  PlantOptions options;
  options.gravity = false;
  for (const double factor : {0.9, 1.1}) {
    SCOPED_TRACE(factor);
    SimulatedLever plant(model, 1, options);
    ASSERT_EQ(plant.enable(), IoResult::Ok);
    const double static_nm = model.axes[0].friction.static_nm;
    ASSERT_EQ(plant.write({{factor * static_nm, -factor * static_nm}}), IoResult::Ok);
    run_cycles(plant, 500);  // 0.5 s
    const PlantTruth& truth = plant.truth();
    if (factor < 1.0) {
      for (const AxisTruth& axis : truth.axes) {
        EXPECT_TRUE(axis.stuck);
        EXPECT_EQ(axis.velocity_rad_s, 0.0);
        EXPECT_EQ(axis.angle_rad, 0.0);
      }
    } else {
      EXPECT_GT(truth.axes[0].angle_rad, 0.05);
      EXPECT_LT(truth.axes[1].angle_rad, -0.05);
      EXPECT_FALSE(truth.axes[0].stuck);
    }
  }
}

TEST(SimulatedLever, SlidingLeverStopsWhereCoulombAndViscousFrictionPredictThenSticks) {
  const LeverModel model = ideal_model();
  PlantOptions options;
  options.gravity = false;
  const AxisModel& axis = model.axes[0];
  const double j = axis.joint_inertia_kg_m2();
  const double b = axis.friction.viscous_nm_s_per_rad;
  const double c = axis.friction.coulomb_nm;
  // Several initial speeds, so that the last sub-step before rest lands at
  // every phase relative to the Karnopp band.
  for (int n = 0; n < 12; ++n) {
    const double w0 = 0.2 + 0.05 * n;
    SCOPED_TRACE(w0);
    SimulatedLever plant(model, 1, options);
    plant.set_state({0.0, 0.0}, {w0, -w0});

    // J w' = -c - b w from w0 > 0 to rest: it stops at t = (J/b) ln(1 + b w0 / c)
    // after theta = (J/b) (w0 - (c/b) ln(1 + b w0 / c)).
    const double expected_stop_s = (j / b) * std::log(1.0 + b * w0 / c);
    const double expected_rad = (j / b) * (w0 - (c / b) * std::log(1.0 + b * w0 / c));
    double stuck_at_s = -1.0;
    while (plant.time_s() < expected_stop_s + 0.01) {
      plant.advance(kCycleS);
      ASSERT_GE(plant.truth().axes[0].velocity_rad_s, 0.0) << "t = " << plant.time_s();
      ASSERT_LE(plant.truth().axes[1].velocity_rad_s, 0.0) << "t = " << plant.time_s();
      if (stuck_at_s < 0.0 && plant.truth().axes[0].stuck) {
        stuck_at_s = plant.time_s();
      }
    }
    EXPECT_GE(stuck_at_s, expected_stop_s - kCycleS);
    EXPECT_LE(stuck_at_s, expected_stop_s + kCycleS);
    EXPECT_NEAR(plant.truth().axes[0].angle_rad, expected_rad, 0.005 * expected_rad);
    EXPECT_NEAR(plant.truth().axes[1].angle_rad, -expected_rad, 0.005 * expected_rad);
    // At rest it stays put: no chattering about zero velocity, no creeping.
    const double resting_angle = plant.truth().axes[0].angle_rad;
    run_cycles(plant, 20);
    for (const AxisTruth& truth : plant.truth().axes) {
      EXPECT_TRUE(truth.stuck);
      EXPECT_EQ(truth.velocity_rad_s, 0.0);
    }
    EXPECT_EQ(plant.truth().axes[0].angle_rad, resting_angle);
  }
}

// --------------------------------------------------------------- encoder ---

TEST(SimulatedLever, EncoderQuantizesToWholeCountsOneCountPerStep) {
  const LeverModel model = ideal_model();
  SimulatedLever plant(model, 1, frictionless_without_gravity());
  const double resolution = joint_resolution_rad(model, 0);
  ASSERT_DOUBLE_EQ(resolution, joint_resolution_rad(model, 1));
  // Half a count per cycle, upward on selection, downward on engagement.
  const double speed = 0.5 * resolution / kCycleS;
  plant.set_state({0.0, 0.0}, {speed, -speed});

  DeviceReading reading;
  ASSERT_EQ(plant.read(reading), IoResult::Ok);
  std::array<double, 2> previous{reading.axes[0].angle_rad, reading.axes[1].angle_rad};
  std::array<int, 2> steps{};
  for (int k = 0; k < 2000; ++k) {
    plant.advance(kCycleS);
    ASSERT_EQ(plant.read(reading), IoResult::Ok);
    for (std::size_t i = 0; i < 2; ++i) {
      const double counts = reading.axes[i].angle_rad / resolution;
      ASSERT_NEAR(counts, std::round(counts), 1e-6);
      const double step = std::round((reading.axes[i].angle_rad - previous[i]) / resolution);
      ASSERT_TRUE(step == 0.0 || step == (i == 0 ? 1.0 : -1.0)) << "step of " << step;
      steps[i] += step != 0.0 ? 1 : 0;
      // The count of the line passed: floor(true angle / resolution), up to
      // the rounding of the angle-to-count product.
      const double true_angle = plant.truth().axes[i].angle_rad;
      const double rounding_rad = 1e-9 * resolution;
      ASSERT_LE(reading.axes[i].angle_rad, true_angle + rounding_rad);
      ASSERT_GT(reading.axes[i].angle_rad, true_angle - resolution - rounding_rad);
      EXPECT_EQ(static_cast<double>(reading.axes[i].raw_counts), std::round(counts));
      previous[i] = reading.axes[i].angle_rad;
    }
  }
  EXPECT_NEAR(steps[0], 1000, 2);
  EXPECT_NEAR(steps[1], 1000, 2);
}

TEST(SimulatedLever, EncoderRegisterWrapNeverMakesTheAngleJump) {
  for (const double direction : {1.0, -1.0}) {
    SCOPED_TRACE(direction);
    LeverModel model = ideal_model();
    for (AxisModel& axis : model.axes) {
      axis.encoder.initial_count = direction > 0.0
                                       ? std::numeric_limits<std::int32_t>::max() - 2000
                                       : std::numeric_limits<std::int32_t>::min() + 2000;
    }
    SimulatedLever plant(model, 1, frictionless_without_gravity());
    const double resolution = joint_resolution_rad(model, 0);
    const double speed = direction * 200.0 * resolution / kCycleS;  // 200 counts per cycle
    plant.set_state({0.0, 0.0}, {speed, speed});

    DeviceReading reading;
    ASSERT_EQ(plant.read(reading), IoResult::Ok);
    EXPECT_EQ(reading.axes[0].angle_rad, 0.0);
    double previous_angle = reading.axes[0].angle_rad;
    std::int32_t previous_raw = reading.axes[0].raw_counts;
    int wraps = 0;
    for (int k = 0; k < 30; ++k) {
      plant.advance(kCycleS);
      ASSERT_EQ(plant.read(reading), IoResult::Ok);
      const std::int32_t raw = reading.axes[0].raw_counts;
      wraps += (raw < 0) != (previous_raw < 0) ? 1 : 0;
      const double step_counts = (reading.axes[0].angle_rad - previous_angle) / resolution;
      EXPECT_NEAR(step_counts, direction * 200.0, 1.5);
      EXPECT_NEAR(reading.axes[0].angle_rad, plant.truth().axes[0].angle_rad, resolution);
      previous_angle = reading.axes[0].angle_rad;
      previous_raw = raw;
    }
    EXPECT_EQ(wraps, 1);

    // Placing the lever far away resets the unwrap memory consistently.
    plant.set_state({0.3, -0.3}, {0.0, 0.0});
    ASSERT_EQ(plant.read(reading), IoResult::Ok);
    EXPECT_NEAR(reading.axes[0].angle_rad, 0.3, resolution);
    EXPECT_NEAR(reading.axes[1].angle_rad, -0.3, resolution);
  }
}

LeverModel noisy_model() {
  LeverModel model = ideal_model();
  for (AxisModel& axis : model.axes) {
    axis.encoder.noise_counts_rms = 2.0;
    axis.encoder.spike_probability = 0.05;
    axis.encoder.spike_amplitude_counts = 1000.0;
  }
  return model;
}

std::vector<DeviceReading> read_many(SimulatedLever& plant, int count) {
  std::vector<DeviceReading> readings(static_cast<std::size_t>(count));
  for (DeviceReading& reading : readings) {
    EXPECT_EQ(plant.read(reading), IoResult::Ok);
  }
  return readings;
}

TEST(SimulatedLever, EncoderNoiseIsReproducibleFromTheSeed) {
  const LeverModel model = noisy_model();
  PlantOptions options;
  options.gravity = false;
  SimulatedLever first(model, 42, options);
  SimulatedLever same_seed(model, 42, options);
  SimulatedLever other_seed(model, 43, options);
  const auto a = read_many(first, 500);
  const auto b = read_many(same_seed, 500);
  const auto c = read_many(other_seed, 500);
  int differences = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    for (std::size_t i = 0; i < 2; ++i) {
      ASSERT_EQ(a[k].axes[i].raw_counts, b[k].axes[i].raw_counts);
      ASSERT_EQ(a[k].axes[i].angle_rad, b[k].axes[i].angle_rad);
      differences += a[k].axes[i].raw_counts != c[k].axes[i].raw_counts ? 1 : 0;
    }
  }
  EXPECT_GT(differences, 500);
}

TEST(SimulatedLever, EncoderNoiseAndSpikesHaveTheConfiguredStatistics) {
  const LeverModel model = noisy_model();
  PlantOptions options;
  options.gravity = false;
  SimulatedLever plant(model, 7, options);  // at rest at zero: the true count is 0
  const double resolution = joint_resolution_rad(model, 0);
  const int reads = 20000;
  int samples = 0;
  int spikes = 0;
  int positive_spikes = 0;
  double noise_sum_sq = 0.0;
  int noise_samples = 0;
  DeviceReading reading;
  for (int k = 0; k < reads; ++k) {
    ASSERT_EQ(plant.read(reading), IoResult::Ok);
    for (const device::AxisReading& axis : reading.axes) {
      const double deviation = axis.raw_counts;
      // Noise and spikes show in the angle too, sample by sample.
      ASSERT_NEAR(axis.angle_rad, deviation * resolution, 1e-15);
      ++samples;
      if (std::abs(deviation) > 500.0) {
        ++spikes;
        positive_spikes += deviation > 0.0 ? 1 : 0;
        EXPECT_NEAR(std::abs(deviation), 1000.0, 20.0);
      } else {
        noise_sum_sq += deviation * deviation;
        ++noise_samples;
      }
    }
  }
  const double p = model.axes[0].encoder.spike_probability;
  const double rate = static_cast<double>(spikes) / samples;
  const double sigma = std::sqrt(p * (1.0 - p) / samples);
  EXPECT_NEAR(rate, p, 5.0 * sigma);
  EXPECT_NEAR(static_cast<double>(positive_spikes) / spikes, 0.5, 0.06);
  // round(2 N(0,1)) has rms sqrt(4 + 1/12) = 2.02 counts.
  EXPECT_NEAR(std::sqrt(noise_sum_sq / noise_samples), std::sqrt(4.0 + 1.0 / 12.0), 0.06);

  // Switched off, the same model reads exact counts.
  options.encoder_noise = false;
  SimulatedLever quiet(model, 7, options);
  for (int k = 0; k < 1000; ++k) {
    ASSERT_EQ(quiet.read(reading), IoResult::Ok);
    ASSERT_EQ(reading.axes[0].raw_counts, 0);
    ASSERT_EQ(reading.axes[1].raw_counts, 0);
  }
}

// ----------------------------------------------------------------- motor ---

struct HarmonicEstimate {
  double amplitude;
  double phase_rad;
};

// Fourier coefficient of samples y(theta) at order h over a whole number of
// periods, by the Riemann sum over the (nearly uniform) angle increments.
HarmonicEstimate fourier(const std::vector<double>& theta, const std::vector<double>& y,
                         double order) {
  double s = 0.0;
  double c = 0.0;
  for (std::size_t k = 0; k + 1 < theta.size(); ++k) {
    const double d = theta[k + 1] - theta[k];
    s += y[k] * std::sin(order * theta[k]) * d;
    c += y[k] * std::cos(order * theta[k]) * d;
  }
  const double span = theta.back() - theta.front();
  s *= 2.0 / span;
  c *= 2.0 / span;
  // a sin(h t + phi) = a cos(phi) sin(h t) + a sin(phi) cos(h t)
  return {std::hypot(s, c), std::atan2(c, s)};
}

TEST(SimulatedLever, TorqueRippleShowsTheConfiguredHarmonics) {
  LeverModel model = ideal_model();
  model.axes[1].motor.ripple = test_lever_model().axes[1].motor.ripple;  // orders 6 and 12
  // A huge inertia keeps the speed nearly constant over several motor turns;
  // wide limits keep the sweep off the end stops.
  model.axes[1].lever_inertia_kg_m2 = 50.0;
  model.axes[1].limits.min_rad = -20.0;
  model.axes[1].limits.max_rad = 20.0;
  SimulatedLever plant(model, 1, frictionless_without_gravity());
  const double ratio = model.axes[1].transmission.ratio;
  plant.set_state({0.0, 0.0}, {0.0, 2.5});  // 25 rad/s at the motor
  ASSERT_EQ(plant.enable(), IoResult::Ok);
  const double command_nm = 1.0;
  ASSERT_EQ(plant.write({{0.0, command_nm}}), IoResult::Ok);
  run_cycles(plant, 10);  // current settled (2 kHz loop)

  std::vector<double> motor_angle;
  std::vector<double> torque;
  DeviceReading reading;
  const double start = ratio * plant.truth().axes[1].angle_rad;
  const double revolutions = 4.0;
  while (ratio * plant.truth().axes[1].angle_rad < start + revolutions * kTwoPi) {
    ASSERT_EQ(plant.read(reading), IoResult::Ok);
    motor_angle.push_back(ratio * plant.truth().axes[1].angle_rad);
    torque.push_back(reading.axes[1].motor_torque_actual_nm);
    plant.advance(kCycleS);
    ASSERT_LT(motor_angle.size(), 5000U);
  }
  motor_angle.push_back(ratio * plant.truth().axes[1].angle_rad);
  torque.push_back(0.0);  // the last point only closes the interval

  // Remove the mean so the sum over a not-quite-whole number of turns leaks
  // nothing from the constant torque into the harmonics.
  double mean_nm = 0.0;
  for (std::size_t k = 0; k + 1 < torque.size(); ++k) {
    mean_nm += torque[k];
  }
  mean_nm /= static_cast<double>(torque.size() - 1);
  for (double& value : torque) {
    value -= mean_nm;
  }
  const double nominal_nm = command_nm / ratio;  // Kt i
  EXPECT_NEAR(mean_nm, nominal_nm, 1e-3 * nominal_nm);
  for (const Harmonic& harmonic : model.axes[1].motor.ripple) {
    SCOPED_TRACE(harmonic.cycles_per_motor_rev);
    const HarmonicEstimate estimate = fourier(motor_angle, torque, harmonic.cycles_per_motor_rev);
    EXPECT_NEAR(estimate.amplitude / nominal_nm, harmonic.amplitude, 0.03 * harmonic.amplitude);
    EXPECT_NEAR(estimate.phase_rad, harmonic.phase_rad, 0.05);
  }
  for (const double absent_order : {3.0, 9.0, 24.0}) {
    SCOPED_TRACE(absent_order);
    EXPECT_LT(fourier(motor_angle, torque, absent_order).amplitude / nominal_nm, 5e-4);
  }
}

TEST(SimulatedLever, CoggingTorqueActsWithoutCurrentAndFollowsTheMotorAngle) {
  LeverModel model = ideal_model();
  const Harmonic cogging{24.0, 0.004, 0.5};
  model.axes[0].motor.cogging = {cogging};
  SimulatedLever plant(model, 1, frictionless_without_gravity());
  const double ratio = model.axes[0].transmission.ratio;
  for (const double angle : {0.0, 0.01, 0.0234, -0.1}) {
    plant.set_state({angle, 0.0}, {0.0, 0.0});
    DeviceReading reading;
    ASSERT_EQ(plant.read(reading), IoResult::Ok);
    const double expected_nm =
        cogging.amplitude *
        std::sin(cogging.cycles_per_motor_rev * ratio * angle + cogging.phase_rad);
    EXPECT_NEAR(reading.axes[0].motor_torque_actual_nm, expected_nm, 1e-12);
    EXPECT_NEAR(plant.truth().axes[0].joint_torque_nm, ratio * expected_nm, 1e-11);
  }
}

TEST(SimulatedLever, TorqueReferenceIsRoundedToTheCommandResolution) {
  LeverModel model = ideal_model();
  const double lsb_nm = 0.0012;  // motor shaft
  model.axes[0].amplifier.command_lsb_nm = lsb_nm;
  SimulatedLever plant(model, 1, frictionless_without_gravity());
  ASSERT_EQ(plant.enable(), IoResult::Ok);
  // 0.0173 N*m at the joint = 0.00173 N*m at the motor: nearest step 0.0012.
  ASSERT_EQ(plant.write({{0.0173, 0.0173}}), IoResult::Ok);
  run_cycles(plant, 10);
  EXPECT_NEAR(plant.truth().axes[0].motor_torque_nm, lsb_nm, 1e-12);
  EXPECT_NEAR(plant.truth().axes[1].motor_torque_nm, 0.00173, 1e-12);  // exact reference
}

// ------------------------------------------------------ command and drive ---

TEST(SimulatedLever, CommandDelayShiftsTheResponseByWholeCycles) {
  std::vector<std::vector<double>> traces;
  for (const int delay : {0, 2}) {
    SCOPED_TRACE(delay);
    LeverModel model = ideal_model();
    model.command_delay_cycles = delay;
    SimulatedLever plant(model, 1, frictionless_without_gravity());
    ASSERT_EQ(plant.enable(), IoResult::Ok);
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(plant.write({{0.0, 0.0}}), IoResult::Ok);
      plant.advance(kCycleS);
    }
    ASSERT_EQ(plant.write({{1.0, -1.0}}), IoResult::Ok);  // then held: no further writes
    std::vector<double> trace;
    for (int k = 1; k <= 8; ++k) {
      plant.advance(kCycleS);
      trace.push_back(plant.truth().axes[0].current_a);
      if (k <= delay) {
        EXPECT_EQ(plant.truth().axes[0].current_a, 0.0) << "cycle " << k;
        EXPECT_EQ(plant.truth().axes[1].current_a, 0.0) << "cycle " << k;
      } else {
        EXPECT_GT(plant.truth().axes[0].current_a, 0.0) << "cycle " << k;
        EXPECT_LT(plant.truth().axes[1].current_a, 0.0) << "cycle " << k;
      }
    }
    // Zero-order hold: the step is held without new writes.
    EXPECT_NEAR(trace.back(), 1.0 / 10.0 / 0.5, 1e-9);
    traces.push_back(trace);
  }
  for (std::size_t k = 0; k + 2 < traces[0].size(); ++k) {
    EXPECT_DOUBLE_EQ(traces[1][k + 2], traces[0][k]);
  }
}

TEST(SimulatedLever, AmplifierSaturatesAtPeakCurrentAndFlagsIt) {
  const LeverModel model = ideal_model();
  SimulatedLever plant(model, 1, frictionless_without_gravity());
  ASSERT_EQ(plant.enable(), IoResult::Ok);
  const double peak_joint_nm = plant.capabilities().axes[0].peak_joint_torque_nm();
  ASSERT_DOUBLE_EQ(peak_joint_nm, 45.0);
  ASSERT_EQ(plant.write({{1.5 * peak_joint_nm, -0.5 * peak_joint_nm}}), IoResult::Ok);
  run_cycles(plant, 5);
  DeviceReading reading;
  ASSERT_EQ(plant.read(reading), IoResult::Ok);
  EXPECT_TRUE(reading.axes[0].status.current_limited);
  EXPECT_FALSE(reading.axes[1].status.current_limited);
  EXPECT_NEAR(plant.truth().axes[0].current_a, model.axes[0].amplifier.peak_current_a, 1e-9);
  EXPECT_NEAR(reading.axes[0].motor_torque_actual_nm, 4.5, 1e-9);
  EXPECT_NEAR(reading.axes[1].motor_torque_actual_nm, -2.25, 1e-9);

  ASSERT_EQ(plant.write({{-1.5 * peak_joint_nm, 0.0}}), IoResult::Ok);
  run_cycles(plant, 5);
  ASSERT_EQ(plant.read(reading), IoResult::Ok);
  EXPECT_TRUE(reading.axes[0].status.current_limited);
  EXPECT_NEAR(plant.truth().axes[0].current_a, -model.axes[0].amplifier.peak_current_a, 1e-9);

  ASSERT_EQ(plant.write({{0.9 * peak_joint_nm, 0.0}}), IoResult::Ok);
  run_cycles(plant, 1);
  ASSERT_EQ(plant.read(reading), IoResult::Ok);
  EXPECT_FALSE(reading.axes[0].status.current_limited);
}

TEST(SimulatedLever, CurrentStepResponseHasTheBandwidthsTimeConstant) {
  const LeverModel model = ideal_model();
  SimulatedLever plant(model, 1, frictionless_without_gravity());
  ASSERT_EQ(plant.enable(), IoResult::Ok);
  const double reference_a = 0.2;  // 1 N*m at the joint / 10 / 0.5 N*m/A
  ASSERT_EQ(plant.write({{1.0, 0.0}}), IoResult::Ok);
  const double tau_s = 1.0 / (kTwoPi * model.axes[0].amplifier.bandwidth_hz);
  const double dt_s = 1e-5;
  const double t0 = plant.time_s();
  double crossing_s = -1.0;
  for (int k = 1; k <= 40; ++k) {
    plant.advance(dt_s);
    const double t = plant.time_s() - t0;
    const double fraction = plant.truth().axes[0].current_a / reference_a;
    // First-order lag: i / i_ref = 1 - exp(-t / tau).
    EXPECT_NEAR(fraction, 1.0 - std::exp(-t / tau_s), 1e-9) << "t = " << t;
    if (crossing_s < 0.0 && fraction >= 1.0 - std::exp(-1.0)) {
      crossing_s = t;
    }
  }
  EXPECT_GE(crossing_s, tau_s);
  EXPECT_LT(crossing_s, tau_s + dt_s);
}

TEST(SimulatedLever, NonFiniteCommandIsRejectedAndZeroTorqueApplied) {
  const LeverModel model = ideal_model();
  SimulatedLever plant(model, 1, frictionless_without_gravity());
  ASSERT_EQ(plant.enable(), IoResult::Ok);
  ASSERT_EQ(plant.write({{2.0, 2.0}}), IoResult::Ok);
  run_cycles(plant, 5);
  ASSERT_NEAR(plant.truth().axes[0].current_a, 0.4, 1e-9);
  for (const double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    ASSERT_EQ(plant.write({{2.0, 2.0}}), IoResult::Ok);
    run_cycles(plant, 5);
    EXPECT_EQ(plant.write({{bad, 1.0}}), IoResult::Rejected);
    run_cycles(plant, 10);
    EXPECT_NEAR(plant.truth().axes[0].current_a, 0.0, 1e-12);
    EXPECT_NEAR(plant.truth().axes[1].current_a, 0.0, 1e-12);
  }
}

TEST(SimulatedLever, WriteWhileDisabledIsRejectedAndEnableStartsFromZeroTorque) {
  const LeverModel model = ideal_model();
  SimulatedLever plant(model, 1, frictionless_without_gravity());
  EXPECT_EQ(plant.write({{1.0, 1.0}}), IoResult::Rejected);
  run_cycles(plant, 3);
  EXPECT_EQ(plant.truth().axes[0].current_a, 0.0);

  ASSERT_EQ(plant.enable(), IoResult::Ok);
  DeviceReading reading;
  ASSERT_EQ(plant.read(reading), IoResult::Ok);
  EXPECT_TRUE(reading.axes[0].status.enabled);
  run_cycles(plant, 3);
  EXPECT_EQ(plant.truth().axes[0].current_a, 0.0);  // the refused command is never applied

  ASSERT_EQ(plant.write({{1.0, 1.0}}), IoResult::Ok);
  run_cycles(plant, 3);
  ASSERT_GT(plant.truth().axes[0].current_a, 0.1);
  ASSERT_EQ(plant.disable(), IoResult::Ok);
  EXPECT_EQ(plant.truth().axes[0].current_a, 0.0);  // immediately
  ASSERT_EQ(plant.read(reading), IoResult::Ok);
  EXPECT_FALSE(reading.axes[0].status.enabled);
  EXPECT_EQ(reading.axes[0].motor_torque_actual_nm, 0.0);
  EXPECT_EQ(plant.write({{1.0, 1.0}}), IoResult::Rejected);

  // Re-enabling does not bring back the command held before the disable.
  ASSERT_EQ(plant.enable(), IoResult::Ok);
  run_cycles(plant, 3);
  EXPECT_EQ(plant.truth().axes[0].current_a, 0.0);
}

TEST(SimulatedLever, DisableClearsTheDelayLine) {
  LeverModel model = ideal_model();
  model.command_delay_cycles = 3;
  SimulatedLever plant(model, 1, frictionless_without_gravity());
  ASSERT_EQ(plant.enable(), IoResult::Ok);
  ASSERT_EQ(plant.write({{1.0, 1.0}}), IoResult::Ok);
  run_cycles(plant, 1);  // the command is in flight
  ASSERT_EQ(plant.disable(), IoResult::Ok);
  ASSERT_EQ(plant.enable(), IoResult::Ok);
  for (int k = 0; k < 6; ++k) {
    plant.advance(kCycleS);
    EXPECT_EQ(plant.truth().axes[0].current_a, 0.0) << "cycle " << k;
  }
}

// ------------------------------------------------- load, gravity, truth ---

TEST(SimulatedLever, LoadForceMapsToJointTorqueThroughTheJacobianTranspose) {
  const LeverModel model = ideal_model();
  SimulatedLever plant(model, 1, frictionless_without_gravity());
  const Vec2 force_n{10.0, -6.0};
  const double mass_kg = 0.5;
  ConstantForceLoad load(force_n, mass_kg);
  plant.attach_load(&load);
  const JointAngles q{0.12, -0.2};
  plant.set_state(q, {0.0, 0.0});
  const double dt_s = 1e-4;
  plant.advance(dt_s);

  const Vec2 torque_nm = plant.kinematics().joint_torque_from_knob_force(q, force_n);
  const double r = model.geometry.radius_m();
  for (std::size_t i = 0; i < 2; ++i) {
    const double inertia = model.axes[i].joint_inertia_kg_m2() + mass_kg * r * r;
    const double expected = (i == 0 ? torque_nm.x : torque_nm.y) / inertia * dt_s;
    EXPECT_NEAR(plant.truth().axes[i].velocity_rad_s, expected, 1e-4 * std::abs(expected));
  }
  EXPECT_EQ(plant.truth().load_force_n, force_n);
  DeviceReading reading;
  ASSERT_EQ(plant.read(reading), IoResult::Ok);
  EXPECT_TRUE(reading.knob_force_valid);
  EXPECT_EQ(reading.knob_force_n, force_n);
}

TEST(SimulatedLever, LoadSeesTheTrueKnobStateAtEachSubStep) {
  const LeverModel model = ideal_model();
  SimulatedLever plant(model, 1, frictionless_without_gravity());
  ConstantForceLoad load({0.0, 0.0}, 0.0);
  plant.attach_load(&load);
  plant.set_state({0.1, -0.05}, {0.8, 0.4});
  plant.advance(kCycleS);
  EXPECT_EQ(load.calls(), model.physics_substeps + 1);  // + the evaluation after set_state
  const JointAngles q{plant.truth().axes[0].angle_rad, plant.truth().axes[1].angle_rad};
  const Vec2 knob = plant.kinematics().knob_coordinates(q);
  EXPECT_NEAR(load.last().time_s, plant.time_s(), 1e-15);
  EXPECT_NEAR(load.last().position_m.x, knob.x, 1e-14);
  EXPECT_NEAR(load.last().position_m.y, knob.y, 1e-14);
  EXPECT_NEAR(plant.truth().knob_position_m.x, knob.x, 1e-14);
  EXPECT_NEAR(plant.truth().knob_position_m.y, knob.y, 1e-14);
  const Vec2 velocity = plant.kinematics().knob_velocity(
      q, {plant.truth().axes[0].velocity_rad_s, plant.truth().axes[1].velocity_rad_s});
  EXPECT_NEAR(plant.truth().knob_velocity_m_s.x, velocity.x, 1e-12);
  EXPECT_NEAR(plant.truth().knob_velocity_m_s.y, velocity.y, 1e-12);
  // The load sees the half-step velocity: close to, not equal to, the final one.
  EXPECT_NEAR(load.last().velocity_m_s.x, velocity.x, 1e-6);
  EXPECT_NEAR(load.last().velocity_m_s.y, velocity.y, 1e-6);
}

TEST(SimulatedLever, GravityTorqueMatchesTheLeverStatics) {
  const LeverModel model = ideal_model();
  PlantOptions options = frictionless_without_gravity();
  options.gravity = true;
  SimulatedLever plant(model, 1, options);
  const JointAngles q{-0.15, 0.1};
  plant.set_state(q, {0.0, 0.0});
  const double dt_s = 1e-4;
  plant.advance(dt_s);
  const Vec2 torque_nm = plant.kinematics().gravity_joint_torque(q, model.gravity.lever_mass_kg,
                                                                 model.gravity.com_distance_m);
  // The upright lever is an inverted pendulum: gravity pushes it further out.
  EXPECT_LT(torque_nm.x, 0.0);
  EXPECT_GT(torque_nm.y, 0.0);
  for (std::size_t i = 0; i < 2; ++i) {
    const double expected =
        (i == 0 ? torque_nm.x : torque_nm.y) / model.axes[i].joint_inertia_kg_m2() * dt_s;
    EXPECT_NEAR(plant.truth().axes[i].velocity_rad_s, expected, 1e-4 * std::abs(expected));
  }
}

TEST(SimulatedLever, KnobForceIsInvalidWithoutASensor) {
  LeverModel model = ideal_model();
  model.has_knob_force_sensor = false;
  SimulatedLever plant(model, 1, frictionless_without_gravity());
  ConstantForceLoad load({5.0, 5.0}, 0.0);
  plant.attach_load(&load);
  plant.advance(kCycleS);
  DeviceReading reading;
  ASSERT_EQ(plant.read(reading), IoResult::Ok);
  EXPECT_FALSE(reading.knob_force_valid);
  EXPECT_EQ(reading.knob_force_n, Vec2{});
  EXPECT_EQ(plant.truth().load_force_n, (Vec2{5.0, 5.0}));
}

TEST(SimulatedLever, EndStopPushesTheLeverBackAndDampingDissipates) {
  const LeverModel model = ideal_model();
  for (const bool damping : {false, true}) {
    SCOPED_TRACE(damping);
    PlantOptions options = frictionless_without_gravity();
    options.end_stop_damping = damping;
    SimulatedLever plant(model, 1, options);
    plant.set_state({0.0, 0.0}, {1.0, 0.0});
    const double before_j = plant.mechanical_energy_j();
    run_cycles(plant, 600);                                // 0.3 rad at 1 rad/s, then the bounce
    EXPECT_LT(plant.truth().axes[0].velocity_rad_s, 0.0);  // came back
    EXPECT_LT(plant.truth().axes[0].angle_rad, model.axes[0].limits.max_rad);
    const double after_j = plant.mechanical_energy_j();
    if (damping) {
      EXPECT_LT(after_j, 0.99 * before_j);
    } else {
      EXPECT_NEAR(after_j, before_j, 1e-4 * before_j);
    }
  }
}

TEST(SimulatedLever, ReadingsCarrySequenceAndTimestamp) {
  SimulatedLever plant(ideal_model(), 1, frictionless_without_gravity());
  DeviceReading reading;
  ASSERT_EQ(plant.read(reading), IoResult::Ok);
  const std::uint64_t first = reading.sequence;
  for (int k = 1; k <= 5; ++k) {
    plant.advance(kCycleS);
    ASSERT_EQ(plant.read(reading), IoResult::Ok);
    EXPECT_EQ(reading.sequence, first + static_cast<std::uint64_t>(k));
    EXPECT_NEAR(reading.timestamp_s, k * kCycleS, 1e-15);
    EXPECT_EQ(reading.timestamp_s, plant.time_s());
  }
}

TEST(SimulatedLever, RefusesAnInvalidModel) {
  LeverModel model = ideal_model();
  model.axes[1].limits.stop_stiffness_nm_per_rad = 0.0;
  EXPECT_THROW(SimulatedLever(model, 1), InputError);
}

TEST(SimulatedLever, AdvanceIgnoresNonPositiveOrNonFiniteSteps) {
  SimulatedLever plant(ideal_model(), 1, frictionless_without_gravity());
  plant.set_state({0.0, 0.0}, {1.0, 1.0});
  for (const double dt : {0.0, -0.001, std::numeric_limits<double>::quiet_NaN(),
                          std::numeric_limits<double>::infinity()}) {
    plant.advance(dt);
  }
  EXPECT_EQ(plant.time_s(), 0.0);
  EXPECT_EQ(plant.truth().axes[0].angle_rad, 0.0);
}

}  // namespace
}  // namespace gearshift::sim
