#include "gearshift/session/ripple_identification.hpp"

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

namespace gearshift::session {
namespace {

const char* const kWhere = "ripple identification";

std::string number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.17g", value);
  return buffer;
}

// ---------------------------------------------------------------------------
// The sweep schedule: segments of equal timing for both axes.

struct Reference {
  double position_rad{0.0};
  double velocity_rad_s{0.0};
  double acceleration_rad_s2{0.0};
};

// Rest at `from` -> half-cosine velocity ramp -> cruise -> ramp down -> rest at
// `to`. A hold is from == to.
struct Motion {
  double from_rad{0.0};
  double to_rad{0.0};
  double ramp_s{0.0};
  double cruise_s{0.0};

  double duration_s() const noexcept { return 2.0 * ramp_s + cruise_s; }
  // Cruise speed (signed): the distance is covered in cruise + one ramp.
  double cruise_velocity() const noexcept {
    const double time = cruise_s + ramp_s;
    return time > 0.0 ? (to_rad - from_rad) / time : 0.0;
  }

  Reference at(double tau_s) const noexcept {
    const double v = cruise_velocity();
    const double tau = std::clamp(tau_s, 0.0, duration_s());
    if (v == 0.0) {
      return {from_rad, 0.0, 0.0};
    }
    const double w = ramp_s > 0.0 ? kPi / ramp_s : 0.0;
    if (tau < ramp_s) {  // v(tau) = v (1 - cos(w tau)) / 2
      return {from_rad + 0.5 * v * (tau - std::sin(w * tau) / w),
              0.5 * v * (1.0 - std::cos(w * tau)), 0.5 * v * w * std::sin(w * tau)};
    }
    const double ramp_distance = 0.5 * v * ramp_s;
    if (tau < ramp_s + cruise_s) {
      return {from_rad + ramp_distance + v * (tau - ramp_s), v, 0.0};
    }
    const double back = duration_s() - tau;  // mirror image of the first ramp
    return {to_rad - 0.5 * v * (back - std::sin(w * back) / w),
            0.5 * v * (1.0 - std::cos(w * back)), -0.5 * v * w * std::sin(w * back)};
  }
};

struct Segment {
  double start_s{0.0};
  std::array<Motion, device::kAxisCount> motion{};
  std::array<double, device::kAxisCount> bias_from_nm{};
  std::array<double, device::kAxisCount> bias_to_nm{};
  int bias_level{-1};  // >= 0 on a sweep
  int direction{0};    // +1 forward, -1 reverse, 0 move or hold
  double settle_s{0.0};

  double duration_s() const noexcept { return motion[0].duration_s(); }
  double end_s() const noexcept { return start_s + duration_s(); }
  double bias_nm(std::size_t axis, double time_s) const noexcept {
    const double duration = duration_s();
    const double s = duration > 0.0 ? smoothstep((time_s - start_s) / duration) : 1.0;
    return bias_from_nm[axis] + (bias_to_nm[axis] - bias_from_nm[axis]) * s;
  }
  // Recorded while at constant velocity, after the integrator settled.
  bool records(double time_s) const noexcept {
    const Motion& m = motion[0];
    return direction != 0 && time_s >= start_s + m.ramp_s + settle_s &&
           time_s <= start_s + m.ramp_s + m.cruise_s;
  }
};

// The test fixture: a constant joint torque on each axis (a weight over a
// pulley on a real bench). The knob force is chosen so that the plant's
// J^T F gives exactly that joint torque at the knob's current pose.
class BiasTorqueLoad final : public sim::KnobLoad {
 public:
  explicit BiasTorqueLoad(const kinematics::LeverGeometry& geometry) : lever_(geometry) {}

  void follow(const Segment* segment) noexcept { segment_ = segment; }

  Vec2 knob_force_n(const sim::KnobKinematics& knob) noexcept override {
    if (segment_ == nullptr) {
      return {};
    }
    const Vec2 torque_nm{segment_->bias_nm(0, knob.time_s), segment_->bias_nm(1, knob.time_s)};
    return lever_.knob_force_from_joint_torque(lever_.joint_angles_from_knob(knob.position_m),
                                               torque_nm);
  }
  double attached_mass_kg() const noexcept override { return 0.0; }

