// Lock-free single-producer/single-consumer ring of trivially copyable values.
// The producer (the control tick) never blocks: try_push fails when full and
// the caller counts the drop. Capacity is a compile-time power of two, storage
// lives inside the object, so no allocation happens after construction.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <new>
#include <type_traits>

namespace gearshift {

inline constexpr std::size_t kCacheLineBytes = 64;

template <typename T, std::size_t Capacity>
class SpscRing {
  static_assert(std::is_trivially_copyable_v<T>, "ring elements are copied by value");
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0,
                "capacity must be a power of two");

 public:
  static constexpr std::size_t capacity() noexcept { return Capacity; }

  // Producer side.
  bool try_push(const T& value) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_cache_ == Capacity) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ == Capacity) {
        return false;
      }
    }
    slots_[head & kMask] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // Consumer side.
  bool try_pop(T& out) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail == head_cache_) {
        return false;
      }
    }
    out = slots_[tail & kMask];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  // Approximate from either side; exact when the other side is idle.
  std::size_t size() const noexcept {
    // Tail first: head only grows, so the difference never wraps below zero
    // even when a third thread asks.
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    return head_.load(std::memory_order_acquire) - tail;
  }
  bool empty() const noexcept { return size() == 0; }

 private:
  static constexpr std::size_t kMask = Capacity - 1;

  alignas(kCacheLineBytes) std::atomic<std::size_t> head_{0};
  std::size_t tail_cache_{0};  // producer's view of tail
  alignas(kCacheLineBytes) std::atomic<std::size_t> tail_{0};
  std::size_t head_cache_{0};  // consumer's view of head
  alignas(kCacheLineBytes) std::array<T, Capacity> slots_{};
};

}  // namespace gearshift
