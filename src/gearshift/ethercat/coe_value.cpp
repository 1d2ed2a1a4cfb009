#include "gearshift/ethercat/coe_value.hpp"

#include <array>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>

#include <fmt/format.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat {
namespace {

struct TypeInfo {
  CoeType type;
  std::string_view name;
  std::size_t size;
};

constexpr std::array<TypeInfo, 12> kTypes{{
    {CoeType::u8, "u8", 1},
    {CoeType::u16, "u16", 2},
    {CoeType::u32, "u32", 4},
    {CoeType::u64, "u64", 8},
    {CoeType::i8, "i8", 1},
    {CoeType::i16, "i16", 2},
    {CoeType::i32, "i32", 4},
    {CoeType::i64, "i64", 8},
    {CoeType::f32, "f32", 4},
    {CoeType::f64, "f64", 8},
    {CoeType::string, "string", 0},
    {CoeType::octets, "octets", 0},
}};

bool is_signed(CoeType type) noexcept {
  return type == CoeType::i8 || type == CoeType::i16 || type == CoeType::i32 ||
         type == CoeType::i64;
}

bool is_unsigned(CoeType type) noexcept {
  return type == CoeType::u8 || type == CoeType::u16 || type == CoeType::u32 ||
         type == CoeType::u64;
}

// Parses a decimal or 0x-prefixed hexadecimal integer; nullopt on anything else.
template <typename T>
std::optional<T> parse_integer(std::string_view text) {
  bool negative = false;
  std::string_view digits = text;
  if (!digits.empty() && digits.front() == '-') {
    negative = true;
    digits.remove_prefix(1);
  }
  int base = 10;
  if (digits.size() > 2 && digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X')) {
    base = 16;
    digits.remove_prefix(2);
  }
  if (digits.empty() || digits.front() == '-' || digits.front() == '+') {
    return std::nullopt;
  }
  unsigned long long magnitude = 0;
  const auto [end, error] =
      std::from_chars(digits.data(), digits.data() + digits.size(), magnitude, base);
  if (error != std::errc() || end != digits.data() + digits.size()) {
    return std::nullopt;
  }
  if constexpr (std::is_signed_v<T>) {
    const auto limit = static_cast<unsigned long long>(std::numeric_limits<T>::max());
    if (negative) {
      if (magnitude > limit + 1) {
        return std::nullopt;
      }
      return static_cast<T>(-static_cast<long long>(magnitude - 1) - 1);
    }
    if (magnitude > limit) {
      return std::nullopt;
    }
    return static_cast<T>(magnitude);
  } else {
    if (negative || magnitude > std::numeric_limits<T>::max()) {
      return std::nullopt;
    }
    return static_cast<T>(magnitude);
  }
}

template <typename T>
std::vector<std::uint8_t> integer_bytes(std::string_view text, CoeType type,
                                        const std::string& where) {
  const std::optional<T> value = parse_integer<T>(text);
  if (!value) {
    throw InputError(where, fmt::format("expected an integer in [{}, {}] for type {}, got '{}'",
                                        std::numeric_limits<T>::min(),
                                        std::numeric_limits<T>::max(), coe_type_name(type), text));
  }
  std::vector<std::uint8_t> bytes(sizeof(T));
  store_le(bytes, static_cast<std::uint64_t>(*value));
  return bytes;
}

int hex_digit(char c) noexcept {
  if (c >= '0' && c <= '9') {
    return c - '0';
  }
  if (c >= 'a' && c <= 'f') {
    return c - 'a' + 10;
  }
  if (c >= 'A' && c <= 'F') {
    return c - 'A' + 10;
  }
  return -1;
}

std::string hex_pairs(std::span<const std::uint8_t> bytes) {
  std::string text;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    text += fmt::format("{}{:02x}", i == 0 ? "" : " ", bytes[i]);
  }
  return text;
}

}  // namespace

std::optional<CoeType> parse_coe_type(std::string_view name) noexcept {
  for (const TypeInfo& info : kTypes) {
    if (info.name == name) {
      return info.type;
    }
  }
  return std::nullopt;
}

std::string_view coe_type_name(CoeType type) noexcept {
  return kTypes[static_cast<std::size_t>(type)].name;
}

std::string_view coe_type_names() noexcept {
  return "u8, u16, u32, u64, i8, i16, i32, i64, f32, f64, string, octets";
}

std::size_t coe_type_size(CoeType type) noexcept {
  return kTypes[static_cast<std::size_t>(type)].size;
}

std::optional<CoeType> unsigned_type_of_size(std::size_t bytes) noexcept {
  switch (bytes) {
    case 1:
      return CoeType::u8;
    case 2:
      return CoeType::u16;
    case 4:
      return CoeType::u32;
    case 8:
      return CoeType::u64;
    default:
      return std::nullopt;
  }
}

