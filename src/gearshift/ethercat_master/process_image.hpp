// The process image: every slave's outputs and inputs in one logical address
// range, exchanged with one LRW per cycle. The PDO assignment and mapping of
// each slave are written by SDO in the standard order or read back from it
// (ETG.1000.6 5.6.7; the order of ETG.2000 / the public masters: clear the
// assignments, write each PDO's entries with its count cleared, then the
// assignments); the sizes follow from the mapping entries. SM2 (outputs) and
// SM3 (inputs) take their start addresses and control bytes from the SII's
// SyncManager category and their lengths from the mapping, enabled only when
// the length is above zero; FMMU 0 maps the outputs (logical -> SM2, write)
// and FMMU 1 the inputs (SM3 -> logical, read), byte-aligned (Beckhoff ESC
// datasheet Section I, "FMMU"; Section II, 0x0600 and 0x0800).
//
// Layout: all slaves' outputs first, by position, then all inputs.
// Expected LRW working counter: 2 x (slaves with outputs) + 1 x (slaves with
// inputs) (ETG.1000.4 Table 5: a write counts 2 and a read 1 per slave).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat/sii.hpp"
#include "gearshift/ethercat_master/error.hpp"
#include "gearshift/ethercat_master/link.hpp"
#include "gearshift/ethercat_master/sdo_client.hpp"
#include "gearshift/ethercat_master/slave_config.hpp"

namespace gearshift::ethercat::master {

namespace pdo_object {
constexpr std::uint16_t kRxAssignment = 0x1C12;  // SM2: the RxPDOs (outputs)
constexpr std::uint16_t kTxAssignment = 0x1C13;  // SM3: the TxPDOs (inputs)
}  // namespace pdo_object

// The PDOs a slave uses, each with its entries.
struct PdoAssignment {
  std::vector<Pdo> outputs;
  std::vector<Pdo> inputs;
};

// Reads 0x1C12/0x1C13 and each assigned PDO's mapping.
PdoAssignment read_pdo_assignment(SdoClient& sdo);
// Writes the assignment and mapping in the standard order. A PDO given
// without entries is assigned with the mapping it has (a fixed PDO), which is
// read back.
PdoAssignment write_pdo_assignment(SdoClient& sdo, const PdoConfig& config);
// write_pdo_assignment, read_pdo_assignment or nothing, as the config says.
PdoAssignment apply_pdo_config(SdoClient& sdo, const PdoConfig& config);

// Where an entry sits in a slave's outputs or inputs.
struct EntryLocation {
  std::size_t byte_offset = 0;  // from the start of the slave's outputs (inputs)
  std::uint8_t bit = 0;         // first bit within that byte
  std::uint8_t bits = 0;
};

struct SlaveProcessData {
  SlaveAddress address{};
  PdoAssignment pdos{};
  std::size_t output_offset = 0;  // bytes from the start of the process image
  std::size_t output_bytes = 0;
  std::size_t input_offset = 0;
  std::size_t input_bytes = 0;
  SyncManagerRecord sm_outputs{};  // SM2 as written
  SyncManagerRecord sm_inputs{};   // SM3 as written

  std::optional<EntryLocation> find_output(std::uint16_t index, std::uint8_t subindex) const;
  std::optional<EntryLocation> find_input(std::uint16_t index, std::uint8_t subindex) const;
};

struct ProcessImageLayout {
  std::uint32_t logical_start = 0;
  std::size_t output_bytes = 0;  // all slaves' outputs
  std::size_t input_bytes = 0;
  std::vector<SlaveProcessData> slaves;  // by position
  std::uint16_t expected_working_counter = 0;

  std::size_t size_bytes() const noexcept { return output_bytes + input_bytes; }
};

// One slave's part of the plan.
struct SlavePdoPlan {
  SlaveAddress address{};
  const SiiInfo* sii = nullptr;  // its SyncManager category
  PdoAssignment pdos{};
};

// Lays the slaves out in one image; throws Error for a slave with process
// data but no SyncManager for it in its SII, or an image larger than one
// datagram.
ProcessImageLayout plan_process_image(std::span<const SlavePdoPlan> plans,
                                      std::uint32_t logical_start = 0);

// Writes a slave's SM2 and SM3 (one FPWR of 16 bytes at 0x0810) and FMMU 0
// and 1 (one FPWR of 32 bytes at 0x0600).
void write_process_data_registers(Link& link, const SlaveProcessData& slave,
                                  std::uint32_t logical_start);

}  // namespace gearshift::ethercat::master
