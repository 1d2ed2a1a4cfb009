#include "gearshift/ethercat_sim/esc.hpp"

#include <algorithm>
#include <utility>

#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat::sim {
namespace {

constexpr std::uint32_t kRegisterEnd = 0x1000;
constexpr std::uint32_t kAddressSpace = 0x10000;

// Reset values (Section II): watchdog divider 2498 gives a 100 us tick and
// 1000 ticks give the 100 ms SM watchdog; speed counter start 0x1000.
constexpr std::uint16_t kWatchdogDividerReset = 2498;
constexpr std::uint16_t kWatchdogTimeReset = 1000;
constexpr std::int64_t kWatchdogClockPeriodNs = 40;  // 25 MHz
constexpr std::uint8_t kFilterDepthReset = 4;

constexpr std::uint8_t kDlControlAliasEnable = 0x01;  // 0x0103 bit 0 (DL control bit 24)
constexpr std::uint8_t kSmControlWatchdogTrigger = 0x40;
constexpr std::uint8_t kSmStatusWritten = 0x01;
constexpr std::uint8_t kSmStatusRead = 0x02;
constexpr std::uint8_t kSmStatusNoBufferWritten = 0x30;
constexpr std::uint8_t kSmPdiDeactivate = 0x01;
constexpr std::uint8_t kSmPdiRepeatAck = 0x02;

// DL status 0x0110: PDI operational, link and communication on port 0,
// ports 2 and 3 not implemented (loop closed); port 1 open with a
// neighbour, closed (looped back) at the end of the line.
constexpr std::uint16_t kDlStatusBase = 0x0001 | 0x0010 | 0x0200 | 0x1000 | 0x4000;
constexpr std::uint16_t kDlStatusPort1Open = 0x0020 | 0x0800;
constexpr std::uint16_t kDlStatusPort1Closed = 0x0400;

constexpr std::uint16_t kEventAlStatus = 0x0008;  // ECAT event request bit 3
constexpr std::uint16_t kEventRequest = 0x0210;

bool overlaps(std::uint32_t begin, std::uint32_t end, std::uint32_t lo, std::uint32_t hi) noexcept {
  return begin < hi && lo < end;
}

bool inside(std::uint32_t address, std::uint32_t lo, std::uint32_t hi) noexcept {
  return address >= lo && address < hi;
}

}  // namespace

Esc::Esc(EscConfig config)
    : config_(std::move(config)),
      memory_(kAddressSpace, 0),
      dc_(config_.clock_offset_ns, config_.drift_ppm),
      eeprom_(config_.sii_image, config_.eeprom_busy_ns, config_.eeprom_8_byte_reads) {
  config_.fmmu_count = std::min<std::uint8_t>(config_.fmmu_count, kMaxFmmus);
  config_.sm_count = std::min<std::uint8_t>(config_.sm_count, kMaxSyncManagers);
  config_.ram_bytes = std::min<std::uint32_t>(config_.ram_bytes, kAddressSpace - kRegisterEnd);
  memory_end_ = kRegisterEnd + config_.ram_bytes;
  power_on_reset();
}

