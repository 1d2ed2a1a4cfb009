#include "gearshift/rig/simulated_akd.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "gearshift/ethercat/wire.hpp"
#include "gearshift/ethercat_sim/dictionary_builders.hpp"
#include "gearshift/ethercat_sim/pdo_mapping.hpp"

namespace gearshift::rig {
namespace {

namespace ec = gearshift::ethercat;
namespace ecs = gearshift::ethercat::sim;
namespace access = ecs::object_access;
using ecs::DataType;
using ecs::integer_entry;

constexpr std::uint8_t kMappingEntries = 8;
// 0x1000 (CiA 402 part 2): device profile 402 (0x0192) in the low word,
// additional information 0x0002 (servo drive).
constexpr std::uint32_t kDeviceTypeServoDrive = 0x0002'0192;
// Assumption: a serial number per position, so that the two drives differ.
constexpr std::uint32_t kFirstSerial = 10'000;
// The modes of operation the AKD accepts among CiA 402's (profile position
// 1, profile velocity 3, profile torque 4, homing 6, interpolated position
// 7, cyclic synchronous position 8, velocity 9, torque 10) [Kollmorgen
// webhelp, AKD CANopen "Object 6060h"]; its manufacturer modes -3..-1 are
// not modelled and refused.
constexpr std::uint16_t kAkdModes =
    (1U << 1) | (1U << 3) | (1U << 4) | (1U << 6) | (1U << 7) | (1U << 8) | (1U << 9) | (1U << 10);
constexpr std::uint16_t kTorqueModeBit = 1U << akd::kCyclicSynchronousTorque;
// 0x60C2 encodings of the AKD's cycle times (250 us..4 ms) need an index of
// -6..-3 and at least one unit.
constexpr std::int8_t kMinPeriodIndex = -6;
constexpr std::int8_t kMaxPeriodIndex = -3;

std::uint16_t supported_modes(const AkdSettings& settings) noexcept {
  return settings.torque_mode == TorqueModeSupport::supported
             ? kAkdModes
             : static_cast<std::uint16_t>(kAkdModes & ~kTorqueModeBit);
}

std::uint64_t mapping(std::uint16_t index, std::uint8_t bits) {
  return ecs::pdo_mapping_entry(index, 0, bits);
}

std::uint64_t signed_bits(std::int64_t value) { return static_cast<std::uint64_t>(value); }

std::uint16_t per_mille_of(double torque_nm, double rated_torque_nm) {
  return static_cast<std::uint16_t>(
      std::clamp(std::lround(torque_nm / rated_torque_nm * 1000.0), 0L, 32'767L));
}

void build_akd_dictionary(ecs::ObjectDictionary& d, const ecs::SlaveConfig& config,
                          const AkdSettings& settings) {
  d.add_variable(0x1000, "device type",
                 integer_entry(0, "device type", DataType::unsigned32, kDeviceTypeServoDrive));
  const std::string name = akd::kDeviceName;
  d.add_variable(0x1008, "device name",
                 {0, "device name", DataType::visible_string, access::kReadOnly,
                  std::vector<std::uint8_t>(name.begin(), name.end())});
  ecs::add_identity_object(d, config.identity);
  ecs::add_sync_manager_types(d);
  ecs::add_sync_manager_parameters(d, static_cast<std::uint32_t>(akd::kMinCycleNs));

  // The flexible PDOs with default contents (assumption: controlword plus
  // mode, position or velocity, as the AKD's SII lists them; the exact
  // defaults were not available). The master maps what it needs over them.
  const std::vector<std::vector<std::uint64_t>> rx_defaults = {
      {mapping(akd::kControlword, 16), mapping(akd::kModesOfOperation, 8)},
      {mapping(akd::kControlword, 16), mapping(0x607A, 32)},
      {mapping(akd::kControlword, 16), mapping(0x60FF, 32)},
      {}};
  const std::vector<std::vector<std::uint64_t>> tx_defaults = {
      {mapping(akd::kStatusword, 16), mapping(akd::kModesDisplay, 8)},
      {mapping(akd::kStatusword, 16), mapping(akd::kPositionActual, 32)},
      {mapping(akd::kStatusword, 16), mapping(akd::kVelocityActual, 32)},
      {}};
  for (std::size_t i = 0; i < kAkdFlexiblePdos; ++i) {
    ecs::add_pdo_array(d, static_cast<std::uint16_t>(ecs::kRxPdoMappingFirst + i),
                       "RxPDO mapping " + std::to_string(i + 1), DataType::unsigned32,
                       kMappingEntries, rx_defaults[i]);
    ecs::add_pdo_array(d, static_cast<std::uint16_t>(ecs::kTxPdoMappingFirst + i),
                       "TxPDO mapping " + std::to_string(i + 1), DataType::unsigned32,
                       kMappingEntries, tx_defaults[i]);
  }
  ecs::add_pdo_array(d, ecs::kRxPdoAssignment, "RxPDO assign", DataType::unsigned16,
                     kAkdFlexiblePdos, {ecs::kRxPdoMappingFirst});
  ecs::add_pdo_array(d, ecs::kTxPdoAssignment, "TxPDO assign", DataType::unsigned16,
                     kAkdFlexiblePdos, {ecs::kTxPdoMappingFirst});

  const auto variable = [&d](std::uint16_t index, const char* label, DataType type,
                             std::uint64_t value, std::uint8_t rights, bool mappable) {
    d.add_variable(index, label, integer_entry(0, label, type, value, rights, mappable));
  };
  variable(akd::kErrorCode, "error code", DataType::unsigned16, 0, access::kReadOnly, true);
  variable(akd::kControlword, "controlword", DataType::unsigned16, 0, access::kReadWrite, true);
  variable(akd::kStatusword, "statusword", DataType::unsigned16, 0, access::kReadOnly, true);
  variable(akd::kModesOfOperation, "modes of operation", DataType::integer8, 0, access::kReadWrite,
           true);
  variable(akd::kModesDisplay, "modes of operation display", DataType::integer8, 0,
           access::kReadOnly, true);
  variable(akd::kPositionActual, "position actual value", DataType::integer32, 0, access::kReadOnly,
           true);
  variable(akd::kVelocityActual, "velocity actual value", DataType::integer32, 0, access::kReadOnly,
           true);
  variable(akd::kTargetTorque, "target torque", DataType::integer16, 0, access::kReadWrite, true);
  variable(akd::kMaxTorque, "max torque", DataType::unsigned16,
           per_mille_of(settings.peak_torque_nm, settings.rated_torque_nm), access::kReadWrite,
           true);
  variable(akd::kRatedTorque, "motor rated torque", DataType::unsigned32,
           static_cast<std::uint64_t>(std::lround(settings.rated_torque_nm * 1000.0)),
           access::kReadOnly, false);
  variable(akd::kTorqueActual, "torque actual value", DataType::integer16, 0, access::kReadOnly,
           true);
  variable(0x607A, "target position", DataType::integer32, 0, access::kReadWrite, true);
  variable(0x60FF, "target velocity", DataType::integer32, 0, access::kReadWrite, true);
  variable(akd::kDigitalInputs, "digital inputs", DataType::unsigned32, 0, access::kReadOnly, true);
  variable(akd::kSupportedDriveModes, "supported drive modes", DataType::unsigned32,
           supported_modes(settings) >> 1U, access::kReadOnly, false);
  d.add_record(
      akd::kPositionEncoderResolution, "position encoder resolution",
      {integer_entry(1, "encoder increments", DataType::unsigned32, settings.counts_per_motor_rev),
       integer_entry(2, "motor revolutions", DataType::unsigned32, 1)});
  const akd::InterpolationPeriod one_ms = *akd::interpolation_period(1'000'000);
  d.add_record(akd::kInterpolationTimePeriod, "interpolation time period",
               {integer_entry(1, "interpolation time units", DataType::unsigned8, one_ms.units,
                              access::kReadWritePreop),
                integer_entry(2, "interpolation time index", DataType::integer8,
                              signed_bits(one_ms.index), access::kReadWritePreop)});
  // Assumption: UNSIGNED16, as akd_profile.hpp decides.
  d.add_record(
      akd::kFaultList, "fault list",
      {integer_entry(1, "active fault", DataType::unsigned16, 0, access::kReadOnly, true)});
}

std::int64_t signed_value(const ecs::ObjectEntry& entry) noexcept {
  const std::uint64_t raw = entry.as_unsigned();
  switch (entry.size) {
    case 1:
      return static_cast<std::int8_t>(raw);
    case 2:
      return static_cast<std::int16_t>(raw);
    case 4:
      return static_cast<std::int32_t>(raw);
    default:
      return static_cast<std::int64_t>(raw);
  }
}

// Bits mapped by `count` entries of the mapping object `index`.
std::size_t mapped_bits(const ecs::ObjectDictionary& d, std::uint16_t index,
                        std::uint8_t count) noexcept {
  const ecs::Object* object = d.find(index);
  if (object == nullptr) {
    return 0;
  }
  std::size_t bits = 0;
  for (std::uint8_t s = 1; s <= count; ++s) {
    if (const ecs::ObjectEntry* e = object->entry(s)) {
      bits += e->as_unsigned() & 0xFFU;
    }
  }
  return bits;
}

bool is_flexible_rx_pdo(std::uint16_t index) noexcept {
  return index >= ecs::kRxPdoMappingFirst && index < ecs::kRxPdoMappingFirst + kAkdFlexiblePdos;
}

bool is_flexible_tx_pdo(std::uint16_t index) noexcept {
  return index >= ecs::kTxPdoMappingFirst && index < ecs::kTxPdoMappingFirst + kAkdFlexiblePdos;
}

}  // namespace

ecs::SlaveConfig akd_slave_config(const AkdSettings& settings) {
  ecs::SlaveConfig config;
  config.identity.vendor_id = akd::kVendorId;
  config.identity.product_code = akd::kProductCode;
  config.identity.revision = 2;  // what a real AKD's SII reports [AKD-ECAT]
  config.identity.serial = kFirstSerial + static_cast<std::uint32_t>(settings.position);
  config.identity.name = akd::kDeviceName;
  // 1024-byte mailboxes at 0x1800 and 0x1C00 [AKD-ECAT]; every SDO fits
  // without segmentation.
  config.mailbox.rx_offset = 0x1800;
  config.mailbox.rx_size = 1024;
  config.mailbox.tx_offset = 0x1C00;
  config.mailbox.tx_size = 1024;
  // Assumption: the process-data SyncManagers where the generic slave has
  // them (0x1100 outputs, 0x1180 inputs), clear of the mailboxes.
  config.max_pdo_bytes = kAkdMaxTxPdoBytes;
  // Assumption: the drives powered up a few ms apart, quartz clocks a few
  // ppm off (each drive differently), as for the generic slaves.
  config.esc.clock_offset_ns = 2'000'000 + static_cast<std::int64_t>(settings.position) * 4'100'000;
  config.esc.drift_ppm = settings.position % 2 == 0 ? 12.0 : -17.0;
  config.build_dictionary = [settings](ecs::ObjectDictionary& d, const ecs::SlaveConfig& c) {
    build_akd_dictionary(d, c, settings);
  };
  config.make_application = [settings] { return std::make_unique<AkdDrive>(settings); };
  return config;
}

AkdDrive::AkdDrive(const AkdSettings& settings)
    : settings_(settings),
      scaling_{settings.rated_torque_nm, static_cast<double>(settings.counts_per_motor_rev),
               akd::Scaling{}.velocity_rpm_per_unit},
      machine_([&settings] {
        cia402::DriveBehaviour behaviour = settings.behaviour;
        behaviour.supported_modes =
            static_cast<std::uint16_t>(behaviour.supported_modes & supported_modes(settings));
        return behaviour;
      }()) {}

void AkdDrive::bind(ecs::ObjectDictionary& dictionary) {
  dictionary_ = &dictionary;
  controlword_ = dictionary.find(akd::kControlword, 0);
  statusword_ = dictionary.find(akd::kStatusword, 0);
  mode_ = dictionary.find(akd::kModesOfOperation, 0);
  mode_display_ = dictionary.find(akd::kModesDisplay, 0);
  error_code_ = dictionary.find(akd::kErrorCode, 0);
  fault_list_ = dictionary.find(akd::kFaultList, 1);
  target_torque_ = dictionary.find(akd::kTargetTorque, 0);
  max_torque_ = dictionary.find(akd::kMaxTorque, 0);
  position_ = dictionary.find(akd::kPositionActual, 0);
  velocity_ = dictionary.find(akd::kVelocityActual, 0);
  torque_actual_ = dictionary.find(akd::kTorqueActual, 0);
  period_units_ = dictionary.find(akd::kInterpolationTimePeriod, 1);
  period_index_ = dictionary.find(akd::kInterpolationTimePeriod, 2);
}

void AkdDrive::reset() noexcept {
  machine_.power_on();
  cycle_time_ns_ = 0;
  commanded_torque_nm_ = 0.0;
  outputs_applied_ = false;
  fault_number_ = 0;
  fault_cause_ = false;
  if (statusword_ != nullptr) {
    statusword_->set_unsigned(machine_.statusword());
  }
}

void AkdDrive::update_commanded_torque() noexcept {
  commanded_torque_nm_ = 0.0;
  if (!outputs_applied_ || !machine_.torque_applied() ||
      machine_.mode_display() != akd::kCyclicSynchronousTorque || target_torque_ == nullptr ||
      max_torque_ == nullptr) {
    return;
  }
  const auto limit = static_cast<std::int64_t>(max_torque_->as_unsigned());
  const std::int64_t per_mille = std::clamp(signed_value(*target_torque_), -limit, limit);
  commanded_torque_nm_ = akd::torque_nm(static_cast<std::int16_t>(per_mille), scaling_);
}

void AkdDrive::cycle(const ecs::CycleContext& context) noexcept {
  if (controlword_ == nullptr || statusword_ == nullptr || mode_ == nullptr ||
      mode_display_ == nullptr) {
    return;
  }
  outputs_applied_ = context.outputs_applied;
  machine_.step(static_cast<std::uint16_t>(controlword_->as_unsigned()),
                static_cast<std::int8_t>(signed_value(*mode_)));
  const bool in_fault = machine_.state() == cia402::State::Fault ||
                        machine_.state() == cia402::State::FaultReactionActive;
  if (!in_fault && !fault_cause_) {
    fault_number_ = 0;  // the fault was reset
  }
  statusword_->set_unsigned(machine_.statusword());
  mode_display_->set_unsigned(signed_bits(machine_.mode_display()));
  if (error_code_ != nullptr) {
    error_code_->set_unsigned(machine_.error_code());
  }
  if (fault_list_ != nullptr) {
    fault_list_->set_unsigned(fault_number_);
  }
  update_commanded_torque();
}

void AkdDrive::latch_feedback(const MotorFeedback& feedback) noexcept {
  if (position_ != nullptr && !position_frozen_) {
    position_->set_unsigned(static_cast<std::uint32_t>(feedback.position_counts));
  }
  if (velocity_ != nullptr) {
    velocity_->set_unsigned(static_cast<std::uint32_t>(feedback.velocity_units));
  }
  if (torque_actual_ != nullptr) {
    torque_actual_->set_unsigned(static_cast<std::uint16_t>(feedback.torque_per_mille));
  }
}

void AkdDrive::raise_fault(std::uint16_t fault_number) noexcept {
  fault_number_ = fault_number;
  fault_cause_ = true;
  machine_.raise_fault(akd::error_code_for_fault(fault_number));
  update_commanded_torque();
}

void AkdDrive::clear_fault_cause() noexcept {
  fault_cause_ = false;
  machine_.clear_fault_condition();
}

void AkdDrive::set_safe_torque_off(bool active) noexcept {
  machine_.set_safe_torque_off(active);
  update_commanded_torque();
}

std::uint32_t AkdDrive::check_rx_mapping_length(ec::SdoAddress address,
                                                std::span<const std::uint8_t> data) const noexcept {
  if (!is_flexible_rx_pdo(address.index) || address.subindex != 0 || data.size() != 1) {
    return 0;
  }
  return mapped_bits(*dictionary_, address.index, data[0]) > kAkdMaxRxPdoBytes * 8
             ? ec::sdo_abort::kPdoLengthExceeded
             : 0;
}

std::uint32_t AkdDrive::check_tx_total(ec::SdoAddress address,
                                       std::span<const std::uint8_t> data) const noexcept {
  const ecs::Object* assignment = dictionary_->find(ecs::kTxPdoAssignment);
  if (assignment == nullptr || address.subindex != 0 || data.size() != 1) {
    return 0;
  }
  // The TxPDOs assigned once this write is stored: the assignment's new
  // count, or a mapping's new count among the assigned ones.
  const bool assigning = address.index == ecs::kTxPdoAssignment;
  if (!assigning && !is_flexible_tx_pdo(address.index)) {
    return 0;
  }
  const std::uint8_t assigned = assigning ? data[0] : assignment->count();
  std::size_t bits = 0;
  for (std::uint8_t s = 1; s <= assigned; ++s) {
    const ecs::ObjectEntry* e = assignment->entry(s);
    if (e == nullptr) {
      continue;
    }
    const auto pdo = static_cast<std::uint16_t>(e->as_unsigned());
    const ecs::Object* object = dictionary_->find(pdo);
    if (object == nullptr) {
      continue;
    }
    bits += mapped_bits(*dictionary_, pdo,
                        !assigning && pdo == address.index ? data[0] : object->count());
  }
  return bits > kAkdMaxTxPdoBytes * 8 ? ec::sdo_abort::kPdoLengthExceeded : 0;
}

std::uint32_t AkdDrive::check_sdo_write(ec::SdoAddress address, std::span<const std::uint8_t> data,
                                        ec::AlState /*state*/) noexcept {
  if (dictionary_ == nullptr) {
    return 0;
  }
  if (address.index == akd::kModesOfOperation && data.size() == 1) {
    const auto mode = static_cast<std::int8_t>(data[0]);
    const bool known = mode >= 1 && mode <= 15 && (kAkdModes & (1U << mode)) != 0;
    const bool refused = !known || (mode == akd::kCyclicSynchronousTorque &&
                                    settings_.torque_mode == TorqueModeSupport::refused_by_abort);
    return refused ? ec::sdo_abort::kValueOutOfRange : 0;
  }
  if (address.index == akd::kInterpolationTimePeriod && data.size() == 1) {
    if (address.subindex == 1 && data[0] == 0) {
      return ec::sdo_abort::kValueTooLow;
    }
    const auto index = static_cast<std::int8_t>(data[0]);
    if (address.subindex == 2 && (index < kMinPeriodIndex || index > kMaxPeriodIndex)) {
      return ec::sdo_abort::kValueOutOfRange;
    }
    return 0;
  }
  if (const std::uint32_t refused = check_rx_mapping_length(address, data); refused != 0) {
    return refused;
  }
  return check_tx_total(address, data);
}

std::uint16_t AkdDrive::check_state_change(ec::AlState from, ec::AlState to) noexcept {
  if (from != ec::AlState::preop || to != ec::AlState::safeop || period_units_ == nullptr ||
      period_index_ == nullptr) {
    return 0;
  }
  // The drive locks its PLL to the cycle written to 0x60C2 when the
  // process data start [AKD-ECAT 4.9-4.11].
  const akd::InterpolationPeriod period{static_cast<std::uint8_t>(period_units_->as_unsigned()),
                                        static_cast<std::int8_t>(signed_value(*period_index_))};
  const std::optional<std::int64_t> ns = akd::cycle_ns(period);
  if (!ns || *ns % kAkdTimeBaseNs != 0) {
    return kAlInvalidSyncCycleTime;
  }
  cycle_time_ns_ = *ns;
  return 0;
}

}  // namespace gearshift::rig
