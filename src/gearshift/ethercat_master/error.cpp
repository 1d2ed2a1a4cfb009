#include "gearshift/ethercat_master/error.hpp"

#include <fmt/format.h>

namespace gearshift::ethercat::master {

std::string hex(std::uint64_t value, int digits) { return fmt::format("0x{:0{}X}", value, digits); }

std::string slave_label(const SlaveAddress& slave) {
  if (slave.station == 0) {
    return fmt::format("slave {}", slave.position);
  }
  return fmt::format("slave {} ({})", slave.position, hex(slave.station, 4));
}

}  // namespace gearshift::ethercat::master
