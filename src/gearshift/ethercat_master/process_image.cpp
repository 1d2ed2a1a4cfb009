#include "gearshift/ethercat_master/process_image.hpp"

#include <array>

#include <fmt/format.h>

#include "gearshift/ethercat/frame.hpp"

namespace gearshift::ethercat::master {

namespace {

constexpr std::uint8_t kSiiSmOutputs = 3;  // SII SyncManager type: process data outputs
constexpr std::uint8_t kSiiSmInputs = 4;
constexpr std::size_t kMaxPdosPerSm = 254;  // subindices 1..254 of 0x1C12/0x1C13
constexpr std::size_t kMaxEntriesPerPdo = 254;

std::uint16_t checked_count(SdoClient& sdo, SdoAddress address, std::size_t limit) {
  const auto count = sdo.read<std::uint8_t>(address);
  if (count > limit) {
    throw Error(fmt::format("{}: {} holds {} entries, more than {}",
                            slave_label(sdo.mailbox().slave()), describe(address), count, limit));
  }
  return count;
}

std::vector<PdoEntry> read_mapping(SdoClient& sdo, std::uint16_t pdo) {
  const std::uint16_t count = checked_count(sdo, SdoAddress{pdo, 0}, kMaxEntriesPerPdo);
  std::vector<PdoEntry> entries;
  entries.reserve(count);
  for (std::uint16_t i = 1; i <= count; ++i) {
    entries.push_back(
        PdoEntry::decode(sdo.read<std::uint32_t>(SdoAddress{pdo, static_cast<std::uint8_t>(i)})));
  }
  return entries;
}

std::vector<Pdo> read_assigned(SdoClient& sdo, std::uint16_t assignment) {
  const std::uint16_t count = checked_count(sdo, SdoAddress{assignment, 0}, kMaxPdosPerSm);
  std::vector<Pdo> pdos;
  for (std::uint16_t i = 1; i <= count; ++i) {
    Pdo pdo;
    pdo.index = sdo.read<std::uint16_t>(SdoAddress{assignment, static_cast<std::uint8_t>(i)});
    pdo.entries = read_mapping(sdo, pdo.index);
    pdos.push_back(std::move(pdo));
  }
  return pdos;
}

void write_mappings(SdoClient& sdo, std::vector<Pdo>& pdos) {
  for (Pdo& pdo : pdos) {
    if (pdo.entries.empty()) {
      pdo.entries = read_mapping(sdo, pdo.index);  // a fixed PDO: keep its mapping
      continue;
    }
    if (pdo.entries.size() > kMaxEntriesPerPdo) {
      throw Error(fmt::format("{}: PDO {} has {} entries, more than {}",
                              slave_label(sdo.mailbox().slave()), hex(pdo.index, 4),
                              pdo.entries.size(), kMaxEntriesPerPdo));
    }
    sdo.write<std::uint8_t>(SdoAddress{pdo.index, 0}, 0);
    for (std::size_t i = 0; i < pdo.entries.size(); ++i) {
      sdo.write<std::uint32_t>(SdoAddress{pdo.index, static_cast<std::uint8_t>(i + 1)},
                               pdo.entries[i].encode());
    }
    sdo.write<std::uint8_t>(SdoAddress{pdo.index, 0},
                            static_cast<std::uint8_t>(pdo.entries.size()));
  }
}

void write_assignment(SdoClient& sdo, std::uint16_t assignment, const std::vector<Pdo>& pdos) {
  if (pdos.size() > kMaxPdosPerSm) {
    throw Error(fmt::format("{}: {} PDOs for {}, more than {}", slave_label(sdo.mailbox().slave()),
                            pdos.size(), hex(assignment, 4), kMaxPdosPerSm));
  }
  for (std::size_t i = 0; i < pdos.size(); ++i) {
    sdo.write<std::uint16_t>(SdoAddress{assignment, static_cast<std::uint8_t>(i + 1)},
                             pdos[i].index);
  }
  sdo.write<std::uint8_t>(SdoAddress{assignment, 0}, static_cast<std::uint8_t>(pdos.size()));
}

std::size_t bytes_of(const std::vector<Pdo>& pdos) {
  std::size_t bits = 0;
  for (const Pdo& pdo : pdos) {
    bits += pdo.bits();
  }
  return (bits + 7) / 8;
}

std::optional<EntryLocation> find(const std::vector<Pdo>& pdos, std::uint16_t index,
                                  std::uint8_t subindex) {
  std::size_t bit = 0;
  for (const Pdo& pdo : pdos) {
    for (const PdoEntry& entry : pdo.entries) {
      if (entry.index == index && entry.subindex == subindex && index != 0) {
        return EntryLocation{bit / 8, static_cast<std::uint8_t>(bit % 8), entry.bits};
      }
      bit += entry.bits;
    }
  }
  return std::nullopt;
}

// The SII's SyncManager for process data of `type`, or the one at `position`
// when no entry has a type.
SyncManagerRecord process_sm(const SlavePdoPlan& plan, std::uint8_t type, unsigned position,
                             std::uint8_t default_control, std::size_t bytes) {
  SyncManagerRecord record;
  record.control = default_control;
  record.length = static_cast<std::uint16_t>(bytes);
  record.activate = bytes > 0 ? kSmActivateEnable : 0;
  const std::vector<SiiSyncManager> none;
  const std::vector<SiiSyncManager>& sms = plan.sii != nullptr ? plan.sii->sync_managers : none;
  const SiiSyncManager* found = nullptr;
  for (const SiiSyncManager& sm : sms) {
    if (sm.type == type) {
      found = &sm;
      break;
    }
  }
  if (found == nullptr && position < sms.size() && sms[position].type == 0) {
    found = &sms[position];
  }
  if (found == nullptr) {
    if (bytes == 0) {
      return record;
    }
    throw Error(fmt::format("{}: {} bytes of {} but the SII names no SyncManager for them",
                            slave_label(plan.address), bytes,
                            type == kSiiSmOutputs ? "outputs" : "inputs"));
  }
  record.start = found->start;
  if (found->control != 0) {
    record.control = found->control;
  }
  return record;
}

}  // namespace

PdoAssignment read_pdo_assignment(SdoClient& sdo) {
  PdoAssignment assignment;
  assignment.outputs = read_assigned(sdo, pdo_object::kRxAssignment);
  assignment.inputs = read_assigned(sdo, pdo_object::kTxAssignment);
  return assignment;
}

PdoAssignment write_pdo_assignment(SdoClient& sdo, const PdoConfig& config) {
  PdoAssignment assignment{config.outputs, config.inputs};
  sdo.write<std::uint8_t>(SdoAddress{pdo_object::kRxAssignment, 0}, 0);
  sdo.write<std::uint8_t>(SdoAddress{pdo_object::kTxAssignment, 0}, 0);
  write_mappings(sdo, assignment.outputs);
  write_mappings(sdo, assignment.inputs);
  write_assignment(sdo, pdo_object::kRxAssignment, assignment.outputs);
  write_assignment(sdo, pdo_object::kTxAssignment, assignment.inputs);
  return assignment;
}

PdoAssignment apply_pdo_config(SdoClient& sdo, const PdoConfig& config) {
  switch (config.source) {
    case PdoSource::write:
      return write_pdo_assignment(sdo, config);
    case PdoSource::read_from_slave:
      return read_pdo_assignment(sdo);
    case PdoSource::none:
      break;
  }
  return {};
}

std::optional<EntryLocation> SlaveProcessData::find_output(std::uint16_t index,
                                                           std::uint8_t subindex) const {
  return find(pdos.outputs, index, subindex);
}

std::optional<EntryLocation> SlaveProcessData::find_input(std::uint16_t index,
                                                          std::uint8_t subindex) const {
  return find(pdos.inputs, index, subindex);
}

ProcessImageLayout plan_process_image(std::span<const SlavePdoPlan> plans,
                                      std::uint32_t logical_start) {
  ProcessImageLayout layout;
  layout.logical_start = logical_start;
  layout.slaves.reserve(plans.size());
  std::size_t slaves_with_outputs = 0;
  std::size_t slaves_with_inputs = 0;
  for (const SlavePdoPlan& plan : plans) {
    SlaveProcessData slave;
    slave.address = plan.address;
    slave.pdos = plan.pdos;
    slave.output_bytes = bytes_of(plan.pdos.outputs);
    slave.input_bytes = bytes_of(plan.pdos.inputs);
    slave.output_offset = layout.output_bytes;
    layout.output_bytes += slave.output_bytes;
    slave.sm_outputs =
        process_sm(plan, kSiiSmOutputs, 2, kSmControlBufferedWrite, slave.output_bytes);
    slave.sm_inputs = process_sm(plan, kSiiSmInputs, 3, kSmControlBufferedRead, slave.input_bytes);
    slaves_with_outputs += slave.output_bytes > 0 ? 1 : 0;
    slaves_with_inputs += slave.input_bytes > 0 ? 1 : 0;
    layout.slaves.push_back(std::move(slave));
  }
  for (SlaveProcessData& slave : layout.slaves) {
    slave.input_offset = layout.output_bytes + layout.input_bytes;
    layout.input_bytes += slave.input_bytes;
  }
  if (layout.size_bytes() > kMaxDatagramDataBytes) {
    throw Error(fmt::format("the process image of {} bytes does not fit one LRW (at most {})",
                            layout.size_bytes(), kMaxDatagramDataBytes));
  }
  layout.expected_working_counter =
      static_cast<std::uint16_t>(2 * slaves_with_outputs + slaves_with_inputs);
  return layout;
}

void write_process_data_registers(Link& link, const SlaveProcessData& slave,
                                  std::uint32_t logical_start) {
  std::array<std::uint8_t, std::size_t{2} * kSmBytes> sms{};
  slave.sm_outputs.encode(std::span<std::uint8_t, kSmBytes>(sms.data(), kSmBytes));
  slave.sm_inputs.encode(std::span<std::uint8_t, kSmBytes>(sms.data() + kSmBytes, kSmBytes));
  link.write_bytes(slave.address, sm_register(2), sms);

  const auto byte_mapping = [&](std::size_t offset, std::size_t bytes, std::uint16_t physical,
                                std::uint8_t type) {
    FmmuRecord record;
    record.logical_start = logical_start + static_cast<std::uint32_t>(offset);
    record.length = static_cast<std::uint16_t>(bytes);
    record.physical_start = physical;
    record.type = type;
    record.activate = bytes > 0 ? 1 : 0;
    return record;
  };
  const FmmuRecord outputs =
      byte_mapping(slave.output_offset, slave.output_bytes, slave.sm_outputs.start, kFmmuTypeWrite);
  const FmmuRecord inputs =
      byte_mapping(slave.input_offset, slave.input_bytes, slave.sm_inputs.start, kFmmuTypeRead);
  std::array<std::uint8_t, std::size_t{2} * kFmmuBytes> fmmus{};
  outputs.encode(std::span<std::uint8_t, kFmmuBytes>(fmmus.data(), kFmmuBytes));
  inputs.encode(std::span<std::uint8_t, kFmmuBytes>(fmmus.data() + kFmmuBytes, kFmmuBytes));
  link.write_bytes(slave.address, fmmu_register(0), fmmus);
}

}  // namespace gearshift::ethercat::master
