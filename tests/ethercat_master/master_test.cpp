#include "gearshift/ethercat_master/master.hpp"

#include <algorithm>

#include <gtest/gtest.h>

#include "ethercat_master/sim_master_bus.hpp"
#include "ethercat_master/thrown_by.hpp"
#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat::master::master_test {

using sim_bus::SimMasterBus;
using testing_support::thrown_by;

TEST(Master, ScanFindsThreeSimulatedSlavesWithTheirIdentityFromTheSii) {
  SimMasterBus bus(3);
  const std::vector<SlaveInfo>& slaves = bus.master.scan();
  ASSERT_EQ(slaves.size(), 3U);
  for (std::uint16_t i = 0; i < 3; ++i) {
    const SlaveInfo& slave = slaves[i];
    EXPECT_EQ(slave.position, i);
    EXPECT_EQ(slave.station_address, 0x1001 + i);
    EXPECT_EQ(slave.sii.vendor_id, 0xE0000001U);
    EXPECT_EQ(slave.sii.product_code, 1U);
    EXPECT_EQ(slave.sii.revision, 1U);
    EXPECT_EQ(slave.sii.serial, 1000U + i);
    EXPECT_EQ(slave.sii.name, "gearshift simulated slave");
    EXPECT_TRUE(slave.has_coe());
    EXPECT_TRUE(slave.esc.distributed_clocks());
    EXPECT_EQ(slave.al.state, AlState::init);
    EXPECT_EQ(bus.chain.slave(i).esc().station_address(), 0x1001 + i);
  }
}

TEST(Master, ScanOfOneSlave) {
  SimMasterBus bus(1);
  ASSERT_EQ(bus.master.scan().size(), 1U);
  EXPECT_EQ(bus.master.slaves()[0].sii.serial, 1000U);
}

TEST(Master, BringsTwoSlavesFromInitToOpReportingEveryStepWithTheStates) {
  SimMasterBus bus(2);
  bus.master.scan();
  bus.master.configure(SimMasterBus::quick_config());
  const BringUpReport report = bus.master.bring_up_to(AlState::op);
  EXPECT_EQ(report.reached, AlState::op);
  std::vector<std::string> names;
  for (const BringUpStep& step : report.steps) {
    names.push_back(step.name);
    EXPECT_GE(step.duration_ns, 0);
  }
  const std::vector<std::string> expected{
      "DC delays and offsets", "mailbox SyncManagers",
      "INIT -> PREOP",         "startup SDOs",
      "PDO mapping",           "process data SyncManagers and FMMUs",
      "DC drift compensation", "DC SYNC0",
      "PREOP -> SAFEOP",       "valid process data",
      "SAFEOP -> OP"};
  EXPECT_EQ(names, expected);
  EXPECT_EQ(report.steps.back().detail, "slave 0 (0x1001) OP, slave 1 (0x1002) OP");
  EXPECT_EQ(report.steps[2].detail, "slave 0 (0x1001) PREOP, slave 1 (0x1002) PREOP");
  EXPECT_EQ(bus.chain.slave(0).state(), AlState::op);
  EXPECT_EQ(bus.chain.slave(1).state(), AlState::op);
  for (const AlStatus& status : bus.master.read_states()) {
    EXPECT_EQ(describe(status), "OP");
  }
}

TEST(Master, ProcessDataFlowsBothWaysWithTheExpectedWorkingCounter) {
  SimMasterBus bus(2);
  bus.bring_up();
  CyclicExchange& exchange = bus.master.cyclic();
  const SlaveProcessData& slave1 = exchange.layout().slaves[1];
  const auto output_word = slave1.find_output(0x7000, 1);
  const auto input_word = slave1.find_input(0x6000, 1);
  const auto counter = slave1.find_input(0x6000, 2);
  ASSERT_TRUE(output_word && input_word && counter);
  store_le16(exchange.slave_outputs(1).data() + output_word->byte_offset, 0xBEEF);
  bus.cycles(3);
  EXPECT_EQ(load_le16(exchange.slave_inputs(1).data() + input_word->byte_offset), 0xBEEF);
  EXPECT_EQ(load_le16(exchange.slave_inputs(0).data() + input_word->byte_offset), 0);
  const std::uint32_t before = load_le32(exchange.slave_inputs(1).data() + counter->byte_offset);
  const CycleResult result = bus.cycles(5);
  EXPECT_TRUE(result.working_counters_ok);
  EXPECT_EQ(exchange.diagnostics().lrw_working_counter, 6);
  EXPECT_GT(load_le32(exchange.slave_inputs(1).data() + counter->byte_offset), before);
  EXPECT_EQ(exchange.diagnostics().wkc_mismatches, 0U);
  EXPECT_EQ(exchange.fault(), BusFault::none);
}

