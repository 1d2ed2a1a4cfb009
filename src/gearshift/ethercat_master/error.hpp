// The one exception type of the master's bring-up (not of the cyclic
// exchange, which never throws): a one-line message that names the slave
// (position and station address), the step, and the codes with their text,
// e.g. "slave 1 (0x1002): PREOP -> SAFEOP refused: AL status 0x001D invalid
// output configuration". The codes are kept as numbers too, for callers
// that act on them.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace gearshift::ethercat::master {

// A slave as messages name it.
struct SlaveAddress {
  std::uint16_t position = 0;  // 0 = the first slave after the master
  std::uint16_t station = 0;   // configured station address (0 before it is assigned)
};

// "slave 1 (0x1002)"; "slave 1" while no station address is assigned.
std::string slave_label(const SlaveAddress& slave);

// "0x001D" for (0x1D, 4): the form every message uses for codes and addresses.
std::string hex(std::uint64_t value, int digits);

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message, std::uint16_t al_status_code = 0,
                 std::uint32_t sdo_abort_code = 0)
      : std::runtime_error(message),
        al_status_code_(al_status_code),
        sdo_abort_code_(sdo_abort_code) {}

  // The AL status code a refused state change reported (0: none).
  std::uint16_t al_status_code() const noexcept { return al_status_code_; }
  // The abort code of an aborted SDO transfer (0: none).
  std::uint32_t sdo_abort_code() const noexcept { return sdo_abort_code_; }

 private:
  std::uint16_t al_status_code_;
  std::uint32_t sdo_abort_code_;
};

}  // namespace gearshift::ethercat::master
