#include "gearshift/calibration/procedures.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"

namespace gearshift::calibration {
namespace {

constexpr Procedure kOrder[] = {Procedure::Torque, Procedure::Ripple, Procedure::Gravity,
                                Procedure::Friction, Procedure::Bode};

// The compensator of `map` at this rate, aligned to the device's rotor
// angle from a reading.
control::RippleCompensator aligned_compensator(const control::RippleMap& map, Bench& bench,
                                               double rate_hz) {
  const device::DeviceCapabilities& caps = bench.device().capabilities();
  control::RippleCompensatorConfig config;
  config.lookahead_s = control::recommended_lookahead_s(caps, 1.0 / rate_hz);
  control::RippleCompensator compensator(map, caps, config);
  device::DeviceReading reading{};
  bench.device().read(reading);
  compensator.align(reading);
  return compensator;
}

}  // namespace

const char* to_string(Procedure procedure) noexcept {
  switch (procedure) {
    case Procedure::Torque:
      return "torque";
    case Procedure::Ripple:
      return "ripple";
    case Procedure::Gravity:
      return "gravity";
    case Procedure::Friction:
      return "friction";
    case Procedure::Bode:
      return "bode";
  }
  return "unknown";
}

std::vector<Procedure> parse_procedures(std::string_view name, const std::string& option) {
  if (name == "all") {
    return {std::begin(kOrder), std::end(kOrder)};
  }
  for (const Procedure p : kOrder) {
    if (name == to_string(p)) {
      return {p};
    }
  }
  throw InputError(option, "unknown procedure '" + std::string(name) +
                               "': expected ripple, torque, gravity, friction, bode or all");
}

Calibration run_procedures(Bench& bench, const std::vector<Procedure>& procedures,
                           const ProcedureSettings& settings, const Calibration* prior,
                           const std::atomic<bool>* stop) {
  Calibration out;
  if (prior != nullptr) {
    out.merge(*prior);
  }
  const double rate_hz = settings.rate_hz > 0.0 ? settings.rate_hz : bench.preset().default_rate_hz;
  out.rate_hz = rate_hz;
  std::optional<control::RippleCompensator> compensator;
  const auto corrections = [&]() {
    Corrections c;
    if (out.torque) {
      for (std::size_t i = 0; i < device::kAxisCount; ++i) {
        c.torque_coefficient[i] = out.torque->coefficient[i].value;
      }
    }
    if (out.ripple) {
      compensator.emplace(aligned_compensator(out.ripple->map, bench, rate_hz));
      c.ripple = &*compensator;
    }
    return c;
  };
  const auto with_rate = [rate_hz](LoopSettings loop) {
    loop.rate_hz = rate_hz;
    return loop;
  };
  for (const Procedure p : kOrder) {
    if (std::find(procedures.begin(), procedures.end(), p) == procedures.end()) {
      continue;
    }
    switch (p) {
      case Procedure::Torque: {
        TorqueOptions o = settings.torque;
        o.loop = with_rate(o.loop);
        out.torque = calibrate_torque(bench, o, corrections(), settings.safety, stop);
        break;
      }
      case Procedure::Ripple: {
        RippleSweepOptions o = settings.ripple;
        o.rate_hz = rate_hz;
        o.torque_coefficient = corrections().torque_coefficient;
        const RippleIdentification identified =
            identify_ripple(bench, o, nullptr, settings.safety, stop);
        // The check: the same sweeps with the map fed forward; what the fit
        // still finds is the residual.
        const control::RippleCompensator check =
            aligned_compensator(identified.map, bench, rate_hz);
        const RippleIdentification residual =
            identify_ripple(bench, o, &check, settings.safety, stop);
        RippleResult result;
        result.map = identified.map;
        result.rotor_offset_rad = identified.rotor_offset_rad;
        for (std::size_t i = 0; i < device::kAxisCount; ++i) {
          double residual_sq = 0.0;
          double raw_sq = 0.0;
          for (const double torque : identified.fits[i].bias_torque_nm) {
            residual_sq += std::pow(periodic_rms(residual.map.axes[i], torque), 2);
            raw_sq += std::pow(periodic_rms(identified.map.axes[i], torque), 2);
          }
          result.residual_fraction[i] = raw_sq > 0.0 ? std::sqrt(residual_sq / raw_sq) : 0.0;
        }
        out.ripple = result;
        break;
      }
      case Procedure::Gravity: {
        GravityOptions o = settings.gravity;
        o.loop = with_rate(o.loop);
        out.gravity = calibrate_gravity(bench, o, corrections(), settings.safety, stop);
        break;
      }
      case Procedure::Friction: {
        FrictionOptions o = settings.friction;
        o.loop = with_rate(o.loop);
        out.friction = calibrate_friction(bench, o, corrections(), settings.safety, stop);
        break;
      }
      case Procedure::Bode: {
        BodeOptions o = settings.bode;
        o.loop = with_rate(o.loop);
        out.bode = calibrate_bode(bench, o, corrections(), settings.safety, stop);
        break;
      }
    }
  }
  return out;
}

}  // namespace gearshift::calibration
