// One fault injection per cause (docs/safety.md) on the simulated
// device, in closed loop with the simulated operator. In each: the command
// written in the cycle that detects the fault is zero torque, no later cycle
// writes anything else, the named cause is reported, and the fault dump
// exists and parses back with that cause and the faulting cycle last.
#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "gearshift/control/clock.hpp"
#include "gearshift/control/control_loop.hpp"
#include "gearshift/control/drivers.hpp"
#include "gearshift/control/fault.hpp"
#include "gearshift/control/stop_signal.hpp"
#include "gearshift/device/fault_injector.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/fault_dump.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/render/renderer.hpp"
#include "gearshift/session/simulation_session.hpp"

namespace gearshift::session {
namespace {

namespace fs = std::filesystem;
using control::FaultCause;

// Returns a fixed force: a NaN, or a runaway.
class FixedForceRenderer final : public render::Renderer {
 public:
  explicit FixedForceRenderer(Vec2 force) : force_(force) {}
  Vec2 render(const render::KnobState& /*knob*/) noexcept override { return force_; }
  const char* name() const noexcept override { return "fixed"; }

 private:
  Vec2 force_;
};

bool is_zero(const device::TorqueCommand& c) {
  return c.joint_torque_nm[0] == 0.0 && c.joint_torque_nm[1] == 0.0;
}

fs::path dump_path(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "gearshift-fault-injection";
  fs::create_directories(dir);
  return dir / (name + ".csv");
}

class FaultInjection : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = io::load_device_preset("thesis-akd");
    profile_ = io::load_gearbox_profile("c635");
    SimulationOptions options{};
    options.grip = "firm";
    options.stability = "tdpa";
    options.seed = 3;
    options.ripple_compensation = "model";
    rig_ = std::make_unique<SimulationRig>(model_, options, 1000.0, &profile_);
    ASSERT_EQ(rig_->loop().enable(0.0), device::IoResult::Ok);
    // Past the soft start, the operator shifting: forces are on.
    for (; cycle_ < kWarmupCycles; ++cycle_) {
      step();
    }
    ASSERT_EQ(rig_->loop().fault(), FaultCause::None);
    ASSERT_FALSE(is_zero(rig_->fault_injector().last_command()));
  }

  void step() {
    rig_->cycle(static_cast<double>(cycle_) * rig_->period_s());
    control::TelemetrySample sample{};
    while (rig_->telemetry().try_pop(sample)) {
    }
  }

