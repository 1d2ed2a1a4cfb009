// The simulated AKD's object dictionary refuses what the AKD refuses (an
// RxPDO over 8 bytes, TxPDOs over 32 bytes in all, a mode it does not
// support, a cycle time outside 250 us..4 ms) and takes the haptic mapping
// of akd_profile.hpp, as gearshift's own master sees it over the wire.
#include "gearshift/rig/simulated_akd.hpp"

#include <gtest/gtest.h>

#include "ethercat_master/sim_master_bus.hpp"
#include "gearshift/ethercat/in_process_transport.hpp"
#include "gearshift/ethercat_master/error.hpp"
#include "gearshift/ethercat_master/master.hpp"
#include "gearshift/ethercat_sim/pdo_mapping.hpp"
#include "gearshift/ethercat_sim/slave_chain.hpp"
#include "rig/akd_master_config.hpp"

namespace gearshift::rig::simulated_akd_test {

namespace ec = gearshift::ethercat;
namespace ecm = gearshift::ethercat::master;
namespace ecs = gearshift::ethercat::sim;
using test_bus::rig_bus_config;

// One AKD (or two) alone on the master's bus.
struct AkdBus {
  explicit AkdBus(AkdSettings settings = {}, std::size_t count = 1)
      : chain(configs(settings, count)),
        transport(chain),
        master(transport, "akd0", ecm::sim_bus::quick_settings()) {}

  static std::vector<ecs::SlaveConfig> configs(AkdSettings settings, std::size_t count) {
    std::vector<ecs::SlaveConfig> out;
    for (std::size_t i = 0; i < count; ++i) {
      settings.position = i;
      out.push_back(akd_slave_config(settings));
    }
    return out;
  }

  ecm::SdoClient& preop() {
    master.scan();
    master.bring_up_to(ec::AlState::preop);
    return master.sdo(0);
  }

