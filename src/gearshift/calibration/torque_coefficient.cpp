#include "gearshift/calibration/torque_coefficient.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "gearshift/calibration/passes.hpp"
#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/kinematics/spherical_lever.hpp"

namespace gearshift::calibration {
namespace {

constexpr const char* kTorqueWhere = "calibrate torque";
constexpr double kTorqueSettleS = 0.3;

}  // namespace

TorqueResult calibrate_torque(Bench& bench, const TorqueOptions& options,
                              const Corrections& corrections, const SafetySettings& safety,
                              const std::atomic<bool>* stop) {
  // The mass: a few grams to a few kilograms (assumption: what a string and
  // a pulley hold at a knob; it must stay well inside the torque limit).
  if (!(options.mass_kg >= 0.005 && options.mass_kg <= 5.0)) {
    throw InputError("--mass",
                     "expected a number in [0.005, 5] kg, got " + std::to_string(options.mass_kg));
  }
  if (!(options.speed_rad_s > 0.0 && options.speed_rad_s <= safety.max_speed_rad_s)) {
    throw InputError(kTorqueWhere, "speed_rad_s: expected a number in (0, max speed]");
  }
  const sim::LeverModel& preset = bench.preset();
  const kinematics::SphericalLever lever(preset.geometry);
  TorqueResult result;
  result.mass_kg = options.mass_kg;
  result.speed_rad_s = options.speed_rad_s;

  PassPlanner planner(bench, kPassMoveSpeedRadS, kPassRampS);
  std::array<Fixture, device::kAxisCount> pulls{};
  for (std::size_t axis = 0; axis < device::kAxisCount; ++axis) {
    const AxisSpan span = usable_span(preset, axis, safety.range_fraction);
    const double centre = 0.5 * (span.lo_rad + span.hi_rad);
    const double half = options.span_fraction * 0.5 * (span.hi_rad - span.lo_rad);
    result.span_rad[axis] = half;
    Vec2 force{};
    (axis == 0 ? force.x : force.y) = options.mass_kg * kStandardGravity_m_s2;
    pulls[axis] = Fixture::knob_pull(force, options.mass_kg);
    std::array<double, device::kAxisCount> centred{};
    planner.move_to(centred, Fixture::none());
    for (int state = 0; state < 2; ++state) {
      const Fixture fixture = state == 0 ? Fixture::none() : pulls[axis];
      // The mass is hung (or taken off) at rest.
      planner.hold(0.3, fixture);
      for (int trip = 0; trip < options.round_trips; ++trip) {
        planner.round_trip(axis, centre - half, centre + half, options.speed_rad_s, kTorqueSettleS,
                           fixture, 10 * static_cast<int>(axis) + state);
      }
    }
  }
  planner.move_to({}, Fixture::none());
  const SweepLog log =
      run_schedule(bench, planner.schedule(), options.loop, safety, corrections, "torque", stop);

  for (std::size_t axis = 0; axis < device::kAxisCount; ++axis) {
    const int base = 10 * static_cast<int>(axis);
    const BinnedRoundTrip without =
        bin_round_trip(collect_passes(log, planner.schedule(), axis, base, +1),
                       collect_passes(log, planner.schedule(), axis, base, -1), kPassBinRad);
    const BinnedRoundTrip with =
        bin_round_trip(collect_passes(log, planner.schedule(), axis, base + 1, +1),
                       collect_passes(log, planner.schedule(), axis, base + 1, -1), kPassBinRad);
    // Per bin of the angle: the holding command's change against the
    // mass's torque there; the coefficient is their ratio, fitted over the
    // bins both runs share.
    std::vector<double> ratios;
    double sum_tau_du = 0.0;
    double sum_tau_sq = 0.0;
    for (std::size_t b = 0, c = 0; b < without.size() && c < with.size();) {
      if (std::abs(without.angle_rad[b] - with.angle_rad[c]) > 0.5 * kPassBinRad) {
        (without.angle_rad[b] < with.angle_rad[c] ? b : c) += 1;
        continue;
      }
      kinematics::JointAngles q{};
      (axis == 0 ? q.theta1_rad : q.theta2_rad) = without.angle_rad[b];
      (axis == 0 ? q.theta2_rad : q.theta1_rad) = without.other_angle_rad[b];
      const Vec2 pull = lever.joint_torque_from_knob_force(q, pulls[axis].knob_force_n);
      // The command holds the lever against the pull: it is -pull / c.
      const double tau = -(axis == 0 ? pull.x : pull.y);
      const double du = 0.5 * (with.forward_nm[c] + with.reverse_nm[c]) -
                        0.5 * (without.forward_nm[b] + without.reverse_nm[b]);
      sum_tau_du += tau * du;
      sum_tau_sq += tau * tau;
      if (std::abs(du) > 0.0) {
        ratios.push_back(tau / du);
      }
      ++b;
      ++c;
    }
    if (ratios.size() < 8 || !(sum_tau_du > 0.0)) {
      throw InputError(kTorqueWhere,
                       "axis " + preset.axes[axis].name +
                           ": the passes gave too few angles with and without the mass "
                           "to compare (" +
                           std::to_string(ratios.size()) + ")");
    }
    // The commanded torque that holds the mass is tau / c: least squares of
    // du = tau / c gives 1/c = sum(tau du) / sum(tau^2).
    const double coefficient = sum_tau_sq / sum_tau_du;
    const Estimate spread = mean_estimate(ratios);
    result.coefficient[axis] = {coefficient * corrections.torque_coefficient[axis],
                                spread.uncertainty * corrections.torque_coefficient[axis]};
  }
  return result;
}

}  // namespace gearshift::calibration
