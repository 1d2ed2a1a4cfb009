// Ctrl-C for long off-line computations (extraction, replay, recording,
// fitting, the stability experiments): the caller passes its stop flag (the
// CLI's is set by the SIGINT/SIGTERM handler, control/stop_signal.hpp; null
// means "never stops"), the computation polls it in its long loops and, once
// it is set, throws Stopped instead of returning a half result. Nothing is
// written from a computation that did not finish; the CLI turns Stopped into
// one line and exit status 130.
#pragma once

#include <atomic>
#include <stdexcept>

namespace gearshift {

class Stopped : public std::runtime_error {
 public:
  Stopped() : std::runtime_error("stopped before the end") {}
};

inline bool stop_requested(const std::atomic<bool>* stop) noexcept {
  return stop != nullptr && stop->load(std::memory_order_relaxed);
}

// Throws Stopped if the caller asked to stop.
inline void throw_if_stopped(const std::atomic<bool>* stop) {
  if (stop_requested(stop)) {
    throw Stopped();
  }
}

}  // namespace gearshift
