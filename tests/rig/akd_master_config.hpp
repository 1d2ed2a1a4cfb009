// The master's configuration of two AKDs, written here from
// akd/akd_profile.hpp for the rig's tests only (the device backend has the
// real one): mode 10, the cycle time and the max torque by SDO, the flexible
// haptic mapping, SYNC0.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "ethercat_master/sim_master_bus.hpp"
#include "gearshift/akd/akd_profile.hpp"
#include "gearshift/ethercat/wire.hpp"
#include "gearshift/ethercat_master/master.hpp"

namespace gearshift::rig::test_bus {

namespace ec = gearshift::ethercat;
namespace ecm = gearshift::ethercat::master;

inline std::vector<std::uint8_t> le(std::uint64_t value, std::size_t bytes) {
  std::vector<std::uint8_t> out(bytes);
  ec::store_le(out, value);
  return out;
}

template <std::size_t N>
ecm::Pdo pdo(std::uint16_t index, const std::array<akd::MappedObject, N>& entries) {
  ecm::Pdo out{index, {}};
  for (const akd::MappedObject& entry : entries) {
    out.entries.push_back({entry.index, entry.subindex, entry.bits});
  }
  return out;
}

inline ecm::SlaveConfig akd_master_config(std::int64_t cycle_ns, std::uint16_t max_per_mille) {
  ecm::SlaveConfig config;
  config.identity.vendor_id = akd::kVendorId;
  config.identity.product_code = akd::kProductCode;
  const akd::InterpolationPeriod period = *akd::interpolation_period(cycle_ns);
  // The index first, then the units: every intermediate pair is refused
  // only at SAFEOP, so either order works; this is the usual one.
  config.startup_sdos = {
      {{akd::kModesOfOperation, 0},
       le(static_cast<std::uint8_t>(akd::kCyclicSynchronousTorque), 1)},
      {{akd::kInterpolationTimePeriod, 2}, le(static_cast<std::uint8_t>(period.index), 1)},
      {{akd::kInterpolationTimePeriod, 1}, le(period.units, 1)},
      {{akd::kMaxTorque, 0}, le(max_per_mille, 2)},
  };
  config.pdo.source = ecm::PdoSource::write;
  config.pdo.outputs = {pdo(akd::kRxPdo, akd::kRxPdoEntries)};
  config.pdo.inputs = {pdo(akd::kTxPdoState, akd::kTxPdoStateEntries),
                       pdo(akd::kTxPdoMotion, akd::kTxPdoMotionEntries),
                       pdo(akd::kTxPdoDiagnosis, akd::kTxPdoDiagnosisEntries)};
  config.dc.mode = ecm::DcMode::sync0;
  return config;
}

inline ecm::BusConfig rig_bus_config(std::int64_t cycle_ns = 1'000'000,
                                     std::uint16_t max_per_mille = 3000) {
  ecm::BusConfig config = ecm::sim_bus::SimMasterBus::quick_config(cycle_ns);
  config.slaves = {akd_master_config(cycle_ns, max_per_mille),
                   akd_master_config(cycle_ns, max_per_mille)};
  return config;
}

}  // namespace gearshift::rig::test_bus
