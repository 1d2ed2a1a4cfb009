// One simulated EtherCAT slave controller (ESC): its register and process
// RAM space and what it does to each datagram that passes it (Beckhoff,
// "EtherCAT Slave Controller", Section I "Technology" and Section II
// "Register Description"; ETG.1000.4):
// - addressing: APxx (increments ADP, addressed when it was 0), FPxx
//   (station address 0x0010 or, when enabled in DL control 0x0103 bit 0,
//   the alias 0x0012), Bxx (every slave, ADP incremented, BRD ORs its data),
//   Lxx through the FMMUs, ARMW/FRMW (the addressed slave reads, every
//   other slave writes);
// - the working counter: +1 read, +1 write, ReadWrite +1 read / +2 write,
//   and an access counts only where the memory was accessible (a full
//   write mailbox, an empty read mailbox, a SyncManager the application
//   deactivated, a direction the SyncManager does not allow, memory that
//   does not exist);
// - register write protection (read-only registers keep their value; the
//   write still counts, as the register area always answers);
// - SyncManagers in mailbox mode (full after the last byte is written,
//   empty after the last byte is read, repeat request) and in buffered
//   mode; the SM watchdog; the SII EEPROM interface; the DC unit.
//
// The application (the slave's firmware, SimulatedSlave) reaches the ESC
// through the PDI-side functions below, after each frame. Everything runs
// without allocation after construction.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "gearshift/ethercat/frame.hpp"
#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat_sim/dc_unit.hpp"
#include "gearshift/ethercat_sim/sii_eeprom.hpp"

namespace gearshift::ethercat::sim {

constexpr std::uint16_t kProcessRamStart = 0x1000;
constexpr unsigned kMaxSyncManagers = 16;
constexpr unsigned kMaxFmmus = 16;

struct EscConfig {
  // ESC type register 0x0000. Assumption: 0x11, the value an ET1100
  // reports; masters print it, none here depends on it.
  std::uint8_t esc_type = 0x11;
  std::uint8_t esc_revision = 0x02;
  std::uint8_t fmmu_count = 8;  // ET1100: 8 FMMUs, 8 SyncManagers, 8 KiB RAM
  std::uint8_t sm_count = 8;
  std::uint32_t ram_bytes = 8 * 1024;  // process RAM from 0x1000
  bool distributed_clocks = true;
  // Local clock: reads (frame time + offset) at the first frame, then runs
  // `drift_ppm` fast (positive) or slow.
  std::int64_t clock_offset_ns = 0;
  double drift_ppm = 0.0;
  // The EEPROM image (words little-endian); word 4 is the station alias
  // the ESC loads at power-on.
  std::vector<std::uint8_t> sii_image;
  std::int64_t eeprom_busy_ns = 20'000;
  bool eeprom_8_byte_reads = true;
};

// Where and when a frame meets this ESC, in the chain's (global) time.
struct FrameTiming {
  std::int64_t arrival_ns = 0;       // start of frame at port 0
  bool port1_open = false;           // a live slave behind this one
  std::int64_t port1_return_ns = 0;  // the frame back at port 1 (if open)
};

struct EscCounters {
  std::uint64_t frames = 0;
  std::uint64_t datagrams_addressed = 0;
  std::uint64_t refused_accesses = 0;  // addressed, but the memory was not accessible
  std::uint64_t watchdog_expiries = 0;
};

class Esc {
 public:
  explicit Esc(EscConfig config);
  Esc(const Esc&) = delete;
  Esc& operator=(const Esc&) = delete;

  // Registers and RAM to their reset values, as after power-up (the local
  // clock keeps running: it is the ESC's oscillator).
  void power_on_reset() noexcept;

  // ----- EtherCAT side, per frame: begin_frame, process each datagram, end_frame.
  void begin_frame(const FrameTiming& timing) noexcept;
  // Processes one datagram in place: data, ADP, IRQ and working counter.
  void process(DatagramView datagram) noexcept;
  void end_frame() noexcept;
  // Time-driven work without a frame (watchdog, EEPROM, SYNC0).
  void advance(std::int64_t now_ns) noexcept;

  // ----- PDI side (the application).
  // The AL control value the master wrote since the last call.
  std::optional<std::uint16_t> take_al_control() noexcept;
  void set_al_status(AlState state, bool error, std::uint16_t code) noexcept;
  AlState al_state() const noexcept;
  bool al_error() const noexcept;
  std::uint16_t al_status_code() const noexcept;

  SyncManagerRecord sync_manager(unsigned n) const noexcept;
  // Enabled by the master with a length of at least 2 (Section II Table 90).
  bool sm_active(unsigned n) const noexcept;
  FmmuRecord fmmu(unsigned n) const noexcept;
  std::uint8_t fmmu_count() const noexcept { return config_.fmmu_count; }
  // The application deactivates a SyncManager (0x0807 bit 0): ECAT
  // accesses to its area are then refused and not counted.
  void set_sm_pdi_deactivated(unsigned n, bool deactivated) noexcept;
  bool sm_pdi_deactivated(unsigned n) const noexcept;
  // Empties a SyncManager's buffer state (mailbox not full, no event).
  void reset_sm_state(unsigned n) noexcept;

