// Serves a simulated chain (or anything else that answers frames as one,
// ServedSlaves) on a Transport (a RawSocketTransport in the "slaves" role
// on one end of a veth pair, or any other): receive a frame (with a short
// deadline), let the chain process it at the monotonic time of its arrival,
// send it back; between frames the chain's time still passes (watchdogs,
// SYNC0). Scheduled faults strike a chain at their time after the start.
// The loop neither allocates nor locks per frame; applying a fault is not
// real-time (power-on rebuilds a slave).
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include "gearshift/ethercat/transport.hpp"
#include "gearshift/ethercat_sim/fault_injection.hpp"
#include "gearshift/ethercat_sim/served_slaves.hpp"
#include "gearshift/ethercat_sim/slave_chain.hpp"

namespace gearshift::ethercat::sim {

struct WireRunnerCounts {
  std::uint64_t frames_received = 0;
  std::uint64_t frames_answered = 0;
  std::uint64_t frames_dropped = 0;  // the chain kept them (broken, powered off, malformed)
  std::uint64_t send_errors = 0;
  std::uint64_t receive_errors = 0;  // link down or socket errors
  std::uint64_t faults_applied = 0;
};

class WireRunner {
 public:
  // `poll_ns`: the receive deadline, how long the loop waits for a frame
  // before it advances the chain's time and looks at the stop flag.
  WireRunner(Transport& transport, SlaveChain& chain, std::vector<FaultSpec> faults = {},
             std::int64_t poll_ns = 1'000'000);
  // Serves `slaves`, which inject their own faults.
  WireRunner(Transport& transport, ServedSlaves& slaves, std::int64_t poll_ns = 1'000'000);

  // Serves until `stop` is true; returns the final counts. Faults without
  // a time are applied at the start.
  WireRunnerCounts run(const std::atomic<bool>& stop);
  // The counts so far, from any thread.
  WireRunnerCounts counts() const noexcept;

 private:
  void apply_due_faults(std::int64_t elapsed_ns);

  Transport& transport_;
  ServedSlaves& served_;
  SlaveChain* chain_ = nullptr;    // the faults' target
  std::vector<FaultSpec> faults_;  // by time
  std::size_t next_fault_ = 0;
  std::int64_t poll_ns_;
  std::atomic<std::uint64_t> received_{0};
  std::atomic<std::uint64_t> answered_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> send_errors_{0};
  std::atomic<std::uint64_t> receive_errors_{0};
  std::atomic<std::uint64_t> faults_applied_{0};
};

}  // namespace gearshift::ethercat::sim