// `lost` replies of the process data in SAFEOP are dropped, as a master
// that stalls a few milliseconds on a loaded machine misses them.
BringUpReport bring_up_losing_safeop_frames(std::size_t lost) {
  InProcessTransport* transport = nullptr;
  MasterSettings settings = sim_bus::quick_settings();
  settings.on_step = [&](const BringUpStep& step) {
    if (step.name == "PREOP -> SAFEOP" && transport != nullptr) {
      transport->drop_replies(lost);
    }
  };
  SimMasterBus bus(2, {}, settings);
  transport = &bus.transport;
  bus.master.scan();
  bus.master.configure(SimMasterBus::quick_config());
  return bus.master.bring_up_to(AlState::op);
}

TEST(Master, ProcessDataLostInSafeopForAFewMillisecondsStillLeadsToOp) {
  // 15 of the first 20 frames lost: more than half of what SAFEOP used to run.
  const BringUpReport report = bring_up_losing_safeop_frames(15);
  EXPECT_EQ(report.reached, AlState::op);
  const auto valid =
      std::find_if(report.steps.begin(), report.steps.end(),
                   [](const BringUpStep& s) { return s.name == "valid process data"; });
  ASSERT_NE(valid, report.steps.end());
  EXPECT_EQ(valid->detail, "10 of 25 frames valid");
}

TEST(Master, ABusThatNeverAnswersProcessDataInSafeopIsNotAskedForOp) {
  const Error error = thrown_by([] { bring_up_losing_safeop_frames(1'000'000); });
  // 200 ms of 1 ms cycles (more than ten times the 10 frames wanted).
  EXPECT_STREQ(error.what(),
               "SAFEOP -> OP: 0 of 200 process data frames came back in time with the expected "
               "working counters, 10 wanted (the last LRW that came back counted 6, expected 6); "
               "not asking for OP");
}

TEST(Master, APdoMappingIsWrittenInTheStandardOrderAndReadsBack) {
  SimMasterBus bus(1);
  bus.master.scan();
  BusConfig config = SimMasterBus::quick_config();
  SlaveConfig slave;
  slave.pdo.source = PdoSource::write;
  slave.pdo.outputs = {Pdo{0x1600, {{0x7000, 1, 16}}}};
  slave.pdo.inputs = {Pdo{0x1A00, {{0x6000, 3, 32}, {0x6000, 1, 16}}}};
  config.slaves = {slave};
  bus.master.configure(config);
  bus.master.bring_up_to(AlState::op);
  const PdoAssignment back = read_pdo_assignment(bus.master.sdo(0));
  EXPECT_EQ(back.outputs, slave.pdo.outputs);
  EXPECT_EQ(back.inputs, slave.pdo.inputs);
  CyclicExchange& exchange = bus.master.cyclic();
  EXPECT_EQ(exchange.layout().output_bytes, 2U);
  EXPECT_EQ(exchange.layout().input_bytes, 6U);
  store_le16(exchange.slave_outputs(0).data(), 0x0A0B);
  bus.cycles(3);
  EXPECT_EQ(load_le16(exchange.slave_inputs(0).data() + 4), 0x0A0B);  // after the u32
}

