// The device interface: one control cycle reads the joint state and writes
// joint torque commands (ros2_control's read -> update -> write, with the
// update living in control/). Backends plug in behind it; the first one is the
// simulated lever in sim/. All cycle methods are real-time safe: noexcept, no
// allocation, no locks, no I/O.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "gearshift/kinematics/spherical_lever.hpp"

namespace gearshift::device {

inline constexpr std::size_t kAxisCount = 2;
// Axis 0 is joint 1 (selection), axis 1 is joint 2 (engagement).
enum class Axis : std::uint8_t { Selection = 0, Engagement = 1 };

// What one axis of a device can do. Joint-side figures include the transmission.
struct AxisCapabilities {
  std::string name;                   // "selection" / "engagement"
  double transmission_ratio{1.0};     // motor angle / joint angle (cable capstan)
  double rated_motor_torque_nm{0.0};  // continuous, motor shaft
  double peak_motor_torque_nm{0.0};   // short-term, motor shaft (amplifier-limited)
  double encoder_counts_per_motor_rev{0.0};
  double joint_min_rad{0.0};  // mechanical end stops of the device
  double joint_max_rad{0.0};
  // Physical viscous damping and Coulomb friction at the joint, as
  // characterized (thesis 4.2.3): the b and f_c of the passivity bounds
  // (docs/stability.md). Zero when unknown, which is the conservative value.
  double viscous_damping_nm_s_per_rad{0.0};
  double coulomb_friction_nm{0.0};
  // Bandwidth of the drive's closed current (torque) loop, a first-order
  // lag; 0: unknown (taken as ideal).
  double torque_bandwidth_hz{0.0};

  double rated_joint_torque_nm() const noexcept {
    return rated_motor_torque_nm * transmission_ratio;
  }
  double peak_joint_torque_nm() const noexcept { return peak_motor_torque_nm * transmission_ratio; }
  double encoder_counts_per_joint_rev() const noexcept {
    return encoder_counts_per_motor_rev * transmission_ratio;
  }
  // One encoder count expressed as a joint angle.
  double joint_resolution_rad() const noexcept;
};

// Capability description (Force Dimension / CHAI3D style): what the control
// side may assume about the hardware behind the interface.
struct DeviceCapabilities {
  std::string name;
  std::string description;
  kinematics::LeverGeometry geometry{};
  std::array<AxisCapabilities, kAxisCount> axes{};
  std::vector<double> supported_cycle_times_s;  // ascending
  bool has_knob_force_sensor{false};
  // Whole control cycles between writing a command and the drive applying it.
  int command_delay_cycles{0};

  bool supports_cycle_time(double period_s) const noexcept;
};

// Drive status bits, as a CiA 402 status word would report them, reduced to
// what the control side acts on.
struct DriveStatus {
  bool enabled{false};          // power stage on, torque commands are applied
  bool fault{false};            // the drive tripped; it applies zero torque
  bool current_limited{false};  // the last command was clipped by the amplifier
  std::uint16_t fault_code{0};  // backend-specific, 0 = none
  // Still on its way to enabled: a CiA 402 drive takes several cycles from
  // Switch on disabled to Operation enabled, and a fault reset too. The
  // control loop writes zero torque and restarts the soft start meanwhile;
  // it is no fault. A drive that is neither enabled nor enabling while the
  // loop is active left by itself (safe torque off, a drive-side stop).
  bool enabling{false};
  // The drive's position stopped changing while its own velocity says the
  // motor turns: the position feedback froze.
  bool feedback_frozen{false};
};

struct AxisReading {
  std::int32_t raw_counts{0};          // encoder register as the drive reports it (wraps)
  double angle_rad{0.0};               // joint angle, converted and unwrapped
  double motor_torque_actual_nm{0.0};  // drive's torque feedback (motor shaft)
  DriveStatus status{};
};

struct DeviceReading {
  std::uint64_t sequence{0};  // increments on every successful read
  double timestamp_s{0.0};    // device time at which the sample was taken
  std::array<AxisReading, kAxisCount> axes{};
  bool knob_force_valid{false};
  Vec2 knob_force_n{};  // knob load cell, {selection, engagement}, force the operator applies

  kinematics::JointAngles joint_angles() const noexcept {
    return {axes[0].angle_rad, axes[1].angle_rad};
  }
};

struct TorqueCommand {
  std::array<double, kAxisCount> joint_torque_nm{};
};

enum class IoResult : std::uint8_t {
  Ok = 0,
  Timeout,  // no fresh data this cycle
  CommunicationError,
  Rejected,  // the command was refused (non-finite, drive not enabled, ...)
};

const char* to_string(IoResult result) noexcept;

class Device {
 public:
  virtual ~Device() = default;
  Device() = default;
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  virtual const DeviceCapabilities& capabilities() const noexcept = 0;

  // Power stage on/off. Enabling never applies an old command: backends start
  // from zero torque.
  virtual IoResult enable() noexcept = 0;
  virtual IoResult disable() noexcept = 0;

  virtual IoResult read(DeviceReading& out) noexcept = 0;
  virtual IoResult write(const TorqueCommand& command) noexcept = 0;

  // A fieldbus device exchanges one frame per control cycle: what write()
  // staged since the last exchange goes out, the inputs come back for the
  // next read(). The control loop calls it once per tick, before read();
  // its outcome reaches the loop through read(). Backends without a bus
  // (the simulated lever) have nothing to do.
  virtual void exchange() noexcept {}
  // The operator's explicit fault reset, never automatic: drives in fault
  // get their reset request (CiA 402: a rising edge of controlword bit 7).
  // The control loop calls it from reset(), before enable().
  virtual void reset_faults() noexcept {}
  // Not real-time (it may ask the drive over the bus, with a timeout): what
  // the device knows about its current fault, e.g. "engagement drive: AKD
  // fault 501 Bus over voltage (0x603F = 0x3210)"; empty when nothing. Any
  // thread.
  virtual std::string describe_fault() { return {}; }
};

}  // namespace gearshift::device
