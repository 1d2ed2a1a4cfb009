// One AKD's share of the process image as the haptic loop maps it
// (akd::kRxPdoEntries, kTxPdo*Entries): where each object sits, found once
// from the mapping the master wrote, and the per-cycle encoding of the
// outputs and decoding of the inputs (little-endian, ETG.1000.4). The
// per-cycle functions are real-time safe: noexcept, no allocation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "gearshift/ethercat_master/process_image.hpp"

namespace gearshift::ethercat_device {

// Byte offsets of the objects within the slave's outputs and inputs.
struct AkdPdoLocations {
  std::size_t controlword{0};    // 0x6040, outputs
  std::size_t target_torque{0};  // 0x6071, outputs
  std::size_t statusword{0};     // 0x6041, inputs from here on
  std::size_t position{0};       // 0x6064
  std::size_t torque_actual{0};  // 0x6077
  std::size_t velocity{0};       // 0x606C
  std::size_t error_code{0};     // 0x603F
  std::size_t mode_display{0};   // 0x6061
};

// Throws ethercat::master::Error naming the slave and the object when the
// mapping lacks one of them or holds it unaligned or at another size.
AkdPdoLocations locate_akd_objects(const ethercat::master::SlaveProcessData& slave);

struct AkdInputs {
  std::uint16_t statusword{0};
  std::int32_t position_counts{0};
  std::int16_t torque_actual_per_mille{0};
  std::int32_t velocity_units{0};
  std::uint16_t error_code{0};
  std::int8_t mode_display{0};
};

// `inputs` / `outputs` are the slave's spans of the image
// (CyclicExchange::slave_inputs / slave_outputs).
AkdInputs decode_akd_inputs(std::span<const std::uint8_t> inputs,
                            const AkdPdoLocations& at) noexcept;
void encode_akd_outputs(std::span<std::uint8_t> outputs, const AkdPdoLocations& at,
                        std::uint16_t controlword, std::int16_t target_torque_per_mille) noexcept;

}  // namespace gearshift::ethercat_device
