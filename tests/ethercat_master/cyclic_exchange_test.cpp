#include "gearshift/ethercat_master/cyclic_exchange.hpp"

#include <array>
#include <deque>
#include <vector>

#include <gtest/gtest.h>

#include "ethercat_master/fake_process_bus.hpp"
#include "ethercat_master/fake_slaves.hpp"
#include "gearshift/ethercat/wire.hpp"
#include "gearshift/ethercat_master/reply_matching.hpp"

namespace gearshift::ethercat::master::cyclic_exchange_test {

using fake::ProcessBus;

TEST(ProcessImage, TwoSlavesAreLaidOutOutputsFirstWithTheExpectedWorkingCounter) {
  ProcessBus bus;
  EXPECT_EQ(bus.layout.output_bytes, 12U);
  EXPECT_EQ(bus.layout.input_bytes, 20U);
  EXPECT_EQ(bus.layout.slaves[1].output_offset, 6U);
  EXPECT_EQ(bus.layout.slaves[0].input_offset, 12U);
  EXPECT_EQ(bus.layout.slaves[1].input_offset, 22U);
  EXPECT_EQ(bus.layout.expected_working_counter, 6);  // 2 x 2 outputs + 2 x 1 inputs
  const auto location = bus.layout.slaves[0].find_input(0x6000, 3);
  ASSERT_TRUE(location.has_value());
  EXPECT_EQ(location->byte_offset, 6U);
  EXPECT_EQ(location->bits, 32);
  // SM2 and SM3 from the SII's SM category, lengths from the mapping.
  const auto& s = bus.chain.slaves[1];
  EXPECT_EQ(s.u16(sm_register(2)), 0x1100);
  EXPECT_EQ(s.u16(sm_register(2) + 2), 6);
  EXPECT_EQ(s.memory[sm_register(2) + 4], 0x64);
  EXPECT_EQ(s.u16(sm_register(3)), 0x1180);
  EXPECT_EQ(s.u16(sm_register(3) + 2), 10);
}

TEST(ProcessImage, ASlaveWithoutInputsHasItsInputSmDisabledAndCountsOnlyItsOutputs) {
  SiiInfo sii = fake::default_sii();
  PdoAssignment pdos = fake::default_pdos();
  pdos.inputs.clear();
  const std::vector<SlavePdoPlan> plans{{SlaveAddress{0, 0x1001}, &sii, pdos}};
  const ProcessImageLayout layout = plan_process_image(plans);
  EXPECT_EQ(layout.expected_working_counter, 2);
  EXPECT_EQ(layout.slaves[0].sm_inputs.activate & kSmActivateEnable, 0);
  EXPECT_EQ(layout.slaves[0].sm_outputs.activate & kSmActivateEnable, kSmActivateEnable);
}

TEST(CyclicExchange, OneLrwCarriesOutputsOutAndInputsBackWithTheExpectedWorkingCounter) {
  ProcessBus bus;
  auto out = bus.exchange->slave_outputs(1);
  ASSERT_EQ(out.size(), 6U);
  out[0] = 0x34;
  out[1] = 0x12;
  bus.chain.slaves[0].memory[0x1180] = 0xAB;
  bus.chain.slaves[1].memory[0x1180 + 9] = 0xCD;
  const CycleResult result = bus.run(1);
  EXPECT_TRUE(result.returned);
  EXPECT_TRUE(result.working_counters_ok);
  EXPECT_EQ(bus.exchange->diagnostics().lrw_working_counter, 6);
  EXPECT_EQ(bus.chain.slaves[1].u16(0x1100), 0x1234);
  EXPECT_EQ(bus.chain.slaves[0].u16(0x1100), 0);
  EXPECT_EQ(bus.exchange->slave_inputs(0)[0], 0xAB);
  EXPECT_EQ(bus.exchange->slave_inputs(1)[9], 0xCD);
  EXPECT_EQ(bus.exchange->diagnostics().wkc_mismatches, 0U);
}

TEST(CyclicExchange, ALateFrameIsCountedLateAndDroppedAndItsCycleLost) {
  ProcessBus bus;
  bus.transport.delay_replies(1);
  EXPECT_FALSE(bus.run(1).returned);  // held back
  EXPECT_TRUE(bus.run(1).returned);   // its own reply comes first
  EXPECT_TRUE(bus.run(1).returned);   // the held one arrives now: late
  const BusDiagnostics& d = bus.exchange->diagnostics();
  EXPECT_EQ(d.frames_missed, 1U);
  EXPECT_EQ(d.frames_late, 1U);
  EXPECT_EQ(d.frames_lost(), 0U);  // it came back, late: not lost
  EXPECT_EQ(d.longest_missed_run, 1U);
  EXPECT_EQ(d.frames_returned, 2U);
  EXPECT_EQ(d.frames_sent, 3U);
}

TEST(ReplyMatching, AReplyOfTheFramesShapeWhoseNopCarriesAnotherNumberIsLate) {
  std::array<std::uint8_t, kMaxFrameBytes> tx{};
  FrameBuilder builder(tx);
  builder.append(Command::brd, 0x85, 0, 0x0130, 2);
  store_le32(builder.append(Command::nop, 0x85, 0, 0, 4).data(), 41);
  const std::span<const std::uint8_t> frame = builder.finish();
  DatagramList sent;
  sent.count = builder.datagram_count();
  for (std::size_t i = 0; i < sent.count; ++i) {
    sent.items[i] = DatagramView(tx.data() + builder.datagram_offset(i));
  }
  constexpr IndexRange kRange{0x80, 0x80};
  std::vector<std::uint8_t> back(frame.begin(), frame.end());
  mark_frame_processed(back);
  DatagramList reply;
  EXPECT_EQ(classify_reply(back, reply, sent, kRange), ReplyKind::match);
  store_le32(reply[1].data().data(), 41 - 128);  // the frame of 128 cycles before
  EXPECT_EQ(classify_reply(back, reply, sent, kRange), ReplyKind::late);
}

// A peer that stalls: the replies to the next `frames` frames are held, then
// all come at once, oldest first, ahead of the reply to the frame after
// them (a simulated rig whose thread was descheduled, a NIC sitting on its
// queue).
class StallingTransport final : public Transport {
 public:
  explicit StallingTransport(FrameProcessor& slaves) : slaves_(slaves) {}
  TransportStatus send(std::span<const std::uint8_t> frame) noexcept override {
    std::vector<std::uint8_t> reply(frame.begin(), frame.end());
    if (!slaves_.process_frame(reply, monotonic_now_ns())) {
      return TransportStatus::ok;
    }
    if (stall_ > 0) {
      --stall_;
      held_.push_back(std::move(reply));
      return TransportStatus::ok;
    }
    for (std::vector<std::uint8_t>& old : held_) {
      ready_.push_back(std::move(old));
    }
    held_.clear();
    ready_.push_back(std::move(reply));
    return TransportStatus::ok;
  }
  ReceiveResult receive(std::span<std::uint8_t> buffer,
                        std::int64_t /*deadline_ns*/) noexcept override {
    if (ready_.empty()) {
      return {TransportStatus::timeout, 0};
    }
    const std::vector<std::uint8_t> reply = std::move(ready_.front());
    ready_.pop_front();
    std::copy(reply.begin(), reply.end(), buffer.begin());
    return {TransportStatus::ok, reply.size()};
  }
  void stall(std::size_t frames) { stall_ = frames; }

