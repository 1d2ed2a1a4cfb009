#include "gearshift/ethercat_master/distributed_clock.hpp"

#include <array>
#include <cstdlib>

#include <fmt/format.h>
#include <time.h>

#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat::master {

namespace {

// 0x0930 speed counter start: writing it resets the clock control loop's
// filters (Beckhoff ESC datasheet Section II, 0x0930); 0x1000 is its reset value.
constexpr std::uint16_t kSpeedCounterStart = 0x1000;

}  // namespace

std::int64_t dc_master_time_now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec -
         kDcEpochOffsetFromUnixNs;
}

DistributedClock::DistributedClock(Link& link, const std::vector<SlaveAddress>& dc_slaves,
                                   std::uint16_t last_position, DcSettings settings)
    : link_(link), last_position_(last_position), settings_(std::move(settings)) {
  for (const SlaveAddress& slave : dc_slaves) {
    DcSlaveReport report;
    report.slave = slave;
    reports_.push_back(report);
  }
}

DcSlaveReport& DistributedClock::report_of(const SlaveAddress& slave) {
  for (DcSlaveReport& report : reports_) {
    if (report.slave.station == slave.station) {
      return report;
    }
  }
  throw Error(fmt::format("{}: not a DC slave", slave_label(slave)));
}

void DistributedClock::measure_delays_and_offsets() {
  if (reports_.empty()) {
    return;
  }
  for (const DcSlaveReport& report : reports_) {
    link_.write_register<std::uint16_t>(report.slave, reg::kDcSpeedCounterStart,
                                        kSpeedCounterStart);
  }
  // Latch every port's receive time with one broadcast write, and take the
  // master's time just before it goes out.
  std::array<std::uint8_t, 4> latch{};
  const std::int64_t master_time = settings_.master_time_ns();
  link_.transact(Command::bwr, datagram_address(0, reg::kDcReceiveTimePort0), latch);

  std::vector<std::int64_t> below(reports_.size());  // time a frame spends below each slave
  std::vector<std::uint64_t> local(reports_.size());
  for (std::size_t i = 0; i < reports_.size(); ++i) {
    const SlaveAddress& slave = reports_[i].slave;
    std::array<std::uint8_t, 16> ports{};
    link_.read_bytes(slave, reg::kDcReceiveTimePort0, ports);
    const std::uint32_t t0 = load_le32(ports.data());
    const std::uint32_t t1 = load_le32(ports.data() + 4);
    // 32-bit port times: the difference is taken modulo 2^32.
    below[i] = slave.position == last_position_ ? 0 : static_cast<std::uint32_t>(t1 - t0);
    local[i] = link_.read_register<std::uint64_t>(slave, reg::kDcReceiveTimeUnit);
  }
  for (std::size_t i = 0; i < reports_.size(); ++i) {
    DcSlaveReport& report = reports_[i];
    report.delay_ns = i == 0 ? 0 : (below[0] - below[i]) / 2;
    report.offset_ns = master_time + report.delay_ns - static_cast<std::int64_t>(local[i]);
    link_.write_register<std::uint32_t>(report.slave, reg::kDcSystemTimeDelay,
                                        static_cast<std::uint32_t>(report.delay_ns));
    link_.write_register<std::uint64_t>(report.slave, reg::kDcSystemTimeOffset,
                                        static_cast<std::uint64_t>(report.offset_ns));
  }
}

std::int64_t DistributedClock::read_difference(const SlaveAddress& slave) {
  return decode_system_time_difference(
      link_.read_register<std::uint32_t>(slave, reg::kDcSystemTimeDifference));
}

void DistributedClock::compensate_static_drift(bool spread) {
  if (reports_.size() < 2) {
    return;
  }
  const std::uint16_t reference = reports_.front().slave.station;
  const auto spread_time = [&] {
    if (!spread) {
      return;
    }
    const Reading<std::uint64_t> time = link_.frmw<std::uint64_t>(reference, reg::kDcSystemTime);
    if (time.working_counter == 0) {
      throw Error(fmt::format("{}: the reference clock does not answer the DC time spread",
                              slave_label(reports_.front().slave)));
    }
  };
  for (int i = 0; i < settings_.static_drift_frames; ++i) {
    spread_time();
  }
  const std::int64_t deadline = monotonic_now_ns() + settings_.sync_timeout_ns;
  for (std::size_t i = 1; i < reports_.size(); ++i) {
    DcSlaveReport& report = reports_[i];
    while (true) {
      report.difference_ns = read_difference(report.slave);
      if (std::llabs(report.difference_ns) < settings_.sync_bound_ns) {
        break;
      }
      if (monotonic_now_ns() >= deadline) {
        throw Error(fmt::format("{}: DC system time difference {} ns still above {} ns after {} ms",
                                slave_label(report.slave), report.difference_ns,
                                settings_.sync_bound_ns, settings_.sync_timeout_ns / 1'000'000));
      }
      for (int k = 0; k < 10; ++k) {
        spread_time();
      }
    }
  }
}

void DistributedClock::start_sync0(const SlaveAddress& slave, std::int64_t cycle_ns,
                                   std::int64_t shift_ns, std::uint16_t assign_activate) {
  if (cycle_ns <= 0 || cycle_ns > 0xFFFF'FFFFLL) {
    throw Error(fmt::format("{}: SYNC0 cycle {} ns out of range", slave_label(slave), cycle_ns));
  }
  DcSlaveReport& report = report_of(slave);
  link_.write_register<std::uint16_t>(slave, reg::kDcCyclicUnitControl, 0);
  link_.write_register<std::uint32_t>(slave, reg::kDcSync0CycleTime,
                                      static_cast<std::uint32_t>(cycle_ns));
  link_.write_register<std::uint32_t>(slave, reg::kDcSync1CycleTime, 0);
  const auto now = link_.read_register<std::uint64_t>(slave, reg::kDcSystemTime);
  const auto cycle = static_cast<std::uint64_t>(cycle_ns);
  const std::uint64_t ahead = now + static_cast<std::uint64_t>(settings_.sync0_lead_ns);
  const std::uint64_t start = (ahead / cycle + 1) * cycle + static_cast<std::uint64_t>(shift_ns);
  link_.write_register<std::uint64_t>(slave, reg::kDcStartTime, start);
  link_.write_register<std::uint16_t>(slave, reg::kDcCyclicUnitControl, assign_activate);
  report.sync0 = true;
  report.sync0_start_ns = start;
  report.sync0_cycle_ns = static_cast<std::uint32_t>(cycle_ns);
}

}  // namespace gearshift::ethercat::master
