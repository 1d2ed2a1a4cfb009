// The calibration procedures on the simulated lever, whose truth is known
// (docs/calibration.md), with its encoder noise and spikes, the drives'
// per-mille torque quantization, the command delay, cogging and ripple on:
// each figure within the bound of the plant's own. The plant's
// drives are set up with a torque constant 10 % high, so that the torque
// coefficient to find is 1 / 1.1, not 1.
#include "gearshift/calibration/procedures.hpp"

#include <cmath>
#include <complex>
#include <cstdio>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "gearshift/calibration/bench.hpp"
#include "gearshift/calibration/calibration_file.hpp"
#include "gearshift/core/constants.hpp"
#include "gearshift/device/fault_injector.hpp"
#include "gearshift/io/device_preset.hpp"

namespace gearshift::calibration {
namespace {

constexpr std::uint64_t kProcedureSeed = 424242;

// The preset the procedures are given (Kt 10 % high) and the plant.
struct MisPresetBench {
  sim::LeverModel truth = io::load_device_preset("thesis-akd");
  sim::LeverModel preset = [this] {
    sim::LeverModel p = truth;
    for (sim::AxisModel& axis : p.axes) {
      axis.motor.torque_constant_nm_per_a *= 1.1;
    }
    return p;
  }();
  SimulatedBench bench{preset, plant_with_preset_drives(truth, preset, "test"), kProcedureSeed};
  double true_coefficient() const { return 1.0 / 1.1; }
};

void figure(const std::string& name, double measured, double truth) {
  std::printf("[ calibration ] %-40s measured %.6g, truth %.6g, error %+.2f %%\n", name.c_str(),
              measured, truth, 100.0 * (measured / truth - 1.0));
}

// `calibrate all` once on the mis-preset lever, shared by the tests of the
// figures.
class CalibrateAll : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    rig_ = new MisPresetBench();
    result_ = new Calibration(
        run_procedures(rig_->bench, parse_procedures("all", "procedure"), {}, nullptr, nullptr));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete rig_;
  }
  static inline MisPresetBench* rig_ = nullptr;
  static inline Calibration* result_ = nullptr;
};

TEST_F(CalibrateAll, FindsEachAxissTorqueCoefficientWithinTwoPercent) {
  ASSERT_TRUE(result_->torque.has_value());
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const Estimate& c = result_->torque->coefficient[i];
    figure("torque coefficient " + rig_->truth.axes[i].name, c.value, rig_->true_coefficient());
    EXPECT_NEAR(c.value, rig_->true_coefficient(), 0.02 * rig_->true_coefficient());
    EXPECT_GT(c.uncertainty, 0.0);
    EXPECT_LT(c.uncertainty, 0.01);
  }
}

TEST_F(CalibrateAll, FindsTheLeversMassTimesItsCentreOfMassWithinTwoPercent) {
  ASSERT_TRUE(result_->gravity.has_value());
  const double truth = rig_->truth.gravity.lever_mass_kg * rig_->truth.gravity.com_distance_m;
  figure("gravity m d", result_->gravity->mass_times_com_kg_m.value, truth);
  EXPECT_NEAR(result_->gravity->mass_times_com_kg_m.value, truth, 0.02 * truth);
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    figure("gravity m d " + rig_->truth.axes[i].name, result_->gravity->per_axis[i].value, truth);
    EXPECT_NEAR(result_->gravity->per_axis[i].value, truth, 0.02 * truth);
    EXPECT_GT(result_->gravity->per_axis[i].uncertainty, 0.0);
  }
}

