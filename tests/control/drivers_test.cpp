#include "gearshift/control/drivers.hpp"

#include <algorithm>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "control/fake_device.hpp"

namespace gearshift::control {
namespace {

using testing_support::FakeDevice;
using testing_support::ScriptedRenderer;
using testing_support::StallingClock;

constexpr Nanoseconds kPeriodNs = 1'000'000;  // 1 kHz

struct DriverFixture : ::testing::Test {
  FakeDevice device;
  ScriptedRenderer renderer;
  stability::NoStabilityFilter stability;
  estimation::BackwardDifference e1;
  estimation::BackwardDifference e2;
  ControlLoop loop{device, renderer, stability, {&e1, &e2}, ControlConfig{}, nullptr};
};

// Records when each cycle started and can make one cycle take longer.
class RecordingHook final : public CycleHook {
 public:
  RecordingHook(FakeClock* clock, std::uint64_t slow_cycle, Nanoseconds slow_by)
      : clock_(clock), slow_cycle_(slow_cycle), slow_by_(slow_by) {
    starts.reserve(1000);
  }
  void after_cycle(std::uint64_t cycle, double time_s) noexcept override {
    starts.push_back(clock_ != nullptr ? clock_->now() : 0);
    times_s.push_back(time_s);
    if (clock_ != nullptr && cycle == slow_cycle_) {
      clock_->advance(slow_by_);  // this cycle's work overran
    }
  }
  std::vector<Nanoseconds> starts;
  std::vector<double> times_s;

