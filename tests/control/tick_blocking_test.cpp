// Issue 6, acceptance item 3 (second half): no blocking call inside the tick
// with the envelope active. This executable interposes the C library's
// blocking entry points (mutex lock, condition waits, sleeps, yields,
// semaphores, read/write) and counts the calls made while a scope watches.
// A positive control shows the interposition sees a std::mutex lock.
// Skipped under ThreadSanitizer, whose own interceptors own these symbols.
#include <atomic>
#include <mutex>
#include <thread>

#include <dlfcn.h>
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <semaphore.h>
#include <time.h>
#include <unistd.h>

#include "control/control_loop.hpp"
#include "control/drivers.hpp"
#include "control/fake_device.hpp"
#include "device/fault_injector.hpp"
#include "io/device_preset.hpp"
#include "io/gearbox_loader.hpp"
#include "render/gearbox_renderer.hpp"
#include "session/simulation_session.hpp"

#if defined(__SANITIZE_THREAD__)
#define GEARSHIFT_UNDER_TSAN 1
#else
#define GEARSHIFT_UNDER_TSAN 0
#endif

namespace {

std::atomic<bool> g_watching{false};
std::atomic<long> g_blocking_calls{0};

[[maybe_unused]] void note_call() {
  if (g_watching.load(std::memory_order_relaxed)) {
    g_blocking_calls.fetch_add(1, std::memory_order_relaxed);
  }
}

template <typename Function>
[[maybe_unused]] Function next_symbol(const char* name) {
  return reinterpret_cast<Function>(dlsym(RTLD_NEXT, name));
}

class WatchBlockingCalls {
 public:
  WatchBlockingCalls() {
    g_blocking_calls.store(0);
    g_watching.store(true);
  }
  ~WatchBlockingCalls() { g_watching.store(false); }
  WatchBlockingCalls(const WatchBlockingCalls&) = delete;
  WatchBlockingCalls& operator=(const WatchBlockingCalls&) = delete;
  long count() const { return g_blocking_calls.load(); }
};

}  // namespace

#if !GEARSHIFT_UNDER_TSAN
extern "C" {
int pthread_mutex_lock(pthread_mutex_t* mutex) {
  note_call();
  static const auto real = next_symbol<int (*)(pthread_mutex_t*)>("pthread_mutex_lock");
  return real(mutex);
}
int pthread_cond_wait(pthread_cond_t* cond, pthread_mutex_t* mutex) {
  note_call();
  static const auto real =
      next_symbol<int (*)(pthread_cond_t*, pthread_mutex_t*)>("pthread_cond_wait");
  return real(cond, mutex);
}
int pthread_cond_timedwait(pthread_cond_t* cond, pthread_mutex_t* mutex,
                           const struct timespec* abstime) {
  note_call();
  static const auto real =
      next_symbol<int (*)(pthread_cond_t*, pthread_mutex_t*, const struct timespec*)>(
          "pthread_cond_timedwait");
  return real(cond, mutex, abstime);
}
int nanosleep(const struct timespec* request, struct timespec* remaining) {
  note_call();
  static const auto real =
      next_symbol<int (*)(const struct timespec*, struct timespec*)>("nanosleep");
  return real(request, remaining);
}
int clock_nanosleep(clockid_t clock, int flags, const struct timespec* request,
                    struct timespec* remaining) {
  note_call();
  static const auto real =
      next_symbol<int (*)(clockid_t, int, const struct timespec*, struct timespec*)>(
          "clock_nanosleep");
  return real(clock, flags, request, remaining);
}
int usleep(useconds_t microseconds) {
  note_call();
  static const auto real = next_symbol<int (*)(useconds_t)>("usleep");
  return real(microseconds);
}
int sched_yield() {
  note_call();
  static const auto real = next_symbol<int (*)()>("sched_yield");
  return real();
}
int sem_wait(sem_t* semaphore) {
  note_call();
  static const auto real = next_symbol<int (*)(sem_t*)>("sem_wait");
  return real(semaphore);
}
ssize_t write(int fd, const void* buffer, size_t count) {
  note_call();
  static const auto real = next_symbol<ssize_t (*)(int, const void*, size_t)>("write");
  return real(fd, buffer, count);
}
ssize_t read(int fd, void* buffer, size_t count) {
  note_call();
  static const auto real = next_symbol<ssize_t (*)(int, void*, size_t)>("read");
  return real(fd, buffer, count);
}
}  // extern "C"
#endif

