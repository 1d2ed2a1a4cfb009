#include "gearshift/calibration/ripple_identification.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>

#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/smoothstep.hpp"
#include "gearshift/kinematics/spherical_lever.hpp"
#include "gearshift/sim/knob_load.hpp"

namespace gearshift::calibration {
namespace {

const char* const kRippleWhere = "ripple identification";

std::string full_number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.17g", value);
  return buffer;
}

// ---------------------------------------------------------------------------

void validate(const RippleSweepOptions& o) {
  const auto require = [](bool ok, const std::string& what) {
    if (!ok) {
      throw InputError(kRippleWhere, what);
    }
  };
  require(o.orders.size() <= control::kMaxRippleHarmonics,
          "orders: expected at most " + std::to_string(control::kMaxRippleHarmonics) +
              " orders, got " + std::to_string(o.orders.size()));
  for (std::size_t k = 0; k < o.orders.size(); ++k) {
    const double h = o.orders[k];
    require(std::isfinite(h) && h >= 1.0 && std::floor(h) == h,
            "orders[" + std::to_string(k) +
                "]: expected a positive whole number of cycles per motor revolution, got " +
                full_number(h));
    for (std::size_t j = 0; j < k; ++j) {
      require(o.orders[j] != h, "orders[" + std::to_string(k) + "]: order " + full_number(h) +
                                    " appears twice; expected distinct orders");
    }
  }
  require(
      o.rate_hz >= 0.0 && std::isfinite(o.rate_hz),
      "rate_hz: expected a number >= 0 (0 = the device's default), got " + full_number(o.rate_hz));
  require(o.range_fraction > 0.0 && o.range_fraction <= 0.95,
          "range_fraction: expected a number in (0, 0.95], got " + full_number(o.range_fraction));
  require(o.pass_duration_s > 0.0 && o.pass_duration_s <= 600.0,
          "pass_duration_s: expected a number in (0, 600], got " + full_number(o.pass_duration_s));
  require(o.ramp_s > 0.0 && o.ramp_s <= 10.0,
          "ramp_s: expected a number in (0, 10], got " + full_number(o.ramp_s));
  require(o.settle_s >= 0.0 && o.settle_s < o.pass_duration_s,
          "settle_s: expected a number in [0, pass_duration_s), got " + full_number(o.settle_s));
  require(o.bias_ramp_s > 0.0 && o.bias_ramp_s <= 10.0,
          "bias_ramp_s: expected a number in (0, 10], got " + full_number(o.bias_ramp_s));
  for (const double f : o.bias_fraction_of_rated) {
    require(std::isfinite(f) && std::abs(f) <= 2.0,
            "bias_fraction_of_rated: expected numbers in [-2, 2], got " + full_number(f));
  }
  require(std::abs(o.bias_fraction_of_rated[0] - o.bias_fraction_of_rated[1]) >= 0.05,
          "bias_fraction_of_rated: the two levels must differ by at least 0.05 to separate "
          "ripple from cogging, got " +
              full_number(o.bias_fraction_of_rated[0]) + " and " +
              full_number(o.bias_fraction_of_rated[1]));
  require(
      o.loop_bandwidth_hz > 0.0 && o.loop_bandwidth_hz <= 200.0,
      "loop_bandwidth_hz: expected a number in (0, 200], got " + full_number(o.loop_bandwidth_hz));
  require(o.polynomial_degree >= 0 && o.polynomial_degree <= 8,
          "polynomial_degree: expected a whole number in [0, 8], got " +
              std::to_string(o.polynomial_degree));
  require(o.glitch_threshold_counts > 0.0 && std::isfinite(o.glitch_threshold_counts),
          "glitch_threshold_counts: expected a positive number, got " +
              full_number(o.glitch_threshold_counts));
  require(o.acceleration_half_window >= 1 && o.acceleration_half_window <= 1000,
          "acceleration_half_window: expected a whole number in [1, 1000], got " +
              std::to_string(o.acceleration_half_window));
}

struct PassSample {
  double angle_rad{0.0};
  double torque_nm{0.0};
  double acceleration_rad_s2{0.0};
};

// Linear interpolation in samples sorted by angle.
PassSample interpolate(const std::vector<PassSample>& pass, double angle_rad) {
  const auto upper = std::lower_bound(
      pass.begin(), pass.end(), angle_rad,
      [](const PassSample& sample, double angle) { return sample.angle_rad < angle; });
  if (upper == pass.begin()) {
    return pass.front();
  }
  if (upper == pass.end()) {
    return pass.back();
  }
  const PassSample& hi = *upper;
  const PassSample& lo = *(upper - 1);
  const double span = hi.angle_rad - lo.angle_rad;
  const double w = span > 0.0 ? (angle_rad - lo.angle_rad) / span : 0.0;
  return {angle_rad, lo.torque_nm + w * (hi.torque_nm - lo.torque_nm),
          lo.acceleration_rad_s2 + w * (hi.acceleration_rad_s2 - lo.acceleration_rad_s2)};
}

struct AveragedLevel {
  std::vector<double> angle_rad;
  std::vector<double> torque_nm;  // (forward + reverse) / 2
  std::vector<double> acceleration_rad_s2;
};

control::AxisRippleMap fit_axis(const std::array<AveragedLevel, 2>& levels,
                                const std::vector<double>& orders, double ratio,
                                double rotor_offset_rad, const RippleSweepOptions& options,
                                AxisRippleFit& report) {
  if (orders.empty()) {
    return {};
  }
  const std::size_t poly_terms = static_cast<std::size_t>(options.polynomial_degree) + 1;
  const std::size_t n_orders = orders.size();
  const std::size_t cogging_col = 2 * poly_terms;
  const std::size_t ripple_col = cogging_col + 2 * n_orders;
  const std::size_t inertia_col = ripple_col + 2 * n_orders;
  const std::size_t cols = inertia_col + (options.fit_inertia ? 1 : 0);
  std::size_t rows = 0;
  for (const AveragedLevel& level : levels) {
    rows += level.angle_rad.size();
  }
  if (rows < 2 * cols) {
    throw InputError(kRippleWhere,
                     "too few averaged samples (" + std::to_string(rows) + ") for " +
                         std::to_string(cols) +
                         " fitted terms; lengthen pass_duration_s or widen range_fraction");
  }
  // Polynomial in the joint angle normalized to [-1, 1] over the sweep.
  const double centre = 0.5 * (report.sweep_min_rad + report.sweep_max_rad);
  const double half = std::max(0.5 * (report.sweep_max_rad - report.sweep_min_rad), 1e-9);

  std::vector<double> matrix(rows * cols, 0.0);
  std::vector<double> rhs(rows, 0.0);
  const auto at = [&](std::size_t r, std::size_t c) -> double& { return matrix[c * rows + r]; };
  std::size_t row = 0;
  for (std::size_t j = 0; j < levels.size(); ++j) {
    const AveragedLevel& level = levels[j];
    for (std::size_t g = 0; g < level.angle_rad.size(); ++g, ++row) {
      const double theta = level.angle_rad[g];
      const double u = level.torque_nm[g];
      const double x = (theta - centre) / half;
      double power = 1.0;
      for (std::size_t p = 0; p < poly_terms; ++p) {
        at(row, j * poly_terms + p) = power;  // -L_j(theta)
        power *= x;
      }
      const double phi = ratio * theta + rotor_offset_rad;
      for (std::size_t k = 0; k < n_orders; ++k) {
        const double s = std::sin(orders[k] * phi);
        const double c = std::cos(orders[k] * phi);
        at(row, cogging_col + 2 * k) = -s;  // - cogging(phi)
        at(row, cogging_col + 2 * k + 1) = -c;
        at(row, ripple_col + 2 * k) = -u * s;  // - u ripple(phi)
        at(row, ripple_col + 2 * k + 1) = -u * c;
      }
      if (options.fit_inertia) {
        at(row, inertia_col) = level.acceleration_rad_s2[g];  // + J a
      }
      rhs[row] = u;
    }
  }
  const std::vector<double> x =
      least_squares(matrix, rhs, rows, cols, kRippleWhere, report.residual_rms_nm, nullptr);
  report.inertia_kg_m2 = options.fit_inertia ? x[inertia_col] : 0.0;

  std::vector<control::RippleHarmonic> cogging;
  std::vector<control::RippleHarmonic> ripple;
  for (std::size_t k = 0; k < n_orders; ++k) {
    cogging.push_back({orders[k], x[cogging_col + 2 * k], x[cogging_col + 2 * k + 1]});
    ripple.push_back({orders[k], x[ripple_col + 2 * k], x[ripple_col + 2 * k + 1]});
  }
  control::AxisRippleMap map;
  map.cogging_nm = control::HarmonicSeries(cogging, std::string(kRippleWhere) + ": cogging");
  map.ripple = control::HarmonicSeries(ripple, std::string(kRippleWhere) + ": ripple");
  return map;
}

}  // namespace

