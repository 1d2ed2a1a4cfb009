#include "gearshift/ethercat_device/akd_slave_config.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "gearshift/akd/akd_profile.hpp"
#include "gearshift/core/input_error.hpp"

namespace gearshift::ethercat_device {

namespace master = ethercat::master;

namespace {

std::int64_t to_ns(double seconds) noexcept { return std::llround(seconds * 1e9); }

// "250 us (4000 Hz)", "1 ms (1000 Hz)".
std::string describe_cycle(std::int64_t cycle_ns) {
  const double rate_hz = 1e9 / static_cast<double>(cycle_ns);
  if (cycle_ns % 1'000'000 == 0) {
    return fmt::format("{} ms ({:g} Hz)", cycle_ns / 1'000'000, rate_hz);
  }
  return fmt::format("{:g} us ({:g} Hz)", static_cast<double>(cycle_ns) / 1e3, rate_hz);
}

bool akd_takes(std::int64_t cycle_ns) noexcept {
  return cycle_ns >= akd::kMinCycleNs && cycle_ns <= akd::kMaxCycleNs &&
         akd::interpolation_period(cycle_ns).has_value();
}

master::Pdo make_pdo(std::uint16_t index, std::span<const akd::MappedObject> objects) {
  master::Pdo pdo;
  pdo.index = index;
  for (const akd::MappedObject& object : objects) {
    pdo.entries.push_back({object.index, object.subindex, object.bits});
  }
  return pdo;
}

template <typename T>
master::StartupSdo startup_sdo(std::uint16_t index, std::uint8_t subindex, T value) {
  master::StartupSdo sdo;
  sdo.address = {index, subindex};
  const auto bits = static_cast<std::make_unsigned_t<T>>(value);
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    sdo.value.push_back(static_cast<std::uint8_t>(bits >> (8 * i)));
  }
  return sdo;
}

}  // namespace

std::vector<double> akd_cycle_times(const std::vector<double>& supported_s) {
  std::vector<double> out;
  for (const double period_s : supported_s) {
    if (std::isfinite(period_s) && akd_takes(to_ns(period_s))) {
      out.push_back(period_s);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

void check_cycle_time(std::int64_t cycle_time_ns, const std::vector<double>& supported_s) {
  const std::vector<double> usable = akd_cycle_times(supported_s);
  const bool listed = std::any_of(usable.begin(), usable.end(), [&](double period_s) {
    return to_ns(period_s) == cycle_time_ns;
  });
  if (listed) {
    return;
  }
  std::string choices;
  for (const double period_s : usable) {
    choices += (choices.empty() ? "" : ", ") + describe_cycle(to_ns(period_s));
  }
  const std::string got =
      cycle_time_ns > 0 ? fmt::format("{:g} Hz ({:g} us)", 1e9 / static_cast<double>(cycle_time_ns),
                                      static_cast<double>(cycle_time_ns) / 1e3)
                        : fmt::format("a cycle time of {} ns", cycle_time_ns);
  throw InputError("--rate",
                   fmt::format("expected a control rate whose cycle time the AKD drives take "
                               "(250 us to 4 ms) and the device preset lists: {}; got {}",
                               choices.empty() ? "none" : choices, got));
}

master::SlaveConfig akd_slave_config(const AkdDriveSettings& settings) {
  const std::optional<akd::InterpolationPeriod> period =
      akd_takes(settings.cycle_time_ns) ? akd::interpolation_period(settings.cycle_time_ns)
                                        : std::nullopt;
  if (!period) {
    throw InputError("--rate", fmt::format("expected a cycle time the AKD drives take (250 us to "
                                           "4 ms, one that 0x60C2 encodes exactly), got {} ns",
                                           settings.cycle_time_ns));
  }
  master::SlaveConfig config;
  config.identity.vendor_id = akd::kVendorId;
  config.identity.product_code = akd::kProductCode;
  // PREOP, before the mapping: the cycle time (AKD EtherCAT manual 4.9:
  // 0x60C2:01 units, :02 power of ten; the power of ten first, as the
  // public AKD drivers write it), the mode, the torque limit.
  config.startup_sdos.push_back(
      startup_sdo<std::int8_t>(akd::kInterpolationTimePeriod, 2, period->index));
  config.startup_sdos.push_back(
      startup_sdo<std::uint8_t>(akd::kInterpolationTimePeriod, 1, period->units));
  config.startup_sdos.push_back(
      startup_sdo<std::int8_t>(akd::kModesOfOperation, 0, akd::kCyclicSynchronousTorque));
  config.startup_sdos.push_back(
      startup_sdo<std::uint16_t>(akd::kMaxTorque, 0, settings.max_torque_per_mille));
  config.pdo.source = master::PdoSource::write;
  config.pdo.outputs.push_back(make_pdo(akd::kRxPdo, akd::kRxPdoEntries));
  config.pdo.inputs.push_back(make_pdo(akd::kTxPdoState, akd::kTxPdoStateEntries));
  config.pdo.inputs.push_back(make_pdo(akd::kTxPdoMotion, akd::kTxPdoMotionEntries));
  config.pdo.inputs.push_back(make_pdo(akd::kTxPdoDiagnosis, akd::kTxPdoDiagnosisEntries));
  // The drive's PLL locks its current loop to SYNC0 (AKD EtherCAT manual
  // 4.10-4.11); without it the AKD does not run its cyclic modes.
  config.dc.mode = master::DcMode::sync0;
  config.dc.assign_activate = 0x0300;
  config.dc.sync0_shift_ns = 0;
  config.sm_watchdog_100us = settings.sm_watchdog_100us;
  return config;
}

const char* drive_name(std::size_t position) noexcept {
  return position == 0 ? "selection drive" : "engagement drive";
}

void check_akd_bus(const std::vector<master::SlaveInfo>& slaves,
                   const std::string& interface_name) {
  if (slaves.size() != kDriveCount) {
    throw master::Error(fmt::format(
        "{}: expected two AKD drives (slave 0 selection, slave 1 engagement), found {} slave{}",
        interface_name, slaves.size(), slaves.size() == 1 ? "" : "s"));
  }
  for (const master::SlaveInfo& slave : slaves) {
    if (slave.sii.vendor_id != akd::kVendorId || slave.sii.product_code != akd::kProductCode) {
      throw master::Error(fmt::format(
          "{} ({}): vendor {} product {} \"{}\", expected a Kollmorgen AKD: vendor {} product {}",
          master::slave_label(slave.address()), drive_name(slave.position),
          master::hex(slave.sii.vendor_id, 8), master::hex(slave.sii.product_code, 8),
          slave.sii.name, master::hex(akd::kVendorId, 8), master::hex(akd::kProductCode, 8)));
    }
  }
}

const char* mode_of_operation_name(std::int8_t mode) noexcept {
  // CiA 402 part 2, object 0x6060.
  switch (mode) {
    case 0:
      return "no mode";
    case 1:
      return "profile position";
    case 2:
      return "velocity";
    case 3:
      return "profile velocity";
    case 4:
      return "profile torque";
    case 6:
      return "homing";
    case 7:
      return "interpolated position";
    case 8:
      return "cyclic synchronous position";
    case 9:
      return "cyclic synchronous velocity";
    case 10:
      return "cyclic synchronous torque";
    default:
      return mode < 0 ? "manufacturer-specific" : "reserved";
  }
}

}  // namespace gearshift::ethercat_device
