// Non-cyclic datagram transactions: what the bring-up, the SII reader, the
// AL state changes and the mailbox use. One datagram per frame, matched to
// its reply by the datagram index (a reply with another index is a late
// reply of an earlier attempt or a foreign frame: dropped and counted), a
// receive deadline per attempt and a bounded number of attempts.
//
// While the process data runs, the same transactions travel inside the
// cyclic frame instead (CyclicExchange is a DatagramCarrier): then the slaves
// keep receiving valid process data during state changes and SDO transfers,
// and the transport is only ever used by one thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "gearshift/ethercat/frame.hpp"
#include "gearshift/ethercat/transport.hpp"
#include "gearshift/ethercat/wire.hpp"
#include "gearshift/ethercat_master/error.hpp"

namespace gearshift::ethercat::master {

// Datagram indices: the link's transactions use 0x00-0x7F, the cyclic frames
// 0x80-0xFF, so a late reply of one is never taken for the other's.
constexpr std::uint8_t kLinkIndexCount = 0x80;
constexpr std::uint8_t kCyclicIndexFirst = 0x80;

// The 32-bit address field of a datagram: ADP in the low half, ADO in the
// high half (ETG.1000.4, 5.4); a logical address is the whole field.
constexpr std::uint32_t datagram_address(std::uint16_t adp, std::uint16_t ado) noexcept {
  return static_cast<std::uint32_t>(adp) | (static_cast<std::uint32_t>(ado) << 16);
}

enum class CarryStatus : std::uint8_t { replied, no_reply, link_down };

struct CarryResult {
  CarryStatus status = CarryStatus::no_reply;
  std::uint16_t working_counter = 0;
};

// How one datagram reaches the slaves and its reply comes back.
class DatagramCarrier {
 public:
  virtual ~DatagramCarrier() = default;
  // Sends `data` (the reply's data is copied back into it) and waits for the
  // reply until `deadline_ns` (CLOCK_MONOTONIC).
  virtual CarryResult carry(Command command, std::uint32_t address, std::span<std::uint8_t> data,
                            std::int64_t deadline_ns) = 0;
};

struct LinkSettings {
  // Wait for one reply (SOEM's EC_TIMEOUTRET is 2 ms; a veth pair on a loaded
  // 2-core VM answers in well under 1 ms).
  std::int64_t reply_timeout_ns = 2'000'000;
  int attempts = 3;  // sends of one datagram before the transaction fails
};

struct LinkCounters {
  std::uint64_t frames_sent = 0;
  std::uint64_t replies = 0;
  std::uint64_t timeouts = 0;  // attempts that got no reply by their deadline
  std::uint64_t late = 0;      // replies with an index of an earlier transaction: dropped
  std::uint64_t foreign = 0;   // frames that are no reply of this master's: dropped
};

template <typename T>
struct Reading {
  T value{};
  std::uint16_t working_counter = 0;
};

class Link {
 public:
  // `interface_name` only names the bus in messages ("no reply ... on ecm0").
  Link(Transport& transport, std::string interface_name, LinkSettings settings = {});
  Link(const Link&) = delete;
  Link& operator=(const Link&) = delete;

  // One datagram, `data` sent and replaced by the reply's data; returns the
  // working counter. Retries a lost reply; throws Error ("no reply to FPRD
  // 0x0130 of station 0x1001 on ecm0 after 3 attempts", "link down on ecm0").
  std::uint16_t transact(Command command, std::uint32_t address, std::span<std::uint8_t> data);
  // One attempt, no exception for a lost reply or a link down.
  CarryResult try_transact(Command command, std::uint32_t address, std::span<std::uint8_t> data);

