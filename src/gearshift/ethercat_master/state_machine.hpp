// The EtherCAT state machine (ESM) seen from the master: AL state changes of
// one slave or of all, as ETG.1000.6 6.4 describes them. Write AL control
// (0x0120), poll AL status (0x0130) until the state is reached or a timeout;
// on the error flag read the AL status code (0x0134), acknowledge it (AL
// control = the current state | 0x10) and throw an Error with the code and
// its text: "slave 1 (0x1002): PREOP -> SAFEOP refused: AL status 0x001D
// invalid output configuration".
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat_master/error.hpp"
#include "gearshift/ethercat_master/link.hpp"

namespace gearshift::ethercat::master {

struct AlStatus {
  AlState state = AlState::none;
  bool error = false;      // the error flag (bit 4)
  std::uint16_t code = 0;  // AL status code, read when the error flag is set
};

// "SAFEOP", "SAFEOP+ERR 0x001B sync manager watchdog".
std::string describe(const AlStatus& status);

struct StateChangeSettings {
  // SOEM and IgH allow a state change 2 s (EC_TIMEOUTSTATE) before they give up.
  std::int64_t timeout_ns = 2'000'000'000;
  // Between two polls of AL status (a real slave takes ms to switch; the
  // simulated ones answer at once).
  std::int64_t poll_interval_ns = 200'000;
};

class StateMachine {
 public:
  explicit StateMachine(Link& link, StateChangeSettings settings = {}) noexcept
      : link_(link), settings_(settings) {}

  // AL status of a slave (and its code when the error flag is set).
  AlStatus status(const SlaveAddress& slave);
  // Requests `target` and waits for it; throws Error on a refusal (after
  // acknowledging it) or a timeout. A pending error flag is acknowledged with
  // the request (AL control = target | 0x10).
  void change(const SlaveAddress& slave, AlState target);
  // The same for several slaves at once: every request is written first, then
  // all are polled together. The error names the first slave that failed.
  void change_all(std::span<const SlaveAddress> slaves, AlState target);
  // Writes AL control = the slave's current state | acknowledge.
  void acknowledge(const SlaveAddress& slave, const AlStatus& current);

  const StateChangeSettings& settings() const noexcept { return settings_; }

 private:
  void request(const SlaveAddress& slave, AlState target, const AlStatus& current);
  // True when reached; throws on a refusal.
  bool check(const SlaveAddress& slave, AlState from, AlState target);

  Link& link_;
  StateChangeSettings settings_;
};

}  // namespace gearshift::ethercat::master
