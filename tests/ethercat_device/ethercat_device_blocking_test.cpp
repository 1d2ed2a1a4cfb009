// The control tick on the EtherCAT device blocks nowhere: the production
// control stack (the C635 gearbox, TDPA, the safety envelope) ticks on an
// EthercatDevice whose peer is the simulated rig in the same process (an
// InProcessTransport, keep-alive off: the test's thread runs every cycle,
// the rig's plant and drives inside the transport's send) through
// enabling, rendering, a drive fault, the operator's reset and the
// re-enable, with the C library's blocking entry points counted
// (blocking_call_counter.hpp). A real bus's exchange makes its send and
// receive; the in-process transport makes none, so every call counted is
// one the tick should not make. Its own executable, with the allocation
// tests: it interposes those functions. Skipped under ThreadSanitizer.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>
#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "blocking_call_counter.hpp"
#include "ethercat_device/akd_bench.hpp"
#include "gearshift/ethercat/in_process_transport.hpp"
#include "gearshift/ethercat_device/ethercat_device.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/rig/rig_session.hpp"
#include "gearshift/session/simulation_session.hpp"

namespace gearshift::ethercat_device {
namespace {

using gearshift::testing_support::kBlockingCallsWatched;
using gearshift::testing_support::WatchBlockingCalls;

constexpr const char* kTsanSkip = "ThreadSanitizer intercepts these calls itself";

// Counts what `call` makes.
template <typename Call>
long calls_in(Call&& call) {
  const WatchBlockingCalls watch;
  call();
  return watch.count();
}

TEST(EthercatDeviceBlocking, TheWatchSeesEveryWayACycleCouldWait) {
  if (!kBlockingCallsWatched) {
    GTEST_SKIP() << kTsanSkip;
  }
  std::mutex mutex;
  EXPECT_GE(calls_in([&] { const std::lock_guard lock(mutex); }), 1) << "mutex lock";
  std::condition_variable condition;
  EXPECT_GE(calls_in([&] {
              std::unique_lock lock(mutex);
              condition.wait_for(lock, std::chrono::microseconds(1));
            }),
            2)
      << "the lock and the timed condition wait";
  EXPECT_GE(calls_in([] { std::this_thread::sleep_for(std::chrono::microseconds(1)); }), 1)
      << "sleep";
  EXPECT_GE(calls_in([] { std::this_thread::yield(); }), 1) << "yield";
  int word = 0;
  EXPECT_GE(
      calls_in([&] { syscall(SYS_futex, &word, FUTEX_WAIT_PRIVATE, 1, nullptr, nullptr, 0); }), 1)
      << "futex wait";
  std::atomic<int> flag{0};
  std::thread notifier([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    flag.store(1);
    flag.notify_all();
  });
  EXPECT_GE(calls_in([&] { flag.wait(0); }), 1) << "atomic wait";
  EXPECT_GE(calls_in([&] { notifier.join(); }), 1) << "thread join";
  // The device's own mutexes: status() takes one (it is not real-time).
  testing_support::AkdBench bench;
  EXPECT_GE(calls_in([&] { bench.device->status(); }), 1) << "EthercatDevice::status()";
}

TEST(EthercatDeviceBlocking,
     TicksThroughEnablingRenderingADriveFaultTheResetAndTheReEnableMakeNoBlockingCall) {
  if (!kBlockingCallsWatched) {
    GTEST_SKIP() << kTsanSkip;
  }
  // The rig as `gearshift rig` builds it: the firm grip shifts into first and
  // back (done by 1.5 s of the rig's clock), holds neutral, where the
  // engagement drive faults at 1.8 s for 0.1 s and the operator resets at
  // 2.1 s, then shifts into second (from 2.7 s).
  rig::RigOptions rig_options;
  rig_options.grip = "firm";
  rig_options.gearbox = "c635";
  rig_options.maneuver = {"sequence:N,1,N;hold:1.2;sequence:2,N"};
  rig_options.faults = {"drive-fault:engagement:501@1.8+0.1"};
  rig::RigSession rig(rig_options);
  ethercat::InProcessTransport transport(rig.rig());
  const sim::LeverModel& preset = testing_support::thesis_akd();
  const std::unique_ptr<EthercatDevice> device =
      open_ethercat_device(transport, "rig0", preset, testing_support::quick_settings(1000.0));
  const gearbox::GearboxProfile profile = io::load_gearbox_profile("c635");
  session::SimulationOptions control;
  control.stability = "tdpa";
  control.ripple_compensation = "model";
  session::ControlStack stack(*device, preset, control, 1000.0, &profile);
  control::ControlLoop& loop = stack.loop();
  ASSERT_TRUE(loop.configure());

  constexpr double kPeriodS = 0.001;
  constexpr int kTicks = 3300;
  std::uint64_t enabling_before_fault = 0;
  double force_before_fault_n = 0.0;
  int fault_tick = -1;
  int reset_tick = -1;
  bool ok_after_reset = false;
  double force_after_reset_n = 0.0;
  long calls = 0;
  const char* first = "none";
  {
    const WatchBlockingCalls watch;
    loop.enable(0.0);
    control::TelemetrySample sample{};
    for (int k = 0; k < kTicks; ++k) {
      loop.tick(k * kPeriodS);
      while (stack.telemetry().try_pop(sample)) {
      }
      const double force_n = std::abs(loop.last_sample().commanded_force_n.x) +
                             std::abs(loop.last_sample().commanded_force_n.y);
      if (fault_tick < 0) {
        if (loop.fault() == control::FaultCause::DriveFault) {
          fault_tick = k;
          enabling_before_fault = loop.counters().enabling_cycles;
        } else {
          force_before_fault_n = std::max(force_before_fault_n, force_n);
        }
      } else if (reset_tick < 0 && k == fault_tick + 300) {
        // The fault's cause is long gone on the rig: the operator resets.
        reset_tick = k;
        loop.request_reset();
      } else if (reset_tick >= 0 && loop.state() == control::LifecycleState::Active &&
                 loop.fault() == control::FaultCause::None) {
        ok_after_reset = true;
        force_after_reset_n = std::max(force_after_reset_n, force_n);
      }
    }
    calls = watch.count();
    first = watch.first();
  }
  EXPECT_EQ(calls, 0) << "the first: " << first;
  // The paths ran: the drives walked to Operation enabled while the loop
  // wrote zero, the gearbox was rendered, the fault latched and the reset
  // walked the drives through their fault reset and enabling again.
  EXPECT_GT(enabling_before_fault, 0U);
  EXPECT_GT(force_before_fault_n, 5.0);
  ASSERT_GT(fault_tick, 0) << "the drive fault never latched";
  ASSERT_GT(reset_tick, 0);
  EXPECT_TRUE(ok_after_reset);
  EXPECT_GT(loop.counters().enabling_cycles, enabling_before_fault);
  EXPECT_GT(force_after_reset_n, 5.0);
  EXPECT_EQ(loop.fault(), control::FaultCause::None);
  EXPECT_EQ(device->status().drives[1].condition, cia402::AxisCondition::Enabled);
}

}  // namespace
}  // namespace gearshift::ethercat_device