 private:
  kinematics::SphericalLever lever_;
  const Segment* segment_{nullptr};
};

// ---------------------------------------------------------------------------
// Dense least squares: min |A x - b| by Householder QR on unit-norm columns.

class LeastSquares {
 public:
  LeastSquares(std::size_t rows, std::size_t cols) : rows_(rows), cols_(cols), a_(rows * cols) {
    b_.resize(rows);
  }
  double& at(std::size_t row, std::size_t col) { return a_[col * rows_ + row]; }
  double& rhs(std::size_t row) { return b_[row]; }

  // Returns x, and the residual RMS in `residual_rms`. Throws InputError when
  // the columns are (numerically) dependent.
  std::vector<double> solve(double& residual_rms) const {
    std::vector<double> a = a_;
    std::vector<double> b = b_;
    const std::vector<double> original_b = b_;
    std::vector<double> scale(cols_, 1.0);
    for (std::size_t j = 0; j < cols_; ++j) {
      double norm_sq = 0.0;
      for (std::size_t i = 0; i < rows_; ++i) {
        norm_sq += a[j * rows_ + i] * a[j * rows_ + i];
      }
      if (!(norm_sq > 0.0)) {
        throw InputError(kWhere, "the sweep data leave a fitted term undetermined (column " +
                                     std::to_string(j) + " is zero); widen range_fraction");
      }
      scale[j] = 1.0 / std::sqrt(norm_sq);
      for (std::size_t i = 0; i < rows_; ++i) {
        a[j * rows_ + i] *= scale[j];
      }
    }
    // Householder: column j is reflected onto e_j.
    std::vector<double> diagonal(cols_);
    for (std::size_t j = 0; j < cols_; ++j) {
      double* col = &a[j * rows_];
      double norm_sq = 0.0;
      for (std::size_t i = j; i < rows_; ++i) {
        norm_sq += col[i] * col[i];
      }
      const double norm = std::sqrt(norm_sq);
      if (!(norm > 1e-9)) {
        throw InputError(kWhere,
                         "the sweep data cannot separate the fitted terms (rank deficient at "
                         "column " +
                             std::to_string(j) +
                             "); use distinct bias levels, a wider range_fraction or fewer orders");
      }
      const double alpha = col[j] > 0.0 ? -norm : norm;
      diagonal[j] = alpha;
      col[j] -= alpha;  // v = x - alpha e_j, stored in place
      // |v|^2 = |x|^2 - 2 alpha x_j + alpha^2, with x_j = col[j] + alpha.
      const double v_norm_sq = norm_sq - 2.0 * alpha * (col[j] + alpha) + alpha * alpha;
      if (v_norm_sq > 0.0) {
        for (std::size_t k = j + 1; k < cols_; ++k) {
          double* other = &a[k * rows_];
          double dot = 0.0;
          for (std::size_t i = j; i < rows_; ++i) {
            dot += col[i] * other[i];
          }
          const double f = 2.0 * dot / v_norm_sq;
          for (std::size_t i = j; i < rows_; ++i) {
            other[i] -= f * col[i];
          }
        }
        double dot = 0.0;
        for (std::size_t i = j; i < rows_; ++i) {
          dot += col[i] * b[i];
        }
        const double f = 2.0 * dot / v_norm_sq;
        for (std::size_t i = j; i < rows_; ++i) {
          b[i] -= f * col[i];
        }
      }
    }
    // Back substitution R x = Q^T b (R's diagonal in `diagonal`, above it in a).
    std::vector<double> x(cols_);
    for (std::size_t jj = cols_; jj-- > 0;) {
      double sum = b[jj];
      for (std::size_t k = jj + 1; k < cols_; ++k) {
        sum -= a[k * rows_ + jj] * x[k];
      }
      x[jj] = sum / diagonal[jj];
    }
    for (std::size_t j = 0; j < cols_; ++j) {
      x[j] *= scale[j];
    }
    double sum_sq = 0.0;
    for (std::size_t i = 0; i < rows_; ++i) {
      double fitted = 0.0;
      for (std::size_t j = 0; j < cols_; ++j) {
        fitted += a_[j * rows_ + i] * x[j];
      }
      const double r = original_b[i] - fitted;
      sum_sq += r * r;
    }
    residual_rms = rows_ > 0 ? std::sqrt(sum_sq / static_cast<double>(rows_)) : 0.0;
    return x;
  }

