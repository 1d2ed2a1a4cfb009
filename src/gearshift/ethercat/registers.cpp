#include "gearshift/ethercat/registers.hpp"

#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat {

std::string_view al_state_name(AlState state) noexcept {
  switch (state) {
    case AlState::none:
      return "NONE";
    case AlState::init:
      return "INIT";
    case AlState::preop:
      return "PREOP";
    case AlState::boot:
      return "BOOT";
    case AlState::safeop:
      return "SAFEOP";
    case AlState::op:
      return "OP";
  }
  return "INVALID";
}

// ETG.1000.6 (EtherCAT application layer service definition), Table 11 "AL
// status codes"; the same list Wireshark and the public masters print.
std::string_view al_status_code_text(std::uint16_t code) noexcept {
  switch (code) {
    case 0x0000:
      return "no error";
    case 0x0001:
      return "unspecified error";
    case 0x0002:
      return "no memory";
    case 0x0011:
      return "invalid requested state change";
    case 0x0012:
      return "unknown requested state";
    case 0x0013:
      return "bootstrap not supported";
    case 0x0014:
      return "no valid firmware";
    case 0x0015:
      return "invalid mailbox configuration (BOOT)";
    case 0x0016:
      return "invalid mailbox configuration (PREOP)";
    case 0x0017:
      return "invalid sync manager configuration";
    case 0x0018:
      return "no valid inputs available";
    case 0x0019:
      return "no valid outputs";
    case 0x001A:
      return "synchronization error";
    case 0x001B:
      return "sync manager watchdog";
    case 0x001C:
      return "invalid sync manager types";
    case 0x001D:
      return "invalid output configuration";
    case 0x001E:
      return "invalid input configuration";
    case 0x001F:
      return "invalid watchdog configuration";
    case 0x0020:
      return "slave needs cold start";
    case 0x0021:
      return "slave needs INIT";
    case 0x0022:
      return "slave needs PREOP";
    case 0x0023:
      return "slave needs SAFEOP";
    case 0x0024:
      return "invalid input mapping";
    case 0x0025:
      return "invalid output mapping";
    case 0x0026:
      return "inconsistent settings";
    case 0x0027:
      return "free run not supported";
    case 0x0028:
      return "synchronization not supported";
    case 0x0029:
      return "free run needs 3-buffer mode";
    case 0x002A:
      return "background watchdog";
    case 0x002B:
      return "no valid inputs and outputs";
    case 0x002C:
      return "fatal sync error";
    case 0x002D:
      return "no sync error";
    case 0x0030:
      return "invalid DC SYNC configuration";
    case 0x0031:
      return "invalid DC latch configuration";
    case 0x0032:
      return "PLL error";
    case 0x0033:
      return "DC sync IO error";
    case 0x0034:
      return "DC sync timeout error";
    case 0x0035:
      return "DC invalid sync cycle time";
    case 0x0036:
      return "DC SYNC0 cycle time";
    case 0x0037:
      return "DC SYNC1 cycle time";
    case 0x0041:
      return "mailbox AoE";
    case 0x0042:
      return "mailbox EoE";
    case 0x0043:
      return "mailbox CoE";
    case 0x0044:
      return "mailbox FoE";
    case 0x0045:
      return "mailbox SoE";
    case 0x004F:
      return "mailbox VoE";
    case 0x0050:
      return "EEPROM no access";
    case 0x0051:
      return "EEPROM error";
    case 0x0060:
      return "slave restarted locally";
    case 0x0061:
      return "device identification value updated";
    case 0x00F0:
      return "application controller available";
    default:
      break;
  }
  return "unknown AL status code";
}

void SyncManagerRecord::encode(std::span<std::uint8_t, kSmBytes> out) const noexcept {
  store_le16(out.data(), start);
  store_le16(out.data() + 2, length);
  out[4] = control;
  out[5] = status;
  out[6] = activate;
  out[7] = pdi_control;
}

SyncManagerRecord SyncManagerRecord::decode(std::span<const std::uint8_t, kSmBytes> in) noexcept {
  SyncManagerRecord record;
  record.start = load_le16(in.data());
  record.length = load_le16(in.data() + 2);
  record.control = in[4];
  record.status = in[5];
  record.activate = in[6];
  record.pdi_control = in[7];
  return record;
}

void FmmuRecord::encode(std::span<std::uint8_t, kFmmuBytes> out) const noexcept {
  store_le32(out.data(), logical_start);
  store_le16(out.data() + 4, length);
  out[6] = logical_start_bit;
  out[7] = logical_end_bit;
  store_le16(out.data() + 8, physical_start);
  out[10] = physical_start_bit;
  out[11] = type;
  out[12] = activate;
  out[13] = 0;
  out[14] = 0;
  out[15] = 0;
}

FmmuRecord FmmuRecord::decode(std::span<const std::uint8_t, kFmmuBytes> in) noexcept {
  FmmuRecord record;
  record.logical_start = load_le32(in.data());
  record.length = load_le16(in.data() + 4);
  record.logical_start_bit = in[6];
  record.logical_end_bit = in[7];
  record.physical_start = load_le16(in.data() + 8);
  record.physical_start_bit = in[10];
  record.type = in[11];
  record.activate = in[12];
  return record;
}

}  // namespace gearshift::ethercat
