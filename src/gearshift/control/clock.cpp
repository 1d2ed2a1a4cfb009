#include "gearshift/control/clock.hpp"

#include <cerrno>
#include <ctime>

namespace gearshift::control {
namespace {

constexpr Nanoseconds kNanosPerSecond = 1'000'000'000;

}  // namespace

Nanoseconds SteadyClock::now() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<Nanoseconds>(ts.tv_sec) * kNanosPerSecond + ts.tv_nsec;
}

void SteadyClock::sleep_until(Nanoseconds deadline) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline / kNanosPerSecond);
  ts.tv_nsec = static_cast<long>(deadline % kNanosPerSecond);
  // Absolute deadline: an interrupted sleep resumes toward the same instant,
  // and the period never accumulates drift.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace gearshift::control