SdoAddress parse_sdo_address(std::string_view text, const std::string& where) {
  const auto fail = [&]() -> SdoAddress {
    throw InputError(where, fmt::format("expected INDEX:SUBINDEX in hexadecimal (e.g. 0x1018:01), "
                                        "got '{}'",
                                        text));
  };
  const auto colon = text.find(':');
  if (colon == std::string_view::npos) {
    return fail();
  }
  const auto parse_hex = [](std::string_view part,
                            unsigned long long max) -> std::optional<unsigned long long> {
    if (part.size() > 2 && part[0] == '0' && (part[1] == 'x' || part[1] == 'X')) {
      part.remove_prefix(2);
    }
    unsigned long long value = 0;
    const auto [end, error] = std::from_chars(part.data(), part.data() + part.size(), value, 16);
    if (part.empty() || error != std::errc() || end != part.data() + part.size() || value > max) {
      return std::nullopt;
    }
    return value;
  };
  const auto index = parse_hex(text.substr(0, colon), 0xFFFF);
  const auto subindex = parse_hex(text.substr(colon + 1), 0xFF);
  if (!index || !subindex) {
    return fail();
  }
  return {static_cast<std::uint16_t>(*index), static_cast<std::uint8_t>(*subindex)};
}

std::string format_sdo_address(SdoAddress address) {
  return fmt::format("0x{:04X}:{:02X}", address.index, address.subindex);
}

std::vector<std::uint8_t> encode_coe_value(CoeType type, std::string_view text,
                                           const std::string& where) {
  switch (type) {
    case CoeType::u8:
      return integer_bytes<std::uint8_t>(text, type, where);
    case CoeType::u16:
      return integer_bytes<std::uint16_t>(text, type, where);
    case CoeType::u32:
      return integer_bytes<std::uint32_t>(text, type, where);
    case CoeType::u64:
      return integer_bytes<std::uint64_t>(text, type, where);
    case CoeType::i8:
      return integer_bytes<std::int8_t>(text, type, where);
    case CoeType::i16:
      return integer_bytes<std::int16_t>(text, type, where);
    case CoeType::i32:
      return integer_bytes<std::int32_t>(text, type, where);
    case CoeType::i64:
      return integer_bytes<std::int64_t>(text, type, where);
    case CoeType::f32:
    case CoeType::f64: {
      const std::string copy(text);
      char* end = nullptr;
      errno = 0;
      const double value = std::strtod(copy.c_str(), &end);
      const bool fits = type == CoeType::f64 ||
                        std::fabs(value) <= static_cast<double>(std::numeric_limits<float>::max());
      if (copy.empty() || end != copy.c_str() + copy.size() || errno != 0 ||
          !std::isfinite(value) || !fits) {
        throw InputError(where, fmt::format("expected a finite number for type {}, got '{}'",
                                            coe_type_name(type), text));
      }
      std::vector<std::uint8_t> bytes(coe_type_size(type));
      if (type == CoeType::f32) {
        store_le32(bytes.data(), std::bit_cast<std::uint32_t>(static_cast<float>(value)));
      } else {
        store_le64(bytes.data(), std::bit_cast<std::uint64_t>(value));
      }
      return bytes;
    }
    case CoeType::string:
      return {text.begin(), text.end()};
    case CoeType::octets: {
      std::vector<std::uint8_t> bytes;
      int high = -1;
      for (const char c : text) {
        if (c == ' ') {
          continue;
        }
        const int digit = hex_digit(c);
        if (digit < 0) {
          throw InputError(where, fmt::format("expected hexadecimal byte pairs for type octets "
                                              "(e.g. '0a 1b'), got '{}'",
                                              text));
        }
        if (high < 0) {
          high = digit;
        } else {
          bytes.push_back(static_cast<std::uint8_t>(high * 16 + digit));
          high = -1;
        }
      }
      if (high >= 0 || bytes.empty()) {
        throw InputError(where, fmt::format("expected hexadecimal byte pairs for type octets "
                                            "(e.g. '0a 1b'), got '{}'",
                                            text));
      }
      return bytes;
    }
  }
  throw InputError(where, "unknown type");
}

std::string format_coe_value(CoeType type, std::span<const std::uint8_t> bytes) {
  const std::size_t size = coe_type_size(type);
  if (size != 0 && bytes.size() != size) {
    return hex_pairs(bytes);
  }
  const std::uint64_t raw = load_le(bytes);
  if (is_unsigned(type)) {
    return fmt::format("{} (0x{:0{}x})", raw, raw, 2 * size);
  }
  if (is_signed(type)) {
    const unsigned shift = 64U - 8U * static_cast<unsigned>(size);
    const auto value = static_cast<std::int64_t>(raw << shift) >> shift;
    return fmt::format("{}", value);
  }
  switch (type) {
    case CoeType::f32:
      return fmt::format("{}", std::bit_cast<float>(static_cast<std::uint32_t>(raw)));
    case CoeType::f64:
      return fmt::format("{}", std::bit_cast<double>(raw));
    case CoeType::string: {
      std::string text(bytes.begin(), bytes.end());
      const auto nul = text.find('\0');
      if (nul != std::string::npos) {
        text.resize(nul);
      }
      return text;
    }
    default:
      break;
  }
  return hex_pairs(bytes);
}

}  // namespace gearshift::ethercat