  ecs::SlaveChain chain;
  ec::InProcessTransport transport;
  ecm::Master master;
};

// The abort code a download gets (0: accepted).
template <typename T>
std::uint32_t abort_of(ecm::SdoClient& sdo, ec::SdoAddress address, T value) {
  try {
    sdo.write<T>(address, value);
    return 0;
  } catch (const ecm::Error& e) {
    return e.sdo_abort_code();
  }
}

std::uint32_t entry(std::uint16_t index, std::uint8_t bits) {
  return ecs::pdo_mapping_entry(index, 0, bits);
}

TEST(SimulatedAkd, ScansWithTheAkdIdentityRevisionTwoTheSiiNameCoeAndDistributedClocks) {
  AkdBus bus;
  const std::vector<ecm::SlaveInfo>& slaves = bus.master.scan();
  ASSERT_EQ(slaves.size(), 1U);
  EXPECT_EQ(slaves[0].sii.vendor_id, 0x0000006AU);
  EXPECT_EQ(slaves[0].sii.product_code, 0x00414B44U);
  EXPECT_EQ(slaves[0].sii.revision, 2U);
  EXPECT_EQ(slaves[0].sii.name, "AKD EtherCAT Drive (CoE)");
  EXPECT_TRUE(slaves[0].has_coe());
  EXPECT_TRUE(slaves[0].esc.distributed_clocks());
  EXPECT_EQ(slaves[0].sii.rx_mailbox.size, 1024);
}

TEST(SimulatedAkd, AnswersTheRatedTorqueEncoderResolutionAndSupportedModesOfItsSettings) {
  AkdSettings settings;
  settings.rated_torque_nm = 1.2;
  settings.peak_torque_nm = 3.9;
  settings.counts_per_motor_rev = 1U << 20;
  AkdBus bus(settings);
  ecm::SdoClient& sdo = bus.preop();
  EXPECT_EQ(sdo.read<std::uint32_t>({akd::kRatedTorque, 0}), 1200U);
  EXPECT_EQ(sdo.read<std::uint16_t>({akd::kMaxTorque, 0}), 3250U);  // 3.9 / 1.2, per mille
  EXPECT_EQ(sdo.read<std::uint32_t>({akd::kPositionEncoderResolution, 1}), 1U << 20);
  EXPECT_EQ(sdo.read<std::uint32_t>({akd::kPositionEncoderResolution, 2}), 1U);
  // Bit n-1 for mode n: 1, 3, 4, 6, 7, 8, 9, 10.
  EXPECT_EQ(sdo.read<std::uint32_t>({akd::kSupportedDriveModes, 0}), 0x03EDU);
  EXPECT_EQ(sdo.read<std::uint16_t>({akd::kFaultList, 1}), 0U);
}

TEST(SimulatedAkd, RefusesAnRxPdoOfMoreThanEightBytesAndTakesOneOfEight) {
  AkdBus bus;
  ecm::SdoClient& sdo = bus.preop();
  sdo.write<std::uint8_t>({0x1C12, 0}, 0);
  sdo.write<std::uint8_t>({0x1600, 0}, 0);
  sdo.write<std::uint32_t>({0x1600, 1}, entry(akd::kControlword, 16));
  sdo.write<std::uint32_t>({0x1600, 2}, entry(0x607A, 32));
  sdo.write<std::uint32_t>({0x1600, 3}, entry(0x60FF, 32));
  EXPECT_EQ(abort_of<std::uint8_t>(sdo, {0x1600, 0}, 3), ec::sdo_abort::kPdoLengthExceeded);
  EXPECT_EQ(abort_of<std::uint8_t>(sdo, {0x1600, 0}, 2), 0U);  // 6 bytes
  sdo.write<std::uint8_t>({0x1600, 0}, 0);
  sdo.write<std::uint32_t>({0x1600, 3}, entry(akd::kTargetTorque, 16));
  EXPECT_EQ(abort_of<std::uint8_t>(sdo, {0x1600, 0}, 3), 0U);  // 8 bytes
}

TEST(SimulatedAkd, RefusesTxPdosOfMoreThanThirtyTwoBytesInAll) {
  AkdBus bus;
  ecm::SdoClient& sdo = bus.preop();
  sdo.write<std::uint8_t>({0x1C13, 0}, 0);
  sdo.write<std::uint8_t>({0x1A00, 0}, 0);
  for (std::uint8_t s = 1; s <= 8; ++s) {  // 8 x 4 bytes: one TxPDO of 32
    sdo.write<std::uint32_t>({0x1A00, s}, entry(akd::kPositionActual, 32));
  }
  EXPECT_EQ(abort_of<std::uint8_t>(sdo, {0x1A00, 0}, 8), 0U);
  sdo.write<std::uint8_t>({0x1A01, 0}, 0);
  sdo.write<std::uint32_t>({0x1A01, 1}, entry(akd::kStatusword, 16));
  sdo.write<std::uint8_t>({0x1A01, 0}, 1);
  sdo.write<std::uint16_t>({0x1C13, 1}, 0x1A00);
  sdo.write<std::uint16_t>({0x1C13, 2}, 0x1A01);
  EXPECT_EQ(abort_of<std::uint8_t>(sdo, {0x1C13, 0}, 2), ec::sdo_abort::kPdoLengthExceeded);
  EXPECT_EQ(abort_of<std::uint8_t>(sdo, {0x1C13, 0}, 1), 0U);
}

TEST(SimulatedAkd, RefusesModesItDoesNotSupportAndTakesCyclicSynchronousTorque) {
  AkdBus bus;
  ecm::SdoClient& sdo = bus.preop();
  EXPECT_EQ(abort_of<std::int8_t>(sdo, {akd::kModesOfOperation, 0}, 5),
            ec::sdo_abort::kValueOutOfRange);
  EXPECT_EQ(abort_of<std::int8_t>(sdo, {akd::kModesOfOperation, 0}, -1),
            ec::sdo_abort::kValueOutOfRange);
  EXPECT_EQ(abort_of<std::int8_t>(sdo, {akd::kModesOfOperation, 0}, 10), 0U);
  EXPECT_EQ(sdo.read<std::int8_t>({akd::kModesOfOperation, 0}), 10);
}

TEST(SimulatedAkd, ADriveWithoutCyclicSynchronousTorqueRefusesModeTenWithAnAbort) {
  AkdSettings settings;
  settings.torque_mode = TorqueModeSupport::refused_by_abort;
  AkdBus bus(settings);
  ecm::SdoClient& sdo = bus.preop();
  EXPECT_EQ(abort_of<std::int8_t>(sdo, {akd::kModesOfOperation, 0}, 10),
            ec::sdo_abort::kValueOutOfRange);
  EXPECT_EQ(abort_of<std::int8_t>(sdo, {akd::kModesOfOperation, 0}, 8), 0U);
  EXPECT_EQ(sdo.read<std::uint32_t>({akd::kSupportedDriveModes, 0}) & (1U << 9), 0U);
}

TEST(SimulatedAkd, RefusesCycleTimeEncodingsNoAkdCycleTimeUses) {
  AkdBus bus;
  ecm::SdoClient& sdo = bus.preop();
  EXPECT_EQ(abort_of<std::uint8_t>(sdo, {akd::kInterpolationTimePeriod, 1}, 0),
            ec::sdo_abort::kValueTooLow);
  EXPECT_EQ(abort_of<std::int8_t>(sdo, {akd::kInterpolationTimePeriod, 2}, -7),
            ec::sdo_abort::kValueOutOfRange);
  EXPECT_EQ(abort_of<std::int8_t>(sdo, {akd::kInterpolationTimePeriod, 2}, -2),
            ec::sdo_abort::kValueOutOfRange);
  EXPECT_EQ(abort_of<std::int8_t>(sdo, {akd::kInterpolationTimePeriod, 2}, -5), 0U);
}

// Brings one AKD to SAFEOP with 0x60C2 written as (units, index); the AL
// status code of the refusal, 0 when SAFEOP is reached.
std::uint16_t safeop_refusal(std::uint8_t units, std::int8_t index) {
  AkdBus bus;
  ecm::BusConfig config = rig_bus_config();
  config.slaves.resize(1);
  config.slaves[0].startup_sdos[1].value = {static_cast<std::uint8_t>(index)};
  config.slaves[0].startup_sdos[2].value = {units};
  bus.master.scan();
  bus.master.configure(config);
  try {
    bus.master.bring_up_to(ec::AlState::safeop);
  } catch (const ecm::Error& e) {
    return e.al_status_code();
  }
  return 0;
}

TEST(SimulatedAkd, TakesOnlyCycleTimesFrom250MicrosecondsTo4MillisecondsAtSafeop) {
  EXPECT_EQ(safeop_refusal(25, -5), 0);                         // 250 us
  EXPECT_EQ(safeop_refusal(4, -3), 0);                          // 4 ms
  EXPECT_EQ(safeop_refusal(8, -3), kAlInvalidSyncCycleTime);    // 8 ms
  EXPECT_EQ(safeop_refusal(20, -5), kAlInvalidSyncCycleTime);   // 200 us
  EXPECT_EQ(safeop_refusal(1, -4), kAlInvalidSyncCycleTime);    // 100 us
  EXPECT_EQ(safeop_refusal(255, -6), kAlInvalidSyncCycleTime);  // 255 us: not 62.5 us steps
}

TEST(SimulatedAkd, TakesTheHapticMappingToOpWithFourBytesOutAndNineteenIn) {
  AkdBus bus({}, 2);
  bus.master.scan();
  bus.master.configure(rig_bus_config(250'000));
  EXPECT_EQ(bus.master.bring_up_to(ec::AlState::op).reached, ec::AlState::op);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(bus.master.cyclic().slave_outputs(i).size(), 4U);
    EXPECT_EQ(bus.master.cyclic().slave_inputs(i).size(), 19U);
    EXPECT_EQ(bus.chain.slave(i).state(), ec::AlState::op);
    EXPECT_EQ(dynamic_cast<AkdDrive&>(bus.chain.slave(i).application()).cycle_time_ns(), 250'000);
  }
  const ecm::CycleResult result = bus.master.cyclic().run_cycle(ec::monotonic_now_ns());
  EXPECT_TRUE(result.working_counters_ok);
}

}  // namespace gearshift::rig::simulated_akd_test
