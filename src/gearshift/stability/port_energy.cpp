// Port-energy test (docs/stability.md). Derivation of the analytic
// lines the tests compare against, for NoMethod, no delay, no quantization or
// friction, x_n = A sin(theta n), theta = w T:
//   dx_n has phasor A (e^{j theta} - 1); the held force F_n = -K x_n - B (x_n -
//   x_{n-1})/T has phasor -A H with H = K + B (1 - e^{-j theta})/T. Per sample,
//   on average over whole periods,
//     display work  <F dx>  = -(A^2/2) Re{H (1 - e^{-j theta})}
//                           = -(A^2/2) (1 - cos theta)(K - 2 B cos theta / T),
//     piecewise-linear damping  b <dx^2>/T = b A^2 (1 - cos theta)/T,
//     smooth damping            b A^2 theta^2 / (2 T).
//   E >= 0 at every theta gives b >= K T/2 - B cos theta (Colgate: the worst
//   case is b > K T/2 + |B|), resp. K <= [b theta^2/(1 - cos theta) + 2 B cos
//   theta]/T for the smooth sinusoid (-> 2 (b + B)/T as theta -> 0).
// With a delay of d samples H gains the factor e^{-j d theta}.
#include "gearshift/stability/port_energy.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <system_error>
#include <utility>

#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/stability/field_checks.hpp"
#include "gearshift/stability/passivity_check.hpp"

