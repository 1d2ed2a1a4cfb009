#include "gearshift/ethercat_master/master.hpp"

#include <algorithm>
#include <exception>

#include <fmt/format.h>

#include "gearshift/ethercat/mailbox.hpp"

namespace gearshift::ethercat::master {

namespace {

// The watchdog divider's reset value: 25 MHz / (2498 + 2) = a 100 us tick
// (Beckhoff ESC datasheet Section II, 0x0400).
constexpr std::uint16_t kWatchdogDivider100us = 2498;
// A runner that does not run a cycle within this long while the master waits
// for it is stuck.
constexpr std::int64_t kCycleWaitTimeoutNs = 2'000'000'000;
// The least time SAFEOP -> OP waits for valid process data (see to_op()).
constexpr std::int64_t kValidFramesWindowNs = 200'000'000;

std::string join(const std::vector<std::string>& parts) {
  std::string out;
  for (const std::string& part : parts) {
    if (!out.empty()) {
      out += ", ";
    }
    out += part;
  }
  return out;
}

std::string state_change_name(AlState from, AlState to) {
  return fmt::format("{} -> {}", al_state_name(from), al_state_name(to));
}

}  // namespace

bool SlaveInfo::has_coe() const noexcept {
  return (sii.mailbox_protocols & mailbox_protocol::kCoe) != 0 &&
         sii.rx_mailbox.size >= kMinMailboxBytes && sii.tx_mailbox.size >= kMinMailboxBytes;
}

// Times one bring-up step and records it in the report.
class Master::StepTimer {
 public:
  StepTimer(const Master& master, BringUpReport& report, std::string name)
      : master_(master), report_(report), name_(std::move(name)), start_(monotonic_now_ns()) {}
  void done(std::string detail) {
    BringUpStep step{name_, monotonic_now_ns() - start_, std::move(detail)};
    if (master_.settings_.on_step) {
      master_.settings_.on_step(step);
    }
    report_.steps.push_back(std::move(step));
  }

