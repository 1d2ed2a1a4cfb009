// PDO assignment and mapping (CiA 301 7.4.8.1, ETG.1000.6 5.6.7.4): which
// object entries make up the outputs (SM2, assignment 0x1C12 -> RxPDO
// mappings 0x1600..) and the inputs (SM3, 0x1C13 -> TxPDO mappings
// 0x1A00..), the rules an SDO write to those objects must follow, and the
// byte layout of the process data that a slave derives from them when it
// goes to SAFEOP. The layout keeps pointers into the object dictionary:
// copying process data then needs no lookup and no allocation.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "gearshift/ethercat/mailbox.hpp"
#include "gearshift/ethercat_sim/object_dictionary.hpp"

namespace gearshift::ethercat::sim {

constexpr std::uint16_t kRxPdoAssignment = 0x1C12;  // SM2, outputs
constexpr std::uint16_t kTxPdoAssignment = 0x1C13;  // SM3, inputs
constexpr std::uint16_t kRxPdoMappingFirst = 0x1600;
constexpr std::uint16_t kRxPdoMappingLast = 0x17FF;
constexpr std::uint16_t kTxPdoMappingFirst = 0x1A00;
constexpr std::uint16_t kTxPdoMappingLast = 0x1BFF;

// A mapping entry: index << 16 | subindex << 8 | bit length.
constexpr std::uint32_t pdo_mapping_entry(std::uint16_t index, std::uint8_t subindex,
                                          std::uint8_t bits) noexcept {
  return static_cast<std::uint32_t>(index) << 16 | static_cast<std::uint32_t>(subindex) << 8 | bits;
}

bool is_pdo_mapping_object(std::uint16_t index) noexcept;
bool is_pdo_assignment_object(std::uint16_t index) noexcept;

// The rules of an SDO download to a mapping or assignment object, checked
// before the write (0 when allowed):
// - subindex 1.. only while subindex 0 is 0: 0x06010003 ("subindex cannot
//   be written, SI0 must be 0 for write access", CiA 301 7.2.4.3.17; what
//   CiA 301 slaves answer);
// - a mapping entry names an existing, mappable entry of that bit length,
//   byte-aligned: else 0x06040041 (object cannot be mapped);
// - subindex 0 = n of a mapping: entries 1..n valid (0x06040041) and at
//   most `max_pdo_bytes` in total (0x06040042);
// - an assignment names an existing mapping object of its direction:
//   else 0x06090030 (value range exceeded).
// The state rules (mapping writable in PREOP only: 0x08000022) are the
// entries' access rights, checked by the object dictionary.
std::uint32_t check_pdo_write(const ObjectDictionary& dictionary, SdoAddress address,
                              std::span<const std::uint8_t> data,
                              std::size_t max_pdo_bytes) noexcept;

struct PdoEntryRef {
  ObjectEntry* entry = nullptr;  // nullptr: a gap (padding entry)
  std::uint16_t offset = 0;      // byte offset in the SyncManager buffer
  std::uint16_t bytes = 0;
};

constexpr std::size_t kMaxPdoEntries = 64;

struct PdoLayout {
  std::array<PdoEntryRef, kMaxPdoEntries> entries{};
  std::size_t count = 0;
  std::size_t bytes = 0;

  // SM buffer <-> object values.
  void copy_from_buffer(std::span<const std::uint8_t> buffer) const noexcept;
  void copy_to_buffer(std::span<std::uint8_t> buffer) const noexcept;
  // Zeroes every mapped object (outputs held safe).
  void zero_objects() const noexcept;
};

// The layout of one direction from the assignment object `assignment`
// (0x1C12 or 0x1C13). False when the assignment or a mapping is invalid
// (the AL codes 0x0025 invalid output mapping / 0x0024 invalid input
// mapping). An absent assignment object gives an empty, valid layout.
bool build_pdo_layout(ObjectDictionary& dictionary, std::uint16_t assignment,
                      PdoLayout& out) noexcept;

}  // namespace gearshift::ethercat::sim
