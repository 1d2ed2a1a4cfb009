#include "gearshift/realtime/realtime_thread.hpp"

#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include "gearshift/core/input_error.hpp"

namespace gearshift::realtime {
namespace {

// The setting under test only; memory locking has its own test (it is
// process-wide).
RealtimeSettings without_memory_lock() {
  RealtimeSettings settings{};
  settings.lock_memory = false;
  return settings;
}

bool any_message_mentions(const RealtimeReport& report, const std::string& needle) {
  for (const std::string& m : report.messages) {
    if (m.find(needle) != std::string::npos) {
      return true;
    }
  }
  return false;
}

// Runs `body` on a fresh thread, so the test's own thread keeps its policy.
template <typename Body>
void on_fresh_thread(Body body) {
  std::thread thread(body);
  thread.join();
}

std::string input_error_where(const RealtimeSettings& settings) {
  try {
    validate(settings);
  } catch (const InputError& e) {
    return e.where();
  }
  return {};
}

TEST(RealtimeSettings, APriorityOutside1To99IsAnInputErrorNamingPriority) {
  for (const int priority : {0, -3, 100, 1000}) {
    RealtimeSettings settings{};
    settings.priority = priority;
    EXPECT_EQ(input_error_where(settings), "--priority") << priority;
  }
  RealtimeSettings lowest{};
  lowest.priority = 1;
  EXPECT_NO_THROW(validate(lowest));
  RealtimeSettings highest{};
  highest.priority = 99;
  EXPECT_NO_THROW(validate(highest));
}

TEST(RealtimeSettings, ACpuThisMachineDoesNotHaveIsAnInputErrorNamingCpu) {
  const auto cpus = static_cast<int>(std::thread::hardware_concurrency());
  ASSERT_GT(cpus, 0);
  RealtimeSettings settings{};
  settings.cpu = cpus;
  EXPECT_EQ(input_error_where(settings), "--cpu");
  settings.cpu = -2;
  EXPECT_EQ(input_error_where(settings), "--cpu");
  settings.cpu = cpus - 1;
  EXPECT_NO_THROW(validate(settings));
  settings.cpu = -1;
  EXPECT_NO_THROW(validate(settings));
}

TEST(RealtimeSettings, MakingAThreadRealtimeWithInvalidSettingsThrowsBeforeChangingIt) {
  RealtimeSettings settings = without_memory_lock();
  settings.priority = 0;
  on_fresh_thread([&] {
    EXPECT_THROW(make_current_thread_realtime(settings), InputError);
    EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER);
  });
}

TEST(RealtimeReport, MatchesTheSchedulingPolicyInForceAfterTheCall) {
  on_fresh_thread([] {
    const RealtimeReport report = make_current_thread_realtime(without_memory_lock());
    const int policy = sched_getscheduler(0);
    sched_param param{};
    ASSERT_EQ(sched_getparam(0, &param), 0);
    EXPECT_TRUE(report.requested);
    EXPECT_EQ(report.sched_fifo, policy == SCHED_FIFO);
    if (report.sched_fifo) {
      EXPECT_EQ(report.priority, 80);
      EXPECT_EQ(param.sched_priority, 80);
      EXPECT_FALSE(any_message_mentions(report, "SCHED_FIFO"));
    } else {
      // Refused: said once, and the thread runs on at normal priority.
      EXPECT_EQ(report.priority, 0);
      EXPECT_TRUE(any_message_mentions(report, "SCHED_FIFO priority 80 refused"));
      EXPECT_FALSE(report.complete());
    }
  });
}

TEST(RealtimeReport, DisabledSettingsLeaveTheThreadAsItWas) {
  on_fresh_thread([] {
    RealtimeSettings settings = without_memory_lock();
    settings.enabled = false;
    const RealtimeReport report = make_current_thread_realtime(settings);
    EXPECT_FALSE(report.requested);
    EXPECT_TRUE(report.complete());
    EXPECT_FALSE(report.sched_fifo);
    EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER);
    EXPECT_EQ(report.prefaulted_stack_bytes, 0U);
  });
}

TEST(RealtimeReport, PinnedCpuMatchesTheThreadsAffinity) {
  on_fresh_thread([] {
    RealtimeSettings settings = without_memory_lock();
    settings.cpu = 0;
    const RealtimeReport report = make_current_thread_realtime(settings);
    cpu_set_t set;
    CPU_ZERO(&set);
    ASSERT_EQ(sched_getaffinity(0, sizeof(set), &set), 0);
    if (report.cpu == 0) {
      EXPECT_EQ(CPU_COUNT(&set), 1);
      EXPECT_TRUE(CPU_ISSET(0, &set));
    } else {
      EXPECT_EQ(report.cpu, -1);
      EXPECT_TRUE(any_message_mentions(report, "CPU affinity to CPU 0 refused"));
    }
  });
}

