// The real-time part of the master: one frame per cycle, built in
// preallocated buffers, holding
//   LRW  of the whole process image (outputs out, inputs back),
//   FRMW of 0x0910 at the DC reference clock (the first DC slave): every
//        other DC slave takes the reference's time (continuous drift
//        compensation, ETG.1000.4 and Beckhoff ESC datasheet Section I, DC),
//   BRD  of AL status 0x0130: its working counter counts the slaves that
//        answer, its data is the OR of their states (all in OP, no error
//        flag: exactly 0x0008),
//   FPRD of 0x092C (system time difference) at one DC slave, rotating,
// and, when needed, a probe of every slave's AL status (FPRD 0x0130, 6
// bytes), a BWR of AL control = SAFEOP after a fault, and one non-cyclic
// datagram of the link (state changes and SDO transfers while the process
// data runs). Send, receive until the cycle's deadline, match by index (a
// frame of an earlier cycle is late: counted and dropped), check every
// working counter, copy the inputs, supervise (bus_supervisor.hpp), publish
// the diagnostics. run_cycle() is noexcept, allocates nothing, takes no lock
// and never waits past the cycle's receive deadline.
//
// The application writes outputs() and reads inputs() between cycles, on the
// thread that runs the cycles (the cycle runner's per-cycle hook). After a
// bus fault the exchange sends zero outputs whatever the application writes,
// requests SAFEOP for every slave, and keeps doing so until clear_fault()
// (Master::recover()); the outputs are zero after it, never the old ones.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "gearshift/core/triple_buffer.hpp"
#include "gearshift/ethercat/frame.hpp"
#include "gearshift/ethercat/transport.hpp"
#include "gearshift/ethercat_master/bus_supervisor.hpp"
#include "gearshift/ethercat_master/diagnostics.hpp"
#include "gearshift/ethercat_master/duration_histogram.hpp"
#include "gearshift/ethercat_master/link.hpp"
#include "gearshift/ethercat_master/process_image.hpp"

namespace gearshift::ethercat::master {

struct CyclicSettings {
  std::int64_t cycle_time_ns = 1'000'000;
  // From the send to the receive deadline; a reply later than this is lost
  // for its cycle (and counted late when it arrives). 0: 3/4 of the cycle.
  std::int64_t receive_window_ns = 0;
  SupervisionSettings supervision{};
};

// The bus the exchange runs: the slaves by position and which of them have
// distributed clocks (the first is the reference clock).
struct CyclicBus {
  std::vector<SlaveAddress> slaves;
  std::vector<std::uint16_t> dc_positions;
};

struct CycleResult {
  std::uint64_t cycle = 0;
  bool returned = false;  // the frame came back before the deadline
  bool working_counters_ok = false;
  std::int64_t round_trip_ns = 0;  // send to matched receive (0 when lost)
  BusFault fault = BusFault::none;
};

class CyclicExchange final : public DatagramCarrier {
 public:
  // Throws Error when the frame cannot hold the image beside the other
  // datagrams, or for more than kMaxSlaves slaves.
  CyclicExchange(Transport& transport, ProcessImageLayout layout, CyclicBus bus,
                 CyclicSettings settings);
  CyclicExchange(const CyclicExchange&) = delete;
  CyclicExchange& operator=(const CyclicExchange&) = delete;

  // One cycle; `now_ns` (CLOCK_MONOTONIC) is its start: the receive
  // deadline is now_ns + the receive window.
  CycleResult run_cycle(std::int64_t now_ns) noexcept;

  // The application's side (on the cycle thread, between cycles).
  std::span<std::uint8_t> outputs() noexcept { return outputs_; }
  std::span<const std::uint8_t> inputs() const noexcept { return inputs_; }
  std::span<std::uint8_t> slave_outputs(std::size_t position) noexcept;
  std::span<const std::uint8_t> slave_inputs(std::size_t position) const noexcept;
  const ProcessImageLayout& layout() const noexcept { return layout_; }
  const CyclicSettings& settings() const noexcept { return settings_; }

  // Requests from another thread (the master's), taken at the start of the
  // next cycle. Thread-safe with a running cycle.
  void request_supervision(bool armed) noexcept;
  // Forget the fault (recovery): the outputs are zero afterwards.
  void request_clear_fault() noexcept;
  // Send zero outputs whatever the application writes (shutdown), or stop that.
  void request_outputs_held_zero(bool held) noexcept;
  void request_statistics_reset() noexcept;

  // The latched fault, readable from any thread.
  BusFault fault() const noexcept { return fault_.load(std::memory_order_acquire); }
  std::uint64_t cycles_done() const noexcept {
    return cycles_done_.load(std::memory_order_acquire);
  }
  // Frames that came back with every working counter as expected, since the
  // start (not reset with the statistics); readable from any thread.
  std::uint64_t frames_valid() const noexcept {
    return frames_valid_.load(std::memory_order_acquire);
  }
  // The working counter of the last LRW that came back; any thread.
  std::uint16_t last_lrw_working_counter() const noexcept {
    return last_lrw_.load(std::memory_order_acquire);
  }

