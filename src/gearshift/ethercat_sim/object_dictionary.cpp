#include "gearshift/ethercat_sim/object_dictionary.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat::sim {
namespace {

std::uint8_t read_bit(AlState state) noexcept {
  switch (state) {
    case AlState::preop:
      return object_access::kReadPreop;
    case AlState::safeop:
      return object_access::kReadSafeop;
    case AlState::op:
      return object_access::kReadOp;
    default:
      return 0;
  }
}

std::uint8_t write_bit(AlState state) noexcept {
  return static_cast<std::uint8_t>(read_bit(state) << 3);
}

ObjectEntry make_entry(EntrySpec spec, std::uint16_t index) {
  ObjectEntry entry;
  entry.subindex = spec.subindex;
  entry.type = spec.type;
  entry.access = spec.access;
  entry.pdo_mappable = spec.pdo_mappable;
  entry.name = std::move(spec.name);
  const std::size_t fixed = data_type_bytes(spec.type);
  if (fixed > 0) {
    if (spec.value.empty()) {
      spec.value.assign(fixed, 0);
    }
    if (spec.value.size() != fixed) {
      throw std::invalid_argument("object 0x" + std::to_string(index) + " entry '" + entry.name +
                                  "': value of " + std::to_string(spec.value.size()) +
                                  " bytes for a type of " + std::to_string(fixed));
    }
    entry.size = fixed;
    entry.storage = std::move(spec.value);
  } else {
    entry.size = spec.value.size();
    entry.storage = std::move(spec.value);
    entry.storage.resize(std::max(spec.max_bytes, entry.size), 0);
  }
  return entry;
}

}  // namespace

std::size_t data_type_bytes(DataType type) noexcept {
  switch (type) {
    case DataType::boolean:
    case DataType::integer8:
    case DataType::unsigned8:
      return 1;
    case DataType::integer16:
    case DataType::unsigned16:
      return 2;
    case DataType::integer32:
    case DataType::unsigned32:
    case DataType::real32:
      return 4;
    case DataType::real64:
    case DataType::integer64:
    case DataType::unsigned64:
      return 8;
    case DataType::visible_string:
    case DataType::octet_string:
      break;
  }
  return 0;
}

std::vector<std::uint8_t> le_bytes(std::uint64_t value, std::size_t bytes) {
  std::vector<std::uint8_t> out(bytes);
  store_le(out, value);
  return out;
}

std::uint64_t ObjectEntry::as_unsigned() const noexcept { return load_le(value()); }

void ObjectEntry::set(std::span<const std::uint8_t> bytes) noexcept {
  const std::size_t count = std::min(bytes.size(), storage.size());
  std::copy_n(bytes.begin(), count, storage.begin());
  if (data_type_bytes(type) == 0) {
    size = count;
  }
}

void ObjectEntry::set_unsigned(std::uint64_t value) noexcept {
  store_le(std::span<std::uint8_t>(storage.data(), size), value);
}

const ObjectEntry* Object::entry(std::uint8_t subindex) const noexcept {
  for (const ObjectEntry& e : entries) {
    if (e.subindex == subindex) {
      return &e;
    }
  }
  return nullptr;
}

ObjectEntry* Object::entry(std::uint8_t subindex) noexcept {
  return const_cast<ObjectEntry*>(std::as_const(*this).entry(subindex));
}

std::uint8_t Object::count() const noexcept {
  if (code == ObjectCode::variable || entries.empty()) {
    return 0;
  }
  return static_cast<std::uint8_t>(entries.front().as_unsigned());
}

std::uint8_t Object::highest_subindex() const noexcept {
  return entries.empty() ? 0 : entries.back().subindex;
}

Object& ObjectDictionary::insert(Object object) {
  const auto at = std::lower_bound(objects_.begin(), objects_.end(), object.index,
                                   [](const Object& o, std::uint16_t i) { return o.index < i; });
  if (at != objects_.end() && at->index == object.index) {
    throw std::invalid_argument("object dictionary: index " + std::to_string(object.index) +
                                " defined twice");
  }
  return *objects_.insert(at, std::move(object));
}

ObjectEntry& ObjectDictionary::add_variable(std::uint16_t index, std::string name,
                                            EntrySpec entry) {
  Object object;
  object.index = index;
  object.code = ObjectCode::variable;
  object.name = std::move(name);
  entry.subindex = 0;
  object.entries.push_back(make_entry(std::move(entry), index));
  return insert(std::move(object)).entries.front();
}

