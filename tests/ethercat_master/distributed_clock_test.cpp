#include "gearshift/ethercat_master/distributed_clock.hpp"

#include <cstdlib>

#include <gtest/gtest.h>

#include "ethercat_master/sim_master_bus.hpp"
#include "gearshift/ethercat/registers.hpp"

namespace gearshift::ethercat::master::distributed_clock_test {

using sim_bus::SimMasterBus;

TEST(DistributedClock, TheSystemTimeDifferenceRegisterIsSignAndMagnitude) {
  EXPECT_EQ(decode_system_time_difference(0x0000'1234), 0x1234);
  EXPECT_EQ(decode_system_time_difference(0x8000'1234), -0x1234);
}

TEST(DistributedClock, DelaysAlongTheLineAndOffsetsMakeEverySystemTimeTheMastersTime) {
  // 500 ns from one slave to the next; clocks at their nominal rate, so the
  // port times carry the hop delays exactly (a drifting clock measures a
  // 500 ns hop as 500 ns +- 1 ns of rounding).
  SimMasterBus bus(3, [](std::vector<sim::SlaveConfig>& configs) {
    for (sim::SlaveConfig& config : configs) {
      config.esc.drift_ppm = 0.0;
    }
  });
  bus.master.scan();
  bus.master.configure(SimMasterBus::quick_config());
  bus.master.bring_up_to(AlState::preop);
  const auto& reports = bus.master.dc_reports();
  ASSERT_EQ(reports.size(), 3U);
  EXPECT_EQ(reports[0].delay_ns, 0);
  EXPECT_EQ(reports[1].delay_ns, 500);
  EXPECT_EQ(reports[2].delay_ns, 1000);
  for (const DcSlaveReport& report : reports) {
    const auto system =
        bus.master.link().read_register<std::uint64_t>(report.slave, reg::kDcSystemTime);
    const std::int64_t master = dc_master_time_now_ns();
    // Each slave's clock started at its own offset (ms apart); after the
    // offsets they agree with the master's time to within the read's latency.
    EXPECT_LT(std::llabs(static_cast<std::int64_t>(system) - master), 200'000)
        << slave_label(report.slave);
  }
}

TEST(DistributedClock, StaticDriftCompensationSettlesDriftingClocksBelowTheBound) {
  SimMasterBus bus(3, [](std::vector<sim::SlaveConfig>& slaves) {
    // Within what an ESC's clock control loop follows (the simulated one
    // up to 244 ppm with the default speed counter start 0x1000).
    slaves[1].esc.drift_ppm = 80.0;
    slaves[2].esc.drift_ppm = -60.0;
  });
  BusConfig config = SimMasterBus::quick_config();
  config.dc.static_drift_frames = 200;
  bus.bring_up(AlState::op, config);
  for (std::size_t i = 1; i < 3; ++i) {
    EXPECT_LT(std::llabs(bus.master.dc_reports()[i].difference_ns), 1'000);
  }
  // The per-cycle FRMW keeps them there: 60 cycles of 1 ms, over which the
  // clocks would drift 4.8 us and 3.6 us from the reference without it.
  bus.master.cyclic().request_statistics_reset();
  bus.master.cyclic().advance_cycles(60, 1'000'000'000);
  const BusDiagnostics& d = bus.master.cyclic().diagnostics();
  EXPECT_EQ(d.fault.cause, BusFault::none);
  EXPECT_LT(d.dc_deviation_ns_max, 2'000);
  EXPECT_GT(d.dc_system_time_ns, 0U);
}

TEST(DistributedClock, Sync0RunsAtTheCycleTimeFromAStartAlignedToTheCyclePlusTheShift) {
  SimMasterBus bus(2);
  BusConfig config = SimMasterBus::quick_config(500'000);
  config.slaves.resize(2);
  config.slaves[1].dc.sync0_shift_ns = 120'000;
  bus.bring_up(AlState::op, config);
  for (std::size_t i = 0; i < 2; ++i) {
    const DcSlaveReport& report = bus.master.dc_reports()[i];
    EXPECT_TRUE(report.sync0);
    EXPECT_EQ(report.sync0_cycle_ns, 500'000U);
    EXPECT_EQ(report.sync0_start_ns % 500'000, i == 0 ? 0U : 120'000U);
    const auto& sync0 = bus.chain.slave(i).esc().dc().sync0();
    EXPECT_TRUE(sync0.active);
    EXPECT_FALSE(sync0.start_time_missed);
    EXPECT_EQ(sync0.cycle_ns, 500'000U);
  }
}

TEST(DistributedClock, AFreeRunningSlaveGetsNoSync0) {
  SimMasterBus bus(2);
  BusConfig config = SimMasterBus::quick_config();
  config.slaves.resize(2);
  config.slaves[0].dc.mode = DcMode::free_run;
  bus.bring_up(AlState::op, config);
  EXPECT_FALSE(bus.chain.slave(0).esc().dc().sync0().active);
  EXPECT_TRUE(bus.chain.slave(1).esc().dc().sync0().active);
}

}  // namespace gearshift::ethercat::master::distributed_clock_test
