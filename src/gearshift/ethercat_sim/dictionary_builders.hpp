// Building blocks of simulated slaves' object dictionaries: entries with a
// fixed-size integer value, the PDO mapping and assignment arrays, and the
// communication objects every CoE slave carries (CiA 301 7.5.2: 0x1018
// identity; ETG.1000.6 5.6.7: 0x1C00 SyncManager types; ETG.1020: 0x1C32 and
// 0x1C33 SyncManager parameters). Configuration time only (they allocate).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "gearshift/ethercat_sim/object_dictionary.hpp"
#include "gearshift/ethercat_sim/simulated_slave.hpp"

namespace gearshift::ethercat::sim {

// An entry of a fixed-size integer type holding `value` (two's complement
// for the signed types: the low bytes of the 64-bit value).
EntrySpec integer_entry(std::uint8_t subindex, std::string name, DataType type, std::uint64_t value,
                        std::uint8_t access = object_access::kReadOnly, bool pdo_mappable = false);

// A mapping (`type` UNSIGNED32) or assignment (UNSIGNED16) array of
// `entries` subindices, the first ones holding `values` and subindex 0 their
// count, all writable in PREOP only.
void add_pdo_array(ObjectDictionary& dictionary, std::uint16_t index, std::string name,
                   DataType type, std::uint8_t entries, const std::vector<std::uint64_t>& values);

// 0x1018: vendor id, product code, revision, serial number.
void add_identity_object(ObjectDictionary& dictionary, const SlaveIdentity& identity);
// 0x1C00: SM0 mailbox out, SM1 mailbox in, SM2 outputs, SM3 inputs.
void add_sync_manager_types(ObjectDictionary& dictionary);
// 0x1C32/0x1C33: sync mode (kept current by the slave: SM2 event or DC
// SYNC0), cycle time, shift time, supported modes (free run, SM2, DC), the
// shortest cycle the slave takes, calc and copy time.
void add_sync_manager_parameters(ObjectDictionary& dictionary, std::uint32_t minimum_cycle_ns);

}  // namespace gearshift::ethercat::sim