 private:
  FrameProcessor& slaves_;
  std::size_t stall_ = 0;
  std::deque<std::vector<std::uint8_t>> held_;
  std::deque<std::vector<std::uint8_t>> ready_;
};

TEST(CyclicExchange,
     AfterAStallLongerThanTheIndexRangeNoReplyOfAnEarlierCycleIsTakenForTheCurrentOne) {
  // The 128 cyclic indices come round again: after a stall of 152 cycles
  // (38 ms at 4 kHz) the queue holds a reply with the current frame's index
  // and shape, 128 cycles old. Taken as current, it was taken again every
  // cycle after (the queue never drained): a session read the knob 32 ms
  // late from then on, and its rendering went unstable.
  ProcessBus bus;
  StallingTransport stalling(bus.chain);
  CyclicBus cyclic;
  for (std::uint16_t i = 0; i < 2; ++i) {
    cyclic.slaves.push_back(SlaveAddress{i, static_cast<std::uint16_t>(0x1001 + i)});
  }
  CyclicExchange exchange(stalling, bus.layout, cyclic, CyclicSettings{});
  // Slave 0's first input word holds the number of the cycle that read it.
  const auto cycle = [&](std::uint16_t number) {
    bus.chain.slaves[0].set_u16(0x1180, number);
    return exchange.run_cycle(monotonic_now_ns());
  };
  std::uint16_t number = 0;
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(cycle(++number).returned);
  }
  stalling.stall(152);
  for (int i = 0; i < 152; ++i) {
    EXPECT_FALSE(cycle(++number).returned) << "cycle " << number;
  }
  int returned = 0;
  for (int i = 0; i < 200; ++i) {
    const CycleResult result = cycle(++number);
    if (result.returned) {
      ++returned;
      ASSERT_EQ(load_le16(exchange.slave_inputs(0).data()), number) << "an old reply taken";
    } else {
      EXPECT_LT(i, 2) << "still missing cycles " << i << " cycles after the stall";
    }
  }
  EXPECT_GE(returned, 198);
  EXPECT_GE(exchange.diagnostics().frames_late, 152U);
}

