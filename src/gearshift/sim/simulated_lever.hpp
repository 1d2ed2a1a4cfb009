// The simulated 2-DOF lever: the default, embedded device backend. Per axis:
// rotor + transmission + lever inertia, viscous damping, Coulomb friction with
// stiction (Karnopp), cable transmission ratio, torque constant, first-order
// current amplifier with saturation, position-periodic ripple and cogging,
// encoder quantization with optional noise and spikes, zero-order hold of the
// command and a command delay in whole cycles. Gravity acts on the lever;
// elastic end stops bound the joints. See docs/simulator.md.
//
// Time advances only through advance(): the driver calls read(), the control
// tick, write(), then advance(control period). Integration is velocity Verlet
// at `physics_substeps` steps per control cycle.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "gearshift/core/random.hpp"
#include "gearshift/device/device.hpp"
#include "gearshift/kinematics/spherical_lever.hpp"
#include "gearshift/sim/knob_load.hpp"
#include "gearshift/sim/lever_model.hpp"

namespace gearshift::sim {

// Ground truth of one axis, for tests and energy bookkeeping.
struct AxisTruth {
  double angle_rad{0.0};
  double velocity_rad_s{0.0};
  double current_a{0.0};
  double motor_torque_nm{0.0};  // electromagnetic + cogging, motor shaft
  double joint_torque_nm{0.0};  // motor torque through the transmission
  bool stuck{false};            // held by static friction
};

struct PlantTruth {
  double time_s{0.0};
  std::array<AxisTruth, device::kAxisCount> axes{};
  Vec2 knob_position_m{};
  Vec2 knob_velocity_m_s{};
  Vec2 load_force_n{};  // force of the attached load on the knob
};

// Switches for tests that isolate one effect.
struct PlantOptions {
  bool gravity{true};
  bool friction{true};  // viscous, Coulomb and static friction
  bool end_stop_damping{true};
  bool encoder_noise{true};  // noise and spikes as configured
};

class SimulatedLever final : public device::Device {
 public:
  // Allocates nothing after construction. The model must be valid.
  SimulatedLever(const LeverModel& model, std::uint64_t seed, PlantOptions options = {});

  // device::Device
  const device::DeviceCapabilities& capabilities() const noexcept override;
  device::IoResult enable() noexcept override;
  device::IoResult disable() noexcept override;
  device::IoResult read(device::DeviceReading& out) noexcept override;
  device::IoResult write(const device::TorqueCommand& command) noexcept override;

  // Advance the physics by dt_s (normally one control period) in
  // model.physics_substeps equal steps. The command written last is held
  // (ZOH) for the whole interval, after the configured delay.
  void advance(double dt_s) noexcept;

  void attach_load(KnobLoad* load) noexcept { load_ = load; }

  // Place the lever (tests, initial conditions); clears the command history.
  void set_state(kinematics::JointAngles angles, Vec2 joint_velocity_rad_s) noexcept;

  const PlantTruth& truth() const noexcept { return truth_; }
  const LeverModel& model() const noexcept { return model_; }
  const kinematics::SphericalLever& kinematics() const noexcept { return lever_; }
  double time_s() const noexcept { return truth_.time_s; }

  // Mechanical energy of the plant: kinetic (joint inertias plus the load's
  // attached mass) + gravity + cogging + end-stop springs. Conserved when
  // friction, damping, command and load are off; the integrator's drift is
  // measured against it (tests/sim/simulated_lever_test.cpp).
  double mechanical_energy_j() const noexcept;

 private:
  // One term a sin(h theta_m + phi) of a ripple or cogging series, split as
  // a cos(phi) sin(h theta_m) + a sin(phi) cos(h theta_m) so that the sin/cos
  // of each distinct order h is computed once per sub-step and shared.
  struct HarmonicTerm {
    std::size_t order_index{0};   // into AxisConstants::orders
    double sin_coefficient{0.0};  // a cos(phi)
    double cos_coefficient{0.0};  // a sin(phi)
  };
  struct Phasor {
    double sin{0.0};
    double cos{1.0};
  };