TEST_F(CalibrateAll, FindsCoulombAndViscousFrictionOfEachJointWithinFivePercent) {
  ASSERT_TRUE(result_->friction.has_value());
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const sim::FrictionParams& truth = rig_->truth.axes[i].friction;
    const AxisFriction& got = result_->friction->axes[i];
    figure("coulomb " + rig_->truth.axes[i].name, got.coulomb_nm.value, truth.coulomb_nm);
    figure("viscous " + rig_->truth.axes[i].name, got.viscous_nm_s_per_rad.value,
           truth.viscous_nm_s_per_rad);
    EXPECT_NEAR(got.coulomb_nm.value, truth.coulomb_nm, 0.05 * truth.coulomb_nm);
    EXPECT_NEAR(got.viscous_nm_s_per_rad.value, truth.viscous_nm_s_per_rad,
                0.05 * truth.viscous_nm_s_per_rad);
    EXPECT_EQ(got.friction_nm.size(), result_->friction->speeds_rad_s.size());
  }
}

TEST_F(CalibrateAll, FitsInertiaAndDampingWithinFivePercentAndMeasuresTheModelsOwnResponse) {
  ASSERT_TRUE(result_->bode.has_value());
  const device::DeviceCapabilities caps = rig_->truth.capabilities();
  const double period_s = 1.0 / rig_->truth.default_rate_hz;
  const double md_g = rig_->truth.gravity.lever_mass_kg * rig_->truth.gravity.com_distance_m *
                      kStandardGravity_m_s2;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const AxisBode& axis = result_->bode->axes[i];
    const std::string& name = rig_->truth.axes[i].name;
    const double inertia = rig_->truth.axes[i].joint_inertia_kg_m2();
    const double damping = rig_->truth.axes[i].friction.viscous_nm_s_per_rad;
    figure("bode inertia " + name, axis.inertia_kg_m2.value, inertia);
    figure("bode damping " + name, axis.damping_nm_s_per_rad.value, damping);
    figure("bode stiffness " + name, axis.stiffness_nm_per_rad.value, -md_g);
    EXPECT_NEAR(axis.inertia_kg_m2.value, inertia, 0.05 * inertia);
    EXPECT_NEAR(axis.damping_nm_s_per_rad.value, damping, 0.05 * damping);
    ASSERT_GE(axis.frequency_hz.size(), 8U);
    EXPECT_LE(axis.frequency_hz.front(), 3.0);
    EXPECT_GE(axis.frequency_hz.back(), 100.0);
    for (std::size_t k = 0; k < axis.frequency_hz.size(); ++k) {
      const double f = axis.frequency_hz[k];
      // The model's own response: the plant's inertia and damping and the
      // weight's stiffness at the centre, through its delay and current
      // loop.
      const std::complex<double> model =
          joint_response(f, inertia, damping, -md_g, caps.command_delay_cycles, period_s,
                         caps.axes[i].torque_bandwidth_hz);
      const double db = 20.0 * std::log10(std::abs(model));
      const double deg = std::arg(model) * 180.0 / kPi;
      std::printf("  %s %6.1f Hz: %7.2f dB (model %7.2f), %8.2f deg (model %8.2f)\n", name.c_str(),
                  f, axis.magnitude_db[k], db, axis.phase_deg[k], deg);
      EXPECT_NEAR(axis.magnitude_db[k], db, 1.0) << name << " " << f << " Hz";
      EXPECT_NEAR(std::remainder(axis.phase_deg[k] - deg, 360.0), 0.0, 5.0)
          << name << " " << f << " Hz";
    }
  }
}

