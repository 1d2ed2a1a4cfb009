// What the master asks of one Kollmorgen AKD driving a lever axis in cyclic
// synchronous torque (akd/akd_profile.hpp has the numbers): its identity,
// the startup SDOs written in PREOP (the cycle time 0x60C2, the mode 0x6060
// = 10, the torque limit 0x6072), the flexible PDO mapping written by SDO
// (the AKD's fixed RxPDOs carry no target torque), SYNC0 at the cycle and
// the SM watchdog. Also the check of a scanned bus: exactly two AKDs, slave
// 0 the selection axis, slave 1 the engagement axis. Not real-time.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "gearshift/ethercat_master/master.hpp"
#include "gearshift/ethercat_master/slave_config.hpp"

namespace gearshift::ethercat_device {

// The drives by position: slave 0 moves the selection axis, slave 1 the
// engagement axis (device::Axis order).
inline constexpr std::size_t kDriveCount = 2;

struct AkdDriveSettings {
  std::int64_t cycle_time_ns{1'000'000};
  // 0x6072, per mille of the drive's rated torque (0x6076).
  std::uint16_t max_torque_per_mille{1000};
  // The SM watchdog (0x0420) in units of 100 us: three cycles to 100 ms
  // (Master::configure refuses anything else).
  std::uint16_t sm_watchdog_100us{500};
};

// The cycle times an AKD takes for its torque interface (250 us to 4 ms,
// AKD EtherCAT manual 4.9) that 0x60C2 encodes exactly. Throws InputError
// ("--rate") naming the rate and listing the cycle times `supported_s`
// offers when `cycle_time_ns` is not one of them (or not one the AKD takes).
void check_cycle_time(std::int64_t cycle_time_ns, const std::vector<double>& supported_s);

// The supported cycle times of a preset the AKD can run: those within
// 250 us..4 ms that 0x60C2 encodes exactly, ascending.
std::vector<double> akd_cycle_times(const std::vector<double>& supported_s);

// The master's configuration of one AKD (throws InputError for a cycle time
// the AKD does not take).
ethercat::master::SlaveConfig akd_slave_config(const AkdDriveSettings& settings);

// "selection drive", "engagement drive" (slave 0, 1).
const char* drive_name(std::size_t position) noexcept;

// Throws ethercat::master::Error with one line unless the scanned bus is
// exactly two AKDs: "ecm0: expected two AKD drives (slave 0 selection,
// slave 1 engagement), found 3 slaves", or for the first slave that is no
// AKD "slave 1 (0x1002) (engagement drive): vendor 0xE0000001 product
// 0x00000001 "gearshift simulated slave", expected a Kollmorgen AKD: vendor
// 0x0000006A product 0x00414B44".
void check_akd_bus(const std::vector<ethercat::master::SlaveInfo>& slaves,
                   const std::string& interface_name);

// The CiA 402 name of a mode of operation (0x6060/0x6061): "cyclic
// synchronous torque" for 10, "manufacturer-specific" below 0, "reserved"
// for the values the standard leaves open.
const char* mode_of_operation_name(std::int8_t mode) noexcept;

}  // namespace gearshift::ethercat_device
