// Opening the device on a bus that is not two AKDs, or at a rate they do
// not take: one line each, before anything is configured.
#include <gtest/gtest.h>

#include "ethercat_master/thrown_by.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/ethercat/in_process_transport.hpp"
#include "gearshift/ethercat_device/ethercat_device.hpp"
#include "gearshift/ethercat_sim/generic_slave.hpp"
#include "gearshift/ethercat_sim/slave_chain.hpp"
#include "gearshift/io/device_preset.hpp"

namespace gearshift::ethercat_device {
namespace {

namespace master = ethercat::master;

EthercatDeviceSettings quiet_settings(double rate_hz = 1000.0) {
  EthercatDeviceSettings settings;
  settings.rate_hz = rate_hz;
  settings.keep_alive = false;
  settings.master.link.reply_timeout_ns = 5'000'000;
  settings.master.state_change.poll_interval_ns = 20'000;
  settings.master.mailbox.poll_interval_ns = 0;
  return settings;
}

struct GenericBus {
  explicit GenericBus(std::size_t count)
      : chain(ethercat::sim::generic_chain_configs(count)), transport(chain) {}
  ethercat::sim::SlaveChain chain;
  ethercat::InProcessTransport transport;
};

TEST(EthercatDeviceOpen, ABusOfOtherSlavesIsRefusedNamingTheFirst) {
  GenericBus bus(2);
  const sim::LeverModel preset = io::load_device_preset("thesis-akd");
  const master::Error error = master::testing_support::thrown_by(
      [&] { open_ethercat_device(bus.transport, "sim0", preset, quiet_settings()); });
  EXPECT_STREQ(error.what(),
               "slave 0 (0x1001) (selection drive): vendor 0xE0000001 product 0x00000001 "
               "\"gearshift simulated slave\", expected a Kollmorgen AKD: vendor 0x0000006A "
               "product 0x00414B44");
  // Nothing was configured: every slave still in INIT.
  for (std::size_t i = 0; i < bus.chain.size(); ++i) {
    EXPECT_EQ(bus.chain.slave(i).state(), ethercat::AlState::init);
  }
}

TEST(EthercatDeviceOpen, OneSlaveOrThreeAreRefused) {
  const sim::LeverModel preset = io::load_device_preset("thesis-akd");
  for (const std::size_t count : {1U, 3U}) {
    GenericBus bus(count);
    const master::Error error = master::testing_support::thrown_by(
        [&] { open_ethercat_device(bus.transport, "sim0", preset, quiet_settings()); });
    EXPECT_EQ(std::string(error.what()),
              "sim0: expected two AKD drives (slave 0 selection, slave 1 engagement), found " +
                  std::to_string(count) + (count == 1 ? " slave" : " slaves"));
  }
}

TEST(EthercatDeviceOpen, ARateTheAkdDoesNotTakeIsRefusedBeforeTheBusIsTouched) {
  GenericBus bus(2);
  const sim::LeverModel preset = io::load_device_preset("thesis-akd");
  for (const double rate_hz : {3000.0, 8000.0, 100.0}) {
    try {
      open_ethercat_device(bus.transport, "sim0", preset, quiet_settings(rate_hz));
      ADD_FAILURE() << rate_hz << " Hz accepted";
    } catch (const InputError& error) {
      EXPECT_EQ(error.where(), "--rate");
      EXPECT_NE(std::string(error.what())
                    .find("250 us (4000 Hz), 500 us (2000 Hz), 1 ms (1000 "
                          "Hz), 2 ms (500 Hz), 4 ms (250 Hz)"),
                std::string::npos)
          << error.what();
    }
  }
  EXPECT_EQ(bus.transport.frames_sent(), 0U);
}

TEST(EthercatDeviceOpen, ATorqueLimitFractionOutsideZeroToOneIsRefused) {
  GenericBus bus(2);
  const sim::LeverModel preset = io::load_device_preset("thesis-akd");
  for (const double fraction : {0.0, 1.5, -0.1}) {
    EthercatDeviceSettings settings = quiet_settings();
    settings.torque_limit_fraction = fraction;
    EXPECT_THROW(open_ethercat_device(bus.transport, "sim0", preset, settings), InputError);
  }
  EXPECT_EQ(bus.transport.frames_sent(), 0U);
}

}  // namespace
}  // namespace gearshift::ethercat_device
