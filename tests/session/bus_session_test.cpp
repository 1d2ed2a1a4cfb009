// Sessions on a bus device without root: the EtherCAT device
// (session::open_ethercat_bus_device) over an InProcessTransport whose peer
// is the simulated rig, as `gearshift rig` builds it. The rig then runs
// inside the transport's send, on whichever thread runs the bus cycle: the
// device's keep-alive thread before and after the control run, the control
// thread during it (the device hands the cycles over, one thread at a time;
// ThreadSanitizer checks that hand-over in its tree). The sessions run on
// the wall clock; they allow the stalls, silences and overrun bursts of a
// loaded 2-core machine without PREEMPT_RT (as tests/app/rig_session_test.cpp
// does), so that they judge the bus path, not the scheduler.
#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/ethercat/in_process_transport.hpp"
#include "gearshift/io/fault_dump.hpp"
#include "gearshift/rig/rig_session.hpp"
#include "gearshift/session/device_session.hpp"
#include "gearshift/session/ethercat_bus_device.hpp"
#include "gearshift/session/live_session.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "scratch_directory.hpp"
#include "session/live_polling.hpp"

namespace gearshift::session::bus_session_test {

using namespace std::chrono_literals;
using testing_support::eventually;
using testing_support::gear_of;

constexpr const char* kSequence = "sequence:N,1,2,3,4,5,6,N,R,N";

// The rig in this process, and the factory that opens the EtherCAT device
// on it. Both must outlive the session.
struct RigInProcess {
  explicit RigInProcess(const rig::RigOptions& options) : rig(options), transport(rig.rig()) {}
  BusDeviceFactory factory() {
    return [this](const sim::LeverModel& model, const BusDeviceSettings& settings) {
      return open_ethercat_bus_device("rig0", model, settings, &transport);
    };
  }
  rig::RigSession rig;
  ethercat::InProcessTransport transport;
};

rig::RigOptions firm_c635(std::vector<std::string> maneuver) {
  rig::RigOptions options;
  options.grip = "firm";
  options.gearbox = "c635";
  options.maneuver = std::move(maneuver);
  return options;
}

void expect_drives_disabled_and_preop(rig::SimulatedRig& rig) {
  for (std::size_t axis = 0; axis < rig::kRigAxes; ++axis) {
    EXPECT_EQ(rig.drive(axis).state(), cia402::State::SwitchOnDisabled) << axis;
    EXPECT_EQ(rig.drive_al_state(axis), ethercat::AlState::preop) << axis;
  }
}

TEST(DeviceSessionOnTheRig, EveryGearInOrderWithPeaksWithinFivePercentOfTheBuiltInDevice) {
#if defined(__SANITIZE_ADDRESS__)
  // 6 s of wall clock: it runs optimized and under ThreadSanitizer (the
  // hand-over between the device's threads is its point there); under
  // AddressSanitizer the same session runs over veth (RigSession).
  GTEST_SKIP() << "runs in the release and TSan trees; the ASan tree runs RigSession over veth";
#endif
  // The same session on the built-in device, in simulated time.
  SimulationOptions reference_options;
  reference_options.device = "thesis-akd";
  reference_options.gearbox = "c635";
  reference_options.grip = "firm";
  reference_options.maneuver = {kSequence};
  reference_options.rate_hz = 1000.0;
  reference_options.ripple_compensation = "off";
  const SimulationResult reference = run_simulation(reference_options);

  RigInProcess rig(firm_c635({kSequence}));
  DeviceSessionOptions options;
  options.device = "ethercat:rig0";
  options.gearbox = "c635";
  options.rate_hz = 1000.0;
  options.duration_s = 6.0;
  options.stall_limit_s = 0.1;
  options.max_consecutive_overruns = 50;
  options.communication_timeout_s = 0.1;
  options.open_device = rig.factory();
  const DeviceSessionResult got = run_device_session(options);

  EXPECT_EQ(got.fault, "none") << got.fault_detail;
  const std::vector<std::string> gears{"1", "2", "3", "4", "5", "6", "R"};
  EXPECT_EQ(reference.gears_reached, gears);
  EXPECT_EQ(got.gears_reached, gears);
  EXPECT_EQ(got.violations.total(), 0U)
      << "missed readings " << got.missed_readings << ", overruns " << got.overruns;
  ASSERT_EQ(got.peak_engagement_force_n.size(), reference.peak_engagement_force_n.size());
  for (std::size_t g = 0; g < got.peak_engagement_force_n.size(); ++g) {
    const GearPeak& built_in = reference.peak_engagement_force_n[g];
    const GearPeak& on_bus = got.peak_engagement_force_n[g];
    ASSERT_EQ(on_bus.gear, built_in.gear);
    EXPECT_NEAR(on_bus.peak_engagement_force_n, built_in.peak_engagement_force_n,
                0.05 * built_in.peak_engagement_force_n)
        << "gear " << built_in.gear;
  }
  // The bus figures, and the stop: the drives in Switch on disabled, the
  // bus in PREOP, as the summary and the rig itself say.
  EXPECT_GT(got.bus.cycles, 5000U);
  EXPECT_EQ(got.bus.wkc_mismatches, 0U);
  ASSERT_EQ(got.bus_after_shutdown.drives.size(), 2U);
  for (const DriveReport& drive : got.bus_after_shutdown.drives) {
    EXPECT_EQ(drive.state, "switch_on_disabled") << drive.axis;
  }
  expect_drives_disabled_and_preop(rig.rig.rig());
}

TEST(DeviceSession, ABadMethodOrEstimatorIsItsOneLineBeforeTheBusIsOpened) {
  const std::pair<std::string, std::string> cases[] = {
      {"--method", "bogus"}, {"--selection-method", "bogus"}, {"--estimator", "bogus"}};
  for (const auto& [option, value] : cases) {
    DeviceSessionOptions options;
    options.device = "ethercat:rig0";
    options.gearbox = "c635";
    (option == "--method"             ? options.stability
     : option == "--selection-method" ? options.selection_stability
                                      : options.estimator) = value;
    bool opened = false;
    options.open_device = [&](const sim::LeverModel&,
                              const BusDeviceSettings&) -> std::unique_ptr<BusDevice> {
      opened = true;
      throw std::runtime_error("the bus was opened");
    };
    try {
      run_device_session(options);
      ADD_FAILURE() << option << " " << value << " was accepted";
    } catch (const InputError& error) {
      EXPECT_EQ(error.where(), option) << error.what();
    } catch (const std::exception& error) {
      ADD_FAILURE() << option << ": " << error.what();
    }
    EXPECT_FALSE(opened) << option;
  }
}

TEST(LiveSessionOnTheRig, TheRigsHandShiftsADriveFaultLatchesUntilResetAndStopDisablesTheDrives) {
  const gearshift::testing_support::ScratchDirectory scratch("gearshift_live_bus");
  // The rig's hand shifts into first, holds it, and back to neutral.
  RigInProcess rig(firm_c635({"hold:0.2;sequence:N,1;hold:0.5;sequence:N"}));
  LiveOptions options;
  options.open_device = rig.factory();
  options.gearbox = "c635";
  options.stability = "tdpa";
  options.rate_hz = 1000.0;
  options.realtime = false;
  options.max_consecutive_overruns = 0;
  options.stall_limit_s = 0.0;
  options.communication_timeout_s = 0.1;
  options.fault_dump_path = (scratch.path() / "dump.csv").string();
  LiveSession session(options);
  const LiveInfo info = session.info();
  EXPECT_FALSE(info.simulated);
  EXPECT_EQ(info.device, "ethercat:rig0");
  session.start();
  ASSERT_TRUE(eventually([&] { return std::string(session.latest().lifecycle) == "active"; }));

  // No simulated hand on a bus device: the dashboard's pointer and shifts
  // are refused as conflicts (409), a gear that does not exist as invalid.
  const CommandResult pointer = session.set_pointer(Vec2{0.0, 0.02});
  EXPECT_FALSE(pointer.ok);
  EXPECT_TRUE(pointer.conflict) << pointer.error;
  EXPECT_TRUE(session.set_pointer(std::nullopt).conflict);
  const CommandResult shift = session.shift_to("1");
  EXPECT_FALSE(shift.ok);
  EXPECT_TRUE(shift.conflict) << shift.error;
  EXPECT_FALSE(session.shift_to("9").conflict);

  // The rig's hand moves the knob into first and back, through the bus.
  ASSERT_TRUE(eventually([&] { return gear_of(session.latest()) == "1"; }))
      << "fault " << session.latest().fault;
  ASSERT_TRUE(eventually([&] {
    const LiveFrame frame = session.latest();
    return gear_of(frame) == "N" && frame.ramp_scale >= 1.0;
  }));
  EXPECT_STREQ(session.latest().fault, "none");

  // A drive fault on the rig, armed from this thread, for 0.1 s.
  ASSERT_TRUE(rig.rig.rig().arm_fault(rig::parse_rig_fault("drive-fault:engagement:501@0+0.1")));
  ASSERT_TRUE(eventually([&] { return std::string(session.latest().fault) == "drive_fault"; }));
  // Latched with zero force long after the rig's cause has gone.
  std::this_thread::sleep_for(400ms);
  LiveFrame frame = session.latest();
  EXPECT_STREQ(frame.fault, "drive_fault");
  EXPECT_STREQ(frame.lifecycle, "fault");
  EXPECT_EQ(frame.commanded_force_n.x, 0.0);
  EXPECT_EQ(frame.commanded_force_n.y, 0.0);
  // The dump names the AKD's fault, read from the drive over the bus while
  // the control thread runs the cycles.
  ASSERT_TRUE(eventually([&] { return !session.fault_dumps().empty(); }));
  const io::FaultDump dump = io::read_fault_dump(session.fault_dumps()[0].path);
  EXPECT_EQ(dump.cause, control::FaultCause::DriveFault);
  std::string detail;
  for (const auto& [key, value] : dump.metadata) {
    if (key == "fault_detail") {
      detail = value;
    }
  }
  EXPECT_NE(detail.find("engagement drive: AKD fault 501 Bus over voltage"), std::string::npos)
      << detail;

  // The operator's reset: the drive's reset edge, enabling, forces again.
  ASSERT_TRUE(session.reset().ok);
  ASSERT_TRUE(eventually([&] {
    frame = session.latest();
    return std::string(frame.lifecycle) == "active" && frame.ramp_scale >= 1.0;
  }));
  EXPECT_STREQ(frame.fault, "none");

  session.stop();
  expect_drives_disabled_and_preop(rig.rig.rig());
  EXPECT_EQ(session.fault_dumps().size(), 1U) << "the closing stop leaves no dump";
}

}  // namespace gearshift::session::bus_session_test
