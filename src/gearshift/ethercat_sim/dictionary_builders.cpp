#include "gearshift/ethercat_sim/dictionary_builders.hpp"

#include <utility>

#include "gearshift/ethercat_sim/pdo_mapping.hpp"

namespace gearshift::ethercat::sim {

EntrySpec integer_entry(std::uint8_t subindex, std::string name, DataType type, std::uint64_t value,
                        std::uint8_t access, bool pdo_mappable) {
  return {subindex,    std::move(name), type, access, le_bytes(value, data_type_bytes(type)),
          pdo_mappable};
}

void add_pdo_array(ObjectDictionary& dictionary, std::uint16_t index, std::string name,
                   DataType type, std::uint8_t entries, const std::vector<std::uint64_t>& values) {
  std::vector<EntrySpec> specs;
  for (std::uint8_t s = 1; s <= entries; ++s) {
    const std::uint64_t value = s <= values.size() ? values[s - 1] : 0;
    specs.push_back(integer_entry(s, "subindex " + std::to_string(s), type, value,
                                  object_access::kReadWritePreop));
  }
  Object& object = dictionary.add_record(index, std::move(name), std::move(specs),
                                         ObjectCode::array, object_access::kReadWritePreop);
  object.entries.front().set_unsigned(values.size());
}

void add_identity_object(ObjectDictionary& dictionary, const SlaveIdentity& identity) {
  dictionary.add_record(
      0x1018, "identity",
      {integer_entry(1, "vendor id", DataType::unsigned32, identity.vendor_id),
       integer_entry(2, "product code", DataType::unsigned32, identity.product_code),
       integer_entry(3, "revision", DataType::unsigned32, identity.revision),
       integer_entry(4, "serial number", DataType::unsigned32, identity.serial)});
}

void add_sync_manager_types(ObjectDictionary& dictionary) {
  dictionary.add_record(0x1C00, "sync manager communication type",
                        {integer_entry(1, "SM0", DataType::unsigned8, 1),
                         integer_entry(2, "SM1", DataType::unsigned8, 2),
                         integer_entry(3, "SM2", DataType::unsigned8, 3),
                         integer_entry(4, "SM3", DataType::unsigned8, 4)},
                        ObjectCode::array);
}

void add_sync_manager_parameters(ObjectDictionary& dictionary, std::uint32_t minimum_cycle_ns) {
  // Sync modes (ETG.1020): 1 = SM2 event, 34 = inputs with SM2, 2 = DC
  // SYNC0; supported 0x0007 = free run, SM2 and DC.
  for (const std::uint16_t index : {std::uint16_t{0x1C32}, std::uint16_t{0x1C33}}) {
    dictionary.add_record(
        index, index == 0x1C32 ? "SM output parameter" : "SM input parameter",
        {integer_entry(1, "sync mode", DataType::unsigned16, index == 0x1C32 ? 0x0001 : 0x0022),
         integer_entry(2, "cycle time", DataType::unsigned32, 0),
         integer_entry(3, "shift time", DataType::unsigned32, 0),
         integer_entry(4, "sync modes supported", DataType::unsigned16, 0x0007),
         integer_entry(5, "minimum cycle time", DataType::unsigned32, minimum_cycle_ns),
         integer_entry(6, "calc and copy time", DataType::unsigned32, 0)});
  }
}

}  // namespace gearshift::ethercat::sim
