#include "gearshift/ethercat_master/state_machine.hpp"

#include <vector>

#include <fmt/format.h>

#include "gearshift/ethercat_master/monotonic_sleep.hpp"
namespace gearshift::ethercat::master {

namespace {

std::string transition(AlState from, AlState target) {
  return fmt::format("{} -> {}", al_state_name(from), al_state_name(target));
}

}  // namespace

std::string describe(const AlStatus& status) {
  if (!status.error) {
    return std::string(al_state_name(status.state));
  }
  return fmt::format("{}+ERR {} {}", al_state_name(status.state), hex(status.code, 4),
                     al_status_code_text(status.code));
}

AlStatus StateMachine::status(const SlaveAddress& slave) {
  const auto raw = link_.read_register<std::uint16_t>(slave, reg::kAlStatus);
  AlStatus status;
  status.state = static_cast<AlState>(raw & kAlStateMask);
  status.error = (raw & kAlErrorFlag) != 0;
  if (status.error) {
    status.code = link_.read_register<std::uint16_t>(slave, reg::kAlStatusCode);
  }
  return status;
}

void StateMachine::acknowledge(const SlaveAddress& slave, const AlStatus& current) {
  link_.write_register<std::uint16_t>(
      slave, reg::kAlControl,
      static_cast<std::uint16_t>(static_cast<std::uint16_t>(current.state) | kAlErrorFlag));
}

void StateMachine::request(const SlaveAddress& slave, AlState target, const AlStatus& current) {
  auto control = static_cast<std::uint16_t>(target);
  if (current.error) {
    control = static_cast<std::uint16_t>(control | kAlErrorFlag);
  }
  link_.write_register<std::uint16_t>(slave, reg::kAlControl, control);
}

bool StateMachine::check(const SlaveAddress& slave, AlState from, AlState target) {
  const AlStatus now = status(slave);
  if (now.error) {
    acknowledge(slave, now);
    throw Error(
        fmt::format("{}: {} refused: AL status {} {}", slave_label(slave), transition(from, target),
                    hex(now.code, 4), al_status_code_text(now.code)),
        now.code);
  }
  return now.state == target;
}

void StateMachine::change(const SlaveAddress& slave, AlState target) {
  change_all(std::span<const SlaveAddress>(&slave, 1), target);
}

void StateMachine::change_all(std::span<const SlaveAddress> slaves, AlState target) {
  std::vector<AlState> from;
  from.reserve(slaves.size());
  for (const SlaveAddress& slave : slaves) {
    const AlStatus current = status(slave);
    from.push_back(current.state);
    request(slave, target, current);
  }
  std::vector<bool> reached(slaves.size(), false);
  const std::int64_t deadline = monotonic_now_ns() + settings_.timeout_ns;
  while (true) {
    bool all = true;
    for (std::size_t i = 0; i < slaves.size(); ++i) {
      if (!reached[i]) {
        reached[i] = check(slaves[i], from[i], target);
        all = all && reached[i];
      }
    }
    if (all) {
      return;
    }
    if (monotonic_now_ns() >= deadline) {
      break;
    }
    sleep_for_ns(settings_.poll_interval_ns);
  }
  for (std::size_t i = 0; i < slaves.size(); ++i) {
    if (!reached[i]) {
      throw Error(fmt::format("{}: {} timed out after {} ms (still in {})", slave_label(slaves[i]),
                              transition(from[i], target), settings_.timeout_ns / 1'000'000,
                              describe(status(slaves[i]))));
    }
  }
}

}  // namespace gearshift::ethercat::master