void Esc::power_on_reset() noexcept {
  std::fill(memory_.begin(), memory_.end(), std::uint8_t{0});
  std::uint8_t* m = memory_.data();
  m[reg::kType] = config_.esc_type;
  m[reg::kType + 1] = config_.esc_revision;
  m[reg::kFmmuCount] = config_.fmmu_count;
  m[reg::kSmCount] = config_.sm_count;
  m[reg::kRamSizeKib] =
      static_cast<std::uint8_t>(std::min<std::uint32_t>(config_.ram_bytes / 1024, 255));
  m[reg::kPortDescriptor] = 0x0F;  // ports 0 and 1 MII, ports 2 and 3 not implemented
  if (config_.distributed_clocks) {
    store_le16(m + reg::kFeatures, kFeatureDistributedClocks | kFeatureDc64Bit);
  }
  // The ESC loads the alias from SII word 4 at power-on (Section I 11.1).
  const auto& image = eeprom_.image();
  if (image.size() >= 10) {
    m[reg::kStationAlias] = image[8];
    m[reg::kStationAlias + 1] = image[9];
  }
  store_le16(m + reg::kDlStatus, kDlStatusBase | kDlStatusPort1Closed);
  store_le16(m + reg::kAlStatus, static_cast<std::uint16_t>(AlState::init));
  store_le16(m + reg::kWatchdogDivider, kWatchdogDividerReset);
  store_le16(m + reg::kWatchdogTimePdi, kWatchdogTimeReset);
  store_le16(m + reg::kWatchdogTimeSm, kWatchdogTimeReset);
  store_le16(m + reg::kWatchdogStatusSm, 0x0001);  // not expired
  eeprom_.reset(SiiEeprom::Registers(m + reg::kEepromConfig, 16));
  store_le16(m + reg::kDcSpeedCounterStart, DcUnit::kDefaultSpeedCounterStart);
  m[reg::kDcTimeFilterDepth] = kFilterDepthReset;
  dc_.set_speed_counter_start(DcUnit::kDefaultSpeedCounterStart);
  dc_.set_filter_depth(kFilterDepthReset);
  dc_.activate_sync(0, 0, 0, 0);

  sm_.fill(SmState{});
  sm_activate_shadow_.fill(0);
  for (unsigned n = 0; n < config_.sm_count; ++n) {
    update_sm_registers(n);
  }
  al_control_pending_ = false;
  al_event_ = false;
  system_time_written_mask_ = 0;
  latch_pending_ = false;
  eeprom_control_written_ = false;
  watchdog_armed_ = false;
  watchdog_expired_ = false;
  watchdog_expired_event_ = false;
  watchdog_trigger_ns_ = 0;
}

// ----- time

void Esc::begin_frame(const FrameTiming& timing) noexcept {
  ++counters_.frames;
  timing_ = timing;
  dc_.begin_frame(timing.arrival_ns);
  store_le16(memory_.data() + reg::kDlStatus,
             kDlStatusBase | (timing.port1_open ? kDlStatusPort1Open : kDlStatusPort1Closed));
  system_time_written_mask_ = 0;
  update_time_driven(timing.arrival_ns);
}

void Esc::advance(std::int64_t now_ns) noexcept {
  timing_.arrival_ns = now_ns;
  dc_.begin_frame(now_ns);
  update_time_driven(now_ns);
}

std::uint64_t Esc::system_time_now() const noexcept {
  // The internal local copy of the system time; reads of 0x0910 subtract
  // the delay (DcUnit::system_time).
  return dc_.frame_local_ns() + load_le64(memory_.data() + reg::kDcSystemTimeOffset);
}

void Esc::update_time_driven(std::int64_t now_ns) noexcept {
  eeprom_.update(SiiEeprom::Registers(memory_.data() + reg::kEepromConfig, 16), now_ns);
  const std::int64_t watchdog_ns = watchdog_time_ns();
  if (watchdog_armed_ && !watchdog_expired_ && watchdog_ns > 0 &&
      now_ns - watchdog_trigger_ns_ > watchdog_ns) {
    watchdog_expired_ = true;
    watchdog_expired_event_ = true;
    ++counters_.watchdog_expiries;
    std::uint8_t& counter = memory_[reg::kWatchdogCounterSm];
    counter = static_cast<std::uint8_t>(std::min(counter + 1, 255));
    store_le16(memory_.data() + reg::kWatchdogStatusSm, 0x0000);
  }
  if (config_.distributed_clocks) {
    dc_.update_sync(system_time_now());
  }
}

std::int64_t Esc::watchdog_time_ns() const noexcept {
  const std::int64_t divider = load_le16(memory_.data() + reg::kWatchdogDivider);
  const std::int64_t ticks = load_le16(memory_.data() + reg::kWatchdogTimeSm);
  return ticks * (divider + 2) * kWatchdogClockPeriodNs;
}

void Esc::trigger_watchdog() noexcept {
  if (watchdog_frozen_) {
    return;
  }
  watchdog_armed_ = true;
  watchdog_trigger_ns_ = timing_.arrival_ns;
  if (watchdog_expired_) {
    watchdog_expired_ = false;
    store_le16(memory_.data() + reg::kWatchdogStatusSm, 0x0001);
  }
}

