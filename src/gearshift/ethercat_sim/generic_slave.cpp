#include "gearshift/ethercat_sim/generic_slave.hpp"

#include <string>
#include <utility>
#include <vector>

#include "gearshift/ethercat_sim/dictionary_builders.hpp"
#include "gearshift/ethercat_sim/pdo_mapping.hpp"

namespace gearshift::ethercat::sim {
namespace {

namespace access = object_access;

std::string device_name(const SlaveConfig& config) {
  return config.identity.name + " (serial " + std::to_string(config.identity.serial) +
         "): a simulated EtherCAT slave controller with SyncManagers, FMMUs, distributed "
         "clocks, an SII EEPROM and a CoE SDO server, for trying an EtherCAT master without "
         "hardware";
}

}  // namespace

void build_generic_io_dictionary(ObjectDictionary& dictionary, const SlaveConfig& config) {
  // 0x1000: no device profile (CiA 301 7.5.2.1: profile number 0).
  dictionary.add_variable(0x1000, "device type",
                          integer_entry(0, "device type", DataType::unsigned32, 0));
  const std::string name = device_name(config);
  dictionary.add_variable(0x1008, "device name",
                          {0, "device name", DataType::visible_string, access::kReadOnly,
                           std::vector<std::uint8_t>(name.begin(), name.end())});
  add_identity_object(dictionary, config.identity);
  add_sync_manager_types(dictionary);
  add_pdo_array(dictionary, 0x1600, "RxPDO mapping", DataType::unsigned32, kGenericMappingEntries,
                {pdo_mapping_entry(0x7000, 1, 16), pdo_mapping_entry(0x7000, 2, 32)});
  add_pdo_array(dictionary, 0x1A00, "TxPDO mapping", DataType::unsigned32, kGenericMappingEntries,
                {pdo_mapping_entry(0x6000, 1, 16), pdo_mapping_entry(0x6000, 2, 32),
                 pdo_mapping_entry(0x6000, 3, 32)});
  add_pdo_array(dictionary, kRxPdoAssignment, "RxPDO assign", DataType::unsigned16, 1, {0x1600});
  add_pdo_array(dictionary, kTxPdoAssignment, "TxPDO assign", DataType::unsigned16, 1, {0x1A00});
  // Assumption: a generic slave takes cycles down to 100 us.
  add_sync_manager_parameters(dictionary, 100'000);
  dictionary.add_variable(0x2000, "scratch",
                          {0, "scratch", DataType::octet_string, access::kReadWrite,
                           std::vector<std::uint8_t>(300, 0)});
  dictionary.add_record(
      0x6000, "inputs",
      {integer_entry(1, "input word", DataType::unsigned16, 0, access::kReadOnly, true),
       integer_entry(2, "input value", DataType::integer32, 0, access::kReadOnly, true),
       integer_entry(3, "cycle count", DataType::unsigned32, 0, access::kReadOnly, true)});
  dictionary.add_record(
      0x7000, "outputs",
      {integer_entry(1, "output word", DataType::unsigned16, 0, access::kReadWrite, true),
       integer_entry(2, "output value", DataType::integer32, 0, access::kReadWrite, true)});
}

SlaveConfig generic_io_slave_config(std::size_t position) {
  SlaveConfig config;
  config.identity.serial = static_cast<std::uint32_t>(1000 + position);
  // Assumption: slaves powered up a few ms apart; the offsets only need to
  // differ.
  config.esc.clock_offset_ns = 1'000'000 + static_cast<std::int64_t>(position) * 3'700'000;
  // Assumption: quartz oscillators within +-50 ppm of nominal, as common
  // 25 MHz ESC clocks are specified; each slave off by a different amount
  // (-40, -3, +34, -11, ... ppm), so the drift compensation has work to do.
  config.esc.drift_ppm = static_cast<double>(static_cast<int>((position * 37) % 80) - 40);
  config.build_dictionary = build_generic_io_dictionary;
  return config;
}

}  // namespace gearshift::ethercat::sim
