#include "gearshift/realtime/realtime_thread.hpp"

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <exception>
#include <fstream>
#include <future>
#include <string_view>
#include <thread>

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/utsname.h>

#include "gearshift/core/input_error.hpp"

// Sanitizers reserve terabytes of shadow memory; mlockall(MCL_CURRENT) would
// try to lock (and so populate) all of it.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define GEARSHIFT_SANITIZER_BUILD 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define GEARSHIFT_SANITIZER_BUILD 1
#endif
#endif

namespace gearshift::realtime {
namespace {

constexpr std::size_t kKiB = 1024;
// The stack is touched one chunk per call; each call keeps its chunk alive
// until the deeper calls return, so the whole depth is mapped at once.
constexpr std::size_t kPrefaultChunkBytes = 4 * kKiB;
// Left untouched below the pre-faulted part: what the thread itself needs
// beyond its current depth, and the guard page (assumption: 64 KiB).
constexpr std::size_t kStackReserveBytes = 64 * kKiB;

std::string errno_name(int error) {
  const char* name = strerrorname_np(error);
  return name != nullptr ? std::string(name) : "errno " + std::to_string(error);
}

// Returns how many bytes it touched (a multiple of kPrefaultChunkBytes).
[[gnu::noinline]] std::size_t touch_stack(std::size_t remaining) noexcept {
  volatile unsigned char chunk[kPrefaultChunkBytes];
  chunk[0] = 1;
  chunk[kPrefaultChunkBytes - 1] = 1;
  std::size_t touched = kPrefaultChunkBytes;
  if (remaining > kPrefaultChunkBytes) {
    touched += touch_stack(remaining - kPrefaultChunkBytes);
  }
  // Read after the deeper call, so the compiler cannot make it a tail call
  // that reuses this frame.
  chunk[0] = chunk[kPrefaultChunkBytes - 1];
  return touched;
}

// Bytes of stack left below the caller's frame (0 if unknown).
std::size_t stack_bytes_left() noexcept {
  pthread_attr_t attr;
  if (pthread_getattr_np(pthread_self(), &attr) != 0) {
    return 0;
  }
  void* base = nullptr;
  std::size_t size = 0;
  const int rc = pthread_attr_getstack(&attr, &base, &size);
  pthread_attr_destroy(&attr);
  if (rc != 0 || base == nullptr) {
    return 0;
  }
  const unsigned char marker = 0;
  const auto here = reinterpret_cast<std::uintptr_t>(&marker);
  const auto low = reinterpret_cast<std::uintptr_t>(base);
  return here > low ? static_cast<std::size_t>(here - low) : 0;
}

bool kernel_is_preempt_rt(const std::string& version) {
  std::ifstream flag("/sys/kernel/realtime");
  int realtime = 0;
  if (flag >> realtime && realtime == 1) {
    return true;
  }
  return version.find("PREEMPT_RT") != std::string::npos;
}

std::string rtprio_limit_hint() {
  rlimit limit{};
  if (getrlimit(RLIMIT_RTPRIO, &limit) != 0) {
    return {};
  }
  if (limit.rlim_cur == RLIM_INFINITY) {
    return " (rtprio limit: unlimited)";
  }
  return " (rtprio limit: " + std::to_string(limit.rlim_cur) + ")";
}

void lock_memory(RealtimeReport& report) {
#ifdef GEARSHIFT_SANITIZER_BUILD
  report.messages.emplace_back(
      "memory not locked: mlockall is skipped in sanitizer builds (their shadow memory cannot be "
      "locked); a cycle may wait for a page fault");
#else
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    report.memory_locked = true;
    return;
  }
  const int error = errno;
  report.messages.push_back("mlockall(MCL_CURRENT | MCL_FUTURE) refused (" + errno_name(error) +
                            "): grant CAP_IPC_LOCK or raise the memlock limit (ulimit -l, "
                            "memlock in limits.conf); memory stays pageable, so a cycle may "
                            "wait for a page fault");
#endif
}

void pin_to_cpu(int cpu, RealtimeReport& report) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<std::size_t>(cpu), &set);
  const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
  if (rc == 0) {
    report.cpu = cpu;
    return;
  }
  report.messages.push_back("CPU affinity to CPU " + std::to_string(cpu) + " refused (" +
                            errno_name(rc) +
                            "): the CPU is not in this process's CPU set (taskset, the "
                            "container's cpuset); running on any CPU");
}

void set_fifo_priority(int priority, RealtimeReport& report) {
  sched_param param{};
  param.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (rc != 0) {
    report.messages.push_back("SCHED_FIFO priority " + std::to_string(priority) + " refused (" +
                              errno_name(rc) +
                              "): run as root or grant CAP_SYS_NICE / rtprio in limits.conf" +
                              rtprio_limit_hint() + "; running at normal priority");
  }
}

