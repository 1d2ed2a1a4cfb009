#include "gearshift/ethercat_device/akd_process_data.hpp"

#include <fmt/format.h>

#include "gearshift/akd/akd_profile.hpp"
#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat_device {

namespace master = ethercat::master;

namespace {

std::size_t locate(const master::SlaveProcessData& slave, std::uint16_t index, std::uint8_t bits,
                   bool output) {
  const std::optional<master::EntryLocation> at =
      output ? slave.find_output(index, 0) : slave.find_input(index, 0);
  const std::size_t bytes = output ? slave.output_bytes : slave.input_bytes;
  if (!at || at->bit != 0 || at->bits != bits || at->byte_offset + bits / 8 > bytes) {
    throw master::Error(fmt::format(
        "{}: object {}:00 is not mapped as a byte-aligned {}-bit entry of the {} (the AKD "
        "mapping the device writes)",
        master::slave_label(slave.address), master::hex(index, 4), bits,
        output ? "outputs" : "inputs"));
  }
  return at->byte_offset;
}

}  // namespace

AkdPdoLocations locate_akd_objects(const master::SlaveProcessData& slave) {
  AkdPdoLocations at;
  at.controlword = locate(slave, akd::kControlword, 16, true);
  at.target_torque = locate(slave, akd::kTargetTorque, 16, true);
  at.statusword = locate(slave, akd::kStatusword, 16, false);
  at.position = locate(slave, akd::kPositionActual, 32, false);
  at.torque_actual = locate(slave, akd::kTorqueActual, 16, false);
  at.velocity = locate(slave, akd::kVelocityActual, 32, false);
  at.error_code = locate(slave, akd::kErrorCode, 16, false);
  at.mode_display = locate(slave, akd::kModesDisplay, 8, false);
  return at;
}

AkdInputs decode_akd_inputs(std::span<const std::uint8_t> inputs,
                            const AkdPdoLocations& at) noexcept {
  const std::uint8_t* p = inputs.data();
  AkdInputs out;
  out.statusword = ethercat::load_le16(p + at.statusword);
  out.position_counts = static_cast<std::int32_t>(ethercat::load_le32(p + at.position));
  out.torque_actual_per_mille =
      static_cast<std::int16_t>(ethercat::load_le16(p + at.torque_actual));
  out.velocity_units = static_cast<std::int32_t>(ethercat::load_le32(p + at.velocity));
  out.error_code = ethercat::load_le16(p + at.error_code);
  out.mode_display = static_cast<std::int8_t>(p[at.mode_display]);
  return out;
}

void encode_akd_outputs(std::span<std::uint8_t> outputs, const AkdPdoLocations& at,
                        std::uint16_t controlword, std::int16_t target_torque_per_mille) noexcept {
  std::uint8_t* p = outputs.data();
  ethercat::store_le16(p + at.controlword, controlword);
  ethercat::store_le16(p + at.target_torque, static_cast<std::uint16_t>(target_torque_per_mille));
}

}  // namespace gearshift::ethercat_device