TEST(RealtimeReport, TheRequestedStackIsPreFaulted) {
  on_fresh_thread([] {
    RealtimeSettings settings = without_memory_lock();
    settings.prefault_stack_bytes = 128 * 1024;
    const RealtimeReport report = make_current_thread_realtime(settings);
    EXPECT_GE(report.prefaulted_stack_bytes, settings.prefault_stack_bytes);
  });
}

void* prefault_more_than_the_stack(void* out) {
  RealtimeSettings settings = without_memory_lock();
  settings.enabled = true;
  settings.prefault_stack_bytes = 4 * 1024 * 1024;
  *static_cast<RealtimeReport*>(out) = make_current_thread_realtime(settings);
  return nullptr;
}

TEST(RealtimeReport, APreFaultLargerThanTheStackIsCutToWhatIsLeftAndSaidSo) {
  // A 1.5 MiB stack asked to pre-fault 4 MiB must not overflow. 1.5 MiB:
  // above ThreadSanitizer's ~770 KiB at the top of every thread stack, below
  // the 2 MiB from which glibc hands out a cached 8 MiB stack instead.
  constexpr std::size_t kStackBytes = std::size_t{1536} * 1024;
  pthread_attr_t attr;
  ASSERT_EQ(pthread_attr_init(&attr), 0);
  ASSERT_EQ(pthread_attr_setstacksize(&attr, kStackBytes), 0);
  RealtimeReport report;
  pthread_t thread{};
  ASSERT_EQ(pthread_create(&thread, &attr, prefault_more_than_the_stack, &report), 0);
  pthread_join(thread, nullptr);
  pthread_attr_destroy(&attr);
  EXPECT_GT(report.prefaulted_stack_bytes, 0U);
  EXPECT_LT(report.prefaulted_stack_bytes, kStackBytes);
  EXPECT_TRUE(any_message_mentions(report, "stack pre-fault of 4096 KiB"));
}

long locked_kib() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmLck:") {
      long kib = 0;
      status >> kib;
      return kib;
    }
  }
  return -1;
}

TEST(RealtimeReport, LockedMemoryIsWhatTheKernelReports) {
  RealtimeReport report;
  on_fresh_thread([&] {
    RealtimeSettings settings{};
    settings.enabled = true;
    report = make_current_thread_realtime(settings);
  });
  const long locked = locked_kib();
  munlockall();  // process-wide: undo it for the other tests
  if (report.memory_locked) {
    EXPECT_GT(locked, 0);
    EXPECT_FALSE(any_message_mentions(report, "mlockall"));
  } else {
    EXPECT_TRUE(any_message_mentions(report, "memory not locked") ||
                any_message_mentions(report, "mlockall(MCL_CURRENT | MCL_FUTURE) refused"));
  }
}

TEST(RealtimeThread, RunsTheBodyOnAnotherThreadAndHandsTheReportOverWhileItRuns) {
  const std::thread::id caller = std::this_thread::get_id();
  std::thread::id body_thread{};
  bool started_called = false;
  RealtimeReport seen;
  const RealtimeReport returned = run_on_realtime_thread(
      without_memory_lock(), [&] { body_thread = std::this_thread::get_id(); },
      [&](const RealtimeReport& r) {
        started_called = true;
        seen = r;
      });
  EXPECT_NE(body_thread, std::thread::id{});
  EXPECT_NE(body_thread, caller);
  EXPECT_TRUE(started_called);
  EXPECT_EQ(seen.sched_fifo, returned.sched_fifo);
  EXPECT_EQ(seen.messages, returned.messages);
  // The caller's own scheduling is untouched.
  EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER);
}

TEST(RealtimeThread, WhatTheBodyThrowsIsRethrownToTheCaller) {
  EXPECT_THROW(run_on_realtime_thread(without_memory_lock(),
                                      [] { throw std::runtime_error("body failed"); }),
               std::runtime_error);
}

TEST(RealtimeThread, InvalidSettingsThrowBeforeTheBodyRuns) {
  RealtimeSettings settings = without_memory_lock();
  settings.cpu = -7;
  bool ran = false;
  EXPECT_THROW(run_on_realtime_thread(settings, [&] { ran = true; }), InputError);
  EXPECT_FALSE(ran);
}

TEST(RealtimeReport, DescriptionSaysWhatWasObtained) {
  RealtimeReport report{};
  report.sched_fifo = true;
  report.priority = 42;
  report.memory_locked = true;
  report.cpu = 1;
  const std::string text = describe(report);
  EXPECT_NE(text.find("SCHED_FIFO priority 42"), std::string::npos) << text;
  EXPECT_NE(text.find("memory locked"), std::string::npos) << text;
  EXPECT_NE(text.find("CPU 1"), std::string::npos) << text;
  report.sched_fifo = false;
  report.memory_locked = false;
  EXPECT_NE(describe(report).find("normal scheduling"), std::string::npos);
  EXPECT_NE(describe(report).find("memory not locked"), std::string::npos);
}

}  // namespace
}  // namespace gearshift::realtime
