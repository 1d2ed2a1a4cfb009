// The lever on the bus: two Kollmorgen AKD drives in CiA 402 cyclic
// synchronous torque (slave 0 the selection axis, slave 1 the engagement
// axis) behind device::Device, with a device preset (sim::LeverModel) for
// what the bus does not tell: the geometry, the transmission, the joint
// limits, the encoder count at the lever's centre and the capabilities.
//
// Opening it (open_ethercat_device) scans the bus, checks that it holds
// exactly the two AKDs, configures them (0x60C2 cycle time, 0x6060 = 10,
// 0x6072 torque limit, the flexible PDO mapping, SYNC0 at the cycle, the SM
// watchdog; akd_slave_config.hpp), brings the bus to OP, reads the drives'
// rated torque (0x6076) and encoder resolution (0x608F) and confirms the
// mode (0x6061 = 10). Every failure is one line.
//
// The cycle, one frame per control tick (docs/ethercat.md, "The device
// backend"): exchange() sends each drive's controlword (its cia402::Axis)
// and target torque (what write() staged, in per mille of the drive's rated
// torque, clamped to the limit, and zero unless the axis allows torque),
// takes the inputs back and steps the axes; read() reports them.
// exchange(), read() and write() are real-time safe (noexcept, no
// allocation, no lock; exchange() waits for the frame no longer than the
// cycle's receive window).
//
// Threads. While no control thread ticks (after opening, and after the
// session) the device runs the process data itself at the rate, on a
// keep-alive thread, with zero torque and the drives held disabled, so that
// neither the AKD's setpoint supervision (fault F706) nor the SM watchdog
// trips. start_control() hands the cycles to the control thread: the
// keep-alive runs until the control thread's first exchange() takes over
// (the two never run a cycle at once, and no cycle is skipped but the one
// of the takeover at worst); stop_control() hands them back. Until then the
// control thread's exchange() runs no cycle and read() answers Timeout.
// SDOs from any other thread (describe_fault(), recover()) ride in the
// cycles of whichever thread runs them. With keep_alive off (tests,
// benchmarks) nothing runs by itself: the thread that calls exchange() is
// the only one that may use the device, until start_control().
#pragma once

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "gearshift/akd/akd_profile.hpp"
#include "gearshift/cia402/axis.hpp"
#include "gearshift/core/triple_buffer.hpp"
#include "gearshift/device/device.hpp"
#include "gearshift/ethercat/transport.hpp"
#include "gearshift/ethercat_device/akd_process_data.hpp"
#include "gearshift/ethercat_device/device_status.hpp"
#include "gearshift/ethercat_device/feedback_freeze.hpp"
#include "gearshift/ethercat_master/master.hpp"
#include "gearshift/realtime/realtime_thread.hpp"
#include "gearshift/sim/lever_model.hpp"

namespace gearshift::ethercat_device {

struct EthercatDeviceSettings {
  // The control rate: the bus cycle, 0x60C2 and SYNC0. One of the preset's
  // cycle times within the AKD's 250 us to 4 ms.
  double rate_hz{1000.0};
  // 0x6072 = the preset's peak motor torque x this, in per mille of rated
  // torque: (0, 1]. A first enable on a new rig uses a fraction
  // (docs/hardware.md).
  double torque_limit_fraction{1.0};
  // The SM watchdog of both drives. Assumption: 50 ms, half the ESC's
  // default: the control loop's 10 ms communication timeout and the
  // drive's setpoint supervision act first; this is what stops the drives
  // when the master's host stops altogether, and it must stay clear of the
  // several-millisecond stalls a host without PREEMPT_RT shows.
  double sm_watchdog_s{0.050};
  // The AKD's CiA 402 sequencing, in time (converted to cycles at the rate).
  double enable_timeout_s{1.0};  // from the enable request to torque allowed
  // Switched on without the mode displayed this long: ModeNotConfirmed.
  double mode_confirm_timeout_s{0.2};
  // The fault reset bit is held this long (and at least 4 cycles): the
  // drive's slow loop can miss a shorter pulse.
  double fault_reset_hold_s{0.002};
  double fault_reset_timeout_s{0.5};
  // shutdown(): how long to wait for the drives to reach Switch on disabled.
  double shutdown_timeout_s{0.5};
  FeedbackFreezeSettings freeze{};
  // The keep-alive thread (real-time when the process may: SCHED_FIFO 80
  // and locked memory by default). Off: no thread (see above).
  bool keep_alive{true};
  realtime::RealtimeSettings keep_alive_realtime{};
  // The master: timeouts, the bus supervision, distributed clocks.
  ethercat::master::MasterSettings master{};
  ethercat::master::SupervisionSettings supervision{};
  ethercat::master::DcSettings dc{};
  std::int64_t receive_window_ns{0};  // 0: 3/4 of the cycle
};

struct ShutdownReport {
  bool drives_disabled{false};  // both reached Switch on disabled within the wait
  ethercat::AlState bus_state{ethercat::AlState::none};
  std::vector<std::string> problems;  // one line each
};

class EthercatDevice;
std::unique_ptr<EthercatDevice> open_ethercat_device(ethercat::Transport& transport,
                                                     const std::string& interface_name,
                                                     const sim::LeverModel& preset,
                                                     const EthercatDeviceSettings& settings);
std::unique_ptr<EthercatDevice> open_ethercat_device(const std::string& interface_name,
                                                     const sim::LeverModel& preset,
                                                     const EthercatDeviceSettings& settings);

class EthercatDevice final : public device::Device {
  struct Passkey {};
  friend std::unique_ptr<EthercatDevice> open_ethercat_device(ethercat::Transport&,
                                                              const std::string&,
                                                              const sim::LeverModel&,
                                                              const EthercatDeviceSettings&);
  friend std::unique_ptr<EthercatDevice> open_ethercat_device(const std::string&,
                                                              const sim::LeverModel&,
                                                              const EthercatDeviceSettings&);

