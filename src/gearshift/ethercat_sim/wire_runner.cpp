#include "gearshift/ethercat_sim/wire_runner.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <thread>
#include <utility>

#include "gearshift/ethercat/frame.hpp"

namespace gearshift::ethercat::sim {

WireRunner::WireRunner(Transport& transport, SlaveChain& chain, std::vector<FaultSpec> faults,
                       std::int64_t poll_ns)
    : transport_(transport),
      served_(chain),
      chain_(&chain),
      faults_(std::move(faults)),
      poll_ns_(std::max<std::int64_t>(poll_ns, 1'000)) {
  std::stable_sort(faults_.begin(), faults_.end(), [](const FaultSpec& a, const FaultSpec& b) {
    return a.at_s.value_or(0.0) < b.at_s.value_or(0.0);
  });
}

WireRunner::WireRunner(Transport& transport, ServedSlaves& slaves, std::int64_t poll_ns)
    : transport_(transport), served_(slaves), poll_ns_(std::max<std::int64_t>(poll_ns, 1'000)) {}

void WireRunner::apply_due_faults(std::int64_t elapsed_ns) {
  while (next_fault_ < faults_.size() &&
         faults_[next_fault_].at_s.value_or(0.0) * 1e9 <= static_cast<double>(elapsed_ns)) {
    apply_fault(*chain_, faults_[next_fault_]);
    ++next_fault_;
    faults_applied_.fetch_add(1, std::memory_order_relaxed);
  }
}

WireRunnerCounts WireRunner::run(const std::atomic<bool>& stop) {
  std::array<std::uint8_t, kMaxFrameBytes> buffer{};
  const std::int64_t start = monotonic_now_ns();
  apply_due_faults(0);
  while (!stop.load(std::memory_order_relaxed)) {
    const ReceiveResult received = transport_.receive(buffer, monotonic_now_ns() + poll_ns_);
    const std::int64_t now = monotonic_now_ns();
    if (next_fault_ < faults_.size()) {
      apply_due_faults(now - start);
    }
    if (received.status == TransportStatus::timeout) {
      served_.advance(now);
      continue;
    }
    if (received.status != TransportStatus::ok) {
      receive_errors_.fetch_add(1, std::memory_order_relaxed);
      served_.advance(now);
      // A link that is down answers at once: do not spin on it.
      std::this_thread::sleep_for(std::chrono::nanoseconds(poll_ns_));
      continue;
    }
    received_.fetch_add(1, std::memory_order_relaxed);
    const std::span<std::uint8_t> frame(buffer.data(), received.size);
    if (!served_.process_frame(frame, now)) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    if (transport_.send(frame) == TransportStatus::ok) {
      answered_.fetch_add(1, std::memory_order_relaxed);
    } else {
      send_errors_.fetch_add(1, std::memory_order_relaxed);
    }
  }
  return counts();
}

WireRunnerCounts WireRunner::counts() const noexcept {
  WireRunnerCounts c;
  c.frames_received = received_.load(std::memory_order_relaxed);
  c.frames_answered = answered_.load(std::memory_order_relaxed);
  c.frames_dropped = dropped_.load(std::memory_order_relaxed);
  c.send_errors = send_errors_.load(std::memory_order_relaxed);
  c.receive_errors = receive_errors_.load(std::memory_order_relaxed);
  c.faults_applied = faults_applied_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace gearshift::ethercat::sim