void Esc::end_frame() noexcept {
  if (config_.distributed_clocks && (system_time_written_mask_ & 0x01) != 0) {
    // Compared at the end of the frame with the copy latched at its start,
    // when at least the first byte was written (Section II Table 100).
    std::uint64_t received = 0;
    for (unsigned i = 0; i < 8; ++i) {
      if ((system_time_written_mask_ & (1U << i)) != 0) {
        received |= static_cast<std::uint64_t>(system_time_written_[i]) << (8 * i);
      }
    }
    const unsigned bytes = (system_time_written_mask_ & 0xF0) != 0 ? 8 : 4;
    dc_.compare_system_time(received, bytes, load_le64(memory_.data() + reg::kDcSystemTimeOffset),
                            load_le32(memory_.data() + reg::kDcSystemTimeDelay));
  }
  system_time_written_mask_ = 0;
  store_le16(memory_.data() + kEventRequest, irq_bits());
}

// ----- datagrams

void Esc::process(DatagramView datagram) noexcept {
  const std::uint8_t code = datagram.command_code();
  if (!is_known_command(code)) {
    return;
  }
  const Command command = datagram.command();
  const Addressing addressing = command_addressing(command);
  const ethercat::Access kind = command_access(command);
  bool addressed = false;
  bool read = kind == ethercat::Access::read || kind == ethercat::Access::read_write;
  bool write = kind == ethercat::Access::write || kind == ethercat::Access::read_write;
  bool or_read = false;
  const std::uint16_t adp = datagram.adp();
  switch (addressing) {
    case Addressing::auto_increment: {
      const bool match = adp == 0;
      datagram.set_adp(static_cast<std::uint16_t>(adp + 1));
      addressed = match || command == Command::armw;
      if (command == Command::armw) {
        read = match;
        write = !match;
      }
      break;
    }
    case Addressing::configured: {
      const bool alias_enabled = (memory_[reg::kDlControl + 3] & kDlControlAliasEnable) != 0;
      const bool match = adp == station_address() ||
                         (alias_enabled && adp == load_le16(memory_.data() + reg::kStationAlias));
      addressed = match || command == Command::frmw;
      if (command == Command::frmw) {
        read = match;
        write = !match;
      }
      break;
    }
    case Addressing::broadcast:
      addressed = true;
      or_read = true;
      datagram.set_adp(static_cast<std::uint16_t>(adp + 1));
      break;
    case Addressing::logical:
      addressed = true;
      break;
    case Addressing::none:
      return;
  }
  if (!addressed) {
    return;
  }
  const AccessResult result = addressing == Addressing::logical
                                  ? process_logical(datagram, read, write)
                                  : access(datagram.ado(), datagram.data(), read, write, or_read);
  std::uint16_t increment = 0;
  if (result.read) {
    increment += 1;
  }
  if (result.wrote) {
    increment += kind == ethercat::Access::read_write ? 2 : 1;
  }
  if (increment > 0) {
    ++counters_.datagrams_addressed;
    datagram.set_working_counter(
        static_cast<std::uint16_t>(datagram.working_counter() + increment));
  } else {
    ++counters_.refused_accesses;
  }
  datagram.set_irq(datagram.irq() | irq_bits());
}

Esc::AccessResult Esc::process_logical(DatagramView datagram, bool read, bool write) noexcept {
  AccessResult result;
  const std::uint64_t datagram_begin = datagram.logical_address();
  const std::uint64_t datagram_end = datagram_begin + datagram.length();
  const std::span<std::uint8_t> data = datagram.data();
  for (unsigned n = 0; n < config_.fmmu_count; ++n) {
    const FmmuRecord record = fmmu(n);
    if ((record.activate & 0x01) == 0 || record.length == 0) {
      continue;
    }
    const bool fmmu_read = read && (record.type & kFmmuTypeRead) != 0;
    const bool fmmu_write = write && (record.type & kFmmuTypeWrite) != 0;
    if (!fmmu_read && !fmmu_write) {
      continue;
    }
    const std::uint64_t fmmu_begin = record.logical_start;
    const std::uint64_t fmmu_end = fmmu_begin + record.length;
    const std::uint64_t begin = std::max(fmmu_begin, datagram_begin);
    const std::uint64_t end = std::min(fmmu_end, datagram_end);
    if (begin >= end) {
      continue;
    }
    // Byte-wise mapping: the start and end bits of the record are not
    // applied (the master here maps whole bytes, as SOEM and IgH do).
    const auto physical = static_cast<std::uint32_t>(record.physical_start + (begin - fmmu_begin));
    const AccessResult part = access(physical, data.subspan(begin - datagram_begin, end - begin),
                                     fmmu_read, fmmu_write, false);
    result.read = result.read || part.read;
    result.wrote = result.wrote || part.wrote;
  }
  return result;
}