 private:
  std::size_t rows_;
  std::size_t cols_;
  std::vector<double> a_;  // column-major
  std::vector<double> b_;
};

// ---------------------------------------------------------------------------

void validate(const RippleSweepOptions& o) {
  const auto require = [](bool ok, const std::string& what) {
    if (!ok) {
      throw InputError(kWhere, what);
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
                number(h));
    for (std::size_t j = 0; j < k; ++j) {
      require(o.orders[j] != h, "orders[" + std::to_string(k) + "]: order " + number(h) +
                                    " appears twice; expected distinct orders");
    }
  }
  require(o.rate_hz >= 0.0 && std::isfinite(o.rate_hz),
          "rate_hz: expected a number >= 0 (0 = the device's default), got " + number(o.rate_hz));
  require(o.range_fraction > 0.0 && o.range_fraction <= 0.95,
          "range_fraction: expected a number in (0, 0.95], got " + number(o.range_fraction));
  require(o.pass_duration_s > 0.0 && o.pass_duration_s <= 600.0,
          "pass_duration_s: expected a number in (0, 600], got " + number(o.pass_duration_s));
  require(o.ramp_s > 0.0 && o.ramp_s <= 10.0,
          "ramp_s: expected a number in (0, 10], got " + number(o.ramp_s));
  require(o.settle_s >= 0.0 && o.settle_s < o.pass_duration_s,
          "settle_s: expected a number in [0, pass_duration_s), got " + number(o.settle_s));
  require(o.bias_ramp_s > 0.0 && o.bias_ramp_s <= 10.0,
          "bias_ramp_s: expected a number in (0, 10], got " + number(o.bias_ramp_s));
  for (const double f : o.bias_fraction_of_rated) {
    require(std::isfinite(f) && std::abs(f) <= 2.0,
            "bias_fraction_of_rated: expected numbers in [-2, 2], got " + number(f));
  }
  require(std::abs(o.bias_fraction_of_rated[0] - o.bias_fraction_of_rated[1]) >= 0.05,
          "bias_fraction_of_rated: the two levels must differ by at least 0.05 to separate "
          "ripple from cogging, got " +
              number(o.bias_fraction_of_rated[0]) + " and " + number(o.bias_fraction_of_rated[1]));
  require(o.loop_bandwidth_hz > 0.0 && o.loop_bandwidth_hz <= 200.0,
          "loop_bandwidth_hz: expected a number in (0, 200], got " + number(o.loop_bandwidth_hz));
  require(o.polynomial_degree >= 0 && o.polynomial_degree <= 8,
          "polynomial_degree: expected a whole number in [0, 8], got " +
              std::to_string(o.polynomial_degree));
  require(o.glitch_threshold_counts > 0.0 && std::isfinite(o.glitch_threshold_counts),
          "glitch_threshold_counts: expected a positive number, got " +
              number(o.glitch_threshold_counts));
  require(o.acceleration_half_window >= 1 && o.acceleration_half_window <= 1000,
          "acceleration_half_window: expected a whole number in [1, 1000], got " +
              std::to_string(o.acceleration_half_window));
}

// One recorded cycle of one axis.
struct AxisLog {
  std::vector<double> angle_rad;      // as used by the loop (glitches replaced)
  std::vector<double> command_nm;     // the loop's torque (before any compensation)
  std::vector<std::uint8_t> glitch;   // reading rejected
  std::vector<std::int32_t> segment;  // index into the schedule
  std::vector<std::uint8_t> records;  // inside a segment's recording window
};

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
    throw InputError(kWhere, "too few averaged samples (" + std::to_string(rows) + ") for " +
                                 std::to_string(cols) +
                                 " fitted terms; lengthen pass_duration_s or widen range_fraction");
  }
  // Polynomial in the joint angle normalized to [-1, 1] over the sweep.
  const double centre = 0.5 * (report.sweep_min_rad + report.sweep_max_rad);
  const double half = std::max(0.5 * (report.sweep_max_rad - report.sweep_min_rad), 1e-9);

  LeastSquares ls(rows, cols);
  std::size_t row = 0;
  for (std::size_t j = 0; j < levels.size(); ++j) {
    const AveragedLevel& level = levels[j];
    for (std::size_t g = 0; g < level.angle_rad.size(); ++g, ++row) {
      const double theta = level.angle_rad[g];
      const double u = level.torque_nm[g];
      const double x = (theta - centre) / half;
      double power = 1.0;
      for (std::size_t p = 0; p < poly_terms; ++p) {
        ls.at(row, j * poly_terms + p) = power;  // -L_j(theta)
        power *= x;
      }
      const double phi = ratio * theta + rotor_offset_rad;
      for (std::size_t k = 0; k < n_orders; ++k) {
        const double s = std::sin(orders[k] * phi);
        const double c = std::cos(orders[k] * phi);
        ls.at(row, cogging_col + 2 * k) = -s;  // - cogging(phi)
        ls.at(row, cogging_col + 2 * k + 1) = -c;
        ls.at(row, ripple_col + 2 * k) = -u * s;  // - u ripple(phi)
        ls.at(row, ripple_col + 2 * k + 1) = -u * c;
      }
      if (options.fit_inertia) {
        ls.at(row, inertia_col) = level.acceleration_rad_s2[g];  // + J a
      }
      ls.rhs(row) = u;
    }
  }
  const std::vector<double> x = ls.solve(report.residual_rms_nm);
  report.inertia_kg_m2 = options.fit_inertia ? x[inertia_col] : 0.0;

  std::vector<control::RippleHarmonic> cogging;
  std::vector<control::RippleHarmonic> ripple;
  for (std::size_t k = 0; k < n_orders; ++k) {
    cogging.push_back({orders[k], x[cogging_col + 2 * k], x[cogging_col + 2 * k + 1]});
    ripple.push_back({orders[k], x[ripple_col + 2 * k], x[ripple_col + 2 * k + 1]});
  }
  control::AxisRippleMap map;
  map.cogging_nm = control::HarmonicSeries(cogging, std::string(kWhere) + ": cogging");
  map.ripple = control::HarmonicSeries(ripple, std::string(kWhere) + ": ripple");
  return map;
}

}  // namespace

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

