// The distributed-clock unit of one simulated ESC: a free-running local
// clock with its own offset and frequency error, the time control loop that
// steers it to the reference clock, and the SYNC0 pulse generator (Beckhoff,
// "EtherCAT Slave Controller", Section I chapter 9 "Distributed Clocks" and
// Section II registers 0x0900-0x09FF).
//
// Time model: the chain hands each ESC the master-side time `global_ns` at
// which a frame reaches it (CLOCK_MONOTONIC or a test's manual clock). The
// local clock reads global + offset at its first frame and then runs at
// (1 + drift) times the global rate, plus the correction of the control
// loop. Everything here is integer ns and allocation-free.
#pragma once

#include <cstdint>

namespace gearshift::ethercat::sim {

// What a test or a status line wants to know about SYNC0.
struct Sync0Status {
  bool active = false;             // cyclic unit and SYNC0 enabled, start time accepted
  bool start_time_missed = false;  // activated with a start time already in the past
  std::uint64_t pulses = 0;        // SYNC0 events since activation
  std::uint64_t first_pulse_system_ns = 0;
  std::uint64_t last_pulse_system_ns = 0;
  std::uint64_t next_pulse_system_ns = 0;
  std::uint32_t cycle_ns = 0;
};

class DcUnit {
 public:
  // The most a frequency error may be (1 %), so that the clock arithmetic
  // stays exact in 64 bits; a configuration beyond it is clamped.
  static constexpr double kMaxDriftPpm = 10'000.0;
  // The reset value of the speed counter start 0x0930 (Section II, Table 104).
  static constexpr std::uint16_t kDefaultSpeedCounterStart = 0x1000;

  DcUnit(std::int64_t offset_ns, double drift_ppm) noexcept;

  // Brings the local clock to `global_ns` (never backwards) and latches it as
  // the time of the frame now passing (0x0910 reads and writes use the time
  // latched at the start of the frame, Section II Table 100).
  void begin_frame(std::int64_t global_ns) noexcept;
  std::uint64_t frame_local_ns() const noexcept { return frame_local_ns_; }
  std::int64_t frame_global_ns() const noexcept { return frame_global_ns_; }
  // The local time the clock will show at a later global time (the return
  // of the frame on port 1), without advancing it.
  std::uint64_t local_at(std::int64_t global_ns) const noexcept;

  // Local copy of the system time as ECAT reads 0x0910: local time plus the
  // offset 0x0920, minus the delay 0x0928 (the time "when the frame passed
  // the reference clock", Section II Table 100).
  std::uint64_t system_time(std::uint64_t offset, std::uint32_t delay) const noexcept {
    return frame_local_ns_ + offset - delay;
  }

  // A write of 0x0910 (ARMW/FRMW from the reference, or any write): the
  // written value is compared with the local copy and the difference drives
  // the control loop. `bytes` is 4 (32-bit compare) or 8.
  void compare_system_time(std::uint64_t received, unsigned bytes, std::uint64_t offset,
                           std::uint32_t delay) noexcept;
  // A write of 0x0930: resets the difference filter and the loop (Table 104),
  // and sets the loop's bound.
  void set_speed_counter_start(std::uint16_t value) noexcept;
  void set_filter_depth(std::uint8_t depth) noexcept { filter_depth_ = depth & 0x0F; }
  // 0x092C: the filtered difference, magnitude in bits 0-30, bit 31 set when
  // the local copy is behind the received time.
  std::uint32_t difference_register() const noexcept;
  std::int64_t filtered_difference_ns() const noexcept { return filtered_difference_ns_; }
  std::int64_t last_difference_ns() const noexcept { return last_difference_ns_; }
  // The loop's present frequency correction and its bound, in ppb.
  std::int64_t correction_ppb() const noexcept { return correction_ppb_; }
  std::int64_t correction_bound_ppb() const noexcept { return bound_ppb_; }

  // SYNC0: 0x0981 written with `activation`; the unit runs when bits 0
  // (cyclic operation) and 1 (SYNC0) are set and the cycle is not zero.
  // A start time already in the past never fires (the 64-bit system time
  // would have to wrap, Section I 9.2.3), which is reported.
  void activate_sync(std::uint8_t activation, std::uint64_t start_system_ns, std::uint32_t cycle_ns,
                     std::uint64_t system_now) noexcept;
  // Counts the pulses up to the present system time.
  void update_sync(std::uint64_t system_now) noexcept;
  const Sync0Status& sync0() const noexcept { return sync0_; }

  // Fault injection: a jump of the local clock, a new frequency error.
  void step(std::int64_t ns) noexcept;
  void set_drift_ppm(double ppm) noexcept;
  double drift_ppm() const noexcept { return static_cast<double>(drift_ppb_) / 1000.0; }

 private:
  void advance_to(std::int64_t global_ns) noexcept;

  std::int64_t start_offset_ns_ = 0;
  std::int64_t drift_ppb_ = 0;
  bool started_ = false;
  std::int64_t last_global_ns_ = 0;
  std::int64_t local_ns_ = 0;
  std::int64_t remainder_ = 0;  // ns * 1e-9 not yet added
  std::int64_t frame_global_ns_ = 0;
  std::uint64_t frame_local_ns_ = 0;

  // Time control loop.
  std::int64_t bound_ppb_ = 0;
  std::int64_t correction_ppb_ = 0;
  double integral_ppb_ = 0.0;
  bool have_compare_ = false;
  std::int64_t last_compare_global_ns_ = 0;
  std::int64_t last_difference_ns_ = 0;
  std::int64_t filtered_difference_ns_ = 0;
  std::uint8_t filter_depth_ = 4;

  Sync0Status sync0_{};
};

}  // namespace gearshift::ethercat::sim