namespace gearshift::stability {
namespace {

using detail::require_finite;
using detail::require_int_range;
using detail::require_non_negative;
using detail::require_positive;

// Total variation of sin over [phase_a, phase_b], phase_b - phase_a < pi
// (at most one extremum inside).
double sine_variation(double phase_a, double phase_b) {
  const double first_extremum_index = std::ceil((phase_a - 0.5 * kPi) / kPi);
  const double extremum = 0.5 * kPi + first_extremum_index * kPi;
  const double sin_a = std::sin(phase_a);
  const double sin_b = std::sin(phase_b);
  if (extremum > phase_a && extremum < phase_b) {
    const double sin_e = std::sin(extremum);
    return std::abs(sin_e - sin_a) + std::abs(sin_b - sin_e);
  }
  return std::abs(sin_b - sin_a);
}

void append_number(std::string& out, double value) {
  char buffer[32];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  if (error == std::errc{}) {
    out.append(buffer, end);
  } else {
    out += "nan";
  }
}

}  // namespace

const char* criterion_name(ZWidthCriterion criterion) noexcept {
  switch (criterion) {
    case ZWidthCriterion::Passivity:
      return "passivity";
    case ZWidthCriterion::Stability:
      return "stability";
  }
  return "unknown";
}

ZWidthCriterion parse_criterion(std::string_view text, const std::string& where) {
  if (text == "passivity") {
    return ZWidthCriterion::Passivity;
  }
  if (text == "stability") {
    return ZWidthCriterion::Stability;
  }
  throw InputError(
      where, "unknown criterion '" + std::string(text) + "', expected 'passivity' or 'stability'");
}

PortEnergyHarness::PortEnergyHarness(const PortEnergyConfig& config, AxisMethodFactory factory)
    : config_(config), factory_(std::move(factory)) {
  require_non_negative(config_.device_damping_n_s_per_m, "device_damping_n_s_per_m");
  require_positive(config_.rate_hz, "rate_hz");
  require_non_negative(config_.coulomb_friction_n, "coulomb_friction_n");
  require_non_negative(config_.resolution_m, "resolution_m");
  require_int_range(config_.delay_cycles, 0, 1000, "delay_cycles");
  require_positive(config_.amplitude_m, "amplitude_m");
  require_finite(config_.center_m, "center_m");
  require_int_range(config_.samples_per_window, 8, 1000000, "samples_per_window");
  require_int_range(config_.windows, 1, 1000, "windows");
  require_int_range(config_.frequency_count, 1, 10000, "frequency_count");
  require_positive(config_.max_fraction_of_nyquist, "max_fraction_of_nyquist");
  if (config_.max_fraction_of_nyquist >= 1.0) {
    throw InputError("max_fraction_of_nyquist",
                     "must be < 1 (at Nyquist a sine sampled at its zeros is 0), got " +
                         std::to_string(config_.max_fraction_of_nyquist));
  }
  require_non_negative(config_.energy_relative_tolerance, "energy_relative_tolerance");
  if (config_.energy_relative_tolerance > 1.0e-3) {
    throw InputError("energy_relative_tolerance",
                     "must be <= 1e-3 (a tolerance, not a margin), got " +
                         std::to_string(config_.energy_relative_tolerance));
  }
  require_non_negative(config_.work_allowance_samples, "work_allowance_samples");
  if (config_.work_allowance_samples > 1000.0) {
    throw InputError("work_allowance_samples",
                     "must be <= 1000, got " + std::to_string(config_.work_allowance_samples));
  }
  if (!factory_) {
    throw InputError("method_factory", "is empty, expected a function returning a method");
  }
  method_name_ = make_method()->name();

  const int window = config_.samples_per_window;
  // Largest m with m / N <= fraction / 2 and m < N / 2 (Nyquist itself excluded).
  const int top =
      std::min(static_cast<int>(std::floor(config_.max_fraction_of_nyquist * 0.5 * window + 1e-9)),
               (window - 1) / 2);
  if (top < 1) {
    throw InputError("samples_per_window",
                     "too few samples for one period below max_fraction_of_nyquist");
  }
  std::vector<int> cycles;
  const int count = config_.frequency_count;
  for (int i = 0; i < count; ++i) {
    const double fraction = count == 1 ? 1.0 : static_cast<double>(i) / (count - 1);
    const int m = static_cast<int>(std::lround(std::pow(static_cast<double>(top), fraction)));
    if (cycles.empty() || m > cycles.back()) {
      cycles.push_back(m);
    }
  }
  if (cycles.back() != top) {
    cycles.push_back(top);
  }
  tones_.reserve(cycles.size());
  for (const int m : cycles) {
    tones_.push_back(make_tone(m));
  }
}

std::unique_ptr<AxisMethod> PortEnergyHarness::make_method() const {
  std::unique_ptr<AxisMethod> method = factory_();
  if (!method) {
    throw InputError("method_factory", "returned no method");
  }
  return method;
}

std::vector<double> PortEnergyHarness::frequencies_hz() const {
  std::vector<double> out;
  out.reserve(tones_.size());
  for (const Tone& tone : tones_) {
    out.push_back(tone.frequency_hz);
  }
  return out;
}

double PortEnergyHarness::default_stiffness_ceiling_n_per_m() const {
  const double colgate = 2.0 * config_.device_damping_n_s_per_m * config_.rate_hz;
  const double quantization =
      config_.resolution_m > 0.0 ? 2.0 * config_.coulomb_friction_n / config_.resolution_m : 0.0;
  const double reference = std::max(colgate, quantization);
  if (!(reference > 0.0)) {
    throw InputError("stiffness_ceiling_n_per_m",
                     "has no default when the device has neither damping nor quantized "
                     "friction; give a ceiling > 0");
  }
  return 100.0 * reference;
}

PortEnergyHarness::Tone PortEnergyHarness::make_tone(int cycles_per_window) const {
  const int window = config_.samples_per_window;
  const int length = window * config_.windows;
  const double period_s = sample_period_s();
  const double amplitude = config_.amplitude_m;
  const double resolution = config_.resolution_m;
  const double b = config_.device_damping_n_s_per_m;
  const double friction = config_.coulomb_friction_n;

  Tone tone;
  tone.cycles_per_window = cycles_per_window;
  tone.frequency_hz = static_cast<double>(cycles_per_window) * config_.rate_hz / window;
  const double omega = kTwoPi * tone.frequency_hz;
  const double theta = kTwoPi * cycles_per_window / window;
  tone.position_m.resize(static_cast<std::size_t>(length) + 1);
  tone.measured_position_m.resize(static_cast<std::size_t>(length) + 1);
  // Phases from the exact index (m n mod N) keep every run periodic and avoid
  // large arguments to sin.
  const auto phase = [&](int n) {
    const long long index = (static_cast<long long>(cycles_per_window) * n) % window;
    return kTwoPi * static_cast<double>(index) / window;
  };
  for (int n = 0; n <= length; ++n) {
    const double x = config_.center_m + amplitude * std::sin(phase(n));
    tone.position_m[static_cast<std::size_t>(n)] = x;
    tone.measured_position_m[static_cast<std::size_t>(n)] =
        resolution > 0.0 ? resolution * std::floor(x / resolution) : x;
  }
  double sum_dx2 = 0.0;
  double sum_abs_dx = 0.0;
  double smooth_v2 = 0.0;  // integral of v^2 dt
  double smooth_abs_v = 0.0;
  for (int n = 0; n < length; ++n) {
    const double dx = tone.position_m[static_cast<std::size_t>(n) + 1] -
                      tone.position_m[static_cast<std::size_t>(n)];
    sum_dx2 += dx * dx;
    sum_abs_dx += std::abs(dx);
    const double phase_a = phase(n);
    const double phase_b = phase_a + theta;
    // v = A w cos(w t): integral of v^2 over the sample = A^2 w^2 [T/2 +
    // (sin 2 phi_b - sin 2 phi_a)/(4 w)].
    smooth_v2 +=
        amplitude * amplitude * omega * omega *
        (0.5 * period_s + (std::sin(2.0 * phase_b) - std::sin(2.0 * phase_a)) / (4.0 * omega));
    smooth_abs_v += amplitude * sine_variation(phase_a, phase_b);
  }
  tone.piecewise_damping_j = b * sum_dx2 / period_s;
  tone.piecewise_friction_j = friction * sum_abs_dx;
  tone.smooth_damping_j = b * smooth_v2;
  tone.smooth_friction_j = friction * smooth_abs_v;
  return tone;
}

PortEnergyResult PortEnergyHarness::run(const Tone& tone, ZWidthCriterion criterion,
                                        double stiffness_n_per_m, double damping_n_s_per_m) const {
  const std::unique_ptr<AxisMethod> method = make_method();
  const std::vector<double>& x = tone.position_m;
  const std::vector<double>& q = tone.measured_position_m;
  const int length = static_cast<int>(x.size()) - 1;
  const int delay = config_.delay_cycles;
  const double period_s = sample_period_s();
  const double rate_hz = config_.rate_hz;
  // commands[k % (d+1)] holds c_k; the force over interval n is c_{n-d}
  // (0 before the first command reaches the drive).
  std::vector<double> commands(static_cast<std::size_t>(delay) + 1, 0.0);

  method->reset(q[0]);
  double work = 0.0;
  double gross_work = 0.0;
  double max_sample_work = 0.0;
  double previous_held = 0.0;
  for (int n = 0; n < length; ++n) {
    const std::size_t i = static_cast<std::size_t>(n);
    // Backward difference; the knob rested at q_0 before the run.
    const double velocity = n == 0 ? 0.0 : (q[i] - q[i - 1]) * rate_hz;
    AxisSample sample;
    sample.position_m = q[i];
    sample.velocity_m_s = velocity;
    sample.rendered_force_n = -stiffness_n_per_m * q[i] - damping_n_s_per_m * velocity;
    sample.held_force_n = previous_held;
    sample.dt_s = period_s;
    sample.context = -1;
    commands[i % commands.size()] = method->apply(sample);
    const double held = n >= delay ? commands[(i + 1) % commands.size()] : 0.0;
    const double step_work = held * (x[i + 1] - x[i]);
    work += step_work;
    gross_work += std::abs(step_work);
    max_sample_work = std::max(max_sample_work, std::abs(step_work));
    previous_held = held;
  }

  PortEnergyResult result;
  result.frequency_hz = tone.frequency_hz;
  const bool smooth = criterion == ZWidthCriterion::Stability;
  result.damping_dissipation_j = smooth ? tone.smooth_damping_j : tone.piecewise_damping_j;
  result.friction_dissipation_j = smooth ? tone.smooth_friction_j : tone.piecewise_friction_j;
  result.display_work_j = work;
  result.source_energy_j = result.damping_dissipation_j + result.friction_dissipation_j - work;
  result.gross_energy_j = result.damping_dissipation_j + result.friction_dissipation_j + gross_work;
  result.max_sample_work_j = max_sample_work;
  result.energy_ratio =
      result.gross_energy_j > 0.0 ? result.source_energy_j / result.gross_energy_j : 0.0;
  // Written so that a NaN energy (a method returning NaN) is never passive.
  result.passive =
      result.source_energy_j >= -(config_.energy_relative_tolerance * result.gross_energy_j +
                                  config_.work_allowance_samples * max_sample_work);
  return result;
}

PortEnergyResult PortEnergyHarness::energy(ZWidthCriterion criterion, double stiffness_n_per_m,
                                           double damping_n_s_per_m, double frequency_hz) const {
  require_non_negative(stiffness_n_per_m, "stiffness_n_per_m");
  require_finite(damping_n_s_per_m, "damping_n_s_per_m");
  require_positive(frequency_hz, "frequency_hz");
  const int window = config_.samples_per_window;
  const long long m = std::llround(frequency_hz * window / config_.rate_hz);
  if (m < 1 || 2 * m >= window) {
    throw InputError("frequency_hz", "must round to a grid step in (0, rate/2) with step " +
                                         std::to_string(config_.rate_hz / window) + " Hz, got " +
                                         std::to_string(frequency_hz));
  }
  const int cycles = static_cast<int>(m);
  for (const Tone& tone : tones_) {
    if (tone.cycles_per_window == cycles) {
      return run(tone, criterion, stiffness_n_per_m, damping_n_s_per_m);
    }
  }
  return run(make_tone(cycles), criterion, stiffness_n_per_m, damping_n_s_per_m);
}

PassivityVerdict PortEnergyHarness::verdict(ZWidthCriterion criterion, double stiffness_n_per_m,
                                            double damping_n_s_per_m, bool stop_at_first_active,
                                            int* first_tone) const {
  PassivityVerdict out;
  out.passive = true;
  out.worst_energy_ratio = std::numeric_limits<double>::infinity();
  const int count = static_cast<int>(tones_.size());
  const int start = first_tone != nullptr ? std::clamp(*first_tone, 0, count - 1) : 0;
  for (int k = 0; k < count; ++k) {
    const int index = (start + k) % count;
    const PortEnergyResult result = run(tones_[static_cast<std::size_t>(index)], criterion,
                                        stiffness_n_per_m, damping_n_s_per_m);
    ++out.frequencies_run;
    // !(a >= b) so that a NaN ratio counts as the worst.
    if (!(result.energy_ratio >= out.worst_energy_ratio)) {
      out.worst_energy_ratio = result.energy_ratio;
      out.worst_frequency_hz = result.frequency_hz;
    }
    if (!result.passive) {
      out.passive = false;
      if (first_tone != nullptr) {
        *first_tone = index;
      }
      if (stop_at_first_active) {
        break;
      }
    }
  }
  return out;
}

PassivityVerdict PortEnergyHarness::is_passive(ZWidthCriterion criterion, double stiffness_n_per_m,
                                               double damping_n_s_per_m) const {
  require_non_negative(stiffness_n_per_m, "stiffness_n_per_m");
  require_finite(damping_n_s_per_m, "damping_n_s_per_m");
  return verdict(criterion, stiffness_n_per_m, damping_n_s_per_m, true, nullptr);
}

StiffnessLimit PortEnergyHarness::max_passive_stiffness(ZWidthCriterion criterion,
                                                        double damping_n_s_per_m,
                                                        double stiffness_ceiling_n_per_m,
                                                        double relative_tolerance) const {
  require_finite(damping_n_s_per_m, "damping_n_s_per_m");
  require_positive(stiffness_ceiling_n_per_m, "stiffness_ceiling_n_per_m");
  require_positive(relative_tolerance, "relative_tolerance");
  if (relative_tolerance >= 0.5) {
    throw InputError("relative_tolerance",
                     "must be < 0.5, got " + std::to_string(relative_tolerance));
  }
  StiffnessLimit limit;
  int first_tone = 0;
  const auto passes = [&](double stiffness) {
    ++limit.evaluations;
    return verdict(criterion, stiffness, damping_n_s_per_m, true, &first_tone).passive;
  };
  if (!passes(0.0)) {
    limit.stiffness_n_per_m = 0.0;
    limit.feasible = false;
    return limit;
  }
  if (passes(stiffness_ceiling_n_per_m)) {
    limit.stiffness_n_per_m = stiffness_ceiling_n_per_m;
    limit.bounded = false;
    return limit;
  }
  double lo = 0.0;                        // passive
  double hi = stiffness_ceiling_n_per_m;  // active
  while (hi - lo > relative_tolerance * hi) {
    const double mid = 0.5 * (lo + hi);
    if (passes(mid)) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  limit.stiffness_n_per_m = lo;
  return limit;
}

std::vector<ZWidthPoint> PortEnergyHarness::zwidth(const ZWidthOptions& options) const {
  const std::vector<double> damping_values =
      options.damping_values_n_s_per_m.empty()
          ? default_damping_grid(config_.device_damping_n_s_per_m)
          : options.damping_values_n_s_per_m;
  const double ceiling = options.stiffness_ceiling_n_per_m > 0.0
                             ? options.stiffness_ceiling_n_per_m
                             : default_stiffness_ceiling_n_per_m();
  std::vector<ZWidthPoint> points;
  points.reserve(damping_values.size());
  for (const double damping : damping_values) {
    const StiffnessLimit limit =
        max_passive_stiffness(options.criterion, damping, ceiling, options.relative_tolerance);
    PassivityQuery query{config_.device_damping_n_s_per_m, config_.rate_hz, 0.0, damping};
    const PassivityReport lines = check_passivity(query);
    ZWidthPoint point;
    point.damping_n_s_per_m = damping;
    point.max_stiffness_n_per_m = limit.stiffness_n_per_m;
    point.bounded = limit.bounded;
    point.feasible = limit.feasible;
    point.passivity_line_n_per_m = lines.colgate_max_stiffness_n_per_m;
    point.stability_line_n_per_m = lines.stability_max_stiffness_n_per_m;
    point.analytic_stiffness_n_per_m = options.criterion == ZWidthCriterion::Passivity
                                           ? point.passivity_line_n_per_m
                                           : point.stability_line_n_per_m;
    point.evaluations = limit.evaluations;
    points.push_back(point);
  }
  return points;
}

std::vector<GridPoint> PortEnergyHarness::classify_grid(
    ZWidthCriterion criterion, const std::vector<double>& stiffness_values_n_per_m,
    const std::vector<double>& damping_values_n_s_per_m) const {
  for (const double k : stiffness_values_n_per_m) {
    require_non_negative(k, "stiffness_n_per_m");
  }
  for (const double b : damping_values_n_s_per_m) {
    require_finite(b, "damping_n_s_per_m");
  }
  std::vector<GridPoint> points;
  points.reserve(stiffness_values_n_per_m.size() * damping_values_n_s_per_m.size());
  for (const double damping : damping_values_n_s_per_m) {
    for (const double stiffness : stiffness_values_n_per_m) {
      const PassivityVerdict v = verdict(criterion, stiffness, damping, false, nullptr);
      points.push_back({stiffness, damping, v.passive, v.worst_frequency_hz, v.worst_energy_ratio});
    }
  }
  return points;
}

std::vector<double> default_damping_grid(double device_damping_n_s_per_m, int count,
                                         double max_ratio) {
  require_non_negative(device_damping_n_s_per_m, "device_damping_n_s_per_m");
  require_int_range(count, 2, 100000, "count");
  require_positive(max_ratio, "max_ratio");
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    out.push_back(max_ratio * device_damping_n_s_per_m * i / (count - 1));
  }
  return out;
}

std::vector<double> log_spaced(double lo, double hi, int count) {
  require_positive(lo, "lo");
  require_positive(hi, "hi");
  if (hi < lo) {
    throw InputError("hi", "must be >= lo");
  }
  require_int_range(count, 2, 100000, "count");
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(count));
  const double log_ratio = std::log(hi / lo);
  for (int i = 0; i < count; ++i) {
    out.push_back(i == count - 1 ? hi : lo * std::exp(log_ratio * i / (count - 1)));
  }
  return out;
}

