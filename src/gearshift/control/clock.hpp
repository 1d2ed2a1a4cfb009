// Time sources for the wall-clock driver. SteadyClock sleeps on absolute
// deadlines (clock_nanosleep TIMER_ABSTIME on CLOCK_MONOTONIC), so periods do
// not drift; FakeClock lets tests decide how long a tick "took".
#pragma once

#include <cstdint>

namespace gearshift::control {

using Nanoseconds = std::int64_t;

class Clock {
 public:
  virtual ~Clock() = default;
  virtual Nanoseconds now() noexcept = 0;
  // Return at or after the absolute time `deadline`.
  virtual void sleep_until(Nanoseconds deadline) noexcept = 0;
};

class SteadyClock final : public Clock {
 public:
  Nanoseconds now() noexcept override;
  void sleep_until(Nanoseconds deadline) noexcept override;
};

// Manual time: sleep_until jumps to the deadline; advance() models work.
class FakeClock final : public Clock {
 public:
  explicit FakeClock(Nanoseconds start = 0) noexcept : now_(start) {}
  Nanoseconds now() noexcept override { return now_; }
  void sleep_until(Nanoseconds deadline) noexcept override {
    if (deadline > now_) {
      now_ = deadline;
    }
  }
  void advance(Nanoseconds dt) noexcept { now_ += dt; }

 private:
  Nanoseconds now_;
};

}  // namespace gearshift::control
