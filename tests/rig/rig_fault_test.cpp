#include "gearshift/rig/rig_fault.hpp"

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"

namespace gearshift::rig::rig_fault_test {

TEST(RigFaultSpec, ParsesEachKindWithItsAxisCodeStartAndLength) {
  const RigFault drive = parse_rig_fault("drive-fault:engagement:501@1.5+0.25");
  EXPECT_EQ(drive.kind, RigFaultKind::drive_fault);
  EXPECT_EQ(drive.axis, 1U);
  EXPECT_EQ(drive.code, 501);
  EXPECT_DOUBLE_EQ(drive.start_s, 1.5);
  EXPECT_EQ(drive.length_s, 0.25);
  const RigFault sto = parse_rig_fault("sto:selection@2");
  EXPECT_EQ(sto.kind, RigFaultKind::safe_torque_off);
  EXPECT_EQ(sto.axis, 0U);
  EXPECT_FALSE(sto.length_s.has_value());  // until stopped
  EXPECT_EQ(parse_rig_fault("drop-frames@0+0.02").kind, RigFaultKind::drop_frames);
  const RigFault frozen = parse_rig_fault("freeze-position@3");
  EXPECT_EQ(frozen.kind, RigFaultKind::freeze_position);
  EXPECT_FALSE(frozen.axis.has_value());  // both drives
  EXPECT_EQ(parse_rig_fault("drive-fault@0").code, kDefaultAkdFault);
}

TEST(RigFaultSpec, DescribesTheFaultWithTheAkdFaultText) {
  EXPECT_EQ(describe(parse_rig_fault("drive-fault:engagement:501@1.5+0.25")),
            "engagement drive: AKD fault 501 (Bus over voltage) at 1.5 s for 0.25 s");
  EXPECT_EQ(describe(parse_rig_fault("sto@2")),
            "both drives: safe torque off at 2 s until stopped");
}

// The message of the InputError a spec gets.
std::string error_of(const char* text) {
  try {
    parse_rig_fault(text);
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "--fault");
    return e.what();
  }
  return "accepted";
}

TEST(RigFaultSpec, RefusesABadSpecNamingTheOptionAndWhatWasExpected) {
  EXPECT_EQ(error_of("sto:selection"),
            "--fault: fault 'sto:selection': expected KIND[:AXIS[:CODE]]@START[+LENGTH] with a "
            "start time after '@'");
  EXPECT_EQ(error_of("brownout@1"),
            "--fault: fault 'brownout@1': expected KIND[:AXIS[:CODE]]@START[+LENGTH] with KIND "
            "drive-fault, sto, drop-frames or freeze-position, got 'brownout'");
  EXPECT_EQ(error_of("sto:clutch@1"),
            "--fault: fault 'sto:clutch@1': expected AXIS selection or engagement, got 'clutch'");
  EXPECT_EQ(error_of("drive-fault:engagement:0@1"),
            "--fault: fault 'drive-fault:engagement:0@1': expected CODE, an AKD fault number in "
            "[1, 999], got '0'");
  EXPECT_EQ(error_of("drop-frames:selection@1"),
            "--fault: fault 'drop-frames:selection@1': expected drop-frames@START[+LENGTH] (it "
            "takes no axis)");
  EXPECT_EQ(error_of("sto@-1"),
            "--fault: fault 'sto@-1': expected START in seconds, a number in [0, 86400], got '-1'");
  EXPECT_EQ(
      error_of("sto@1+0"),
      "--fault: fault 'sto@1+0': expected LENGTH in seconds, a number in (0, 86400], got '0'");
  EXPECT_EQ(error_of("sto:selection:5@1"),
            "--fault: fault 'sto:selection:5@1': expected sto[:AXIS]@START[+LENGTH], got 3 fields "
            "before '@'");
}

}  // namespace gearshift::rig::rig_fault_test
