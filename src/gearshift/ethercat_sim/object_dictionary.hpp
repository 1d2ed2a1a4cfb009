// A CoE object dictionary (CiA 301 7.4, ETG.1000.6 5.6.1): objects by
// 16-bit index, each with entries by 8-bit subindex, a data type, access
// rights per state and a value held as little-endian bytes. Built once
// (allocating); afterwards reads and writes work in place on storage sized
// at construction, so the SDO server and the process data never allocate.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "gearshift/ethercat/mailbox.hpp"
#include "gearshift/ethercat/registers.hpp"

namespace gearshift::ethercat::sim {

// Data type indices of CiA 301 Table 44 (as ETG.1000.6 uses them).
enum class DataType : std::uint16_t {
  boolean = 0x0001,
  integer8 = 0x0002,
  integer16 = 0x0003,
  integer32 = 0x0004,
  unsigned8 = 0x0005,
  unsigned16 = 0x0006,
  unsigned32 = 0x0007,
  real32 = 0x0008,
  visible_string = 0x0009,
  octet_string = 0x000A,
  real64 = 0x0011,
  integer64 = 0x0015,
  unsigned64 = 0x001B,
};

// Bytes of a fixed-size type; 0 for the strings (their size is the entry's).
std::size_t data_type_bytes(DataType type) noexcept;

// Object access per state, the bits of ETG.1000.6 Table 52 (SDO
// information "ObjAccess"): read and write in PREOP, SAFEOP, OP.
namespace object_access {
constexpr std::uint8_t kReadPreop = 0x01;
constexpr std::uint8_t kReadSafeop = 0x02;
constexpr std::uint8_t kReadOp = 0x04;
constexpr std::uint8_t kWritePreop = 0x08;
constexpr std::uint8_t kWriteSafeop = 0x10;
constexpr std::uint8_t kWriteOp = 0x20;
constexpr std::uint8_t kRead = kReadPreop | kReadSafeop | kReadOp;
constexpr std::uint8_t kWrite = kWritePreop | kWriteSafeop | kWriteOp;
constexpr std::uint8_t kReadOnly = kRead;
constexpr std::uint8_t kReadWrite = kRead | kWrite;
constexpr std::uint8_t kReadWritePreop = kRead | kWritePreop;  // e.g. PDO mapping
constexpr std::uint8_t kWriteOnly = kWrite;
}  // namespace object_access

enum class ObjectCode : std::uint8_t { variable = 7, array = 8, record = 9 };

struct ObjectEntry {
  std::uint8_t subindex = 0;
  DataType type = DataType::unsigned8;
  std::uint8_t access = object_access::kReadOnly;
  bool pdo_mappable = false;
  std::string name;
  // The storage: its size is fixed at construction (the maximum for a
  // string); `size` bytes of it are the value.
  std::vector<std::uint8_t> storage;
  std::size_t size = 0;

  std::span<const std::uint8_t> value() const noexcept { return {storage.data(), size}; }
  std::size_t max_bytes() const noexcept { return storage.size(); }
  std::uint64_t as_unsigned() const noexcept;
  // Sets the value without any check (the application's side). Bytes past
  // the storage are dropped.
  void set(std::span<const std::uint8_t> bytes) noexcept;
  void set_unsigned(std::uint64_t value) noexcept;
};

struct Object {
  std::uint16_t index = 0;
  ObjectCode code = ObjectCode::variable;
  std::string name;
  std::vector<ObjectEntry> entries;  // ascending subindex; arrays and records start with 0

  const ObjectEntry* entry(std::uint8_t subindex) const noexcept;
  ObjectEntry* entry(std::uint8_t subindex) noexcept;
  // Arrays and records: the value of subindex 0 (the number of entries in
  // use); 0 for a variable.
  std::uint8_t count() const noexcept;
  // The highest subindex that exists.
  std::uint8_t highest_subindex() const noexcept;
};

// An entry as the builders take it: the value given as bytes.
struct EntrySpec {
  std::uint8_t subindex = 0;
  std::string name;
  DataType type = DataType::unsigned8;
  std::uint8_t access = object_access::kReadOnly;
  std::vector<std::uint8_t> value;  // little-endian
  bool pdo_mappable = false;
  std::size_t max_bytes = 0;  // strings: the storage (0: the value's size)
};

// Little-endian bytes of an unsigned value of `bytes` bytes, for builders.
std::vector<std::uint8_t> le_bytes(std::uint64_t value, std::size_t bytes);

class ObjectDictionary {
 public:
  // Builders (configuration time; throw std::invalid_argument on a
  // duplicate index or a value that does not fit its type).
  ObjectEntry& add_variable(std::uint16_t index, std::string name, EntrySpec entry);
  // Subindex 0 (UNSIGNED8, the highest subindex, read-only unless
  // `count_access` says otherwise) is added before `entries`.
  Object& add_record(std::uint16_t index, std::string name, std::vector<EntrySpec> entries,
                     ObjectCode code = ObjectCode::record,
                     std::uint8_t count_access = object_access::kReadOnly);

  const Object* find(std::uint16_t index) const noexcept;
  Object* find(std::uint16_t index) noexcept;
  const ObjectEntry* find(std::uint16_t index, std::uint8_t subindex) const noexcept;
  ObjectEntry* find(std::uint16_t index, std::uint8_t subindex) noexcept;
  const std::vector<Object>& objects() const noexcept { return objects_; }
  // The largest value of one entry and of one whole object (complete
  // access): what an SDO transfer buffer must hold.
  std::size_t max_entry_bytes() const noexcept;
  std::size_t max_object_bytes() const noexcept;

  // SDO access in an AL state: 0 when allowed, else the abort code
  // (object or subindex missing, write-only, read-only, wrong state,
  // length mismatch for a fixed-size type, string too long or too short).
  std::uint32_t check_read(SdoAddress address, AlState state) const noexcept;
  std::uint32_t check_write(SdoAddress address, AlState state, std::size_t bytes) const noexcept;
  // Checked write: check_write, then the value range of subindex 0 of an
  // array or record (at most its highest subindex).
  std::uint32_t write(SdoAddress address, AlState state,
                      std::span<const std::uint8_t> bytes) noexcept;

 private:
  Object& insert(Object object);
  std::vector<Object> objects_;  // ascending index
};

}  // namespace gearshift::ethercat::sim