Esc::AccessResult Esc::access(std::uint32_t address, std::span<std::uint8_t> data, bool read,
                              bool write, bool or_read) noexcept {
  AccessResult total;
  const std::uint32_t begin = address;
  const std::uint32_t end = address + static_cast<std::uint32_t>(data.size());
  std::uint32_t position = begin;
  // Each pass consumes one register block, SyncManager area or gap between
  // areas: at most 2 * sm_count + 3 passes.
  while (position < end) {
    if (position >= memory_end_) {
      break;  // no memory there: not accessible
    }
    AccessResult part;
    std::uint32_t segment_end = end;
    if (position < kRegisterEnd) {
      segment_end = std::min(end, kRegisterEnd);
      part = access_registers(position, segment_end, data, position - begin, read, write, or_read);
    } else {
      std::uint32_t area_end = 0;
      std::uint32_t next_start = memory_end_;
      const int n = find_sm(position, area_end, next_start);
      if (n >= 0) {
        segment_end = std::min({end, area_end, memory_end_});
        part = access_sm_area(static_cast<unsigned>(n), position, segment_end, data,
                              position - begin, read, write, or_read);
      } else {
        segment_end = std::min({end, next_start, memory_end_});
        for (std::uint32_t a = position; a < segment_end; ++a) {
          const std::size_t i = a - begin;
          const std::uint8_t incoming = data[i];
          const std::uint8_t old = memory_[a];
          if (write) {
            memory_[a] = incoming;
          }
          if (read) {
            data[i] = or_read ? static_cast<std::uint8_t>(incoming | old) : old;
          }
        }
        part = {read, write};
      }
    }
    total.read = total.read || part.read;
    total.wrote = total.wrote || part.wrote;
    position = segment_end;
  }
  return total;
}

int Esc::find_sm(std::uint32_t address, std::uint32_t& area_end,
                 std::uint32_t& next_start) const noexcept {
  for (unsigned n = 0; n < config_.sm_count; ++n) {
    if (!sm_active(n)) {
      continue;
    }
    const SyncManagerRecord record = sync_manager(n);
    const std::uint32_t start = record.start;
    const std::uint32_t stop = start + record.length;
    if (address >= start && address < stop) {
      area_end = stop;
      return static_cast<int>(n);
    }
    if (start > address) {
      next_start = std::min(next_start, start);
    }
  }
  return -1;
}

Esc::AccessResult Esc::access_sm_area(unsigned n, std::uint32_t begin, std::uint32_t end,
                                      std::span<std::uint8_t> data, std::uint32_t data_offset,
                                      bool read, bool write, bool or_read) noexcept {
  SmState& state = sm_[n];
  if (state.pdi_deactivated) {
    return {};
  }
  const SyncManagerRecord record = sync_manager(n);
  const std::uint32_t area_end = static_cast<std::uint32_t>(record.start) + record.length;
  const bool last_byte = end == area_end;
  const bool ecat_writes = record.written_by_master();
  const auto copy_in = [&] {
    std::copy_n(data.begin() + data_offset, end - begin, memory_.begin() + begin);
  };
  const auto copy_out = [&] {
    for (std::uint32_t a = begin; a < end; ++a) {
      std::uint8_t& out = data[data_offset + (a - begin)];
      out = or_read ? static_cast<std::uint8_t>(out | memory_[a]) : memory_[a];
    }
  };
  AccessResult result;
  if (record.mailbox_mode()) {
    if (ecat_writes && write && !state.full) {
      copy_in();
      result.wrote = true;
      if (last_byte) {
        state.full = true;
        state.written_event = true;
        state.ever_written = true;
        state.ecat_event = false;
      }
    } else if (!ecat_writes && read && state.full) {
      copy_out();
      result.read = true;
      if (last_byte) {
        state.full = false;
        state.read_event = true;
        state.ecat_event = false;
      }
    }
  } else if (ecat_writes && write) {
    copy_in();
    result.wrote = true;
    if (last_byte) {
      state.written_event = true;
      state.ever_written = true;
      if ((record.control & kSmControlWatchdogTrigger) != 0) {
        trigger_watchdog();
      }
    }
  } else if (!ecat_writes && read) {
    copy_out();
    result.read = true;
    if (last_byte) {
      state.read_event = true;
    }
  }
  update_sm_registers(n);
  return result;
}