double periodic_rms(const control::AxisRippleMap& map, double torque_nm) {
  constexpr int kPoints = 4096;
  double sum_sq = 0.0;
  for (int k = 0; k < kPoints; ++k) {
    const double phi = kTwoPi * k / kPoints;
    const double e = map.cogging_nm.evaluate(phi) + torque_nm * map.ripple.evaluate(phi);
    sum_sq += e * e;
  }
  return std::sqrt(sum_sq / kPoints);
}

std::vector<double> distinct_harmonic_orders(const sim::AxisModel& axis) {
  std::vector<double> orders;
  for (const auto* series : {&axis.motor.ripple, &axis.motor.cogging}) {
    for (const sim::Harmonic& harmonic : *series) {
      orders.push_back(harmonic.cycles_per_motor_rev);
    }
  }
  std::sort(orders.begin(), orders.end());
  orders.erase(std::unique(orders.begin(), orders.end()), orders.end());
  return orders;
}

std::array<double, device::kAxisCount> rotor_offsets_from_model(const sim::LeverModel& model) {
  std::array<double, device::kAxisCount> offsets{};
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const sim::EncoderParams& encoder = model.axes[i].encoder;
    // At theta = 0 the register reads initial_count (its low 32 bits).
    const auto raw = static_cast<std::int32_t>(static_cast<std::uint32_t>(
        static_cast<std::uint64_t>(encoder.initial_count) & 0xFFFFFFFFU));
    offsets[i] =
        std::remainder(control::rotor_angle_from_counts(raw, encoder.counts_per_motor_rev), kTwoPi);
  }
  return offsets;
}

