#include "gearshift/ethercat_master/monotonic_sleep.hpp"

#include <cerrno>

#include <time.h>

#include "gearshift/ethercat/transport.hpp"

namespace gearshift::ethercat::master {

void sleep_until_ns(std::int64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

void sleep_for_ns(std::int64_t duration_ns) noexcept {
  if (duration_ns > 0) {
    sleep_until_ns(monotonic_now_ns() + duration_ns);
  }
}

}  // namespace gearshift::ethercat::master
