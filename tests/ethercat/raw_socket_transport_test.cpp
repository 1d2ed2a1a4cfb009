#include "gearshift/ethercat/raw_socket_transport.hpp"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "ethercat/shell_command.hpp"
#include "ethercat/veth_pair.hpp"
#include "gearshift/ethercat/frame.hpp"

// The veth scenario needs root and a network namespace of its own: the test
// RawSocketTransport.ExchangesFramesOverAVethPairInAPrivateNetworkNamespace
// runs this executable again under `unshare -n` with kScenarioEnv set, and
// only then is the scenario test registered (so a plain run never lists it).
namespace gearshift::ethercat::raw_socket_test {

using test_support::CommandResult;
using test_support::on_path;
using test_support::run_self;

constexpr const char* kScenarioEnv = "GEARSHIFT_RAW_SOCKET_VETH_SCENARIO";
constexpr const char* kNoCapabilityEnv = "GEARSHIFT_RAW_SOCKET_NO_CAP_NET_RAW";
constexpr std::int64_t kMs = 1'000'000;

std::vector<std::uint8_t> brd_al_status_frame(std::uint8_t index) {
  std::array<std::uint8_t, kMaxFrameBytes> buffer{};
  FrameBuilder builder(buffer);
  builder.append(Command::brd, index, 0, 0x0130, 2);
  const auto frame = builder.finish();
  return {frame.begin(), frame.end()};
}

void expect_capability_error() {
  try {
    RawSocketTransport transport("lo");
    FAIL() << "opened a raw socket without CAP_NET_RAW";
  } catch (const TransportError& error) {
    EXPECT_STREQ(error.what(),
                 "opening a raw socket on lo needs CAP_NET_RAW (run as root or "
                 "`setcap cap_net_raw+ep`)");
  }
}

TEST(RawSocketTransport, AnUnknownInterfaceIsNamedInTheError) {
  try {
    RawSocketTransport transport("gsnosuch0");
    FAIL() << "opened a socket on a missing interface";
  } catch (const TransportError& error) {
    EXPECT_STREQ(error.what(), "no network interface 'gsnosuch0'");
  }
  EXPECT_THROW(RawSocketTransport("an-interface-name-too-long"), TransportError);
  EXPECT_THROW(RawSocketTransport(""), TransportError);
}

TEST(RawSocketTransport, WithoutCapNetRawTheErrorNamesTheCapability) {
  if (::geteuid() != 0) {
    expect_capability_error();  // an unprivileged user meets it directly
    return;
  }
  if (!on_path("setpriv")) {
    GTEST_SKIP() << "setpriv (util-linux) is missing: cannot drop CAP_NET_RAW for the check";
  }
  // Root without CAP_NET_RAW in its bounding set (so the exec'd test has it
  // in no capability set).
  const CommandResult run = run_self("setpriv --bounding-set -net_raw --inh-caps -net_raw",
                                     kNoCapabilityEnv, "RawSocketTransportWithoutCapNetRaw.*");
  EXPECT_EQ(run.exit_status, 0) << run.output;
  EXPECT_NE(run.output.find("[  PASSED  ] 1 test."), std::string::npos) << run.output;
}

TEST(RawSocketTransport, ExchangesFramesOverAVethPairInAPrivateNetworkNamespace) {
  if (const std::string reason = test_support::why_no_network_namespace(); !reason.empty()) {
    GTEST_SKIP() << reason;
  }
  const CommandResult run =
      run_self("timeout 20 unshare -n", kScenarioEnv, "RawSocketTransportInNamespace.*");
  EXPECT_EQ(run.exit_status, 0) << run.output;
  EXPECT_NE(run.output.find("[  PASSED  ] 1 test."), std::string::npos) << run.output;
}

class NoCapabilityScenario : public testing::Test {
 public:
  void TestBody() override { expect_capability_error(); }
};

// Inside a fresh network namespace: ecm0 (the master's end) and ecs0 (the
// slaves' end) of a veth pair.
class VethScenario : public testing::Test {
 public:
  void TestBody() override {
    ASSERT_EQ(std::system(test_support::kCreateVethPair), 0);
    RawSocketTransport master("ecm0");
    RawSocketTransport slaves("ecs0", RawSocketTransport::Role::slaves);
    std::array<std::uint8_t, kMaxFrameBytes> buffer{};

    ASSERT_EQ(test_support::wait_for_carrier(master, buffer), TransportStatus::timeout);
    ReceiveResult result;

    // The master's request reaches the slaves' end unchanged.
    const std::vector<std::uint8_t> request = brd_al_status_frame(0x42);
    ASSERT_EQ(master.send(request), TransportStatus::ok);
    result = slaves.receive(buffer, monotonic_now_ns() + 1000 * kMs);
    ASSERT_EQ(result.status, TransportStatus::ok);
    ASSERT_EQ(result.size, request.size());
    EXPECT_TRUE(std::equal(request.begin(), request.end(), buffer.begin()));

    // The master never reads its own request back, and a receive with
    // nothing to read ends at its deadline, not before and not much after.
    std::int64_t deadline = monotonic_now_ns() + 20 * kMs;
    result = master.receive(buffer, deadline);
    EXPECT_EQ(result.status, TransportStatus::timeout);
    EXPECT_GE(monotonic_now_ns(), deadline);
    EXPECT_LT(monotonic_now_ns(), deadline + 500 * kMs);
    EXPECT_EQ(master.frames_dropped_foreign(), 0U);

    // A frame nobody processed (another master's) and an EtherCAT frame of
    // another type are dropped and counted.
    ASSERT_EQ(slaves.send(request), TransportStatus::ok);
    std::vector<std::uint8_t> other_type = request;
    mark_frame_processed(other_type);
    other_type[kEthernetHeaderBytes + 1] = 0x40;  // EtherCAT header type 4
    ASSERT_EQ(slaves.send(other_type), TransportStatus::ok);
    result = master.receive(buffer, monotonic_now_ns() + 20 * kMs);
    EXPECT_EQ(result.status, TransportStatus::timeout);
    EXPECT_EQ(master.frames_dropped_foreign(), 2U);

    // The reply, processed by the "slaves", comes through with its WKC.
    std::vector<std::uint8_t> reply = request;
    mark_frame_processed(reply);
    DatagramList datagrams;
    ASSERT_EQ(parse_frame(reply, datagrams), FrameError::none);
    datagrams[0].set_working_counter(2);
    ASSERT_EQ(slaves.send(reply), TransportStatus::ok);
    result = master.receive(buffer, monotonic_now_ns() + 1000 * kMs);
    ASSERT_EQ(result.status, TransportStatus::ok);
    const std::span<std::uint8_t> received(buffer.data(), result.size);
    EXPECT_TRUE(frame_was_processed(received));
    ASSERT_EQ(parse_frame(received, datagrams), FrameError::none);
    EXPECT_EQ(datagrams[0].index(), 0x42);
    EXPECT_EQ(datagrams[0].working_counter(), 2);

    // The slaves' side drops processed frames (replies are not requests).
    ASSERT_EQ(master.send(reply), TransportStatus::ok);
    result = slaves.receive(buffer, monotonic_now_ns() + 20 * kMs);
    EXPECT_EQ(result.status, TransportStatus::timeout);
    EXPECT_EQ(slaves.frames_dropped_foreign(), 1U);

    // A deadline already past returns at once.
    const std::int64_t before = monotonic_now_ns();
    EXPECT_EQ(master.receive(buffer, before - 1).status, TransportStatus::timeout);
    EXPECT_LT(monotonic_now_ns() - before, 100 * kMs);

    // The peer going down drops ecm0's carrier: link_down, within 1 s.
    ASSERT_EQ(std::system("ip link set ecs0 down"), 0);
    for (int i = 0; i < 50 && result.status != TransportStatus::link_down; ++i) {
      result = master.receive(buffer, monotonic_now_ns() + 20 * kMs);
    }
    EXPECT_EQ(result.status, TransportStatus::link_down);

    // The master's own interface down: send fails with link_down at once.
    ASSERT_EQ(std::system("ip link set ecm0 down"), 0);
    EXPECT_EQ(master.send(request), TransportStatus::link_down);
    EXPECT_EQ(master.receive(buffer, monotonic_now_ns() + 20 * kMs).status,
              TransportStatus::link_down);
  }
};

// Registered only in the child processes the tests above start.
const bool kChildTestsRegistered = [] {
  if (std::getenv(kScenarioEnv) != nullptr) {
    testing::RegisterTest("RawSocketTransportInNamespace", "VethScenario", nullptr, nullptr,
                          __FILE__, __LINE__, []() -> testing::Test* { return new VethScenario; });
  }
  if (std::getenv(kNoCapabilityEnv) != nullptr) {
    testing::RegisterTest("RawSocketTransportWithoutCapNetRaw", "NoCapabilityScenario", nullptr,
                          nullptr, __FILE__, __LINE__,
                          []() -> testing::Test* { return new NoCapabilityScenario; });
  }
  return true;
}();

}  // namespace gearshift::ethercat::raw_socket_test