// ----- registers

bool Esc::register_writable(std::uint32_t a) const noexcept {
  const std::uint32_t fmmu_end = reg::kFmmu0 + kFmmuBytes * config_.fmmu_count;
  const std::uint32_t sm_end = reg::kSm0 + kSmBytes * config_.sm_count;
  if (inside(a, reg::kSm0, sm_end)) {
    const std::uint32_t offset = (a - reg::kSm0) % kSmBytes;
    return offset != 5 && offset != 7;  // status and PDI control are the PDI's
  }
  return inside(a, reg::kStationAddress, reg::kStationAddress + 2) || inside(a, 0x0020, 0x0022) ||
         inside(a, 0x0030, 0x0032) || a == 0x0040 ||
         inside(a, reg::kDlControl, reg::kDlControl + 4) || inside(a, 0x0108, 0x010A) ||
         inside(a, reg::kAlControl, reg::kAlControl + 2) ||
         inside(a, reg::kEcatEventMask, reg::kEcatEventMask + 2) ||
         inside(a, reg::kRxErrorCounters, 0x0314) ||
         inside(a, reg::kWatchdogDivider, reg::kWatchdogDivider + 2) ||
         inside(a, reg::kWatchdogTimePdi, reg::kWatchdogTimePdi + 2) ||
         inside(a, reg::kWatchdogTimeSm, reg::kWatchdogTimeSm + 2) ||
         inside(a, reg::kWatchdogCounterSm, reg::kWatchdogCounterSm + 2) ||
         a == reg::kEepromConfig || inside(a, reg::kEepromControl, 0x0510) ||
         inside(a, 0x0510, 0x0516) || inside(a, reg::kFmmu0, fmmu_end) ||
         inside(a, reg::kDcSystemTimeOffset, reg::kDcSystemTimeDifference) ||
         inside(a, reg::kDcSpeedCounterStart, reg::kDcSpeedCounterStart + 2) ||
         inside(a, reg::kDcTimeFilterDepth, reg::kDcTimeFilterDepth + 2) ||
         inside(a, reg::kDcCyclicUnitControl, reg::kDcActivation + 1) ||
         inside(a, reg::kDcStartTime, reg::kDcStartTime + 8) ||
         inside(a, reg::kDcSync0CycleTime, reg::kDcSync1CycleTime + 4) || inside(a, 0x09A8, 0x09AA);
}

void Esc::write_register_byte(std::uint32_t a, std::uint8_t value) noexcept {
  if (inside(a, reg::kDcReceiveTimePort0, reg::kDcReceiveTimePort1)) {
    // A write of 0x0900 latches the receive times; nothing is stored.
    latch_pending_ = latch_pending_ || a == reg::kDcReceiveTimePort0;
    return;
  }
  if (inside(a, reg::kDcSystemTime, reg::kDcSystemTime + 8)) {
    system_time_written_[a - reg::kDcSystemTime] = value;
    system_time_written_mask_ |= static_cast<std::uint8_t>(1U << (a - reg::kDcSystemTime));
    return;
  }
  if (inside(a, reg::kEepromControl, 0x0510)) {
    // While busy, or while the PDI owns the EEPROM (0x0500 bit 0 without
    // the force bit 1), ECAT writes are ignored.
    const std::uint8_t assignment = memory_[reg::kEepromConfig];
    if (eeprom_.busy() || ((assignment & 0x01) != 0 && (assignment & 0x02) == 0)) {
      return;
    }
    if (inside(a, reg::kEepromControl, reg::kEepromControl + 2)) {
      eeprom_control_written_ = true;
    }
  }
  if (!register_writable(a)) {
    return;
  }
  if (inside(a, reg::kSm0, reg::kSm0 + kSmBytes * config_.sm_count)) {
    // Start, length and control only while the SyncManager is disabled
    // (Section II Tables 89-91, "r/(w)").
    const std::uint32_t offset = (a - reg::kSm0) % kSmBytes;
    const std::uint32_t base = a - offset;
    if (offset <= 4 && (memory_[base + 6] & kSmActivateEnable) != 0) {
      return;
    }
  }
  memory_[a] = value;
}

