#include "gearshift/control/stop_signal.hpp"

#include <csignal>

#include "gearshift/control/clock.hpp"

namespace gearshift::control {
namespace {

std::atomic<bool>* g_flag = nullptr;
std::atomic<std::int64_t> g_signal_time_ns{0};
std::atomic<int> g_signal_number{0};
static_assert(std::atomic<std::int64_t>::is_always_lock_free, "set from a signal handler");
static_assert(std::atomic<int>::is_always_lock_free, "set from a signal handler");

extern "C" void on_stop_signal(int signal_number) {
  if (g_flag == nullptr) {
    return;
  }
  if (g_flag->load(std::memory_order_relaxed)) {
    // The second one: the run did not stop; let the next one end the process.
    std::signal(signal_number, SIG_DFL);
    return;
  }
  // SteadyClock::now() is one clock_gettime: async-signal-safe.
  g_signal_time_ns.store(SteadyClock{}.now(), std::memory_order_relaxed);
  g_signal_number.store(signal_number, std::memory_order_relaxed);
  g_flag->store(true, std::memory_order_release);
}

}  // namespace

void install_stop_signal_handlers(std::atomic<bool>& flag) noexcept {
  static_assert(std::atomic<bool>::is_always_lock_free, "set from a signal handler");
  g_flag = &flag;
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

std::int64_t stop_signal_time_ns() noexcept {
  return g_signal_time_ns.load(std::memory_order_relaxed);
}

int stop_signal_number() noexcept { return g_signal_number.load(std::memory_order_relaxed); }

const char* stop_signal_name(int signal_number) noexcept {
  switch (signal_number) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    default:
      return "a signal";
  }
}

}  // namespace gearshift::control
