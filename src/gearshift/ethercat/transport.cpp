#include "gearshift/ethercat/transport.hpp"

#include <time.h>

namespace gearshift::ethercat {

std::int64_t monotonic_now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

std::string_view transport_status_name(TransportStatus status) noexcept {
  switch (status) {
    case TransportStatus::ok:
      return "ok";
    case TransportStatus::timeout:
      return "timeout";
    case TransportStatus::link_down:
      return "link down";
    case TransportStatus::error:
      return "error";
  }
  return "unknown";
}

}  // namespace gearshift::ethercat
