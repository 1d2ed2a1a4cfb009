// The EtherCAT device against two simulated AKDs (rig/simulated_akd.hpp) in
// one process: an InProcessTransport, no thread of its own (keep-alive off),
// the test's thread runs every cycle. The motors behind the drives are the
// test's: `motor[axis]` is latched into the drive before each frame, as a
// drive latches its feedback at SYNC0. The bench of the device's tests.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "ethercat_master/sim_master_bus.hpp"
#include "gearshift/ethercat/in_process_transport.hpp"
#include "gearshift/ethercat/wire.hpp"
#include "gearshift/ethercat_device/ethercat_device.hpp"
#include "gearshift/ethercat_sim/slave_chain.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/rig/simulated_akd.hpp"

namespace gearshift::ethercat_device::testing_support {

inline const sim::LeverModel& thesis_akd() {
  static const sim::LeverModel model = io::load_device_preset("thesis-akd");
  return model;
}

inline EthercatDeviceSettings quick_settings(double rate_hz = 1000.0) {
  EthercatDeviceSettings settings;
  settings.rate_hz = rate_hz;
  settings.keep_alive = false;
  settings.keep_alive_realtime.enabled = false;
  settings.master = ethercat::master::sim_bus::quick_settings();
  settings.dc = ethercat::master::sim_bus::SimMasterBus::quick_config().dc;
  return settings;
}

// The simulated AKDs of thesis-akd's two axes: its rated and peak motor
// torque and its encoder counts per motor turn.
inline std::array<rig::AkdSettings, 2> akd_settings() {
  std::array<rig::AkdSettings, 2> out{};
  for (std::size_t axis = 0; axis < 2; ++axis) {
    const sim::AxisModel& model = thesis_akd().axes[axis];
    out[axis].position = axis;
    out[axis].rated_torque_nm = model.motor.rated_torque_nm;
    out[axis].peak_torque_nm =
        model.motor.torque_constant_nm_per_a * model.amplifier.peak_current_a;
    out[axis].counts_per_motor_rev = static_cast<std::uint32_t>(model.encoder.counts_per_motor_rev);
  }
  return out;
}

inline std::vector<ethercat::sim::SlaveConfig> chain_configs(
    const std::array<rig::AkdSettings, 2>& drives) {
  return {rig::akd_slave_config(drives[0]), rig::akd_slave_config(drives[1])};
}

// Latches the motors' feedback into the drives before each frame.
class MotorsInFront final : public ethercat::FrameProcessor {
 public:
  explicit MotorsInFront(ethercat::sim::SlaveChain& chain) noexcept : chain_(chain) {
    for (std::size_t axis = 0; axis < 2; ++axis) {
      motor[axis].position_counts =
          static_cast<std::int32_t>(thesis_akd().axes[axis].encoder.initial_count);
    }
  }
  bool process_frame(std::span<std::uint8_t> frame, std::int64_t now_ns) noexcept override {
    for (std::size_t axis = 0; axis < 2; ++axis) {
      drive(axis).latch_feedback(motor[axis]);
    }
    return chain_.process_frame(frame, now_ns);
  }
  rig::AkdDrive& drive(std::size_t axis) noexcept {
    return static_cast<rig::AkdDrive&>(chain_.slave(axis).application());
  }
  std::array<rig::MotorFeedback, 2> motor{};

 private:
  ethercat::sim::SlaveChain& chain_;
};

struct AkdBench {
  explicit AkdBench(const EthercatDeviceSettings& settings = quick_settings(),
                    const std::array<rig::AkdSettings, 2>& drives = akd_settings(),
                    const sim::LeverModel& preset = thesis_akd())
      : chain(chain_configs(drives)),
        motors(chain),
        transport(motors),
        device(open_ethercat_device(transport, "rig0", preset, settings)) {}

  rig::AkdDrive& drive(std::size_t axis) { return motors.drive(axis); }

  // One control tick's bus work.
  device::IoResult tick() {
    device->exchange();
    return device->read(reading);
  }
  // Ticks until `done` (at most `limit` ticks): how many it took, -1 if never.
  int tick_until(const std::function<bool()>& done, int limit = 200) {
    for (int k = 1; k <= limit; ++k) {
      tick();
      if (done()) {
        return k;
      }
    }
    return -1;
  }
  bool enabled() const { return reading.axes[0].status.enabled && reading.axes[1].status.enabled; }
  // Enables both drives (enable(), then ticks until torque is allowed).
  int enable() {
    EXPECT_EQ(device->enable(), device::IoResult::Ok);
    return tick_until([this] { return enabled(); });
  }

  // What the last frame carried to the drive at `axis` (the output image,
  // in the mapping's order: controlword, target torque).
  std::int16_t wire_torque(std::size_t axis) {
    const auto out = device->bus().cyclic().slave_outputs(axis);
    return static_cast<std::int16_t>(ethercat::load_le16(out.data() + 2));
  }
  std::uint16_t wire_controlword(std::size_t axis) {
    const auto out = device->bus().cyclic().slave_outputs(axis);
    return ethercat::load_le16(out.data());
  }
  // An object of the simulated drive's dictionary.
  std::uint64_t object(std::size_t axis, std::uint16_t index, std::uint8_t subindex) {
    const ethercat::sim::ObjectEntry* entry = chain.slave(axis).dictionary().find(index, subindex);
    EXPECT_NE(entry, nullptr) << std::hex << index << ":" << int{subindex};
    return entry != nullptr ? entry->as_unsigned() : 0;
  }

  ethercat::sim::SlaveChain chain;
  MotorsInFront motors;
  ethercat::InProcessTransport transport;
  std::unique_ptr<EthercatDevice> device;
  device::DeviceReading reading{};
};

}  // namespace gearshift::ethercat_device::testing_support
