// A small hand-written stand-in for a chain of ESCs, for the master's unit
// tests of the layers below the mailbox: a 64 KiB memory per slave, the
// addressing and working-counter rules of ETG.1000.4 for the commands the
// master uses (APRD/APWR, FPRD/FPWR, BRD/BWR, FRMW, LRD/LWR/LRW through the
// FMMUs), AL control -> AL status with injectable refusals, and the SII
// read command. The real tests run on the simulated slaves (ethercat_sim).
#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <span>
#include <vector>

#include "gearshift/ethercat/frame.hpp"
#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat/transport.hpp"
#include "gearshift/ethercat/wire.hpp"
#include "gearshift/ethercat_master/monotonic_sleep.hpp"

namespace gearshift::ethercat::master::fake {

struct FakeSlave {
  std::vector<std::uint8_t> memory = std::vector<std::uint8_t>(0x10000, 0);
  std::vector<std::uint8_t> sii;                 // the EEPROM image, read by word address
  std::map<std::uint8_t, std::uint16_t> refuse;  // requested state -> AL status code
  bool answering = true;
  bool eight_byte_reads = true;  // the EEPROM status bit 6
  int nack_reads = 0;            // read commands answered with a missing acknowledge
  int eeprom_busy_polls = 0;     // reads of 0x0502 that still show busy after a command
  int busy_left = 0;

  std::uint16_t u16(std::uint16_t address) const { return load_le16(memory.data() + address); }
  void set_u16(std::uint16_t address, std::uint16_t value) {
    store_le16(memory.data() + address, value);
  }
};

class FakeChain final : public FrameProcessor {
 public:
  explicit FakeChain(std::size_t count) : slaves(count) {
    for (FakeSlave& slave : slaves) {
      slave.set_u16(reg::kAlStatus, static_cast<std::uint16_t>(AlState::init));
      slave.set_u16(reg::kFeatures, kFeatureDistributedClocks);
      slave.set_u16(reg::kEepromControl, eeprom::kReadSize8Bytes);
    }
  }

  std::vector<FakeSlave> slaves;
  bool returns_frames = true;
  std::size_t frames = 0;

  bool process_frame(std::span<std::uint8_t> frame, std::int64_t /*now_ns*/) noexcept override {
    ++frames;
    if (!returns_frames) {
      return false;
    }
    DatagramList list;
    if (parse_frame(frame, list) != FrameError::none) {
      return false;
    }
    for (FakeSlave& slave : slaves) {
      for (DatagramView datagram : list) {
        process(slave, datagram);
      }
    }
    mark_frame_processed(frame);
    return true;
  }

 private:
  static void bump(DatagramView d, int by) {
    d.set_working_counter(static_cast<std::uint16_t>(d.working_counter() + by));
  }

  void write_side_effects(FakeSlave& s, std::uint16_t address, std::size_t length) {
    if (address <= reg::kAlControl && reg::kAlControl < address + length) {
      const std::uint16_t control = s.u16(reg::kAlControl);
      const auto requested = static_cast<std::uint8_t>(control & kAlStateMask);
      std::uint16_t status = s.u16(reg::kAlStatus);
      if ((control & kAlErrorFlag) != 0) {
        status = static_cast<std::uint16_t>(status & ~kAlErrorFlag);
      }
      const auto found = s.refuse.find(requested);
      if (found != s.refuse.end()) {
        status = static_cast<std::uint16_t>((status & kAlStateMask) | kAlErrorFlag);
        s.set_u16(reg::kAlStatusCode, found->second);
      } else if (requested != 0) {
        status = requested;
        s.set_u16(reg::kAlStatusCode, 0);
      }
      s.set_u16(reg::kAlStatus, status);
    }
    if (address <= reg::kEepromControl && reg::kEepromControl < address + length) {
      const std::uint16_t control = s.u16(reg::kEepromControl);
      const std::uint16_t size = s.eight_byte_reads ? eeprom::kReadSize8Bytes : 0;
      if ((control & eeprom::kCommandMask) == eeprom::kCommandRead && s.nack_reads > 0) {
        --s.nack_reads;
        s.set_u16(reg::kEepromControl, size | eeprom::kErrorAcknowledge);
        return;
      }
      if ((control & eeprom::kCommandMask) == eeprom::kCommandRead) {
        const std::uint32_t word = load_le32(s.memory.data() + reg::kEepromAddress);
        for (std::size_t i = 0; i < 8; ++i) {
          const std::size_t byte = word * 2 + i;
          s.memory[reg::kEepromData + i] = byte < s.sii.size() ? s.sii[byte] : 0xFF;
        }
        s.busy_left = s.eeprom_busy_polls;
      }
      s.set_u16(reg::kEepromControl, size);
    }
  }