  // Runs until the loop latches a fault (at most `within` cycles) and checks
  // everything listed at the top of this file.
  // `between_cycles`: the fault is tripped between two cycles (a stop
  // request): the dump's last row is then the zero torque the trip wrote,
  // numbered after the last cycle that ran (which commanded force).
  void expect_handled(FaultCause expected, int within,
                      const std::function<void()>& every_cycle = {}, bool between_cycles = false) {
    const device::FaultInjector& injector = rig_->fault_injector();
    int detected = -1;
    for (int k = 0; k < within; ++k, ++cycle_) {
      if (every_cycle) {
        every_cycle();
      }
      if (rig_->loop().fault() == FaultCause::None) {
        step();
      }
      if (rig_->loop().fault() != FaultCause::None) {
        detected = cycle_;
        // Zero in the detecting cycle (a silent or frozen bus has written
        // zero since its first missed reading already).
        EXPECT_TRUE(is_zero(injector.last_command()));
        break;
      }
    }
    ASSERT_GE(detected, 0) << "no fault within " << within << " cycles";
    EXPECT_EQ(rig_->loop().fault(), expected) << "got " << control::to_string(rig_->loop().fault());
    EXPECT_EQ(rig_->loop().state(), control::LifecycleState::Fault);
    // Never re-applied: every later cycle writes zero.
    const std::uint64_t writes = injector.writes();
    for (int k = 0; k < 50; ++k) {
      ++cycle_;
      step();
      EXPECT_TRUE(is_zero(injector.last_command()));
    }
    EXPECT_GT(injector.writes(), writes);
    // The dump, as the session writes it, parses back.
    const fs::path path = dump_path(control::to_string(expected));
    io::write_fault_dump(path.string(), rig_->loop().fault(), rig_->loop().fault_history(),
                         {{"device", "thesis-akd"}});
    ASSERT_TRUE(fs::exists(path));
    const io::FaultDump dump = io::read_fault_dump(path.string());
    EXPECT_EQ(dump.cause, expected);
    ASSERT_FALSE(dump.rows.empty());
    const std::size_t fault_column = dump.header.size() - 2;
    ASSERT_EQ(dump.header[fault_column], "fault");
    EXPECT_EQ(dump.rows.back()[fault_column], static_cast<double>(expected));
    EXPECT_EQ(dump.rows.back()[0], static_cast<double>(detected));  // the row of the fault
    const auto column = [&dump](const char* name) {
      return static_cast<std::size_t>(std::find(dump.header.begin(), dump.header.end(), name) -
                                      dump.header.begin());
    };
    const std::size_t torque_1 = column("joint_torque_1_nm");
    const std::size_t torque_2 = column("joint_torque_2_nm");
    ASSERT_LT(torque_2, dump.header.size());
    EXPECT_EQ(dump.rows.back()[torque_1], 0.0);  // the record proves the zero
    EXPECT_EQ(dump.rows.back()[torque_2], 0.0);
    if (between_cycles) {
      ASSERT_GE(dump.rows.size(), 2U);
      const std::vector<double>& last_cycle = dump.rows[dump.rows.size() - 2];
      EXPECT_EQ(last_cycle[0], static_cast<double>(detected - 1));
      EXPECT_TRUE(last_cycle[torque_1] != 0.0 || last_cycle[torque_2] != 0.0)
          << "the cycle before the stop commanded force";
    }
    EXPECT_EQ(dump.rows.front()[fault_column], 0.0);  // before it, no fault
    fs::remove(path);
  }

  static constexpr int kWarmupCycles = 1500;
  sim::LeverModel model_;
  gearbox::GearboxProfile profile_;
  std::unique_ptr<SimulationRig> rig_;
  int cycle_{0};
};

TEST_F(FaultInjection, NanFromTheRendererZeroesTorqueAndNamesNonFiniteCommand) {
  FixedForceRenderer nan_renderer({std::numeric_limits<double>::quiet_NaN(), 0.0});
  ASSERT_TRUE(rig_->loop().request_renderer_swap(&nan_renderer));
  expect_handled(FaultCause::NonFiniteCommand, 5);
}

TEST_F(FaultInjection, RunawayTorqueRequestZeroesTorqueAndNamesTorqueLimit) {
  FixedForceRenderer runaway({0.0, 50000.0});
  ASSERT_TRUE(rig_->loop().request_renderer_swap(&runaway));
  expect_handled(FaultCause::TorqueLimit, 60);  // within the 50 ms blend
}

TEST_F(FaultInjection, KnobFlungFasterThanTheSafeMaximumNamesVelocityLimit) {
  sim::SimulatedLever& plant = rig_->plant();
  const kinematics::JointAngles q{plant.truth().axes[0].angle_rad, plant.truth().axes[1].angle_rad};
  // 4 m/s along engagement, against the 3 m/s watchdog.
  plant.set_state(q, {0.0, 4.0 / model_.geometry.radius_m()});
  expect_handled(FaultCause::VelocityLimit, 20);
}

TEST_F(FaultInjection, SilentBusNamesDeviceTimeoutAfterTheTimeout) {
  rig_->fault_injector().inject(device::Injection::Timeout, 1000);
  expect_handled(FaultCause::DeviceTimeout, 20);
}

TEST_F(FaultInjection, EncoderSpikeNamesEncoderSpike) {
  rig_->fault_injector().inject(device::Injection::EncoderSpike, 1, 0.15);
  expect_handled(FaultCause::EncoderSpike, 3);
}

TEST_F(FaultInjection, FrozenReadingsNameStaleData) {
  rig_->fault_injector().inject(device::Injection::Stale, 1000);
  expect_handled(FaultCause::StaleData, 20);
}

TEST_F(FaultInjection, DriveFaultBitNamesDriveFault) {
  rig_->fault_injector().inject(device::Injection::DriveFault, 1000);
  expect_handled(FaultCause::DriveFault, 3);
}