TEST_F(CalibrateAll, LeavesUnderTenPercentOfTheRippleAndTheSavedMapGivesTheSameResidual) {
  ASSERT_TRUE(result_->ripple.has_value());
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    figure("ripple residual fraction " + rig_->truth.axes[i].name,
           result_->ripple->residual_fraction[i], 1.0);
    EXPECT_LT(result_->ripple->residual_fraction[i], 0.10);
  }
  // Saved and read back, the map is the same map.
  Calibration saved = *result_;
  saved.date = "2026-12-24T00:00:00Z";
  saved.device = rig_->preset.name;
  const Calibration reloaded = parse_calibration(format_calibration(saved), "saved.toml");
  ASSERT_TRUE(reloaded.ripple.has_value());
  // The same check sweeps on two fresh levers, one with the identified
  // map and one with the reloaded one, find the same residual.
  const auto residual_with = [&](const control::RippleMap& map) {
    MisPresetBench fresh;
    const device::DeviceCapabilities& caps = fresh.bench.device().capabilities();
    control::RippleCompensatorConfig config;
    config.lookahead_s = control::recommended_lookahead_s(caps, 1e-3);
    control::RippleCompensator compensator(map, caps, config);
    device::DeviceReading reading{};
    fresh.bench.device().read(reading);
    compensator.align(reading);
    RippleSweepOptions options;
    options.torque_coefficient = {fresh.true_coefficient(), fresh.true_coefficient()};
    return identify_ripple(fresh.bench, options, &compensator).fits[0].residual_rms_nm;
  };
  const double original = residual_with(result_->ripple->map);
  const double again = residual_with(reloaded.ripple->map);
  EXPECT_EQ(original, again);
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const control::AxisRippleMap& identified = result_->ripple->map.axes[i];
    const control::AxisRippleMap& read_back = reloaded.ripple->map.axes[i];
    for (const auto& [a, b] : {std::pair{&identified.cogging_nm, &read_back.cogging_nm},
                               std::pair{&identified.ripple, &read_back.ripple}}) {
      ASSERT_EQ(a->size(), b->size());
      for (std::size_t k = 0; k < a->size(); ++k) {
        EXPECT_EQ((*a)[k].sin_coefficient, (*b)[k].sin_coefficient);
        EXPECT_EQ((*a)[k].cos_coefficient, (*b)[k].cos_coefficient);
      }
    }
  }
}

// ---- aborts: zero torque first, a named cause ----

// A hand that takes the knob at `from_s`, pushing along engagement.
class GrabbingHand final : public sim::KnobLoad {
 public:
  GrabbingHand(double from_s, double force_n) : from_s_(from_s), force_n_(force_n) {}
  Vec2 knob_force_n(const sim::KnobKinematics& knob) noexcept override {
    return knob.time_s >= from_s_ ? Vec2{0.0, force_n_} : Vec2{};
  }
  double attached_mass_kg() const noexcept override { return 0.0; }

 private:
  double from_s_;
  double force_n_;
};

// The lever at rest with its drives off and no current a while after an abort.
void expect_switched_off(SimulatedBench& bench) {
  for (int k = 0; k < 20; ++k) {
    bench.advance(1e-3);
  }
  device::DeviceReading reading{};
  bench.device().read(reading);
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    EXPECT_FALSE(reading.axes[i].status.enabled);
    EXPECT_EQ(bench.lever().truth().axes[i].current_a, 0.0);
  }
}

AbortCause abort_cause(const std::function<void()>& procedure) {
  try {
    procedure();
  } catch (const Aborted& aborted) {
    std::printf("[ calibration ] %s\n", aborted.what());
    return aborted.cause();
  }
  ADD_FAILURE() << "the procedure did not abort";
  return AbortCause::StopRequested;
}

TEST(CalibrationAborts, AKnobGrabbedDuringFrictionPassesAbortsAsKnobGrabbed) {
  MisPresetBench rig;
  GrabbingHand hand(2.0, 6.0);
  rig.bench.set_disturbance(&hand);
  EXPECT_EQ(abort_cause([&] { calibrate_friction(rig.bench, {}, {}, {}, nullptr); }),
            AbortCause::KnobGrabbed);
  expect_switched_off(rig.bench);
}

// A hand that holds the knob where it is from `from_s` on (a stiff spring).
class HoldingHand final : public sim::KnobLoad {
 public:
  explicit HoldingHand(double from_s) : from_s_(from_s) {}
  Vec2 knob_force_n(const sim::KnobKinematics& knob) noexcept override {
    if (knob.time_s < from_s_) {
      return {};
    }
    if (!holding_) {
      holding_ = true;
      at_m_ = knob.position_m;
    }
    return (at_m_ - knob.position_m) * 20000.0 - knob.velocity_m_s * 50.0;
  }
  double attached_mass_kg() const noexcept override { return 0.0; }

