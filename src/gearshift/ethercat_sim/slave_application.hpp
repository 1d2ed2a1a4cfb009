// The firmware behind a simulated slave's process data: it sees the
// object dictionary (the outputs the master wrote, mapped by the RxPDOs,
// and the inputs it fills, mapped by the TxPDOs) once per process-data
// cycle. A CiA 402 drive model plugs in here; the generic I/O slave's
// application echoes the output word and counts cycles. The firmware also
// has its own say over SDO writes and state changes: a drive refuses a
// mode or a cycle time it does not support, which no generic rule knows.
#pragma once

#include <cstdint>
#include <span>

#include "gearshift/ethercat/mailbox.hpp"
#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat_sim/object_dictionary.hpp"

namespace gearshift::ethercat::sim {

struct CycleContext {
  AlState state = AlState::safeop;
  // True in OP: the output objects hold what the master wrote. In SAFEOP
  // they hold zeros (outputs held safe).
  bool outputs_applied = false;
  std::int64_t now_ns = 0;  // the frame's time (chain time)
};

class SlaveApplication {
 public:
  virtual ~SlaveApplication() = default;
  // Once, before any cycle: resolve the objects the application uses.
  virtual void bind(ObjectDictionary& dictionary) = 0;
  // Power-on: back to the initial state.
  virtual void reset() noexcept {}
  virtual void cycle(const CycleContext& context) noexcept = 0;
  // An SDO download that passed the dictionary's and the PDO rules, before
  // it is stored: 0 to accept it, else the abort code the slave answers.
  virtual std::uint32_t check_sdo_write(SdoAddress /*address*/,
                                        std::span<const std::uint8_t> /*data*/,
                                        AlState /*state*/) noexcept {
    return 0;
  }
  // A state change the ESC rules allow (the next step up): 0 to take it,
  // else the AL status code it is refused with.
  virtual std::uint16_t check_state_change(AlState /*from*/, AlState /*to*/) noexcept { return 0; }
};

// The generic I/O slave's application: input word 0x6000:01 echoes output
// word 0x7000:01, input value 0x6000:02 and cycle count 0x6000:03 count
// process-data cycles. Objects it cannot find are left alone.
class EchoApplication final : public SlaveApplication {
 public:
  void bind(ObjectDictionary& dictionary) override;
  void reset() noexcept override { cycles_ = 0; }
  void cycle(const CycleContext& context) noexcept override;
  std::uint32_t cycles() const noexcept { return cycles_; }

 private:
  ObjectEntry* output_word_ = nullptr;
  ObjectEntry* input_word_ = nullptr;
  ObjectEntry* input_value_ = nullptr;
  ObjectEntry* cycle_count_ = nullptr;
  std::uint32_t cycles_ = 0;
};

}  // namespace gearshift::ethercat::sim
