// The simulated rig: the machine a gearshift master drives over EtherCAT
// when there is no hardware. Two simulated AKDs in a line (position 0 the
// selection axis, 1 the engagement axis) whose motors are the axes of one
// sim::SimulatedLever, with the simulated operator's hand on the knob. The
// control side sees only EtherCAT frames, as with the real rig.
//
// Timing (the drives are locked to the master's SYNC0, so the rig counts
// the master's cycles instead of reading a clock; it stays deterministic on
// a loaded machine): each process-data frame (one with a logical datagram
// while the drives exchange process data) is one control period, the one
// the master wrote to 0x60C2. When such a frame arrives, as a drive does at
// SYNC0, the plant first advances by one period under the torques the
// drives took from the previous frame, and the drives latch the motors'
// position, velocity and torque into their inputs; then the frame passes
// the drives, which report their state and take the new controlword, mode
// and target torque. The bus thus adds one cycle to the command delay, so
// the plant runs with the preset's command_delay_cycles minus one (at least
// 0): what the control side sees in all is the preset's delay.
//
// Units: motor torque per axis = the drive's target torque (per mille of
// the rated torque, clamped to 0x6072); the lever's joint torque = motor
// torque x transmission ratio; position actual = the lever's raw encoder
// counts (counts per motor revolution and the count at the lever's centre
// from the preset); velocity actual = joint velocity x ratio in 0.001 rpm;
// torque actual = the lever's motor torque in per mille.
//
// The hand: until the plan starts it holds the knob where the plan begins.
// The plan, and the rig's clock that times the faults, start at the first
// frame in which both drives are in Operation enabled; after the plan the
// hand holds its last target until the rig is stopped.
//
// process_frame and advance are real-time safe (no allocation, no locks,
// bounded), called by one thread at a time (the one that serves the wire,
// or an in-process transport's sender); arm_fault() may be called from any
// thread meanwhile; everything else is for set-up and for reading the
// outcome once the rig no longer serves.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "gearshift/cia402/drive_state_machine.hpp"
#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat_sim/served_slaves.hpp"
#include "gearshift/ethercat_sim/slave_chain.hpp"
#include "gearshift/rig/rig_fault.hpp"
#include "gearshift/rig/simulated_akd.hpp"
#include "gearshift/sim/lever_model.hpp"
#include "gearshift/sim/maneuver.hpp"
#include "gearshift/sim/simulated_lever.hpp"
#include "gearshift/sim/simulated_operator.hpp"

namespace gearshift::rig {

inline constexpr std::size_t kRigAxes = 2;
// Faults arm_fault() takes over the rig's life.
inline constexpr std::size_t kMaxArmedFaults = 8;

struct RigSetup {
  sim::LeverModel model;  // the device preset as loaded (its delay: what the control side sees)
  sim::GripPreset grip;
  sim::ManeuverPlan plan;
  // The operator's internal model of the gearbox (may be null: none); it
  // must outlive the rig.
  sim::ForceExpectation* expectation{nullptr};
  sim::Pacing pacing{};
  std::uint64_t seed{1};  // the plant's sensor noise
  std::vector<RigFault> faults;
  // Per axis: a drive that refuses mode 10, drives slower to switch.
  std::array<TorqueModeSupport, kRigAxes> torque_mode{TorqueModeSupport::supported,
                                                      TorqueModeSupport::supported};
  std::array<cia402::DriveBehaviour, kRigAxes> behaviour{};
};

// A fault as it happened, on the rig's clock (periods since the plan began).
struct FaultRecord {
  RigFault fault;
  std::optional<std::uint64_t> struck_period;
  std::optional<std::uint64_t> ended_period;
};

struct RigCounters {
  std::uint64_t frames{0};            // given to process_frame
  std::uint64_t answered{0};          // came back to the master
  std::uint64_t dropped_by_fault{0};  // drop-frames
  std::uint64_t periods{0};           // process-data frames: periods of physics
  // The periods done when the plan started (none: not yet).
  std::optional<std::uint64_t> plan_start_period;
};

class SimulatedRig final : public ethercat::sim::ServedSlaves {
 public:
  explicit SimulatedRig(RigSetup setup);
  SimulatedRig(const SimulatedRig&) = delete;
  SimulatedRig& operator=(const SimulatedRig&) = delete;
  ~SimulatedRig() override;

