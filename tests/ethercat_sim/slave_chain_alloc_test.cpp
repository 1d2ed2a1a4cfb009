// Counts heap allocations inside SlaveChain::process_frame and advance over
// a whole bring-up (addresses, SII, mailboxes, SDO transfers and aborts,
// PDO remapping, state changes) and the cyclic exchange, with faults.
// Replaces the global allocation functions for this executable only.
#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "gearshift/ethercat_sim/fault_injection.hpp"
#include "gearshift/ethercat_sim/generic_slave.hpp"
#include "sdo_client.hpp"
#include "sim_bus.hpp"

namespace gearshift::ethercat::sim::alloc_test {

using namespace testing_support;

constexpr std::uint32_t kLogical = 0x10000;

namespace allocations = gearshift::testing_support::allocation_counter_detail;
using gearshift::testing_support::CountAllocations;

// Counts across frames: the hooks around each process_frame.
void start_counting() { allocations::g_counting.store(true); }
void stop_counting() { allocations::g_counting.store(false); }

TEST(ChainAllocation, CounterSeesAnAllocation) {
  const CountAllocations counter;
  void* const p = ::operator new(sizeof(int));
  ::operator delete(p);
  EXPECT_GE(counter.count(), 1);
}

TEST(ChainAllocation, BringUpAndCyclicExchangeAllocateNothingInTheChain) {
  SimBus bus(generic_chain_configs(2));
  allocations::g_allocations.store(0);
  bus.set_frame_hooks(start_counting, stop_counting);

  bus.assign_addresses();
  std::vector<std::uint8_t> eeprom(6, 0);
  store_le16(eeprom.data(), eeprom::kCommandRead);
  store_le32(eeprom.data() + 2, 8);
  bus.exchange(Command::fpwr, station(0), reg::kEepromControl, eeprom);
  bus.advance(50'000);
  EXPECT_EQ(bus.read(Command::fprd, station(0), reg::kEepromData, 8).u32(), 0xE0000001U);
  bus.request_state(0, static_cast<std::uint16_t>(AlState::safeop));  // refused: 0x0011
  bus.request_state(0, static_cast<std::uint16_t>(AlState::init) | kAlErrorFlag);

  for (std::size_t i = 0; i < 2; ++i) {
    bus.configure_mailboxes(i);
    ASSERT_EQ(bus.request_state(i, kPreop).first, kPreop);
  }
  SdoClient client(bus, 0);
  EXPECT_GT(client.upload({0x1008, 0}).data.size(), 128U);  // segmented upload
  EXPECT_EQ(client.download({0x2000, 0}, std::vector<std::uint8_t>(300, 7)).abort_code, 0U);
  EXPECT_EQ(client.upload({0x1018, 0}, true).abort_code, 0U);  // complete access
  EXPECT_EQ(client.upload({0x5555, 0}).abort_code, sdo_abort::kObjectDoesNotExist);
  EXPECT_EQ(client.download({0x1600, 1}, le_bytes(0x70000110, 4)).abort_code,
            sdo_abort::kSubindexZeroMustBeZero);
  EXPECT_EQ(client.download({0x1C12, 0}, le_bytes(0, 1)).abort_code, 0U);
  EXPECT_EQ(client.download({0x1C12, 0}, le_bytes(1, 1)).abort_code, 0U);
  bus.slave(0).raise_emergency({0x1000, 0x01, {}});
  bus.read(Command::brd, 0, reg::kAlStatus, 2);
  EXPECT_TRUE(client.receive().has_value());

  bus.write16(Command::bwr, 0, reg::kWatchdogTimeSm, 10);  // 1 ms
  bus.exchange(Command::bwr, 0, reg::kDcReceiveTimePort0, {0, 0, 0, 0});
  for (std::size_t i = 0; i < 2; ++i) {
    bus.configure_process_data(i, kLogical + static_cast<std::uint32_t>(16 * i));
    ASSERT_EQ(bus.request_state(i, kSafeop).first, kSafeop);
  }
  bus.exchange(Command::fpwr, station(0), reg::kDcSync0CycleTime, le_bytes(250'000, 4));
  const std::uint64_t now = bus.read(Command::fprd, station(0), reg::kDcSystemTime, 8).u64();
  bus.exchange(Command::fpwr, station(0), reg::kDcStartTime, le_bytes(now + 1'000'000, 8));
  bus.exchange(Command::fpwr, station(0), reg::kDcActivation, {0x03});
  bus.lrw(kLogical, std::vector<std::uint8_t>(32, 0));
  for (std::size_t i = 0; i < 2; ++i) {
    ASSERT_EQ(bus.request_state(i, kOp).first, kOp);
  }

  // The cyclic frame at 4 kHz: LRW, FRMW of the reference's system time,
  // BRD of AL status, FPRD of one slave's system time difference.
  std::vector<std::uint8_t> image(32, 0);
  for (int k = 0; k < 2000; ++k) {
    bus.advance(250'000);
    image[0] = static_cast<std::uint8_t>(k);
    const auto replies = bus.frame({{Command::lrw, static_cast<std::uint16_t>(kLogical),
                                     static_cast<std::uint16_t>(kLogical >> 16), image},
                                    {Command::frmw, station(0), reg::kDcSystemTime, le_bytes(0, 8)},
                                    {Command::brd, 0, reg::kAlStatus, le_bytes(0, 2)},
                                    {Command::fprd, station(static_cast<std::size_t>(k % 2)),
                                     reg::kDcSystemTimeDifference, le_bytes(0, 4)}});
    ASSERT_EQ(replies.size(), 4U);
    ASSERT_EQ(replies[0].wkc, 6);
    ASSERT_EQ(replies[2].u16(), kOp);
  }
  // Faults on the cyclic path: a working-counter error, a frozen watchdog.
  apply_fault(bus.chain(), parse_fault_spec("wkc:delta=-1,command=lrw,frames=2", "test"));
  bus.slave(1).freeze_watchdog(true);
  for (int k = 0; k < 20; ++k) {
    bus.advance(250'000);
    bus.lrw(kLogical, image);
  }
  start_counting();
  bus.chain().advance(bus.now_ns() + 5'000'000);
  stop_counting();
  EXPECT_EQ(bus.fprd16(1, reg::kAlStatusCode), al_code::kSyncManagerWatchdog);

  EXPECT_EQ(allocations::g_allocations.load(), 0)
      << "allocations inside SlaveChain::process_frame/advance";
  EXPECT_GT(bus.slave(0).counters().process_data_cycles, 2000U);  // it really exchanged
  EXPECT_GT(bus.slave(0).esc().dc().sync0().pulses, 1000U);
}

}  // namespace gearshift::ethercat::sim::alloc_test
