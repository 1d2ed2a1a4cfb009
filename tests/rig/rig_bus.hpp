// The simulated rig on the other end of gearshift's own EtherCAT master, in
// one process (an InProcessTransport): the bench of the rig's tests.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "ethercat_master/sim_master_bus.hpp"
#include "gearshift/akd/akd_profile.hpp"
#include "gearshift/cia402/statusword.hpp"
#include "gearshift/ethercat/in_process_transport.hpp"
#include "gearshift/ethercat/wire.hpp"
#include "gearshift/ethercat_master/master.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/rig/simulated_rig.hpp"
#include "gearshift/sim/hand.hpp"
#include "gearshift/sim/maneuver.hpp"
#include "gearshift/sim/shift_pattern.hpp"
#include "rig/akd_master_config.hpp"

namespace gearshift::rig::test_bus {

namespace ec = gearshift::ethercat;
namespace ecm = gearshift::ethercat::master;

// The haptic mapping's byte offsets (akd_profile.hpp): outputs controlword,
// target torque; inputs statusword, position, torque actual (0x1A00),
// velocity, digital inputs (0x1A01), error code, mode display (0x1A02).
inline constexpr std::size_t kControlwordAt = 0;
inline constexpr std::size_t kTargetTorqueAt = 2;
inline constexpr std::size_t kStatuswordAt = 0;
inline constexpr std::size_t kPositionAt = 2;
inline constexpr std::size_t kTorqueActualAt = 6;
inline constexpr std::size_t kVelocityAt = 8;
inline constexpr std::size_t kErrorCodeAt = 16;
inline constexpr std::size_t kModeDisplayAt = 18;

inline const sim::LeverModel& thesis_akd() {
  static const sim::LeverModel model = io::load_device_preset("thesis-akd");
  return model;
}

// A rig on thesis-akd with a firm grip and `maneuver` on the generic H.
inline RigSetup rig_setup(const std::vector<std::string>& maneuver = {"hold:0.05"},
                          std::vector<RigFault> faults = {}) {
  RigSetup setup;
  setup.model = thesis_akd();
  setup.grip = sim::grip_preset("firm");
  setup.plan = sim::ManeuverPlan::compile(maneuver, sim::default_shift_pattern(), Vec2{});
  setup.faults = std::move(faults);
  return setup;
}

struct RigBus {
  explicit RigBus(RigSetup setup = rig_setup())
      : rig(std::move(setup)),
        transport(rig),
        master(transport, "rig0", ecm::sim_bus::quick_settings()) {}

  void bring_up(ecm::BusConfig config = rig_bus_config()) {
    master.scan();
    master.configure(std::move(config));
    master.bring_up_to(ec::AlState::op);
  }

  ecm::CycleResult cycle() { return master.cyclic().run_cycle(ec::monotonic_now_ns()); }

  void write(std::size_t axis, std::uint16_t controlword, std::int16_t torque_per_mille = 0) {
    const std::span<std::uint8_t> out = master.cyclic().slave_outputs(axis);
    ec::store_le16(out.data() + kControlwordAt, controlword);
    ec::store_le16(out.data() + kTargetTorqueAt, static_cast<std::uint16_t>(torque_per_mille));
  }
  void write_both(std::uint16_t controlword, std::int16_t torque_per_mille = 0) {
    write(0, controlword, torque_per_mille);
    write(1, controlword, torque_per_mille);
  }
  std::span<const std::uint8_t> in(std::size_t axis) { return master.cyclic().slave_inputs(axis); }
  std::uint16_t statusword(std::size_t axis) {
    return ec::load_le16(in(axis).data() + kStatuswordAt);
  }
  cia402::State state(std::size_t axis) { return cia402::decode_state(statusword(axis)); }
  std::int32_t position(std::size_t axis) {
    return static_cast<std::int32_t>(ec::load_le32(in(axis).data() + kPositionAt));
  }
  std::int32_t velocity(std::size_t axis) {
    return static_cast<std::int32_t>(ec::load_le32(in(axis).data() + kVelocityAt));
  }
  std::uint16_t error_code(std::size_t axis) {
    return ec::load_le16(in(axis).data() + kErrorCodeAt);
  }
  std::int8_t mode_display(std::size_t axis) {
    return static_cast<std::int8_t>(in(axis)[kModeDisplayAt]);
  }

  // Cycles with `controlword` on both axes until both statuswords show
  // `target` (at most `limit` cycles); the cycles it took, -1 if never.
  int cycle_until(cia402::State target, std::uint16_t controlword, int limit = 50) {
    for (int k = 1; k <= limit; ++k) {
      write_both(controlword);
      cycle();
      if (state(0) == target && state(1) == target) {
        return k;
      }
    }
    return -1;
  }
  // Shutdown, switch on, enable operation, one confirmed state at a time.
  bool enable_both() {
    return cycle_until(cia402::State::ReadyToSwitchOn, 0x0006) > 0 &&
           cycle_until(cia402::State::SwitchedOn, 0x0007) > 0 &&
           cycle_until(cia402::State::OperationEnabled, 0x000F) > 0;
  }

  SimulatedRig rig;
  ec::InProcessTransport transport;
  ecm::Master master;
};

}  // namespace gearshift::rig::test_bus
