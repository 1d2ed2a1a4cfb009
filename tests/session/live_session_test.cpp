// The live session behind `gearshift serve`: it runs on the wall clock until
// stopped and takes commands from other threads while it runs.
#include "gearshift/session/live_session.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/io/fault_dump.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "session/live_polling.hpp"

namespace gearshift::session {
namespace {

using namespace std::chrono_literals;
using testing_support::eventually;
using testing_support::gear_of;

LiveOptions test_options() {
  LiveOptions options;
  options.gearbox = "c635";
  options.stability = "tdpa";
  options.realtime = false;  // an ordinary thread: tests run unprivileged
  // Sanitizer builds on a loaded 2-core runner miss deadline bursts on an
  // ordinary thread: no overrun_burst latch in these tests.
  options.max_consecutive_overruns = 0;
  options.stall_limit_s = 0.0;
  options.test_hooks = true;
  return options;
}

TEST(LiveSession, StartsActiveInNeutralAndShiftsIntoTheRequestedGear) {
  LiveSession session(test_options());
  session.start();
  ASSERT_TRUE(eventually([&] { return std::string(session.latest().lifecycle) == "active"; }));
  EXPECT_EQ(gear_of(session.latest()), "N");
  const Vec2 before = session.latest().knob_position_m;
  ASSERT_TRUE(session.shift_to("3").ok);
  ASSERT_TRUE(eventually([&] { return gear_of(session.latest()) == "3"; }))
      << "still in " << gear_of(session.latest()) << ", fault " << session.latest().fault;
  const LiveFrame frame = session.latest();
  EXPECT_STREQ(frame.fault, "none");
  EXPECT_EQ(frame.operator_mode, OperatorMode::Maneuver);
  EXPECT_GT(std::abs(frame.knob_position_m.y - before.y), 0.03);
  EXPECT_GT(frame.tick, 0U);
  session.stop();
  EXPECT_GT(session.ticks(), 0U);
  EXPECT_GT(session.timing_summary().tick_duration.count, 0U);
}

TEST(LiveSession, TracesGrowWithTheRunAndAnswerOnlyWhatIsNewer) {
  LiveSession session(test_options());
  session.start();
  ASSERT_TRUE(eventually([&] { return session.trace_since(0, 10000).size() > 20; }));
  const std::vector<TracePoint> all = session.trace_since(0, 10000);
  for (std::size_t i = 1; i < all.size(); ++i) {
    ASSERT_GT(all[i].tick, all[i - 1].tick);
  }
  const std::uint64_t last = all.back().tick;
  EXPECT_TRUE(session.trace_since(last, 10000).empty() ||
              session.trace_since(last, 10000).front().tick > last);
  EXPECT_EQ(session.trace_since(0, 3).size(), 3U);
  EXPECT_EQ(session.trace_since(0, 3).back().tick >= all.back().tick, true);
}

TEST(LiveSession, GearboxChangeIsTakenAndItsGearsAreTheOnesReported) {
  LiveSession session(test_options());
  session.start();
  ASSERT_TRUE(eventually([&] { return std::string(session.latest().lifecycle) == "active"; }));
  EXPECT_EQ(session.gearbox()->name, io::load_gearbox_profile("c635").name);
  ASSERT_TRUE(session.set_gearbox("c514").ok);
  ASSERT_TRUE(eventually([&] { return session.latest().gearbox_generation == 1; }));
  const std::string c514 = io::load_gearbox_profile("c514").name;
  EXPECT_EQ(session.gearbox()->name, c514);
  EXPECT_FALSE(session.shift_to("6").ok) << "c514 has no sixth gear";
  ASSERT_TRUE(session.shift_to("5").ok);
  ASSERT_TRUE(eventually([&] { return gear_of(session.latest()) == "5"; }))
      << "still in " << gear_of(session.latest()) << ", fault " << session.latest().fault;
  const CommandResult bad = session.set_gearbox("no-such-gearbox");
  EXPECT_FALSE(bad.ok);
  EXPECT_FALSE(bad.conflict);
  EXPECT_FALSE(bad.error.empty());
  EXPECT_EQ(session.gearbox()->name, c514);
}

TEST(LiveSession, InjectedFaultLatchesItsCauseWithZeroForceAndResetRecovers) {
  LiveSession session(test_options());
  session.start();
  ASSERT_TRUE(eventually([&] { return session.latest().ramp_scale >= 1.0; }));
  ASSERT_TRUE(session.inject_fault(control::FaultCause::DriveFault).ok);
  ASSERT_TRUE(eventually([&] { return std::string(session.latest().fault) == "drive_fault"; }));
  ASSERT_TRUE(eventually([&] {
    const LiveFrame frame = session.latest();
    return frame.commanded_force_n.x == 0.0 && frame.commanded_force_n.y == 0.0;
  }));
  EXPECT_STREQ(session.latest().lifecycle, "fault");
  EXPECT_TRUE(session.shift_to("1").conflict) << "no shifting while a fault is latched";
  ASSERT_TRUE(session.reset().ok);
  ASSERT_TRUE(eventually([&] { return std::string(session.latest().lifecycle) == "active"; }));
  EXPECT_STREQ(session.latest().fault, "none");
  EXPECT_TRUE(session.reset().conflict) << "nothing to reset";
}

TEST(LiveSession, EveryFaultLeavesADumpTheSecondNumberedAndTheClosingStopNone) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) /
                                    ("gearshift_live_dumps_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  LiveOptions options = test_options();
  options.fault_dump_path = (dir / "faults.csv").string();
  LiveSession session(options);
  session.start();
  ASSERT_TRUE(eventually([&] { return session.latest().ramp_scale >= 1.0; }));

  ASSERT_TRUE(session.inject_fault(control::FaultCause::DriveFault).ok);
  ASSERT_TRUE(eventually([&] { return session.fault_dumps().size() == 1; }));
  ASSERT_TRUE(session.reset().ok);
  ASSERT_TRUE(eventually([&] { return std::string(session.latest().lifecycle) == "active"; }));
  ASSERT_TRUE(session.inject_fault(control::FaultCause::ExternalFault).ok);
  ASSERT_TRUE(eventually([&] { return session.fault_dumps().size() == 2; }));
  session.stop();

  const std::vector<FaultDumpRecord> dumps = session.fault_dumps();
  ASSERT_EQ(dumps.size(), 2U) << "the stop that ends the session leaves no dump";
  EXPECT_EQ(dumps[0].path, (dir / "faults.csv").string());
  EXPECT_EQ(dumps[1].path, (dir / "faults-2.csv").string());
  const control::FaultCause expected[] = {control::FaultCause::DriveFault,
                                          control::FaultCause::ExternalFault};
  for (std::size_t i = 0; i < dumps.size(); ++i) {
    EXPECT_TRUE(dumps[i].error.empty()) << dumps[i].error;
    EXPECT_EQ(dumps[i].cause, expected[i]);
    const io::FaultDump dump = io::read_fault_dump(dumps[i].path);
    EXPECT_EQ(dump.cause, expected[i]);
    ASSERT_FALSE(dump.rows.empty());
    // The faulting cycle wrote zero and is the dump's last row.
    const auto torque = std::find(dump.header.begin(), dump.header.end(), "joint_torque_2_nm");
    ASSERT_NE(torque, dump.header.end());
    EXPECT_EQ(dump.rows.back()[static_cast<std::size_t>(torque - dump.header.begin())], 0.0);
    EXPECT_NE(std::find(dump.metadata.begin(), dump.metadata.end(),
                        io::DumpMetadata::value_type{"gearbox", "C635"}),
              dump.metadata.end());
  }
  std::filesystem::remove_all(dir);
}

// The Record button's recordings: one at a time, each a new file of the
// record directory that never replaces one, complete when stopped, with
// every cycle the loop ran between its first and last tick.
TEST(LiveSession, RecordingsAreNewFilesOfTheRecordDirectoryOneAtATimeAndCompleteWhenStopped) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) /
                                    ("gearshift_live_records_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  LiveOptions options = test_options();
  options.record_dir = dir.string();
  LiveSession session(options);
  EXPECT_TRUE(session.start_recording().conflict) << "refused before the session runs";
  session.start();
  ASSERT_TRUE(eventually([&] { return session.latest().ramp_scale >= 1.0; }));
  EXPECT_TRUE(session.stop_recording().conflict) << "none runs yet";

  std::vector<std::string> files;
  for (int i = 0; i < 2; ++i) {
    const CommandResult started = session.start_recording();
    ASSERT_TRUE(started.ok) << started.error;
    const CommandResult again = session.start_recording();
    EXPECT_FALSE(again.ok);
    EXPECT_TRUE(again.conflict);
    ASSERT_TRUE(session.recording().active);
    ASSERT_TRUE(eventually([&] { return session.recording().rows > 200; }));
    ASSERT_TRUE(session.stop_recording().ok);
    const RecordingStatus done = session.recording();
    EXPECT_FALSE(done.active);
    EXPECT_TRUE(done.error.empty()) << done.error;
    EXPECT_EQ(done.dropped, 0U);
    EXPECT_EQ(done.rows, done.last_tick - done.first_tick + 1) << "every cycle in between";
    EXPECT_EQ(std::filesystem::path(done.path).parent_path(), dir);
    EXPECT_TRUE(std::filesystem::exists(done.path)) << "complete when stop_recording returns";
    EXPECT_FALSE(std::filesystem::exists(done.path + ".partial"));
    files.push_back(done.path);
  }
  session.stop();
  // Two recordings within a second get two names: the second is numbered.
  EXPECT_NE(files[0], files[1]);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir),
                          std::filesystem::directory_iterator()),
            2);
  std::filesystem::remove_all(dir);
}

