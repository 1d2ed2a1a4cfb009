// What gearshift knows about the Kollmorgen AKD drive on EtherCAT (CoE,
// CiA 402), in one place for both ends of the wire: the device backend
// (src/gearshift/ethercat_device) configures a real or simulated AKD with it, and the
// simulated AKD (src/gearshift/rig) answers with it. Numbers only: nothing here
// depends on the master or the simulator.
//
// Sources (docs/hardware.md lists them for users):
//  [AKD-ECAT] Kollmorgen, "AKD EtherCAT Communication", edition P (2017),
//             4.5 (fixed PDOs), 4.9-4.11 (cycle time, 0x60C2, DC).
//  [AKD-CAN]  Kollmorgen, "AKD CANopen Communication" (2012), 7.7.2.3 and
//             7.7.2.5 (0x6071 and 0x6077 in per mille of rated torque).
//  [AKD-UG]   Kollmorgen, "AKD User Guide", fault and warning list.
//  [CiA402]   CiA 402 part 2 / IEC 61800-7-201 (objects 0x6040-0x60FD,
//             0x603F), [CiA301] CiA 301 (error code classes).
//  [GB]       glowbuzzer's open AKD driver (kollmorgen.c): its start-up
//             objects, practice, not the manual.
// Anything marked "assumption" must be checked against the manual of the
// installed firmware and on the drive (docs/hardware.md, "Check the units").
#pragma once

#include <array>
#include <cstdint>
#include <optional>

