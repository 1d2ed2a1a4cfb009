#include "gearshift/ethercat_master/bus_supervisor.hpp"

#include <cstdlib>

namespace gearshift::ethercat::master {

namespace {

constexpr std::uint16_t kOp = static_cast<std::uint16_t>(AlState::op);

bool all_in_op(std::uint16_t al_status) noexcept {
  return (al_status & (kAlStateMask | kAlErrorFlag)) == kOp;
}

}  // namespace

BusSupervisor::BusSupervisor(std::size_t slave_count,
                             const std::array<std::uint16_t, kMaxSlaves>& stations,
                             std::uint16_t expected_lrw_working_counter,
                             SupervisionSettings settings) noexcept
    : slave_count_(slave_count < kMaxSlaves ? slave_count : kMaxSlaves),
      stations_(stations),
      expected_lrw_(expected_lrw_working_counter),
      settings_(settings) {
  settings_.lost_frames_limit = settings_.lost_frames_limit < 1 ? 1 : settings_.lost_frames_limit;
  settings_.wkc_mismatch_limit =
      settings_.wkc_mismatch_limit < 1 ? 1 : settings_.wkc_mismatch_limit;
  settings_.dc_drift_limit = settings_.dc_drift_limit < 1 ? 1 : settings_.dc_drift_limit;
}

void BusSupervisor::reset_counts() noexcept {
  probe_wanted_ = false;
  lost_in_a_row_ = 0;
  mismatches_in_a_row_ = 0;
  drift_in_a_row_.fill(0);
}

void BusSupervisor::set_armed(bool armed) noexcept {
  if (armed != armed_) {
    reset_counts();
  }
  armed_ = armed;
}

void BusSupervisor::clear() noexcept {
  fault_ = FaultReport{};
  reset_counts();
}

void BusSupervisor::latch(BusFault cause, const CycleObservation& observation,
                          int position) noexcept {
  fault_ = FaultReport{};
  fault_.cause = cause;
  fault_.cycle = observation.cycle;
  if (position >= 0 && static_cast<std::size_t>(position) < slave_count_) {
    fault_.position = static_cast<std::int16_t>(position);
    fault_.station = stations_[static_cast<std::size_t>(position)];
  }
  fault_.working_counter = observation.lrw_working_counter;
  fault_.expected_working_counter = expected_lrw_;
  probe_wanted_ = false;
}

bool BusSupervisor::judge_probe(const CycleObservation& observation) noexcept {
  for (std::size_t i = 0; i < slave_count_; ++i) {
    if (!observation.probes[i].answered) {
      latch(BusFault::slave_lost, observation, static_cast<int>(i));
      return true;
    }
  }
  for (std::size_t i = 0; i < slave_count_; ++i) {
    const ProbeResult& probe = observation.probes[i];
    if (!all_in_op(probe.al_status)) {
      const bool error = (probe.al_status & kAlErrorFlag) != 0;
      const std::uint16_t code = error ? probe.al_status_code : 0;
      latch(code == al_code::kSyncManagerWatchdog ? BusFault::sm_watchdog : BusFault::slave_state,
            observation, static_cast<int>(i));
      fault_.state = static_cast<AlState>(probe.al_status & kAlStateMask);
      fault_.error_flag = error;
      fault_.al_status_code = code;
      return true;
    }
  }
  return false;
}

void BusSupervisor::observe(const CycleObservation& observation) noexcept {
  if (!armed_ || faulted()) {
    return;
  }
  if (observation.link_down) {
    latch(BusFault::link_down, observation, -1);
    return;
  }
  if (!observation.returned) {
    if (++lost_in_a_row_ >= settings_.lost_frames_limit) {
      latch(BusFault::frames_lost, observation, -1);
    }
    return;  // a wanted probe is carried by the next frame instead
  }
  lost_in_a_row_ = 0;
  if (observation.probed && judge_probe(observation)) {
    return;
  }
  const bool every_slave_in_op =
      observation.brd_working_counter == slave_count_ && all_in_op(observation.brd_al_status);
  probe_wanted_ = !every_slave_in_op;
  if (every_slave_in_op && observation.has_lrw &&
      observation.lrw_working_counter != expected_lrw_) {
    if (++mismatches_in_a_row_ >= settings_.wkc_mismatch_limit) {
      latch(BusFault::working_counter, observation, -1);
      return;
    }
  } else if (every_slave_in_op) {
    mismatches_in_a_row_ = 0;
  }
  const int dc = observation.dc_position;
  if (dc >= 0 && static_cast<std::size_t>(dc) < slave_count_ && observation.dc_answered) {
    int& count = drift_in_a_row_[static_cast<std::size_t>(dc)];
    if (std::llabs(observation.dc_deviation_ns) > settings_.dc_drift_bound_ns) {
      if (++count >= settings_.dc_drift_limit) {
        latch(BusFault::dc_drift, observation, dc);
        fault_.dc_deviation_ns = observation.dc_deviation_ns;
      }
    } else {
      count = 0;
    }
  }
}

}  // namespace gearshift::ethercat::master
