#include "gearshift/session/ethercat_bus_device.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "gearshift/control/control_loop.hpp"
#include "gearshift/ethercat_device/ethercat_device.hpp"
#include "gearshift/ethercat_master/slave_config.hpp"

namespace gearshift::session {
namespace {

class EthercatBusDevice final : public BusDevice {
 public:
  explicit EthercatBusDevice(std::unique_ptr<ethercat_device::EthercatDevice> device)
      : device_(std::move(device)) {
    for (const std::string& warning : device_->warnings()) {
      std::fprintf(stderr, "gearshift: warning: %s\n", warning.c_str());
    }
  }

  device::Device& device() noexcept override { return *device_; }
  void start_control() override { device_->start_control(); }
  void stop_control() override { device_->stop_control(); }
  void recover() override { device_->recover(); }
  bool bus_faulted() const noexcept override {
    return device_->status().bus_fault.cause != ethercat::master::BusFault::none;
  }
  void shutdown() override {
    const ethercat_device::ShutdownReport report = device_->shutdown();
    for (const std::string& problem : report.problems) {
      std::fprintf(stderr, "gearshift: warning: shutdown: %s\n", problem.c_str());
    }
  }
  BusReport report() const override {
    const ethercat_device::EthercatDeviceStatus status = device_->status();
    BusReport out;
    out.cycles = status.cycles;
    out.frames_lost = status.frames_lost;
    out.frames_late = status.frames_late;
    out.wkc_mismatches = status.wkc_mismatches;
    out.round_trip_p50_us = status.round_trip_p50_us;
    out.round_trip_p99_us = status.round_trip_p99_us;
    out.round_trip_max_us = status.round_trip_max_us;
    out.bus_fault = status.bus_fault.cause == ethercat::master::BusFault::none
                        ? std::string("none")
                        : ethercat::master::describe(status.bus_fault);
    const char* const axes[] = {"selection", "engagement"};
    for (std::size_t i = 0; i < status.drives.size(); ++i) {
      const ethercat_device::DriveSnapshot& d = status.drives[i];
      out.drives.push_back(
          {axes[i], d.state_name(), d.condition_name(), d.statusword, d.error_code});
    }
    return out;
  }

 private:
  std::unique_ptr<ethercat_device::EthercatDevice> device_;
};

}  // namespace

std::unique_ptr<BusDevice> open_ethercat_bus_device(const std::string& interface,
                                                    const sim::LeverModel& model,
                                                    const BusDeviceSettings& bus,
                                                    ethercat::Transport* transport) {
  ethercat_device::EthercatDeviceSettings settings{};
  settings.rate_hz = bus.rate_hz;
  // The preset comes limited already (the session's --torque-limit): the
  // drives' 0x6072 is its peak torque.
  settings.torque_limit_fraction = 1.0;
  // The bring-up's non-cyclic transactions: 5 sends of 5 ms each (SOEM's
  // EC_TIMEOUTRET is 2 ms, its EC_TIMEOUTSAFE 20 ms): a session's host busy
  // elsewhere for a few milliseconds does not fail the bring-up, and a slave
  // that is not there still fails its transaction within 25 ms.
  settings.master.link.reply_timeout_ns = 5'000'000;
  settings.master.link.attempts = 5;
  // Lost frames are the control loop's to judge first: each cycle without a
  // reply writes zero torque, and a silence longer than its communication
  // timeout latches device_timeout. The bus supervision (which takes every
  // slave to SAFEOP) allows that silence and two cycles more, not the
  // master's default of three frames: one 1 ms hiccup of a host at 4 kHz is
  // no bus fault.
  settings.supervision.lost_frames_limit =
      std::max(settings.supervision.lost_frames_limit,
               static_cast<int>(std::ceil(bus.communication_timeout_s * bus.rate_hz)) + 2);
  // The drives' SM watchdog is the last resort, after the loop's timeout and
  // the bus supervision: never shorter than the silence the session allows
  // (a --communication-timeout of 0.1 s on a loaded machine met the 50 ms
  // default first and lost the bus to sm_watchdog), at most the ESC's
  // 100 ms.
  settings.sm_watchdog_s =
      std::min(static_cast<double>(ethercat::master::kMaxSmWatchdogNs) * 1e-9,
               std::max(settings.sm_watchdog_s, bus.communication_timeout_s + 2.0 / bus.rate_hz));
  std::unique_ptr<ethercat_device::EthercatDevice> device =
      transport != nullptr
          ? ethercat_device::open_ethercat_device(*transport, interface, model, settings)
          : ethercat_device::open_ethercat_device(interface, model, settings);
  return std::make_unique<EthercatBusDevice>(std::move(device));
}

}  // namespace gearshift::session