control::RippleMap ripple_map_from_model(const sim::LeverModel& model) {
  const std::array<double, device::kAxisCount> offsets = rotor_offsets_from_model(model);
  control::RippleMap map;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const sim::AxisModel& axis = model.axes[i];
    // a sin(h theta_m + p) with theta_m = phi - offset:
    // a cos(p - h offset) sin(h phi) + a sin(p - h offset) cos(h phi).
    const auto convert = [&](const std::vector<sim::Harmonic>& series, double scale,
                             const std::string& where) {
      std::vector<control::RippleHarmonic> terms;
      for (const sim::Harmonic& harmonic : series) {
        const double h = harmonic.cycles_per_motor_rev;
        const double phase = harmonic.phase_rad - h * offsets[i];
        const double a = scale * harmonic.amplitude;
        auto same = std::find_if(terms.begin(), terms.end(),
                                 [h](const control::RippleHarmonic& t) { return t.order == h; });
        if (same == terms.end()) {
          terms.push_back({h, a * std::cos(phase), a * std::sin(phase)});
        } else {
          same->sin_coefficient += a * std::cos(phase);
          same->cos_coefficient += a * std::sin(phase);
        }
      }
      return control::HarmonicSeries(terms, where);
    };
    map.axes[i].cogging_nm = convert(axis.motor.cogging, axis.transmission.ratio,
                                     "axis." + axis.name + ".motor.cogging");
    map.axes[i].ripple = convert(axis.motor.ripple, 1.0, "axis." + axis.name + ".motor.ripple");
  }
  return map;
}

