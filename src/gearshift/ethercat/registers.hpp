// EtherCAT slave controller (ESC) registers the master and the simulated
// slaves use: byte addresses in the ESC's register space, the application-
// layer (AL) states, and the SyncManager and FMMU records (Beckhoff,
// "EtherCAT Slave Controller Technology", Section II register description;
// the same names Wireshark's EtherCAT dissector decodes).
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

namespace gearshift::ethercat {

namespace reg {
constexpr std::uint16_t kType = 0x0000;        // type, revision, build (u8, u8, u16)
constexpr std::uint16_t kFmmuCount = 0x0004;   // u8
constexpr std::uint16_t kSmCount = 0x0005;     // u8
constexpr std::uint16_t kRamSizeKib = 0x0006;  // u8
constexpr std::uint16_t kPortDescriptor = 0x0007;
constexpr std::uint16_t kFeatures = 0x0008;        // u16: bit 2 DC, bit 3 64-bit DC
constexpr std::uint16_t kStationAddress = 0x0010;  // u16, configured station address
constexpr std::uint16_t kStationAlias = 0x0012;    // u16
constexpr std::uint16_t kDlControl = 0x0100;       // u32
constexpr std::uint16_t kDlStatus = 0x0110;        // u16
constexpr std::uint16_t kAlControl = 0x0120;       // u16
constexpr std::uint16_t kAlStatus = 0x0130;        // u16
constexpr std::uint16_t kAlStatusCode = 0x0134;    // u16
constexpr std::uint16_t kPdiControl = 0x0140;
constexpr std::uint16_t kEcatEventMask = 0x0200;
constexpr std::uint16_t kRxErrorCounters = 0x0300;     // 8 bytes
constexpr std::uint16_t kWatchdogDivider = 0x0400;     // u16
constexpr std::uint16_t kWatchdogTimePdi = 0x0410;     // u16
constexpr std::uint16_t kWatchdogTimeSm = 0x0420;      // u16, process-data watchdog
constexpr std::uint16_t kWatchdogStatusSm = 0x0440;    // u16: bit 0 = 1 while not expired
constexpr std::uint16_t kWatchdogCounterSm = 0x0442;   // u8
constexpr std::uint16_t kEepromConfig = 0x0500;        // u8: 0 = EtherCAT owns the EEPROM
constexpr std::uint16_t kEepromPdiAccess = 0x0501;     // u8
constexpr std::uint16_t kEepromControl = 0x0502;       // u16 control/status
constexpr std::uint16_t kEepromAddress = 0x0504;       // u32, in 16-bit words
constexpr std::uint16_t kEepromData = 0x0508;          // 4 or 8 bytes
constexpr std::uint16_t kFmmu0 = 0x0600;               // 16 bytes per FMMU
constexpr std::uint16_t kSm0 = 0x0800;                 // 8 bytes per SyncManager
constexpr std::uint16_t kDcReceiveTimePort0 = 0x0900;  // u32; a write latches all ports
constexpr std::uint16_t kDcReceiveTimePort1 = 0x0904;
constexpr std::uint16_t kDcReceiveTimePort2 = 0x0908;
constexpr std::uint16_t kDcReceiveTimePort3 = 0x090C;
constexpr std::uint16_t kDcSystemTime = 0x0910;            // u64
constexpr std::uint16_t kDcReceiveTimeUnit = 0x0918;       // u64, at the processing unit
constexpr std::uint16_t kDcSystemTimeOffset = 0x0920;      // u64
constexpr std::uint16_t kDcSystemTimeDelay = 0x0928;       // u32
constexpr std::uint16_t kDcSystemTimeDifference = 0x092C;  // u32, bit 31 = sign
constexpr std::uint16_t kDcSpeedCounterStart = 0x0930;     // u16
constexpr std::uint16_t kDcTimeFilterDepth = 0x0934;       // u8
constexpr std::uint16_t kDcCyclicUnitControl = 0x0980;     // u8 (AssignActivate low byte)
constexpr std::uint16_t kDcActivation = 0x0981;            // u8: bit 0 cyclic, 1 SYNC0, 2 SYNC1
constexpr std::uint16_t kDcSync0Status = 0x098E;           // u8
constexpr std::uint16_t kDcStartTime = 0x0990;             // u64
constexpr std::uint16_t kDcSync0CycleTime = 0x09A0;        // u32, ns
constexpr std::uint16_t kDcSync1CycleTime = 0x09A4;        // u32, ns
}  // namespace reg

constexpr std::uint16_t kFmmuBytes = 16;
constexpr std::uint16_t kSmBytes = 8;
constexpr std::uint16_t kFeatureDistributedClocks = 0x0004;
constexpr std::uint16_t kFeatureDc64Bit = 0x0008;

constexpr std::uint16_t fmmu_register(unsigned n) noexcept {
  return static_cast<std::uint16_t>(reg::kFmmu0 + kFmmuBytes * n);
}
constexpr std::uint16_t sm_register(unsigned n) noexcept {
  return static_cast<std::uint16_t>(reg::kSm0 + kSmBytes * n);
}

// AL states (0x0120 bits 0-3 requested, 0x0130 bits 0-3 current).
enum class AlState : std::uint8_t { none = 0, init = 1, preop = 2, boot = 3, safeop = 4, op = 8 };
constexpr std::uint16_t kAlStateMask = 0x000F;
constexpr std::uint16_t kAlErrorFlag = 0x0010;  // AL status: error; AL control: acknowledge

// "INIT", "PREOP", "BOOT", "SAFEOP", "OP"; "NONE" for 0, "0xN" otherwise.
std::string_view al_state_name(AlState state) noexcept;
// The AL status code's meaning (ETG.1000.6 Table 11), e.g. 0x001B
// "sync manager watchdog"; "unknown AL status code" for the rest.
std::string_view al_status_code_text(std::uint16_t code) noexcept;

// AL status codes the simulated slaves raise and the master names.
namespace al_code {
constexpr std::uint16_t kNoError = 0x0000;
constexpr std::uint16_t kUnspecified = 0x0001;
constexpr std::uint16_t kInvalidStateChange = 0x0011;
constexpr std::uint16_t kUnknownState = 0x0012;
constexpr std::uint16_t kBootstrapNotSupported = 0x0013;
constexpr std::uint16_t kInvalidMailboxConfiguration = 0x0016;
constexpr std::uint16_t kInvalidSmConfiguration = 0x0017;
constexpr std::uint16_t kNoValidOutputs = 0x0019;
constexpr std::uint16_t kSyncManagerWatchdog = 0x001B;
constexpr std::uint16_t kInvalidOutputConfiguration = 0x001D;
constexpr std::uint16_t kInvalidInputConfiguration = 0x001E;
constexpr std::uint16_t kInvalidOutputMapping = 0x0025;
constexpr std::uint16_t kInvalidInputMapping = 0x0024;
constexpr std::uint16_t kSyncError = 0x001A;
constexpr std::uint16_t kFatalSyncError = 0x002C;
constexpr std::uint16_t kNoSyncError = 0x002D;
constexpr std::uint16_t kInvalidDcSyncConfiguration = 0x0030;
constexpr std::uint16_t kInvalidDcCycleTime = 0x0036;
}  // namespace al_code

// SyncManager record (8 bytes at 0x0800 + 8n).
struct SyncManagerRecord {
  std::uint16_t start = 0;    // physical start address
  std::uint16_t length = 0;   // bytes
  std::uint8_t control = 0;   // bits 0-1 mode (00 buffered, 10 mailbox), 2-3 direction
  std::uint8_t status = 0;    // bit 3: mailbox full (read-only for the master)
  std::uint8_t activate = 0;  // bit 0 enable, bit 1 repeat request
  std::uint8_t pdi_control = 0;

