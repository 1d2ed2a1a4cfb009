// Axis::step and DriveStateMachine::step run in the control tick and in the
// simulated drive's cycle: they allocate nothing, on any path (enabling,
// enabled, a fault and its reset, STO, quick stop, disable). Its own
// executable: it replaces the global allocation functions.
#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "gearshift/cia402/axis.hpp"
#include "gearshift/cia402/drive_state_machine.hpp"

namespace gearshift::cia402::alloc_test {

using testing_support::CountAllocations;

TEST(Cia402Allocation, CounterSeesAnAllocation) {
  const CountAllocations counter;
  void* const p = ::operator new(sizeof(int));
  ::operator delete(p);
  EXPECT_GE(counter.count(), 1);
}

TEST(Cia402Allocation, AxisAndDriveStepsAllocateNothingOnAnyPath) {
  DriveBehaviour behaviour;
  behaviour.transition_cycles = 1;
  DriveStateMachine drive(behaviour);
  Axis axis;
  long allocations = 0;
  int enabled_cycles = 0;
  int fault_cycles = 0;
  {
    const CountAllocations counter;
    const auto run = [&](int cycles) {
      for (int k = 0; k < cycles; ++k) {
        const std::uint16_t controlword = axis.step(drive.statusword(), drive.mode_display());
        drive.step(controlword, 10);
        enabled_cycles += axis.torque_allowed() ? 1 : 0;
        fault_cycles += axis.condition() == AxisCondition::Fault ? 1 : 0;
      }
    };
    axis.request_enable();
    run(30);
    drive.raise_fault(0x3210);
    run(10);
    drive.clear_fault_condition();
    axis.request_fault_reset();
    axis.request_enable();
    run(30);
    drive.set_safe_torque_off(true);
    run(5);
    drive.set_safe_torque_off(false);
    axis.request_enable();
    run(30);
    axis.request_quick_stop();
    run(10);
    axis.request_enable();
    run(30);
    axis.request_disable();
    run(10);
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0);
  // The paths ran: the axis was enabled and saw the fault.
  EXPECT_GT(enabled_cycles, 20);
  EXPECT_GT(fault_cycles, 0);
}

}  // namespace gearshift::cia402::alloc_test
