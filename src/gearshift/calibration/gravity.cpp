#include "gearshift/calibration/gravity.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "gearshift/calibration/passes.hpp"
#include "gearshift/calibration/ripple_identification.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/kinematics/spherical_lever.hpp"

namespace gearshift::calibration {
namespace {

constexpr const char* kGravityWhere = "calibrate gravity";
constexpr double kGravitySettleS = 0.3;
// Points of the curves kept for the report's plot.
constexpr std::size_t kPlotPoints = 60;

}  // namespace

GravityResult calibrate_gravity(Bench& bench, const GravityOptions& options,
                                const Corrections& corrections, const SafetySettings& safety,
                                const std::atomic<bool>* stop) {
  if (!(options.speed_rad_s > 0.0 && options.speed_rad_s <= safety.max_speed_rad_s)) {
    throw InputError(kGravityWhere, "speed_rad_s: expected a number in (0, max speed]");
  }
  const sim::LeverModel& preset = bench.preset();
  const kinematics::SphericalLever lever(preset.geometry);
  GravityResult result;
  result.speed_rad_s = options.speed_rad_s;

  PassPlanner planner(bench, kPassMoveSpeedRadS, kPassRampS);
  for (std::size_t axis = 0; axis < device::kAxisCount; ++axis) {
    const AxisSpan span = usable_span(preset, axis, safety.range_fraction);
    planner.move_to({}, Fixture::none());
    for (int trip = 0; trip < options.round_trips; ++trip) {
      planner.round_trip(axis, span.lo_rad, span.hi_rad, options.speed_rad_s, kGravitySettleS,
                         Fixture::none(), static_cast<int>(axis));
    }
  }
  planner.move_to({}, Fixture::none());
  const SweepLog log =
      run_schedule(bench, planner.schedule(), options.loop, safety, corrections, "gravity", stop);

  std::array<std::vector<double>, device::kAxisCount> unit_torque;
  std::array<std::vector<double>, device::kAxisCount> holding;
  for (std::size_t axis = 0; axis < device::kAxisCount; ++axis) {
    const int level = static_cast<int>(axis);
    const BinnedRoundTrip trip =
        bin_round_trip(collect_passes(log, planner.schedule(), axis, level, +1),
                       collect_passes(log, planner.schedule(), axis, level, -1), kPassBinRad);
    if (trip.size() < 16) {
      throw InputError(kGravityWhere, "axis " + preset.axes[axis].name +
                                          ": too few angles covered in both directions (" +
                                          std::to_string(trip.size()) + ")");
    }
    // u(theta) = -G(theta) m d + c0 + cogging(theta), G the gravity torque
    // of 1 kg at 1 m: the cogging of the motors (the preset's orders, as
    // sin and cos of the rotor angle) is fitted beside the weight, which it
    // outweighs on this range (a cogging of 1 % of the rated torque at 10:1
    // is 0.12 N*m at the joint against 0.07 N*m of weight at the end).
    const double ratio = preset.axes[axis].transmission.ratio;
    const std::vector<double> orders = distinct_harmonic_orders(preset.axes[axis]);
    const std::size_t rows = trip.size();
    const std::size_t cols = 2 + 2 * orders.size();
    std::vector<double> a(rows * cols);
    std::vector<double> rhs(rows);
    for (std::size_t b = 0; b < rows; ++b) {
      kinematics::JointAngles q{};
      (axis == 0 ? q.theta1_rad : q.theta2_rad) = trip.angle_rad[b];
      (axis == 0 ? q.theta2_rad : q.theta1_rad) = trip.other_angle_rad[b];
      const Vec2 unit = lever.gravity_joint_torque(q, 1.0, 1.0);
      const double g = -(axis == 0 ? unit.x : unit.y);
      const double u = 0.5 * (trip.forward_nm[b] + trip.reverse_nm[b]);
      unit_torque[axis].push_back(g);
      holding[axis].push_back(u);
      a[b] = g;
      a[rows + b] = 1.0;
      for (std::size_t o = 0; o < orders.size(); ++o) {
        const double phase = orders[o] * ratio * trip.angle_rad[b];
        a[(2 + 2 * o) * rows + b] = std::sin(phase);
        a[(3 + 2 * o) * rows + b] = std::cos(phase);
      }
      rhs[b] = u;
    }
    double residual_rms = 0.0;
    std::vector<double> standard_error;
    const std::vector<double> x =
        least_squares(a, rhs, rows, cols, kGravityWhere, residual_rms, &standard_error);
    const double md = x[0];
    // Neighbouring bins' residuals are correlated (assumption: one
    // independent point per 16 bins), so the standard error is widened.
    result.per_axis[axis] = {md, standard_error[0] * 4.0};
    // The curves for the plot, thinned: the holding torque less the fitted
    // cogging and offset, beside the weight's.
    const std::size_t step = std::max<std::size_t>(1, trip.size() / kPlotPoints);
    for (std::size_t b = 0; b < trip.size(); b += step) {
      double periodic = x[1];
      for (std::size_t o = 0; o < orders.size(); ++o) {
        periodic +=
            x[2 + 2 * o] * a[(2 + 2 * o) * rows + b] + x[3 + 2 * o] * a[(3 + 2 * o) * rows + b];
      }
      result.angle_rad[axis].push_back(trip.angle_rad[b]);
      result.holding_torque_nm[axis].push_back(holding[axis][b] - periodic);
      result.fitted_torque_nm[axis].push_back(md * unit_torque[axis][b]);
    }
  }
  // Both axes together: weighted by each fit's variance.
  double weight_sum = 0.0;
  double weighted = 0.0;
  for (const Estimate& e : result.per_axis) {
    const double w = 1.0 / std::max(e.uncertainty * e.uncertainty, 1e-30);
    weight_sum += w;
    weighted += w * e.value;
  }
  result.mass_times_com_kg_m = {weighted / weight_sum, 1.0 / std::sqrt(weight_sum)};
  return result;
}

}  // namespace gearshift::calibration