  void encode(std::span<std::uint8_t, kSmBytes> out) const noexcept;
  static SyncManagerRecord decode(std::span<const std::uint8_t, kSmBytes> in) noexcept;
  bool enabled() const noexcept { return (activate & 0x01) != 0; }
  bool mailbox_mode() const noexcept { return (control & 0x03) == 0x02; }
  // Direction bits 2-3: 01 = the EtherCAT side writes (master -> slave).
  bool written_by_master() const noexcept { return (control & 0x0C) == 0x04; }
};
constexpr std::uint8_t kSmControlMailboxWrite = 0x26;   // mailbox, ECAT writes, PDI IRQ
constexpr std::uint8_t kSmControlMailboxRead = 0x22;    // mailbox, ECAT reads, PDI IRQ
constexpr std::uint8_t kSmControlBufferedWrite = 0x64;  // buffered, ECAT writes, watchdog
constexpr std::uint8_t kSmControlBufferedRead = 0x20;   // buffered, ECAT reads
constexpr std::uint8_t kSmStatusMailboxFull = 0x08;
constexpr std::uint8_t kSmActivateEnable = 0x01;
constexpr std::uint8_t kSmActivateRepeat = 0x02;

// FMMU record (16 bytes at 0x0600 + 16n): maps logical bytes to physical ones.
struct FmmuRecord {
  std::uint32_t logical_start = 0;
  std::uint16_t length = 0;
  std::uint8_t logical_start_bit = 0;
  std::uint8_t logical_end_bit = 7;
  std::uint16_t physical_start = 0;
  std::uint8_t physical_start_bit = 0;
  std::uint8_t type = 0;  // bit 0 read (inputs), bit 1 write (outputs)
  std::uint8_t activate = 0;

  void encode(std::span<std::uint8_t, kFmmuBytes> out) const noexcept;
  static FmmuRecord decode(std::span<const std::uint8_t, kFmmuBytes> in) noexcept;
};
constexpr std::uint8_t kFmmuTypeRead = 0x01;
constexpr std::uint8_t kFmmuTypeWrite = 0x02;

// EEPROM (SII) control/status register 0x0502. Command bits 8-10 (Section II
// 0x0502): 001 read, 010 write, 100 reload; other values are invalid.
namespace eeprom {
constexpr std::uint16_t kCommandRead = 0x0100;
constexpr std::uint16_t kCommandWrite = 0x0201;  // with write enable (bit 0)
constexpr std::uint16_t kCommandReload = 0x0400;
constexpr std::uint16_t kCommandMask = 0x0700;
constexpr std::uint16_t kReadSize8Bytes = 0x0040;  // status: 8-byte reads supported
constexpr std::uint16_t kErrorChecksum = 0x0800;
constexpr std::uint16_t kErrorLoading = 0x1000;
constexpr std::uint16_t kErrorAcknowledge = 0x2000;  // missing acknowledge / invalid command
constexpr std::uint16_t kErrorWriteEnable = 0x4000;
constexpr std::uint16_t kErrorMask = 0x7800;
constexpr std::uint16_t kBusy = 0x8000;
}  // namespace eeprom

// System time is counted in ns from 2000-01-01 00:00 UTC; Unix time is
// 946684800 s ahead of that epoch.
constexpr std::int64_t kDcEpochOffsetFromUnixNs = 946'684'800LL * 1'000'000'000LL;

}  // namespace gearshift::ethercat
