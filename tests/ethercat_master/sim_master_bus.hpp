// The master against a chain of simulated slaves in the same process: the
// bench of the tests that exercise the whole master (scan, SII, states,
// mailbox and SDO, PDO mapping, process data, distributed clocks, faults).
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "gearshift/ethercat/in_process_transport.hpp"
#include "gearshift/ethercat_master/master.hpp"
#include "gearshift/ethercat_sim/generic_slave.hpp"
#include "gearshift/ethercat_sim/slave_chain.hpp"

namespace gearshift::ethercat::master::sim_bus {

inline MasterSettings quick_settings() {
  MasterSettings settings;
  settings.link.reply_timeout_ns = 5'000'000;
  settings.state_change.poll_interval_ns = 20'000;
  settings.mailbox.poll_interval_ns = 0;
  settings.mailbox.receive_timeout_ns = 200'000'000;
  return settings;
}

// Drops the reply of the next frame whose first datagram matches.
class DroppingTransport final : public Transport {
 public:
  explicit DroppingTransport(InProcessTransport& inner) noexcept : inner_(inner) {}
  TransportStatus send(std::span<const std::uint8_t> frame) noexcept override {
    std::array<std::uint8_t, kMaxFrameBytes> copy{};
    std::copy(frame.begin(), frame.end(), copy.begin());
    DatagramList list;
    if (armed_ &&
        parse_frame(std::span<std::uint8_t>(copy.data(), frame.size()), list) == FrameError::none) {
      for (const DatagramView& d : list) {
        if (d.command() == command_ && d.ado() == ado_) {
          armed_ = false;
          inner_.drop_replies(1);
          ++dropped;
          break;
        }
      }
    }
    return inner_.send(frame);
  }
  ReceiveResult receive(std::span<std::uint8_t> buffer,
                        std::int64_t deadline_ns) noexcept override {
    return inner_.receive(buffer, deadline_ns);
  }
  void drop_next(Command command, std::uint16_t ado) noexcept {
    command_ = command;
    ado_ = ado;
    armed_ = true;
  }
  int dropped = 0;

 private:
  InProcessTransport& inner_;
  Command command_ = Command::nop;
  std::uint16_t ado_ = 0;
  bool armed_ = false;
};

struct SimMasterBus {
  explicit SimMasterBus(std::size_t count,
                        const std::function<void(std::vector<sim::SlaveConfig>&)>& adjust = {},
                        MasterSettings settings = quick_settings())
      : chain(configs(count, adjust)),
        transport(chain),
        dropping(transport),
        master(dropping, "sim0", std::move(settings)) {}

  static std::vector<sim::SlaveConfig> configs(
      std::size_t count, const std::function<void(std::vector<sim::SlaveConfig>&)>& adjust) {
    std::vector<sim::SlaveConfig> out = sim::generic_chain_configs(count);
    if (adjust) {
      adjust(out);
    }
    return out;
  }

  // A bus configuration that keeps the slaves' own mapping, with a quick
  // static drift compensation and SYNC0 soon after its start.
  static BusConfig quick_config(std::int64_t cycle_time_ns = 1'000'000) {
    BusConfig config;
    config.cycle_time_ns = cycle_time_ns;
    config.dc.static_drift_frames = 50;
    config.dc.sync0_lead_ns = 2'000'000;
    return config;
  }

  void bring_up(AlState target = AlState::op, BusConfig config = quick_config()) {
    master.scan();
    master.configure(std::move(config));
    master.bring_up_to(target);
  }

  CycleResult cycle() { return master.cyclic().run_cycle(monotonic_now_ns()); }
  CycleResult cycles(int n) {
    CycleResult result;
    for (int i = 0; i < n; ++i) {
      result = cycle();
    }
    return result;
  }

  sim::SlaveChain chain;
  InProcessTransport transport;
  DroppingTransport dropping;
  Master master;
};

}  // namespace gearshift::ethercat::master::sim_bus
