// What the cyclic exchange tells the application, the dashboard and the CLI
// each cycle: frames sent, returned, lost and late, working-counter
// mismatches, round trips, per slave the AL state and status code and the
// DC deviation, and the latched bus fault. A plain value (no pointers, no
// allocation), published each cycle through core/triple_buffer.hpp so a
// reader never blocks the bus cycle.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat_master/scan.hpp"

namespace gearshift::ethercat::master {

// The bus faults the supervision names (bus_supervisor.hpp gives each one's
// detection latency). Latched until an explicit recovery.
enum class BusFault : std::uint8_t {
  none,
  link_down,        // the transport reports no link
  frames_lost,      // k consecutive cycles without a reply
  working_counter,  // k consecutive LRW working-counter mismatches
  slave_lost,       // a slave no longer answers (named by position)
  slave_state,      // a slave left OP (its AL state and status code)
  sm_watchdog,      // a slave left OP with AL status code 0x001B
  dc_drift,         // |system time difference| above the bound for k readings
};

// "none", "link_down", "frames_lost", ... (the names above).
std::string_view bus_fault_name(BusFault fault) noexcept;

struct FaultReport {
  BusFault cause = BusFault::none;
  std::uint64_t cycle = 0;     // the cycle that latched it, counted like BusDiagnostics::cycles
  std::int16_t position = -1;  // the slave named, -1 when none
  std::uint16_t station = 0;
  AlState state = AlState::none;  // slave_state, sm_watchdog
  bool error_flag = false;
  std::uint16_t al_status_code = 0;
  std::uint16_t working_counter = 0;           // working_counter: the last one seen ...
  std::uint16_t expected_working_counter = 0;  // ... and the expected one
  std::int64_t dc_deviation_ns = 0;            // dc_drift
};

// One line: "slave_state: slave 1 (0x1002) in SAFEOP+ERR, AL status 0x001B
// sync manager watchdog (cycle 812)". Not for the cycle (it allocates).
std::string describe(const FaultReport& fault);

struct SlaveDiagnostics {
  std::uint16_t station = 0;
  bool answering = true;
  AlState state = AlState::none;
  bool error_flag = false;
  std::uint16_t al_status_code = 0;
  bool dc = false;                       // a DC slave other than the reference
  std::int64_t dc_deviation_ns = 0;      // last system time difference (signed)
  std::int64_t dc_deviation_ns_max = 0;  // largest |difference| since the statistics reset
};

struct RoundTripSummary {
  std::uint64_t count = 0;
  std::int64_t last_ns = 0;
  std::int64_t p50_ns = 0;  // refreshed every kSummaryCycles cycles (and on demand)
  std::int64_t p99_ns = 0;
  std::int64_t max_ns = 0;
};

struct BusDiagnostics {
  // Percentiles of the round trip are recomputed this often (walking the
  // histogram each cycle would cost more than the exchange itself).
  static constexpr std::uint64_t kSummaryCycles = 1024;

  std::uint64_t cycles = 0;
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_returned = 0;
  // Cycles whose frame was not back by the cycle's receive deadline: the
  // cycle ran without fresh inputs. Each such frame is either late or lost.
  std::uint64_t frames_missed = 0;
  // Frames of earlier cycles that arrived after their deadline: dropped
  // (their cycle is over), and counted in frames_missed too.
  std::uint64_t frames_late = 0;
  // The longest run of consecutive missed cycles (what the frames_lost
  // supervision compares with its limit).
  std::uint64_t longest_missed_run = 0;
  std::uint64_t missed_run = 0;  // the current run
  // Frames that never came back at all: missed and not (yet) seen late.
  std::uint64_t frames_lost() const noexcept {
    return frames_missed > frames_late ? frames_missed - frames_late : 0;
  }
  std::uint64_t frames_foreign = 0;  // frames no cycle of this master sent
  // Returned frames in which a datagram's working counter differed from the
  // expected one.
  std::uint64_t wkc_mismatches = 0;
  std::uint16_t lrw_working_counter = 0;
  std::uint16_t expected_lrw_working_counter = 0;
  RoundTripSummary round_trip{};
  std::int64_t dc_deviation_ns_max = 0;  // over every slave
  // The reference clock's system time (ns since 2000-01-01) as the last
  // FRMW returned it; 0 without DC.
  std::uint64_t dc_system_time_ns = 0;
  bool supervised = false;  // the supervision is armed (the bus is in OP)
  bool outputs_held_zero = false;
  FaultReport fault{};
  std::size_t slave_count = 0;
  std::array<SlaveDiagnostics, kMaxSlaves> slaves{};
};

}  // namespace gearshift::ethercat::master
