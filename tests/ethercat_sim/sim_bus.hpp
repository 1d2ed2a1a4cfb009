// Test support: a chain of simulated slaves driven with frames built by
// FrameBuilder, the way a master would, with a manual clock. Each call
// sends one frame and returns what came back.
#pragma once

#include <array>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/ethercat/frame.hpp"
#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat/wire.hpp"
#include "gearshift/ethercat_sim/slave_chain.hpp"

namespace gearshift::ethercat::sim::testing_support {

struct Reply {
  bool returned = false;
  std::uint16_t wkc = 0;
  std::uint16_t adp = 0;
  std::uint16_t irq = 0;
  std::vector<std::uint8_t> data;

  std::uint16_t u16(std::size_t at = 0) const { return load_le16(data.data() + at); }
  std::uint32_t u32(std::size_t at = 0) const { return load_le32(data.data() + at); }
  std::uint64_t u64(std::size_t at = 0) const { return load_le64(data.data() + at); }
};

// One datagram of a multi-datagram frame.
struct Request {
  Command command = Command::nop;
  std::uint16_t adp = 0;
  std::uint16_t ado = 0;
  std::vector<std::uint8_t> data;
};

// AL control / status values.
constexpr auto kInit = static_cast<std::uint16_t>(AlState::init);
constexpr auto kPreop = static_cast<std::uint16_t>(AlState::preop);
constexpr auto kSafeop = static_cast<std::uint16_t>(AlState::safeop);
constexpr auto kOp = static_cast<std::uint16_t>(AlState::op);
constexpr std::uint16_t kAck = kAlErrorFlag;  // AL control: acknowledge

constexpr std::uint16_t station(std::size_t position) {
  return static_cast<std::uint16_t>(0x1001 + position);
}

class SimBus {
 public:
  explicit SimBus(std::vector<SlaveConfig> configs, ChainConfig chain = {})
      : chain_(std::move(configs), chain) {}

  SlaveChain& chain() { return chain_; }
  // Called right before and after the chain processes each frame (the
  // allocation test counts in between).
  using FrameHook = void (*)();
  void set_frame_hooks(FrameHook before, FrameHook after) {
    before_ = before;
    after_ = after;
  }
  SimulatedSlave& slave(std::size_t position) { return chain_.slave(position); }
  std::int64_t now_ns() const { return now_ns_; }
  void advance(std::int64_t ns) { now_ns_ += ns; }

  // A frame of several datagrams; the replies in order (empty when lost).
  std::vector<Reply> frame(const std::vector<Request>& requests) {
    FrameBuilder builder(buffer_);
    for (const Request& r : requests) {
      const auto data =
          builder.append(r.command, 0x42, r.adp, r.ado, static_cast<std::uint16_t>(r.data.size()));
      std::copy(r.data.begin(), r.data.end(), data.begin());
    }
    const auto built = builder.finish();
    std::vector<std::uint8_t> bytes(built.begin(), built.end());
    std::vector<Reply> replies;
    if (!process(bytes)) {
      return replies;
    }
    EXPECT_TRUE(frame_was_processed(bytes));
    DatagramList list;
    EXPECT_EQ(parse_frame(bytes, list), FrameError::none);
    for (const DatagramView& d : list) {
      Reply reply;
      reply.returned = true;
      reply.wkc = d.working_counter();
      reply.adp = d.adp();
      reply.irq = d.irq();
      reply.data.assign(d.data().begin(), d.data().end());
      replies.push_back(reply);
    }
    return replies;
  }

  Reply exchange(Command command, std::uint16_t adp, std::uint16_t ado,
                 std::vector<std::uint8_t> data) {
    const auto replies = frame({{command, adp, ado, std::move(data)}});
    return replies.empty() ? Reply{} : replies.front();
  }
  Reply read(Command command, std::uint16_t adp, std::uint16_t ado, std::size_t length) {
    return exchange(command, adp, ado, std::vector<std::uint8_t>(length, 0));
  }
  Reply write16(Command command, std::uint16_t adp, std::uint16_t ado, std::uint16_t value) {
    return exchange(command, adp, ado,
                    {static_cast<std::uint8_t>(value), static_cast<std::uint8_t>(value >> 8)});
  }
  std::uint16_t fprd16(std::size_t position, std::uint16_t ado) {
    return read(Command::fprd, station(position), ado, 2).u16();
  }