TEST(CyclicExchange, RepliesStillOnTheirWayAfterTheLastCycleAreDrainedAsLateNotLost) {
  ProcessBus bus;
  bus.transport.delay_replies(1);
  EXPECT_FALSE(bus.run(1).returned);  // cycle 1's reply held back
  EXPECT_TRUE(bus.run(1).returned);   // cycle 2's own reply; cycle 1's queued behind it
  bus.transport.delay_replies(1);
  // The last cycle: it meets cycle 1's reply (late), and its own is held back.
  EXPECT_FALSE(bus.run(1).returned);
  const BusDiagnostics& d = bus.exchange->diagnostics();
  EXPECT_EQ(d.frames_missed, 2U);
  EXPECT_EQ(d.frames_late, 1U);
  EXPECT_EQ(d.frames_lost(), 1U);  // the last cycle's: not seen yet
  bus.transport.release_held_reply();
  EXPECT_EQ(bus.exchange->drain_late_frames(monotonic_now_ns() + 1'000'000), 1U);
  EXPECT_EQ(d.frames_late, 2U);
  EXPECT_EQ(d.frames_lost(), 0U);  // both came back
  EXPECT_EQ(d.frames_foreign, 0U);
  // Nothing more on the wire: the drain ends by its deadline with nothing.
  EXPECT_EQ(bus.exchange->drain_late_frames(monotonic_now_ns() + 1'000'000), 0U);
}

TEST(CyclicExchange, AForeignFrameIsCountedAndDropped) {
  ProcessBus bus;
  std::array<std::uint8_t, kMaxFrameBytes> buffer{};
  FrameBuilder builder(buffer);
  builder.reset(MacAddress{0x04, 0x04, 0x04, 0x04, 0x04, 0x04});
  builder.append_logical(Command::lrw, kCyclicIndexFirst, 0, 32);
  bus.transport.inject_frame(builder.finish());
  EXPECT_TRUE(bus.run(1).returned);
  EXPECT_EQ(bus.exchange->diagnostics().frames_foreign, 1U);
}

TEST(CyclicExchange, AWrongWorkingCounterIsCountedAsAMismatch) {
  ProcessBus bus;
  bus.chain.slaves[1].memory[fmmu_register(1) + 12] = 0;  // its input FMMU off
  const CycleResult result = bus.run(1);
  EXPECT_TRUE(result.returned);
  EXPECT_FALSE(result.working_counters_ok);
  EXPECT_EQ(bus.exchange->diagnostics().lrw_working_counter, 5);
  EXPECT_EQ(bus.exchange->diagnostics().wkc_mismatches, 1U);
}

TEST(CyclicExchange, NeverWaitsPastTheCycleDeadlineWhenNoReplyComes) {
  fake::SilentTransport silent;
  ProcessBus bus;
  CyclicSettings settings;
  settings.cycle_time_ns = 1'000'000;
  settings.receive_window_ns = 300'000;
  CyclicExchange exchange(silent, bus.layout, CyclicBus{{{0, 0x1001}, {1, 0x1002}}, {0, 1}},
                          settings);
  for (int i = 0; i < 20; ++i) {
    const std::int64_t start = monotonic_now_ns();
    const CycleResult result = exchange.run_cycle(start);
    const std::int64_t end = monotonic_now_ns();
    EXPECT_FALSE(result.returned);
    // Asked to wait until the deadline and no later ...
    EXPECT_LE(silent.latest_deadline_ns, start + settings.receive_window_ns);
    // ... and back well before the next cycle (a generous bound for a shared VM).
    EXPECT_LT(end - start, 50'000'000);
  }
  EXPECT_EQ(exchange.diagnostics().frames_missed, 20U);
  EXPECT_EQ(exchange.diagnostics().frames_lost(), 20U);  // none ever came back
  EXPECT_EQ(exchange.diagnostics().longest_missed_run, 20U);
}

TEST(CyclicExchange, CarriesTheLinksDatagramsInTheCyclicFrameWithoutARunner) {
  ProcessBus bus;
  bus.link.set_carrier(bus.exchange.get());
  const std::uint64_t before = bus.exchange->cycles_done();
  EXPECT_EQ(bus.link.fpwr<std::uint16_t>(0x1002, reg::kAlControl, 0x0002), 1);
  EXPECT_EQ(bus.link.fprd<std::uint16_t>(0x1002, reg::kAlStatus).value, 0x0002);
  EXPECT_EQ(bus.exchange->cycles_done(), before + 2);  // each rode in a cycle of its own
  EXPECT_EQ(bus.exchange->diagnostics().frames_returned, 2U);
}

}  // namespace gearshift::ethercat::master::cyclic_exchange_test
