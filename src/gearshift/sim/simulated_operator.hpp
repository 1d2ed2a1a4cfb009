// The simulated operator: a hand following a maneuver plan, attached to the
// simulated lever's knob as a KnobLoad. An operator who knows the gearbox
// anticipates its forces (an internal model, as in human motor control): the
// force it expects the lever to push back with along the planned path is
// added to the hand's feed-forward, so the impedance only corrects the
// residual and any grip shifts through synchronizers and crossgate springs.
#pragma once

#include <utility>

#include "gearshift/sim/hand.hpp"
#include "gearshift/sim/knob_load.hpp"
#include "gearshift/sim/maneuver.hpp"

namespace gearshift::sim {

// The operator's internal model: the force it expects the lever to apply to
// the hand at a point of its planned path. Called at the physics rate:
// noexcept, no allocation.
class ForceExpectation {
 public:
  virtual ~ForceExpectation() = default;
  // `planned`: the point of the plan being followed; `measured`: the knob.
  virtual Vec2 expected_device_force_n(const HandTarget& planned, double time_s,
                                       const KnobKinematics& measured) noexcept = 0;
};

// How the operator paces the plan. With waiting on, the plan's clock runs at
// full speed while the knob is within wait_start_m of the set-point, slows
// linearly and stops at wait_full_m: like a driver, the hand waits for a
// lever that lags (held by a synchronizer or a wall) instead of running its
// set-point away and pushing the error's whole spring force through
// whatever holds the knob. Assumption: a few millimetres of lag is what a
// driver tolerates before pausing. (The gearbox session's expectation of a
// pacing operator is indexed by where the knob is rather than by the plan:
// an operator that waits for the lever goes by its feel,
// session/simulation_session.cpp.)
struct Pacing {
  bool wait_for_knob{false};
  double wait_start_m{0.003};
  double wait_full_m{0.010};
  // The clock never runs slower than this fraction: a knob that does not
  // follow at all still meets a slowly growing push (no deadlock).
  double min_rate{0.1};
};

class SimulatedOperator final : public KnobLoad {
 public:
  // `expectation` (may be null: no anticipation) must outlive the operator.
  SimulatedOperator(const GripPreset& grip, ManeuverPlan plan,
                    ForceExpectation* expectation = nullptr, const Pacing& pacing = {})
      : hand_(grip), plan_(std::move(plan)), expectation_(expectation), pacing_(pacing) {}

  Vec2 knob_force_n(const KnobKinematics& knob) noexcept override;
  double attached_mass_kg() const noexcept override { return hand_.grip().mass_kg; }

  const ManeuverPlan& plan() const noexcept { return plan_; }
  const Hand& hand() const noexcept { return hand_; }
  // The target used at the last force evaluation (for logging).
  const HandTarget& last_target() const noexcept { return last_target_; }
  // The plan's own clock: equal to the time without waiting, behind it while
  // the operator waited for the knob.
  double plan_time_s() const noexcept { return plan_time_s_; }
  // The plan has run to its end.
  bool finished() const noexcept { return plan_time_s_ >= plan_.duration_s(); }

 private:
  Hand hand_;
  ManeuverPlan plan_;
  ForceExpectation* expectation_;
  Pacing pacing_;
  HandTarget last_target_{};
  double plan_time_s_{0.0};
  double last_time_s_{0.0};
};

}  // namespace gearshift::sim
