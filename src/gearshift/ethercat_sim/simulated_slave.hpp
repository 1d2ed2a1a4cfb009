// One simulated EtherCAT slave: an ESC, an object dictionary with its CoE
// SDO server on the mailbox, and a small application, configured by a
// struct (identity, SyncManager addresses and sizes, mailbox sizes, DC,
// clock drift and offset, the dictionary builder, the application).
//
// Its firmware side runs after each frame (end_frame), in this order:
// - the SM watchdog: expired in OP -> SAFEOP + error, AL code 0x001B,
//   outputs zeroed;
// - the AL control the master wrote -> the EtherCAT state machine
//   (ETG.1000.6 6.4.1): INIT -> PREOP needs the mailbox SyncManagers as
//   configured (else 0x0016); PREOP -> SAFEOP needs a valid PDO assignment
//   and mapping (0x0025 outputs / 0x0024 inputs), SM2/SM3 at their
//   addresses with the mapped sizes in buffered mode (0x001D / 0x001E) and
//   an FMMU over each (0x001D / 0x001E); SAFEOP -> OP needs outputs
//   received since SAFEOP was entered (0x0019); then the application may
//   refuse a step of its own (SlaveApplication::check_state_change, e.g. a
//   drive with a cycle time it does not support); a skipped state gives
//   0x0011, an unknown one 0x0012, BOOT 0x0013. Every refusal sets the
//   error flag and the code and keeps the state. With the error flag set,
//   a request without the acknowledge bit (0x0120 bit 4) is ignored unless
//   it goes down; the flag and code stay until acknowledged. Downward
//   steps are always taken;
// - the mailbox: the repeat request, the request in SM0 to the CoE
//   server, the next queued reply into SM1;
// - process data (SAFEOP and OP): a cycle runs when the master wrote the
//   whole SM2 buffer (or, without outputs, read the whole SM3 buffer): in
//   OP the outputs go to the mapped objects, in SAFEOP they are ignored
//   (the objects hold zeros); the application runs; the mapped inputs go
//   to SM3. While SAFEOP carries the error flag the application keeps SM2
//   deactivated (0x0807 bit 0, as slave stacks do when outputs are not
//   valid), so the outputs' share of the LRW working counter drops out
//   until the error is acknowledged.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "gearshift/ethercat/frame.hpp"
#include "gearshift/ethercat/mailbox.hpp"
#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat_sim/coe_server.hpp"
#include "gearshift/ethercat_sim/esc.hpp"
#include "gearshift/ethercat_sim/mailbox_outbox.hpp"
#include "gearshift/ethercat_sim/object_dictionary.hpp"
#include "gearshift/ethercat_sim/pdo_mapping.hpp"
#include "gearshift/ethercat_sim/slave_application.hpp"

namespace gearshift::ethercat::sim {

struct SlaveIdentity {
  // Assumption: 0xE0000001 is not an ETG-assigned vendor id; it marks a
  // simulated slave.
  std::uint32_t vendor_id = 0xE0000001;
  std::uint32_t product_code = 0x00000001;
  std::uint32_t revision = 1;
  std::uint32_t serial = 1000;
  std::string name = "gearshift simulated slave";
};

// The mailbox SyncManagers (a size of 0: no mailbox, no CoE).
struct MailboxLayout {
  std::uint16_t rx_offset = 0x1000;  // SM0, master -> slave
  std::uint16_t rx_size = 128;
  std::uint8_t rx_control = kSmControlMailboxWrite;
  std::uint16_t tx_offset = 0x1080;  // SM1, slave -> master
  std::uint16_t tx_size = 128;
  std::uint8_t tx_control = kSmControlMailboxRead;
};

// The process-data SyncManagers; their lengths follow the PDO mapping.
struct ProcessDataLayout {
  std::uint16_t outputs_start = 0x1100;  // SM2
  std::uint8_t outputs_control = kSmControlBufferedWrite;
  std::uint16_t inputs_start = 0x1180;  // SM3
  std::uint8_t inputs_control = kSmControlBufferedRead;
};

struct SlaveConfig;
using DictionaryBuilder = std::function<void(ObjectDictionary&, const SlaveConfig&)>;
using ApplicationFactory = std::function<std::unique_ptr<SlaveApplication>()>;

struct SlaveConfig {
  SlaveIdentity identity;
  std::uint16_t station_alias = 0;  // SII word 4, loaded into 0x0012 at power-on
  MailboxLayout mailbox;
  ProcessDataLayout process_data;
  // The controller: FMMU and SM counts, RAM, DC, clock offset and drift,
  // EEPROM timing. Its sii_image empty: built from this configuration with
  // build_sii_image.
  EscConfig esc;
  std::size_t max_pdo_bytes = 256;  // the longest mapping accepted per direction
  std::size_t outbox_messages = 8;
  DictionaryBuilder build_dictionary;   // empty: no objects
  ApplicationFactory make_application;  // empty: EchoApplication
};

// A refusal the fault injection adds: the step from `from` to `to` fails
// with `code`.
struct TransitionRefusal {
  AlState from = AlState::safeop;
  AlState to = AlState::op;
  std::uint16_t code = al_code::kUnspecified;
};

struct SlaveCounters {
  std::uint64_t process_data_cycles = 0;
  std::uint64_t state_changes = 0;
  std::uint64_t refused_transitions = 0;
  std::uint64_t mailbox_requests = 0;
  std::uint64_t mailbox_replies = 0;
};

class SimulatedSlave {
 public:
  static constexpr std::size_t kMaxRefusals = 4;

