// Sleeping on CLOCK_MONOTONIC, the clock of every deadline in the master
// (absolute deadlines with clock_nanosleep TIMER_ABSTIME; a signal does not
// cut a sleep short).
#pragma once

#include <cstdint>

namespace gearshift::ethercat::master {

void sleep_until_ns(std::int64_t deadline_ns) noexcept;
void sleep_for_ns(std::int64_t duration_ns) noexcept;

}  // namespace gearshift::ethercat::master
