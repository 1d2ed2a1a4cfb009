// Bus-fault supervision of the cyclic exchange: from what each cycle's frame
// brought back, decide whether the bus has failed and name the cause. Runs in
// the cycle: noexcept, no allocation, constant work per cycle.
//
// Causes and their detection latency, in cycles from the first cycle that
// shows the problem to the cycle that latches the fault (k = the configured
// limit, 3 by default):
//   link_down        1  the transport reports the link down on send or receive
//   frames_lost      k  k consecutive cycles without their frame back by the deadline
//   working_counter  k  k consecutive cycles whose LRW working counter differs from
//                       2 x (slaves with outputs) + 1 x (slaves with inputs), while
//                       every slave still answers in OP (otherwise the causes below
//                       name it better)
//   slave_lost       2  the BRD of AL status is answered by fewer slaves than there
//                       are; the next cycle reads each slave's AL status (a probe)
//                       and names the one that does not answer
//   slave_state      2  the BRD of AL status (the OR of every state) is not OP or
//                       has the error flag; the probe names the slave, its state and
//                       AL status code
//   sm_watchdog      2  as slave_state, when the slave's code is 0x001B (the slave's
//                       own watchdog time, 100 ms by default, runs before that)
//   dc_drift         k x D  one slave's |system time difference| (0x092C) above the
//                       bound in k consecutive readings; the readings rotate over
//                       the D DC slaves other than the reference, so one slave is
//                       read every D cycles (D = 1 for two DC slaves)
// A cycle whose frame is lost delays the causes that need a returned frame by
// that cycle. Only the first cause is latched; it stays until clear().
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "gearshift/ethercat_master/diagnostics.hpp"
#include "gearshift/ethercat_master/scan.hpp"

namespace gearshift::ethercat::master {

struct SupervisionSettings {
  int lost_frames_limit = 3;
  int wkc_mismatch_limit = 3;
  int dc_drift_limit = 3;
  std::int64_t dc_drift_bound_ns = 10'000;
};

// One slave's AL status as a probe read it (FPRD 0x0130, 6 bytes).
struct ProbeResult {
  bool answered = false;
  std::uint16_t al_status = 0;
  std::uint16_t al_status_code = 0;
};

// What one cycle's frame brought back.
struct CycleObservation {
  std::uint64_t cycle = 0;
  bool link_down = false;
  bool returned = false;  // the cycle's frame came back in time
  bool has_lrw = false;
  std::uint16_t lrw_working_counter = 0;
  std::uint16_t brd_working_counter = 0;
  std::uint16_t brd_al_status = 0;  // the OR of every answering slave's AL status
  bool probed = false;              // the frame carried a probe of every slave
  std::array<ProbeResult, kMaxSlaves> probes{};
  int dc_position = -1;  // the slave whose 0x092C was read, -1 for none
  bool dc_answered = false;
  std::int64_t dc_deviation_ns = 0;
};

class BusSupervisor {
 public:
  BusSupervisor() noexcept = default;
  BusSupervisor(std::size_t slave_count, const std::array<std::uint16_t, kMaxSlaves>& stations,
                std::uint16_t expected_lrw_working_counter, SupervisionSettings settings) noexcept;

  // Faults are latched only while armed (the bus in OP); the counts of
  // consecutive cycles start over when it is armed.
  void set_armed(bool armed) noexcept;
  bool armed() const noexcept { return armed_; }

  void observe(const CycleObservation& observation) noexcept;
  // The next cycle should carry a probe of every slave's AL status.
  bool wants_probe() const noexcept { return probe_wanted_; }

  bool faulted() const noexcept { return fault_.cause != BusFault::none; }
  const FaultReport& fault() const noexcept { return fault_; }
  // The explicit recovery: forget the fault and every count.
  void clear() noexcept;

  const SupervisionSettings& settings() const noexcept { return settings_; }

 private:
  void latch(BusFault cause, const CycleObservation& observation, int position) noexcept;
  void reset_counts() noexcept;
  // True when a probe named a slave (and latched the fault).
  bool judge_probe(const CycleObservation& observation) noexcept;

  std::size_t slave_count_ = 0;
  std::array<std::uint16_t, kMaxSlaves> stations_{};
  std::uint16_t expected_lrw_ = 0;
  SupervisionSettings settings_{};
  bool armed_ = false;
  bool probe_wanted_ = false;
  int lost_in_a_row_ = 0;
  int mismatches_in_a_row_ = 0;
  std::array<int, kMaxSlaves> drift_in_a_row_{};
  FaultReport fault_{};
};

}  // namespace gearshift::ethercat::master
