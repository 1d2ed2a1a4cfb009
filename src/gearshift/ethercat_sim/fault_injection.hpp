// Faults to inject into a simulated chain, from text a user types
// (`gearshift ethercat slaves IFNAME --inject SPEC`) or built in a test:
//   KIND[:key=value,...][@SECONDS]
// SECONDS is when the fault strikes, counted from the start of serving
// (none: at once). The kinds and their keys:
//   power-off:slave=N            the slave and those behind it stop answering
//   power-on:slave=N             power returns; the slave restarts in INIT
//   break-chain                  every frame is lost (the line is cut)
//   mend-chain                   frames pass again
//   wkc:delta=D[,command=NAME][,frames=N]
//                                add D to returned working counters (of one
//                                command, e.g. lrw; for N frames; default -1,
//                                every command, every frame)
//   refuse:slave=N,from=STATE,to=STATE,code=C
//                                refuse that AL transition with AL code C
//   sdo-abort:slave=N,index=I,code=C
//                                abort every SDO access to index I with C
//   clock-step:slave=N,ns=T      the slave's local clock jumps by T ns
//   drift:slave=N,ppm=P          the slave's clock runs P ppm fast (|P| <= 10000)
//   freeze-watchdog:slave=N      SM writes stop triggering the SM watchdog
//   emergency:slave=N,code=C[,register=R]
//                                the slave sends a CoE emergency
//   corrupt-sii:slave=N          a byte of the slave's SII header is inverted,
//                                so its checksum no longer matches
// Numbers are decimal or 0x-hex; states init, preop, safeop, op, boot.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "gearshift/ethercat/frame.hpp"
#include "gearshift/ethercat/mailbox.hpp"
#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat_sim/slave_chain.hpp"

namespace gearshift::ethercat::sim {

enum class FaultKind : std::uint8_t {
  power_off,
  power_on,
  break_chain,
  mend_chain,
  working_counter,
  refuse_state,
  sdo_abort,
  clock_step,
  clock_drift,
  freeze_watchdog,
  emergency,
  corrupt_sii,
};

struct FaultSpec {
  FaultKind kind = FaultKind::break_chain;
  std::size_t slave = 0;
  std::optional<double> at_s;  // seconds after the start of serving
  // working_counter
  int wkc_delta = -1;
  std::optional<Command> command;
  std::uint64_t frames = UINT64_MAX;
  // refuse_state
  AlState from = AlState::safeop;
  AlState to = AlState::op;
  // refuse_state (AL code), sdo_abort (abort code), emergency (error code)
  std::uint32_t code = 0;
  std::uint16_t index = 0;          // sdo_abort
  std::uint8_t error_register = 0;  // emergency
  std::int64_t step_ns = 0;         // clock_step
  double ppm = 0.0;                 // clock_drift
};

// The syntax above for --help texts.
std::string_view fault_spec_help() noexcept;

// Parses one spec. Throws InputError(where, "fault 'TEXT': ...") naming
// the key or value at fault and what was expected.
FaultSpec parse_fault_spec(std::string_view text, const std::string& where);

// Throws InputError(where, ...) when the spec names a slave the chain of
// `slave_count` does not have.
void check_fault_spec(const FaultSpec& spec, std::size_t slave_count, const std::string& where);

// What the spec does, for a status line ("slave 1 loses power at 2 s").
std::string describe_fault(const FaultSpec& spec);

// Applies a fault to the chain now (not real-time: power-on rebuilds a
// slave). A slave outside the chain is ignored.
void apply_fault(SlaveChain& chain, const FaultSpec& spec);

}  // namespace gearshift::ethercat::sim
