// Building blocks of the procedures that move one joint at a time: a
// planner of moves, holds and round trips (a forward and a reverse pass at
// constant speed while the other joint holds), and the samples of the
// passes binned by angle, forward beside reverse. At the same angle and the
// same speed, forward and reverse meet the same weight, cogging and ripple
// and opposite friction: their mean is the position-dependent torque, half
// their difference the friction.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <vector>

#include "gearshift/calibration/bench.hpp"
#include "gearshift/calibration/calibration.hpp"
#include "gearshift/calibration/sweep.hpp"

namespace gearshift::calibration {

// The procedures' common settings: bins of the angle in which forward and
// reverse samples are averaged (a tenth of the presets' smallest cogging
// period at the joint, 0.035 rad), the speed of the moves between passes
// and the half-cosine ramp of every pass (assumptions).
inline constexpr double kPassBinRad = 0.002;
inline constexpr double kPassMoveSpeedRadS = 0.2;
inline constexpr double kPassRampS = 0.15;

class PassPlanner {
 public:
  // Starts where the lever is (read from the device, which need not be
  // enabled); moves between passes run at move_speed_rad_s.
  PassPlanner(Bench& bench, double move_speed_rad_s, double ramp_s);

  void move_to(std::array<double, device::kAxisCount> target_rad, const Fixture& fixture);
  void hold(double duration_s, const Fixture& fixture);
  // Moves to `from`, then passes from -> to and back at speed_rad_s on
  // `axis` (the other holds where it is), recorded after settle_s at
  // constant speed, tagged `level`. `excitation` (may be empty) is added to
  // the axis's command during both passes, `reference_excitation` to its
  // reference.
  void round_trip(std::size_t axis, double from_rad, double to_rad, double speed_rad_s,
                  double settle_s, const Fixture& fixture, int level,
                  const std::function<double(double)>& excitation = {},
                  const std::function<Reference(double)>& reference_excitation = {});

  const Schedule& schedule() const noexcept { return schedule_; }

 private:
  Schedule schedule_;
  std::array<double, device::kAxisCount> position_rad_{};
  double move_speed_rad_s_;
  double ramp_s_;
};

struct PassSamples {
  std::vector<double> time_s;
  std::vector<double> angle_rad;
  std::vector<double> torque_nm;   // acting at the sample (SweepLog::acting_torque_nm)
  std::vector<double> command_nm;  // written at the sample
  std::vector<double> velocity_rad_s;
  std::vector<double> reference_rad;
  std::vector<double> other_angle_rad;  // the holding joint's
};

// The recorded samples of `axis`'s passes tagged `level` in `direction`
// (+1, -1), glitches left out. With `pass_index`, each pass's samples go to
// its own entry (a procedure that treats passes one by one).
PassSamples collect_passes(const SweepLog& log, const Schedule& schedule, std::size_t axis,
                           int level, int direction);
std::vector<PassSamples> collect_each_pass(const SweepLog& log, const Schedule& schedule,
                                           std::size_t axis, int level, int direction);

// Forward and reverse means in bins of the angle where both have samples.
struct BinnedRoundTrip {
  std::vector<double> angle_rad;  // bin centres
  std::vector<double> forward_nm;
  std::vector<double> reverse_nm;
  std::vector<double> other_angle_rad;  // the holding joint, mean
  std::size_t size() const noexcept { return angle_rad.size(); }
};
BinnedRoundTrip bin_round_trip(const PassSamples& forward, const PassSamples& reverse,
                               double bin_width_rad);

// The bins of the longest stretch from the first that spans a whole number
// of `period_rad` (the motors' cogging and ripple period at the joint):
// over it, what the loop's lag leaves of a periodic torque in the forward
// minus reverse difference averages out (unchanged when period_rad <= 0 or
// longer than the stretch).
BinnedRoundTrip whole_periods(const BinnedRoundTrip& trip, double period_rad);

// The joint angle over which all of an axis's ripple and cogging harmonics
// repeat: 2 pi / (ratio x the orders' greatest common divisor); 0 without
// harmonics.
double periodic_torque_period_rad(const sim::AxisModel& axis);

// Mean and standard error of the mean of `values`.
Estimate mean_estimate(const std::vector<double>& values);

}  // namespace gearshift::calibration