 private:
  const Master& master_;
  BringUpReport& report_;
  std::string name_;
  std::int64_t start_;
};

Master::Master(Transport& transport, std::string interface_name, MasterSettings settings)
    : transport_(transport),
      settings_(std::move(settings)),
      link_(transport, std::move(interface_name), settings_.link),
      states_(link_, settings_.state_change) {}

Master::~Master() { link_.set_carrier(nullptr); }

void Master::require_scanned() const {
  if (state_ == AlState::none) {
    throw Error(fmt::format("the bus on {} has not been scanned", link_.interface_name()));
  }
}

std::vector<SlaveAddress> Master::addresses() const {
  std::vector<SlaveAddress> out;
  out.reserve(slaves_.size());
  for (const SlaveInfo& slave : slaves_) {
    out.push_back(slave.address());
  }
  return out;
}

std::string Master::describe_states() {
  std::vector<std::string> parts;
  for (const SlaveInfo& slave : slaves_) {
    parts.push_back(fmt::format("{} {}", slave_label(slave.address()),
                                describe(states_.status(slave.address()))));
  }
  return join(parts);
}

const std::vector<SlaveInfo>& Master::scan() {
  if (exchange_ != nullptr && exchange_->runner_active()) {
    throw Error("stop the cycle runner before scanning the bus again");
  }
  link_.set_carrier(nullptr);
  exchange_.reset();
  dc_.reset();
  mailboxes_.clear();
  sdos_.clear();
  slaves_.clear();
  state_ = AlState::none;
  const std::vector<ScannedSlave> scanned = scan_bus(link_, states_);
  std::vector<SlaveAddress> dc_slaves;
  for (const ScannedSlave& found : scanned) {
    SlaveInfo info;
    info.position = found.address.position;
    info.station_address = found.address.station;
    info.esc = found.esc;
    info.al = found.al;
    info.sii = SiiReader(link_, found.address, settings_.sii).read();
    if (info.esc.distributed_clocks()) {
      dc_slaves.push_back(found.address);
    }
    slaves_.push_back(std::move(info));
  }
  for (const SlaveInfo& slave : slaves_) {
    if (slave.has_coe()) {
      mailboxes_.push_back(
          std::make_unique<MailboxClient>(link_, slave.address(), slave.sii, settings_.mailbox));
      sdos_.push_back(std::make_unique<SdoClient>(*mailboxes_.back()));
    } else {
      mailboxes_.push_back(nullptr);
      sdos_.push_back(nullptr);
    }
  }
  dc_ = std::make_unique<DistributedClock>(
      link_, dc_slaves, static_cast<std::uint16_t>(slaves_.size() - 1), config_.dc);
  state_ = AlState::init;
  return slaves_;
}

SlaveConfig Master::config_of(std::size_t position) const {
  return position < config_.slaves.size() ? config_.slaves[position] : SlaveConfig{};
}

void Master::configure(BusConfig config) {
  require_scanned();
  if (config.slaves.size() > slaves_.size()) {
    throw Error(fmt::format("configuration for {} slaves, {} found on {}", config.slaves.size(),
                            slaves_.size(), link_.interface_name()));
  }
  if (config.cycle_time_ns <= 0) {
    throw Error(fmt::format("cycle time {} ns is not positive", config.cycle_time_ns));
  }
  for (std::size_t i = 0; i < config.slaves.size(); ++i) {
    const SlaveConfig& wanted = config.slaves[i];
    const SlaveInfo& slave = slaves_[i];
    const std::string label = slave_label(slave.address());
    const auto check = [&](const char* what, const std::optional<std::uint32_t>& expected,
                           std::uint32_t found) {
      if (expected && *expected != found) {
        throw Error(
            fmt::format("{}: {} {}, expected {}", label, what, hex(found, 8), hex(*expected, 8)));
      }
    };
    check("vendor id", wanted.identity.vendor_id, slave.sii.vendor_id);
    check("product code", wanted.identity.product_code, slave.sii.product_code);
    check("revision", wanted.identity.revision, slave.sii.revision);
    check("serial", wanted.identity.serial, slave.sii.serial);
    if (wanted.dc.mode == DcMode::sync0 && !slave.esc.distributed_clocks()) {
      throw Error(
          fmt::format("{}: SYNC0 asked for, but the slave has no distributed clocks", label));
    }
    if (wanted.sm_watchdog_100us) {
      // The slave's SM watchdog is what takes the outputs away when the
      // master cannot send: never disabled, never longer than the 100 ms
      // default (docs/safety.md), and not shorter than three cycles, or it
      // would trip on a healthy bus.
      const std::int64_t watchdog_ns = std::int64_t{*wanted.sm_watchdog_100us} * 100'000;
      if (*wanted.sm_watchdog_100us == 0 || watchdog_ns > kMaxSmWatchdogNs ||
          watchdog_ns < 3 * config.cycle_time_ns) {
        throw Error(fmt::format(
            "{}: SM watchdog of {} x 100 us: expected 3 cycles ({} us) to 100 ms; it is never "
            "disabled or longer, since it takes the outputs away when the master stops",
            label, *wanted.sm_watchdog_100us, 3 * config.cycle_time_ns / 1000));
      }
    }
    if (!slave.has_coe() &&
        (!wanted.startup_sdos.empty() || wanted.pdo.source == PdoSource::write)) {
      throw Error(
          fmt::format("{}: startup SDOs or a PDO mapping asked for, but the slave has no "
                      "CoE mailbox",
                      label));
    }
  }
  if (exchange_ != nullptr && exchange_->runner_active()) {
    throw Error("stop the cycle runner before configuring the bus again");
  }
  config_ = std::move(config);
  configured_ = true;
  if (dc_ != nullptr) {
    std::vector<SlaveAddress> dc_slaves;
    for (const DcSlaveReport& report : dc_->reports()) {
      dc_slaves.push_back(report.slave);
    }
    dc_ = std::make_unique<DistributedClock>(
        link_, dc_slaves, static_cast<std::uint16_t>(slaves_.size() - 1), config_.dc);
  }
}

SdoClient& Master::sdo(std::size_t position) {
  if (state_ == AlState::none) {
    scan();
  }
  if (position >= slaves_.size()) {
    throw Error(fmt::format("no slave at position {} on {} ({} found)", position,
                            link_.interface_name(), slaves_.size()));
  }
  if (sdos_[position] == nullptr) {
    throw Error(fmt::format("{}: no CoE mailbox (SII mailbox protocols {})",
                            slave_label(slaves_[position].address()),
                            hex(slaves_[position].sii.mailbox_protocols, 4)));
  }
  if (state_ == AlState::init) {
    bring_up_to(AlState::preop);
  }
  return *sdos_[position];
}

const std::deque<ReceivedEmergency>& Master::emergencies(std::size_t position) {
  static const std::deque<ReceivedEmergency> none;
  if (position >= mailboxes_.size() || mailboxes_[position] == nullptr) {
    return none;
  }
  return mailboxes_[position]->emergencies();
}

CyclicExchange& Master::cyclic() {
  if (exchange_ == nullptr) {
    throw Error(fmt::format("no process data on {} yet: bring the bus to SAFEOP or OP first",
                            link_.interface_name()));
  }
  return *exchange_;
}

const std::vector<DcSlaveReport>& Master::dc_reports() const noexcept {
  static const std::vector<DcSlaveReport> none;
  return dc_ != nullptr ? dc_->reports() : none;
}

std::vector<AlStatus> Master::read_states() {
  std::vector<AlStatus> out;
  for (const SlaveInfo& slave : slaves_) {
    out.push_back(states_.status(slave.address()));
  }
  return out;
}

void Master::to_preop(BringUpReport& report) {
  if (!dc_->empty()) {
    StepTimer step(*this, report, "DC delays and offsets");
    dc_->measure_delays_and_offsets();
    std::vector<std::string> parts;
    for (const DcSlaveReport& slave : dc_->reports()) {
      parts.push_back(fmt::format("{} delay {} ns", slave_label(slave.slave), slave.delay_ns));
    }
    step.done(fmt::format("reference clock {}; {}", slave_label(dc_->reference()), join(parts)));
  }
  {
    StepTimer step(*this, report, "mailbox SyncManagers");
    std::size_t count = 0;
    for (const auto& mailbox : mailboxes_) {
      if (mailbox != nullptr) {
        mailbox->configure_sync_managers();
        ++count;
      }
    }
    step.done(fmt::format("{} of {} slaves with a CoE mailbox", count, slaves_.size()));
  }
  StepTimer step(*this, report, state_change_name(AlState::init, AlState::preop));
  states_.change_all(addresses(), AlState::preop);
  state_ = AlState::preop;
  step.done(describe_states());
}

void Master::configure_slave_process_data(std::size_t position, std::vector<SlavePdoPlan>& plans) {
  const SlaveInfo& slave = slaves_[position];
  const SlaveConfig config = config_of(position);
  SlavePdoPlan plan{slave.address(), &slave.sii, {}};
  if (sdos_[position] != nullptr) {
    plan.pdos = apply_pdo_config(*sdos_[position], config.pdo);
  }
  if (config.sm_watchdog_100us) {
    link_.write_register<std::uint16_t>(slave.address(), reg::kWatchdogDivider,
                                        kWatchdogDivider100us);
    link_.write_register<std::uint16_t>(slave.address(), reg::kWatchdogTimeSm,
                                        *config.sm_watchdog_100us);
  }
  plans.push_back(std::move(plan));
}

void Master::to_safeop(BringUpReport& report, bool reuse_exchange) {
  {
    StepTimer step(*this, report, "startup SDOs");
    std::size_t count = 0;
    for (std::size_t i = 0; i < slaves_.size(); ++i) {
      for (const StartupSdo& sdo : config_of(i).startup_sdos) {
        sdos_[i]->download(sdo.address, sdo.value, sdo.complete_access);
        ++count;
      }
    }
    step.done(fmt::format("{} written", count));
  }
  std::vector<SlavePdoPlan> plans;
  {
    StepTimer step(*this, report, "PDO mapping");
    std::vector<std::string> parts;
    for (std::size_t i = 0; i < slaves_.size(); ++i) {
      configure_slave_process_data(i, plans);
      const SlavePdoPlan& plan = plans.back();
      std::size_t out_bits = 0;
      std::size_t in_bits = 0;
      for (const Pdo& pdo : plan.pdos.outputs) {
        out_bits += pdo.bits();
      }
      for (const Pdo& pdo : plan.pdos.inputs) {
        in_bits += pdo.bits();
      }
      parts.push_back(fmt::format(
          "{} {} output and {} input bits ({})", slave_label(plan.address), out_bits, in_bits,
          config_of(i).pdo.source == PdoSource::write ? "written" : "the slave's"));
    }
    step.done(join(parts));
  }
  {
    StepTimer step(*this, report, "process data SyncManagers and FMMUs");
    ProcessImageLayout layout = plan_process_image(plans);
    if (reuse_exchange && exchange_ != nullptr) {
      const ProcessImageLayout& old = exchange_->layout();
      if (old.output_bytes != layout.output_bytes || old.input_bytes != layout.input_bytes) {
        throw Error(fmt::format(
            "the process image changed ({} + {} bytes, was {} + {}): scan and "
            "bring the bus up again",
            layout.output_bytes, layout.input_bytes, old.output_bytes, old.input_bytes));
      }
    }
    for (const SlaveProcessData& slave : layout.slaves) {
      write_process_data_registers(link_, slave, layout.logical_start);
    }
    step.done(fmt::format("image {} bytes ({} out, {} in), expected LRW working counter {}",
                          layout.size_bytes(), layout.output_bytes, layout.input_bytes,
                          layout.expected_working_counter));
    if (!reuse_exchange || exchange_ == nullptr) {
      link_.set_carrier(nullptr);
      CyclicBus bus;
      bus.slaves = addresses();
      for (const DcSlaveReport& dc : dc_->reports()) {
        bus.dc_positions.push_back(dc.slave.position);
      }
      CyclicSettings cyclic;
      cyclic.cycle_time_ns = config_.cycle_time_ns;
      cyclic.receive_window_ns = config_.receive_window_ns;
      cyclic.supervision = config_.supervision;
      exchange_ =
          std::make_unique<CyclicExchange>(transport_, std::move(layout), std::move(bus), cyclic);
    }
    // From here on the link's datagrams ride in the cyclic frame: the slaves
    // get process data during every later step.
    link_.set_carrier(exchange_.get());
  }
  if (dc_->reports().size() > 1) {
    StepTimer step(*this, report, "DC drift compensation");
    dc_->compensate_static_drift(!exchange_->runner_active());
    std::vector<std::string> parts;
    for (std::size_t i = 1; i < dc_->reports().size(); ++i) {
      const DcSlaveReport& slave = dc_->reports()[i];
      parts.push_back(fmt::format("{} {} ns", slave_label(slave.slave), slave.difference_ns));
    }
    step.done("system time difference " + join(parts));
  }
  if (!dc_->empty()) {
    StepTimer step(*this, report, "DC SYNC0");
    std::vector<std::string> parts;
    for (const DcSlaveReport& dc : dc_->reports()) {
      const DcConfig config = config_of(dc.slave.position).dc;
      if (config.mode == DcMode::free_run) {
        continue;
      }
      dc_->start_sync0(dc.slave, config_.cycle_time_ns, config.sync0_shift_ns,
                       config.assign_activate);
      parts.push_back(slave_label(dc.slave));
    }
    step.done(parts.empty() ? "free run"
                            : fmt::format("every {} ns: {}", config_.cycle_time_ns, join(parts)));
  }
  StepTimer step(*this, report, state_change_name(AlState::preop, AlState::safeop));
  states_.change_all(addresses(), AlState::safeop);
  state_ = AlState::safeop;
  step.done(describe_states());
}

void Master::to_op(BringUpReport& report) {
  {
    StepTimer step(*this, report, "valid process data");
    const std::uint64_t before = exchange_->frames_valid();
    const std::uint64_t wanted =
        static_cast<std::uint64_t>(std::max(settings_.frames_before_op, 1));
    // A few lost or late frames are allowed (a master on a loaded machine
    // without PREEMPT_RT now and then runs a few milliseconds late, and each
    // frame of such a stall misses its window), not a bus that never answers
    // as expected: `wanted` valid frames within ten times as many cycles,
    // and at least kValidFramesWindowNs of them.
    const std::uint64_t most = std::max<std::uint64_t>(
        10 * wanted, static_cast<std::uint64_t>(kValidFramesWindowNs / config_.cycle_time_ns));
    std::uint64_t run = 0;
    std::uint64_t valid = 0;
    while (valid < wanted && run < most) {
      const std::uint64_t chunk = std::min(wanted - valid, most - run);
      if (!exchange_->advance_cycles(chunk, kCycleWaitTimeoutNs)) {
        throw Error(fmt::format("the cycle thread ran no cycle within {} ms",
                                kCycleWaitTimeoutNs / 1'000'000));
      }
      run += chunk;
      valid = exchange_->frames_valid() - before;
    }
    if (valid < wanted) {
      throw Error(fmt::format(
          "SAFEOP -> OP: {} of {} process data frames came back in time with the expected "
          "working counters, {} wanted (the last LRW that came back counted {}, expected {}); "
          "not asking for OP",
          valid, run, wanted, exchange_->last_lrw_working_counter(),
          exchange_->layout().expected_working_counter));
    }
    step.done(fmt::format("{} of {} frames valid", valid, run));
  }
  StepTimer step(*this, report, state_change_name(AlState::safeop, AlState::op));
  states_.change_all(addresses(), AlState::op);
  state_ = AlState::op;
  exchange_->request_statistics_reset();
  exchange_->request_outputs_held_zero(false);
  exchange_->request_supervision(true);
  exchange_->advance_cycles(1, kCycleWaitTimeoutNs);
  step.done(describe_states());
}

void Master::down_to(AlState target, BringUpReport& report, bool best_effort) {
  if (exchange_ != nullptr) {
    exchange_->request_supervision(false);
    exchange_->request_outputs_held_zero(true);
    exchange_->advance_cycles(2, kCycleWaitTimeoutNs);
  }
  const AlState steps[] = {AlState::op, AlState::safeop, AlState::preop, AlState::init};
  std::exception_ptr first_error;
  for (std::size_t i = 0; i + 1 < std::size(steps); ++i) {
    const AlState from = steps[i];
    const AlState to = steps[i + 1];
    if (static_cast<int>(state_) >= static_cast<int>(from) &&
        static_cast<int>(target) <= static_cast<int>(to)) {
      StepTimer step(*this, report, state_change_name(from, to));
      try {
        states_.change_all(addresses(), to);
      } catch (const Error&) {
        if (!best_effort) {
          throw;
        }
        first_error = first_error ? first_error : std::current_exception();
      }
      state_ = to;
      step.done(first_error ? "failed" : describe_states());
    }
  }
  if (state_ == AlState::init && exchange_ != nullptr && !exchange_->runner_active()) {
    link_.set_carrier(nullptr);
  }
  if (first_error) {
    std::rethrow_exception(first_error);
  }
}

BringUpReport Master::bring_up_to(AlState target) {
  BringUpReport report;
  const std::int64_t start = monotonic_now_ns();
  if (target != AlState::init && target != AlState::preop && target != AlState::safeop &&
      target != AlState::op) {
    throw Error(fmt::format("cannot bring the bus to {}", al_state_name(target)));
  }
  if (state_ == AlState::none) {
    StepTimer step(*this, report, "scan");
    scan();
    std::vector<std::string> parts;
    for (const SlaveInfo& slave : slaves_) {
      parts.push_back(fmt::format("{} \"{}\" {}", slave_label(slave.address()), slave.sii.name,
                                  describe(slave.al)));
    }
    step.done(fmt::format("{} slaves: {}", slaves_.size(), join(parts)));
  }
  if (static_cast<int>(target) < static_cast<int>(state_)) {
    down_to(target, report, false);
  } else {
    if (target != AlState::init && state_ == AlState::init) {
      to_preop(report);
    }
    if ((target == AlState::safeop || target == AlState::op) && state_ == AlState::preop) {
      to_safeop(report, exchange_ != nullptr && exchange_->runner_active());
    }
    if (target == AlState::op && state_ == AlState::safeop) {
      to_op(report);
    }
  }
  report.total_ns = monotonic_now_ns() - start;
  report.reached = state_;
  return report;
}

BringUpReport Master::recover() {
  BringUpReport report;
  const std::int64_t start = monotonic_now_ns();
  if (exchange_ == nullptr || exchange_->fault() == BusFault::none) {
    report.reached = state_;
    return report;
  }
  const BusFault fault = exchange_->fault();
  exchange_->request_supervision(false);
  bool below_safeop = false;
  bool lost_address = false;
  {
    StepTimer step(*this, report, "bus check");
    try {
      for (const AlStatus& status : read_states()) {
        below_safeop =
            below_safeop || (status.state != AlState::safeop && status.state != AlState::op);
      }
      step.done(describe_states());
    } catch (const Error& error) {
      // A slave that lost its power lost its station address too.
      lost_address = true;
      step.done(fmt::format("{}: scanning again", error.what()));
    }
  }
  if (lost_address) {
    StepTimer step(*this, report, "scan again");
    const std::vector<ScannedSlave> scanned = scan_bus(link_, states_);
    if (scanned.size() != slaves_.size()) {
      throw Error(fmt::format("recovery: {} slaves answer on {}, {} were brought up",
                              scanned.size(), link_.interface_name(), slaves_.size()));
    }
    for (SlaveInfo& slave : slaves_) {
      const SiiInfo sii = SiiReader(link_, slave.address(), settings_.sii).read();
      if (sii.vendor_id != slave.sii.vendor_id || sii.product_code != slave.sii.product_code ||
          sii.serial != slave.sii.serial) {
        throw Error(
            fmt::format("recovery: {} is another slave now (vendor {} product {} serial "
                        "{}, was {} {} {})",
                        slave_label(slave.address()), hex(sii.vendor_id, 8),
                        hex(sii.product_code, 8), sii.serial, hex(slave.sii.vendor_id, 8),
                        hex(slave.sii.product_code, 8), slave.sii.serial));
      }
    }
    below_safeop = true;
    state_ = AlState::init;
    step.done(describe_states());
  }
  if (below_safeop) {
    if (state_ != AlState::init) {
      StepTimer step(*this, report, "to INIT");
      states_.change_all(addresses(), AlState::init);
      state_ = AlState::init;
      step.done(describe_states());
    }
    to_preop(report);
    to_safeop(report, true);
  } else {
    {
      StepTimer step(*this, report, "acknowledge to SAFEOP");
      states_.change_all(addresses(), AlState::safeop);
      state_ = AlState::safeop;
      step.done(describe_states());
    }
    if (fault == BusFault::dc_drift && dc_->reports().size() > 1) {
      StepTimer step(*this, report, "DC drift compensation");
      dc_->compensate_static_drift(!exchange_->runner_active());
      step.done("settled");
    }
  }
  exchange_->request_clear_fault();
  exchange_->request_outputs_held_zero(true);
  exchange_->advance_cycles(1, kCycleWaitTimeoutNs);
  to_op(report);
  report.total_ns = monotonic_now_ns() - start;
  report.reached = state_;
  return report;
}

void Master::shutdown() {
  if (state_ == AlState::none || state_ == AlState::init) {
    return;
  }
  BringUpReport report;
  down_to(AlState::init, report, true);
}

}  // namespace gearshift::ethercat::master