// Fills the report with the policy actually in force, whatever was asked.
void read_back_scheduling(RealtimeReport& report) noexcept {
  int policy = 0;
  sched_param param{};
  if (pthread_getschedparam(pthread_self(), &policy, &param) == 0) {
    report.sched_fifo = policy == SCHED_FIFO;
    report.priority = report.sched_fifo ? param.sched_priority : 0;
  }
}

void prefault_stack(std::size_t bytes, RealtimeReport& report) {
  if (bytes == 0) {
    return;
  }
  const std::size_t left = stack_bytes_left();
  std::size_t wanted = bytes;
  if (left > 0 && bytes + kStackReserveBytes > left) {
    wanted = left > 2 * kStackReserveBytes ? left - 2 * kStackReserveBytes : 0;
    report.messages.push_back("stack pre-fault of " + std::to_string(bytes / kKiB) +
                              " KiB is more than the thread's stack has left (" +
                              std::to_string(left / kKiB) + " KiB); pre-faulting " +
                              std::to_string(wanted / kKiB) + " KiB");
  }
  if (wanted > 0) {
    report.prefaulted_stack_bytes = touch_stack(wanted);
  }
}

}  // namespace

void validate(const RealtimeSettings& settings) {
  if (settings.priority < kMinRealtimePriority || settings.priority > kMaxRealtimePriority) {
    throw InputError("--priority", "expected a SCHED_FIFO priority in 1..99, got " +
                                       std::to_string(settings.priority));
  }
  const unsigned cpus = std::thread::hardware_concurrency();
  const bool too_high =
      cpus > 0 && settings.cpu >= 0 && static_cast<unsigned>(settings.cpu) >= cpus;
  if (settings.cpu < -1 || too_high) {
    throw InputError("--cpu", "expected a CPU number in 0.." +
                                  (cpus > 0 ? std::to_string(cpus - 1) : std::string("N")) +
                                  " (or -1 for any), got " + std::to_string(settings.cpu));
  }
}

RealtimeReport make_current_thread_realtime(const RealtimeSettings& settings) {
  validate(settings);
  RealtimeReport report{};
  report.requested = settings.enabled;
  utsname names{};
  if (uname(&names) == 0) {
    report.kernel = names.release;
    report.preempt_rt_kernel = kernel_is_preempt_rt(names.version);
  }
  if (settings.enabled) {
    // Memory first, so the pages the later steps touch are locked too; the
    // priority last, so the setup itself does not run ahead of the system.
    if (settings.lock_memory) {
      lock_memory(report);
    }
    if (settings.cpu >= 0) {
      pin_to_cpu(settings.cpu, report);
    }
    set_fifo_priority(settings.priority, report);
    prefault_stack(settings.prefault_stack_bytes, report);
  }
  read_back_scheduling(report);
  return report;
}

RealtimeReport run_on_realtime_thread(
    const RealtimeSettings& settings, const std::function<void()>& body,
    const std::function<void(const RealtimeReport&)>& on_started) {
  validate(settings);
  std::promise<RealtimeReport> started;
  std::future<RealtimeReport> started_report = started.get_future();
  std::exception_ptr failure;
  std::thread thread([&settings, &body, &started, &failure] {
    try {
      started.set_value(make_current_thread_realtime(settings));
    } catch (...) {
      started.set_exception(std::current_exception());
      return;
    }
    try {
      body();
    } catch (...) {
      failure = std::current_exception();
    }
  });
  RealtimeReport report;
  try {
    report = started_report.get();
    if (on_started) {
      on_started(report);
    }
  } catch (...) {
    thread.join();
    throw;
  }
  thread.join();
  if (failure) {
    std::rethrow_exception(failure);
  }
  return report;
}

bool keep_current_thread_off_cpu(int cpu) {
  if (cpu < 0 || cpu >= CPU_SETSIZE) {
    return false;
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  if (pthread_getaffinity_np(pthread_self(), sizeof(set), &set) != 0) {
    return false;
  }
  CPU_CLR(static_cast<std::size_t>(cpu), &set);
  if (CPU_COUNT(&set) == 0) {
    return false;  // that was the only CPU allowed
  }
  return pthread_setaffinity_np(pthread_self(), sizeof(set), &set) == 0;
}

std::string describe(const RealtimeReport& report) {
  std::string text = report.sched_fifo ? "SCHED_FIFO priority " + std::to_string(report.priority)
                                       : std::string("normal scheduling");
  text += report.memory_locked ? ", memory locked" : ", memory not locked";
  text += report.cpu >= 0 ? ", CPU " + std::to_string(report.cpu) : std::string(", any CPU");
  if (report.prefaulted_stack_bytes > 0) {
    text +=
        ", stack pre-faulted (" + std::to_string(report.prefaulted_stack_bytes / kKiB) + " KiB)";
  }
  text += ", kernel " + report.kernel + (report.preempt_rt_kernel ? " (PREEMPT_RT)" : "");
  return text;
}

}  // namespace gearshift::realtime
