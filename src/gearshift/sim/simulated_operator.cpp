#include "gearshift/sim/simulated_operator.hpp"

#include <algorithm>

namespace gearshift::sim {

Vec2 SimulatedOperator::knob_force_n(const KnobKinematics& knob) noexcept {
  // Without waiting the plan is a pure function of time: the hand follows its
  // set-point whatever the knob does, and the impedance turns the error into
  // force. With waiting its clock slows while the knob lags (Pacing).
  const double dt = std::max(0.0, knob.time_s - last_time_s_);
  last_time_s_ = knob.time_s;
  if (pacing_.wait_for_knob) {
    const double lag_m = norm(plan_.evaluate(plan_time_s_).position_m - knob.position_m);
    const double span = pacing_.wait_full_m - pacing_.wait_start_m;
    const double rate =
        span > 0.0 ? std::clamp(1.0 - (lag_m - pacing_.wait_start_m) / span, pacing_.min_rate, 1.0)
                   : 1.0;
    plan_time_s_ += dt * rate;
  } else {
    plan_time_s_ = knob.time_s;
  }
  last_target_ = plan_.evaluate(plan_time_s_);
  if (expectation_ != nullptr) {
    // Counter what the lever is expected to push back with on the path.
    last_target_.feedforward_force_n -=
        expectation_->expected_device_force_n(last_target_, plan_time_s_, knob);
  }
  return hand_.force_n(last_target_, knob.position_m, knob.velocity_m_s);
}

}  // namespace gearshift::sim