RippleIdentification identify_ripple(Bench& bench, const RippleSweepOptions& options,
                                     const control::RippleCompensator* compensator,
                                     const SafetySettings& safety, const std::atomic<bool>* stop) {
  validate(options);
  const sim::LeverModel& model = bench.preset();
  const device::DeviceCapabilities& caps = bench.device().capabilities();
  const double rate_hz = options.rate_hz > 0.0 ? options.rate_hz : model.default_rate_hz;
  const double period_s = 1.0 / rate_hz;
  const int delay = std::max(caps.command_delay_cycles, 0);

  RippleIdentification result;
  std::array<std::vector<double>, device::kAxisCount> orders;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    orders[i] = options.orders.empty() ? distinct_harmonic_orders(model.axes[i]) : options.orders;
    std::sort(orders[i].begin(), orders[i].end());
    if (orders[i].size() > control::kMaxRippleHarmonics) {
      throw InputError(kRippleWhere, "axis " + model.axes[i].name + ": the model has " +
                                         std::to_string(orders[i].size()) +
                                         " distinct orders, more than the compensator holds (" +
                                         std::to_string(control::kMaxRippleHarmonics) + ")");
    }
    result.fits[i].orders = orders[i];
  }

  device::DeviceReading reading{};
  bench.device().read(reading);
  std::array<double, device::kAxisCount> sweep_lo{};
  std::array<double, device::kAxisCount> sweep_hi{};
  std::array<std::array<double, 2>, device::kAxisCount> bias_nm{};
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const AxisSpan span = usable_span(model, i, options.range_fraction);
    sweep_lo[i] = span.lo_rad;
    sweep_hi[i] = span.hi_rad;
    for (std::size_t j = 0; j < 2; ++j) {
      bias_nm[i][j] = options.bias_fraction_of_rated[j] * caps.axes[i].rated_joint_torque_nm();
    }
    result.fits[i].bias_torque_nm = bias_nm[i];
  }
  const auto bias = [&](std::size_t level) {
    return Fixture::joint_torque({bias_nm[0][level], bias_nm[1][level]});
  };

  // Schedule: move to the low end while the bias ramps in; per bias level a
  // forward and a reverse sweep; between levels the bias changes at rest.
  Schedule schedule(bench.time_s());
  {
    Segment move;
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      move.motion[i] = {reading.axes[i].angle_rad, sweep_lo[i], 2.0 * options.ramp_s,
                        options.bias_ramp_s};
    }
    move.fixture = bias(0);
    move.ramps_bias = true;
    move.feed_forward_fixture = true;
    schedule.add(move);
  }
  for (std::size_t level = 0; level < 2; ++level) {
    if (level > 0) {
      Segment change;
      for (std::size_t i = 0; i < device::kAxisCount; ++i) {
        change.motion[i] = {sweep_lo[i], sweep_lo[i], 0.5 * options.bias_ramp_s,
                            options.bias_ramp_s};
        change.bias_from_nm[i] = bias_nm[i][0];
      }
      change.fixture = bias(1);
      change.ramps_bias = true;
      change.feed_forward_fixture = true;
      schedule.add(change);
    }
    for (const int direction : {+1, -1}) {
      Segment sweep;
      sweep.level = static_cast<int>(level);
      sweep.direction = direction;
      sweep.settle_s = options.settle_s;
      for (std::size_t i = 0; i < device::kAxisCount; ++i) {
        const double from = direction > 0 ? sweep_lo[i] : sweep_hi[i];
        const double to = direction > 0 ? sweep_hi[i] : sweep_lo[i];
        sweep.motion[i] = {from, to, options.ramp_s, options.pass_duration_s};
      }
      sweep.fixture = bias(level);
      sweep.feed_forward_fixture = true;
      schedule.add(sweep);
    }
  }
  {
    Segment release;
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      release.motion[i] = {sweep_lo[i], sweep_lo[i], 0.5 * options.bias_ramp_s,
                           options.bias_ramp_s};
      release.bias_from_nm[i] = bias_nm[i][1];
    }
    release.fixture = Fixture::joint_torque({});
    release.ramps_bias = true;
    release.feed_forward_fixture = true;
    schedule.add(release);
  }
  const std::vector<Segment>& segments = schedule.segments();
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    result.fits[i].sweep_speed_rad_s = std::abs(segments[1].motion[i].cruise_velocity());
  }

  LoopSettings loop;
  loop.rate_hz = rate_hz;
  loop.bandwidth_hz = options.loop_bandwidth_hz;
  loop.glitch_threshold_counts = options.glitch_threshold_counts;
  Corrections corrections;
  corrections.ripple = compensator;
  corrections.torque_coefficient = options.torque_coefficient;
  SafetySettings safe = safety;
  // The sweeps use range_fraction of each joint's range, the weights the
  // loop opposes ask for up to half the rated torque on top.
  safe.range_fraction = std::max(safe.range_fraction, options.range_fraction);
  const SweepLog sweep_log = run_schedule(bench, schedule, loop, safe, corrections, "ripple", stop);
  const std::size_t cycles = sweep_log.size();
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    result.fits[i].glitches = sweep_log.glitches[i];
    result.rotor_offset_rad[i] = sweep_log.rotor_offset_rad[i];
  }

  // Fit per axis.
  const auto m = static_cast<std::size_t>(options.acceleration_half_window);
  const double window_s = static_cast<double>(m) * period_s;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const AxisLog& log = sweep_log.axes[i];
    AxisRippleFit& report = result.fits[i];
    // [level][direction] passes.
    std::array<std::array<std::vector<PassSample>, 2>, 2> passes;
    for (std::size_t k = m + static_cast<std::size_t>(delay) + 1; k + m < cycles; ++k) {
      if (sweep_log.records[k] == 0 || log.glitch[k] != 0 || log.glitch[k - m] != 0 ||
          log.glitch[k + m] != 0) {
        continue;
      }
      const Segment& segment = segments[static_cast<std::size_t>(sweep_log.segment[k])];
      // The command acting around t_k: written d cycles earlier, held over
      // the cycle before and after the sample.
      const double torque = 0.5 * (log.command_nm[k - static_cast<std::size_t>(delay) - 1] +
                                   log.command_nm[k - static_cast<std::size_t>(delay)]);
      const double acceleration =
          (log.angle_rad[k + m] - 2.0 * log.angle_rad[k] + log.angle_rad[k - m]) /
          (window_s * window_s);
      passes[static_cast<std::size_t>(segment.level)][segment.direction > 0 ? 0 : 1].push_back(
          {log.angle_rad[k], torque, acceleration});
    }
    std::array<AveragedLevel, 2> levels;
    report.sweep_min_rad = sweep_hi[i];
    report.sweep_max_rad = sweep_lo[i];
    for (std::size_t level = 0; level < 2; ++level) {
      auto& forward = passes[level][0];
      auto& reverse = passes[level][1];
      if (forward.size() < 16 || reverse.size() < 16) {
        throw InputError(kRippleWhere, "axis " + model.axes[i].name +
                                           ": too few samples at constant velocity; lengthen "
                                           "pass_duration_s or shorten settle_s");
      }
      const auto by_angle = [](const PassSample& a, const PassSample& b) {
        return a.angle_rad < b.angle_rad;
      };
      std::sort(forward.begin(), forward.end(), by_angle);
      std::sort(reverse.begin(), reverse.end(), by_angle);
      const double lo = std::max(forward.front().angle_rad, reverse.front().angle_rad);
      const double hi = std::min(forward.back().angle_rad, reverse.back().angle_rad);
      const std::size_t points = std::min(forward.size(), reverse.size());
      AveragedLevel& out = levels[level];
      double friction_sum_nm = 0.0;
      for (std::size_t g = 0; g < points && hi > lo; ++g) {
        const double angle =
            lo + (hi - lo) * static_cast<double>(g) / static_cast<double>(points - 1);
        const PassSample f = interpolate(forward, angle);
        const PassSample r = interpolate(reverse, angle);
        out.angle_rad.push_back(angle);
        out.torque_nm.push_back(0.5 * (f.torque_nm + r.torque_nm));
        out.acceleration_rad_s2.push_back(0.5 * (f.acceleration_rad_s2 + r.acceleration_rad_s2));
        friction_sum_nm += 0.5 * (f.torque_nm - r.torque_nm);
      }
      if (!out.angle_rad.empty()) {
        report.friction_nm +=
            0.5 * friction_sum_nm / static_cast<double>(out.angle_rad.size());  // mean of 2 levels
      }
      report.sweep_min_rad = std::min(report.sweep_min_rad, lo);
      report.sweep_max_rad = std::max(report.sweep_max_rad, hi);
      report.grid_points = out.angle_rad.size();
    }
    result.map.axes[i] = fit_axis(levels, orders[i], caps.axes[i].transmission_ratio,
                                  result.rotor_offset_rad[i], options, report);
  }
  return result;
}

}  // namespace gearshift::calibration