  // Newest diagnostics, for one reader thread (the dashboard, the CLI):
  // true when a newer snapshot than the last taken was published.
  bool take_diagnostics(BusDiagnostics& out) noexcept { return published_.take(out); }
  // The cycle's own copy: read it on the cycle thread, or while no cycle runs.
  const BusDiagnostics& diagnostics() const noexcept { return diagnostics_; }
  // Round trips of every returned frame (read while no cycle runs).
  const DurationHistogram& round_trips() const noexcept { return round_trips_; }
  // Recomputes the round-trip percentiles in diagnostics() now.
  void refresh_round_trip_summary() noexcept;
  // After the last cycle (no runner running): receives, until `deadline_ns`,
  // the replies still on their way, and counts them late (so that
  // frames_lost() counts only the frames that never came back); foreign
  // frames are counted as such. At most kMaxDrainedFrames frames; returns
  // how many were late. Every cycle also calls it first, with its own start
  // as the deadline: what is queued then is taken without waiting.
  static constexpr int kMaxDrainedFrames = 256;
  std::uint64_t drain_late_frames(std::int64_t deadline_ns) noexcept;

  // The link's datagrams ride in the cyclic frame (DatagramCarrier). While
  // a cycle runner runs the cycles, carry() hands the datagram to it and
  // waits; otherwise it runs one cycle itself. Called from one thread.
  CarryResult carry(Command command, std::uint32_t address, std::span<std::uint8_t> data,
                    std::int64_t deadline_ns) override;
  // Set by the cycle runner around its thread (before the first and after
  // the last cycle it runs).
  void set_runner_active(bool active) noexcept {
    runner_active_.store(active, std::memory_order_release);
  }
  bool runner_active() const noexcept { return runner_active_.load(std::memory_order_acquire); }
  // `n` more cycles have run: waited for while a runner runs, else run here
  // at the cycle time. Returns false when a running runner did not get there
  // within `timeout_ns`.
  bool advance_cycles(std::uint64_t n, std::int64_t timeout_ns);

  // The largest non-cyclic datagram the frame has room for.
  std::size_t max_carried_bytes() const noexcept { return max_carried_bytes_; }

 private:
  enum Request : std::uint32_t {
    kArm = 1U << 0,
    kDisarm = 1U << 1,
    kClearFault = 1U << 2,
    kHoldZero = 1U << 3,
    kReleaseZero = 1U << 4,
    kResetStatistics = 1U << 5,
  };
  enum SlotState : std::uint8_t { kIdle, kPosted, kInFlight, kDone };

  struct CarriedDatagram {
    std::atomic<std::uint8_t> state{kIdle};
    Command command = Command::nop;
    std::uint32_t address = 0;
    std::uint16_t length = 0;
    std::array<std::uint8_t, kMaxDatagramDataBytes> data{};
    CarryResult result{};
  };

  // Where each datagram of the current frame sits (-1: not in this frame).
  struct FramePlan {
    int lrw = -1;
    int frmw = -1;
    int brd = -1;
    int dc_read = -1;
    int dc_position = -1;
    int first_probe = -1;
    int carried = -1;
    std::size_t frame_bytes = 0;
  };

  void take_requests() noexcept;
  FramePlan build_frame(std::uint8_t index, std::uint32_t tag) noexcept;
  void read_reply(const FramePlan& plan, const DatagramList& reply, CycleObservation& seen,
                  bool& working_counters_ok) noexcept;
  void finish_carried(const FramePlan& plan, const DatagramList* reply, bool link_down) noexcept;
  void update_slaves(const CycleObservation& seen) noexcept;
  void reset_statistics() noexcept;
  CarryResult take_carried(std::span<std::uint8_t> data) noexcept;

  Transport& transport_;
  ProcessImageLayout layout_;
  CyclicSettings settings_;
  std::size_t slave_count_ = 0;
  std::array<std::uint16_t, kMaxSlaves> stations_{};
  std::size_t dc_count_ = 0;
  std::uint16_t reference_station_ = 0;
  // DC slaves other than the reference, read in rotation.
  std::array<std::uint16_t, kMaxSlaves> dc_followers_{};
  std::size_t dc_follower_count_ = 0;
  std::size_t dc_rotation_ = 0;
  std::size_t max_carried_bytes_ = 0;

  std::array<std::uint8_t, kMaxFrameBytes> tx_{};
  std::array<std::uint8_t, kMaxFrameBytes> rx_{};
  DatagramList sent_{};
  std::vector<std::uint8_t> outputs_;
  std::vector<std::uint8_t> inputs_;
  std::uint8_t next_index_ = kCyclicIndexFirst;
  std::uint64_t cycle_ = 0;

  BusSupervisor supervisor_;
  bool outputs_held_zero_ = false;
  bool safeop_requested_ = false;

  BusDiagnostics diagnostics_{};
  DurationHistogram round_trips_{};
  TripleBuffer<BusDiagnostics> published_;

  std::atomic<std::uint32_t> requests_{0};
  std::atomic<BusFault> fault_{BusFault::none};
  std::atomic<std::uint64_t> cycles_done_{0};
  std::atomic<std::uint64_t> frames_valid_{0};
  std::atomic<std::uint16_t> last_lrw_{0};
  std::atomic<bool> runner_active_{false};
  CarriedDatagram carried_{};
};

}  // namespace gearshift::ethercat::master
