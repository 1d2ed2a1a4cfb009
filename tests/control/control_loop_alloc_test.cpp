// Counts heap allocations inside the control tick and the physics step.
// Replaces the global allocation functions for this executable only.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <new>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <unistd.h>

#include "allocation_counter.hpp"
#include "control/fake_device.hpp"
#include "gearshift/calibration/calibration.hpp"
#include "gearshift/calibration/ripple_identification.hpp"
#include "gearshift/control/control_loop.hpp"
#include "gearshift/control/drivers.hpp"
#include "gearshift/gearbox/curve.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/session/live_session.hpp"
#include "gearshift/session/simulation_session.hpp"

using gearshift::testing_support::CountAllocations;

namespace gearshift {
namespace {

TEST(TickAllocation, CounterSeesAnAllocation) {
  // Guards the test itself: the counter must notice a real allocation. An
  // explicit call of the allocation function, not a new-expression: the
  // compiler may omit the allocation of a new-expression whose result is not
  // needed ([expr.new]/14), and GCC 12 does for `delete new int` at -O1 (TSan).
  const CountAllocations counter;
  void* const p = ::operator new(sizeof(int));
  ::operator delete(p);
  EXPECT_GE(counter.count(), 1);
}

void run_rig_without_allocating(const std::string& device, const std::string& grip,
                                const std::string& stability = "none",
                                const std::string& estimator = "bd") {
  session::SimulationOptions options{};
  options.device = device;
  options.grip = grip;
  options.seed = 7;
  options.stability = stability;
  options.estimator = estimator;
  const sim::LeverModel model = io::load_device_preset(device);
  session::SimulationRig rig(model, options, model.default_rate_hz);
  ASSERT_EQ(rig.loop().enable(0.0), device::IoResult::Ok);
  control::TelemetrySample sample{};
  const double period = rig.period_s();
  long allocations = 0;
  {
    const CountAllocations counter;
    // The whole default maneuver: shifts, wall press (clamps, contact), sweep.
    for (int k = 0; k < 14000; ++k) {
      rig.cycle(k * period);
      while (rig.telemetry().try_pop(sample)) {
      }
    }
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0) << "allocations inside tick/advance on " << device;
  EXPECT_GT(rig.loop().counters().max_commanded_force_n, 1.0);  // it really rendered
}

TEST(TickAllocation, ACalibratedSessionAllocatesNothing) {
  // The calibration's corrections in the cycle: torque coefficients, the
  // measured weight, damping and friction, the calibration's ripple map.
  const sim::LeverModel model = io::load_device_preset("thesis-akd");
  calibration::Calibration cal;
  cal.device = model.name;
  cal.torque = calibration::TorqueResult{};
  cal.torque->coefficient = {calibration::Estimate{0.9, 0.0}, calibration::Estimate{1.1, 0.0}};
  cal.gravity = calibration::GravityResult{};
  cal.gravity->mass_times_com_kg_m = {0.036, 0.0};
  cal.friction = calibration::FrictionResult{};
  cal.ripple = calibration::RippleResult{};
  cal.ripple->map = calibration::ripple_map_from_model(model);
  session::SimulationOptions options{};
  options.device = model.name;
  options.grip = "firm";
  options.seed = 7;
  options.calibration = std::make_shared<const calibration::Calibration>(cal);
  session::SimulationRig rig(model, options, model.default_rate_hz);
  ASSERT_EQ(rig.loop().enable(0.0), device::IoResult::Ok);
  control::TelemetrySample sample{};
  long allocations = 0;
  {
    const CountAllocations counter;
    for (int k = 0; k < 6000; ++k) {
      rig.cycle(k * rig.period_s());
      while (rig.telemetry().try_pop(sample)) {
      }
    }
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(rig.loop().counters().max_commanded_force_n, 1.0);
}

TEST(TickAllocation, ClosedLoopCycleOnSecondSimulatorAllocatesNothing) {
  run_rig_without_allocating("thesis-akd", "relaxed");
}

TEST(TickAllocation, ClosedLoopCycleOnFirstSimulatorAllocatesNothing) {
  run_rig_without_allocating("thesis-dc", "fingertip");
}

// Every stability method and the FOAW estimators behind the anti-spike stage
// on both axes, through the same maneuver.
TEST(TickAllocation, EveryStabilityMethodAndEstimatorAllocatesNothing) {
  for (const char* method : {"fixed", "adaptive:free=2,g0=5", "tdpa", "mbpa", "mmbpa"}) {
    run_rig_without_allocating("thesis-akd", "firm", method, "bd");
  }
  run_rig_without_allocating("thesis-akd", "firm", "tdpa", "antispike+foaw-best:n=25");
  run_rig_without_allocating("thesis-akd", "firm", "mmbpa", "foaw-end:n=20");
  run_rig_without_allocating("thesis-akd", "firm", "tdpa", "foaw-anchored:n=25");
}

void run_gearbox_rig_without_allocating(const gearbox::GearboxProfile& profile) {
  session::SimulationOptions options{};
  options.device = "thesis-akd";
  options.grip = "co-contracted";
  options.gearbox = "c635";
  const sim::LeverModel model = io::load_device_preset(options.device);
  session::SimulationRig rig(model, options, model.default_rate_hz, &profile);
  ASSERT_NE(rig.gearbox_renderer(), nullptr);
  ASSERT_EQ(rig.loop().enable(0.0), device::IoResult::Ok);
  control::TelemetrySample sample{};
  long allocations = 0;
  {
    const CountAllocations counter;
    for (int k = 0; k < 5000; ++k) {  // the shift sequence through every gate
      rig.cycle(k * rig.period_s());
      while (rig.telemetry().try_pop(sample)) {
      }
    }
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(rig.gearbox_renderer()->state().transitions, 10U);  // it really shifted
}

TEST(TickAllocation, GearboxRenderingCycleAllocatesNothing) {
  run_gearbox_rig_without_allocating(io::load_gearbox_profile("c635"));
}

// The same with every gear's blocker ring released by impulse
// (gearbox::SyncRelease): its blocker line is found on the tick a gear comes
// under way.
TEST(TickAllocation, ImpulseTimedSynchronizerAllocatesNothing) {
  gearbox::GearboxProfile profile = io::load_gearbox_profile("c635");
  for (gearbox::GearProfile& gear : profile.gears) {
    gear.sync_impulse_n_s = 2.0;
  }
  run_gearbox_rig_without_allocating(profile);
}

// A format version 2 profile: every gear's curve across its gate (the
// springs' force at the plane at the lane's edge, nothing 3 mm in) and the
// neutral detents felt all along the lane's edge.
TEST(TickAllocation, CurvesAcrossTheGatesAndLaneWideDetentsAllocateNothing) {
  gearbox::GearboxProfile profile = io::load_gearbox_profile("c635");
  profile.grid.lane_detent = gearbox::LaneDetent::Lane;
  const double edge_m = profile.grid.neutral_lane_half_width_m;
  for (gearbox::GearProfile& gear : profile.gears) {
    const double at_plane_n = profile.selection.crossgate(profile.planes[gear.plane].selection_m);
    gear.across = gearbox::Curve({edge_m, edge_m + 0.003, gear.end_stop_m}, {at_plane_n, 0.0, 0.0},
                                 gearbox::Interpolation::Linear, "across");
  }
  ASSERT_EQ(profile.format_version(), 2);
  run_gearbox_rig_without_allocating(profile);
}

// A loop on the fake device with a scripted force, logging into a ring.
struct FakeLoop {
  testing_support::FakeDevice device;
  testing_support::ScriptedRenderer renderer;
  stability::NoStabilityFilter stability;
  estimation::BackwardDifference e1;
  estimation::BackwardDifference e2;
  control::TelemetryRing ring;
  control::ControlLoop loop{device, renderer, stability, {&e1, &e2}, config(), &ring};

  static control::ControlConfig config() {
    control::ControlConfig c{};
    c.limits.max_joint_torque_nm = {10.0, 10.0};
    return c;
  }
};

TEST(TickAllocation, FaultPathAllocatesNothing) {
  FakeLoop fake;
  control::ControlLoop& loop = fake.loop;
  testing_support::ScriptedRenderer& renderer = fake.renderer;
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  long allocations = 0;
  {
    const CountAllocations counter;
    for (int k = 0; k < 100; ++k) {
      renderer.force = k == 50 ? Vec2{std::numeric_limits<double>::quiet_NaN(), 0.0}
                               : Vec2{150.0, -150.0};  // clamped (torque), not a runaway
      loop.tick(0.001 * k);
    }
    allocations = counter.count();
  }
  EXPECT_EQ(loop.fault(), control::FaultCause::NonFiniteCommand);
  EXPECT_EQ(allocations, 0);
}

// The wall-clock driver's own work between ticks: a stall found on waking
// (the trip, its zero and the row that records it), the overrun skip, and a
// stop from the hook with its trip.
TEST(TickAllocation, AStallAndAStopOnTheWallClockAllocateNothing) {
  FakeLoop fake;
  fake.renderer.force = {0.0, 20.0};
  control::ControlLoop& loop = fake.loop;
  testing_support::StallingClock clock(50, 300'000'000);
  class StopAfter final : public control::CycleHook {
   public:
    void after_cycle(std::uint64_t cycle, double /*time_s*/) noexcept override {
      stop_ = cycle == 150;
    }
    bool stop_requested() const noexcept override { return stop_; }

   private:
    bool stop_{false};
  } hook;
  control::WallClockDriver driver(loop, clock, &hook);  // its histograms allocated here
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  long allocations = 0;
  control::RunStats stats{};
  {
    const CountAllocations counter;
    stats = driver.run(1000, nullptr);
    loop.disable();
    allocations = counter.count();
  }
  EXPECT_EQ(driver.timing().stalls, 1U);
  EXPECT_TRUE(stats.stopped_early);
  EXPECT_EQ(loop.fault(), control::FaultCause::ControlStall);
  EXPECT_EQ(allocations, 0);
}

}  // namespace
}  // namespace gearshift

// The live session behind `gearshift serve`, with its control thread and its
// pump running a shift: once the command is handed over, no thread of the
// session allocates (the tick, the physics with the live operator, the frame
// publishing and the trace pump).
namespace {
// c635 with TDPA on an ordinary thread. Sanitizer builds on a loaded 2-core
// runner miss deadline bursts on an ordinary thread: no overrun_burst or
// control_stall latch in these tests.
gearshift::session::LiveOptions live_options_for_allocation_tests() {
  gearshift::session::LiveOptions options;
  options.gearbox = "c635";
  options.stability = "tdpa";
  options.realtime = false;
  options.max_consecutive_overruns = 0;
  options.stall_limit_s = 0.0;
  return options;
}
}  // namespace

TEST(TickAllocation, LiveSessionRunningAShiftAllocatesNothingOnAnyThread) {
  gearshift::session::LiveSession live(live_options_for_allocation_tests());
  live.start();
  std::this_thread::sleep_for(std::chrono::milliseconds(400));  // soft start done
  ASSERT_TRUE(live.shift_to("3").ok);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // handed over
  long allocations = 0;
  {
    const CountAllocations counter;
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    allocations = counter.count();
  }
  const gearshift::session::LiveFrame frame = live.latest();
  live.stop();
  EXPECT_EQ(allocations, 0);
  ASSERT_NE(frame.gear, nullptr);  // it really shifted
  EXPECT_STREQ(frame.gear, "3");
}

// The same with a recording running (serve --log, the dashboard's Record
// button): the pump hands every sample to the recording's ring and its
// logger thread writes them, and still no thread of the session allocates
// once the recording has started.
TEST(TickAllocation, LiveSessionRecordingAShiftAllocatesNothingOnAnyThread) {
  const std::filesystem::path log_path =
      std::filesystem::path(::testing::TempDir()) /
      ("gearshift_alloc_recording_" + std::to_string(::getpid()) + ".csv");
  std::filesystem::remove(log_path);
  gearshift::session::LiveSession live(live_options_for_allocation_tests());
  ASSERT_TRUE(live.record_to(log_path.string()).ok);
  live.start();
  std::this_thread::sleep_for(std::chrono::milliseconds(400));  // soft start done
  ASSERT_TRUE(live.shift_to("3").ok);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // handed over
  long allocations = 0;
  std::uint64_t rows_before = 0;
  std::uint64_t rows_after = 0;
  {
    rows_before = live.recording().rows;  // before counting: the status copies a string
    const CountAllocations counter;
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    allocations = counter.count();
  }
  rows_after = live.recording().rows;
  live.stop();
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(rows_after, rows_before + 1000);  // it really recorded meanwhile
  const gearshift::session::RecordingStatus done = live.recording();
  EXPECT_FALSE(done.active);
  EXPECT_EQ(done.dropped, 0U);
  EXPECT_TRUE(done.error.empty()) << done.error;
  EXPECT_TRUE(std::filesystem::exists(log_path));
  std::filesystem::remove(log_path);
}
