// N simulated slaves in a line, as the master's frames meet them: a
// FrameProcessor for InProcessTransport and for WireRunner on a network
// interface. Each frame passes slave 0, 1, ... in order and every slave
// processes every datagram in frame order (what a line does: APxx counts
// positions, FRMW's reference reads before the slaves behind it write);
// the last live slave loops the frame back. A frame reaches slave i at
// now + i * hop and comes back to its port 1 at now + (2 (live - 1) - i) *
// hop, which is what the DC receive-time latches see.
//
// process_frame is noexcept and allocation-free. The fault-injection calls
// are for the thread that processes frames (or a stopped chain).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "gearshift/ethercat/frame.hpp"
#include "gearshift/ethercat/transport.hpp"
#include "gearshift/ethercat_sim/served_slaves.hpp"
#include "gearshift/ethercat_sim/simulated_slave.hpp"

namespace gearshift::ethercat::sim {

struct ChainConfig {
  // Assumption: 500 ns from one slave's port 0 to the next one's, the same
  // on the way back (ESC forwarding delay plus a short cable).
  std::int64_t hop_delay_ns = 500;
};

struct ChainCounters {
  std::uint64_t frames = 0;     // given to process_frame
  std::uint64_t returned = 0;   // came back to the master
  std::uint64_t lost = 0;       // chain broken or first slave without power
  std::uint64_t malformed = 0;  // not a well-formed EtherCAT frame: dropped
};

class SlaveChain final : public ServedSlaves {
 public:
  explicit SlaveChain(std::vector<SlaveConfig> slaves, ChainConfig config = {});

  bool process_frame(std::span<std::uint8_t> frame, std::int64_t now_ns) noexcept override;
  // Time passes without a frame: watchdogs, EEPROM, SYNC0.
  void advance(std::int64_t now_ns) noexcept override;

  std::size_t size() const noexcept { return slaves_.size(); }
  SimulatedSlave& slave(std::size_t position) { return *slaves_.at(position); }
  const SimulatedSlave& slave(std::size_t position) const { return *slaves_.at(position); }
  // The slaves in front of the first one without power.
  std::size_t live_slaves() const noexcept;
  const ChainCounters& counters() const noexcept { return counters_; }
  const ChainConfig& config() const noexcept { return config_; }

  // Faults.
  // The slave loses power: it and the slaves behind it no longer see
  // frames; the one in front of it loops the frame back (its port 1 loses
  // the link), so the master gets the frame with lower working counters.
  // Position 0: no frame comes back at all.
  void power_off(std::size_t position) noexcept;
  // Power returns: the slave starts in INIT as after power-up.
  void power_on(std::size_t position);
  // The line is cut before the first slave: every frame is lost.
  void set_broken(bool broken) noexcept { broken_ = broken; }
  bool broken() const noexcept { return broken_; }
  // Adds `delta` to the working counter of every returned datagram (of
  // `command` only, when given) for the next `frames` frames.
  void add_working_counter_error(int delta, std::optional<Command> command = std::nullopt,
                                 std::uint64_t frames = UINT64_MAX) noexcept;
  void clear_working_counter_error() noexcept { wkc_error_frames_ = 0; }

 private:
  void apply_working_counter_error(const DatagramList& datagrams) noexcept;

  ChainConfig config_;
  std::vector<std::unique_ptr<SimulatedSlave>> slaves_;
  std::vector<std::uint8_t> powered_;
  bool broken_ = false;
  int wkc_delta_ = 0;
  std::optional<Command> wkc_command_;
  std::uint64_t wkc_error_frames_ = 0;
  ChainCounters counters_{};
};

// `count` generic I/O slaves (generic_io_slave_config(0..count-1)).
std::vector<SlaveConfig> generic_chain_configs(std::size_t count);

}  // namespace gearshift::ethercat::sim
