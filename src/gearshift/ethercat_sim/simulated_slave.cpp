#include "gearshift/ethercat_sim/simulated_slave.hpp"

#include <algorithm>
#include <utility>

#include "gearshift/ethercat/sii.hpp"

namespace gearshift::ethercat::sim {
namespace {

constexpr unsigned kSmMailboxReceive = 0;
constexpr unsigned kSmMailboxSend = 1;
constexpr unsigned kSmOutputs = 2;
constexpr unsigned kSmInputs = 3;
constexpr std::uint16_t kAlControlAcknowledge = 0x0010;

// 0x1C32:01 / 0x1C33:01 sync modes (ETG.1020; Beckhoff's object
// descriptions): 1 synchronous with SM2, 2 DC SYNC0, 34 inputs with SM2.
constexpr std::uint16_t kSyncModeSm2 = 0x0001;
constexpr std::uint16_t kSyncModeDcSync0 = 0x0002;
constexpr std::uint16_t kSyncModeInputsWithSm2 = 0x0022;

ObjectDictionary make_dictionary(const SlaveConfig& config) {
  ObjectDictionary dictionary;
  if (config.build_dictionary) {
    config.build_dictionary(dictionary, config);
  }
  return dictionary;
}

std::size_t layout_bytes(ObjectDictionary& dictionary, std::uint16_t assignment) {
  PdoLayout layout;
  return build_pdo_layout(dictionary, assignment, layout) ? layout.bytes : 0;
}

EscConfig esc_config_for(const SlaveConfig& config, ObjectDictionary& dictionary) {
  EscConfig esc = config.esc;
  if (esc.sii_image.empty()) {
    esc.sii_image = build_slave_sii(config, layout_bytes(dictionary, kRxPdoAssignment),
                                    layout_bytes(dictionary, kTxPdoAssignment));
  }
  return esc;
}

bool is_known_state(std::uint16_t value) noexcept {
  return value == 1 || value == 2 || value == 3 || value == 4 || value == 8;
}

bool is_next_step(AlState from, AlState to) noexcept {
  return (from == AlState::init && to == AlState::preop) ||
         (from == AlState::preop && to == AlState::safeop) ||
         (from == AlState::safeop && to == AlState::op);
}

}  // namespace

std::vector<std::uint8_t> build_slave_sii(const SlaveConfig& config, std::size_t output_bytes,
                                          std::size_t input_bytes) {
  SiiInfo info;
  info.station_alias = config.station_alias;
  info.vendor_id = config.identity.vendor_id;
  info.product_code = config.identity.product_code;
  info.revision = config.identity.revision;
  info.serial = config.identity.serial;
  info.name = config.identity.name;
  const MailboxLayout& mailbox = config.mailbox;
  if (mailbox.rx_size > 0 && mailbox.tx_size > 0) {
    info.rx_mailbox = {mailbox.rx_offset, mailbox.rx_size};
    info.tx_mailbox = {mailbox.tx_offset, mailbox.tx_size};
    info.mailbox_protocols = mailbox_protocol::kCoe;
    info.sync_managers.push_back({mailbox.rx_offset, mailbox.rx_size, mailbox.rx_control, 1, 1});
    info.sync_managers.push_back({mailbox.tx_offset, mailbox.tx_size, mailbox.tx_control, 1, 2});
  }
  const ProcessDataLayout& pd = config.process_data;
  info.sync_managers.push_back({pd.outputs_start, static_cast<std::uint16_t>(output_bytes),
                                pd.outputs_control, static_cast<std::uint8_t>(output_bytes > 0),
                                3});
  info.sync_managers.push_back({pd.inputs_start, static_cast<std::uint16_t>(input_bytes),
                                pd.inputs_control, static_cast<std::uint8_t>(input_bytes > 0), 4});
  info.distributed_clocks = config.esc.distributed_clocks;
  return build_sii_image(info);
}

SimulatedSlave::SimulatedSlave(SlaveConfig config)
    : config_(std::move(config)),
      dictionary_(make_dictionary(config_)),
      esc_(esc_config_for(config_, dictionary_)),
      outbox_(config_.outbox_messages,
              std::max<std::size_t>(config_.mailbox.tx_size, kMinMailboxBytes)),
      last_sent_(outbox_.message_bytes(), 0),
      input_buffer_(config_.max_pdo_bytes, 0) {
  if (config_.make_application) {
    application_ = config_.make_application();
  }
  if (!application_) {
    application_ = std::make_unique<EchoApplication>();
  }
  application_->bind(dictionary_);
  if (config_.mailbox.rx_size > 0 && config_.mailbox.tx_size > 0) {
    coe_ = std::make_unique<CoeServer>(dictionary_, config_.max_pdo_bytes, application_.get());
  }
  esc_.power_on_reset();
  application_->reset();
  refresh_sync_objects();
}

void SimulatedSlave::power_on() {
  // The layouts point into the dictionary that is about to be replaced.
  outputs_ = PdoLayout{};
  inputs_ = PdoLayout{};
  process_data_running_ = false;
  outputs_received_ = false;
  dictionary_ = make_dictionary(config_);
  application_->bind(dictionary_);
  esc_.power_on_reset();
  application_->reset();
  if (coe_) {
    coe_->reset();
  }
  outbox_.clear();
  last_sent_size_ = 0;
  sync_active_ = !esc_.dc().sync0().active;  // forces the refresh
  refresh_sync_objects();
}

std::size_t SimulatedSlave::mapped_output_bytes() const noexcept {
  PdoLayout layout;
  return build_pdo_layout(const_cast<ObjectDictionary&>(dictionary_), kRxPdoAssignment, layout)
             ? layout.bytes
             : 0;
}

std::size_t SimulatedSlave::mapped_input_bytes() const noexcept {
  PdoLayout layout;
  return build_pdo_layout(const_cast<ObjectDictionary&>(dictionary_), kTxPdoAssignment, layout)
             ? layout.bytes
             : 0;
}

void SimulatedSlave::end_frame() noexcept {
  esc_.end_frame();
  advance(esc_.frame_time_ns());
}

void SimulatedSlave::advance(std::int64_t now_ns) noexcept {
  if (now_ns != esc_.frame_time_ns()) {
    esc_.advance(now_ns);
  }
  if (esc_.take_watchdog_expired() && state() == AlState::op) {
    enter(AlState::safeop, true, al_code::kSyncManagerWatchdog);
  }
  if (const auto control = esc_.take_al_control()) {
    handle_al_control(*control);
  }
  const AlState current = state();
  run_mailbox(current);
  run_process_data(current);
  refresh_sync_objects();
}

void SimulatedSlave::set_status(AlState state, bool error, std::uint16_t code) noexcept {
  esc_.set_al_status(state, error, code);
  esc_.set_sm_pdi_deactivated(kSmOutputs, error && state == AlState::safeop);
}

void SimulatedSlave::handle_al_control(std::uint16_t value) noexcept {
  const AlState current = state();
  const std::uint16_t requested_code = value & kAlStateMask;
  const auto requested = static_cast<AlState>(requested_code);
  const bool acknowledge = (value & kAlControlAcknowledge) != 0;
  bool error = esc_.al_error();
  std::uint16_t code = esc_.al_status_code();
  if (error && !acknowledge) {
    // An error is pending: only a step down is taken; the flag and the code
    // stay until the master acknowledges them.
    if (is_known_state(requested_code) && requested != AlState::boot &&
        requested_code < static_cast<std::uint16_t>(current)) {
      enter(requested, error, code);
    }
    return;
  }
  if (acknowledge) {
    error = false;
    code = al_code::kNoError;
    set_status(current, false, code);
  }
  const auto refuse = [&](std::uint16_t refusal) {
    ++counters_.refused_transitions;
    set_status(current, true, refusal);
  };
  if (!is_known_state(requested_code)) {
    refuse(al_code::kUnknownState);
    return;
  }
  if (requested == current) {
    return;
  }
  if (requested != AlState::boot && requested_code < static_cast<std::uint16_t>(current)) {
    enter(requested, false, al_code::kNoError);
    return;
  }
  for (std::size_t i = 0; i < refusal_count_; ++i) {
    if (refusals_[i].from == current && refusals_[i].to == requested) {
      refuse(refusals_[i].code);
      return;
    }
  }
  if (requested == AlState::boot) {
    refuse(current == AlState::init ? al_code::kBootstrapNotSupported
                                    : al_code::kInvalidStateChange);
    return;
  }
  if (!is_next_step(current, requested)) {
    refuse(al_code::kInvalidStateChange);
    return;
  }
  if (const std::uint16_t refusal = check_transition(current, requested); refusal != 0) {
    refuse(refusal);
    return;
  }
  if (const std::uint16_t refusal = application_->check_state_change(current, requested);
      refusal != 0) {
    refuse(refusal);
    return;
  }
  enter(requested, false, al_code::kNoError);
}

std::uint16_t SimulatedSlave::check_mailbox_sms() const noexcept {
  const MailboxLayout& mailbox = config_.mailbox;
  if (mailbox.rx_size == 0 || mailbox.tx_size == 0) {
    return 0;
  }
  const SyncManagerRecord rx = esc_.sync_manager(kSmMailboxReceive);
  const SyncManagerRecord tx = esc_.sync_manager(kSmMailboxSend);
  const bool rx_ok = esc_.sm_active(kSmMailboxReceive) && rx.start == mailbox.rx_offset &&
                     rx.length == mailbox.rx_size && rx.mailbox_mode() && rx.written_by_master();
  const bool tx_ok = esc_.sm_active(kSmMailboxSend) && tx.start == mailbox.tx_offset &&
                     tx.length == mailbox.tx_size && tx.mailbox_mode() && !tx.written_by_master();
  return rx_ok && tx_ok ? 0 : al_code::kInvalidMailboxConfiguration;
}

std::uint16_t SimulatedSlave::check_process_data_sm(unsigned n, std::uint16_t start,
                                                    std::size_t bytes,
                                                    bool outputs) const noexcept {
  const std::uint16_t refusal =
      outputs ? al_code::kInvalidOutputConfiguration : al_code::kInvalidInputConfiguration;
  if (bytes == 0) {
    return 0;
  }
  const SyncManagerRecord record = esc_.sync_manager(n);
  if (!esc_.sm_active(n) || record.start != start || record.length != bytes ||
      (record.control & 0x03) != 0 || record.written_by_master() != outputs) {
    return refusal;
  }
  const std::uint8_t direction = outputs ? kFmmuTypeWrite : kFmmuTypeRead;
  for (unsigned f = 0; f < esc_.fmmu_count(); ++f) {
    const FmmuRecord fmmu = esc_.fmmu(f);
    if ((fmmu.activate & 0x01) != 0 && (fmmu.type & direction) != 0 &&
        fmmu.physical_start <= start &&
        static_cast<std::size_t>(fmmu.physical_start) + fmmu.length >= start + bytes) {
      return 0;
    }
  }
  return refusal;
}

std::uint16_t SimulatedSlave::check_transition(AlState from, AlState to) noexcept {
  if (from == AlState::init && to == AlState::preop) {
    return check_mailbox_sms();
  }
  if (from == AlState::preop && to == AlState::safeop) {
    if (!build_pdo_layout(dictionary_, kRxPdoAssignment, outputs_) ||
        outputs_.bytes > config_.max_pdo_bytes) {
      outputs_.count = 0;
      outputs_.bytes = 0;
      return al_code::kInvalidOutputMapping;
    }
    if (!build_pdo_layout(dictionary_, kTxPdoAssignment, inputs_) ||
        inputs_.bytes > config_.max_pdo_bytes) {
      inputs_.count = 0;
      inputs_.bytes = 0;
      return al_code::kInvalidInputMapping;
    }
    if (const std::uint16_t refusal = check_process_data_sm(
            kSmOutputs, config_.process_data.outputs_start, outputs_.bytes, true);
        refusal != 0) {
      return refusal;
    }
    return check_process_data_sm(kSmInputs, config_.process_data.inputs_start, inputs_.bytes,
                                 false);
  }
  if (from == AlState::safeop && to == AlState::op) {
    return outputs_.bytes > 0 && !outputs_received_ ? al_code::kNoValidOutputs : 0;
  }
  return al_code::kInvalidStateChange;
}

void SimulatedSlave::stop_process_data() noexcept {
  process_data_running_ = false;
  outputs_received_ = false;
  outputs_.zero_objects();
  esc_.take_buffer_written(kSmOutputs);
  esc_.take_buffer_read(kSmInputs);
}

void SimulatedSlave::enter(AlState target, bool error, std::uint16_t code) noexcept {
  const AlState from = state();
  if (target != from) {
    ++counters_.state_changes;
  }
  switch (target) {
    case AlState::init:
      stop_process_data();
      esc_.reset_sm_state(kSmMailboxReceive);
      esc_.reset_sm_state(kSmMailboxSend);
      if (coe_) {
        coe_->reset();
      }
      outbox_.clear();
      last_sent_size_ = 0;
      break;
    case AlState::preop:
      if (from == AlState::init) {
        esc_.reset_sm_state(kSmMailboxReceive);
        esc_.reset_sm_state(kSmMailboxSend);
        if (coe_) {
          coe_->reset();
        }
        outbox_.clear();
      } else {
        stop_process_data();
      }
      break;
    case AlState::safeop:
      outputs_.zero_objects();
      outputs_received_ = false;
      if (from == AlState::preop) {
        process_data_running_ = true;
        esc_.take_buffer_written(kSmOutputs);
        esc_.take_buffer_read(kSmInputs);
        write_inputs();
      }
      break;
    case AlState::op:
      outputs_.copy_from_buffer(esc_.sm_area(kSmOutputs));
      break;
    default:
      break;
  }
  set_status(target, error, code);
}

void SimulatedSlave::run_mailbox(AlState current) noexcept {
  if (!coe_ || current == AlState::init || current == AlState::boot) {
    return;
  }
  if (esc_.take_repeat_request(kSmMailboxSend)) {
    // The master lost the last reply: put it into SM1 again (ETG.1000.4
    // 5.6.2.2 "repeat request").
    if (!esc_.mailbox_full(kSmMailboxSend) && last_sent_size_ > 0) {
      esc_.post_mailbox(kSmMailboxSend,
                        std::span<const std::uint8_t>(last_sent_.data(), last_sent_size_));
    }
    esc_.acknowledge_repeat(kSmMailboxSend);
  }
  if (esc_.mailbox_full(kSmMailboxReceive)) {
    ++counters_.mailbox_requests;
    coe_->handle(esc_.sm_area(kSmMailboxReceive), current, outbox_);
    esc_.release_mailbox(kSmMailboxReceive);
  }
  if (!outbox_.empty() && !esc_.mailbox_full(kSmMailboxSend)) {
    const std::span<const std::uint8_t> message = outbox_.front();
    if (esc_.post_mailbox(kSmMailboxSend, message)) {
      std::copy(message.begin(), message.end(), last_sent_.begin());
      last_sent_size_ = message.size();
      outbox_.pop();
      ++counters_.mailbox_replies;
    }
  }
}

void SimulatedSlave::run_process_data(AlState current) noexcept {
  if (!process_data_running_) {
    return;
  }
  bool cycle = false;
  if (esc_.take_buffer_written(kSmOutputs)) {
    outputs_received_ = true;
    if (current == AlState::op) {
      outputs_.copy_from_buffer(esc_.sm_area(kSmOutputs));
    }
    cycle = true;
  }
  // Without outputs (or while they are refused) the inputs still refresh
  // once the master has read them.
  if (esc_.take_buffer_read(kSmInputs) &&
      (outputs_.bytes == 0 || esc_.sm_pdi_deactivated(kSmOutputs))) {
    cycle = true;
  }
  if (!cycle) {
    return;
  }
  application_->cycle({current, current == AlState::op, esc_.frame_time_ns()});
  write_inputs();
  ++counters_.process_data_cycles;
}

void SimulatedSlave::refresh_inputs() noexcept {
  if (process_data_running_) {
    write_inputs();
  }
}

void SimulatedSlave::write_inputs() noexcept {
  const std::size_t bytes = std::min(inputs_.bytes, input_buffer_.size());
  if (bytes == 0) {
    return;
  }
  const std::span<std::uint8_t> buffer(input_buffer_.data(), bytes);
  inputs_.copy_to_buffer(buffer);
  esc_.pdi_write(config_.process_data.inputs_start, buffer);
}

void SimulatedSlave::refresh_sync_objects() noexcept {
  const Sync0Status& sync0 = esc_.dc().sync0();
  if (sync0.active == sync_active_) {
    return;
  }
  sync_active_ = sync0.active;
  const auto set = [&](std::uint16_t index, std::uint8_t subindex, std::uint64_t value) {
    if (ObjectEntry* e = dictionary_.find(index, subindex)) {
      e->set_unsigned(value);
    }
  };
  set(0x1C32, 1, sync_active_ ? kSyncModeDcSync0 : kSyncModeSm2);
  set(0x1C33, 1, sync_active_ ? kSyncModeDcSync0 : kSyncModeInputsWithSm2);
  set(0x1C32, 2, sync_active_ ? sync0.cycle_ns : 0);
  set(0x1C33, 2, sync_active_ ? sync0.cycle_ns : 0);
}

bool SimulatedSlave::refuse_transition(const TransitionRefusal& refusal) noexcept {
  for (std::size_t i = 0; i < refusal_count_; ++i) {
    if (refusals_[i].from == refusal.from && refusals_[i].to == refusal.to) {
      refusals_[i].code = refusal.code;
      return true;
    }
  }
  if (refusal_count_ == refusals_.size()) {
    return false;
  }
  refusals_[refusal_count_++] = refusal;
  return true;
}

bool SimulatedSlave::abort_sdo(std::uint16_t index, std::uint32_t code) noexcept {
  return coe_ && coe_->inject_abort(index, code);
}

void SimulatedSlave::raise_emergency(const Emergency& emergency) noexcept {
  if (coe_) {
    coe_->queue_emergency(emergency, outbox_);
  }
}

}  // namespace gearshift::ethercat::sim
