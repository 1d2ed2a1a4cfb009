#include "gearshift/ethercat_master/cyclic_exchange.hpp"

#include <algorithm>
#include <cstdlib>

#include <fmt/format.h>

#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat/wire.hpp"
#include "gearshift/ethercat_master/distributed_clock.hpp"
#include "gearshift/ethercat_master/monotonic_sleep.hpp"
#include "gearshift/ethercat_master/reply_matching.hpp"

namespace gearshift::ethercat::master {

namespace {

constexpr std::size_t kDcTimeBytes = 8;
constexpr std::size_t kAlStatusBytes = 2;
constexpr std::size_t kDcDifferenceBytes = 4;
constexpr std::size_t kProbeBytes = 6;  // AL status, reserved, AL status code
constexpr std::size_t kAlControlBytes = 2;
// The NOP datagram that carries the cycle's number (reply_matching.hpp).
constexpr std::size_t kTagBytes = 4;
// Frames a cycle looks at before its deadline (late and foreign ones
// included); the deadline bounds the wait as well.
constexpr int kMaxFramesPerCycle = 16;
constexpr IndexRange kCyclicIndices{kCyclicIndexFirst, 0x80};

}  // namespace

CyclicExchange::CyclicExchange(Transport& transport, ProcessImageLayout layout, CyclicBus bus,
                               CyclicSettings settings)
    : transport_(transport), layout_(std::move(layout)), settings_(settings) {
  if (bus.slaves.size() > kMaxSlaves) {
    throw Error(fmt::format("{} slaves, more than the {} the cyclic exchange holds",
                            bus.slaves.size(), kMaxSlaves));
  }
  if (settings_.cycle_time_ns <= 0) {
    throw Error(fmt::format("cycle time {} ns is not positive", settings_.cycle_time_ns));
  }
  if (settings_.receive_window_ns <= 0) {
    settings_.receive_window_ns = settings_.cycle_time_ns * 3 / 4;
  }
  slave_count_ = bus.slaves.size();
  for (std::size_t i = 0; i < slave_count_; ++i) {
    stations_[i] = bus.slaves[i].station;
  }
  for (const std::uint16_t position : bus.dc_positions) {
    if (position >= slave_count_) {
      continue;
    }
    if (dc_count_ == 0) {
      reference_station_ = stations_[position];
    } else {
      dc_followers_[dc_follower_count_++] = position;
    }
    ++dc_count_;
  }
  const std::size_t image = layout_.size_bytes();
  std::size_t fixed = kEthernetHeaderBytes + kFrameHeaderBytes;
  fixed += image > 0 ? kDatagramOverheadBytes + image : 0;
  fixed += kDatagramOverheadBytes + kDcTimeBytes;
  fixed += kDatagramOverheadBytes + kAlStatusBytes;
  fixed += kDatagramOverheadBytes + kDcDifferenceBytes;
  fixed += slave_count_ * (kDatagramOverheadBytes + kProbeBytes);
  fixed += kDatagramOverheadBytes + kAlControlBytes;
  fixed += kDatagramOverheadBytes + kTagBytes;
  fixed += kDatagramOverheadBytes;  // the carried datagram's header
  if (fixed > kMaxFrameBytes) {
    throw Error(
        fmt::format("the process image of {} bytes leaves no room in the cyclic frame", image));
  }
  max_carried_bytes_ = std::min(kMaxFrameBytes - fixed, kMaxDatagramDataBytes);
  outputs_.assign(layout_.output_bytes, 0);
  inputs_.assign(layout_.input_bytes, 0);
  supervisor_ = BusSupervisor(slave_count_, stations_, layout_.expected_working_counter,
                              settings_.supervision);
  diagnostics_.slave_count = slave_count_;
  diagnostics_.expected_lrw_working_counter = layout_.expected_working_counter;
  for (std::size_t i = 0; i < slave_count_; ++i) {
    diagnostics_.slaves[i].station = stations_[i];
  }
  for (std::size_t i = 0; i < dc_follower_count_; ++i) {
    diagnostics_.slaves[dc_followers_[i]].dc = true;
  }
}

std::span<std::uint8_t> CyclicExchange::slave_outputs(std::size_t position) noexcept {
  if (position >= layout_.slaves.size()) {
    return {};
  }
  const SlaveProcessData& slave = layout_.slaves[position];
  return std::span<std::uint8_t>(outputs_).subspan(slave.output_offset, slave.output_bytes);
}

std::span<const std::uint8_t> CyclicExchange::slave_inputs(std::size_t position) const noexcept {
  if (position >= layout_.slaves.size()) {
    return {};
  }
  const SlaveProcessData& slave = layout_.slaves[position];
  return std::span<const std::uint8_t>(inputs_).subspan(slave.input_offset - layout_.output_bytes,
                                                        slave.input_bytes);
}

void CyclicExchange::request_supervision(bool armed) noexcept {
  requests_.fetch_or(armed ? kArm : kDisarm, std::memory_order_acq_rel);
}
void CyclicExchange::request_clear_fault() noexcept {
  requests_.fetch_or(kClearFault, std::memory_order_acq_rel);
}
void CyclicExchange::request_outputs_held_zero(bool held) noexcept {
  requests_.fetch_or(held ? kHoldZero : kReleaseZero, std::memory_order_acq_rel);
}
void CyclicExchange::request_statistics_reset() noexcept {
  requests_.fetch_or(kResetStatistics, std::memory_order_acq_rel);
}

void CyclicExchange::reset_statistics() noexcept {
  BusDiagnostics& d = diagnostics_;
  d.cycles = 0;
  d.frames_sent = 0;
  d.frames_returned = 0;
  d.frames_missed = 0;
  d.frames_late = 0;
  d.longest_missed_run = 0;
  d.missed_run = 0;
  d.frames_foreign = 0;
  d.wkc_mismatches = 0;
  d.round_trip = RoundTripSummary{};
  d.dc_deviation_ns_max = 0;
  for (SlaveDiagnostics& slave : d.slaves) {
    slave.dc_deviation_ns_max = 0;
  }
  round_trips_.clear();
}

void CyclicExchange::take_requests() noexcept {
  const std::uint32_t requests = requests_.exchange(0, std::memory_order_acq_rel);
  if (requests == 0) {
    return;
  }
  if ((requests & kClearFault) != 0) {
    supervisor_.clear();
    safeop_requested_ = false;
    std::fill(outputs_.begin(), outputs_.end(), std::uint8_t{0});
    fault_.store(BusFault::none, std::memory_order_release);
  }
  if ((requests & kHoldZero) != 0) {
    outputs_held_zero_ = true;
    std::fill(outputs_.begin(), outputs_.end(), std::uint8_t{0});
  }
  if ((requests & kReleaseZero) != 0) {
    outputs_held_zero_ = false;
  }
  if ((requests & kDisarm) != 0) {
    supervisor_.set_armed(false);
  }
  if ((requests & kArm) != 0) {
    supervisor_.set_armed(true);
  }
  if ((requests & kResetStatistics) != 0) {
    reset_statistics();
  }
}

CyclicExchange::FramePlan CyclicExchange::build_frame(std::uint8_t index,
                                                      std::uint32_t tag) noexcept {
  FramePlan plan;
  FrameBuilder builder(tx_);
  int next = 0;
  const std::size_t image = layout_.size_bytes();
  if (image > 0) {
    const std::span<std::uint8_t> data = builder.append_logical(
        Command::lrw, index, layout_.logical_start, static_cast<std::uint16_t>(image));
    if (outputs_held_zero_ || supervisor_.faulted()) {
      // What the application wrote is dropped, so nothing it wrote before
      // or during the fault is ever sent.
      std::fill(outputs_.begin(), outputs_.end(), std::uint8_t{0});
    } else {
      std::copy(outputs_.begin(), outputs_.end(), data.begin());
    }
    plan.lrw = next++;
  }
  if (dc_count_ > 0) {
    builder.append(Command::frmw, index, reference_station_, reg::kDcSystemTime, kDcTimeBytes);
    plan.frmw = next++;
  }
  builder.append(Command::brd, index, 0, reg::kAlStatus, kAlStatusBytes);
  plan.brd = next++;
  if (dc_follower_count_ > 0) {
    dc_rotation_ = (dc_rotation_ + 1) % dc_follower_count_;
    plan.dc_position = dc_followers_[dc_rotation_];
    builder.append(Command::fprd, index, stations_[static_cast<std::size_t>(plan.dc_position)],
                   reg::kDcSystemTimeDifference, kDcDifferenceBytes);
    plan.dc_read = next++;
  }
  if (supervisor_.wants_probe()) {
    plan.first_probe = next;
    for (std::size_t i = 0; i < slave_count_; ++i) {
      builder.append(Command::fprd, index, stations_[i], reg::kAlStatus, kProbeBytes);
      ++next;
    }
  }
  if (safeop_requested_) {
    const std::span<std::uint8_t> data =
        builder.append(Command::bwr, index, 0, reg::kAlControl, kAlControlBytes);
    store_le16(data.data(), static_cast<std::uint16_t>(AlState::safeop));
    ++next;
  }
  std::uint8_t expected = kPosted;
  if (carried_.state.load(std::memory_order_acquire) == kPosted &&
      carried_.state.compare_exchange_strong(expected, kInFlight, std::memory_order_acq_rel)) {
    const std::span<std::uint8_t> data =
        builder.append_logical(carried_.command, index, carried_.address, carried_.length);
    std::copy_n(carried_.data.begin(), carried_.length, data.begin());
    plan.carried = next++;
  }
  // Last, so that the datagrams before it sit where they always did.
  store_le32(builder.append(Command::nop, index, 0, 0, kTagBytes).data(), tag);
  plan.frame_bytes = builder.finish().size();
  sent_.count = builder.datagram_count();
  for (std::size_t i = 0; i < sent_.count; ++i) {
    sent_.items[i] = DatagramView(tx_.data() + builder.datagram_offset(i));
  }
  return plan;
}

void CyclicExchange::read_reply(const FramePlan& plan, const DatagramList& reply,
                                CycleObservation& seen, bool& working_counters_ok) noexcept {
  const auto check = [&](int at, std::uint16_t expected) {
    const std::uint16_t wkc = reply[static_cast<std::size_t>(at)].working_counter();
    working_counters_ok = working_counters_ok && wkc == expected;
    return wkc;
  };
  if (plan.lrw >= 0) {
    const DatagramView& lrw = reply[static_cast<std::size_t>(plan.lrw)];
    seen.has_lrw = true;
    seen.lrw_working_counter = check(plan.lrw, layout_.expected_working_counter);
    const std::span<const std::uint8_t> data = lrw.data();
    std::copy(data.begin() + static_cast<std::ptrdiff_t>(layout_.output_bytes), data.end(),
              inputs_.begin());
    diagnostics_.lrw_working_counter = seen.lrw_working_counter;
    last_lrw_.store(seen.lrw_working_counter, std::memory_order_release);
  }
  if (plan.frmw >= 0) {
    check(plan.frmw, static_cast<std::uint16_t>(dc_count_));
    diagnostics_.dc_system_time_ns =
        load_le64(reply[static_cast<std::size_t>(plan.frmw)].data().data());
  }
  seen.brd_working_counter = check(plan.brd, static_cast<std::uint16_t>(slave_count_));
  seen.brd_al_status = load_le16(reply[static_cast<std::size_t>(plan.brd)].data().data());
  if (plan.dc_read >= 0) {
    const DatagramView& dc = reply[static_cast<std::size_t>(plan.dc_read)];
    seen.dc_position = plan.dc_position;
    seen.dc_answered = check(plan.dc_read, 1) == 1;
    seen.dc_deviation_ns = decode_system_time_difference(load_le32(dc.data().data()));
  }
  if (plan.first_probe >= 0) {
    seen.probed = true;
    for (std::size_t i = 0; i < slave_count_; ++i) {
      const DatagramView& probe = reply[static_cast<std::size_t>(plan.first_probe) + i];
      seen.probes[i].answered = probe.working_counter() == 1;
      seen.probes[i].al_status = load_le16(probe.data().data());
      seen.probes[i].al_status_code = load_le16(probe.data().data() + 4);
    }
  }
}

void CyclicExchange::finish_carried(const FramePlan& plan, const DatagramList* reply,
                                    bool link_down) noexcept {
  if (plan.carried < 0) {
    return;
  }
  if (reply != nullptr) {
    const DatagramView& datagram = (*reply)[static_cast<std::size_t>(plan.carried)];
    const std::span<const std::uint8_t> data = datagram.data();
    std::copy(data.begin(), data.end(), carried_.data.begin());
    carried_.result = {CarryStatus::replied, datagram.working_counter()};
  } else {
    carried_.result = {link_down ? CarryStatus::link_down : CarryStatus::no_reply, 0};
  }
  carried_.state.store(kDone, std::memory_order_release);
}

void CyclicExchange::update_slaves(const CycleObservation& seen) noexcept {
  BusDiagnostics& d = diagnostics_;
  if (seen.probed) {
    for (std::size_t i = 0; i < slave_count_; ++i) {
      SlaveDiagnostics& slave = d.slaves[i];
      slave.answering = seen.probes[i].answered;
      if (slave.answering) {
        slave.state = static_cast<AlState>(seen.probes[i].al_status & kAlStateMask);
        slave.error_flag = (seen.probes[i].al_status & kAlErrorFlag) != 0;
        slave.al_status_code = slave.error_flag ? seen.probes[i].al_status_code : 0;
      }
    }
  } else if (seen.brd_working_counter == slave_count_) {
    // The OR of every state is one state without the error flag only when
    // every slave is in it (the states are distinct bits but BOOT, 3).
    const std::uint16_t status = seen.brd_al_status & (kAlStateMask | kAlErrorFlag);
    const auto state = static_cast<AlState>(status);
    if (state == AlState::init || state == AlState::preop || state == AlState::safeop ||
        state == AlState::op) {
      for (std::size_t i = 0; i < slave_count_; ++i) {
        d.slaves[i].answering = true;
        d.slaves[i].state = state;
        d.slaves[i].error_flag = false;
        d.slaves[i].al_status_code = 0;
      }
    }
  }
  if (seen.dc_position >= 0 && seen.dc_answered) {
    SlaveDiagnostics& slave = d.slaves[static_cast<std::size_t>(seen.dc_position)];
    slave.dc_deviation_ns = seen.dc_deviation_ns;
    const std::int64_t magnitude = std::llabs(seen.dc_deviation_ns);
    slave.dc_deviation_ns_max = std::max(slave.dc_deviation_ns_max, magnitude);
    d.dc_deviation_ns_max = std::max(d.dc_deviation_ns_max, magnitude);
  }
}

void CyclicExchange::refresh_round_trip_summary() noexcept {
  RoundTripSummary& summary = diagnostics_.round_trip;
  summary.count = round_trips_.count();
  summary.p50_ns = round_trips_.percentile_ns(0.50);
  summary.p99_ns = round_trips_.percentile_ns(0.99);
  summary.max_ns = round_trips_.max_ns();
}

std::uint64_t CyclicExchange::drain_late_frames(std::int64_t deadline_ns) noexcept {
  BusDiagnostics& d = diagnostics_;
  std::uint64_t late = 0;
  DatagramList reply;
  // The last cycle's own frame is late too when that cycle missed it.
  bool last_missed = d.missed_run > 0;
  for (int i = 0; i < kMaxDrainedFrames; ++i) {
    const ReceiveResult received = transport_.receive(rx_, deadline_ns);
    if (received.status != TransportStatus::ok) {
      break;
    }
    switch (classify_reply(std::span<std::uint8_t>(rx_.data(), received.size), reply, sent_,
                           kCyclicIndices)) {
      case ReplyKind::match:
        if (last_missed) {
          last_missed = false;
          ++late;
        } else {
          ++d.frames_foreign;  // a second copy of a reply already taken
        }
        break;
      case ReplyKind::late:
        ++late;
        break;
      case ReplyKind::foreign:
        ++d.frames_foreign;
        break;
    }
  }
  d.frames_late += late;
  return late;
}

CycleResult CyclicExchange::run_cycle(std::int64_t now_ns) noexcept {
  take_requests();
  CycleResult result;
  result.cycle = ++cycle_;
  const std::uint8_t index = next_index_;
  next_index_ =
      static_cast<std::uint8_t>(next_index_ == 0xFF ? kCyclicIndexFirst : next_index_ + 1);
  // What is still queued from earlier cycles is late, whatever its index:
  // taken now, it can never pass for this cycle's reply, nor pile up and be
  // read a cycle behind from then on (bounded: kMaxDrainedFrames, none
  // waited for).
  drain_late_frames(now_ns);
  const FramePlan plan = build_frame(index, static_cast<std::uint32_t>(result.cycle));
  const std::span<const std::uint8_t> frame(tx_.data(), plan.frame_bytes);

  BusDiagnostics& d = diagnostics_;
  CycleObservation seen;
  // Faults are numbered like the diagnostics' cycles (since the last
  // statistics reset, 1 = the first), so "(cycle N)" reads against `cycles`.
  seen.cycle = d.cycles + 1;
  const std::int64_t deadline = now_ns + settings_.receive_window_ns;
  const std::int64_t sent_at = monotonic_now_ns();
  const TransportStatus sent = transport_.send(frame);
  ++d.frames_sent;
  seen.link_down = sent == TransportStatus::link_down;
  DatagramList reply;
  if (sent == TransportStatus::ok) {
    for (int i = 0; i < kMaxFramesPerCycle && !seen.returned; ++i) {
      const ReceiveResult received = transport_.receive(rx_, deadline);
      if (received.status == TransportStatus::link_down) {
        seen.link_down = true;
        break;
      }
      if (received.status != TransportStatus::ok) {
        break;
      }
      switch (classify_reply(std::span<std::uint8_t>(rx_.data(), received.size), reply, sent_,
                             kCyclicIndices)) {
        case ReplyKind::match:
          seen.returned = true;
          break;
        case ReplyKind::late:
          ++d.frames_late;
          break;
        case ReplyKind::foreign:
          ++d.frames_foreign;
          break;
      }
    }
  }
  bool working_counters_ok = seen.returned;
  if (seen.returned) {
    result.round_trip_ns = monotonic_now_ns() - sent_at;
    round_trips_.record(result.round_trip_ns);
    ++d.frames_returned;
    d.missed_run = 0;
    d.round_trip.last_ns = result.round_trip_ns;
    read_reply(plan, reply, seen, working_counters_ok);
    if (working_counters_ok) {
      frames_valid_.fetch_add(1, std::memory_order_acq_rel);
    } else {
      ++d.wkc_mismatches;
    }
    update_slaves(seen);
    if (safeop_requested_ && seen.brd_working_counter > 0 &&
        (seen.brd_al_status & static_cast<std::uint16_t>(AlState::op)) == 0) {
      safeop_requested_ = false;  // no slave answers in OP any more
    }
  } else {
    ++d.frames_missed;
    ++d.missed_run;
    d.longest_missed_run = std::max(d.longest_missed_run, d.missed_run);
  }
  finish_carried(plan, seen.returned ? &reply : nullptr, seen.link_down);

  const bool was_faulted = supervisor_.faulted();
  supervisor_.observe(seen);
  if (!was_faulted && supervisor_.faulted()) {
    // The safe state: zero outputs from the next frame on, then SAFEOP.
    std::fill(outputs_.begin(), outputs_.end(), std::uint8_t{0});
    safeop_requested_ = true;
    fault_.store(supervisor_.fault().cause, std::memory_order_release);
  }
  result.returned = seen.returned;
  result.working_counters_ok = working_counters_ok;
  result.fault = supervisor_.fault().cause;

  ++d.cycles;
  d.supervised = supervisor_.armed();
  d.outputs_held_zero = outputs_held_zero_ || supervisor_.faulted();
  d.fault = supervisor_.fault();
  d.round_trip.count = round_trips_.count();
  d.round_trip.max_ns = round_trips_.max_ns();
  if (d.cycles % BusDiagnostics::kSummaryCycles == 0) {
    refresh_round_trip_summary();
  }
  published_.publish(d);
  cycles_done_.fetch_add(1, std::memory_order_acq_rel);
  return result;
}

CarryResult CyclicExchange::take_carried(std::span<std::uint8_t> data) noexcept {
  std::copy_n(carried_.data.begin(), data.size(), data.begin());
  const CarryResult result = carried_.result;
  carried_.state.store(kIdle, std::memory_order_release);
  return result;
}

CarryResult CyclicExchange::carry(Command command, std::uint32_t address,
                                  std::span<std::uint8_t> data, std::int64_t deadline_ns) {
  if (data.size() > max_carried_bytes_) {
    throw Error(
        fmt::format("{}: {} bytes do not fit the cyclic frame beside the process data "
                    "(room for {})",
                    describe_datagram(command, address), data.size(), max_carried_bytes_));
  }
  carried_.command = command;
  carried_.address = address;
  carried_.length = static_cast<std::uint16_t>(data.size());
  std::copy(data.begin(), data.end(), carried_.data.begin());
  if (!runner_active()) {
    carried_.state.store(kPosted, std::memory_order_release);
    run_cycle(monotonic_now_ns());
    return take_carried(data);
  }
  carried_.state.store(kPosted, std::memory_order_release);
  // The datagram waits for the next cycle to take it: at a low rate that is
  // longer than a reply timeout meant for a frame of its own.
  deadline_ns = std::max(deadline_ns, monotonic_now_ns() + 2 * settings_.cycle_time_ns);
  // Poll well within a cycle: the runner completes the datagram in the cycle
  // that takes it.
  const std::int64_t poll_ns =
      std::clamp<std::int64_t>(settings_.cycle_time_ns / 8, 10'000, 200'000);
  while (true) {
    const std::uint8_t state = carried_.state.load(std::memory_order_acquire);
    if (state == kDone) {
      return take_carried(data);
    }
    if (state == kPosted && (monotonic_now_ns() >= deadline_ns || !runner_active())) {
      std::uint8_t expected = kPosted;
      if (carried_.state.compare_exchange_strong(expected, kIdle, std::memory_order_acq_rel)) {
        if (!runner_active()) {
          carried_.state.store(kPosted, std::memory_order_release);
          run_cycle(monotonic_now_ns());
          return take_carried(data);
        }
        return {CarryStatus::no_reply, 0};
      }
    }
    sleep_for_ns(poll_ns);
  }
}

bool CyclicExchange::advance_cycles(std::uint64_t n, std::int64_t timeout_ns) {
  if (!runner_active()) {
    std::int64_t next = monotonic_now_ns();
    for (std::uint64_t i = 0; i < n; ++i) {
      run_cycle(next);
      next += settings_.cycle_time_ns;
      if (i + 1 < n) {
        sleep_until_ns(next);
      }
    }
    return true;
  }
  const std::uint64_t target = cycles_done() + n;
  const std::int64_t deadline = monotonic_now_ns() + timeout_ns;
  while (cycles_done() < target) {
    if (monotonic_now_ns() >= deadline) {
      return false;
    }
    sleep_for_ns(std::clamp<std::int64_t>(settings_.cycle_time_ns / 4, 10'000, 1'000'000));
  }
  return true;
}

}  // namespace gearshift::ethercat::master