void Esc::after_register_write(std::uint32_t begin, std::uint32_t end) noexcept {
  std::uint8_t* m = memory_.data();
  if (overlaps(begin, end, reg::kAlControl, reg::kAlControl + 2)) {
    al_control_pending_ = true;
  }
  if (eeprom_control_written_) {
    eeprom_control_written_ = false;
    eeprom_.on_control_written(SiiEeprom::Registers(m + reg::kEepromConfig, 16),
                               load_le16(m + reg::kEepromControl), timing_.arrival_ns);
  }
  const std::uint32_t sm_end = reg::kSm0 + kSmBytes * config_.sm_count;
  if (overlaps(begin, end, reg::kSm0, sm_end)) {
    for (unsigned n = 0; n < config_.sm_count; ++n) {
      const std::uint32_t base = sm_register(n);
      if (!overlaps(begin, end, base, base + kSmBytes)) {
        continue;
      }
      const std::uint8_t activate = m[base + 6];
      const std::uint8_t before = sm_activate_shadow_[n];
      if (((activate ^ before) & kSmActivateEnable) != 0) {
        clear_buffer_state(n);  // enabling or disabling starts the buffer afresh
      }
      if (((activate ^ before) & kSmActivateRepeat) != 0) {
        sm_[n].repeat_event = true;
      }
      sm_activate_shadow_[n] = activate;
      update_sm_registers(n);
    }
  }
  if (!config_.distributed_clocks) {
    latch_pending_ = false;
    return;
  }
  if (latch_pending_) {
    latch_pending_ = false;
    const std::uint64_t local = dc_.frame_local_ns();
    store_le32(m + reg::kDcReceiveTimePort0, static_cast<std::uint32_t>(local));
    if (timing_.port1_open) {
      store_le32(m + reg::kDcReceiveTimePort1,
                 static_cast<std::uint32_t>(dc_.local_at(timing_.port1_return_ns)));
    }
    store_le64(m + reg::kDcReceiveTimeUnit, local);
  }
  if (overlaps(begin, end, reg::kDcSpeedCounterStart, reg::kDcSpeedCounterStart + 2)) {
    dc_.set_speed_counter_start(load_le16(m + reg::kDcSpeedCounterStart));
  }
  if (overlaps(begin, end, reg::kDcTimeFilterDepth, reg::kDcTimeFilterDepth + 1)) {
    dc_.set_filter_depth(m[reg::kDcTimeFilterDepth]);
  }
  if (overlaps(begin, end, reg::kDcActivation, reg::kDcActivation + 1)) {
    dc_.activate_sync(m[reg::kDcActivation], load_le64(m + reg::kDcStartTime),
                      load_le32(m + reg::kDcSync0CycleTime), system_time_now());
    m[0x0984] = dc_.sync0().start_time_missed ? 0x04 : (dc_.sync0().active ? 0x01 : 0x00);
  }
}

void Esc::refresh_registers_for_read(std::uint32_t begin, std::uint32_t end) noexcept {
  if (!config_.distributed_clocks) {
    return;
  }
  std::uint8_t* m = memory_.data();
  if (overlaps(begin, end, reg::kDcSystemTime, reg::kDcSystemTime + 8)) {
    store_le64(m + reg::kDcSystemTime, dc_.system_time(load_le64(m + reg::kDcSystemTimeOffset),
                                                       load_le32(m + reg::kDcSystemTimeDelay)));
  }
  if (overlaps(begin, end, reg::kDcSystemTimeDifference, reg::kDcSystemTimeDifference + 4)) {
    store_le32(m + reg::kDcSystemTimeDifference, dc_.difference_register());
  }
  const Sync0Status& sync0 = dc_.sync0();
  if (overlaps(begin, end, reg::kDcStartTime, reg::kDcStartTime + 8) && sync0.active) {
    // Read: the system time of the next SYNC0 pulse (Section II 0x0990).
    store_le64(m + reg::kDcStartTime, sync0.next_pulse_system_ns);
  }
  if (overlaps(begin, end, reg::kDcSync0Status, reg::kDcSync0Status + 1)) {
    m[reg::kDcSync0Status] = sync0.pulses > 0 ? 0x01 : 0x00;
    m[0x0984] = sync0.active && sync0.pulses == 0 ? 0x01 : m[0x0984] & 0x04;
  }
}

