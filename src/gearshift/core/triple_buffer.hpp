// A wait-free snapshot from one writer thread to one reader thread (a triple
// buffer): the non-real-time side publishes a complete new value whenever it
// likes; the control tick picks up the newest one at a cycle boundary. Neither
// side ever waits for the other, and the reader never sees a half-written
// value (never block at the RT/non-RT boundary; cf. realtime_tools'
// RealtimeThreadSafeBox::try_get in ros2_control).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <type_traits>

namespace gearshift {

template <typename T>
class TripleBuffer {
 public:
  TripleBuffer() = default;
  explicit TripleBuffer(const T& initial) { slots_.fill(initial); }
  TripleBuffer(const TripleBuffer&) = delete;
  TripleBuffer& operator=(const TripleBuffer&) = delete;

  // Writer side: the value becomes the newest; an older one not yet taken is
  // dropped.
  void publish(const T& value) {
    slots_[back_] = value;
    const std::uint8_t previous =
        middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = static_cast<std::uint8_t>(previous & kIndexMask);
  }

  // Reader side: true and the newest value in `out` if one was published
  // since the last take.
  bool take(T& out) noexcept {
    static_assert(std::is_nothrow_copy_assignable_v<T>, "the reader copies inside the tick");
    if ((middle_.load(std::memory_order_acquire) & kFresh) == 0) {
      return false;
    }
    const std::uint8_t previous = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = static_cast<std::uint8_t>(previous & kIndexMask);
    out = slots_[front_];
    return true;
  }

 private:
  static constexpr std::uint8_t kIndexMask = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;
  std::array<T, 3> slots_{};
  std::atomic<std::uint8_t> middle_{1};
  std::uint8_t back_{0};   // the writer's slot
  std::uint8_t front_{2};  // the reader's slot
};

}  // namespace gearshift
