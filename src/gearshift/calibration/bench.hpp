// What a calibration procedure needs of the hardware: the device behind
// device::Device, a way to let one control period pass, and the fixture at
// the knob (a mass over a pulley, weights on the capstans). The procedures
// (calibration/*.hpp) run against this interface only: the simulated lever
// now (SimulatedBench), a rig on the bus when its bench lands.
//
// Not real-time: a procedure's own loop runs on the calling thread, in
// simulated time on the simulated lever.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "gearshift/core/vec.hpp"
#include "gearshift/device/device.hpp"
#include "gearshift/sim/lever_model.hpp"
#include "gearshift/sim/simulated_lever.hpp"

namespace gearshift::calibration {

// Something fixed to the knob for a procedure. On a rig the operator fits it
// when asked; on the simulated lever it is a load the plant feels.
struct Fixture {
  enum class Kind : std::uint8_t {
    None,
    // A mass hung on a string over a pulley: a constant pull along the knob
    // axes, knob_force_n, and the mass moving with the knob.
    KnobPull,
    // Weights over the capstans: a constant torque at each joint.
    JointTorque,
  };
  Kind kind{Kind::None};
  Vec2 knob_force_n{};     // KnobPull: {selection, engagement}
  Vec2 joint_torque_nm{};  // JointTorque
  double mass_kg{0.0};     // KnobPull: the mass that moves with the knob

  static Fixture none() noexcept { return {}; }
  static Fixture knob_pull(Vec2 force_n, double mass_kg) noexcept {
    return {Kind::KnobPull, force_n, {}, mass_kg};
  }
  static Fixture joint_torque(Vec2 torque_nm) noexcept {
    return {Kind::JointTorque, {}, torque_nm, 0.0};
  }
};

class Bench {
 public:
  virtual ~Bench() = default;
  Bench() = default;
  Bench(const Bench&) = delete;
  Bench& operator=(const Bench&) = delete;

  virtual device::Device& device() noexcept = 0;
  // The preset the device was set up from: what a procedure may assume
  // (geometry, limits, transmission, the orders of the motors' ripple, the
  // inertia its loops are tuned for). Calibration measures the rest.
  virtual const sim::LeverModel& preset() const noexcept = 0;
  virtual double time_s() const noexcept = 0;
  // One control period passes (the simulated physics advance; a bus
  // exchanges its frame and waits for the next cycle).
  virtual void advance(double period_s) = 0;
  virtual void set_fixture(const Fixture& fixture) = 0;
  // False for hardware, which the CLI starts only with --yes.
  virtual bool simulated() const noexcept = 0;
};

// The simulated lever as a bench: its own plant (the lever the preset
// describes, or another `plant` for a test of a wrong preset), the fixture
// as a load on its knob. An optional extra load (a test's hand grabbing the
// knob) acts beside the fixture.
class SimulatedBench final : public Bench {
 public:
  SimulatedBench(const sim::LeverModel& preset, const sim::LeverModel& plant, std::uint64_t seed);
  explicit SimulatedBench(const sim::LeverModel& preset, std::uint64_t seed = 0x5eed)
      : SimulatedBench(preset, preset, seed) {}
  ~SimulatedBench() override;

  device::Device& device() noexcept override;
  const sim::LeverModel& preset() const noexcept override { return preset_; }
  double time_s() const noexcept override;
  void advance(double period_s) override;
  void set_fixture(const Fixture& fixture) override;
  bool simulated() const noexcept override { return true; }

  sim::SimulatedLever& lever() noexcept;
  // A second load on the knob (not owned; null: none), e.g. a hand.
  void set_disturbance(sim::KnobLoad* load) noexcept;

 private:
  class FixtureLoad;
  sim::LeverModel preset_;
  std::unique_ptr<sim::SimulatedLever> lever_;
  std::unique_ptr<FixtureLoad> load_;
};

// The plant a simulated device whose preset is not the truth runs: the
// physics of `truth`, with drives configured from `preset` (they convert a
// torque command into current with the preset's torque constant). Throws
// InputError(where, ...) unless the two describe the same mechanism
// (geometry, transmission, encoder, joint limits).
sim::LeverModel plant_with_preset_drives(const sim::LeverModel& truth,
                                         const sim::LeverModel& preset, const std::string& where);

}  // namespace gearshift::calibration