RippleIdentification identify_ripple(sim::SimulatedLever& lever, const RippleSweepOptions& options,
                                     const control::RippleCompensator* compensator) {
  validate(options);
  const sim::LeverModel& model = lever.model();
  const device::DeviceCapabilities& caps = lever.capabilities();
  const double rate_hz = options.rate_hz > 0.0 ? options.rate_hz : model.default_rate_hz;
  const double period_s = 1.0 / rate_hz;
  const int delay = std::max(caps.command_delay_cycles, 0);

  RippleIdentification result;
  std::array<std::vector<double>, device::kAxisCount> orders;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    orders[i] = options.orders.empty() ? distinct_harmonic_orders(model.axes[i]) : options.orders;
    std::sort(orders[i].begin(), orders[i].end());
    if (orders[i].size() > control::kMaxRippleHarmonics) {
      throw InputError(kWhere, "axis " + model.axes[i].name + ": the model has " +
                                   std::to_string(orders[i].size()) +
                                   " distinct orders, more than the compensator holds (" +
                                   std::to_string(control::kMaxRippleHarmonics) + ")");
    }
    result.fits[i].orders = orders[i];
  }

  BiasTorqueLoad load(model.geometry);
  // The lever must never keep a pointer to the local load, even if
  // something below throws: detach and switch off on every way out.
  struct Release {
    explicit Release(sim::SimulatedLever& device) : lever(device) {}
    Release(const Release&) = delete;
    Release& operator=(const Release&) = delete;
    sim::SimulatedLever& lever;
    ~Release() {
      lever.write(device::TorqueCommand{});
      lever.disable();
      lever.attach_load(nullptr);
    }
  };
  std::optional<Release> switch_off;
  lever.attach_load(&load);
  switch_off.emplace(lever);
  lever.enable();
  device::DeviceReading reading{};
  lever.read(reading);

  // Loop design per axis: PID + feed-forward with the closed-loop poles at
  // s = -w0 (triple): J s^3 + Kd s^2 + Kp s + Ki = J (s + w0)^3.
  struct AxisLoop {
    double inertia{0.0};
    double kp{0.0};
    double kd{0.0};
    double ki{0.0};
    double glitch_rad{0.0};
    double angle{0.0};  // filtered
    double velocity{0.0};
    double integral{0.0};
    int rejected_in_row{0};
    double limit_nm{0.0};
  };
  const double w0 = kTwoPi * options.loop_bandwidth_hz;
  std::array<AxisLoop, device::kAxisCount> loops{};
  std::array<double, device::kAxisCount> sweep_lo{};
  std::array<double, device::kAxisCount> sweep_hi{};
  std::array<std::array<double, 2>, device::kAxisCount> bias_nm{};
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const sim::AxisModel& axis = model.axes[i];
    AxisLoop& loop = loops[i];
    loop.inertia = axis.joint_inertia_kg_m2();
    loop.kd = 3.0 * loop.inertia * w0;
    loop.kp = 3.0 * loop.inertia * w0 * w0;
    loop.ki = loop.inertia * w0 * w0 * w0;
    loop.glitch_rad = options.glitch_threshold_counts * caps.axes[i].joint_resolution_rad();
    loop.angle = reading.axes[i].angle_rad;
    loop.limit_nm = caps.axes[i].peak_joint_torque_nm();

    const double centre = 0.5 * (axis.limits.min_rad + axis.limits.max_rad);
    const double half = 0.5 * options.range_fraction * (axis.limits.max_rad - axis.limits.min_rad);
    sweep_lo[i] = centre - half;
    sweep_hi[i] = centre + half;
    for (std::size_t j = 0; j < 2; ++j) {
      bias_nm[i][j] = options.bias_fraction_of_rated[j] * caps.axes[i].rated_joint_torque_nm();
    }
    result.fits[i].bias_torque_nm = bias_nm[i];
    result.rotor_offset_rad[i] =
        std::remainder(control::rotor_angle_from_counts(reading.axes[i].raw_counts,
                                                        caps.axes[i].encoder_counts_per_motor_rev) -
                           caps.axes[i].transmission_ratio * reading.axes[i].angle_rad,
                       kTwoPi);
  }

  // Schedule: move to the low end while the bias ramps in; per bias level a
  // forward and a reverse sweep; between levels the bias changes at rest.
  std::vector<Segment> schedule;
  double t = lever.time_s();
  const auto add = [&](Segment segment) {
    segment.start_s = t;
    t += segment.duration_s();
    schedule.push_back(segment);
  };
  {
    Segment move;
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      move.motion[i] = {loops[i].angle, sweep_lo[i], 2.0 * options.ramp_s, options.bias_ramp_s};
      move.bias_to_nm[i] = bias_nm[i][0];
    }
    add(move);
  }
  for (int level = 0; level < 2; ++level) {
    if (level > 0) {
      Segment change;
      for (std::size_t i = 0; i < device::kAxisCount; ++i) {
        change.motion[i] = {sweep_lo[i], sweep_lo[i], 0.5 * options.bias_ramp_s,
                            options.bias_ramp_s};
        change.bias_from_nm[i] = bias_nm[i][0];
        change.bias_to_nm[i] = bias_nm[i][1];
      }
      add(change);
    }
    for (const int direction : {+1, -1}) {
      Segment sweep;
      sweep.bias_level = level;
      sweep.direction = direction;
      sweep.settle_s = options.settle_s;
      for (std::size_t i = 0; i < device::kAxisCount; ++i) {
        const double from = direction > 0 ? sweep_lo[i] : sweep_hi[i];
        const double to = direction > 0 ? sweep_hi[i] : sweep_lo[i];
        sweep.motion[i] = {from, to, options.ramp_s, options.pass_duration_s};
        sweep.bias_from_nm[i] = bias_nm[i][static_cast<std::size_t>(level)];
        sweep.bias_to_nm[i] = sweep.bias_from_nm[i];
      }
      add(sweep);
    }
  }
  {
    Segment release;
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      release.motion[i] = {sweep_lo[i], sweep_lo[i], 0.5 * options.bias_ramp_s,
                           options.bias_ramp_s};
      release.bias_from_nm[i] = bias_nm[i][1];
    }
    add(release);
  }
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    result.fits[i].sweep_speed_rad_s = std::abs(schedule[1].motion[i].cruise_velocity());
  }

  // Run the loop.
  const double start_s = lever.time_s();
  const auto cycles = static_cast<std::size_t>(std::ceil((t - start_s) / period_s));
  std::array<AxisLog, device::kAxisCount> logs;
  for (AxisLog& log : logs) {
    log.angle_rad.reserve(cycles);
    log.command_nm.reserve(cycles);
    log.glitch.reserve(cycles);
    log.segment.reserve(cycles);
    log.records.reserve(cycles);
  }
  std::size_t segment_index = 0;
  for (std::size_t k = 0; k < cycles; ++k) {
    if (k > 0) {
      lever.read(reading);
    }
    const double now = lever.time_s();
    while (segment_index + 1 < schedule.size() && now >= schedule[segment_index].end_s()) {
      ++segment_index;
    }
    const Segment& segment = schedule[segment_index];
    load.follow(&segment);

    device::TorqueCommand command{};
    Vec2 desired{};
    Vec2 measured_velocity{};
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      AxisLoop& loop = loops[i];
      const Reference ref = segment.motion[i].at(now - segment.start_s);
      // Glitch rejection: a reading far from the prediction is replaced by
      // it (encoder spikes last one sample; three in a row are believed).
      bool glitch = false;
      if (k > 0) {
        const double predicted = loop.angle + loop.velocity * period_s;
        const double measured = reading.axes[i].angle_rad;
        glitch = !(std::abs(measured - predicted) <= loop.glitch_rad) && loop.rejected_in_row < 2;
        const double angle = glitch ? predicted : measured;
        loop.rejected_in_row = glitch ? loop.rejected_in_row + 1 : 0;
        loop.velocity = (angle - loop.angle) / period_s;
        loop.angle = angle;
      }
      if (glitch) {
        ++result.fits[i].glitches;
      }
      const double error = ref.position_rad - loop.angle;
      loop.integral += error * period_s;
      double torque = -segment.bias_nm(i, now) + loop.inertia * ref.acceleration_rad_s2 +
                      loop.kp * error + loop.kd * (ref.velocity_rad_s - loop.velocity) +
                      loop.ki * loop.integral;
      torque = std::clamp(torque, -loop.limit_nm, loop.limit_nm);
      (i == 0 ? desired.x : desired.y) = torque;
      (i == 0 ? measured_velocity.x : measured_velocity.y) = loop.velocity;

      AxisLog& log = logs[i];
      log.angle_rad.push_back(loop.angle);
      log.command_nm.push_back(torque);
      log.glitch.push_back(glitch ? 1 : 0);
      log.segment.push_back(static_cast<std::int32_t>(segment_index));
      log.records.push_back(segment.records(now) ? 1 : 0);
    }
    const Vec2 written =
        compensator != nullptr
            ? compensator->compensate({loops[0].angle, loops[1].angle}, measured_velocity, desired)
            : desired;
    command.joint_torque_nm = {written.x, written.y};
    lever.write(command);
    lever.advance(period_s);
  }
  switch_off.reset();

  // Fit per axis.
  const auto m = static_cast<std::size_t>(options.acceleration_half_window);
  const double window_s = static_cast<double>(m) * period_s;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const AxisLog& log = logs[i];
    AxisRippleFit& report = result.fits[i];
    // [level][direction] passes.
    std::array<std::array<std::vector<PassSample>, 2>, 2> passes;
    for (std::size_t k = m + static_cast<std::size_t>(delay) + 1; k + m < cycles; ++k) {
      if (log.records[k] == 0 || log.glitch[k] != 0 || log.glitch[k - m] != 0 ||
          log.glitch[k + m] != 0) {
        continue;
      }
      const Segment& segment = schedule[static_cast<std::size_t>(log.segment[k])];
      // The command acting around t_k: written d cycles earlier, held over
      // the cycle before and after the sample.
      const double torque = 0.5 * (log.command_nm[k - static_cast<std::size_t>(delay) - 1] +
                                   log.command_nm[k - static_cast<std::size_t>(delay)]);
      const double acceleration =
          (log.angle_rad[k + m] - 2.0 * log.angle_rad[k] + log.angle_rad[k - m]) /
          (window_s * window_s);
      passes[static_cast<std::size_t>(segment.bias_level)][segment.direction > 0 ? 0 : 1].push_back(
          {log.angle_rad[k], torque, acceleration});
    }
    std::array<AveragedLevel, 2> levels;
    report.sweep_min_rad = sweep_hi[i];
    report.sweep_max_rad = sweep_lo[i];
    for (std::size_t level = 0; level < 2; ++level) {
      auto& forward = passes[level][0];
      auto& reverse = passes[level][1];
      if (forward.size() < 16 || reverse.size() < 16) {
        throw InputError(kWhere, "axis " + model.axes[i].name +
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

}  // namespace gearshift::session
