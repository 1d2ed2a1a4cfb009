// Distributed clocks, set up by the master before SAFEOP (ETG.1000.4 and
// the Beckhoff ESC datasheet Section I chapter 9, Section II 0x0900-0x09FF):
//  1. propagation delays: one BWR of 0x0900 latches every port's receive
//     time; with port 0 towards the master and port 1 to the next slave of a
//     line, the time a frame spends below slave i is t1 - t0 (0 for the last
//     slave), and with equal forward and return times the delay from the
//     reference (the first DC slave) to slave i is half the difference of the
//     two (written to 0x0928);
//  2. offsets: 0x0920 = master time at the latch + delay - the slave's local
//     receive time (0x0918), so that every slave's system time is the
//     master's time (ns since 2000-01-01);
//  3. static drift compensation: a burst of FRMW of 0x0910 at the reference
//     (every other slave's clock control loop locks to it), then wait until
//     every slave's |0x092C| is below a bound, with a timeout;
//  4. SYNC0: AssignActivate (0x0980) off, the cycle time 0x09A0, a start
//     time 0x0990 aligned to the cycle some time ahead of the slave's system
//     time, then AssignActivate (0x0300: cyclic unit and SYNC0).
// The continuous compensation is the per-cycle FRMW of the cyclic exchange.
// Assumptions: the slaves form a line (port 0 in, port 1 out, in position
// order); the master does not lock its own cycle to the reference clock.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "gearshift/ethercat_master/link.hpp"

namespace gearshift::ethercat::master {

// 0x092C "system time difference": bit 31 set when the local copy of the
// system time is smaller than the received one, bits 0-30 the magnitude
// (Beckhoff ESC datasheet Section II, 0x092C).
constexpr std::int64_t decode_system_time_difference(std::uint32_t raw) noexcept {
  const auto magnitude = static_cast<std::int64_t>(raw & 0x7FFF'FFFFU);
  return (raw & 0x8000'0000U) != 0 ? -magnitude : magnitude;
}

// CLOCK_REALTIME in ns since 2000-01-01, the DC epoch.
std::int64_t dc_master_time_now_ns() noexcept;

struct DcSettings {
  // FRMWs of the static drift compensation before the wait.
  int static_drift_frames = 1000;
  // The wait: every |system time difference| below the bound (IgH waits for
  // 10 us; the ESCs settle well below 1 us) within the timeout.
  std::int64_t sync_bound_ns = 1'000;
  std::int64_t sync_timeout_ns = 2'000'000'000;
  // SYNC0's first pulse at least this far ahead of the system time when the
  // start time is written (the public masters use 100 ms).
  std::int64_t sync0_lead_ns = 100'000'000;
  // The master's time in ns since 2000-01-01 (a test gives its own clock).
  std::function<std::int64_t()> master_time_ns = dc_master_time_now_ns;
};

struct DcSlaveReport {
  SlaveAddress slave{};
  std::int64_t delay_ns = 0;       // written to 0x0928
  std::int64_t offset_ns = 0;      // written to 0x0920
  std::int64_t difference_ns = 0;  // 0x092C after the static drift compensation
  bool sync0 = false;
  std::uint64_t sync0_start_ns = 0;  // system time of the first SYNC0 pulse
  std::uint32_t sync0_cycle_ns = 0;
};

class DistributedClock {
 public:
  // `dc_slaves`: the slaves with DC, by position (the first is the
  // reference); `last_position`: the last slave of the line.
  DistributedClock(Link& link, const std::vector<SlaveAddress>& dc_slaves,
                   std::uint16_t last_position, DcSettings settings = {});

  bool empty() const noexcept { return reports_.empty(); }
  const SlaveAddress& reference() const { return reports_.front().slave; }

  // Steps 1 and 2.
  void measure_delays_and_offsets();
  // Step 3; throws Error naming the slave that does not settle. Without
  // `spread` no FRMW is sent here (the running cycle's FRMW spreads the time).
  void compensate_static_drift(bool spread = true);
  // Step 4 for one slave.
  void start_sync0(const SlaveAddress& slave, std::int64_t cycle_ns, std::int64_t shift_ns,
                   std::uint16_t assign_activate);

  const std::vector<DcSlaveReport>& reports() const noexcept { return reports_; }
  const DcSettings& settings() const noexcept { return settings_; }

 private:
  DcSlaveReport& report_of(const SlaveAddress& slave);
  std::int64_t read_difference(const SlaveAddress& slave);

  Link& link_;
  std::uint16_t last_position_;
  DcSettings settings_;
  std::vector<DcSlaveReport> reports_;
};

}  // namespace gearshift::ethercat::master
