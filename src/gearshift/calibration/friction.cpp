#include "gearshift/calibration/friction.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "gearshift/calibration/passes.hpp"
#include "gearshift/core/input_error.hpp"

namespace gearshift::calibration {
namespace {

constexpr const char* kFrictionWhere = "calibrate friction";
constexpr double kFrictionSettleS = 0.25;

}  // namespace

FrictionResult calibrate_friction(Bench& bench, const FrictionOptions& options,
                                  const Corrections& corrections, const SafetySettings& safety,
                                  const std::atomic<bool>* stop) {
  std::vector<double> speeds = options.speeds_rad_s;
  std::sort(speeds.begin(), speeds.end());
  speeds.erase(std::unique(speeds.begin(), speeds.end()), speeds.end());
  if (options.round_trips < 1 || options.round_trips > 100) {
    throw InputError(kFrictionWhere, "round_trips: expected a whole number in [1, 100]");
  }
  if (speeds.size() < 2) {
    throw InputError(kFrictionWhere, "speeds: expected at least two distinct speeds");
  }
  for (const double v : speeds) {
    if (!(v > 0.0 && v <= safety.max_speed_rad_s)) {
      throw InputError(kFrictionWhere, "speeds: expected speeds in (0, " +
                                           std::to_string(safety.max_speed_rad_s) +
                                           "] rad/s, got " + std::to_string(v));
    }
  }
  const sim::LeverModel& preset = bench.preset();
  FrictionResult result;
  result.speeds_rad_s = speeds;

  PassPlanner planner(bench, kPassMoveSpeedRadS, kPassRampS);
  for (std::size_t axis = 0; axis < device::kAxisCount; ++axis) {
    const AxisSpan span = usable_span(preset, axis, safety.range_fraction);
    planner.move_to({}, Fixture::none());
    for (std::size_t s = 0; s < speeds.size(); ++s) {
      for (int trip = 0; trip < options.round_trips; ++trip) {
        planner.round_trip(axis, span.lo_rad, span.hi_rad, speeds[s], kFrictionSettleS,
                           Fixture::none(), static_cast<int>(100 * axis + s));
      }
    }
  }
  planner.move_to({}, Fixture::none());
  const SweepLog log =
      run_schedule(bench, planner.schedule(), options.loop, safety, corrections, "friction", stop);

  for (std::size_t axis = 0; axis < device::kAxisCount; ++axis) {
    AxisFriction& out = result.axes[axis];
    std::vector<double> weights;
    for (std::size_t s = 0; s < speeds.size(); ++s) {
      const int level = static_cast<int>(100 * axis + s);
      // Over whole periods of the motors' cogging: the loop lags it in
      // opposite senses in the two directions, which is no friction.
      const BinnedRoundTrip trip = whole_periods(
          bin_round_trip(collect_passes(log, planner.schedule(), axis, level, +1),
                         collect_passes(log, planner.schedule(), axis, level, -1), kPassBinRad),
          periodic_torque_period_rad(preset.axes[axis]));
      if (trip.size() < 8) {
        throw InputError(kFrictionWhere, "axis " + preset.axes[axis].name + ": the passes at " +
                                             std::to_string(speeds[s]) +
                                             " rad/s covered too few angles in both directions");
      }
      std::vector<double> half_difference;
      for (std::size_t b = 0; b < trip.size(); ++b) {
        half_difference.push_back(0.5 * (trip.forward_nm[b] - trip.reverse_nm[b]));
      }
      const Estimate friction = mean_estimate(half_difference);
      out.friction_nm.push_back(friction.value);
      const double sigma = std::max(friction.uncertainty, 1e-9);
      weights.push_back(1.0 / (sigma * sigma));
    }
    // Weighted least squares of F = f_c + b v.
    double sw = 0.0;
    double sx = 0.0;
    double sy = 0.0;
    double sxx = 0.0;
    double sxy = 0.0;
    for (std::size_t s = 0; s < speeds.size(); ++s) {
      const double w = weights[s];
      sw += w;
      sx += w * speeds[s];
      sy += w * out.friction_nm[s];
      sxx += w * speeds[s] * speeds[s];
      sxy += w * speeds[s] * out.friction_nm[s];
    }
    const double det = sw * sxx - sx * sx;
    const double b = (sw * sxy - sx * sy) / det;
    const double fc = (sxx * sy - sx * sxy) / det;
    // Standard errors from the weights, scaled by the fit's own scatter
    // when that is larger (the bins' errors are not independent).
    double chi_sq = 0.0;
    for (std::size_t s = 0; s < speeds.size(); ++s) {
      const double r = out.friction_nm[s] - (fc + b * speeds[s]);
      chi_sq += weights[s] * r * r;
    }
    const double dof = static_cast<double>(speeds.size()) - 2.0;
    const double scale = dof > 0.0 ? std::max(1.0, std::sqrt(chi_sq / dof)) : 1.0;
    out.viscous_nm_s_per_rad = {b, scale * std::sqrt(sw / det)};
    out.coulomb_nm = {fc, scale * std::sqrt(sxx / det)};
  }
  return result;
}

}  // namespace gearshift::calibration