namespace gearshift {
namespace {

// The closed loop these tests watch: the firm grip shifting C635 under TDPA,
// ripple compensated from the plant's own map (no calibration run).
session::SimulationOptions firm_tdpa_options() {
  session::SimulationOptions options{};
  options.grip = "firm";
  options.stability = "tdpa";
  options.ripple_compensation = "model";
  return options;
}

TEST(TickBlocking, TheWatchSeesAMutexLockAndASleep) {
  if (GEARSHIFT_UNDER_TSAN) {
    GTEST_SKIP() << "ThreadSanitizer intercepts these calls itself";
  }
  std::mutex mutex;
  long seen = 0;
  {
    const WatchBlockingCalls watch;
    mutex.lock();
    mutex.unlock();
    std::this_thread::sleep_for(std::chrono::microseconds(10));
    seen = watch.count();
  }
  EXPECT_GE(seen, 2);
}

TEST(TickBlocking, ClosedLoopCyclesWithTheEnvelopeFaultsResetsAndASwapMakeNoBlockingCall) {
  if (GEARSHIFT_UNDER_TSAN) {
    GTEST_SKIP() << "ThreadSanitizer intercepts these calls itself";
  }
  const session::SimulationOptions options = firm_tdpa_options();
  const sim::LeverModel model = io::load_device_preset("thesis-akd");
  const gearbox::GearboxProfile profile = io::load_gearbox_profile("c635");
  const gearbox::GearboxProfile other = io::load_gearbox_profile("c514");
  session::SimulationRig rig(model, options, model.default_rate_hz, &profile);
  render::GearboxRenderer next(other);  // prepared off the tick
  ASSERT_EQ(rig.loop().enable(0.0), device::IoResult::Ok);
  control::TelemetrySample sample{};
  long calls = 0;
  {
    const WatchBlockingCalls watch;
    for (int k = 0; k < 6000; ++k) {
      if (k == 2000) {
        next.reset(rig.loop().counters().last_knob_position_m);  // off the tick in real use
        rig.loop().request_renderer_swap(&next);
      }
      if (k == 3000) {
        rig.fault_injector().inject(device::Injection::Timeout, 50);
      }
      if (k == 3200) {
        rig.loop().request_reset();
      }
      rig.cycle(k * rig.period_s());
      while (rig.telemetry().try_pop(sample)) {
      }
    }
    calls = watch.count();
  }
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(rig.loop().counters().swaps, 1U);
  EXPECT_EQ(rig.loop().fault(), control::FaultCause::None);  // reset after the timeout
  EXPECT_GT(rig.loop().counters().max_commanded_force_n, 10.0);
}

TEST(TickBlocking, AStallAStopAndADisableBetweenCyclesMakeNoBlockingCall) {
  if (GEARSHIFT_UNDER_TSAN) {
    GTEST_SKIP() << "ThreadSanitizer intercepts these calls itself";
  }
  const session::SimulationOptions options = firm_tdpa_options();
  const sim::LeverModel model = io::load_device_preset("thesis-akd");
  const gearbox::GearboxProfile profile = io::load_gearbox_profile("c635");
  session::SimulationRig rig(model, options, model.default_rate_hz, &profile);
  // The fake clock's sleeps return at once: only the driver's own calls and
  // the loop's between-cycle trips are watched.
  testing_support::StallingClock clock(500, 200'000'000);
  class Physics final : public control::CycleHook {
   public:
    explicit Physics(session::SimulationRig& r) : rig_(r) {}
    void after_cycle(std::uint64_t cycle, double /*time_s*/) noexcept override {
      rig_.plant().advance(rig_.period_s());
      control::TelemetrySample sample{};
      while (rig_.telemetry().try_pop(sample)) {
      }
      stop_ = cycle == 800;
    }
    bool stop_requested() const noexcept override { return stop_; }

   private:
    session::SimulationRig& rig_;
    bool stop_{false};
  } hook(rig);
  control::WallClockDriver driver(rig.loop(), clock, &hook);
  ASSERT_EQ(rig.loop().enable(0.0), device::IoResult::Ok);
  long calls = 0;
  {
    const WatchBlockingCalls watch;
    driver.run(2000, nullptr);
    rig.loop().disable();
    calls = watch.count();
  }
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(rig.loop().fault(), control::FaultCause::ControlStall);
  EXPECT_EQ(driver.timing().stalls, 1U);
}

}  // namespace
}  // namespace gearshift
