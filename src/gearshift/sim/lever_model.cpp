#include "gearshift/sim/lever_model.hpp"

#include <charconv>
#include <cmath>
#include <string>
#include <string_view>

#include "gearshift/core/input_error.hpp"

namespace gearshift::sim {
namespace {

// Shortest text that reads back as the same double ("0.02", "1e-05", "nan").
std::string format_number(double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

std::string indexed(std::string_view prefix, std::size_t index, std::string_view leaf) {
  return std::string(prefix) + "[" + std::to_string(index) + "]." + std::string(leaf);
}

// Each check throws InputError(key, "<what was expected>, got <value>"); the
// key path equals the TOML preset's (docs/device-format.md) so the loader only
// has to prefix the file name.
void require_finite(const std::string& key, double value) {
  if (!std::isfinite(value)) {
    throw InputError(key, "expected a finite number, got " + format_number(value));
  }
}

void require_positive(const std::string& key, double value) {
  require_finite(key, value);
  if (!(value > 0.0)) {
    throw InputError(key, "expected a positive number, got " + format_number(value));
  }
}

void require_non_negative(const std::string& key, double value) {
  require_finite(key, value);
  if (!(value >= 0.0)) {
    throw InputError(key, "expected a number >= 0, got " + format_number(value));
  }
}

void require_negative(const std::string& key, double value) {
  require_finite(key, value);
  if (!(value < 0.0)) {
    throw InputError(key, "expected a negative number, got " + format_number(value));
  }
}

void require_in_range(const std::string& key, double value, double lo, double hi) {
  require_finite(key, value);
  if (!(value >= lo && value <= hi)) {
    throw InputError(key, "expected a number in [" + format_number(lo) + ", " + format_number(hi) +
                              "], got " + format_number(value));
  }
}

// value >= bound, where the bound is another field of the same section.
void require_at_least(const std::string& key, double value, const char* bound_name, double bound) {
  require_finite(key, value);
  if (!(value >= bound)) {
    throw InputError(key, std::string("must be >= ") + bound_name + " (" + format_number(bound) +
                              "), got " + format_number(value));
  }
}

void require_positive_whole(const std::string& key, double value) {
  require_finite(key, value);
  if (!(value > 0.0) || std::floor(value) != value) {
    throw InputError(key, "expected a positive whole number, got " + format_number(value));
  }
}

void require_whole_in_range(const std::string& key, int value, int lo, int hi) {
  if (value < lo || value > hi) {
    throw InputError(key, "expected a whole number in [" + std::to_string(lo) + ", " +
                              std::to_string(hi) + "], got " + std::to_string(value));
  }
}

void validate_harmonics(const std::string& prefix, const std::vector<Harmonic>& harmonics,
                        bool relative_amplitude) {
  for (std::size_t k = 0; k < harmonics.size(); ++k) {
    const Harmonic& harmonic = harmonics[k];
    require_positive_whole(indexed(prefix, k, "cycles_per_motor_rev"),
                           harmonic.cycles_per_motor_rev);
    const std::string amplitude_key = indexed(prefix, k, "amplitude");
    if (relative_amplitude) {
      // Ripple perturbs the torque constant; beyond 50 % the motor is broken, not rippling.
      require_in_range(amplitude_key, harmonic.amplitude, 0.0, 0.5);
    } else {
      require_non_negative(amplitude_key, harmonic.amplitude);
    }
    require_finite(indexed(prefix, k, "phase_rad"), harmonic.phase_rad);
  }
}

void validate_axis(const AxisModel& axis) {
  const std::string p = "axis." + axis.name + ".";

  require_positive(p + "motor.torque_constant_nm_per_a", axis.motor.torque_constant_nm_per_a);
  require_positive(p + "motor.rotor_inertia_kg_m2", axis.motor.rotor_inertia_kg_m2);
  require_positive(p + "motor.rated_torque_nm", axis.motor.rated_torque_nm);
  validate_harmonics(p + "motor.ripple", axis.motor.ripple, true);
  validate_harmonics(p + "motor.cogging", axis.motor.cogging, false);

  require_positive(p + "amplifier.peak_current_a", axis.amplifier.peak_current_a);
  const std::string continuous_key = p + "amplifier.continuous_current_a";
  require_positive(continuous_key, axis.amplifier.continuous_current_a);
  if (axis.amplifier.continuous_current_a > axis.amplifier.peak_current_a) {
    throw InputError(continuous_key, "must be <= peak_current_a (" +
                                         format_number(axis.amplifier.peak_current_a) + "), got " +
                                         format_number(axis.amplifier.continuous_current_a));
  }
  require_positive(p + "amplifier.bandwidth_hz", axis.amplifier.bandwidth_hz);
  require_non_negative(p + "amplifier.command_lsb_nm", axis.amplifier.command_lsb_nm);
  require_non_negative(p + "amplifier.configured_torque_constant_nm_per_a",
                       axis.amplifier.configured_torque_constant_nm_per_a);

  require_positive(p + "transmission.ratio", axis.transmission.ratio);
  require_non_negative(p + "transmission.pulley_inertia_kg_m2",
                       axis.transmission.pulley_inertia_kg_m2);
  require_non_negative(p + "lever_inertia_kg_m2", axis.lever_inertia_kg_m2);

  require_non_negative(p + "friction.viscous_nm_s_per_rad", axis.friction.viscous_nm_s_per_rad);
  require_non_negative(p + "friction.coulomb_nm", axis.friction.coulomb_nm);
  require_at_least(p + "friction.static_nm", axis.friction.static_nm, "coulomb_nm",
                   axis.friction.coulomb_nm);
  require_positive(p + "friction.stick_velocity_rad_s", axis.friction.stick_velocity_rad_s);

  require_positive_whole(p + "encoder.counts_per_motor_rev", axis.encoder.counts_per_motor_rev);
  require_non_negative(p + "encoder.noise_counts_rms", axis.encoder.noise_counts_rms);
  require_in_range(p + "encoder.spike_probability", axis.encoder.spike_probability, 0.0, 1.0);
  require_non_negative(p + "encoder.spike_amplitude_counts", axis.encoder.spike_amplitude_counts);

  require_negative(p + "limits.min_rad", axis.limits.min_rad);
  require_positive(p + "limits.max_rad", axis.limits.max_rad);
  require_positive(p + "limits.stop_stiffness_nm_per_rad", axis.limits.stop_stiffness_nm_per_rad);
  require_non_negative(p + "limits.stop_damping_nm_s_per_rad",
                       axis.limits.stop_damping_nm_s_per_rad);
}

constexpr std::array<std::string_view, device::kAxisCount> kAxisNames{"selection", "engagement"};

}  // namespace

double AxisModel::joint_inertia_kg_m2() const noexcept {
  const double ratio = transmission.ratio;
  return lever_inertia_kg_m2 +
         ratio * ratio * (motor.rotor_inertia_kg_m2 + transmission.pulley_inertia_kg_m2);
}

void LeverModel::validate() const {
  if (name.empty()) {
    throw InputError("name", "expected a non-empty device name");
  }

  require_positive("geometry.lever_length_m", geometry.lever_length_m);
  require_non_negative("geometry.knob_height_m", geometry.knob_height_m);
  require_non_negative("gravity.lever_mass_kg", gravity.lever_mass_kg);
  require_non_negative("gravity.com_distance_m", gravity.com_distance_m);

  if (supported_cycle_times_s.empty()) {
    throw InputError("supported_cycle_times_s", "expected at least one cycle time");
  }
  for (std::size_t k = 0; k < supported_cycle_times_s.size(); ++k) {
    const std::string key = "supported_cycle_times_s[" + std::to_string(k) + "]";
    const double period_s = supported_cycle_times_s[k];
    require_positive(key, period_s);
    if (k > 0 && !(period_s > supported_cycle_times_s[k - 1])) {
      throw InputError(key, "expected cycle times in strictly ascending order, got " +
                                format_number(period_s) + " after " +
                                format_number(supported_cycle_times_s[k - 1]));
    }
  }

  require_positive("default_rate_hz", default_rate_hz);
  const double default_period_s = 1.0 / default_rate_hz;
  bool default_supported = false;
  for (const double period_s : supported_cycle_times_s) {
    default_supported =
        default_supported || std::abs(period_s - default_period_s) <= 1e-9 * period_s;
  }
  if (!default_supported) {
    throw InputError("default_rate_hz",
                     "the cycle time 1/default_rate_hz = " + format_number(default_period_s) +
                         " s must be one of supported_cycle_times_s, got " +
                         format_number(default_rate_hz) + " Hz");
  }

  require_whole_in_range("command_delay_cycles", command_delay_cycles, 0, kMaxCommandDelayCycles);
  require_whole_in_range("physics_substeps", physics_substeps, 20, 1000);

  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    if (axes[i].name != kAxisNames[i]) {
      throw InputError("axis." + std::string(kAxisNames[i]),
                       "expected axis " + std::to_string(i) + " to be named \"" +
                           std::string(kAxisNames[i]) + "\", got \"" + axes[i].name + "\"");
    }
  }
  for (const AxisModel& axis : axes) {
    validate_axis(axis);
  }
}

device::DeviceCapabilities LeverModel::capabilities() const {
  device::DeviceCapabilities caps;
  caps.name = name;
  caps.description = description;
  caps.geometry = geometry;
  caps.supported_cycle_times_s = supported_cycle_times_s;
  caps.has_knob_force_sensor = has_knob_force_sensor;
  caps.command_delay_cycles = command_delay_cycles;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const AxisModel& axis = axes[i];
    device::AxisCapabilities& out = caps.axes[i];
    out.name = axis.name;
    out.transmission_ratio = axis.transmission.ratio;
    out.rated_motor_torque_nm = axis.motor.rated_torque_nm;
    // The amplifier's peak current bounds the short-term torque.
    out.peak_motor_torque_nm = axis.motor.torque_constant_nm_per_a * axis.amplifier.peak_current_a;
    out.encoder_counts_per_motor_rev = axis.encoder.counts_per_motor_rev;
    out.joint_min_rad = axis.limits.min_rad;
    out.joint_max_rad = axis.limits.max_rad;
    out.viscous_damping_nm_s_per_rad = axis.friction.viscous_nm_s_per_rad;
    out.coulomb_friction_nm = axis.friction.coulomb_nm;
    out.torque_bandwidth_hz = axis.amplifier.bandwidth_hz;
  }
  return caps;
}

}  // namespace gearshift::sim