  // Per-axis figures derived from the model once, in the constructor.
  struct AxisConstants {
    double ratio{1.0};
    double torque_constant_nm_per_a{0.0};
    double configured_torque_constant_nm_per_a{0.0};  // the drive's current conversion
    double peak_current_a{0.0};
    double command_lsb_nm{0.0};
    double bandwidth_rad_s{0.0};
    double joint_inertia_kg_m2{0.0};  // without the load's attached mass
    double viscous_nm_s_per_rad{0.0};
    double coulomb_nm{0.0};
    double static_nm{0.0};
    double stick_velocity_rad_s{0.0};
    double min_rad{0.0};
    double max_rad{0.0};
    double stop_stiffness_nm_per_rad{0.0};
    double stop_damping_nm_s_per_rad{0.0};
    double counts_per_joint_rad{0.0};
    double joint_rad_per_count{0.0};
    std::int64_t initial_count{0};
    double noise_counts_rms{0.0};
    double spike_probability{0.0};
    double spike_amplitude_counts{0.0};
    std::vector<std::uint64_t> orders;  // distinct harmonic orders, ascending
    std::vector<HarmonicTerm> ripple;
    std::vector<HarmonicTerm> cogging;
  };

  struct AxisRuntime {
    double angle_rad{0.0};
    double velocity_rad_s{0.0};  // holds the half-step velocity inside a sub-step
    double torque_nm{0.0};       // net joint torque after friction (acceleration * J)
    double current_a{0.0};
    double current_reference_a{0.0};
    double current_alpha{0.0};  // exact first-order lag factor for one sub-step
    double motor_torque_nm{0.0};
    double inertia_kg_m2{0.0};  // joint inertia including the load's mass, this cycle
    double stick_band_rad_s{0.0};
    bool saturated{false};
    bool stuck{false};
    std::int64_t unwrapped_count{0};  // the device's wrap-safe accumulation of raw reads
    std::uint32_t last_raw_count{0};
    std::vector<Phasor> phasors;  // scratch: sin/cos of each order, sized once
  };

  void evaluate_torques(double time_s) noexcept;
  double motor_torque_nm(std::size_t axis) noexcept;
  void start_cycle(double dt_s) noexcept;
  void reset_encoder_memory() noexcept;
  void clear_commands() noexcept;
  void update_truth() noexcept;
  std::int64_t true_count(std::size_t axis) const noexcept;
  std::int64_t measured_count(std::size_t axis) noexcept;

  LeverModel model_;
  PlantOptions options_;
  kinematics::SphericalLever lever_;
  device::DeviceCapabilities capabilities_;
  Random random_;
  KnobLoad* load_{nullptr};
  PlantTruth truth_{};
  bool enabled_{false};
  std::uint64_t read_sequence_{0};
  double gravity_torque_scale_nm_{0.0};  // m g com / R, 0 with gravity off
  bool needs_evaluation_{true};          // state was placed: torques are stale

  std::array<AxisConstants, device::kAxisCount> constants_{};
  std::array<AxisRuntime, device::kAxisCount> axes_{};
  Vec2 load_force_n_{};

  // Time: epoch + n h, restarted whenever the step size changes, so that a
  // long run accumulates no round-off.
  double epoch_time_s_{0.0};
  std::uint64_t steps_since_epoch_{0};
  double cycle_dt_s_{0.0};
  double step_s_{0.0};

  // Command written last (held) and the delay line of joint torque commands,
  // in control cycles.
  std::array<double, device::kAxisCount> held_command_nm_{};
  std::array<std::array<double, device::kAxisCount>, kMaxCommandDelayCycles + 1> delay_line_{};
  int delay_head_{0};
};

}  // namespace gearshift::sim
