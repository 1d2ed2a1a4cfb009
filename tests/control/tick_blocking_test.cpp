// No blocking call inside the tick with the envelope active. This
// executable interposes the C library's blocking entry points
// (blocking_call_counter.hpp: locks, condition, semaphore and futex waits,
// sleeps, yields, descriptor waits and I/O) and counts the calls made while
// a scope watches. A positive control shows the interposition sees a
// std::mutex lock. Skipped under ThreadSanitizer, whose own interceptors own
// these symbols.
#include <chrono>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

#include "blocking_call_counter.hpp"
#include "control/fake_device.hpp"
#include "gearshift/control/control_loop.hpp"
#include "gearshift/control/drivers.hpp"
#include "gearshift/device/fault_injector.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/render/gearbox_renderer.hpp"
#include "gearshift/session/simulation_session.hpp"

namespace gearshift {
namespace {

using testing_support::WatchBlockingCalls;

// The closed loop these tests watch: the firm grip shifting C635 under TDPA,
// ripple compensated from the plant's own map (no calibration run).
session::SimulationOptions firm_tdpa_options() {
  session::SimulationOptions options{};
  options.grip = "firm";
  options.stability = "tdpa";
  options.ripple_compensation = "model";
  return options;
}

TEST(TickBlocking, TheWatchSeesAMutexLockAndASleep) {
  if (!testing_support::kBlockingCallsWatched) {
    GTEST_SKIP() << "ThreadSanitizer intercepts these calls itself";
  }
  std::mutex mutex;
  long seen = 0;
  {
    const WatchBlockingCalls watch;
    mutex.lock();
    mutex.unlock();
    std::this_thread::sleep_for(std::chrono::microseconds(10));
    seen = watch.count();
  }
  EXPECT_GE(seen, 2);
}

TEST(TickBlocking, ClosedLoopCyclesWithTheEnvelopeFaultsResetsAndASwapMakeNoBlockingCall) {
  if (!testing_support::kBlockingCallsWatched) {
    GTEST_SKIP() << "ThreadSanitizer intercepts these calls itself";
  }
  const session::SimulationOptions options = firm_tdpa_options();
  const sim::LeverModel model = io::load_device_preset("thesis-akd");
  const gearbox::GearboxProfile profile = io::load_gearbox_profile("c635");
  const gearbox::GearboxProfile other = io::load_gearbox_profile("c514");
  session::SimulationRig rig(model, options, model.default_rate_hz, &profile);
  render::GearboxRenderer next(other);  // prepared off the tick
  ASSERT_EQ(rig.loop().enable(0.0), device::IoResult::Ok);
  control::TelemetrySample sample{};
  long calls = 0;
  {
    const WatchBlockingCalls watch;
    for (int k = 0; k < 6000; ++k) {
      if (k == 2000) {
        next.reset(rig.loop().counters().last_knob_position_m);  // off the tick in real use
        rig.loop().request_renderer_swap(&next);
      }
      if (k == 3000) {
        rig.fault_injector().inject(device::Injection::Timeout, 50);
      }
      if (k == 3200) {
        rig.loop().request_reset();
      }
      rig.cycle(k * rig.period_s());
      while (rig.telemetry().try_pop(sample)) {
      }
    }
    calls = watch.count();
  }
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(rig.loop().counters().swaps, 1U);
  EXPECT_EQ(rig.loop().fault(), control::FaultCause::None);  // reset after the timeout
  EXPECT_GT(rig.loop().counters().max_commanded_force_n, 10.0);
}

TEST(TickBlocking, AStallAStopAndADisableBetweenCyclesMakeNoBlockingCall) {
  if (!testing_support::kBlockingCallsWatched) {
    GTEST_SKIP() << "ThreadSanitizer intercepts these calls itself";
  }
  const session::SimulationOptions options = firm_tdpa_options();
  const sim::LeverModel model = io::load_device_preset("thesis-akd");
  const gearbox::GearboxProfile profile = io::load_gearbox_profile("c635");
  session::SimulationRig rig(model, options, model.default_rate_hz, &profile);
  // The fake clock's sleeps return at once: only the driver's own calls and
  // the loop's between-cycle trips are watched.
  testing_support::StallingClock clock(500, 200'000'000);
  class Physics final : public control::CycleHook {
   public:
    explicit Physics(session::SimulationRig& r) : rig_(r) {}
    void after_cycle(std::uint64_t cycle, double /*time_s*/) noexcept override {
      rig_.plant().advance(rig_.period_s());
      control::TelemetrySample sample{};
      while (rig_.telemetry().try_pop(sample)) {
      }
      stop_ = cycle == 800;
    }
    bool stop_requested() const noexcept override { return stop_; }

   private:
    session::SimulationRig& rig_;
    bool stop_{false};
  } hook(rig);
  control::WallClockDriver driver(rig.loop(), clock, &hook);
  ASSERT_EQ(rig.loop().enable(0.0), device::IoResult::Ok);
  long calls = 0;
  {
    const WatchBlockingCalls watch;
    driver.run(2000, nullptr);
    rig.loop().disable();
    calls = watch.count();
  }
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(rig.loop().fault(), control::FaultCause::ControlStall);
  EXPECT_EQ(driver.timing().stalls, 1U);
}

}  // namespace
}  // namespace gearshift