  explicit SimulatedSlave(SlaveConfig config);
  SimulatedSlave(const SimulatedSlave&) = delete;
  SimulatedSlave& operator=(const SimulatedSlave&) = delete;

  // Power-up: INIT, registers at reset values, mailbox and process data
  // stopped, the object dictionary built afresh (allocates: not for the
  // bus cycle). The local clock keeps its time (it is the slave's
  // oscillator) and the EEPROM its content.
  void power_on();

  // The chain drives these per frame.
  void begin_frame(const FrameTiming& timing) noexcept { esc_.begin_frame(timing); }
  void process(DatagramView datagram) noexcept { esc_.process(datagram); }
  void end_frame() noexcept;
  // Time without a frame (watchdog, EEPROM, SYNC0), then the firmware.
  void advance(std::int64_t now_ns) noexcept;
  // The firmware refreshes its inputs between frames, as a drive latches
  // its feedback at SYNC0 before the frame passes: the mapped input objects
  // go to SM3 now, for the next frame to read (SAFEOP and OP only).
  void refresh_inputs() noexcept;

  AlState state() const noexcept { return esc_.al_state(); }
  Esc& esc() noexcept { return esc_; }
  const Esc& esc() const noexcept { return esc_; }
  ObjectDictionary& dictionary() noexcept { return dictionary_; }
  const SlaveConfig& config() const noexcept { return config_; }
  const PdoLayout& outputs_layout() const noexcept { return outputs_; }
  const PdoLayout& inputs_layout() const noexcept { return inputs_; }
  // The SM2 and SM3 lengths the default (or present) PDO mapping implies.
  std::size_t mapped_output_bytes() const noexcept;
  std::size_t mapped_input_bytes() const noexcept;
  const SlaveCounters& counters() const noexcept { return counters_; }
  const CoeServer* coe() const noexcept { return coe_.get(); }
  SlaveApplication& application() noexcept { return *application_; }

  // Fault injection (call between frames, on the thread that processes
  // them).
  bool refuse_transition(const TransitionRefusal& refusal) noexcept;
  void clear_refusals() noexcept { refusal_count_ = 0; }
  bool abort_sdo(std::uint16_t index, std::uint32_t code) noexcept;
  void raise_emergency(const Emergency& emergency) noexcept;
  void freeze_watchdog(bool frozen) noexcept { esc_.freeze_watchdog(frozen); }

 private:
  void handle_al_control(std::uint16_t value) noexcept;
  std::uint16_t check_transition(AlState from, AlState to) noexcept;
  std::uint16_t check_mailbox_sms() const noexcept;
  std::uint16_t check_process_data_sm(unsigned n, std::uint16_t start, std::size_t bytes,
                                      bool outputs) const noexcept;
  void enter(AlState target, bool error, std::uint16_t code) noexcept;
  void set_status(AlState state, bool error, std::uint16_t code) noexcept;
  void stop_process_data() noexcept;
  void run_mailbox(AlState state) noexcept;
  void run_process_data(AlState state) noexcept;
  void write_inputs() noexcept;
  void refresh_sync_objects() noexcept;

  SlaveConfig config_;
  ObjectDictionary dictionary_;  // before esc_: the SII's SM lengths come from its mapping
  Esc esc_;
  std::unique_ptr<SlaveApplication> application_;
  std::unique_ptr<CoeServer> coe_;
  MailboxOutbox outbox_;
  std::vector<std::uint8_t> last_sent_;  // for the repeat request
  std::size_t last_sent_size_ = 0;
  PdoLayout outputs_{};
  PdoLayout inputs_{};
  std::vector<std::uint8_t> input_buffer_;
  bool process_data_running_ = false;
  bool outputs_received_ = false;
  bool sync_active_ = false;
  std::array<TransitionRefusal, kMaxRefusals> refusals_{};
  std::size_t refusal_count_ = 0;
  SlaveCounters counters_{};
};

// The SII image of a slave with this configuration: identity, mailboxes,
// CoE when it has a mailbox, the four SyncManagers with the default
// mapping's lengths, DC when enabled.
std::vector<std::uint8_t> build_slave_sii(const SlaveConfig& config, std::size_t output_bytes,
                                          std::size_t input_bytes);

}  // namespace gearshift::ethercat::sim
