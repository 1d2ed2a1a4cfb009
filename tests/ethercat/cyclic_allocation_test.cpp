// Counts heap allocations on the wire layer's cyclic paths: building and
// parsing the cyclic frame, and RawSocketTransport's send and receive over
// a veth pair (in a private network namespace, as root). Replaces the global
// allocation functions, so it is an executable of its own.
#include <array>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "ethercat/shell_command.hpp"
#include "ethercat/veth_pair.hpp"
#include "gearshift/ethercat/frame.hpp"
#include "gearshift/ethercat/raw_socket_transport.hpp"
#include "gearshift/ethercat/registers.hpp"

namespace gearshift::ethercat::cyclic_allocation_test {

using testing_support::CountAllocations;

constexpr const char* kScenarioEnv = "GEARSHIFT_CYCLIC_ALLOCATION_VETH_SCENARIO";
constexpr std::int64_t kMs = 1'000'000;

// The two-slave cyclic frame: LRW, FRMW 0x0910, BRD 0x0130, FPRD 0x092C.
std::span<const std::uint8_t> build_cyclic_frame(FrameBuilder& builder, std::uint8_t index) {
  builder.reset();
  builder.append_logical(Command::lrw, index, 0x00010000, 32);
  builder.append(Command::frmw, static_cast<std::uint8_t>(index + 1), 0x1001, reg::kDcSystemTime,
                 8);
  builder.append(Command::brd, static_cast<std::uint8_t>(index + 2), 0, reg::kAlStatus, 2);
  builder.append(Command::fprd, static_cast<std::uint8_t>(index + 3), 0x1002,
                 reg::kDcSystemTimeDifference, 4);
  return builder.finish();
}

TEST(EthercatCyclicAllocation, CounterSeesAnAllocation) {
  // Guards the test itself (an explicit call: a new-expression whose result
  // is unused may be omitted by the compiler).
  const CountAllocations counter;
  void* const p = ::operator new(sizeof(int));
  ::operator delete(p);
  EXPECT_GE(counter.count(), 1);
}

TEST(EthercatCyclicAllocation, BuildingAndParsingTheCyclicFrameAllocatesNothing) {
  std::array<std::uint8_t, kMaxFrameBytes> buffer{};
  std::array<std::uint8_t, kMaxFrameBytes> reply{};
  FrameBuilder builder(buffer);
  const CountAllocations counter;
  for (int cycle = 0; cycle < 1000; ++cycle) {
    const auto frame = build_cyclic_frame(builder, static_cast<std::uint8_t>(cycle));
    std::copy(frame.begin(), frame.end(), reply.begin());
    const std::span<std::uint8_t> received(reply.data(), frame.size());
    mark_frame_processed(received);
    DatagramList list;
    ASSERT_EQ(parse_frame(received, list), FrameError::none);
    ASSERT_EQ(list.count, 4U);
    list[0].set_working_counter(6);
    ASSERT_TRUE(frame_was_processed(received));
  }
  EXPECT_EQ(counter.count(), 0);
}

TEST(EthercatCyclicAllocation, RawSocketSendAndReceiveAllocateNothing) {
  if (const std::string reason = test_support::why_no_network_namespace(); !reason.empty()) {
    GTEST_SKIP() << reason;
  }
  const test_support::CommandResult run = test_support::run_self(
      "timeout 20 unshare -n", kScenarioEnv, "EthercatCyclicAllocationInNamespace.*");
  EXPECT_EQ(run.exit_status, 0) << run.output;
  EXPECT_NE(run.output.find("[  PASSED  ] 1 test."), std::string::npos) << run.output;
}

// In the private namespace: 200 cycles of request, reply and a timed-out
// receive, then receives with the link down, all counted.
class VethScenario : public testing::Test {
 public:
  void TestBody() override {
    ASSERT_EQ(std::system(test_support::kCreateVethPair), 0);
    RawSocketTransport master("ecm0");
    RawSocketTransport slaves("ecs0", RawSocketTransport::Role::slaves);
    std::array<std::uint8_t, kMaxFrameBytes> tx{};
    std::array<std::uint8_t, kMaxFrameBytes> rx{};
    FrameBuilder builder(tx);
    ASSERT_EQ(test_support::wait_for_carrier(master, rx), TransportStatus::timeout);
    ReceiveResult result;

    const CountAllocations counter;
    int replies = 0;
    for (int cycle = 0; cycle < 200; ++cycle) {
      const auto frame = build_cyclic_frame(builder, static_cast<std::uint8_t>(cycle));
      ASSERT_EQ(master.send(frame), TransportStatus::ok);
      result = slaves.receive(rx, monotonic_now_ns() + 1000 * kMs);
      ASSERT_EQ(result.status, TransportStatus::ok);
      const std::span<std::uint8_t> request(rx.data(), result.size);
      mark_frame_processed(request);
      ASSERT_EQ(slaves.send(request), TransportStatus::ok);
      result = master.receive(rx, monotonic_now_ns() + 1000 * kMs);
      replies += result.status == TransportStatus::ok ? 1 : 0;
    }
    EXPECT_EQ(master.receive(rx, monotonic_now_ns() + 1 * kMs).status, TransportStatus::timeout);
    const long allocations_while_up = counter.count();
    // The peer down (ip allocates in its own process, not in this one).
    ASSERT_EQ(std::system("ip link set ecs0 down"), 0);
    for (int i = 0; i < 50 && result.status != TransportStatus::link_down; ++i) {
      result = master.receive(rx, monotonic_now_ns() + 20 * kMs);
    }
    EXPECT_EQ(result.status, TransportStatus::link_down);
    EXPECT_EQ(replies, 200);
    EXPECT_EQ(allocations_while_up, 0);
  }
};

const bool kChildTestRegistered = [] {
  if (std::getenv(kScenarioEnv) != nullptr) {
    testing::RegisterTest("EthercatCyclicAllocationInNamespace", "VethScenario", nullptr, nullptr,
                          __FILE__, __LINE__, []() -> testing::Test* { return new VethScenario; });
  }
  return true;
}();

}  // namespace gearshift::ethercat::cyclic_allocation_test
