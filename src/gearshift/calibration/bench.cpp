#include "gearshift/calibration/bench.hpp"

#include <string>

#include "gearshift/core/input_error.hpp"
#include "gearshift/kinematics/spherical_lever.hpp"

namespace gearshift::calibration {

// The fixture as the plant feels it, plus an optional second load.
class SimulatedBench::FixtureLoad final : public sim::KnobLoad {
 public:
  explicit FixtureLoad(const kinematics::LeverGeometry& geometry) : lever_(geometry) {}

  void set(const Fixture& fixture) noexcept { fixture_ = fixture; }
  void set_disturbance(sim::KnobLoad* load) noexcept { disturbance_ = load; }

  Vec2 knob_force_n(const sim::KnobKinematics& knob) noexcept override {
    Vec2 force{};
    switch (fixture_.kind) {
      case Fixture::Kind::None:
        break;
      case Fixture::Kind::KnobPull:
        force = fixture_.knob_force_n;
        break;
      case Fixture::Kind::JointTorque:
        // The knob force whose J^T F is exactly that joint torque here.
        force = lever_.knob_force_from_joint_torque(lever_.joint_angles_from_knob(knob.position_m),
                                                    fixture_.joint_torque_nm);
        break;
    }
    if (disturbance_ != nullptr) {
      force = force + disturbance_->knob_force_n(knob);
    }
    return force;
  }
  double attached_mass_kg() const noexcept override {
    return (fixture_.kind == Fixture::Kind::KnobPull ? fixture_.mass_kg : 0.0) +
           (disturbance_ != nullptr ? disturbance_->attached_mass_kg() : 0.0);
  }

 private:
  kinematics::SphericalLever lever_;
  Fixture fixture_{};
  sim::KnobLoad* disturbance_{nullptr};
};

SimulatedBench::SimulatedBench(const sim::LeverModel& preset, const sim::LeverModel& plant,
                               std::uint64_t seed)
    : preset_(preset),
      lever_(std::make_unique<sim::SimulatedLever>(plant, seed)),
      load_(std::make_unique<FixtureLoad>(plant.geometry)) {
  lever_->attach_load(load_.get());
}

SimulatedBench::~SimulatedBench() { lever_->attach_load(nullptr); }

device::Device& SimulatedBench::device() noexcept { return *lever_; }
double SimulatedBench::time_s() const noexcept { return lever_->time_s(); }
void SimulatedBench::advance(double period_s) { lever_->advance(period_s); }
void SimulatedBench::set_fixture(const Fixture& fixture) { load_->set(fixture); }
sim::SimulatedLever& SimulatedBench::lever() noexcept { return *lever_; }
void SimulatedBench::set_disturbance(sim::KnobLoad* load) noexcept { load_->set_disturbance(load); }

sim::LeverModel plant_with_preset_drives(const sim::LeverModel& truth,
                                         const sim::LeverModel& preset, const std::string& where) {
  const auto differ = [&](const std::string& what) {
    throw InputError(where, "the plant '" + truth.name + "' and the preset '" + preset.name +
                                "' differ in " + what +
                                ": expected the same mechanism, with other figures");
  };
  if (truth.geometry.lever_length_m != preset.geometry.lever_length_m ||
      truth.geometry.knob_height_m != preset.geometry.knob_height_m) {
    differ("geometry");
  }
  sim::LeverModel plant = truth;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const sim::AxisModel& t = truth.axes[i];
    const sim::AxisModel& p = preset.axes[i];
    if (t.transmission.ratio != p.transmission.ratio) {
      differ("axis." + t.name + ".transmission.ratio");
    }
    if (t.encoder.counts_per_motor_rev != p.encoder.counts_per_motor_rev) {
      differ("axis." + t.name + ".encoder.counts_per_motor_rev");
    }
    if (t.limits.min_rad != p.limits.min_rad || t.limits.max_rad != p.limits.max_rad) {
      differ("axis." + t.name + ".limits");
    }
    plant.axes[i].amplifier.configured_torque_constant_nm_per_a = p.motor.torque_constant_nm_per_a;
  }
  plant.name = truth.name + " (drives set up from " + preset.name + ")";
  return plant;
}

}  // namespace gearshift::calibration
