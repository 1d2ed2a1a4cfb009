// Little-endian loads and stores: every multi-byte EtherCAT field is
// little-endian on the wire (ETG.1000.4, "EtherCAT Slave Controller
// Technology", Beckhoff, Section I, 2.2), whatever the host's byte order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace gearshift::ethercat {

constexpr std::uint16_t load_le16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}

constexpr std::uint32_t load_le32(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

constexpr std::uint64_t load_le64(const std::uint8_t* p) noexcept {
  return static_cast<std::uint64_t>(load_le32(p)) |
         (static_cast<std::uint64_t>(load_le32(p + 4)) << 32);
}

constexpr void store_le16(std::uint8_t* p, std::uint16_t value) noexcept {
  p[0] = static_cast<std::uint8_t>(value);
  p[1] = static_cast<std::uint8_t>(value >> 8);
}

constexpr void store_le32(std::uint8_t* p, std::uint32_t value) noexcept {
  for (int i = 0; i < 4; ++i) {
    p[i] = static_cast<std::uint8_t>(value >> (8 * i));
  }
}

constexpr void store_le64(std::uint8_t* p, std::uint64_t value) noexcept {
  store_le32(p, static_cast<std::uint32_t>(value));
  store_le32(p + 4, static_cast<std::uint32_t>(value >> 32));
}

// Loads `size` (1..8) bytes as an unsigned little-endian integer.
constexpr std::uint64_t load_le(std::span<const std::uint8_t> bytes) noexcept {
  std::uint64_t value = 0;
  for (std::size_t i = 0; i < bytes.size() && i < 8; ++i) {
    value |= static_cast<std::uint64_t>(bytes[i]) << (8 * i);
  }
  return value;
}

constexpr void store_le(std::span<std::uint8_t> bytes, std::uint64_t value) noexcept {
  for (std::size_t i = 0; i < bytes.size() && i < 8; ++i) {
    bytes[i] = static_cast<std::uint8_t>(value >> (8 * i));
  }
}

}  // namespace gearshift::ethercat
