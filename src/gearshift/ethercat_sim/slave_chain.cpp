#include "gearshift/ethercat_sim/slave_chain.hpp"

#include <algorithm>

#include "gearshift/ethercat_sim/generic_slave.hpp"

namespace gearshift::ethercat::sim {

SlaveChain::SlaveChain(std::vector<SlaveConfig> slaves, ChainConfig config)
    : config_(config), powered_(slaves.size(), 1) {
  slaves_.reserve(slaves.size());
  for (SlaveConfig& slave : slaves) {
    slaves_.push_back(std::make_unique<SimulatedSlave>(std::move(slave)));
  }
}

std::size_t SlaveChain::live_slaves() const noexcept {
  const auto first_off = std::find(powered_.begin(), powered_.end(), std::uint8_t{0});
  return static_cast<std::size_t>(first_off - powered_.begin());
}

bool SlaveChain::process_frame(std::span<std::uint8_t> frame, std::int64_t now_ns) noexcept {
  ++counters_.frames;
  if (broken_) {
    ++counters_.lost;
    return false;
  }
  DatagramList datagrams;
  if (parse_frame(frame, datagrams) != FrameError::none) {
    ++counters_.malformed;
    return false;
  }
  const std::size_t live = live_slaves();
  if (live == 0) {
    ++counters_.lost;
    return false;
  }
  const std::int64_t hop = config_.hop_delay_ns;
  for (std::size_t i = 0; i < live; ++i) {
    const auto position = static_cast<std::int64_t>(i);
    const auto last = static_cast<std::int64_t>(live - 1);
    FrameTiming timing;
    timing.arrival_ns = now_ns + position * hop;
    timing.port1_open = i + 1 < live;
    timing.port1_return_ns = now_ns + (2 * last - position) * hop;
    SimulatedSlave& slave = *slaves_[i];
    slave.begin_frame(timing);
    for (const DatagramView& datagram : datagrams) {
      slave.process(datagram);
    }
    slave.end_frame();
  }
  apply_working_counter_error(datagrams);
  mark_frame_processed(frame);
  ++counters_.returned;
  return true;
}

void SlaveChain::apply_working_counter_error(const DatagramList& datagrams) noexcept {
  if (wkc_error_frames_ == 0) {
    return;
  }
  --wkc_error_frames_;
  for (const DatagramView& datagram : datagrams) {
    if (wkc_command_ && datagram.command() != *wkc_command_) {
      continue;
    }
    const int value = std::clamp(datagram.working_counter() + wkc_delta_, 0, 0xFFFF);
    datagram.set_working_counter(static_cast<std::uint16_t>(value));
  }
}

void SlaveChain::advance(std::int64_t now_ns) noexcept {
  const std::size_t live = live_slaves();
  for (std::size_t i = 0; i < live; ++i) {
    slaves_[i]->advance(now_ns + static_cast<std::int64_t>(i) * config_.hop_delay_ns);
  }
}

void SlaveChain::power_off(std::size_t position) noexcept {
  if (position < powered_.size()) {
    powered_[position] = 0;
  }
}

void SlaveChain::power_on(std::size_t position) {
  if (position < powered_.size() && powered_[position] == 0) {
    powered_[position] = 1;
    slaves_[position]->power_on();
  }
}

void SlaveChain::add_working_counter_error(int delta, std::optional<Command> command,
                                           std::uint64_t frames) noexcept {
  wkc_delta_ = delta;
  wkc_command_ = command;
  wkc_error_frames_ = frames;
}

std::vector<SlaveConfig> generic_chain_configs(std::size_t count) {
  std::vector<SlaveConfig> configs;
  configs.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    configs.push_back(generic_io_slave_config(i));
  }
  return configs;
}

}  // namespace gearshift::ethercat::sim