Esc::AccessResult Esc::access_registers(std::uint32_t begin, std::uint32_t end,
                                        std::span<std::uint8_t> data, std::uint32_t data_offset,
                                        bool read, bool write, bool or_read) noexcept {
  if (read) {
    refresh_registers_for_read(begin, end);
  }
  for (std::uint32_t a = begin; a < end; ++a) {
    std::uint8_t& byte = data[data_offset + (a - begin)];
    const std::uint8_t incoming = byte;
    const std::uint8_t old = memory_[a];
    if (write) {
      write_register_byte(a, incoming);
    }
    if (read) {
      byte = or_read ? static_cast<std::uint8_t>(incoming | old) : old;
    }
  }
  if (write) {
    after_register_write(begin, end);
  }
  if (read && overlaps(begin, end, reg::kAlStatus, reg::kAlStatus + 2)) {
    al_event_ = false;  // reading AL status acknowledges the AL status event
  }
  return {read, write};
}

std::uint16_t Esc::irq_bits() const noexcept {
  std::uint16_t request = al_event_ ? kEventAlStatus : 0;
  for (unsigned n = 0; n < std::min<unsigned>(config_.sm_count, 8); ++n) {
    if (sm_[n].ecat_event) {
      request |= static_cast<std::uint16_t>(1U << (4 + n));
    }
  }
  return request & load_le16(memory_.data() + reg::kEcatEventMask);
}

void Esc::update_sm_registers(unsigned n) noexcept {
  const SmState& state = sm_[n];
  const std::uint32_t base = sm_register(n);
  const SyncManagerRecord record = sync_manager(n);
  std::uint8_t status = 0;
  if (state.written_event) {
    status |= kSmStatusWritten;
  }
  if (state.read_event) {
    status |= kSmStatusRead;
  }
  if (record.mailbox_mode()) {
    if (state.full) {
      status |= kSmStatusMailboxFull;
    }
  } else if (!state.ever_written) {
    status |= kSmStatusNoBufferWritten;
  }
  memory_[base + 5] = status;
  memory_[base + 7] = static_cast<std::uint8_t>((state.pdi_deactivated ? kSmPdiDeactivate : 0) |
                                                (state.repeat_ack ? kSmPdiRepeatAck : 0));
}

// ----- PDI side

std::optional<std::uint16_t> Esc::take_al_control() noexcept {
  if (!al_control_pending_) {
    return std::nullopt;
  }
  al_control_pending_ = false;
  return load_le16(memory_.data() + reg::kAlControl);
}

void Esc::set_al_status(AlState state, bool error, std::uint16_t code) noexcept {
  const auto status =
      static_cast<std::uint16_t>(static_cast<std::uint16_t>(state) | (error ? kAlErrorFlag : 0));
  if (status != load_le16(memory_.data() + reg::kAlStatus)) {
    al_event_ = true;
  }
  store_le16(memory_.data() + reg::kAlStatus, status);
  store_le16(memory_.data() + reg::kAlStatusCode, code);
}

AlState Esc::al_state() const noexcept {
  return static_cast<AlState>(load_le16(memory_.data() + reg::kAlStatus) & kAlStateMask);
}

bool Esc::al_error() const noexcept {
  return (load_le16(memory_.data() + reg::kAlStatus) & kAlErrorFlag) != 0;
}

std::uint16_t Esc::al_status_code() const noexcept {
  return load_le16(memory_.data() + reg::kAlStatusCode);
}

SyncManagerRecord Esc::sync_manager(unsigned n) const noexcept {
  if (n >= config_.sm_count) {
    return {};
  }
  return SyncManagerRecord::decode(
      std::span<const std::uint8_t, kSmBytes>(memory_.data() + sm_register(n), kSmBytes));
}

bool Esc::sm_active(unsigned n) const noexcept {
  const SyncManagerRecord record = sync_manager(n);
  return record.enabled() && record.length >= 2;
}

FmmuRecord Esc::fmmu(unsigned n) const noexcept {
  if (n >= config_.fmmu_count) {
    return {};
  }
  return FmmuRecord::decode(
      std::span<const std::uint8_t, kFmmuBytes>(memory_.data() + fmmu_register(n), kFmmuBytes));
}