  // Station addresses 0x1001.. by position.
  void assign_addresses() {
    for (std::size_t i = 0; i < chain_.size(); ++i) {
      ASSERT_EQ(write16(Command::apwr, auto_increment_address(static_cast<std::uint16_t>(i)),
                        reg::kStationAddress, station(i))
                    .wkc,
                1);
    }
  }

  // SM0/SM1 as the slave's SII says, in one 16-byte write.
  void configure_mailboxes(std::size_t position) {
    const MailboxLayout& m = slave(position).config().mailbox;
    std::vector<std::uint8_t> sms(16, 0);
    SyncManagerRecord{m.rx_offset, m.rx_size, m.rx_control, 0, kSmActivateEnable, 0}.encode(
        std::span<std::uint8_t, 8>(sms.data(), 8));
    SyncManagerRecord{m.tx_offset, m.tx_size, m.tx_control, 0, kSmActivateEnable, 0}.encode(
        std::span<std::uint8_t, 8>(sms.data() + 8, 8));
    ASSERT_EQ(exchange(Command::fpwr, station(position), sm_register(0), sms).wkc, 1);
  }

  // SM2/SM3 with the mapped lengths and one FMMU each at logical
  // `logical` (outputs) and `logical + outputs` (inputs).
  void configure_process_data(std::size_t position, std::uint32_t logical) {
    SimulatedSlave& s = slave(position);
    const auto outputs = static_cast<std::uint16_t>(s.mapped_output_bytes());
    const auto inputs = static_cast<std::uint16_t>(s.mapped_input_bytes());
    const ProcessDataLayout& pd = s.config().process_data;
    std::vector<std::uint8_t> sms(16, 0);
    SyncManagerRecord{pd.outputs_start, outputs, pd.outputs_control, 0, kSmActivateEnable, 0}
        .encode(std::span<std::uint8_t, 8>(sms.data(), 8));
    SyncManagerRecord{pd.inputs_start, inputs, pd.inputs_control, 0, kSmActivateEnable, 0}.encode(
        std::span<std::uint8_t, 8>(sms.data() + 8, 8));
    ASSERT_EQ(exchange(Command::fpwr, station(position), sm_register(2), sms).wkc, 1);
    std::vector<std::uint8_t> fmmus(32, 0);
    FmmuRecord out{logical, outputs, 0, 7, pd.outputs_start, 0, kFmmuTypeWrite, 1};
    FmmuRecord in{logical + outputs, inputs, 0, 7, pd.inputs_start, 0, kFmmuTypeRead, 1};
    out.encode(std::span<std::uint8_t, 16>(fmmus.data(), 16));
    in.encode(std::span<std::uint8_t, 16>(fmmus.data() + 16, 16));
    ASSERT_EQ(exchange(Command::fpwr, station(position), fmmu_register(0), fmmus).wkc, 1);
  }

  // Requests `state`, lets the firmware act and returns AL status and code.
  std::pair<std::uint16_t, std::uint16_t> request_state(std::size_t position,
                                                        std::uint16_t control) {
    EXPECT_EQ(write16(Command::fpwr, station(position), reg::kAlControl, control).wkc, 1);
    const Reply status = read(Command::fprd, station(position), reg::kAlStatus, 6);
    return {status.u16(0), status.u16(4)};
  }

  // One LRW over `image`; returns the reply (data = the image after it).
  Reply lrw(std::uint32_t logical, std::vector<std::uint8_t> image) {
    FrameBuilder builder(buffer_);
    const auto data =
        builder.append_logical(Command::lrw, 7, logical, static_cast<std::uint16_t>(image.size()));
    std::copy(image.begin(), image.end(), data.begin());
    const auto built = builder.finish();
    std::vector<std::uint8_t> bytes(built.begin(), built.end());
    Reply reply;
    if (!process(bytes)) {
      return reply;
    }
    DatagramList list;
    EXPECT_EQ(parse_frame(bytes, list), FrameError::none);
    reply.returned = true;
    reply.wkc = list[0].working_counter();
    reply.data.assign(list[0].data().begin(), list[0].data().end());
    return reply;
  }

 private:
  bool process(std::vector<std::uint8_t>& bytes) {
    if (before_ != nullptr) {
      before_();
    }
    const bool returned = chain_.process_frame(bytes, now_ns_);
    if (after_ != nullptr) {
      after_();
    }
    return returned;
  }

  SlaveChain chain_;
  FrameHook before_ = nullptr;
  FrameHook after_ = nullptr;
  std::int64_t now_ns_ = 5'000'000'000;
  std::array<std::uint8_t, kMaxFrameBytes> buffer_{};
};

}  // namespace gearshift::ethercat::sim::testing_support
