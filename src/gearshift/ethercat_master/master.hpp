// The EtherCAT master as an application uses it:
//
//   RawSocketTransport transport(...);          // or an InProcessTransport
//   master::Master bus(transport, "ecm0");
//   for (const master::SlaveInfo& s : bus.scan()) { ... }   // identity, state
//   bus.configure(config);                       // optional: PDOs, startup SDOs, DC
//   bus.bring_up_to(AlState::op);                // each step timed and reported
//   master::CycleRunner runner(bus.cyclic(), {.rate_hz = 4000});
//   runner.start(&hook);  ...  runner.stop();    // the bus cycle on its own thread
//   bus.shutdown();                              // outputs zero, OP -> ... -> INIT
//
// The master's own calls (scan, sdo, configure, bring_up_to, recover,
// shutdown) come from one thread. Once the process data runs (SAFEOP and
// above), their datagrams travel inside the cyclic frame, so they may be made
// while a CycleRunner runs the cycles, and the slaves keep receiving process
// data meanwhile. Every failure of the bring-up throws master::Error with a
// one-line message naming the slave, the step and the codes. A CycleRunner
// on cyclic() must be stopped before the Master is destroyed or scans again.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat/sii.hpp"
#include "gearshift/ethercat/transport.hpp"
#include "gearshift/ethercat_master/bus_supervisor.hpp"
#include "gearshift/ethercat_master/cycle_runner.hpp"
#include "gearshift/ethercat_master/cyclic_exchange.hpp"
#include "gearshift/ethercat_master/distributed_clock.hpp"
#include "gearshift/ethercat_master/link.hpp"
#include "gearshift/ethercat_master/mailbox_client.hpp"
#include "gearshift/ethercat_master/process_image.hpp"
#include "gearshift/ethercat_master/scan.hpp"
#include "gearshift/ethercat_master/sdo_client.hpp"
#include "gearshift/ethercat_master/sii_reader.hpp"
#include "gearshift/ethercat_master/slave_config.hpp"
#include "gearshift/ethercat_master/state_machine.hpp"

namespace gearshift::ethercat::master {

struct SlaveInfo {
  std::uint16_t position = 0;
  std::uint16_t station_address = 0;
  SiiInfo sii{};  // identity, name, mailboxes, protocols, SyncManagers
  EscInfo esc{};  // ESC features (DC support)
  AlStatus al{};  // as the scan found it

  SlaveAddress address() const noexcept { return {position, station_address}; }
  bool has_coe() const noexcept;
};

struct BusConfig {
  // By position; positions past the end get SlaveConfig{} (the slave's own
  // PDO mapping read back, SYNC0 when it has DC).
  std::vector<SlaveConfig> slaves;
  std::int64_t cycle_time_ns = 1'000'000;  // the bus cycle and SYNC0's cycle
  std::int64_t receive_window_ns = 0;      // 0: 3/4 of the cycle
  SupervisionSettings supervision{};
  DcSettings dc{};
};

struct MasterSettings {
  LinkSettings link{};
  StateChangeSettings state_change{};
  SiiReadSettings sii{};
  MailboxSettings mailbox{};
  // Process-data frames that must come back in SAFEOP before OP is asked
  // for (the slaves check for valid outputs on SAFEOP -> OP).
  int frames_before_op = 10;
  // Called after every bring-up step (for a progress display).
  std::function<void(const struct BringUpStep&)> on_step;
};

struct BringUpStep {
  std::string name;  // "INIT -> PREOP", "PDO mapping", ...
  std::int64_t duration_ns = 0;
  std::string detail;  // states and AL codes reached, sizes, counts
};

struct BringUpReport {
  std::vector<BringUpStep> steps;
  std::int64_t total_ns = 0;
  AlState reached = AlState::none;
};

class Master {
 public:
  // `interface_name` names the bus in messages ("no slave answered on ecm0").
  Master(Transport& transport, std::string interface_name, MasterSettings settings = {});
  ~Master();
  Master(const Master&) = delete;
  Master& operator=(const Master&) = delete;

  // Resets the bus to INIT, assigns station addresses and reads every SII.
  const std::vector<SlaveInfo>& scan();
  const std::vector<SlaveInfo>& slaves() const noexcept { return slaves_; }

  // Stores the configuration (checked against the scanned slaves: count,
  // expected identities, DC where SYNC0 is required); used by the next
  // bring_up_to(SAFEOP or OP).
  void configure(BusConfig config);
  const BusConfig& config() const noexcept { return config_; }

  // Brings every slave up (or down) to `target`, scanning first if needed.
  BringUpReport bring_up_to(AlState target);
  // The state the master brought the bus to (NONE before the scan).
  AlState state() const noexcept { return state_; }

  // The SDO client of a slave with CoE (the bus is brought to PREOP first
  // if it is below).
  SdoClient& sdo(std::size_t position);
  // CoE emergencies a slave sent since the start.
  const std::deque<ReceivedEmergency>& emergencies(std::size_t position);

  // The cyclic exchange (exists from SAFEOP on).
  CyclicExchange& cyclic();
  bool has_cyclic() const noexcept { return exchange_ != nullptr; }

  // After a bus fault, and only when called: checks that every slave
  // answers, acknowledges their errors, sets up again what a slave lost (a
  // slave found below SAFEOP takes the whole bus through the configuration
  // again; one that lost its station address, after a power cycle, has the
  // bus scanned again and must be the same slave), and brings the bus back
  // to OP with zero outputs. Throws Error when the bus cannot be recovered
  // (the fault then stays latched, the outputs zero). Returns the steps.
  BringUpReport recover();
  // Zero outputs, then OP -> SAFEOP -> PREOP -> INIT; every step is tried
  // (a slave that refuses one does not keep the others up) and the first
  // error is thrown at the end.
  void shutdown();

  // Every slave's AL status now.
  std::vector<AlStatus> read_states();
  const std::vector<DcSlaveReport>& dc_reports() const noexcept;

  Link& link() noexcept { return link_; }

 private:
  class StepTimer;
  SlaveConfig config_of(std::size_t position) const;
  std::vector<SlaveAddress> addresses() const;
  std::string describe_states();
  void require_scanned() const;
  void to_preop(BringUpReport& report);
  void to_safeop(BringUpReport& report, bool reuse_exchange);
  void to_op(BringUpReport& report);
  // Step by step down; `best_effort` tries every step and throws the first
  // error at the end (shutdown).
  void down_to(AlState target, BringUpReport& report, bool best_effort);
  void configure_slave_process_data(std::size_t position, std::vector<SlavePdoPlan>& plans);

  Transport& transport_;
  MasterSettings settings_;
  Link link_;
  StateMachine states_;
  std::vector<SlaveInfo> slaves_;
  std::vector<std::unique_ptr<MailboxClient>> mailboxes_;  // null for slaves without CoE
  std::vector<std::unique_ptr<SdoClient>> sdos_;
  BusConfig config_{};
  bool configured_ = false;
  std::unique_ptr<DistributedClock> dc_;
  std::unique_ptr<CyclicExchange> exchange_;
  AlState state_ = AlState::none;
};

}  // namespace gearshift::ethercat::master