namespace gearshift::akd {

// Identity [AKD-ECAT], also read by ethercrab's tests from a real AKD's SII.
inline constexpr std::uint32_t kVendorId = 0x0000006A;     // Kollmorgen
inline constexpr std::uint32_t kProductCode = 0x00414B44;  // ASCII "AKD"
inline constexpr const char* kDeviceName = "AKD EtherCAT Drive (CoE)";

// Objects used (index, subindex) [CiA402], [AKD-ECAT].
inline constexpr std::uint16_t kErrorCode = 0x603F;         // u16, last fault's CiA code
inline constexpr std::uint16_t kControlword = 0x6040;       // u16
inline constexpr std::uint16_t kStatusword = 0x6041;        // u16
inline constexpr std::uint16_t kModesOfOperation = 0x6060;  // i8
inline constexpr std::uint16_t kModesDisplay = 0x6061;      // i8
inline constexpr std::uint16_t kPositionActual = 0x6064;    // i32, counts
inline constexpr std::uint16_t kVelocityActual = 0x606C;    // i32, see VelocityScaling
inline constexpr std::uint16_t kTargetTorque = 0x6071;      // i16, per mille of rated torque
inline constexpr std::uint16_t kMaxTorque = 0x6072;         // u16, per mille of rated torque
inline constexpr std::uint16_t kRatedTorque = 0x6076;       // u32, mN*m
inline constexpr std::uint16_t kTorqueActual = 0x6077;      // i16, per mille of rated torque
inline constexpr std::uint16_t kPositionEncoderResolution =
    0x608F;  // :01 increments, :02 motor revs (u32)
inline constexpr std::uint16_t kInterpolationTimePeriod = 0x60C2;  // :01 units (u8), :02 index (i8)
inline constexpr std::uint16_t kDigitalInputs = 0x60FD;            // u32
inline constexpr std::uint16_t kSupportedDriveModes = 0x6502;      // u32, bit n-1: mode n
// The AKD's fault list: subindex 1 holds the number of the newest active
// fault (e.g. 501), 0 when none [GB reads 0x2001:1..]. Assumption: UNSIGNED16.
inline constexpr std::uint16_t kFaultList = 0x2001;

inline constexpr std::int8_t kCyclicSynchronousTorque = 10;  // 0x6060 value [CiA402]

// One mapped object of a PDO (index, subindex, bit length).
struct MappedObject {
  std::uint16_t index;
  std::uint8_t subindex;
  std::uint8_t bits;
};

// The flexible mapping the haptic loop needs: no fixed AKD RxPDO carries
// target torque [AKD-ECAT 4.5]. Within the AKD's limits (RxPDOs at most 8
// bytes each; TxPDOs 32 bytes in all; assumption for 0x1A02, which the
// fixed mappings do not show).
inline constexpr std::uint16_t kRxPdo = 0x1600;  // 4 bytes
inline constexpr std::array<MappedObject, 2> kRxPdoEntries{{
    {kControlword, 0, 16},
    {kTargetTorque, 0, 16},
}};
inline constexpr std::uint16_t kTxPdoState = 0x1A00;  // 8 bytes
inline constexpr std::array<MappedObject, 3> kTxPdoStateEntries{{
    {kStatusword, 0, 16},
    {kPositionActual, 0, 32},
    {kTorqueActual, 0, 16},
}};
inline constexpr std::uint16_t kTxPdoMotion = 0x1A01;  // 8 bytes
inline constexpr std::array<MappedObject, 2> kTxPdoMotionEntries{{
    {kVelocityActual, 0, 32},
    {kDigitalInputs, 0, 32},
}};
inline constexpr std::uint16_t kTxPdoDiagnosis = 0x1A02;  // 3 bytes
inline constexpr std::array<MappedObject, 2> kTxPdoDiagnosisEntries{{
    {kErrorCode, 0, 16},
    {kModesDisplay, 0, 8},
}};

// Cycle times the AKD supports for the torque interface [AKD-ECAT 4.9]:
// 250 us to 4 ms (recommended 250 us, 500 us, 1 ms, 2 ms, 4 ms).
inline constexpr std::int64_t kMinCycleNs = 250'000;
inline constexpr std::int64_t kMaxCycleNs = 4'000'000;

// 0x60C2: period = units * 10^index seconds (1 ms = 1, -3; 250 us = 25, -5).
struct InterpolationPeriod {
  std::uint8_t units{0};
  std::int8_t index{0};
  friend bool operator==(const InterpolationPeriod&, const InterpolationPeriod&) = default;
};
// The encoding with the largest index that represents `cycle_ns` exactly
// in a u8 (nothing when none does or it is outside kMin..kMaxCycleNs).
std::optional<InterpolationPeriod> interpolation_period(std::int64_t cycle_ns) noexcept;
// The period in ns (nothing when the encoding is not a whole number of ns
// or out of range).
std::optional<std::int64_t> cycle_ns(InterpolationPeriod period) noexcept;

// The drive's scaling, read at bring-up (0x6076, 0x608F) or taken from the
// preset when a drive does not answer.
struct Scaling {
  double rated_torque_nm{0.0};       // 0x6076 / 1000
  double counts_per_rev{1048576.0};  // 0x608F:01 / 0x608F:02; AKD default 2^20 (FB1.PSCALE)
  // 0x606C in the PDO: assumption 0.001 rpm per unit (Kollmorgen webhelp:
  // "the PDO is in RPM", float scaling 1000:1; verify on hardware).
  double velocity_rpm_per_unit{0.001};
};

// Target torque in per mille of rated torque, rounded, clamped to
// +-max_per_mille (and to the i16 range); 0 for a non-finite torque.
std::int16_t torque_per_mille(double motor_torque_nm, const Scaling& scaling,
                              std::uint16_t max_per_mille) noexcept;
double torque_nm(std::int16_t per_mille, const Scaling& scaling) noexcept;
double position_rad(std::int32_t counts, const Scaling& scaling) noexcept;
double velocity_rad_s(std::int32_t units, const Scaling& scaling) noexcept;
std::int32_t velocity_units(double rad_s, const Scaling& scaling) noexcept;

// An AKD fault number's text, "Bus over voltage" for 501 [AKD-UG]; null
// for a number the table does not hold. Which texts were checked against
// the manual and which are recalled is marked in akd_profile.cpp.
const char* fault_text(std::uint16_t fault_number) noexcept;
// The CiA 402 error code (0x603F) an AKD fault number is reported with
// (0 for 0). Assumption: the CiA 402 / DRIVECOM code of the fault's meaning
// (0x3210 for 501 bus over voltage, 0x3220 for 502, 0x8100 for the fieldbus
// faults), else the class code of its hundred (0x3200 for 5xx, 0x7300 for
// 4xx feedback, 0x8100 for 7xx) [CiA301]; the AKD's own table was not
// available. The simulated AKD reports with it; the device above reads the
// fault number from 0x2001 for the text.
std::uint16_t error_code_for_fault(std::uint16_t fault_number) noexcept;
// The class of a CiA 301/402 error code (its high byte): "no error" (00xx),
// "generic" (10xx), "current" (2xxx), "voltage" (3xxx), "temperature"
// (4xxx), "device hardware" (5xxx), "device software" (6xxx), "additional
// modules" (7xxx: motor, sensor in CiA 402), "monitoring" (8xxx),
// "communication" (81xx), "protocol" (82xx), "external" (9xxx), "additional
// functions" (F0xx-FExx), "device specific" (FFxx), "reserved" otherwise.
const char* error_code_class(std::uint16_t error_code) noexcept;

}  // namespace gearshift::akd
