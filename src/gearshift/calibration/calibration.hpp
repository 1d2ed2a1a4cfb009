// What the calibration procedures measured on one device: the content of a
// calibration file (docs/calibration.md, calibration_file.hpp), which
// `simulate`, `run` and `serve` load with --calibration. Plain values, SI
// units at the joints; each figure with its uncertainty (one standard
// error) and the procedure's settings; the curves the report plots.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "gearshift/control/ripple_compensation.hpp"
#include "gearshift/device/device.hpp"

namespace gearshift::calibration {

// A measured figure and its standard uncertainty (one standard error).
struct Estimate {
  double value{0.0};
  double uncertainty{0.0};
};

// Per axis: the joint torque the drive applies per N*m commanded (thesis
// 4.2.1: a PD loop holds a known mass at the knob). 1: the preset's torque
// constant is the motor's.
struct TorqueResult {
  double mass_kg{0.05};
  double speed_rad_s{0.0};
  std::array<double, device::kAxisCount> span_rad{};  // half-width of the passes
  std::array<Estimate, device::kAxisCount> coefficient{};
};

// The lever's weight: mass times centre-of-mass distance, from the command
// that holds it across the range (thesis 4.1.1.3), fitted per axis and
// combined.
struct GravityResult {
  double speed_rad_s{0.0};
  Estimate mass_times_com_kg_m{};
  std::array<Estimate, device::kAxisCount> per_axis{};
  // The averaged holding torque over the joint angle and the fitted one.
  std::array<std::vector<double>, device::kAxisCount> angle_rad;
  std::array<std::vector<double>, device::kAxisCount> holding_torque_nm;
  std::array<std::vector<double>, device::kAxisCount> fitted_torque_nm;
};

// Coulomb and viscous friction at each joint, from passes at several
// constant speeds in both directions (thesis 4.2.3): F(v) = f_c + b v.
struct AxisFriction {
  Estimate coulomb_nm{};
  Estimate viscous_nm_s_per_rad{};
  std::vector<double> friction_nm;  // measured at each speed
};
struct FrictionResult {
  std::vector<double> speeds_rad_s;
  std::array<AxisFriction, device::kAxisCount> axes{};
};

// The joint's frequency response under a multisine riding on a slow
// constant-velocity pass (the friction's sign never changes), thesis
// 4.1.1.2 / 4.2.2: theta / tau over frequency, and the inertia, damping and
// stiffness fitted to it (tau = J theta'' + b theta' + k theta).
struct AxisBode {
  Estimate inertia_kg_m2{};
  Estimate damping_nm_s_per_rad{};
  Estimate stiffness_nm_per_rad{};  // negative: the lever's weight tips it over
  std::vector<double> frequency_hz;
  std::vector<double> magnitude_db;  // 20 log10 |theta / tau| in rad / (N*m)
  std::vector<double> phase_deg;
  std::vector<double> fitted_magnitude_db;  // the fitted model, with the delay
  std::vector<double> fitted_phase_deg;
};
struct BodeResult {
  double carrier_speed_rad_s{0.0};
  double delay_s{0.0};  // command to reading, taken as known (the device's delay and hold)
  std::array<AxisBode, device::kAxisCount> axes{};
};

// The motors' ripple and cogging map (thesis 4.2.2.4), with the residual
// the compensation left in a check run.
struct RippleResult {
  control::RippleMap map;
  std::array<double, device::kAxisCount> rotor_offset_rad{};
  // Periodic torque of the check sweep with the map fed forward, over the
  // identification's own: the compensation's residual.
  std::array<double, device::kAxisCount> residual_fraction{};
};

struct Calibration {
  std::string date;  // ISO 8601, UTC
  std::string device;
  std::string device_description;
  std::string plant;  // a simulated device's plant, when it is not the preset's
  std::string gearshift_version;
  std::string command_line;
  double rate_hz{0.0};
  std::optional<TorqueResult> torque;
  std::optional<GravityResult> gravity;
  std::optional<FrictionResult> friction;
  std::optional<BodeResult> bode;
  std::optional<RippleResult> ripple;

  bool empty() const noexcept { return !torque && !gravity && !friction && !bode && !ripple; }
  // Merges the procedures `other` has over this one's.
  void merge(const Calibration& other);
};

// What a session takes from a calibration (session/simulation_session.hpp
// applies it): each figure or, where the calibration has none, the
// preset's.
struct DeviceCorrections {
  std::array<double, device::kAxisCount> torque_coefficient{1.0, 1.0};
  std::optional<double> gravity_mass_times_com_kg_m;
  std::array<std::optional<double>, device::kAxisCount> viscous_nm_s_per_rad{};
  std::array<std::optional<double>, device::kAxisCount> coulomb_nm{};
  std::array<std::optional<double>, device::kAxisCount> inertia_kg_m2{};
  std::optional<control::RippleMap> ripple;
};
DeviceCorrections corrections_from(const Calibration& calibration);

// The capabilities a session with `corrections` assumes: the measured
// damping and friction in place of the preset's (the passivity bounds and
// the stability methods use them).
device::DeviceCapabilities corrected_capabilities(const device::DeviceCapabilities& preset,
                                                  const DeviceCorrections& corrections);

}  // namespace gearshift::calibration