 public:
  // Use open_ethercat_device().
  EthercatDevice(Passkey, std::unique_ptr<ethercat::Transport> owned,
                 ethercat::Transport& transport, std::string interface_name,
                 const sim::LeverModel& preset, const EthercatDeviceSettings& settings);
  // shutdown(), errors swallowed.
  ~EthercatDevice() override;

  // device::Device
  const device::DeviceCapabilities& capabilities() const noexcept override { return capabilities_; }
  // Asks both axes to enable (Switch on disabled -> ... -> Operation
  // enabled, one confirmed step per cycle); torque only once both are there
  // and the mode is confirmed. CommunicationError while a bus fault is
  // latched. Stages zero torque.
  device::IoResult enable() noexcept override;
  // Both drives to Switch on disabled (disable voltage); zero torque.
  device::IoResult disable() noexcept override;
  device::IoResult read(device::DeviceReading& out) noexcept override;
  device::IoResult write(const device::TorqueCommand& command) noexcept override;
  void exchange() noexcept override;
  // The fault reset edge on the axes whose drive is in Fault (only those).
  void reset_faults() noexcept override;
  // "engagement drive: AKD fault 501 Bus over voltage (0x603F = 0x3210,
  // voltage)", the bus fault, or the axis condition; empty when none. Reads
  // 0x2001:1 of a faulted drive by SDO (bounded by the mailbox timeouts).
  std::string describe_fault() override;

  // The hand-over of the cycles to the control thread and back (any thread
  // but the one that ticks; stop_control() after its last tick, or while it
  // still ticks: its later exchanges run no cycle). stop_control() also asks
  // the drives to disable and stages zero torque.
  void start_control();
  void stop_control();

  // The newest status, from any thread.
  EthercatDeviceStatus status() const;
  // What the keep-alive thread got of its real-time settings (empty before
  // it started, or without one).
  realtime::RealtimeReport keep_alive_realtime() const;

  // After a bus fault: ethercat::master::Master::recover() (throws
  // ethercat::master::Error when the bus cannot be recovered). The drives
  // come back disabled or in fault; the control loop's reset enables them.
  void recover();

  // Zero torque, both drives to Switch on disabled (waiting at most
  // shutdown_timeout_s), then the bus to PREOP. Idempotent; never throws.
  ShutdownReport shutdown();

  // Lines the bring-up had to say: the drive's rated torque or resolution
  // differing from the preset's.
  const std::vector<std::string>& warnings() const noexcept { return warnings_; }
  const ethercat::master::BringUpReport& bring_up() const noexcept { return bring_up_; }
  // The drive's scaling as read at bring-up, and the 0x6072 limit applied.
  const akd::Scaling& scaling(std::size_t drive) const noexcept { return drives_[drive].scaling; }
  std::uint16_t torque_limit_per_mille(std::size_t drive) const noexcept {
    return drives_[drive].limit_per_mille;
  }
  double period_s() const noexcept { return period_s_; }
  const std::string& interface_name() const noexcept { return interface_name_; }
  // The master, for tests and tools (its non-cyclic calls only while no
  // other thread uses the device).
  ethercat::master::Master& bus() noexcept { return master_; }

 private:
  struct Drive {
    cia402::Axis axis{};
    AkdPdoLocations at{};
    akd::Scaling scaling{};
    double ratio{1.0};
    std::int64_t zero_count{0};  // the count at joint angle 0 (the preset's)
    double joint_rad_per_count{0.0};
    double counts_per_rad{0.0};                // motor
    std::uint16_t written_limit_per_mille{0};  // 0x6072 as written
    std::uint16_t limit_per_mille{0};          // what the master clamps to
    double peak_limit_nm{0.0};                 // preset peak x fraction, motor shaft
    FeedbackFreezeDetector freeze{};
    // Cycle state.
    AkdInputs inputs{};
    bool have_position{false};
    std::int32_t last_raw{0};
    std::int64_t unwrapped{0};
    bool enable_requested{false};
    bool clamped{false};
    std::int16_t target_per_mille{0};
    std::atomic<double> staged_joint_torque_nm{0.0};
  };
  struct Outcome {
    device::DeviceReading reading{};
    device::IoResult result{device::IoResult::Timeout};
  };