  // ethercat::sim::ServedSlaves
  bool process_frame(std::span<std::uint8_t> frame, std::int64_t now_ns) noexcept override;
  void advance(std::int64_t now_ns) noexcept override;

  // A fault armed while the rig serves, from any thread (a test's, a
  // dashboard's), beside the ones of the set-up: its start_s counts from the
  // rig's clock when the next process-data frame takes it (from the plan's
  // start when it has not started yet), then it runs as a set-up fault does
  // and is listed in faults(). False when kMaxArmedFaults were armed
  // already. Thread-safe with process_frame; allocates on the calling
  // thread only.
  bool arm_fault(const RigFault& fault);

  ethercat::sim::SlaveChain& chain() noexcept { return *chain_; }
  AkdDrive& drive(std::size_t axis) noexcept { return *drives_[axis]; }
  const AkdDrive& drive(std::size_t axis) const noexcept { return *drives_[axis]; }
  sim::SimulatedLever& plant() noexcept { return *plant_; }
  const sim::SimulatedLever& plant() const noexcept { return *plant_; }
  const sim::SimulatedOperator& hand() const noexcept;
  const RigCounters& counters() const noexcept { return counters_; }
  const std::vector<FaultRecord>& faults() const noexcept { return faults_; }
  // The period the drives run at (0x60C2 of the selection drive, else the
  // engagement drive's), 0 before they reach SAFEOP.
  std::int64_t period_ns() const noexcept;
  // Seconds on the rig's clock: since the plan started (0 before).
  double rig_time_s() const noexcept;
  // The motor torque each axis received in the last period.
  double applied_motor_torque_nm(std::size_t axis) const noexcept {
    return applied_motor_torque_nm_[axis];
  }
  ethercat::AlState drive_al_state(std::size_t axis) const noexcept;

 private:
  class Hand;
  // An armed fault, handed from the arming thread to process_frame.
  struct ArmedFault {
    RigFault fault;
    std::atomic<bool> posted{false};  // the fault is written: process_frame may take it
    bool taken{false};                // process_frame's
  };
  void take_armed_faults() noexcept;
  bool is_process_data_frame(std::span<std::uint8_t> frame) const noexcept;
  void update_faults() noexcept;
  void run_period() noexcept;

  sim::LeverModel model_;
  std::unique_ptr<ethercat::sim::SlaveChain> chain_;
  std::array<ethercat::sim::SimulatedSlave*, kRigAxes> slaves_{};
  std::array<AkdDrive*, kRigAxes> drives_{};
  std::unique_ptr<Hand> hand_;
  std::unique_ptr<sim::SimulatedLever> plant_;
  std::vector<FaultRecord> faults_;  // room for the armed ones reserved
  std::array<ArmedFault, kMaxArmedFaults> armed_{};
  std::atomic<std::size_t> armed_count_{0};  // slots claimed by arm_fault()
  device::DeviceReading reading_{};
  std::array<double, kRigAxes> applied_motor_torque_nm_{};
  // The fault conditions applied last, per axis.
  std::array<bool, kRigAxes> drive_fault_{};
  std::array<bool, kRigAxes> safe_torque_off_{};
  std::array<bool, kRigAxes> position_frozen_{};
  bool dropping_frames_{false};
  RigCounters counters_{};
};

// The AKD settings of one axis of a device preset: rated and peak motor
// torque, encoder counts per motor revolution.
AkdSettings akd_settings_for(const sim::LeverModel& model, std::size_t axis);

}  // namespace gearshift::rig