TEST(Master, ARefusedStateChangeNamesTheSlaveTheStepAndTheAlCode) {
  SimMasterBus bus(2);
  bus.master.scan();
  bus.master.configure(SimMasterBus::quick_config());
  bus.chain.slave(1).refuse_transition(
      {AlState::preop, AlState::safeop, al_code::kInvalidOutputConfiguration});
  const Error error = thrown_by([&] { bus.master.bring_up_to(AlState::op); });
  EXPECT_STREQ(error.what(),
               "slave 1 (0x1002): PREOP -> SAFEOP refused: AL status 0x001D invalid output "
               "configuration");
  EXPECT_EQ(error.al_status_code(), 0x001D);
}

TEST(Master, AnIdentityOtherThanTheExpectedOneIsRefusedAtConfiguration) {
  SimMasterBus bus(2);
  bus.master.scan();
  BusConfig config = SimMasterBus::quick_config();
  config.slaves.resize(2);
  config.slaves[1].identity.product_code = 0x00414B44;
  const Error error = thrown_by([&] { bus.master.configure(config); });
  EXPECT_STREQ(error.what(), "slave 1 (0x1002): product code 0x00000001, expected 0x00414B44");
}

TEST(Master, AnSmWatchdogThatIsDisabledLongerThanTheDefaultOrShorterThanThreeCyclesIsRefused) {
  SimMasterBus bus(2);
  bus.master.scan();
  BusConfig config = SimMasterBus::quick_config(1'000'000);  // 1 ms cycle
  config.slaves.resize(2);
  for (const std::uint16_t refused : {0, 1001, 29}) {
    config.slaves[1].sm_watchdog_100us = refused;
    const Error error = thrown_by([&] { bus.master.configure(config); });
    EXPECT_EQ(std::string(error.what()),
              "slave 1 (0x1002): SM watchdog of " + std::to_string(refused) +
                  " x 100 us: expected 3 cycles (3000 us) to 100 ms; it is never disabled or "
                  "longer, since it takes the outputs away when the master stops");
  }
  for (const std::uint16_t accepted : {30, 1000}) {
    config.slaves[1].sm_watchdog_100us = accepted;
    EXPECT_NO_THROW(bus.master.configure(config)) << accepted;
  }
}

TEST(Master, StartupSdosAreWrittenInPreopBeforeTheMapping) {
  SimMasterBus bus(1);
  bus.master.scan();
  BusConfig config = SimMasterBus::quick_config();
  SlaveConfig slave;
  std::vector<std::uint8_t> value(300);
  for (std::size_t i = 0; i < value.size(); ++i) {
    value[i] = static_cast<std::uint8_t>(i * 7);
  }
  slave.startup_sdos = {StartupSdo{{0x2000, 0}, value, false}};
  config.slaves = {slave};
  bus.master.configure(config);
  const BringUpReport report = bus.master.bring_up_to(AlState::op);
  const std::vector<std::uint8_t> scratch = bus.master.sdo(0).upload({0x2000, 0});
  EXPECT_EQ(scratch, value);
  EXPECT_EQ(report.steps[3].name, "startup SDOs");
  EXPECT_EQ(report.steps[3].detail, "1 written");
}

TEST(Master, ShutdownZeroesTheOutputsThenTakesEverySlaveDownToInit) {
  SimMasterBus bus(2);
  bus.bring_up();
  CyclicExchange& exchange = bus.master.cyclic();
  for (auto& byte : exchange.outputs()) {
    byte = 0x44;
  }
  bus.cycles(2);
  bus.master.shutdown();
  EXPECT_EQ(bus.master.state(), AlState::init);
  for (const AlStatus& status : bus.master.read_states()) {
    EXPECT_EQ(describe(status), "INIT");
  }
  for (const auto byte : exchange.outputs()) {
    EXPECT_EQ(byte, 0);
  }
}

TEST(Master, SdoAccessBringsTheBusToPreopFirst) {
  SimMasterBus bus(1);
  bus.master.scan();
  EXPECT_EQ(bus.master.sdo(0).read<std::uint32_t>({0x1018, 2}), 1U);
  EXPECT_EQ(bus.master.state(), AlState::preop);
}

}  // namespace gearshift::ethercat::master::master_test
