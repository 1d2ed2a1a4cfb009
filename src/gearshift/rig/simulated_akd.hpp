// A simulated Kollmorgen AKD servo drive on EtherCAT (CoE, CiA 402): a
// simulated slave (ethercat_sim) with the AKD's identity, mailboxes and
// object dictionary, and a drive application running the CiA 402 state
// machine (cia402::DriveStateMachine) from the controlword and the mode of
// operation. The motor behind it belongs to whoever owns the drive (the
// simulated rig): between frames it latches the motor's feedback into the
// drive and takes the torque the power stage applies.
//
// Objects (sources as in akd/akd_profile.hpp):
//   0x1000 device type (CiA 402 servo drive), 0x1008 name, 0x1018 identity,
//   0x1C00 SM types, 0x1C32/0x1C33 SM parameters,
//   0x1600-0x1603 RxPDO and 0x1A00-0x1A03 TxPDO mappings (8 entries each,
//   writable in PREOP), 0x1C12/0x1C13 assignments (4 PDOs each),
//   0x603F error code, 0x6040 controlword, 0x6041 statusword, 0x6060/0x6061
//   mode of operation and its display (i8), 0x6064 position actual,
//   0x606C velocity actual, 0x6071 target torque, 0x6072 max torque (the
//   drive clamps 0x6071 to it), 0x6076 rated torque (mN*m), 0x6077 torque
//   actual, 0x607A target position and 0x60FF target velocity (mapped by the
//   default PDOs; the drive model does not run those modes), 0x608F encoder
//   resolution, 0x60C2 interpolation time period, 0x60FD digital inputs,
//   0x6502 supported drive modes, 0x2001:01 the AKD fault number (0: none).
// What it refuses, as the AKD does [AKD-ECAT 4.5, 4.9; Kollmorgen KDN
// "mapping"]:
//   - an RxPDO mapping of more than 8 bytes, TxPDOs of more than 32 bytes in
//     all: SDO abort 0x06040042 (PDO length exceeded);
//   - a mode of operation it does not support: SDO abort 0x06090030 (value
//     range exceeded), or, written by PDO or with TorqueModeSupport::
//     not_displayed, a mode 0x6061 never shows;
//   - 0x60C2: units 0 or an index outside -6..-3 (abort 0x06090030), and at
//     PREOP -> SAFEOP a period outside 250 us..4 ms or not a multiple of the
//     AKD's 62.5 us time base (FBUS.SAMPLEPERIOD): AL status code 0x0035.
// Everything the application and the rig call per frame is real-time safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "gearshift/akd/akd_profile.hpp"
#include "gearshift/cia402/drive_state_machine.hpp"
#include "gearshift/ethercat_sim/object_dictionary.hpp"
#include "gearshift/ethercat_sim/simulated_slave.hpp"
#include "gearshift/ethercat_sim/slave_application.hpp"

namespace gearshift::rig {

// How the drive answers a request for cyclic synchronous torque (mode 10):
// AKD firmware without CST (the 2017 manual lists no mode 10) refuses it.
enum class TorqueModeSupport : std::uint8_t {
  supported,
  refused_by_abort,  // an SDO write of 10 to 0x6060 aborts; 0x6502 lacks it
  not_displayed,     // the write is taken, but 0x6061 never shows 10
};

struct AkdSettings {
  std::size_t position{0};  // in the chain: serial number, clock offset and drift
  double rated_torque_nm{1.2};
  // The power stage's peak torque: 0x6072's default and upper bound.
  double peak_torque_nm{3.9};
  std::uint32_t counts_per_motor_rev{1U << 20};
  TorqueModeSupport torque_mode{TorqueModeSupport::supported};
  cia402::DriveBehaviour behaviour{};
};

// Limits of the AKD [AKD-ECAT 4.5; Kollmorgen KDN "mapping"]: four flexible
// PDOs per direction, an RxPDO at most 8 bytes, the TxPDOs 32 bytes in all.
inline constexpr std::size_t kAkdFlexiblePdos = 4;
inline constexpr std::size_t kAkdMaxRxPdoBytes = 8;
inline constexpr std::size_t kAkdMaxTxPdoBytes = 32;
// FBUS.SAMPLEPERIOD counts in 62.5 us [AKD-ECAT 4.9].
inline constexpr std::int64_t kAkdTimeBaseNs = 62'500;
// AL status code "DC invalid sync cycle time" (ETG.1000.6, AL status codes).
inline constexpr std::uint16_t kAlInvalidSyncCycleTime = 0x0035;

// The slave configuration of a simulated AKD (identity per akd_profile.hpp,
// revision 2, the SII name "AKD EtherCAT Drive (CoE)", 1024-byte mailboxes
// at 0x1800 and 0x1C00, distributed clocks, the default PDO mapping in the
// SII's SyncManager lengths), with its dictionary and an AkdDrive.
ethercat::sim::SlaveConfig akd_slave_config(const AkdSettings& settings);

// What the motor shows the drive, latched by the rig before each frame.
struct MotorFeedback {
  std::int32_t position_counts{0};   // 0x6064
  std::int32_t velocity_units{0};    // 0x606C, 0.001 rpm
  std::int16_t torque_per_mille{0};  // 0x6077
};

class AkdDrive final : public ethercat::sim::SlaveApplication {
 public:
  explicit AkdDrive(const AkdSettings& settings);

