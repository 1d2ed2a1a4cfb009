#include "gearshift/control/control_loop.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "control/fake_device.hpp"

namespace gearshift::control {
namespace {

using testing_support::FakeDevice;
using testing_support::ScriptedRenderer;

struct LoopFixture : ::testing::Test {
  FakeDevice device;
  ScriptedRenderer renderer;
  stability::NoStabilityFilter stability;
  estimation::BackwardDifference e1;
  estimation::BackwardDifference e2;
  TelemetryRing ring;

  ControlConfig config(double ramp_s = 0.1) const {
    ControlConfig c{};
    c.rate_hz = 1000.0;
    c.limits.max_knob_force_n = 150.0;
    c.limits.max_joint_torque_nm = {40.0, 40.0};
    c.limits.ramp_in_s = ramp_s;
    // Wherever the knob is, the soft start begins at enable (its wait for
    // neutral has tests of its own).
    c.limits.soft_start_radius_m = 10.0;
    return c;
  }
  ControlLoop make(const ControlConfig& c) {
    return ControlLoop(device, renderer, stability, {&e1, &e2}, c, &ring);
  }
  void set_angles(double t1, double t2) {
    device.reading.axes[0].angle_rad = t1;
    device.reading.axes[1].angle_rad = t2;
  }
  static bool is_zero(const device::TorqueCommand& c) {
    return c.joint_torque_nm[0] == 0.0 && c.joint_torque_nm[1] == 0.0;
  }
};

TEST_F(LoopFixture, CommandsAreDeadUntilEnabled) {
  ControlLoop loop = make(config());
  renderer.force = {20.0, 20.0};
  for (int i = 0; i < 10; ++i) {
    loop.tick(0.001 * i);
    EXPECT_TRUE(is_zero(device.last_write()));
  }
  EXPECT_EQ(renderer.calls, 0);
}

TEST_F(LoopFixture, ForcesRampInAfterEnableAndReachTheRenderedForce) {
  ControlLoop loop = make(config(0.1));
  renderer.force = {0.0, 30.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  double previous = -1.0;
  for (int i = 0; i <= 200; ++i) {
    loop.tick(0.001 * i);
    const double tau = std::abs(device.last_write().joint_torque_nm[1]);
    EXPECT_GE(tau, previous - 1e-12);
    previous = tau;
  }
  const double full =
      std::abs(loop.lever().joint_torque_from_knob_force({0.0, 0.0}, {0.0, 30.0}).y);
  EXPECT_NEAR(previous, full, 1e-9);
  EXPECT_NEAR(loop.counters().last_commanded_force_n.y, 30.0, 1e-9);
}

TEST_F(LoopFixture, WrittenTorqueIsJacobianTransposeOfRenderedForce) {
  ControlLoop loop = make(config(0.0));
  set_angles(0.07, -0.11);
  renderer.force = {-15.0, 42.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  loop.tick(0.0);
  const Vec2 expected = loop.lever().joint_torque_from_knob_force({0.07, -0.11}, {-15.0, 42.0});
  EXPECT_NEAR(device.last_write().joint_torque_nm[0], expected.x, 1e-12);
  EXPECT_NEAR(device.last_write().joint_torque_nm[1], expected.y, 1e-12);
  // The renderer saw the knob where the kinematics put it.
  const Vec2 knob = loop.lever().knob_coordinates({0.07, -0.11});
  EXPECT_NEAR(renderer.last_knob.position_m.x, knob.x, 1e-15);
  EXPECT_NEAR(renderer.last_knob.position_m.y, knob.y, 1e-15);
}

TEST_F(LoopFixture, GravityCompensationOpposesTheLeverWeight) {
  ControlConfig c = config(0.0);
  c.gravity = {true, 0.35, 0.10};
  ControlLoop loop = make(c);
  set_angles(0.1, 0.05);
  renderer.force = {};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  loop.tick(0.0);
  const Vec2 weight = loop.lever().gravity_joint_torque({0.1, 0.05}, 0.35, 0.10);
  EXPECT_NEAR(device.last_write().joint_torque_nm[0], -weight.x, 1e-12);
  EXPECT_NEAR(device.last_write().joint_torque_nm[1], -weight.y, 1e-12);
}

TEST_F(LoopFixture, VelocityEstimateReachesTheRendererInKnobCoordinates) {
  ControlLoop loop = make(config(0.0));
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  set_angles(0.0, 0.0);
  loop.tick(0.0);
  set_angles(0.001, 0.0);  // 1 rad/s on joint 1 over one 1 ms period
  loop.tick(0.001);
  const Vec2 v = loop.lever().knob_velocity({0.001, 0.0}, {1.0, 0.0});
  EXPECT_NEAR(renderer.last_knob.velocity_m_s.x, v.x, 1e-9);
  EXPECT_NEAR(renderer.last_knob.velocity_m_s.y, v.y, 1e-9);
}

TEST_F(LoopFixture, NonFiniteRenderedForceZeroesTorqueAtOnceAndLatches) {
  ControlLoop loop = make(config(0.0));
  renderer.force = {10.0, 10.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  for (int i = 0; i < 5; ++i) {
    loop.tick(0.001 * i);
  }
  ASSERT_FALSE(is_zero(device.last_write()));
  renderer.force = {std::numeric_limits<double>::quiet_NaN(), 10.0};
  loop.tick(0.005);
  EXPECT_TRUE(is_zero(device.last_write()));  // within the same cycle
  EXPECT_EQ(loop.fault(), FaultCause::NonFiniteCommand);
  // The renderer recovers, but the old command is never re-applied.
  renderer.force = {10.0, 10.0};
  for (int i = 6; i < 50; ++i) {
    loop.tick(0.001 * i);
    EXPECT_TRUE(is_zero(device.last_write()));
  }
  EXPECT_EQ(loop.fault(), FaultCause::NonFiniteCommand);
}

TEST_F(LoopFixture, DriveFaultZeroesTorqueAndNamesTheCause) {
  ControlLoop loop = make(config(0.0));
  renderer.force = {10.0, 10.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  loop.tick(0.0);
  device.reading.axes[1].status.fault = true;
  loop.tick(0.001);
  EXPECT_TRUE(is_zero(device.last_write()));
  EXPECT_EQ(loop.fault(), FaultCause::DriveFault);
  EXPECT_STREQ(to_string(loop.fault()), "drive_fault");
}

TEST_F(LoopFixture, CommunicationErrorLatchesAndWritesZero) {
  ControlLoop loop = make(config(0.0));
  renderer.force = {10.0, 10.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  loop.tick(0.0);
  device.read_result = device::IoResult::CommunicationError;
  loop.tick(0.001);
  EXPECT_TRUE(is_zero(device.last_write()));
  EXPECT_EQ(loop.fault(), FaultCause::DeviceReadFailed);
  EXPECT_EQ(loop.state(), LifecycleState::Fault);
}

TEST_F(LoopFixture, MissedReadingsWriteZeroAndFaultOnceTheSilenceOutlastsTheTimeout) {
  ControlConfig c = config(0.0);
  c.watchdog.communication_timeout_s = 0.0045;
  ControlLoop loop = make(c);
  renderer.force = {10.0, 10.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  loop.tick(0.0);
  ASSERT_FALSE(is_zero(device.last_write()));
  device.read_result = device::IoResult::Timeout;
  for (int i = 1; i <= 4; ++i) {
    loop.tick(0.001 * i);
    EXPECT_TRUE(is_zero(device.last_write())) << i;  // never the last command
    EXPECT_EQ(loop.fault(), FaultCause::None) << i;
  }
  loop.tick(0.005);
  EXPECT_EQ(loop.fault(), FaultCause::DeviceTimeout);
  EXPECT_TRUE(is_zero(device.last_write()));
  EXPECT_EQ(loop.counters().missed_readings, 5U);
}

TEST_F(LoopFixture, AMissedReadingInBetweenDoesNotFault) {
  ControlLoop loop = make(config(0.0));
  renderer.force = {10.0, 10.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  for (int i = 0; i < 100; ++i) {
    device.read_result = i % 3 == 0 ? device::IoResult::Timeout : device::IoResult::Ok;
    loop.tick(0.001 * i);
  }
  EXPECT_EQ(loop.fault(), FaultCause::None);
  EXPECT_EQ(loop.counters().missed_readings, 34U);
}

TEST_F(LoopFixture, ReadingsThatStopChangingAreStaleData) {
  ControlConfig c = config(0.0);
  c.watchdog.stale_readings = 5;
  ControlLoop loop = make(c);
  renderer.force = {10.0, 10.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  loop.tick(0.0);
  device.freeze_sequence = true;
  for (int i = 1; i < 5; ++i) {
    loop.tick(0.001 * i);
    EXPECT_TRUE(is_zero(device.last_write()));
    EXPECT_EQ(loop.fault(), FaultCause::None);
  }
  loop.tick(0.005);
  EXPECT_EQ(loop.fault(), FaultCause::StaleData);
}

TEST_F(LoopFixture, AJointAngleJumpBeyondAnyMotionIsAnEncoderSpike) {
  ControlLoop loop = make(config(0.0));
  renderer.force = {10.0, 10.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  loop.tick(0.0);
  set_angles(0.001, 0.0);  // 0.2 mm: motion
  loop.tick(0.001);
  EXPECT_EQ(loop.fault(), FaultCause::None);
  set_angles(0.001, 0.2);  // 40 mm in one cycle
  loop.tick(0.002);
  EXPECT_EQ(loop.fault(), FaultCause::EncoderSpike);
  EXPECT_TRUE(is_zero(device.last_write()));
}

TEST_F(LoopFixture, TorqueCommandsAreDeadUnlessActive) {
  ControlLoop loop = make(config(0.0));
  renderer.force = {20.0, 20.0};
  EXPECT_EQ(loop.state(), LifecycleState::Unconfigured);
  loop.tick(0.0);
  EXPECT_TRUE(is_zero(device.last_write()));
  ASSERT_TRUE(loop.configure());
  EXPECT_EQ(loop.state(), LifecycleState::Inactive);
  loop.tick(0.001);
  EXPECT_TRUE(is_zero(device.last_write()));
  ASSERT_EQ(loop.enable(0.002), device::IoResult::Ok);
  EXPECT_EQ(loop.state(), LifecycleState::Active);
  loop.tick(0.003);
  EXPECT_FALSE(is_zero(device.last_write()));
  loop.disable();
  EXPECT_EQ(loop.state(), LifecycleState::Inactive);
  loop.tick(0.004);
  EXPECT_TRUE(is_zero(device.last_write()));
  ASSERT_EQ(loop.enable(0.005), device::IoResult::Ok);
  loop.trip(FaultCause::ExternalFault);
  EXPECT_EQ(loop.state(), LifecycleState::Fault);
  loop.tick(0.006);
  EXPECT_TRUE(is_zero(device.last_write()));
  loop.disable();  // a fault stays latched through disable
  EXPECT_EQ(loop.state(), LifecycleState::Fault);
  EXPECT_EQ(loop.enable(0.007), device::IoResult::Rejected);
}

// The newest sample in the ring (draining it).
TelemetrySample last_logged(TelemetryRing& ring) {
  TelemetrySample sample{};
  TelemetrySample newest{};
  while (ring.try_pop(sample)) {
    newest = sample;
  }
  return newest;
}

TEST_F(LoopFixture, ATripBetweenCyclesEndsTheLogAndTheDumpWithTheZeroItWrote) {
  ControlLoop loop = make(config(0.0));
  renderer.force = {0.0, 20.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  for (int i = 0; i < 20; ++i) {
    loop.tick(0.001 * i);
  }
  const TelemetrySample before = last_logged(ring);
  ASSERT_GT(std::abs(before.commanded_force_n.y), 1.0);  // force was on
  loop.trip(FaultCause::StopRequested);
  EXPECT_TRUE(is_zero(device.last_write()));

  const TelemetrySample stop = last_logged(ring);
  EXPECT_EQ(stop.tick, before.tick + 1);
  EXPECT_DOUBLE_EQ(stop.time_s, before.time_s + 0.001);
  EXPECT_EQ(stop.commanded_force_n.x, 0.0);
  EXPECT_EQ(stop.commanded_force_n.y, 0.0);
  EXPECT_EQ(stop.joint_torque_nm[0], 0.0);
  EXPECT_EQ(stop.joint_torque_nm[1], 0.0);
  EXPECT_EQ(stop.fault, static_cast<std::uint8_t>(FaultCause::StopRequested));
  EXPECT_EQ(stop.knob_position_m.y, before.knob_position_m.y);
  EXPECT_EQ(loop.counters().ticks, 20U);  // the row is numbered, but it is no cycle

  const std::vector<TelemetrySample> history = loop.fault_history();
  ASSERT_EQ(history.size(), 21U);
  EXPECT_EQ(history.back().tick, stop.tick);
  EXPECT_EQ(history.back().joint_torque_nm[1], 0.0);
  EXPECT_EQ(history[history.size() - 2].tick, before.tick);

  // A second trip of a faulted loop writes zero again but adds no row.
  loop.trip(FaultCause::ExternalFault);
  EXPECT_EQ(loop.fault(), FaultCause::StopRequested);
  TelemetrySample none{};
  EXPECT_FALSE(ring.try_pop(none));
  EXPECT_EQ(loop.fault_history().size(), 21U);
}

TEST_F(LoopFixture, DisablingAnActiveLoopLogsTheZeroItWroteAndTheNextTickFollowsIt) {
  ControlLoop loop = make(config(0.0));
  renderer.force = {0.0, 20.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  for (int i = 0; i < 10; ++i) {
    loop.tick(0.001 * i);
  }
  loop.disable();
  const TelemetrySample stop = last_logged(ring);
  EXPECT_EQ(stop.tick, 10U);
  EXPECT_EQ(stop.joint_torque_nm[1], 0.0);
  EXPECT_EQ(stop.fault, 0U);
  loop.disable();  // already inactive: nothing to log
  TelemetrySample none{};
  EXPECT_FALSE(ring.try_pop(none));
  loop.tick(0.011);
  EXPECT_EQ(last_logged(ring).tick, 11U);  // tick numbers keep growing
}

TEST_F(LoopFixture, ADisableRequestTakenInATickIsRecordedByThatTicksOwnRow) {
  ControlLoop loop = make(config(0.0));
  renderer.force = {0.0, 20.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  for (int i = 0; i < 5; ++i) {
    loop.tick(0.001 * i);
  }
  loop.request_disable();
  loop.tick(0.005);
  std::vector<TelemetrySample> rows;
  TelemetrySample sample{};
  while (ring.try_pop(sample)) {
    rows.push_back(sample);
  }
  ASSERT_EQ(rows.size(), 6U);  // one per tick, no extra row
  EXPECT_EQ(rows.back().tick, 5U);
  EXPECT_EQ(rows.back().joint_torque_nm[1], 0.0);
  EXPECT_EQ(loop.state(), LifecycleState::Inactive);
}

TEST_F(LoopFixture, ATripBeforeAnyCycleWritesZeroAndLogsNothing) {
  ControlLoop loop = make(config(0.0));
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  loop.trip(FaultCause::StopRequested);
  EXPECT_TRUE(is_zero(device.last_write()));
  TelemetrySample none{};
  EXPECT_FALSE(ring.try_pop(none));
}

TEST_F(LoopFixture, EveryLatchIsCountedOnceSoAnotherThreadCanTellANewFault) {
  ControlLoop loop = make(config(0.0));
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  loop.tick(0.0);
  EXPECT_EQ(loop.faults_latched(), 0U);
  loop.trip(FaultCause::ExternalFault);
  loop.trip(FaultCause::ExternalFault);  // already latched
  EXPECT_EQ(loop.faults_latched(), 1U);
  loop.reset(0.001);
  loop.tick(0.002);
  loop.trip(FaultCause::ExternalFault);
  EXPECT_EQ(loop.faults_latched(), 2U);
}

TEST_F(LoopFixture, AnInvalidConfigurationStaysUnconfigured) {
  ControlConfig c = config(0.0);
  c.limits.max_joint_torque_nm = {40.0, std::numeric_limits<double>::quiet_NaN()};
  ControlLoop loop = make(c);
  EXPECT_FALSE(loop.configure());
  EXPECT_EQ(loop.enable(0.0), device::IoResult::Rejected);
  EXPECT_EQ(loop.state(), LifecycleState::Unconfigured);
  EXPECT_EQ(device.enable_calls, 0);
}

TEST_F(LoopFixture, RequestsAreTakenAtTheNextCycleBoundary) {
  ControlLoop loop = make(config(0.0));
  renderer.force = {0.0, 20.0};
  loop.request_enable();
  EXPECT_EQ(loop.state(), LifecycleState::Unconfigured);  // nothing happens off the tick
  loop.tick(0.0);
  EXPECT_EQ(loop.state(), LifecycleState::Active);
  EXPECT_FALSE(is_zero(device.last_write()));
  loop.request_trip(FaultCause::ExternalFault);
  loop.tick(0.001);
  EXPECT_EQ(loop.fault(), FaultCause::ExternalFault);
  EXPECT_TRUE(is_zero(device.last_write()));
  loop.request_reset();
  loop.tick(0.002);
  EXPECT_EQ(loop.state(), LifecycleState::Active);
  EXPECT_EQ(loop.fault(), FaultCause::None);
  loop.request_disable();
  loop.tick(0.003);
  EXPECT_EQ(loop.state(), LifecycleState::Inactive);
}

TEST_F(LoopFixture, PublishedLimitsAreTakenAtTheNextCycle) {
  ControlLoop loop = make(config(0.0));
  renderer.force = {0.0, 100.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  loop.tick(0.0);
  EXPECT_NEAR(loop.counters().last_commanded_force_n.y, 100.0, 1e-9);
  SafetyLimits lower = config(0.0).limits;
  lower.max_knob_force_n = 40.0;
  loop.publish_limits(lower);
  loop.tick(0.001);
  // The scripted renderer has no stiff part: its force gets the soft share.
  EXPECT_NEAR(loop.counters().last_commanded_force_n.y, (1.0 - lower.stiff_headroom) * 40.0, 1e-9);
}

TEST_F(LoopFixture, ARendererSwapBlendsTheForceOverTheBlendTimeAndRetiresTheOldRenderer) {
  ControlConfig c = config(0.0);
  c.swap_blend_s = 0.05;
  ControlLoop loop = make(c);
  ScriptedRenderer next;
  renderer.force = {0.0, 10.0};
  next.force = {0.0, 60.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  loop.tick(0.0);
  ASSERT_TRUE(loop.request_renderer_swap(&next));
  EXPECT_FALSE(loop.request_renderer_swap(&next));  // one at a time
  double previous = loop.counters().last_commanded_force_n.y;
  double largest_step = 0.0;
  for (int i = 1; i <= 80; ++i) {
    loop.tick(0.001 * i);
    const double force = loop.counters().last_commanded_force_n.y;
    largest_step = std::max(largest_step, std::abs(force - previous));
    previous = force;
  }
  EXPECT_NEAR(previous, 60.0, 1e-9);
  // A smoothstep over 50 cycles moves at most 1.5 / 50 of the difference per cycle.
  EXPECT_LE(largest_step, 1.5 * 50.0 / 50.0 + 1e-9);
  EXPECT_EQ(&loop.renderer(), &next);
  EXPECT_EQ(loop.take_retired_renderer(), &renderer);
  EXPECT_EQ(loop.take_retired_renderer(), nullptr);
  EXPECT_EQ(loop.counters().swaps, 1U);
}

// A stability "method" that adds a fixed force and remembers its resets.
class OffsetFilter final : public stability::StabilityFilter {
 public:
  explicit OffsetFilter(Vec2 offset_n) noexcept : offset_n_(offset_n) {}
  void reset(Vec2 knob_position_m) noexcept override {
    ++resets;
    reset_at_m = knob_position_m;
  }
  Vec2 apply(const stability::StabilityInput& input) noexcept override {
    return input.rendered_force_n + offset_n_;
  }
  const char* name() const noexcept override { return "offset"; }
  int resets{0};
  Vec2 reset_at_m{};

 private:
  Vec2 offset_n_;
};

TEST_F(LoopFixture, AStabilitySwapIsTakenAtTheNextCycleResetToTheKnobAndRetiresTheOldFilter) {
  ControlLoop loop = make(config(0.0));
  renderer.force = {0.0, 10.0};
  set_angles(0.01, -0.02);
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  loop.tick(0.0);
  const Vec2 knob = loop.counters().last_knob_position_m;
  EXPECT_NEAR(loop.counters().last_commanded_force_n.y, 10.0, 1e-9);
  OffsetFilter next({0.0, 5.0});
  OffsetFilter later({0.0, -5.0});
  ASSERT_TRUE(loop.request_stability_swap(&next));
  EXPECT_FALSE(loop.request_stability_swap(&later));  // one pending at a time
  EXPECT_EQ(next.resets, 0);                          // nothing happens between cycles
  loop.tick(0.001);
  EXPECT_EQ(next.resets, 1);
  EXPECT_EQ(next.reset_at_m.x, knob.x);
  EXPECT_EQ(next.reset_at_m.y, knob.y);
  EXPECT_EQ(&loop.stability(), &next);
  // The slew limit allows the 5 N step within one cycle at these limits.
  EXPECT_NEAR(loop.counters().last_commanded_force_n.y, 15.0, 1e-9);
  // Until the old filter is taken back, no further swap is accepted.
  EXPECT_FALSE(loop.request_stability_swap(&later));
  EXPECT_EQ(loop.take_retired_stability(), &stability);
  EXPECT_EQ(loop.take_retired_stability(), nullptr);
  ASSERT_TRUE(loop.request_stability_swap(&later));
  loop.tick(0.002);
  EXPECT_EQ(&loop.stability(), &later);
  EXPECT_EQ(loop.take_retired_stability(), &next);
}

TEST_F(LoopFixture, FaultHistoryHoldsTheCyclesUpToTheFaultAndStaysFrozen) {
  ControlLoop loop = make(config(0.0));
  renderer.force = {0.0, 10.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  EXPECT_TRUE(loop.fault_history().empty());  // nothing to dump without a fault
  const int before = static_cast<int>(kFaultHistoryCycles) + 100;
  for (int i = 0; i < before; ++i) {
    loop.tick(0.001 * i);
  }
  renderer.force = {std::numeric_limits<double>::quiet_NaN(), 0.0};
  loop.tick(0.001 * before);
  for (int i = 1; i < 50; ++i) {
    loop.tick(0.001 * (before + i));
  }
  const std::vector<TelemetrySample> history = loop.fault_history();
  ASSERT_EQ(history.size(), kFaultHistoryCycles);
  EXPECT_EQ(history.back().tick, static_cast<std::uint64_t>(before));
  EXPECT_EQ(history.back().fault, static_cast<std::uint8_t>(FaultCause::NonFiniteCommand));
  EXPECT_EQ(history.front().tick, static_cast<std::uint64_t>(before) - kFaultHistoryCycles + 1);
  for (std::size_t i = 1; i < history.size(); ++i) {
    EXPECT_EQ(history[i].tick, history[i - 1].tick + 1);
  }
  loop.reset(1.0);
  EXPECT_TRUE(loop.fault_history().empty());
}

TEST_F(LoopFixture, NonFiniteMeasuredStateLatches) {
  ControlLoop loop = make(config(0.0));
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  set_angles(std::numeric_limits<double>::infinity(), 0.0);
  loop.tick(0.0);
  EXPECT_TRUE(is_zero(device.last_write()));
  EXPECT_EQ(loop.fault(), FaultCause::NonFiniteState);
}

TEST_F(LoopFixture, EnableIsRefusedWhileAFaultIsLatched) {
  ControlLoop loop = make(config(0.0));
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  loop.trip(FaultCause::StopRequested);
  EXPECT_EQ(loop.enable(0.1), device::IoResult::Rejected);
  EXPECT_EQ(loop.fault(), FaultCause::StopRequested);
}

TEST_F(LoopFixture, ResetStartsFromTheMeasuredPositionAndRampsAgain) {
  ControlLoop loop = make(config(0.1));
  renderer.force = {0.0, 25.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  for (int i = 0; i < 200; ++i) {
    loop.tick(0.001 * i);
  }
  loop.trip(FaultCause::DriveFault);
  // The lever moved while the torque was off.
  set_angles(0.02, -0.03);
  loop.reset(1.0);
  EXPECT_EQ(loop.fault(), FaultCause::None);
  loop.tick(1.0);
  // First cycle after the reset: zero velocity (estimator re-primed at the
  // measured position, not the old one) and the ramp starts from zero.
  EXPECT_NEAR(norm(renderer.last_knob.velocity_m_s), 0.0, 1e-12);
  EXPECT_TRUE(is_zero(device.last_write()));
  loop.tick(1.05);
  const double half = std::abs(device.last_write().joint_torque_nm[1]);
  loop.tick(1.2);
  const double full = std::abs(device.last_write().joint_torque_nm[1]);
  EXPECT_GT(half, 0.0);
  EXPECT_LT(half, full);
}

TEST_F(LoopFixture, EveryTickLeavesOneTelemetrySampleAndFullRingCountsDrops) {
  ControlLoop loop = make(config(0.0));
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  const std::size_t total = TelemetryRing::capacity() + 25;
  for (std::size_t i = 0; i < total; ++i) {
    loop.tick(0.001 * static_cast<double>(i));
  }
  EXPECT_EQ(ring.size(), TelemetryRing::capacity());
  EXPECT_EQ(loop.counters().telemetry_dropped, 25U);
  TelemetrySample first{};
  ASSERT_TRUE(ring.try_pop(first));
  EXPECT_EQ(first.tick, 0U);
  TelemetrySample second{};
  ASSERT_TRUE(ring.try_pop(second));
  EXPECT_EQ(second.tick, 1U);
}

// One thread ticks; another uses every cross-thread call the header offers
// (swaps, limits, trips, resets, the fault history). Under ThreadSanitizer
// (make test-tsan) this is the race check; everywhere it checks that the
// requests take effect and every fault's history ends with its fault.
TEST(ControlLoopThreads, RequestsFromAnotherThreadNeverRaceTheTick) {
  FakeDevice device;
  ScriptedRenderer a;
  ScriptedRenderer b;
  a.force = {1.0, 2.0};
  b.force = {-1.0, 0.5};
  stability::NoStabilityFilter stability;
  estimation::BackwardDifference e1;
  estimation::BackwardDifference e2;
  TelemetryRing ring;
  ControlConfig config{};
  config.swap_blend_s = 0.005;
  config.limits.max_joint_torque_nm = {10.0, 10.0};
  config.limits.soft_start_radius_m = 10.0;
  ControlLoop loop(device, a, stability, {&e1, &e2}, config, &ring);
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  std::atomic<bool> done{false};
  std::atomic<bool> enough{false};  // the other thread has done what it came for
  std::thread control([&] {
    // Bounded, but long enough for the other thread on any scheduling.
    for (int k = 1; k < 5000000 && !enough.load(); ++k) {
      loop.tick(0.001 * k);
      TelemetrySample sample{};
      while (ring.try_pop(sample)) {
      }
    }
    done.store(true);
  });
  render::Renderer* spare = &b;
  long swaps = 0;
  long resets = 0;
  long bad_histories = 0;
  while (!done.load()) {
    loop.publish_limits(config.limits);
    if (spare != nullptr && loop.request_renderer_swap(spare)) {
      spare = nullptr;
      ++swaps;
    }
    if (render::Renderer* retired = loop.take_retired_renderer()) {
      spare = retired;
    }
    if ((swaps & 7) == 3 && loop.fault() == FaultCause::None) {
      loop.request_trip(FaultCause::ExternalFault);
    }
    if (loop.state() == LifecycleState::Fault) {
      const std::vector<TelemetrySample> history = loop.fault_history();
      if (!history.empty() && history.back().fault == 0) {
        ++bad_histories;  // a frozen history must end with its fault
      }
      loop.request_reset();
      ++resets;
      (void)loop.fault_history();  // empty until the tick takes the reset
    }
    if (swaps >= 20 && resets >= 3) {
      enough.store(true);
    }
    std::this_thread::yield();
  }
  control.join();
  EXPECT_GE(swaps, 20);
  EXPECT_GE(resets, 3);
  EXPECT_EQ(bad_histories, 0);
}

}  // namespace
}  // namespace gearshift::control
