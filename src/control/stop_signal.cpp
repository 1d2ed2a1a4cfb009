#include "control/stop_signal.hpp"

#include <csignal>

namespace gearshift::control {
namespace {

std::atomic<bool>* g_flag = nullptr;
std::atomic<int> g_signal{0};

extern "C" void on_stop_signal(int signal_number) {
  if (g_flag == nullptr) {
    return;
  }
  if (g_flag->load(std::memory_order_relaxed)) {
    // The second one: the run did not stop; let the next one end the process.
    std::signal(signal_number, SIG_DFL);
    return;
  }
  g_signal.store(signal_number, std::memory_order_relaxed);
  g_flag->store(true, std::memory_order_relaxed);
}

}  // namespace

void install_stop_signal_handlers(std::atomic<bool>& flag) noexcept {
  static_assert(std::atomic<bool>::is_always_lock_free, "set from a signal handler");
  static_assert(std::atomic<int>::is_always_lock_free, "set from a signal handler");
  g_flag = &flag;
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

int received_stop_signal() noexcept { return g_signal.load(std::memory_order_relaxed); }

}  // namespace gearshift::control
