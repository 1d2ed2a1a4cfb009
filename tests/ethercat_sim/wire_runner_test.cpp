#include "gearshift/ethercat_sim/wire_runner.hpp"

#include <array>
#include <chrono>
#include <cstdlib>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "ethercat/shell_command.hpp"
#include "ethercat/veth_pair.hpp"
#include "gearshift/ethercat/frame.hpp"
#include "gearshift/ethercat/raw_socket_transport.hpp"
#include "gearshift/ethercat/registers.hpp"

namespace gearshift::ethercat::sim::wire_runner_test {

// The slaves' end of a wire in memory: the test puts frames in, the
// runner's replies come out. Receive waits up to its deadline, like a
// socket, so the runner does not spin.
class MemoryWire final : public Transport {
 public:
  void put(std::span<const std::uint8_t> frame) {
    const std::lock_guard<std::mutex> lock(mutex_);
    inbound_.emplace_back(frame.begin(), frame.end());
  }
  std::vector<std::vector<std::uint8_t>> sent() {
    const std::lock_guard<std::mutex> lock(mutex_);
    return sent_;
  }
  TransportStatus send(std::span<const std::uint8_t> frame) noexcept override {
    const std::lock_guard<std::mutex> lock(mutex_);
    sent_.emplace_back(frame.begin(), frame.end());
    return TransportStatus::ok;
  }
  ReceiveResult receive(std::span<std::uint8_t> buffer,
                        std::int64_t deadline_ns) noexcept override {
    while (true) {
      {
        const std::lock_guard<std::mutex> lock(mutex_);
        if (!inbound_.empty()) {
          const std::vector<std::uint8_t> frame = std::move(inbound_.front());
          inbound_.pop_front();
          std::copy(frame.begin(), frame.end(), buffer.begin());
          return {TransportStatus::ok, frame.size()};
        }
      }
      if (monotonic_now_ns() >= deadline_ns) {
        return {TransportStatus::timeout, 0};
      }
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
  }

 private:
  std::mutex mutex_;
  std::deque<std::vector<std::uint8_t>> inbound_;
  std::vector<std::vector<std::uint8_t>> sent_;
};

std::vector<std::uint8_t> brd_frame() {
  std::array<std::uint8_t, kMaxFrameBytes> buffer{};
  FrameBuilder builder(buffer);
  builder.append(Command::brd, 1, 0, reg::kType, 2);
  const auto frame = builder.finish();
  return {frame.begin(), frame.end()};
}

template <typename Predicate>
bool wait_for(Predicate done) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (!done()) {
    if (std::chrono::steady_clock::now() > until) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

TEST(WireRunner, AnswersFramesOnTheTransportUntilStopped) {
  SlaveChain chain(generic_chain_configs(2));
  MemoryWire wire;
  WireRunner runner(wire, chain);
  std::atomic<bool> stop{false};
  std::thread serving([&] { runner.run(stop); });
  wire.put(brd_frame());
  wire.put(brd_frame());
  const bool answered = wait_for([&] { return wire.sent().size() == 2; });
  stop = true;
  serving.join();
  ASSERT_TRUE(answered);
  std::vector<std::uint8_t> reply = wire.sent()[0];
  DatagramList list;
  ASSERT_EQ(parse_frame(reply, list), FrameError::none);
  EXPECT_EQ(list[0].working_counter(), 2);
  EXPECT_TRUE(frame_was_processed(reply));
  const WireRunnerCounts counts = runner.counts();
  EXPECT_EQ(counts.frames_received, 2U);
  EXPECT_EQ(counts.frames_answered, 2U);
}

TEST(WireRunner, AppliesScheduledFaultsAtTheirTime) {
  SlaveChain chain(generic_chain_configs(1));
  MemoryWire wire;
  WireRunner runner(wire, chain, {parse_fault_spec("break-chain@0.05", "test")});
  std::atomic<bool> stop{false};
  std::thread serving([&] { runner.run(stop); });
  wire.put(brd_frame());
  const bool first = wait_for([&] { return wire.sent().size() == 1; });
  const bool applied = wait_for([&] { return runner.counts().faults_applied == 1; });
  wire.put(brd_frame());
  const bool dropped = wait_for([&] { return runner.counts().frames_dropped == 1; });
  stop = true;
  serving.join();
  EXPECT_TRUE(first);
  EXPECT_TRUE(applied);
  EXPECT_TRUE(dropped);
  EXPECT_EQ(wire.sent().size(), 1U);
}

// Over a real interface: the slaves' end of a veth pair in a private
// network namespace (this executable runs again under `unshare -n` with
// kVethEnv set; only then is the scenario registered).
constexpr const char* kVethEnv = "GEARSHIFT_SIM_WIRE_RUNNER_VETH";

class VethScenario : public testing::Test {
 public:
  void TestBody() override {
    ASSERT_EQ(std::system(ethercat::test_support::kCreateVethPair), 0);
    RawSocketTransport master("ecm0");
    RawSocketTransport slaves("ecs0", RawSocketTransport::Role::slaves);
    std::array<std::uint8_t, kMaxFrameBytes> buffer{};
    ASSERT_EQ(ethercat::test_support::wait_for_carrier(master, buffer), TransportStatus::timeout);
    SlaveChain chain(generic_chain_configs(2));
    WireRunner runner(slaves, chain);
    std::atomic<bool> stop{false};
    std::thread serving([&] { runner.run(stop); });
    ASSERT_EQ(master.send(brd_frame()), TransportStatus::ok);
    const ReceiveResult result = master.receive(buffer, monotonic_now_ns() + 1'000'000'000);
    stop = true;
    serving.join();
    ASSERT_EQ(result.status, TransportStatus::ok);
    const std::span<std::uint8_t> reply(buffer.data(), result.size);
    EXPECT_TRUE(frame_was_processed(reply));
    DatagramList list;
    ASSERT_EQ(parse_frame(reply, list), FrameError::none);
    EXPECT_EQ(list[0].working_counter(), 2);
    EXPECT_EQ(runner.counts().frames_answered, 1U);
  }
};

TEST(WireRunner, ServesAChainOverAVethPairInAPrivateNetworkNamespace) {
  if (const std::string reason = ethercat::test_support::why_no_network_namespace();
      !reason.empty()) {
    GTEST_SKIP() << reason;
  }
  const ethercat::test_support::CommandResult run = ethercat::test_support::run_self(
      "timeout 20 unshare -n", kVethEnv, "WireRunnerInNamespace.*");
  EXPECT_EQ(run.exit_status, 0) << run.output;
  EXPECT_NE(run.output.find("[  PASSED  ] 1 test."), std::string::npos) << run.output;
}

const bool kChildTestsRegistered = [] {
  if (std::getenv(kVethEnv) != nullptr) {
    testing::RegisterTest("WireRunnerInNamespace", "VethScenario", nullptr, nullptr, __FILE__,
                          __LINE__, []() -> testing::Test* { return new VethScenario; });
  }
  return true;
}();

}  // namespace gearshift::ethercat::sim::wire_runner_test