  // ethercat::sim::SlaveApplication
  void bind(ethercat::sim::ObjectDictionary& dictionary) override;
  void reset() noexcept override;
  void cycle(const ethercat::sim::CycleContext& context) noexcept override;
  std::uint32_t check_sdo_write(ethercat::SdoAddress address, std::span<const std::uint8_t> data,
                                ethercat::AlState state) noexcept override;
  std::uint16_t check_state_change(ethercat::AlState from, ethercat::AlState to) noexcept override;

  // ----- The motor's side, between frames (real-time safe).
  // Into 0x6064 (unless the position is frozen), 0x606C, 0x6077.
  void latch_feedback(const MotorFeedback& feedback) noexcept;
  // The motor torque the power stage applies: the target torque (0x6071
  // clamped to 0x6072, per mille of rated torque) in Operation enabled with
  // mode 10 displayed, else zero.
  double commanded_motor_torque_nm() const noexcept { return commanded_torque_nm_; }
  // The period written to 0x60C2, taken when the drive entered SAFEOP; 0
  // before.
  std::int64_t cycle_time_ns() const noexcept { return cycle_time_ns_; }

  // ----- Faults (real-time safe).
  // AKD fault `fault_number` (e.g. 501): 0x603F = akd::error_code_for_fault,
  // 0x2001:01 = the number, Fault reaction active, then Fault. The cause
  // stands until clear_fault_cause(); after it a reset edge is taken.
  void raise_fault(std::uint16_t fault_number) noexcept;
  void clear_fault_cause() noexcept;
  // Safe torque off: the drive leaves Operation enabled without a fault and
  // cannot be enabled while it lasts.
  void set_safe_torque_off(bool active) noexcept;
  // 0x6064 keeps its value; 0x606C still shows the motor's velocity.
  void freeze_position(bool frozen) noexcept { position_frozen_ = frozen; }

  const cia402::DriveStateMachine& state_machine() const noexcept { return machine_; }
  cia402::State state() const noexcept { return machine_.state(); }
  std::uint16_t fault_number() const noexcept { return fault_number_; }
  const AkdSettings& settings() const noexcept { return settings_; }
  const akd::Scaling& scaling() const noexcept { return scaling_; }

 private:
  std::uint32_t check_rx_mapping_length(ethercat::SdoAddress address,
                                        std::span<const std::uint8_t> data) const noexcept;
  std::uint32_t check_tx_total(ethercat::SdoAddress address,
                               std::span<const std::uint8_t> data) const noexcept;
  void update_commanded_torque() noexcept;

  AkdSettings settings_;
  akd::Scaling scaling_{};
  cia402::DriveStateMachine machine_;
  ethercat::sim::ObjectDictionary* dictionary_{nullptr};
  ethercat::sim::ObjectEntry* controlword_{nullptr};
  ethercat::sim::ObjectEntry* statusword_{nullptr};
  ethercat::sim::ObjectEntry* mode_{nullptr};
  ethercat::sim::ObjectEntry* mode_display_{nullptr};
  ethercat::sim::ObjectEntry* error_code_{nullptr};
  ethercat::sim::ObjectEntry* fault_list_{nullptr};
  ethercat::sim::ObjectEntry* target_torque_{nullptr};
  ethercat::sim::ObjectEntry* max_torque_{nullptr};
  ethercat::sim::ObjectEntry* position_{nullptr};
  ethercat::sim::ObjectEntry* velocity_{nullptr};
  ethercat::sim::ObjectEntry* torque_actual_{nullptr};
  ethercat::sim::ObjectEntry* period_units_{nullptr};
  ethercat::sim::ObjectEntry* period_index_{nullptr};
  std::int64_t cycle_time_ns_{0};
  double commanded_torque_nm_{0.0};
  bool outputs_applied_{false};
  std::uint16_t fault_number_{0};
  bool fault_cause_{false};
  bool position_frozen_{false};
};

}  // namespace gearshift::rig