 private:
  FakeClock* clock_;
  std::uint64_t slow_cycle_;
  Nanoseconds slow_by_;
};

TEST_F(DriverFixture, SimulatedTimeRunsExactCyclesAtExactTimes) {
  RecordingHook hook(nullptr, 0, 0);
  const RunStats stats = run_simulated_time(loop, 250, &hook, nullptr);
  EXPECT_EQ(stats.cycles, 250U);
  EXPECT_EQ(stats.overruns, 0U);
  EXPECT_DOUBLE_EQ(stats.sim_time_s, 0.25);
  ASSERT_EQ(hook.times_s.size(), 250U);
  // Cycle i at 1 kHz is the double nearest i ms, the one the decimal text
  // "0.009" reads back to: a log prints 0.009, not 0.009000000000000001
  // (what i * 0.001 gives; 0.001 is not exact).
  for (std::size_t i = 0; i < hook.times_s.size(); ++i) {
    const std::string digits = std::to_string(i);  // i < 1000: "0.009", "0.013", "0.249"
    EXPECT_EQ(hook.times_s[i], std::stod("0." + std::string(3 - digits.size(), '0') + digits));
  }
  EXPECT_EQ(hook.times_s[9], 0.009);
  EXPECT_EQ(loop.counters().ticks, 250U);
}

TEST_F(DriverFixture, WallClockKeepsAbsolutePeriodWithoutOverruns) {
  FakeClock clock(5'000'000'000);
  RecordingHook hook(&clock, 1000, 0);
  WallClockDriver driver(loop, clock, &hook);
  const RunStats stats = driver.run(100, nullptr);
  EXPECT_EQ(stats.cycles, 100U);
  EXPECT_EQ(stats.overruns, 0U);
  for (std::size_t i = 0; i < hook.starts.size(); ++i) {
    EXPECT_EQ(hook.starts[i], 5'000'000'000 + static_cast<Nanoseconds>(i) * kPeriodNs);
  }
}

TEST_F(DriverFixture, WallClockCountsInjectedOverrunAndSkipsAheadInsteadOfBursting) {
  FakeClock clock(0);
  // Cycle 10 takes 3.5 periods: deadlines 11, 12 and 13 have passed when it ends.
  RecordingHook hook(&clock, 10, 3 * kPeriodNs + kPeriodNs / 2);
  WallClockDriver driver(loop, clock, &hook);
  const RunStats stats = driver.run(30, nullptr);
  EXPECT_EQ(stats.cycles, 30U);
  EXPECT_EQ(stats.overruns, 1U);
  EXPECT_EQ(stats.missed_deadlines, 3U);
  ASSERT_EQ(hook.starts.size(), 30U);
  for (std::size_t i = 0; i <= 10; ++i) {
    EXPECT_EQ(hook.starts[i], static_cast<Nanoseconds>(i) * kPeriodNs);
  }
  // The next cycle starts on the first deadline still in the future (14), and
  // the period afterwards is unchanged: no back-to-back catch-up cycles.
  EXPECT_EQ(hook.starts[11], 14 * kPeriodNs);
  for (std::size_t i = 12; i < hook.starts.size(); ++i) {
    EXPECT_EQ(hook.starts[i] - hook.starts[i - 1], kPeriodNs);
  }
  // The tick's notion of time follows the deadlines, including the skip.
  EXPECT_DOUBLE_EQ(hook.times_s[11], 0.014);
}

TEST_F(DriverFixture, StopFlagEndsTheRunBeforeTheNextCycle) {
  std::atomic<bool> stop{false};
  class StopAfter final : public CycleHook {
   public:
    explicit StopAfter(std::atomic<bool>& flag) : flag_(flag) {}
    void after_cycle(std::uint64_t cycle, double /*time_s*/) noexcept override {
      if (cycle == 41) {
        flag_.store(true);
      }
    }

   private:
    std::atomic<bool>& flag_;
  } hook(stop);
  const RunStats stats = run_simulated_time(loop, 1000, &hook, &stop);
  EXPECT_TRUE(stats.stopped_early);
  EXPECT_EQ(stats.cycles, 42U);
}

TEST_F(DriverFixture, AFinishedHookEndsTheRunNormallyAfterItsCycle) {
  class FinishAfter final : public CycleHook {
   public:
    void after_cycle(std::uint64_t cycle, double /*time_s*/) noexcept override {
      done_ = cycle == 99;
    }
    bool finished() const noexcept override { return done_; }

   private:
    bool done_{false};
  } hook;
  const RunStats stats = run_simulated_time(loop, 1000, &hook, nullptr);
  EXPECT_FALSE(stats.stopped_early);
  EXPECT_EQ(stats.cycles, 100U);
}

// A clock that wakes late by a scripted amount and whose cycles take a
// scripted time: the timing figures must be exactly what it dictates.
class ScriptedClock final : public Clock {
 public:
  Nanoseconds now() noexcept override { return now_; }
  void sleep_until(Nanoseconds deadline) noexcept override {
    const Nanoseconds late = wake_late_ns(sleeps_++);
    now_ = std::max(now_, deadline + late);
  }
  void advance(Nanoseconds dt) noexcept { now_ += dt; }
  // Late wake-up after the n-th sleep (the wake of cycle n + 1).
  static Nanoseconds wake_late_ns(std::uint64_t n) noexcept {
    return static_cast<Nanoseconds>((n + 1) % 7) * 10'000;  // 0..60 us
  }

 private:
  Nanoseconds now_{0};
  std::uint64_t sleeps_{0};
};

TEST_F(DriverFixture, WallClockTimingFiguresAreExactlyWhatTheClockDictates) {
  constexpr Nanoseconds kWorkNs = 300'000;  // every cycle's work
  constexpr std::uint64_t kCycles = 200;
  ScriptedClock clock;
  class Work final : public CycleHook {
   public:
    explicit Work(ScriptedClock& c) : clock_(c) {}
    void after_cycle(std::uint64_t /*cycle*/, double /*time_s*/) noexcept override {
      clock_.advance(kWorkNs);
    }

   private:
    ScriptedClock& clock_;
  } hook(clock);
  WallClockDriver driver(loop, clock, &hook);
  const RunStats stats = driver.run(kCycles, nullptr);
  ASSERT_EQ(stats.cycles, kCycles);
  EXPECT_EQ(stats.overruns, 0U);

  // What the script implies, cycle by cycle.
  std::vector<Nanoseconds> latencies;
  std::vector<Nanoseconds> periods;
  Nanoseconds previous_late = 0;
  for (std::uint64_t cycle = 1; cycle < kCycles; ++cycle) {
    const Nanoseconds late = ScriptedClock::wake_late_ns(cycle - 1);
    latencies.push_back(late);
    periods.push_back(kPeriodNs + late - previous_late);
    previous_late = late;
  }
  const CycleTiming& timing = driver.timing();
  EXPECT_EQ(timing.wakeup_latency.count(), kCycles - 1);
  EXPECT_EQ(timing.wakeup_latency.max_ns(), *std::max_element(latencies.begin(), latencies.end()));
  EXPECT_EQ(timing.wakeup_latency.min_ns(), 0);
  double latency_sum = 0.0;
  for (const Nanoseconds l : latencies) {
    latency_sum += static_cast<double>(l);
  }
  EXPECT_DOUBLE_EQ(timing.wakeup_latency.mean_ns(),
                   latency_sum / static_cast<double>(latencies.size()));
  for (const Nanoseconds late_us : {0, 10, 20, 30, 40, 50, 60}) {
    const auto expected =
        static_cast<std::uint64_t>(std::count(latencies.begin(), latencies.end(), late_us * 1000));
    EXPECT_EQ(timing.wakeup_latency.bin(static_cast<std::size_t>(late_us)), expected) << late_us;
  }

  EXPECT_EQ(timing.tick_duration.count(), kCycles);
  EXPECT_EQ(timing.tick_duration.min_ns(), kWorkNs);
  EXPECT_EQ(timing.tick_duration.max_ns(), kWorkNs);

  EXPECT_EQ(timing.period.count(), kCycles - 1);
  EXPECT_EQ(timing.period.min_ns(), *std::min_element(periods.begin(), periods.end()));
  EXPECT_EQ(timing.period.max_ns(), *std::max_element(periods.begin(), periods.end()));

  // The run's summary carries the same figures in microseconds.
  EXPECT_DOUBLE_EQ(stats.timing.wakeup_latency.max_us, 60.0);
  EXPECT_DOUBLE_EQ(stats.timing.tick_duration.p50_us, 300.0);
  EXPECT_EQ(stats.timing.wakeup_latency.count, kCycles - 1);
}

TEST_F(DriverFixture, SimulatedTimeLeavesTheTimingFiguresEmpty) {
  const RunStats stats = run_simulated_time(loop, 50, nullptr, nullptr);
  EXPECT_EQ(stats.timing.wakeup_latency.count, 0U);
  EXPECT_EQ(stats.timing.tick_duration.count, 0U);
}

// A loop that is active and commands a force, so a trip is visible as the
// torque going to zero.
struct ActiveDriverFixture : ::testing::Test {
  FakeDevice device;
  ScriptedRenderer renderer;
  stability::NoStabilityFilter stability;
  estimation::BackwardDifference e1;
  estimation::BackwardDifference e2;
  ControlLoop loop{device, renderer, stability, {&e1, &e2}, config(), nullptr};

  static ControlConfig config() {
    ControlConfig c{};
    c.rate_hz = 1000.0;
    c.limits.max_joint_torque_nm = {40.0, 40.0};
    c.limits.ramp_in_s = 0.0;
    c.limits.soft_start_radius_m = 10.0;
    return c;
  }
  void SetUp() override {
    renderer.force = {0.0, 20.0};
    ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  }
  static bool is_zero(const device::TorqueCommand& c) {
    return c.joint_torque_nm[0] == 0.0 && c.joint_torque_nm[1] == 0.0;
  }
};

// Makes the cycles listed overrun (each takes 1.5 periods) and notes how
// many commands the device had received after every cycle.
class OverrunningHook final : public CycleHook {
 public:
  OverrunningHook(FakeClock& clock, const FakeDevice& device, std::vector<std::uint64_t> slow)
      : clock_(clock), device_(device), slow_(std::move(slow)) {
    writes_after_cycle.reserve(1000);
  }
  void after_cycle(std::uint64_t cycle, double /*time_s*/) noexcept override {
    if (std::find(slow_.begin(), slow_.end(), cycle) != slow_.end()) {
      clock_.advance(kPeriodNs + kPeriodNs / 2);
    }
    writes_after_cycle.push_back(device_.writes.size());
  }
  std::vector<std::size_t> writes_after_cycle;

 private:
  FakeClock& clock_;
  const FakeDevice& device_;
  std::vector<std::uint64_t> slow_;
};

std::vector<std::uint64_t> cycles_from(std::uint64_t first, int count) {
  std::vector<std::uint64_t> out;
  for (int i = 0; i < count; ++i) {
    out.push_back(first + static_cast<std::uint64_t>(i));
  }
  return out;
}

TEST_F(ActiveDriverFixture, ConsecutiveOverrunsUpToTheLimitTripOverrunBurstAndZeroTheTorque) {
  constexpr int kLimit = 5;
  FakeClock clock(0);
  OverrunningHook hook(clock, device, cycles_from(20, kLimit));
  WallClockDriver driver(loop, clock, &hook, DriverSettings{kLimit});
  const RunStats stats = driver.run(60, nullptr);

  EXPECT_EQ(stats.cycles, 60U);  // the driver keeps running after the trip
  EXPECT_EQ(stats.overruns, static_cast<std::uint64_t>(kLimit));
  EXPECT_EQ(driver.timing().longest_overrun_run, static_cast<std::uint64_t>(kLimit));
  EXPECT_EQ(loop.state(), LifecycleState::Fault);
  EXPECT_EQ(loop.fault(), FaultCause::OverrunBurst);

  // Force was commanded up to and including the last overrunning cycle ...
  const std::size_t tripped_after = hook.writes_after_cycle[20 + kLimit - 1];
  ASSERT_GT(tripped_after, 0U);
  EXPECT_FALSE(is_zero(device.writes[tripped_after - 1]));
  EXPECT_FALSE(is_zero(device.writes[hook.writes_after_cycle[19] - 1]));
  // ... and every command from the trip on is zero.
  ASSERT_GT(device.writes.size(), tripped_after);
  for (std::size_t i = tripped_after; i < device.writes.size(); ++i) {
    EXPECT_TRUE(is_zero(device.writes[i])) << i;
  }
}

TEST_F(ActiveDriverFixture, OneOverrunFewerThanTheLimitDoesNotTrip) {
  constexpr int kLimit = 5;
  FakeClock clock(0);
  // Two bursts of limit - 1, one on-time cycle between them.
  std::vector<std::uint64_t> slow = cycles_from(20, kLimit - 1);
  const std::vector<std::uint64_t> second = cycles_from(20 + kLimit, kLimit - 1);
  slow.insert(slow.end(), second.begin(), second.end());
  OverrunningHook hook(clock, device, slow);
  WallClockDriver driver(loop, clock, &hook, DriverSettings{kLimit});
  const RunStats stats = driver.run(60, nullptr);

  EXPECT_EQ(stats.overruns, static_cast<std::uint64_t>(2 * (kLimit - 1)));
  EXPECT_EQ(driver.timing().longest_overrun_run, static_cast<std::uint64_t>(kLimit - 1));
  EXPECT_EQ(loop.state(), LifecycleState::Active);
  EXPECT_EQ(loop.fault(), FaultCause::None);
  EXPECT_FALSE(is_zero(device.writes.back()));
}

TEST_F(ActiveDriverFixture, AZeroOverrunLimitNeverTrips) {
  FakeClock clock(0);
  OverrunningHook hook(clock, device, cycles_from(5, 30));
  WallClockDriver driver(loop, clock, &hook, DriverSettings{0});
  const RunStats stats = driver.run(50, nullptr);
  EXPECT_EQ(stats.overruns, 30U);
  EXPECT_EQ(loop.fault(), FaultCause::None);
  EXPECT_EQ(loop.state(), LifecycleState::Active);
}

// Notes how many commands the device had received after every cycle, and
// when the cycle started.
class WriteCountingHook final : public CycleHook {
 public:
  explicit WriteCountingHook(const FakeDevice& device) : device_(device) {
    writes_after_cycle.reserve(1000);
  }
  void after_cycle(std::uint64_t /*cycle*/, double /*time_s*/) noexcept override {
    writes_after_cycle.push_back(device_.writes.size());
  }
  std::vector<std::size_t> writes_after_cycle;

 private:
  const FakeDevice& device_;
};

TEST_F(ActiveDriverFixture, AThreadThatWakesHalfASecondLateTripsControlStallBeforeItsTick) {
  // The sleep after cycle 20 ends 0.5 s late: one overrun to the old driver.
  StallingClock clock(20, 500'000'000);
  WriteCountingHook hook(device);
  WallClockDriver driver(loop, clock, &hook);
  const RunStats stats = driver.run(60, nullptr);

  EXPECT_EQ(loop.fault(), FaultCause::ControlStall);
  EXPECT_EQ(driver.timing().stalls, 1U);
  EXPECT_EQ(driver.timing().longest_stall_ns, 500'000'000 + kPeriodNs);
  EXPECT_EQ(driver.timing().first_stall_detected_ns, 21 * kPeriodNs + 500'000'000);
  EXPECT_EQ(stats.cycles, 60U);  // the driver keeps running, writing zero
  // Cycle 20 commanded force; the first write after the stall is the trip's
  // zero, written before cycle 21's tick, and nothing else follows.
  const std::size_t before_stall = hook.writes_after_cycle[20];
  EXPECT_FALSE(is_zero(device.writes[before_stall - 1]));
  ASSERT_GT(device.writes.size(), before_stall + 1);
  for (std::size_t i = before_stall; i < device.writes.size(); ++i) {
    EXPECT_TRUE(is_zero(device.writes[i])) << i;
  }
}

TEST_F(ActiveDriverFixture, ACycleWhoseWorkStallsTripsControlStallRightAfterIt) {
  FakeClock clock(0);
  // Cycle 30's work takes 2 s (a page fault, a blocked call in a hook).
  class StallInCycle final : public CycleHook {
   public:
    StallInCycle(FakeClock& clock, const FakeDevice& device) : clock_(clock), device_(device) {}
    void after_cycle(std::uint64_t cycle, double /*time_s*/) noexcept override {
      if (cycle == 30) {
        clock_.advance(2'000'000'000);
      }
      writes_after_cycle.push_back(device_.writes.size());
    }
    std::vector<std::size_t> writes_after_cycle;

   private:
    FakeClock& clock_;
    const FakeDevice& device_;
  } hook(clock, device);
  WallClockDriver driver(loop, clock, &hook);
  driver.run(40, nullptr);

  EXPECT_EQ(loop.fault(), FaultCause::ControlStall);
  const std::size_t after_stall = hook.writes_after_cycle[30];
  ASSERT_GT(device.writes.size(), after_stall);
  EXPECT_TRUE(is_zero(device.writes[after_stall]));  // the trip, before cycle 31
  for (std::size_t i = after_stall; i < device.writes.size(); ++i) {
    EXPECT_TRUE(is_zero(device.writes[i])) << i;
  }
}

TEST_F(ActiveDriverFixture, AWakeUpLateByLessThanTheStallLimitIsAnOverrunNotAStall) {
  // 8 ms late: the command was held 9 ms, under the 10 ms limit.
  StallingClock clock(20, 8 * kPeriodNs);
  WriteCountingHook hook(device);
  WallClockDriver driver(loop, clock, &hook);
  driver.run(60, nullptr);
  EXPECT_EQ(loop.fault(), FaultCause::None);
  EXPECT_EQ(driver.timing().stalls, 0U);
  EXPECT_EQ(driver.timing().overruns, 1U);  // its cycle ended past the next deadline
  EXPECT_FALSE(is_zero(device.writes.back()));
}

TEST_F(ActiveDriverFixture, AZeroStallLimitNeverTrips) {
  StallingClock clock(20, 500'000'000);
  WriteCountingHook hook(device);
  DriverSettings settings{};
  settings.stall_limit_s = 0.0;
  WallClockDriver driver(loop, clock, &hook, settings);
  driver.run(60, nullptr);
  EXPECT_EQ(loop.fault(), FaultCause::None);
  EXPECT_FALSE(is_zero(device.writes.back()));
}

TEST_F(ActiveDriverFixture, AStopFromTheHookWritesZeroBeforeAnythingElseAndLatchesTheStop) {
  FakeClock clock(0);
  class StopSignalAfter final : public CycleHook {
   public:
    explicit StopSignalAfter(const FakeDevice& device) : device_(device) {}
    void after_cycle(std::uint64_t cycle, double /*time_s*/) noexcept override {
      signalled_ = cycle == 25;
      writes = device_.writes.size();
    }
    bool stop_requested() const noexcept override { return signalled_; }
    std::size_t writes{0};

   private:
    const FakeDevice& device_;
    bool signalled_{false};
  } hook(device);
  WallClockDriver driver(loop, clock, &hook);
  const RunStats stats = driver.run(1000, nullptr);
  EXPECT_TRUE(stats.stopped_early);
  EXPECT_EQ(stats.cycles, 26U);
  EXPECT_EQ(loop.fault(), FaultCause::StopRequested);
  EXPECT_EQ(stats.stopped_at_ns, 26 * kPeriodNs);    // at the wake-up that saw it
  ASSERT_EQ(device.writes.size(), hook.writes + 1);  // one write after the last cycle
  EXPECT_FALSE(is_zero(device.writes[hook.writes - 1]));
  EXPECT_TRUE(is_zero(device.writes.back()));
}

TEST_F(ActiveDriverFixture, AStopInSimulatedTimeLatchesTheStopWithZeroTorque) {
  std::atomic<bool> stop{false};
  class StopAfter final : public CycleHook {
   public:
    explicit StopAfter(std::atomic<bool>& flag) : flag_(flag) {}
    void after_cycle(std::uint64_t cycle, double /*time_s*/) noexcept override {
      if (cycle == 10) {
        flag_.store(true);
      }
    }

   private:
    std::atomic<bool>& flag_;
  } hook(stop);
  run_simulated_time(loop, 100, &hook, &stop);
  EXPECT_EQ(loop.fault(), FaultCause::StopRequested);
  EXPECT_TRUE(is_zero(device.writes.back()));
}

}  // namespace
}  // namespace gearshift::control