TEST(LiveSession, ARecordDirectoryThatIsNotOneIsAnInputErrorNamingTheOption) {
  LiveOptions options = test_options();
  options.record_dir = "/proc/version";  // a file
  try {
    LiveSession session(options);
    FAIL() << "accepted a file as the record directory";
  } catch (const InputError& error) {
    EXPECT_EQ(error.where(), "--record-dir");
  }
}

TEST(LiveSession, StabilityMethodSwapsWhileRunningAndABadSpecChangesNothing) {
  LiveSession session(test_options());
  session.start();
  ASSERT_TRUE(session.set_stability("fixed:b=20").ok);
  EXPECT_EQ(session.stability(), "fixed:b=20");
  ASSERT_TRUE(session.set_stability("mmbpa").ok);
  const CommandResult bad = session.set_stability("tdpa:nonsense=1");
  EXPECT_FALSE(bad.ok);
  EXPECT_EQ(session.stability(), "mmbpa");
  ASSERT_TRUE(eventually([&] { return std::string(session.latest().lifecycle) == "active"; }));
  EXPECT_STREQ(session.latest().fault, "none");
}

TEST(LiveSession, ReadsAndCommandsNeverWaitBehindAChangeTheLoopHasNotTaken) {
  // Not started: the loop takes no swap, so a second change waits its full
  // half second for the first to be taken.
  LiveSession session(test_options());
  ASSERT_TRUE(session.set_stability("fixed:b=20").ok);
  std::atomic<bool> change_returned{false};
  std::thread change([&] {
    EXPECT_TRUE(session.set_stability("tdpa").conflict);
    change_returned.store(true);
  });
  std::this_thread::sleep_for(100ms);  // the change is waiting
  EXPECT_EQ(session.stability(), "fixed:b=20");
  EXPECT_TRUE(session.set_pointer(Vec2{0.0, 0.001}).ok);
  EXPECT_TRUE(session.disable().ok);
  EXPECT_FALSE(change_returned.load()) << "a read or a command waited for the change";
  change.join();
}