TEST_F(FaultInjection, SigtermStopsWithZeroTorqueAndNamesStopRequested) {
  static std::atomic<bool> stop{false};
  stop.store(false);
  control::install_stop_signal_handlers(stop);
  int polled = 0;
  // As the drivers do: the flag is polled once per cycle, and the session
  // trips StopRequested when it is set.
  expect_handled(
      FaultCause::StopRequested, 20,
      [&] {
        if (polled++ == 2) {
          std::raise(SIGTERM);
        }
        if (stop.load()) {
          rig_->loop().trip(FaultCause::StopRequested);
        }
      },
      /*between_cycles=*/true);
  EXPECT_TRUE(stop.load());
  std::signal(SIGTERM, SIG_DFL);
  std::signal(SIGINT, SIG_DFL);
}

// The hook of a wall-clock run on a fake clock: the physics after each
// cycle, and from `slow_from` on every cycle takes three periods.
class SlowCyclesHook final : public control::CycleHook {
 public:
  SlowCyclesHook(SimulationRig& rig, control::FakeClock& clock, std::uint64_t slow_from)
      : rig_(rig), clock_(clock), slow_from_(slow_from) {}
  void after_cycle(std::uint64_t cycle, double /*time_s*/) noexcept override {
    rig_.plant().advance(rig_.period_s());
    control::TelemetrySample sample{};
    while (rig_.telemetry().try_pop(sample)) {
    }
    const auto period_ns = static_cast<control::Nanoseconds>(rig_.period_s() * 1e9);
    clock_.advance(cycle >= slow_from_ ? 3 * period_ns : period_ns / 10);
    if (rig_.loop().fault() != FaultCause::None && detected_after < 0) {
      detected_after = static_cast<std::int64_t>(cycle);
      zero_at_detection = is_zero(rig_.fault_injector().last_command());
    }
    if (cycle + 1 == slow_from_) {
      nonzero_before = !is_zero(rig_.fault_injector().last_command());
    }
  }
  std::int64_t detected_after{-1};
  bool zero_at_detection{false};
  bool nonzero_before{false};

 private:
  SimulationRig& rig_;
  control::FakeClock& clock_;
  std::uint64_t slow_from_;
};

TEST(FaultInjectionOnTheWallClock, OverrunBurstZeroesTorqueAndNamesOverrunBurst) {
  const sim::LeverModel model = io::load_device_preset("thesis-akd");
  const gearbox::GearboxProfile profile = io::load_gearbox_profile("c635");
  SimulationOptions options{};
  options.grip = "firm";
  options.stability = "tdpa";
  options.seed = 3;
  options.ripple_compensation = "model";
  SimulationRig rig(model, options, 1000.0, &profile);
  ASSERT_EQ(rig.loop().enable(0.0), device::IoResult::Ok);
  control::FakeClock clock(0);
  constexpr std::uint64_t kSlowFrom = 1500;  // past the soft start
  SlowCyclesHook hook(rig, clock, kSlowFrom);
  control::WallClockDriver driver(rig.loop(), clock, &hook, control::DriverSettings{5});
  const control::RunStats stats = driver.run(kSlowFrom + 50, nullptr);

  EXPECT_TRUE(hook.nonzero_before);
  EXPECT_EQ(rig.loop().fault(), FaultCause::OverrunBurst);
  // The driver trips after the fifth slow cycle (its hook has run by then),
  // writing zero at once: the next cycle's hook sees the fault and zero.
  EXPECT_EQ(hook.detected_after, static_cast<std::int64_t>(kSlowFrom + 5));
  EXPECT_TRUE(hook.zero_at_detection);
  EXPECT_TRUE(is_zero(rig.fault_injector().last_command()));
  EXPECT_GE(stats.overruns, 5U);
  const fs::path path = dump_path("overrun_burst");
  io::write_fault_dump(path.string(), rig.loop().fault(), rig.loop().fault_history());
  const io::FaultDump dump = io::read_fault_dump(path.string());
  EXPECT_EQ(dump.cause, FaultCause::OverrunBurst);
  EXPECT_FALSE(dump.rows.empty());
  fs::remove(path);
}

}  // namespace
}  // namespace gearshift::session
