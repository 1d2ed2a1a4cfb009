#include "gearshift/calibration/calibration.hpp"

namespace gearshift::calibration {

void Calibration::merge(const Calibration& other) {
  if (other.torque) {
    torque = other.torque;
  }
  if (other.gravity) {
    gravity = other.gravity;
  }
  if (other.friction) {
    friction = other.friction;
  }
  if (other.bode) {
    bode = other.bode;
  }
  if (other.ripple) {
    ripple = other.ripple;
  }
}

DeviceCorrections corrections_from(const Calibration& calibration) {
  DeviceCorrections out;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    if (calibration.torque) {
      out.torque_coefficient[i] = calibration.torque->coefficient[i].value;
    }
    // The damping of the passivity bounds: the friction passes measure it
    // directly (the slope of friction over speed); the Bode fit is the
    // fallback, its damping is the small imaginary part of a response the
    // inertia dominates.
    if (calibration.friction) {
      out.viscous_nm_s_per_rad[i] = calibration.friction->axes[i].viscous_nm_s_per_rad.value;
      out.coulomb_nm[i] = calibration.friction->axes[i].coulomb_nm.value;
    } else if (calibration.bode) {
      out.viscous_nm_s_per_rad[i] = calibration.bode->axes[i].damping_nm_s_per_rad.value;
    }
    if (calibration.bode) {
      out.inertia_kg_m2[i] = calibration.bode->axes[i].inertia_kg_m2.value;
    }
  }
  if (calibration.gravity) {
    out.gravity_mass_times_com_kg_m = calibration.gravity->mass_times_com_kg_m.value;
  }
  if (calibration.ripple) {
    out.ripple = calibration.ripple->map;
  }
  return out;
}

device::DeviceCapabilities corrected_capabilities(const device::DeviceCapabilities& preset,
                                                  const DeviceCorrections& corrections) {
  device::DeviceCapabilities caps = preset;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    // Negative fits (noise about a zero) count as none: zero is the
    // conservative value of both (device.hpp).
    if (corrections.viscous_nm_s_per_rad[i]) {
      caps.axes[i].viscous_damping_nm_s_per_rad =
          std::max(0.0, *corrections.viscous_nm_s_per_rad[i]);
    }
    if (corrections.coulomb_nm[i]) {
      caps.axes[i].coulomb_friction_nm = std::max(0.0, *corrections.coulomb_nm[i]);
    }
  }
  return caps;
}

}  // namespace gearshift::calibration
