// CoE SDO transfers with one slave over its mailbox (ETG.1000.6 5.6.2, the
// SDO protocol of CiA 301 7.2.4.3 as CoE carries it): upload and download,
// expedited (1 to 4 bytes), normal (the data in the initiate message) and
// segmented (the rest in segments with an alternating toggle bit), complete
// access when asked for. An abort from the slave throws an Error with the
// abort code and its text: "slave 0 (0x1001): SDO download 0x1C12:00
// aborted: 0x06010002 attempt to write a read only object".
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "gearshift/ethercat/mailbox.hpp"
#include "gearshift/ethercat/wire.hpp"
#include "gearshift/ethercat_master/mailbox_client.hpp"

namespace gearshift::ethercat::master {

// "0x1C12:00", the form messages use for an object.
std::string describe(SdoAddress address);

class SdoClient {
 public:
  // Assumption: no CoE object this master reads is larger than 1 MiB; a
  // slave announcing more is refused rather than trusted.
  static constexpr std::size_t kMaxUploadBytes = std::size_t{1} << 20;

  explicit SdoClient(MailboxClient& mailbox) noexcept : mailbox_(mailbox) {}

  std::vector<std::uint8_t> upload(SdoAddress address, bool complete_access = false);
  void download(SdoAddress address, std::span<const std::uint8_t> data,
                bool complete_access = false);

  // Typed access to objects of the CiA 301 basic types (UNSIGNED8..64,
  // INTEGER8..64, REAL32, REAL64): exactly the type's size is sent (a slave
  // refuses 4 bytes for a u8 with 0x06070010), and an upload of another
  // size throws.
  template <typename T>
  T read(SdoAddress address) {
    static_assert(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>);
    const std::vector<std::uint8_t> bytes = upload(address);
    check_size(address, bytes.size(), sizeof(T));
    if constexpr (std::is_floating_point_v<T>) {
      using Bits = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;
      const auto bits = static_cast<Bits>(load_le(bytes));
      T value{};
      std::memcpy(&value, &bits, sizeof(T));
      return value;
    } else {
      return static_cast<T>(load_le(bytes));
    }
  }
  template <typename T>
  void write(SdoAddress address, T value) {
    static_assert(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>);
    std::array<std::uint8_t, sizeof(T)> bytes{};
    if constexpr (std::is_floating_point_v<T>) {
      using Bits = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;
      Bits bits{};
      std::memcpy(&bits, &value, sizeof(T));
      store_le(bytes, bits);
    } else {
      store_le(bytes, static_cast<std::uint64_t>(value));
    }
    download(address, bytes);
  }
  // VISIBLE_STRING: the bytes up to the first NUL, if any.
  std::string read_string(SdoAddress address);
  void write_string(SdoAddress address, const std::string& text);

  MailboxClient& mailbox() noexcept { return mailbox_; }

 private:
  // Sends what the mailbox's outgoing area holds and decodes the reply;
  // throws on an abort or a reply of another kind than `expected`.
  SdoMessage exchange(const char* what, SdoAddress address, SdoKind expected,
                      SdoKind alternative = SdoKind::abort);
  void check_size(SdoAddress address, std::size_t got, std::size_t expected) const;

  MailboxClient& mailbox_;
};

}  // namespace gearshift::ethercat::master
