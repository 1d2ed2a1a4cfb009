// The generic I/O slave the simulated chain is made of by default: its
// identity, SyncManagers and object dictionary.
//
// Objects: 0x1000 device type, 0x1008 device name (longer than one
// mailbox, so an upload of it is segmented), 0x1018 identity, 0x1C00 SM
// communication types, 0x1C12/0x1C13 PDO assignment, 0x1600 RxPDO and
// 0x1A00 TxPDO mapping (8 entries each, writable in PREOP), 0x1C32/0x1C33
// SM parameters (read-only; subindex 1 shows the sync mode, DC or SM2),
// 0x2000 a 300-byte writable octet string, 0x6000 inputs (input word =
// the output word echoed, input value and cycle count = process-data
// cycles), 0x7000 outputs (output word, output value).
// Default mapping: 6 output bytes {0x7000:01 u16, 0x7000:02 i32}, 10 input
// bytes {0x6000:01 u16, 0x6000:02 i32, 0x6000:03 u32}.
#pragma once

#include <cstddef>

#include "gearshift/ethercat_sim/object_dictionary.hpp"
#include "gearshift/ethercat_sim/simulated_slave.hpp"

namespace gearshift::ethercat::sim {

constexpr std::uint8_t kGenericMappingEntries = 8;

void build_generic_io_dictionary(ObjectDictionary& dictionary, const SlaveConfig& config);

// The generic I/O slave at `position` in the chain: serial 1000 + position,
// a local clock offset and a drift (-40 to +39 ppm) that differ per slave,
// so that the master's offset and drift compensation have work to do.
SlaveConfig generic_io_slave_config(std::size_t position);

}  // namespace gearshift::ethercat::sim
