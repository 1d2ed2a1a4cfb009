#include "gearshift/core/spsc_ring.hpp"

#include <array>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include <gtest/gtest.h>

namespace gearshift {
namespace {

using SmallRing = SpscRing<std::uint64_t, 4>;

TEST(SpscRing, PopsValuesInTheOrderTheyWerePushed) {
  SmallRing ring;
  ASSERT_TRUE(ring.try_push(11));
  ASSERT_TRUE(ring.try_push(22));
  ASSERT_TRUE(ring.try_push(33));
  std::uint64_t value = 0;
  ASSERT_TRUE(ring.try_pop(value));
  EXPECT_EQ(value, 11U);
  ASSERT_TRUE(ring.try_pop(value));
  EXPECT_EQ(value, 22U);
  ASSERT_TRUE(ring.try_pop(value));
  EXPECT_EQ(value, 33U);
}

TEST(SpscRing, FullRingRejectsPushWithoutOverwriting) {
  SmallRing ring;
  for (std::uint64_t i = 0; i < SmallRing::capacity(); ++i) {
    ASSERT_TRUE(ring.try_push(100 + i))
        << "push " << i << " of a ring of " << SmallRing::capacity();
  }
  EXPECT_EQ(ring.size(), SmallRing::capacity());
  EXPECT_FALSE(ring.try_push(999));
  EXPECT_FALSE(ring.try_push(998));
  EXPECT_EQ(ring.size(), SmallRing::capacity());

  for (std::uint64_t i = 0; i < SmallRing::capacity(); ++i) {
    std::uint64_t value = 0;
    ASSERT_TRUE(ring.try_pop(value));
    EXPECT_EQ(value, 100 + i);
  }
  std::uint64_t value = 0;
  EXPECT_FALSE(ring.try_pop(value)) << "a rejected push must not have been stored";
}

TEST(SpscRing, EmptyRingRejectsPopAndLeavesTheOutputAlone) {
  SmallRing ring;
  std::uint64_t value = 12345;
  EXPECT_TRUE(ring.empty());
  EXPECT_FALSE(ring.try_pop(value));
  EXPECT_EQ(value, 12345U);

  ASSERT_TRUE(ring.try_push(7));
  EXPECT_FALSE(ring.empty());
  ASSERT_TRUE(ring.try_pop(value));
  EXPECT_EQ(value, 7U);
  value = 54321;
  EXPECT_TRUE(ring.empty());
  EXPECT_FALSE(ring.try_pop(value)) << "drained ring must be empty again";
  EXPECT_EQ(value, 54321U);
}

TEST(SpscRing, SizeCountsStoredValues) {
  SmallRing ring;
  EXPECT_EQ(ring.size(), 0U);
  ASSERT_TRUE(ring.try_push(1));
  ASSERT_TRUE(ring.try_push(2));
  EXPECT_EQ(ring.size(), 2U);
  std::uint64_t value = 0;
  ASSERT_TRUE(ring.try_pop(value));
  EXPECT_EQ(ring.size(), 1U);
}

// Batches of every length from 1 to the capacity, so the indices wrap at
// every slot and the full and empty tests are exercised at every offset.
TEST(SpscRing, KeepsOrderWhileWrappingAroundManyTimes) {
  using Ring = SpscRing<std::uint64_t, 8>;
  Ring ring;
  std::uint64_t next_push = 0;
  std::uint64_t next_pop = 0;
  constexpr std::size_t kRounds = 1000;
  for (std::size_t round = 0; round < kRounds; ++round) {
    const std::size_t batch = 1 + round % Ring::capacity();
    for (std::size_t i = 0; i < batch; ++i) {
      ASSERT_TRUE(ring.try_push(next_push)) << "round " << round;
      ++next_push;
    }
    if (batch == Ring::capacity()) {
      ASSERT_FALSE(ring.try_push(next_push)) << "round " << round;
    }
    for (std::size_t i = 0; i < batch; ++i) {
      std::uint64_t value = 0;
      ASSERT_TRUE(ring.try_pop(value)) << "round " << round;
      ASSERT_EQ(value, next_pop);
      ++next_pop;
    }
    std::uint64_t value = 0;
    ASSERT_FALSE(ring.try_pop(value)) << "round " << round;
  }
  EXPECT_GT(next_push, 100 * Ring::capacity());
}

// Values are copied whole: a multi-word element comes out as it went in.
TEST(SpscRing, CopiesMultiWordElementsWhole) {
  struct Record {
    std::uint64_t sequence;
    std::array<double, 5> payload;
  };
  SpscRing<Record, 2> ring;
  const Record first{1, {1.0, 2.0, 3.0, 4.0, 5.0}};
  const Record second{2, {-1.0, -2.0, -3.0, -4.0, -5.0}};
  ASSERT_TRUE(ring.try_push(first));
  ASSERT_TRUE(ring.try_push(second));
  Record out{};
  ASSERT_TRUE(ring.try_pop(out));
  EXPECT_EQ(out.sequence, first.sequence);
  EXPECT_EQ(out.payload, first.payload);
  ASSERT_TRUE(ring.try_pop(out));
  EXPECT_EQ(out.sequence, second.sequence);
  EXPECT_EQ(out.payload, second.payload);
}

// One producer, one consumer, a ring much smaller than the stream: the
// consumer must see every sequence number exactly once and in order. Each
// element carries a value derived from its sequence number in a second word,
// so an element read half-written shows up as torn. (Missing memory-order
// fences rarely show on x86; ThreadSanitizer is the tool for those.)
TEST(SpscRing, TwoThreadsTransferEverySequenceNumberInOrder) {
  struct Item {
    std::uint64_t sequence;
    std::uint64_t check;  // ~sequence
  };
  using Ring = SpscRing<Item, 64>;
  constexpr std::uint64_t kItems = 1'000'000;
  const auto ring = std::make_unique<Ring>();

  // A broken ring can lose items or never free a slot; give up after this
  // long instead of hanging the suite (a correct one needs well under 1 s).
  constexpr auto kGiveUpAfter = std::chrono::seconds(20);
  std::atomic<bool> give_up{false};
  std::atomic<bool> producer_done{false};
  std::uint64_t full_retries = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kItems && !give_up.load(std::memory_order_relaxed); ++i) {
      const Item item{i, ~i};
      while (!ring->try_push(item)) {
        if (give_up.load(std::memory_order_relaxed)) {
          return;
        }
        ++full_retries;
        std::this_thread::yield();
      }
    }
    producer_done.store(true, std::memory_order_release);
  });

  const auto deadline = std::chrono::steady_clock::now() + kGiveUpAfter;
  std::uint64_t expected = 0;
  std::uint64_t out_of_order = 0;
  std::uint64_t torn = 0;
  std::uint64_t empty_polls = 0;
  const auto consume = [&](const Item& item) {
    out_of_order += item.sequence != expected ? 1 : 0;
    torn += item.check != ~item.sequence ? 1 : 0;
    expected = item.sequence + 1;  // resynchronise so one fault is counted once
  };
  while (expected < kItems) {
    Item item{};
    if (ring->try_pop(item)) {
      consume(item);
      continue;
    }
    if (producer_done.load(std::memory_order_acquire)) {
      // Everything was pushed: what is not in the ring now was lost.
      if (!ring->try_pop(item)) {
        break;
      }
      consume(item);
      continue;
    }
    // Spin a little (to poll while the producer writes), then let the
    // producer have the core in case both threads share one.
    if (++empty_polls % 8 == 0) {
      if (std::chrono::steady_clock::now() > deadline) {
        break;
      }
      std::this_thread::yield();
    }
  }
  give_up.store(true, std::memory_order_relaxed);
  producer.join();

  EXPECT_EQ(expected, kItems) << "items were lost, or the ring stopped accepting them";
  EXPECT_EQ(out_of_order, 0U);
  EXPECT_EQ(torn, 0U);
  Item leftover{};
  EXPECT_FALSE(ring->try_pop(leftover)) << "nothing may arrive after the last item";
  // Not an assertion on speed: evidence in the XML report that the ring ran full.
  RecordProperty("full_retries", std::to_string(full_retries));
}

}  // namespace
}  // namespace gearshift