  void read_side_effects(FakeSlave& s, std::uint16_t address, std::span<std::uint8_t> data) {
    if (address == reg::kEepromControl && s.busy_left > 0) {
      --s.busy_left;
      data[1] = static_cast<std::uint8_t>(data[1] | (eeprom::kBusy >> 8));
    }
  }

  void access(FakeSlave& s, DatagramView d, bool read, bool write, bool or_read) {
    const std::uint16_t address = d.ado();
    std::span<std::uint8_t> data = d.data();
    if (address + data.size() > s.memory.size()) {
      return;
    }
    if (read) {
      for (std::size_t i = 0; i < data.size(); ++i) {
        data[i] = or_read ? static_cast<std::uint8_t>(data[i] | s.memory[address + i])
                          : s.memory[address + i];
      }
      read_side_effects(s, address, data);
      bump(d, 1);
    }
    if (write) {
      std::copy(data.begin(), data.end(), s.memory.begin() + address);
      write_side_effects(s, address, data.size());
      bump(d, 1);
    }
  }

  void logical(FakeSlave& s, DatagramView d) {
    const std::uint32_t start = d.logical_address();
    std::span<std::uint8_t> data = d.data();
    bool wrote = false;
    bool read = false;
    for (unsigned n = 0; n < 4; ++n) {
      const auto record = FmmuRecord::decode(std::span<const std::uint8_t, kFmmuBytes>(
          s.memory.data() + fmmu_register(n), kFmmuBytes));
      if ((record.activate & 1) == 0 || record.length == 0) {
        continue;
      }
      for (std::uint32_t i = 0; i < record.length; ++i) {
        const std::uint32_t logical = record.logical_start + i;
        if (logical < start || logical >= start + data.size()) {
          continue;
        }
        std::uint8_t& byte = data[logical - start];
        std::uint8_t& physical = s.memory[record.physical_start + i];
        if ((record.type & kFmmuTypeWrite) != 0 && d.command() != Command::lrd) {
          physical = byte;
          wrote = true;
        }
        if ((record.type & kFmmuTypeRead) != 0 && d.command() != Command::lwr) {
          byte = physical;
          read = true;
        }
      }
    }
    bump(d, (read ? 1 : 0) + (wrote ? 2 : 0));
  }

  void process(FakeSlave& s, DatagramView d) {
    if (!s.answering) {
      if (command_addressing(d.command()) == Addressing::auto_increment ||
          command_addressing(d.command()) == Addressing::broadcast) {
        d.set_adp(static_cast<std::uint16_t>(d.adp() + 1));
      }
      return;
    }
    const std::uint16_t station = s.u16(reg::kStationAddress);
    switch (d.command()) {
      case Command::aprd:
      case Command::apwr:
        if (d.adp() == 0) {
          access(s, d, d.command() == Command::aprd, d.command() == Command::apwr, false);
        }
        d.set_adp(static_cast<std::uint16_t>(d.adp() + 1));
        break;
      case Command::fprd:
      case Command::fpwr:
        if (d.adp() == station) {
          access(s, d, d.command() == Command::fprd, d.command() == Command::fpwr, false);
        }
        break;
      case Command::brd:
      case Command::bwr:
        access(s, d, d.command() == Command::brd, d.command() == Command::bwr, true);
        d.set_adp(static_cast<std::uint16_t>(d.adp() + 1));
        break;
      case Command::frmw:
        access(s, d, d.adp() == station, d.adp() != station, false);
        break;
      case Command::lrd:
      case Command::lwr:
      case Command::lrw:
        logical(s, d);
        break;
      default:
        break;
    }
  }
};

// A transport whose frames never come back: receive() sleeps until the
// deadline (as a socket would) and records every deadline it was given.
class SilentTransport final : public Transport {
 public:
  TransportStatus send(std::span<const std::uint8_t> /*frame*/) noexcept override {
    ++sent;
    return TransportStatus::ok;
  }
  ReceiveResult receive(std::span<std::uint8_t> /*buffer*/,
                        std::int64_t deadline_ns) noexcept override {
    latest_deadline_ns = std::max(latest_deadline_ns, deadline_ns);
    sleep_until_ns(deadline_ns);
    return {TransportStatus::timeout, 0};
  }
  std::size_t sent = 0;
  std::int64_t latest_deadline_ns = 0;
};

}  // namespace gearshift::ethercat::master::fake
