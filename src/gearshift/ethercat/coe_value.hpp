// Typed values of CoE objects as a user writes and reads them: the data
// types of CiA 301 (UNSIGNED8..64, INTEGER8..64, REAL32/64, VISIBLE_STRING,
// OCTET_STRING) under short names, the text a user types turned into the
// object's little-endian bytes, and bytes printed back. Object addresses as
// object dictionaries print them: INDEX:SUBINDEX in hexadecimal ("0x1018:01",
// "6060:0"). Not real-time: these allocate and throw InputError.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "gearshift/ethercat/mailbox.hpp"

namespace gearshift::ethercat {

enum class CoeType : std::uint8_t {
  u8,
  u16,
  u32,
  u64,
  i8,
  i16,
  i32,
  i64,
  f32,
  f64,
  string,
  octets
};

// "u8", "u16", ..., "i64", "f32", "f64", "string", "octets".
std::optional<CoeType> parse_coe_type(std::string_view name) noexcept;
std::string_view coe_type_name(CoeType type) noexcept;
// The names, comma-separated, for help texts and error messages.
std::string_view coe_type_names() noexcept;
// Bytes of a fixed-size type; 0 for string and octets.
std::size_t coe_type_size(CoeType type) noexcept;
// The unsigned type of a value of 1, 2, 4 or 8 bytes (what a read without a
// type prints and a write without a type assumes); nullopt otherwise.
std::optional<CoeType> unsigned_type_of_size(std::size_t bytes) noexcept;

// "0x1018:01" -> {0x1018, 1}. Throws InputError(where, "expected INDEX:SUBINDEX
// in hexadecimal (e.g. 0x1018:01), got 'X'").
SdoAddress parse_sdo_address(std::string_view text, const std::string& where);
// "0x1018:01".
std::string format_sdo_address(SdoAddress address);

// The bytes of `text` as `type`: decimal or 0x-hex integers within the
// type's range, a decimal number for f32/f64, the text itself for string,
// hex digit pairs ("0a1b2c", spaces allowed) for octets. Throws InputError
// naming `where`, the type and the range.
std::vector<std::uint8_t> encode_coe_value(CoeType type, std::string_view text,
                                           const std::string& where);
// The value as text: decimal for integers (with the hex of unsigned ones,
// "4096 (0x1000)"), the number for reals, the text for strings (up to the
// first NUL), hex pairs for octets. A size that does not match the type is
// printed as octets.
std::string format_coe_value(CoeType type, std::span<const std::uint8_t> bytes);

}  // namespace gearshift::ethercat