  // Who runs the cycles, in one word changed only by compare-and-swap.
  static constexpr std::uint8_t kOwnerMask = 0x3;
  static constexpr std::uint8_t kManual = 0;      // whoever calls exchange()
  static constexpr std::uint8_t kKeepAlive = 1;   // the keep-alive thread
  static constexpr std::uint8_t kControl = 2;     // the control thread's exchange()
  static constexpr std::uint8_t kClosed = 3;      // after shutdown: nobody
  static constexpr std::uint8_t kBusy = 0x4;      // a cycle is running
  static constexpr std::uint8_t kHandover = 0x8;  // the control thread may take over

  // The bring-up (open_ethercat_device calls it).
  void open();
  void cycle(bool keep_alive) noexcept;
  void apply_requests(bool keep_alive) noexcept;
  void decode(Drive& drive, std::size_t position) noexcept;
  void publish_status(bool control_thread) noexcept;
  void keep_alive_main() noexcept;
  void post_command(bool enable) noexcept;
  void stage_zero() noexcept;
  void wake_keep_alive();
  // Takes the cycles back from the control thread (keep-alive, or manual).
  void take_back_cycles();
  void read_drive_figures();

  EthercatDeviceSettings settings_;
  std::string interface_name_;
  std::string preset_name_;
  std::unique_ptr<ethercat::Transport> owned_transport_;
  ethercat::master::Master master_;
  sim::LeverModel preset_;
  device::DeviceCapabilities capabilities_;
  double period_s_{0.001};
  std::int64_t cycle_ns_{1'000'000};
  ethercat::master::CyclicExchange* exchange_{nullptr};
  std::array<Drive, kDriveCount> drives_{};

  // Cycle state (whichever thread runs the cycle).
  device::DeviceReading reading_{};
  std::uint64_t sequence_{0};
  std::uint32_t applied_command_{0};
  std::uint32_t applied_resets_{0};
  TripleBuffer<Outcome> outcomes_;
  // Written by the cycle; read by status() under status_mutex_.
  mutable TripleBuffer<EthercatDeviceStatus> statuses_;
  EthercatDeviceStatus status_scratch_{};

  // The control thread's side.
  Outcome read_cache_{};
  bool exchange_skipped_{false};

  std::atomic<std::uint8_t> owner_{kManual};
  std::atomic<bool> ready_{false};              // the scaling is read: the cycle converts
  std::atomic<std::uint64_t> ready_cycles_{0};  // cycles run since
  // Requests: command_ = (sequence << 1) | enable; reset_requests_ counts.
  std::atomic<std::uint32_t> command_{0};
  std::atomic<std::uint32_t> reset_requests_{0};

  // The keep-alive thread.
  std::thread keep_alive_;
  mutable std::mutex park_mutex_;
  realtime::RealtimeReport keep_alive_report_{};  // under park_mutex_
  std::condition_variable park_;
  bool stop_keep_alive_{false};  // under park_mutex_
  std::atomic<bool> stopping_{false};

  // The master's non-cyclic calls (SDOs, recovery, shutdown) from any thread.
  std::mutex bus_mutex_;
  mutable std::mutex status_mutex_;
  mutable EthercatDeviceStatus status_cache_{};

  bool opened_{false};
  bool shut_down_{false};
  ShutdownReport shutdown_report_{};
  std::vector<std::string> warnings_;
  ethercat::master::BringUpReport bring_up_{};
};

// Opens the device on `transport` (an InProcessTransport in tests, a
// RawSocketTransport the caller owns); `interface_name` names the bus in
// messages and in the capabilities ("ethercat:ecm0"). Throws InputError for
// settings out of range (a rate the AKD or the preset does not take, a torque
// limit fraction outside (0, 1]) and ethercat::master::Error for the bus
// (wrong slaves, a refused configuration or mode), each one line.
std::unique_ptr<EthercatDevice> open_ethercat_device(ethercat::Transport& transport,
                                                     const std::string& interface_name,
                                                     const sim::LeverModel& preset,
                                                     const EthercatDeviceSettings& settings = {});
// The same on a raw socket on the network interface (ethercat::TransportError
// when it cannot be opened: no such interface, no CAP_NET_RAW).
std::unique_ptr<EthercatDevice> open_ethercat_device(const std::string& interface_name,
                                                     const sim::LeverModel& preset,
                                                     const EthercatDeviceSettings& settings = {});

}  // namespace gearshift::ethercat_device