  // Typed register access (T = an unsigned integer of 1 to 8 bytes).
  template <typename T>
  Reading<T> brd(std::uint16_t reg) {
    return read<T>(Command::brd, datagram_address(0, reg));
  }
  template <typename T>
  std::uint16_t bwr(std::uint16_t reg, T value) {
    return write<T>(Command::bwr, datagram_address(0, reg), value);
  }
  template <typename T>
  Reading<T> aprd(std::uint16_t position, std::uint16_t reg) {
    return read<T>(Command::aprd, datagram_address(auto_increment_address(position), reg));
  }
  template <typename T>
  std::uint16_t apwr(std::uint16_t position, std::uint16_t reg, T value) {
    return write<T>(Command::apwr, datagram_address(auto_increment_address(position), reg), value);
  }
  template <typename T>
  Reading<T> fprd(std::uint16_t station, std::uint16_t reg) {
    return read<T>(Command::fprd, datagram_address(station, reg));
  }
  template <typename T>
  std::uint16_t fpwr(std::uint16_t station, std::uint16_t reg, T value) {
    return write<T>(Command::fpwr, datagram_address(station, reg), value);
  }
  // Read at `station`, written into every other slave (the DC time spread).
  template <typename T>
  Reading<T> frmw(std::uint16_t station, std::uint16_t reg) {
    return read<T>(Command::frmw, datagram_address(station, reg));
  }

  // Register access of one slave that must answer (working counter 1);
  // throws Error naming the slave otherwise.
  template <typename T>
  T read_register(const SlaveAddress& slave, std::uint16_t reg) {
    std::array<std::uint8_t, sizeof(T)> bytes{};
    read_bytes(slave, reg, bytes);
    return static_cast<T>(load_le(bytes));
  }
  template <typename T>
  void write_register(const SlaveAddress& slave, std::uint16_t reg, T value) {
    std::array<std::uint8_t, sizeof(T)> bytes{};
    store_le(bytes, static_cast<std::uint64_t>(value));
    write_bytes(slave, reg, bytes);
  }
  void read_bytes(const SlaveAddress& slave, std::uint16_t reg, std::span<std::uint8_t> out);
  void write_bytes(const SlaveAddress& slave, std::uint16_t reg,
                   std::span<const std::uint8_t> bytes);

  // Route transactions through `carrier` (the running cyclic exchange), or
  // straight to the transport again with nullptr.
  void set_carrier(DatagramCarrier* carrier) noexcept { carrier_ = carrier; }
  const std::string& interface_name() const noexcept { return interface_name_; }
  const LinkSettings& settings() const noexcept { return settings_; }
  const LinkCounters& counters() const noexcept { return counters_; }

 private:
  template <typename T>
  Reading<T> read(Command command, std::uint32_t address) {
    std::array<std::uint8_t, sizeof(T)> bytes{};
    Reading<T> reading;
    reading.working_counter = transact(command, address, bytes);
    reading.value = static_cast<T>(load_le(bytes));
    return reading;
  }
  template <typename T>
  std::uint16_t write(Command command, std::uint32_t address, T value) {
    std::array<std::uint8_t, sizeof(T)> bytes{};
    store_le(bytes, static_cast<std::uint64_t>(value));
    return transact(command, address, bytes);
  }
  CarryResult carry_direct(Command command, std::uint32_t address, std::span<std::uint8_t> data,
                           std::int64_t deadline_ns);
  void check_single(const SlaveAddress& slave, Command command, std::uint16_t reg,
                    std::uint16_t working_counter) const;

  Transport& transport_;
  std::string interface_name_;
  LinkSettings settings_;
  DatagramCarrier* carrier_ = nullptr;
  LinkCounters counters_{};
  std::uint8_t next_index_ = 0;
  std::array<std::uint8_t, kMaxFrameBytes> tx_{};
  std::array<std::uint8_t, kMaxFrameBytes> rx_{};
  std::array<std::uint8_t, kMaxDatagramDataBytes> scratch_{};
};

// "FPRD 0x0130 of station 0x1001", "BRD 0x0000", "LRW 0x00000000": a
// datagram as messages name it.
std::string describe_datagram(Command command, std::uint32_t address);

}  // namespace gearshift::ethercat::master
