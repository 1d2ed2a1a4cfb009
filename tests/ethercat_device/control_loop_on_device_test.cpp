// The control loop ticking on the EtherCAT device, tick by tick, against the
// simulated rig: a drive fault puts zero torque on both axes within one
// cycle and stays latched until the operator's reset.
#include <gtest/gtest.h>

#include "control/fake_device.hpp"
#include "ethercat_device/akd_bench.hpp"
#include "gearshift/control/control_loop.hpp"
#include "gearshift/estimation/velocity_estimator.hpp"
#include "gearshift/stability/stability_filter.hpp"

namespace gearshift::ethercat_device {
namespace {

using testing_support::AkdBench;

struct LoopOnDevice {
  LoopOnDevice() : loop(*bench.device, renderer, stability, {&e1, &e2}, config(), &ring) {
    renderer.force = {5.0, 20.0};
  }

  static control::ControlConfig config() {
    control::ControlConfig c{};
    c.rate_hz = 1000.0;
    c.limits.max_knob_force_n = 150.0;
    c.limits.max_joint_torque_nm = {35.0, 35.0};
    c.limits.ramp_in_s = 0.0;
    c.limits.soft_start_radius_m = 10.0;
    return c;
  }
  void tick() {
    loop.tick(time_s);
    time_s += 0.001;
    control::TelemetrySample sample;
    while (ring.try_pop(sample)) {
    }
  }
  bool torque_on_both() { return bench.wire_torque(0) != 0 && bench.wire_torque(1) != 0; }

  AkdBench bench;
  gearshift::testing_support::ScriptedRenderer renderer;
  stability::NoStabilityFilter stability;
  estimation::BackwardDifference e1;
  estimation::BackwardDifference e2;
  control::TelemetryRing ring;
  control::ControlLoop loop;
  double time_s{0.0};
};

TEST(ControlLoopOnEthercatDevice, ADriveFaultZeroesBothAxesWithinOneCycleAndLatchesUntilReset) {
  LoopOnDevice rig;
  ASSERT_EQ(rig.loop.enable(0.0), device::IoResult::Ok);
  // The loop waits through enabling at zero torque, then renders.
  int ticks = 0;
  while (!rig.torque_on_both() && ticks < 200) {
    rig.tick();
    ++ticks;
  }
  ASSERT_TRUE(rig.torque_on_both()) << "no torque after " << ticks << " ticks";
  EXPECT_GT(rig.loop.counters().enabling_cycles, 0U);
  ASSERT_EQ(rig.loop.state(), control::LifecycleState::Active);

  rig.bench.drive(1).raise_fault(501);
  // The tick whose reading shows the fault latches it and writes zero; the
  // frame of the next tick carries zero on both axes (the selection drive
  // is still enabled: only the loop's zero takes its torque away).
  int seen = 0;
  while (rig.loop.fault() == control::FaultCause::None && seen < 20) {
    rig.tick();
    ++seen;
  }
  ASSERT_EQ(rig.loop.fault(), control::FaultCause::DriveFault);
  rig.tick();
  EXPECT_EQ(rig.bench.wire_torque(0), 0);
  EXPECT_EQ(rig.bench.wire_torque(1), 0);
  EXPECT_EQ(rig.bench.device->status().drives[0].condition, cia402::AxisCondition::Enabled);

  // Latched: the cause goes away, the loop keeps zero and its fault.
  rig.bench.drive(1).clear_fault_cause();
  for (int k = 0; k < 300; ++k) {
    rig.tick();
    ASSERT_EQ(rig.bench.wire_torque(0), 0) << k;
    ASSERT_EQ(rig.bench.wire_torque(1), 0) << k;
    ASSERT_EQ(rig.loop.fault(), control::FaultCause::DriveFault) << k;
  }
  // The operator's reset: the drive's reset edge, enabling, torque again.
  rig.loop.reset(rig.time_s);
  ticks = 0;
  while (!rig.torque_on_both() && ticks < 400) {
    rig.tick();
    ++ticks;
  }
  EXPECT_TRUE(rig.torque_on_both());
  EXPECT_EQ(rig.loop.fault(), control::FaultCause::None);
  EXPECT_EQ(rig.loop.state(), control::LifecycleState::Active);
}

}  // namespace
}  // namespace gearshift::ethercat_device
