// Test support: a minimal SDO client over SimBus (the master's side of the
// mailbox, written with the wire codec): whole-mailbox writes into SM0,
// polls of SM1's full bit, expedited, normal and segmented transfers.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/ethercat/mailbox.hpp"
#include "sim_bus.hpp"

namespace gearshift::ethercat::sim::testing_support {

struct SdoResult {
  std::uint32_t abort_code = 0;  // 0: done
  std::vector<std::uint8_t> data;
  int exchanges = 0;  // request/response pairs
};

class SdoClient {
 public:
  SdoClient(SimBus& bus, std::size_t position) : bus_(bus), position_(position) {
    const MailboxLayout& m = bus.slave(position).config().mailbox;
    rx_ = m;
  }

  std::vector<std::uint8_t> mailbox() const { return std::vector<std::uint8_t>(rx_.rx_size, 0); }
  std::uint8_t next_counter() {
    counter_ = next_mailbox_counter(counter_);
    return counter_;
  }

  // Writes a whole receive mailbox; the working counter.
  std::uint16_t send(const std::vector<std::uint8_t>& message) {
    return bus_.exchange(Command::fpwr, station(position_), rx_.rx_offset, message).wkc;
  }
  // The send mailbox's content when full.
  std::optional<std::vector<std::uint8_t>> receive() {
    const Reply status = bus_.read(Command::fprd, station(position_), sm_register(1) + 5, 1);
    if ((status.data.at(0) & kSmStatusMailboxFull) == 0) {
      return std::nullopt;
    }
    const Reply data = bus_.read(Command::fprd, station(position_), rx_.tx_offset, rx_.tx_size);
    EXPECT_EQ(data.wkc, 1);
    return data.data;
  }
  SdoMessage request(const std::vector<std::uint8_t>& message, std::vector<std::uint8_t>& raw) {
    EXPECT_EQ(send(message), 1);
    const auto reply = receive();
    SdoMessage response;
    if (!reply) {
      ADD_FAILURE() << "no reply in the send mailbox";
      return response;
    }
    raw = *reply;
    EXPECT_EQ(decode_sdo_response(raw, response), MailboxError::none);
    return response;
  }

  SdoResult upload(SdoAddress address, bool complete_access = false) {
    SdoResult result;
    std::vector<std::uint8_t> out = mailbox();
    std::vector<std::uint8_t> raw;
    encode_sdo_upload_initiate(out, next_counter(), address, complete_access);
    SdoMessage response = request(out, raw);
    ++result.exchanges;
    if (response.kind == SdoKind::abort) {
      result.abort_code = response.abort_code;
      return result;
    }
    result.data.assign(response.data.begin(), response.data.end());
    if (response.kind == SdoKind::upload_expedited_response) {
      return result;
    }
    const std::size_t size = response.complete_size;
    bool toggle = false;
    while (result.data.size() < size && result.exchanges < 100) {
      out = mailbox();
      encode_sdo_upload_segment_request(out, next_counter(), toggle);
      response = request(out, raw);
      ++result.exchanges;
      if (response.kind == SdoKind::abort) {
        result.abort_code = response.abort_code;
        return result;
      }
      EXPECT_EQ(response.kind, SdoKind::upload_segment_response);
      EXPECT_EQ(response.toggle, toggle);
      result.data.insert(result.data.end(), response.data.begin(), response.data.end());
      toggle = !toggle;
      if (response.last_segment) {
        break;
      }
    }
    return result;
  }

  SdoResult download(SdoAddress address, const std::vector<std::uint8_t>& data) {
    SdoResult result;
    std::vector<std::uint8_t> out = mailbox();
    std::vector<std::uint8_t> raw;
    const EncodedSdo first = encode_sdo_download_initiate(out, next_counter(), address, data);
    SdoMessage response = request(out, raw);
    ++result.exchanges;
    if (response.kind == SdoKind::abort) {
      result.abort_code = response.abort_code;
      return result;
    }
    EXPECT_EQ(response.kind, SdoKind::download_response);
    std::size_t sent = first.data_bytes;
    bool toggle = false;
    while (sent < data.size() && result.exchanges < 100) {
      out = mailbox();
      const EncodedSdo segment = encode_sdo_download_segment(
          out, next_counter(), toggle,
          std::span<const std::uint8_t>(data.data() + sent, data.size() - sent));
      response = request(out, raw);
      ++result.exchanges;
      if (response.kind == SdoKind::abort) {
        result.abort_code = response.abort_code;
        return result;
      }
      EXPECT_EQ(response.kind, SdoKind::download_segment_response);
      sent += segment.data_bytes;
      toggle = !toggle;
    }
    return result;
  }

 private:
  SimBus& bus_;
  std::size_t position_;
  MailboxLayout rx_;
  std::uint8_t counter_ = 0;
};

}  // namespace gearshift::ethercat::sim::testing_support
