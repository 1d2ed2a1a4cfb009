#include "gearshift/stability/passivity_check.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/stability/field_checks.hpp"

namespace gearshift::stability {
namespace {

using detail::require_finite;
using detail::require_non_negative;
using detail::require_positive;

// The smooth-excitation limit at one frequency theta = w T, times T:
// b theta^2 / (1 - cos theta) + 2 B cos theta. 1 - cos theta is computed as
// 2 sin^2(theta/2) to keep its relative precision at small theta.
double smooth_limit_times_period(double b, double damping, double theta) {
  const double half_sine = std::sin(0.5 * theta);
  return b * theta * theta / (2.0 * half_sine * half_sine) + 2.0 * damping * std::cos(theta);
}

}  // namespace

const char* passivity_limit_name(PassivityLimit limit) noexcept {
  switch (limit) {
    case PassivityLimit::Colgate:
      return "colgate";
    case PassivityLimit::QuantizationFriction:
      return "quantization_friction";
    case PassivityLimit::DelayRuleOfThumb:
      return "delay_rule_of_thumb";
  }
  return "unknown";
}

PassivityReport check_passivity(const PassivityQuery& query) {
  require_non_negative(query.device_damping_n_s_per_m, "device_damping_n_s_per_m");
  require_positive(query.rate_hz, "rate_hz");
  require_non_negative(query.stiffness_n_per_m, "stiffness_n_per_m");
  require_finite(query.damping_n_s_per_m, "damping_n_s_per_m");
  require_non_negative(query.coulomb_friction_n, "coulomb_friction_n");
  require_non_negative(query.resolution_m, "resolution_m");
  if (query.delay_cycles < 0) {
    throw InputError("delay_cycles", "must be >= 0, got " + std::to_string(query.delay_cycles));
  }

  const double b = query.device_damping_n_s_per_m;
  const double period_s = 1.0 / query.rate_hz;
  const double stiffness = query.stiffness_n_per_m;
  const double damping = query.damping_n_s_per_m;
  const double abs_damping = std::abs(damping);
  const double delay = static_cast<double>(query.delay_cycles);

  PassivityReport report;
  report.sample_period_s = period_s;

  // Colgate & Schenkel: b > K T/2 + |B|  <=>  K < 2 (b - |B|)/T.
  report.colgate_holds = b > 0.5 * stiffness * period_s + abs_damping;
  report.colgate_max_stiffness_n_per_m = std::max(0.0, 2.0 * (b - abs_damping) / period_s);

  // Gil et al.: K < 2 (b + B)/T.
  report.stability_max_stiffness_n_per_m = std::max(0.0, 2.0 * (b + damping) / period_s);
  report.stability_holds = stiffness < 2.0 * (b + damping) / period_s;

  // Abbott & Okamura: K < 2 f_c / Delta (no quantization: no such limit).
  report.quantization_max_stiffness_n_per_m =
      query.resolution_m > 0.0 ? 2.0 * query.coulomb_friction_n / query.resolution_m
                               : std::numeric_limits<double>::infinity();
  report.quantization_holds =
      stiffness == 0.0 || stiffness < report.quantization_max_stiffness_n_per_m;

  // Rule of thumb: b > K (T/2 + d T) + |B|.
  report.delay_holds = b > stiffness * period_s * (0.5 + delay) + abs_damping;
  report.delay_max_stiffness_n_per_m =
      std::max(0.0, (b - abs_damping) / (period_s * (0.5 + delay)));
  report.delay_line_is_rule_of_thumb = true;

  report.binding_limit = PassivityLimit::Colgate;
  report.binding_max_stiffness_n_per_m = report.colgate_max_stiffness_n_per_m;
  if (report.quantization_max_stiffness_n_per_m < report.binding_max_stiffness_n_per_m) {
    report.binding_limit = PassivityLimit::QuantizationFriction;
    report.binding_max_stiffness_n_per_m = report.quantization_max_stiffness_n_per_m;
  }
  if (report.delay_max_stiffness_n_per_m < report.binding_max_stiffness_n_per_m) {
    report.binding_limit = PassivityLimit::DelayRuleOfThumb;
    report.binding_max_stiffness_n_per_m = report.delay_max_stiffness_n_per_m;
  }
  report.binding_limit_name = passivity_limit_name(report.binding_limit);
  report.passive = report.colgate_holds && report.quantization_holds && report.delay_holds;
  return report;
}

double smooth_excitation_stiffness_limit(double device_damping_n_s_per_m, double rate_hz,
                                         double damping_n_s_per_m, double max_fraction_of_nyquist) {
  require_non_negative(device_damping_n_s_per_m, "device_damping_n_s_per_m");
  require_positive(rate_hz, "rate_hz");
  require_finite(damping_n_s_per_m, "damping_n_s_per_m");
  require_positive(max_fraction_of_nyquist, "max_fraction_of_nyquist");
  if (max_fraction_of_nyquist > 1.0) {
    throw InputError("max_fraction_of_nyquist",
                     "must be <= 1 (Nyquist), got " + std::to_string(max_fraction_of_nyquist));
  }
  const double b = device_damping_n_s_per_m;
  const double damping = damping_n_s_per_m;
  const double theta_max = kPi * max_fraction_of_nyquist;

  // The DC limit of b theta^2/(1 - cos theta) is 2 b.
  double best = 2.0 * (b + damping);
  // A dense scan brackets the minimum (the function is smooth with at most
  // one interior minimum for B > b/6); golden-section search then refines it.
  constexpr int kScanPoints = 4096;
  const double step = theta_max / kScanPoints;
  int best_index = 0;
  for (int i = 1; i <= kScanPoints; ++i) {
    const double value = smooth_limit_times_period(b, damping, step * i);
    if (value < best) {
      best = value;
      best_index = i;
    }
  }
  if (best_index > 0) {
    double lo = step * (best_index - 1);
    double hi = std::min(theta_max, step * (best_index + 1));
    lo = std::max(lo, 1e-9 * theta_max);
    const double inv_phi = (std::sqrt(5.0) - 1.0) / 2.0;
    for (int iteration = 0; iteration < 100 && hi - lo > 1e-12 * theta_max; ++iteration) {
      const double left = hi - inv_phi * (hi - lo);
      const double right = lo + inv_phi * (hi - lo);
      if (smooth_limit_times_period(b, damping, left) <
          smooth_limit_times_period(b, damping, right)) {
        hi = right;
      } else {
        lo = left;
      }
    }
    best = std::min(best, smooth_limit_times_period(b, damping, 0.5 * (lo + hi)));
  }
  return std::max(0.0, best * rate_hz);
}

}  // namespace gearshift::stability