  // Mailbox written by the master (SM0): the message while full.
  bool mailbox_full(unsigned n) const noexcept;
  std::span<const std::uint8_t> sm_area(unsigned n) const noexcept;
  // The application has read the mailbox: it is empty again.
  void release_mailbox(unsigned n) noexcept;
  // Mailbox read by the master (SM1): writes a message (padded with zeros
  // to the SyncManager's length) and marks it full; false while full.
  bool post_mailbox(unsigned n, std::span<const std::uint8_t> message) noexcept;
  // The master toggled the repeat request bit (0x0806 bit 1) since the
  // last call; acknowledge_repeat copies it to the repeat ack (0x0807 bit 1).
  bool take_repeat_request(unsigned n) noexcept;
  void acknowledge_repeat(unsigned n) noexcept;

  // Buffered SyncManagers: the master wrote (or read) the whole buffer
  // since the last call.
  bool take_buffer_written(unsigned n) noexcept;
  bool take_buffer_read(unsigned n) noexcept;
  // PDI access to RAM (outputs read, inputs written), no SM rules.
  void pdi_write(std::uint16_t address, std::span<const std::uint8_t> bytes) noexcept;
  std::span<const std::uint8_t> pdi_read(std::uint16_t address, std::size_t length) const noexcept;

  // The SM watchdog expired since the last call.
  bool take_watchdog_expired() noexcept;
  bool watchdog_expired() const noexcept { return watchdog_expired_; }
  // Fault injection: SM writes no longer trigger the watchdog.
  void freeze_watchdog(bool frozen) noexcept { watchdog_frozen_ = frozen; }
  // The watchdog time from 0x0400 and 0x0420; 0 when disabled.
  std::int64_t watchdog_time_ns() const noexcept;

  std::uint16_t station_address() const noexcept;
  DcUnit& dc() noexcept { return dc_; }
  const DcUnit& dc() const noexcept { return dc_; }
  const SiiEeprom& eeprom() const noexcept { return eeprom_; }
  SiiEeprom& eeprom() noexcept { return eeprom_; }
  const EscCounters& counters() const noexcept { return counters_; }
  const EscConfig& config() const noexcept { return config_; }
  std::int64_t frame_time_ns() const noexcept { return timing_.arrival_ns; }
  // The whole address space (registers 0x0000-0x0FFF, then RAM), for tests.
  std::span<const std::uint8_t> memory() const noexcept { return memory_; }

 private:
  struct SmState {
    bool full = false;
    bool pdi_deactivated = false;
    bool repeat_ack = false;
    bool repeat_event = false;
    bool written_event = false;
    bool read_event = false;
    bool ever_written = false;
    bool ecat_event = false;  // IRQ towards the master (mailbox ready, buffer consumed)
  };
  struct AccessResult {
    bool read = false;
    bool wrote = false;
  };

  AccessResult access(std::uint32_t address, std::span<std::uint8_t> data, bool read, bool write,
                      bool or_read) noexcept;
  AccessResult access_registers(std::uint32_t begin, std::uint32_t end,
                                std::span<std::uint8_t> data, std::uint32_t data_offset, bool read,
                                bool write, bool or_read) noexcept;
  AccessResult access_sm_area(unsigned n, std::uint32_t begin, std::uint32_t end,
                              std::span<std::uint8_t> data, std::uint32_t data_offset, bool read,
                              bool write, bool or_read) noexcept;
  void write_register_byte(std::uint32_t address, std::uint8_t value) noexcept;
  void after_register_write(std::uint32_t begin, std::uint32_t end) noexcept;
  void refresh_registers_for_read(std::uint32_t begin, std::uint32_t end) noexcept;
  bool register_writable(std::uint32_t address) const noexcept;
  AccessResult process_logical(DatagramView datagram, bool read, bool write) noexcept;
  int find_sm(std::uint32_t address, std::uint32_t& area_end,
              std::uint32_t& next_start) const noexcept;
  void update_sm_registers(unsigned n) noexcept;
  void clear_buffer_state(unsigned n) noexcept;
  bool take_event(unsigned n, bool SmState::*event) noexcept;
  void trigger_watchdog() noexcept;
  void update_time_driven(std::int64_t now_ns) noexcept;
  std::uint64_t system_time_now() const noexcept;
  std::uint16_t irq_bits() const noexcept;

  EscConfig config_;
  std::vector<std::uint8_t> memory_;
  std::uint32_t memory_end_ = 0;
  DcUnit dc_;
  SiiEeprom eeprom_;
  std::array<SmState, kMaxSyncManagers> sm_{};
  // The activate byte as last handled, to see enable and repeat toggles.
  std::array<std::uint8_t, kMaxSyncManagers> sm_activate_shadow_{};
  FrameTiming timing_{};

  bool al_control_pending_ = false;
  bool al_event_ = false;
  // 0x0910 written in this frame: the bytes and which of them.
  std::array<std::uint8_t, 8> system_time_written_{};
  std::uint8_t system_time_written_mask_ = 0;
  bool latch_pending_ = false;           // 0x0900 written in this datagram
  bool eeprom_control_written_ = false;  // 0x0502 accepted in this datagram

  bool watchdog_armed_ = false;
  bool watchdog_expired_ = false;
  bool watchdog_expired_event_ = false;
  bool watchdog_frozen_ = false;
  std::int64_t watchdog_trigger_ns_ = 0;

  EscCounters counters_{};
};

}  // namespace gearshift::ethercat::sim