 private:
  double from_s_;
  bool holding_{false};
  Vec2 at_m_{};
};

// A lever without a knob load cell: the loop finds out from its motion.
struct SensorlessBench {
  MisPresetBench rig;
  sim::LeverModel preset = [this] {
    sim::LeverModel p = rig.preset;
    p.has_knob_force_sensor = false;
    return p;
  }();
  SimulatedBench bench{preset,
                       [this] {
                         sim::LeverModel plant =
                             plant_with_preset_drives(rig.truth, preset, "test");
                         plant.has_knob_force_sensor = false;
                         return plant;
                       }(),
                       kProcedureSeed};
};

TEST(CalibrationAborts, AHandHoldingAKnobWithoutLoadCellAbortsAsTrackingLost) {
  SensorlessBench s;
  HoldingHand hand(1.5);
  s.bench.set_disturbance(&hand);
  EXPECT_EQ(abort_cause([&] { calibrate_gravity(s.bench, {}, {}, {}, nullptr); }),
            AbortCause::TrackingLost);
  expect_switched_off(s.bench);
}

TEST(CalibrationAborts, AShoveBeyondTheLoopsTorqueAbortsAsLeftEnvelope) {
  SensorlessBench s;
  GrabbingHand hand(1.0, 60.0);
  s.bench.set_disturbance(&hand);
  EXPECT_EQ(abort_cause([&] { calibrate_gravity(s.bench, {}, {}, {}, nullptr); }),
            AbortCause::LeftEnvelope);
  expect_switched_off(s.bench);
}

// The simulated lever behind a fault injector (an encoder that slips, a
// drive that faults).
class InjectedBench final : public Bench {
 public:
  explicit InjectedBench(SimulatedBench& inner) : inner_(inner), injector_(inner.device()) {}
  device::Device& device() noexcept override { return injector_; }
  const sim::LeverModel& preset() const noexcept override { return inner_.preset(); }
  double time_s() const noexcept override { return inner_.time_s(); }
  void advance(double period_s) override {
    inner_.advance(period_s);
    if (++cycles_ == inject_at_) {
      injector_.inject(what_, 1000, 0.3);
    }
  }
  void set_fixture(const Fixture& fixture) override { inner_.set_fixture(fixture); }
  bool simulated() const noexcept override { return true; }
  void inject_after(int cycles, device::Injection what) {
    inject_at_ = cycles;
    what_ = what;
  }

 private:
  SimulatedBench& inner_;
  device::FaultInjector injector_;
  int cycles_{0};
  int inject_at_{-1};
  device::Injection what_{device::Injection::None};
};

TEST(CalibrationAborts, AnAngleOutsideTheProceduresRangeAbortsAsLeftEnvelope) {
  MisPresetBench rig;
  InjectedBench bench(rig.bench);
  // The engagement reading slips by 0.3 rad for good (a coupling that slid).
  bench.inject_after(1500, device::Injection::EncoderSpike);
  EXPECT_EQ(abort_cause([&] { calibrate_torque(bench, {}, {}, {}, nullptr); }),
            AbortCause::LeftEnvelope);
  expect_switched_off(rig.bench);
}

TEST(CalibrationAborts, ADriveFaultAbortsAsDeviceFault) {
  MisPresetBench rig;
  InjectedBench bench(rig.bench);
  bench.inject_after(800, device::Injection::DriveFault);
  EXPECT_EQ(abort_cause([&] { calibrate_bode(bench, {}, {}, {}, nullptr); }),
            AbortCause::DeviceFault);
  expect_switched_off(rig.bench);
}

TEST(CalibrationAborts, AStopRequestAbortsAsStopRequested) {
  MisPresetBench rig;
  std::atomic<bool> stop{true};
  EXPECT_EQ(abort_cause([&] { calibrate_torque(rig.bench, {}, {}, {}, &stop); }),
            AbortCause::StopRequested);
  expect_switched_off(rig.bench);
}

}  // namespace
}  // namespace gearshift::calibration
