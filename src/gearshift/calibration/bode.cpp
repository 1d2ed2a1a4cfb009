#include "gearshift/calibration/bode.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "gearshift/calibration/passes.hpp"
#include "gearshift/calibration/ripple_identification.hpp"
#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"

namespace gearshift::calibration {
namespace {

using Complex = std::complex<double>;

constexpr const char* kBodeWhere = "calibrate bode";
constexpr double kBodeSettleS = 0.3;
// A tone this close to a cogging or ripple frequency of the pass is left out
// (the two would not separate within a pass of a few seconds).
constexpr double kMinSeparationHz = 0.5;
constexpr double kLowFrequencyHz = 3.0;
constexpr double kReferenceToneHz = 10.0;
constexpr double kDampingFitMaxHz = 3.5;

// A smooth fade in over [0, in_s] and out over the last out_s of duration_s:
// its value and first two derivatives (smoothstep 3x^2 - 2x^3 at each end).
struct Envelope {
  double in_s{0.0};
  double out_s{0.0};
  double duration_s{0.0};

  std::array<double, 3> at(double t) const noexcept {
    const auto edge = [](double x, double scale) -> std::array<double, 3> {
      if (x <= 0.0) {
        return {0.0, 0.0, 0.0};
      }
      if (x >= 1.0) {
        return {1.0, 0.0, 0.0};
      }
      return {x * x * (3.0 - 2.0 * x), 6.0 * x * (1.0 - x) * scale,
              (6.0 - 12.0 * x) * scale * scale};
    };
    const std::array<double, 3> a = edge(t / in_s, 1.0 / in_s);
    // The falling edge runs backwards in time: its odd derivative flips.
    std::array<double, 3> b = edge((duration_s - t) / out_s, 1.0 / out_s);
    b[1] = -b[1];
    return {a[0] * b[0], a[1] * b[0] + a[0] * b[1], a[2] * b[0] + 2.0 * a[1] * b[1] + a[0] * b[2]};
  }
};

// Phases continuous over frequency (no jump of 360 degrees between tones).
void unwrap_degrees(std::vector<double>& phase_deg) {
  for (std::size_t k = 1; k < phase_deg.size(); ++k) {
    phase_deg[k] -= 360.0 * std::round((phase_deg[k] - phase_deg[k - 1]) / 360.0);
  }
}

double to_db(double magnitude) { return 20.0 * std::log10(magnitude); }
double to_deg(double radians) { return radians * 180.0 / kPi; }

}  // namespace

Complex joint_response(double frequency_hz, double inertia_kg_m2, double damping_nm_s_per_rad,
                       double stiffness_nm_per_rad, int delay_cycles, double period_s,
                       double torque_bandwidth_hz) {
  const double w = kTwoPi * frequency_hz;
  const Complex s(0.0, w);
  const Complex plant =
      1.0 / (inertia_kg_m2 * s * s + damping_nm_s_per_rad * s + stiffness_nm_per_rad);
  const Complex torque_loop =
      torque_bandwidth_hz > 0.0 ? 1.0 / (1.0 + s / (kTwoPi * torque_bandwidth_hz)) : Complex(1.0);
  const double half = 0.5 * w * period_s;
  const double sinc = half > 0.0 ? std::sin(half) / half : 1.0;
  const Complex delay =
      std::exp(Complex(0.0, -w * (static_cast<double>(delay_cycles) + 0.5) * period_s)) * sinc;
  return plant * torque_loop * delay;
}

BodeResult calibrate_bode(Bench& bench, const BodeOptions& options, const Corrections& corrections,
                          const SafetySettings& safety, const std::atomic<bool>* stop) {
  const sim::LeverModel& preset = bench.preset();
  const device::DeviceCapabilities& caps = bench.device().capabilities();
  const double period_s = procedure_period_s(bench, options.loop);
  const double v0 = options.carrier_speed_rad_s;
  if (!(v0 > 0.0 && v0 <= safety.max_speed_rad_s)) {
    throw InputError(kBodeWhere, "carrier_speed_rad_s: expected a number in (0, max speed]");
  }
  if (!(options.velocity_budget_fraction > 0.0 && options.velocity_budget_fraction < 1.0)) {
    throw InputError(kBodeWhere, "velocity_budget_fraction: expected a number in (0, 1)");
  }
  if (options.round_trips < 1 || options.round_trips > 100) {
    throw InputError(kBodeWhere, "round_trips: expected a whole number in [1, 100]");
  }
  BodeResult result;
  result.carrier_speed_rad_s = v0;
  const int delay_cycles = std::max(caps.command_delay_cycles, 0);
  result.delay_s = (static_cast<double>(delay_cycles) + 0.5) * period_s;

  struct AxisPlan {
    std::vector<double> tones_hz;
    // A tone below kReferenceToneHz moves the reference (the stiff loop
    // follows it; as a torque, the loop would fight it with many N*m), one
    // above it is a torque (the loop barely follows a reference there).
    std::vector<double> amplitude_rad;  // reference tones, else 0
    std::vector<double> amplitude_nm;   // torque tones, else 0
    std::vector<double> phase_rad;
    std::vector<double> orders;  // cycles per joint revolution of the periodic torques
  };
  std::array<AxisPlan, device::kAxisCount> plans;
  PassPlanner planner(bench, kPassMoveSpeedRadS, kPassRampS);
  const double w0 = kTwoPi * options.loop.bandwidth_hz;
  for (std::size_t axis = 0; axis < device::kAxisCount; ++axis) {
    AxisPlan& plan = plans[axis];
    const double ratio = preset.axes[axis].transmission.ratio;
    for (const double h : distinct_harmonic_orders(preset.axes[axis])) {
      plan.orders.push_back(h * ratio);
    }
    for (const double f : options.frequencies_hz) {
      if (!(f > 0.0) || f > 0.4 / period_s) {
        continue;
      }
      bool clear = true;
      for (const double order : plan.orders) {
        clear = clear && std::abs(f - order * v0 / kTwoPi) >= kMinSeparationHz;
      }
      if (clear) {
        plan.tones_hz.push_back(f);
      }
    }
    if (plan.tones_hz.size() < 4) {
      throw InputError(kBodeWhere, "axis " + preset.axes[axis].name +
                                       ": fewer than 4 tones left (frequencies, the rate and the "
                                       "cogging frequencies of the carrier speed)");
    }
    // Each tone's torque amplitude for its share of the velocity budget,
    // through the loop and the preset's model: theta = r / (P^-1 + C).
    const double inertia = options.loop.inertia_scale * preset.axes[axis].joint_inertia_kg_m2();
    const double kp = 3.0 * inertia * w0 * w0;
    const double kd = 3.0 * inertia * w0;
    const double ki = inertia * w0 * w0 * w0;
    std::size_t low = 0;
    for (const double f : plan.tones_hz) {
      low += f <= kLowFrequencyHz ? 1 : 0;
    }
    const std::size_t high = plan.tones_hz.size() - low;
    const double budget = options.velocity_budget_fraction * v0;
    const std::size_t n = plan.tones_hz.size();
    for (std::size_t k = 0; k < n; ++k) {
      const double f = plan.tones_hz[k];
      const bool is_low = f <= kLowFrequencyHz;
      const double share = low == 0 || high == 0 ? 1.0 / static_cast<double>(n)
                           : is_low
                               ? options.low_frequency_share / static_cast<double>(low)
                               : (1.0 - options.low_frequency_share) / static_cast<double>(high);
      const double velocity = share * budget;
      const double w = kTwoPi * f;
      const Complex s(0.0, w);
      const Complex loop = inertia * s * s + preset.axes[axis].friction.viscous_nm_s_per_rad * s +
                           kp + kd * s + ki / s;
      const bool reference = f <= kReferenceToneHz;
      plan.amplitude_rad.push_back(reference ? velocity / w : 0.0);
      plan.amplitude_nm.push_back(reference ? 0.0 : std::abs(loop) * velocity / w);
      // Schroeder phases keep the multisine's crest factor low.
      plan.phase_rad.push_back(-kPi * static_cast<double>(k * (k + 1)) / static_cast<double>(n));
    }
    const AxisSpan span = usable_span(preset, axis, safety.range_fraction);
    const AxisPlan* p = &plan;
    // The tones fade in while the pass ramps up and settles and out while it
    // ramps down: a tone switched on at once is a step in the reference's
    // velocity, and the lever would reverse there.
    const double pass_s = Motion::pass(span.lo_rad, span.hi_rad, v0, kPassRampS).duration_s();
    const Envelope envelope{kPassRampS + 0.5 * kBodeSettleS, kPassRampS, pass_s};
    const auto excitation = [p, envelope](double t) {
      double sum = 0.0;
      for (std::size_t k = 0; k < p->tones_hz.size(); ++k) {
        sum += p->amplitude_nm[k] * std::sin(kTwoPi * p->tones_hz[k] * t + p->phase_rad[k]);
      }
      return envelope.at(t)[0] * sum;
    };
    const auto reference = [p, envelope](double t) {
      // x = e s: x' = e' s + e s', x'' = e'' s + 2 e' s' + e s''.
      double s0 = 0.0;
      double s1 = 0.0;
      double s2 = 0.0;
      for (std::size_t k = 0; k < p->tones_hz.size(); ++k) {
        const double w = kTwoPi * p->tones_hz[k];
        const double a = p->amplitude_rad[k];
        const double phase = w * t + p->phase_rad[k];
        s0 += a * std::sin(phase);
        s1 += a * w * std::cos(phase);
        s2 -= a * w * w * std::sin(phase);
      }
      const std::array<double, 3> e = envelope.at(t);
      return Reference{e[0] * s0, e[1] * s0 + e[0] * s1, e[2] * s0 + 2.0 * e[1] * s1 + e[0] * s2};
    };
    planner.move_to({}, Fixture::none());
    for (int trip = 0; trip < options.round_trips; ++trip) {
      planner.round_trip(axis, span.lo_rad, span.hi_rad, v0, kBodeSettleS, Fixture::none(),
                         static_cast<int>(axis), excitation, reference);
    }
  }
  planner.move_to({}, Fixture::none());
  SafetySettings safe = safety;
  // The tones move the joint a little off its ramp on purpose.
  safe.overspeed_factor = std::max(safe.overspeed_factor, 2.0);
  const SweepLog log =
      run_schedule(bench, planner.schedule(), options.loop, safe, corrections, "bode", stop);

  for (std::size_t axis = 0; axis < device::kAxisCount; ++axis) {
    const AxisPlan& plan = plans[axis];
    const std::size_t tones = plan.tones_hz.size();
    std::vector<Complex> cross(tones);  // sum U E*
    std::vector<double> power(tones);   // sum |E|^2
    std::size_t passes = 0;
    for (const int direction : {+1, -1}) {
      for (const PassSamples& pass :
           collect_each_pass(log, planner.schedule(), axis, static_cast<int>(axis), direction)) {
        const std::size_t rows = pass.time_s.size();
        const std::size_t cols = 3 + 2 * tones + 2 * plan.orders.size();
        if (rows < 4 * cols) {
          continue;
        }
        // The pass's segment: its start is the excitation's clock, its
        // motion the carrier ramp the angle departs from.
        const Segment* segment = &planner.schedule().segments().front();
        for (const Segment& s : planner.schedule().segments()) {
          if (s.start_s <= pass.time_s.front() && pass.time_s.front() <= s.end_s()) {
            segment = &s;
          }
        }
        const double start_s = segment->start_s;
        const double mid = 0.5 * (pass.time_s.front() + pass.time_s.back());
        const double half = std::max(0.5 * (pass.time_s.back() - pass.time_s.front()), 1e-6);
        std::vector<double> a(rows * cols);
        std::vector<double> angle_error(rows);
        const auto at = [&](std::size_t r, std::size_t c) -> double& { return a[c * rows + r]; };
        for (std::size_t r = 0; r < rows; ++r) {
          const double x = (pass.time_s[r] - mid) / half;
          at(r, 0) = 1.0;
          at(r, 1) = x;
          at(r, 2) = x * x;
          // The command written at the sample holds the excitation at that
          // time; its delay and hold are in the model.
          const double t = pass.time_s[r] - start_s;
          for (std::size_t k = 0; k < tones; ++k) {
            const double phase = kTwoPi * plan.tones_hz[k] * t;
            at(r, 3 + 2 * k) = std::cos(phase);
            at(r, 4 + 2 * k) = std::sin(phase);
          }
          for (std::size_t o = 0; o < plan.orders.size(); ++o) {
            const double phase = plan.orders[o] * pass.angle_rad[r];
            at(r, 3 + 2 * tones + 2 * o) = std::cos(phase);
            at(r, 4 + 2 * tones + 2 * o) = std::sin(phase);
          }
          angle_error[r] = pass.angle_rad[r] - segment->motion[axis].at(t).position_rad;
        }
        double rms = 0.0;
        const std::vector<double> u_fit =
            least_squares(a, pass.command_nm, rows, cols, kBodeWhere, rms, nullptr);
        const std::vector<double> e_fit =
            least_squares(a, angle_error, rows, cols, kBodeWhere, rms, nullptr);
        for (std::size_t k = 0; k < tones; ++k) {
          // c cos + s sin = Re((c - j s) e^{j w t}).
          const Complex u(u_fit[3 + 2 * k], -u_fit[4 + 2 * k]);
          const Complex e(e_fit[3 + 2 * k], -e_fit[4 + 2 * k]);
          cross[k] += u * std::conj(e);
          power[k] += std::norm(e);
        }
        ++passes;
      }
    }
    if (passes == 0) {
      throw InputError(kBodeWhere,
                       "axis " + preset.axes[axis].name +
                           ": no pass long enough for the fit; lower the carrier speed");
    }
    // Between the command written at a sample and the angle: the plant,
    // the torque loop, the hold and the delay (joint_response).
    AxisBode& out = result.axes[axis];
    const double bandwidth = caps.axes[axis].torque_bandwidth_hz;
    std::vector<double> fit_a(tones * 2 * 3, 0.0);
    std::vector<double> fit_b(tones * 2, 0.0);
    const std::size_t fit_rows = 2 * tones;
    for (std::size_t k = 0; k < tones; ++k) {
      const double f = plan.tones_hz[k];
      const Complex inverse_measured = cross[k] / power[k];  // U / E
      const Complex measured = 1.0 / inverse_measured;       // E / U: theta / tau
      // Take the device's known part out: P^-1 = (U/E) x (loop, hold).
      const Complex device_part =
          joint_response(f, 0.0, 0.0, 1.0, delay_cycles, period_s, bandwidth);
      const Complex inverse_plant = inverse_measured * device_part;
      const double w = kTwoPi * f;
      const double weight = 1.0 / std::abs(inverse_plant);
      // Re: -J w^2 + k; Im: b w. Unknowns (J, b, k). The damping is read
      // where it shows: up to kDampingFitMaxHz its share of the response is
      // 10-20 % for the presets; above, a tenth of a degree of phase
      // outweighs it, and the sidebands of the cogging and ripple the
      // tones modulate (at their sums and differences) bias single tones.
      fit_a[0 * fit_rows + 2 * k] = -w * w * weight;
      fit_a[2 * fit_rows + 2 * k] = weight;
      fit_b[2 * k] = inverse_plant.real() * weight;
      const double damping_weight = f <= kDampingFitMaxHz ? weight : 0.0;
      fit_a[1 * fit_rows + 2 * k + 1] = w * damping_weight;
      fit_b[2 * k + 1] = inverse_plant.imag() * damping_weight;
      out.frequency_hz.push_back(f);
      // The response as the command-to-angle path shows it, delay included.
      out.magnitude_db.push_back(to_db(std::abs(measured)));
      out.phase_deg.push_back(to_deg(std::arg(measured)));
    }
    unwrap_degrees(out.phase_deg);
    double rms = 0.0;
    std::vector<double> se;
    const std::vector<double> x = least_squares(fit_a, fit_b, fit_rows, 3, kBodeWhere, rms, &se);
    out.inertia_kg_m2 = {x[0], se[0]};
    out.damping_nm_s_per_rad = {x[1], se[1]};
    out.stiffness_nm_per_rad = {x[2], se[2]};
    for (const double f : out.frequency_hz) {
      const Complex model = joint_response(f, x[0], x[1], x[2], delay_cycles, period_s, bandwidth);
      out.fitted_magnitude_db.push_back(to_db(std::abs(model)));
      out.fitted_phase_deg.push_back(to_deg(std::arg(model)));
    }
    unwrap_degrees(out.fitted_phase_deg);
  }
  return result;
}

}  // namespace gearshift::calibration