Object& ObjectDictionary::add_record(std::uint16_t index, std::string name,
                                     std::vector<EntrySpec> entries, ObjectCode code,
                                     std::uint8_t count_access) {
  std::sort(entries.begin(), entries.end(),
            [](const EntrySpec& a, const EntrySpec& b) { return a.subindex < b.subindex; });
  std::uint8_t highest = 0;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    if (entries[i].subindex == 0 || (i > 0 && entries[i].subindex == entries[i - 1].subindex)) {
      throw std::invalid_argument("object dictionary: index " + std::to_string(index) +
                                  " has subindex 0 or a subindex twice");
    }
    highest = entries[i].subindex;
  }
  Object object;
  object.index = index;
  object.code = code;
  object.name = std::move(name);
  EntrySpec count{0, "number of entries", DataType::unsigned8, count_access, {highest}};
  object.entries.push_back(make_entry(std::move(count), index));
  for (EntrySpec& spec : entries) {
    object.entries.push_back(make_entry(std::move(spec), index));
  }
  return insert(std::move(object));
}

const Object* ObjectDictionary::find(std::uint16_t index) const noexcept {
  const auto at = std::lower_bound(objects_.begin(), objects_.end(), index,
                                   [](const Object& o, std::uint16_t i) { return o.index < i; });
  return at != objects_.end() && at->index == index ? &*at : nullptr;
}

Object* ObjectDictionary::find(std::uint16_t index) noexcept {
  return const_cast<Object*>(std::as_const(*this).find(index));
}

const ObjectEntry* ObjectDictionary::find(std::uint16_t index,
                                          std::uint8_t subindex) const noexcept {
  const Object* object = find(index);
  return object == nullptr ? nullptr : object->entry(subindex);
}

ObjectEntry* ObjectDictionary::find(std::uint16_t index, std::uint8_t subindex) noexcept {
  return const_cast<ObjectEntry*>(std::as_const(*this).find(index, subindex));
}

std::size_t ObjectDictionary::max_entry_bytes() const noexcept {
  std::size_t most = 0;
  for (const Object& object : objects_) {
    for (const ObjectEntry& e : object.entries) {
      most = std::max(most, e.max_bytes());
    }
  }
  return most;
}

std::size_t ObjectDictionary::max_object_bytes() const noexcept {
  std::size_t most = 0;
  for (const Object& object : objects_) {
    std::size_t total = 0;
    for (const ObjectEntry& e : object.entries) {
      // Complete access carries subindex 0 in 16 bits (ETG.1000.6 5.6.2.1.1).
      total += e.subindex == 0 && object.code != ObjectCode::variable ? 2 : e.max_bytes();
    }
    most = std::max(most, total);
  }
  return most;
}

namespace {

// The entry at `address`, or the abort code for a missing object or subindex.
std::uint32_t locate(const ObjectDictionary& dictionary, SdoAddress address,
                     const ObjectEntry*& entry) noexcept {
  const Object* object = dictionary.find(address.index);
  if (object == nullptr) {
    return sdo_abort::kObjectDoesNotExist;
  }
  entry = object->entry(address.subindex);
  return entry == nullptr ? sdo_abort::kSubindexDoesNotExist : 0;
}

}  // namespace

std::uint32_t ObjectDictionary::check_read(SdoAddress address, AlState state) const noexcept {
  const ObjectEntry* e = nullptr;
  if (const std::uint32_t missing = locate(*this, address, e); missing != 0) {
    return missing;
  }
  if ((e->access & object_access::kRead) == 0) {
    return sdo_abort::kWriteOnly;
  }
  if ((e->access & read_bit(state)) == 0) {
    return sdo_abort::kCannotStoreDeviceState;
  }
  return 0;
}

std::uint32_t ObjectDictionary::check_write(SdoAddress address, AlState state,
                                            std::size_t bytes) const noexcept {
  const ObjectEntry* e = nullptr;
  if (const std::uint32_t missing = locate(*this, address, e); missing != 0) {
    return missing;
  }
  if ((e->access & object_access::kWrite) == 0) {
    return sdo_abort::kReadOnly;
  }
  if ((e->access & write_bit(state)) == 0) {
    return sdo_abort::kCannotStoreDeviceState;
  }
  const std::size_t fixed = data_type_bytes(e->type);
  if (fixed > 0) {
    // Real slaves answer a wrong size with "length of service parameter
    // does not match" (the AKD does, for 4 bytes written to a UNSIGNED8).
    return bytes == fixed ? 0 : sdo_abort::kDataTypeMismatch;
  }
  if (bytes > e->max_bytes()) {
    return sdo_abort::kDataTypeTooLong;
  }
  if (e->type == DataType::octet_string && bytes < e->max_bytes()) {
    return sdo_abort::kDataTypeTooShort;  // an octet string has a fixed length here
  }
  return 0;
}

std::uint32_t ObjectDictionary::write(SdoAddress address, AlState state,
                                      std::span<const std::uint8_t> bytes) noexcept {
  const std::uint32_t refused = check_write(address, state, bytes.size());
  if (refused != 0) {
    return refused;
  }
  Object* object = find(address.index);
  if (address.subindex == 0 && object->code != ObjectCode::variable &&
      bytes[0] > object->highest_subindex()) {
    return sdo_abort::kValueTooHigh;
  }
  object->entry(address.subindex)->set(bytes);
  return 0;
}

}  // namespace gearshift::ethercat::sim