void Esc::set_sm_pdi_deactivated(unsigned n, bool deactivated) noexcept {
  if (n < config_.sm_count) {
    sm_[n].pdi_deactivated = deactivated;
    update_sm_registers(n);
  }
}

bool Esc::sm_pdi_deactivated(unsigned n) const noexcept {
  return n < config_.sm_count && sm_[n].pdi_deactivated;
}

void Esc::clear_buffer_state(unsigned n) noexcept {
  // The PDI's bits (deactivation, repeat acknowledge) are not the buffer's.
  const bool deactivated = sm_[n].pdi_deactivated;
  const bool repeat_ack = sm_[n].repeat_ack;
  sm_[n] = SmState{};
  sm_[n].pdi_deactivated = deactivated;
  sm_[n].repeat_ack = repeat_ack;
}

void Esc::reset_sm_state(unsigned n) noexcept {
  if (n < config_.sm_count) {
    clear_buffer_state(n);
    update_sm_registers(n);
  }
}

bool Esc::mailbox_full(unsigned n) const noexcept {
  return n < config_.sm_count && sm_active(n) && sm_[n].full;
}

std::span<const std::uint8_t> Esc::sm_area(unsigned n) const noexcept {
  const SyncManagerRecord record = sync_manager(n);
  return pdi_read(record.start, record.length);
}

void Esc::release_mailbox(unsigned n) noexcept {
  if (n < config_.sm_count) {
    sm_[n].full = false;
    sm_[n].written_event = false;
    sm_[n].ecat_event = true;  // the master may write the next message
    update_sm_registers(n);
  }
}

bool Esc::post_mailbox(unsigned n, std::span<const std::uint8_t> message) noexcept {
  if (n >= config_.sm_count || !sm_active(n) || sm_[n].full) {
    return false;
  }
  const SyncManagerRecord record = sync_manager(n);
  if (message.size() > record.length ||
      static_cast<std::uint32_t>(record.start) + record.length > memory_end_ ||
      record.start < kRegisterEnd) {
    return false;
  }
  std::copy(message.begin(), message.end(), memory_.begin() + record.start);
  std::fill_n(memory_.begin() + record.start + static_cast<std::ptrdiff_t>(message.size()),
              record.length - message.size(), std::uint8_t{0});
  sm_[n].full = true;
  sm_[n].read_event = false;
  sm_[n].ecat_event = true;
  update_sm_registers(n);
  return true;
}

bool Esc::take_repeat_request(unsigned n) noexcept { return take_event(n, &SmState::repeat_event); }

void Esc::acknowledge_repeat(unsigned n) noexcept {
  if (n < config_.sm_count) {
    sm_[n].repeat_ack = (memory_[sm_register(n) + 6] & kSmActivateRepeat) != 0;
    update_sm_registers(n);
  }
}

bool Esc::take_event(unsigned n, bool SmState::*event) noexcept {
  if (n >= config_.sm_count || !(sm_[n].*event)) {
    return false;
  }
  sm_[n].*event = false;
  update_sm_registers(n);
  return true;
}

bool Esc::take_buffer_written(unsigned n) noexcept {
  return take_event(n, &SmState::written_event);
}

bool Esc::take_buffer_read(unsigned n) noexcept { return take_event(n, &SmState::read_event); }

void Esc::pdi_write(std::uint16_t address, std::span<const std::uint8_t> bytes) noexcept {
  if (address >= memory_end_) {
    return;
  }
  const std::size_t count = std::min<std::size_t>(bytes.size(), memory_end_ - address);
  std::copy_n(bytes.begin(), count, memory_.begin() + address);
}

std::span<const std::uint8_t> Esc::pdi_read(std::uint16_t address,
                                            std::size_t length) const noexcept {
  if (address >= memory_end_) {
    return {};
  }
  return std::span<const std::uint8_t>(memory_).subspan(
      address, std::min<std::size_t>(length, memory_end_ - address));
}

bool Esc::take_watchdog_expired() noexcept {
  const bool expired = watchdog_expired_event_;
  watchdog_expired_event_ = false;
  return expired;
}

std::uint16_t Esc::station_address() const noexcept {
  return load_le16(memory_.data() + reg::kStationAddress);
}

}  // namespace gearshift::ethercat::sim