TEST(LiveSession, PointerDragsTheKnobThroughItsSpringAndLetsGo) {
  LiveSession session(test_options());
  session.start();
  ASSERT_TRUE(eventually([&] { return session.latest().ramp_scale >= 1.0; }));
  const double target_m = 0.004;  // inside the neutral lane
  ASSERT_TRUE(session.set_pointer(Vec2{0.0, target_m}).ok);
  // The spring pulls the knob out of the neutral detent until the detent's
  // force balances it: part of the way, with the hand's force along +y.
  ASSERT_TRUE(eventually([&] { return session.latest().knob_position_m.y > 0.001; }))
      << "knob at " << session.latest().knob_position_m.y;
  EXPECT_LT(session.latest().knob_position_m.y, target_m + 0.0005);
  EXPECT_GT(session.latest().operator_force_n.y, 0.0);
  EXPECT_EQ(session.latest().operator_mode, OperatorMode::Pointer);
  EXPECT_FALSE(session.set_pointer(Vec2{std::nan(""), 0.0}).ok);
  ASSERT_TRUE(session.set_pointer(std::nullopt).ok);
  ASSERT_TRUE(eventually([&] { return session.latest().operator_mode == OperatorMode::Idle; }));
  EXPECT_STREQ(session.latest().fault, "none");
}

TEST(LiveSession, BadOptionsAreInputErrorsNamingTheOption) {
  LiveOptions options = test_options();
  options.gearbox = "no-such-gearbox";
  EXPECT_THROW(LiveSession{options}, InputError);
  options = test_options();
  options.stability = "nonsense";
  EXPECT_THROW(LiveSession{options}, InputError);
  options = test_options();
  options.grip = "nonsense";
  EXPECT_THROW(LiveSession{options}, InputError);
}

}  // namespace
}  // namespace gearshift::session