void write_zwidth_csv(const std::string& path, const ZWidthTable& table) {
  const PortEnergyConfig& c = table.config;
  std::string text;
  const auto line = [&](const char* label, double value) {
    text += "# ";
    text += label;
    text += ": ";
    append_number(text, value);
    text += '\n';
  };
  text +=
      "# gearshift Z-width: port-energy test with an ideal position source "
      "(docs/stability.md)\n";
  text += "# method: " + table.method + "\n";
  text += std::string("# criterion: ") + criterion_name(table.criterion) +
          (table.criterion == ZWidthCriterion::Passivity
               ? " (piecewise-linear excitation, worst case)\n"
               : " (smooth sinusoid)\n");
  line("device_damping_n_s_per_m", c.device_damping_n_s_per_m);
  line("rate_hz", c.rate_hz);
  line("coulomb_friction_n", c.coulomb_friction_n);
  line("resolution_m", c.resolution_m);
  line("delay_cycles", c.delay_cycles);
  line("amplitude_m", c.amplitude_m);
  line("center_m", c.center_m);
  line("samples_per_window", c.samples_per_window);
  line("windows", c.windows);
  line("max_fraction_of_nyquist", c.max_fraction_of_nyquist);
  line("energy_relative_tolerance", c.energy_relative_tolerance);
  line("work_allowance_samples", c.work_allowance_samples);
  text +=
      "# columns:\n"
      "#   kind: 'boundary' (largest passive K for one B) or 'grid' (one classified (K, B))\n"
      "#   damping_n_s_per_m: virtual damping B of the wall\n"
      "#   stiffness_n_per_m: boundary: largest K found passive (the search ceiling if "
      "bounded = 0, 0 if passive = 0); grid: the K of the point\n"
      "#   passive: boundary: 1 if K = 0 passes; grid: 1 if E >= 0 at every frequency\n"
      "#   bounded: boundary: 0 if every K up to the ceiling passed; grid: empty\n"
      "#   analytic_stiffness_n_per_m: the criterion's line, 2(b-|B|)/T (passivity) or "
      "2(b+B)/T (stability)\n"
      "#   passivity_line_n_per_m: 2(b-|B|)/T; stability_line_n_per_m: 2(b+B)/T (clamped at 0)\n"
      "#   worst_energy_ratio: grid: min over frequencies of E / gross energy (< 0: active); "
      "boundary: empty\n";
  text +=
      "kind,damping_n_s_per_m,stiffness_n_per_m,passive,bounded,analytic_stiffness_n_per_m,"
      "passivity_line_n_per_m,stability_line_n_per_m,worst_energy_ratio\n";
  const double period_s = 1.0 / c.rate_hz;
  const double b = c.device_damping_n_s_per_m;
  for (const ZWidthPoint& p : table.boundary) {
    text += "boundary,";
    append_number(text, p.damping_n_s_per_m);
    text += ',';
    append_number(text, p.max_stiffness_n_per_m);
    text += p.feasible ? ",1," : ",0,";
    text += p.bounded ? "1," : "0,";
    append_number(text, p.analytic_stiffness_n_per_m);
    text += ',';
    append_number(text, p.passivity_line_n_per_m);
    text += ',';
    append_number(text, p.stability_line_n_per_m);
    text += ",\n";
  }
  for (const GridPoint& p : table.grid) {
    const double passivity_line =
        std::max(0.0, 2.0 * (b - std::abs(p.damping_n_s_per_m)) / period_s);
    const double stability_line = std::max(0.0, 2.0 * (b + p.damping_n_s_per_m) / period_s);
    text += "grid,";
    append_number(text, p.damping_n_s_per_m);
    text += ',';
    append_number(text, p.stiffness_n_per_m);
    text += p.passive ? ",1,," : ",0,,";
    append_number(text,
                  table.criterion == ZWidthCriterion::Passivity ? passivity_line : stability_line);
    text += ',';
    append_number(text, passivity_line);
    text += ',';
    append_number(text, stability_line);
    text += ',';
    append_number(text, p.worst_energy_ratio);
    text += '\n';
  }

  const std::string partial = path + ".partial";
  {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    if (!out) {
      throw InputError(path, "cannot open '" + partial +
                                 "' for writing; expected a writable file in an existing "
                                 "directory");
    }
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) {
      out.close();
      std::error_code ignored;
      std::filesystem::remove(partial, ignored);
      throw InputError(path, "write to '" + partial + "' failed");
    }
  }
  std::error_code rename_error;
  std::filesystem::rename(partial, path, rename_error);
  if (rename_error) {
    std::error_code ignored;
    std::filesystem::remove(partial, ignored);
    throw InputError(path, "cannot rename '" + partial + "' to it: " + rename_error.message());
  }
}

}  // namespace gearshift::stability
