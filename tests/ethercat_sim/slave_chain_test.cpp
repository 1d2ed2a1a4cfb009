#include "gearshift/ethercat_sim/slave_chain.hpp"

#include <array>

#include <gtest/gtest.h>

#include "gearshift/ethercat/in_process_transport.hpp"
#include "sim_bus.hpp"

namespace gearshift::ethercat::sim::slave_chain_test {

TEST(SlaveChain, AnswersThroughTheInProcessTransportWithTheProcessedBitSet) {
  SlaveChain chain(generic_chain_configs(2));
  InProcessTransport transport(chain);
  transport.use_manual_time(1'000'000);
  std::array<std::uint8_t, kMaxFrameBytes> out{};
  FrameBuilder builder(out);
  builder.append(Command::brd, 9, 0, reg::kType, 2);
  ASSERT_EQ(transport.send(builder.finish()), TransportStatus::ok);
  std::array<std::uint8_t, kMaxFrameBytes> in{};
  const ReceiveResult received = transport.receive(in, 0);
  ASSERT_EQ(received.status, TransportStatus::ok);
  const std::span<std::uint8_t> frame(in.data(), received.size);
  EXPECT_TRUE(frame_was_processed(frame));
  DatagramList list;
  ASSERT_EQ(parse_frame(frame, list), FrameError::none);
  EXPECT_EQ(list[0].index(), 9);
  EXPECT_EQ(list[0].working_counter(), 2);
}

TEST(SlaveChain, DropsAMalformedFrameAndCountsIt) {
  SlaveChain chain(generic_chain_configs(1));
  std::array<std::uint8_t, 60> frame{};
  frame[12] = 0x08;  // IPv4, not EtherCAT
  EXPECT_FALSE(chain.process_frame(frame, 0));
  EXPECT_EQ(chain.counters().malformed, 1U);
}

}  // namespace gearshift::ethercat::sim::slave_chain_test
