#include "gearshift/ethercat_sim/pdo_mapping.hpp"

#include <algorithm>

#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat::sim {
namespace {

struct MappingEntry {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t bits = 0;
};

MappingEntry decode_mapping(std::uint64_t value) noexcept {
  return {static_cast<std::uint16_t>(value >> 16), static_cast<std::uint8_t>(value >> 8),
          static_cast<std::uint8_t>(value)};
}

// A gap: the index of a standard data type (0x0001-0x0007) as a dummy
// entry of that type's size (CiA 301 7.4.8.1 "dummy mapping").
bool is_gap(const MappingEntry& m) noexcept {
  return m.index >= 0x0001 && m.index <= 0x0007 && m.subindex == 0;
}

// Resolves one mapping entry; false when it cannot be mapped. Byte-aligned
// entries only (a simplification: the mapped objects here are whole bytes).
bool resolve(const ObjectDictionary& dictionary, std::uint64_t value,
             const ObjectEntry*& target) noexcept {
  const MappingEntry m = decode_mapping(value);
  target = nullptr;
  if (m.bits == 0 || m.bits % 8 != 0) {
    return false;
  }
  if (is_gap(m)) {
    return true;
  }
  target = dictionary.find(m.index, m.subindex);
  return target != nullptr && target->pdo_mappable && data_type_bytes(target->type) * 8 == m.bits;
}

bool is_mapping_of(std::uint16_t assignment, std::uint64_t index) noexcept {
  if (assignment == kRxPdoAssignment) {
    return index >= kRxPdoMappingFirst && index <= kRxPdoMappingLast;
  }
  return index >= kTxPdoMappingFirst && index <= kTxPdoMappingLast;
}

}  // namespace

bool is_pdo_mapping_object(std::uint16_t index) noexcept {
  return (index >= kRxPdoMappingFirst && index <= kRxPdoMappingLast) ||
         (index >= kTxPdoMappingFirst && index <= kTxPdoMappingLast);
}

bool is_pdo_assignment_object(std::uint16_t index) noexcept {
  return index == kRxPdoAssignment || index == kTxPdoAssignment;
}

std::uint32_t check_pdo_write(const ObjectDictionary& dictionary, SdoAddress address,
                              std::span<const std::uint8_t> data,
                              std::size_t max_pdo_bytes) noexcept {
  const bool mapping = is_pdo_mapping_object(address.index);
  const bool assignment = is_pdo_assignment_object(address.index);
  const Object* object = dictionary.find(address.index);
  if ((!mapping && !assignment) || object == nullptr ||
      object->entry(address.subindex) == nullptr) {
    return 0;  // not ours; the dictionary's own checks answer
  }
  if (address.subindex > 0) {
    if (object->count() != 0) {
      return sdo_abort::kSubindexZeroMustBeZero;
    }
    if (mapping && data.size() == 4) {
      const ObjectEntry* target = nullptr;
      return resolve(dictionary, load_le32(data.data()), target) ? 0 : sdo_abort::kCannotMapToPdo;
    }
    if (assignment && data.size() == 2) {
      const std::uint16_t index = load_le16(data.data());
      return is_mapping_of(address.index, index) && dictionary.find(index) != nullptr
                 ? 0
                 : sdo_abort::kValueOutOfRange;
    }
    return 0;  // wrong size: the dictionary aborts with the length code
  }
  if (data.size() != 1 || data[0] > object->highest_subindex()) {
    return 0;  // the dictionary aborts (length, value too high)
  }
  const std::uint8_t count = data[0];
  std::size_t bits = 0;
  for (std::uint8_t s = 1; s <= count; ++s) {
    const ObjectEntry* e = object->entry(s);
    if (e == nullptr) {
      return mapping ? sdo_abort::kCannotMapToPdo : sdo_abort::kValueOutOfRange;
    }
    if (mapping) {
      const ObjectEntry* target = nullptr;
      if (!resolve(dictionary, e->as_unsigned(), target)) {
        return sdo_abort::kCannotMapToPdo;
      }
      bits += e->as_unsigned() & 0xFF;
    } else if (!is_mapping_of(address.index, e->as_unsigned()) ||
               dictionary.find(static_cast<std::uint16_t>(e->as_unsigned())) == nullptr) {
      return sdo_abort::kValueOutOfRange;
    }
  }
  if (bits / 8 > max_pdo_bytes) {
    return sdo_abort::kPdoLengthExceeded;
  }
  return 0;
}

bool build_pdo_layout(ObjectDictionary& dictionary, std::uint16_t assignment,
                      PdoLayout& out) noexcept {
  out.count = 0;
  out.bytes = 0;
  const Object* assigned = dictionary.find(assignment);
  if (assigned == nullptr) {
    return true;
  }
  std::size_t offset = 0;
  for (std::uint8_t s = 1; s <= assigned->count(); ++s) {
    const ObjectEntry* slot = assigned->entry(s);
    if (slot == nullptr || !is_mapping_of(assignment, slot->as_unsigned())) {
      return false;
    }
    const Object* mapping = dictionary.find(static_cast<std::uint16_t>(slot->as_unsigned()));
    if (mapping == nullptr) {
      return false;
    }
    for (std::uint8_t t = 1; t <= mapping->count(); ++t) {
      const ObjectEntry* entry = mapping->entry(t);
      const ObjectEntry* target = nullptr;
      if (entry == nullptr || !resolve(dictionary, entry->as_unsigned(), target) ||
          out.count == kMaxPdoEntries) {
        return false;
      }
      const auto bytes = static_cast<std::uint16_t>((entry->as_unsigned() & 0xFF) / 8);
      // The dictionary outlives the layout and never moves its entries.
      out.entries[out.count++] = {const_cast<ObjectEntry*>(target),
                                  static_cast<std::uint16_t>(offset), bytes};
      offset += bytes;
    }
  }
  out.bytes = offset;
  return true;
}

void PdoLayout::copy_from_buffer(std::span<const std::uint8_t> buffer) const noexcept {
  for (std::size_t i = 0; i < count; ++i) {
    const PdoEntryRef& ref = entries[i];
    if (ref.entry != nullptr && ref.offset + ref.bytes <= buffer.size()) {
      ref.entry->set(buffer.subspan(ref.offset, ref.bytes));
    }
  }
}

void PdoLayout::copy_to_buffer(std::span<std::uint8_t> buffer) const noexcept {
  for (std::size_t i = 0; i < count; ++i) {
    const PdoEntryRef& ref = entries[i];
    if (ref.offset + ref.bytes > buffer.size()) {
      continue;
    }
    const auto out = buffer.subspan(ref.offset, ref.bytes);
    if (ref.entry == nullptr) {
      std::fill(out.begin(), out.end(), std::uint8_t{0});
    } else {
      const auto value = ref.entry->value();
      std::copy_n(value.begin(), std::min(value.size(), out.size()), out.begin());
    }
  }
}

void PdoLayout::zero_objects() const noexcept {
  for (std::size_t i = 0; i < count; ++i) {
    if (entries[i].entry != nullptr) {
      std::fill(entries[i].entry->storage.begin(), entries[i].entry->storage.end(),
                std::uint8_t{0});
    }
  }
}

}  // namespace gearshift::ethercat::sim
