// Two (or more) fake slaves with the simulated slaves' default process data
// (6 output bytes at SM2 0x1100, 10 input bytes at SM3 0x1180), their SMs and
// FMMUs written through the master's own functions, and a cyclic exchange
// over them: the bench for the exchange and supervision tests.
#pragma once

#include <memory>
#include <vector>

#include "ethercat_master/fake_slaves.hpp"
#include "gearshift/ethercat/in_process_transport.hpp"
#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat_master/cyclic_exchange.hpp"
#include "gearshift/ethercat_master/process_image.hpp"

namespace gearshift::ethercat::master::fake {

inline SiiInfo default_sii() {
  SiiInfo sii;
  sii.rx_mailbox = {0x1000, 128};
  sii.tx_mailbox = {0x1080, 128};
  sii.sync_managers = {{0x1000, 128, 0x26, 1, 1},
                       {0x1080, 128, 0x22, 1, 2},
                       {0x1100, 0, 0x64, 1, 3},
                       {0x1180, 0, 0x20, 1, 4}};
  return sii;
}

inline PdoAssignment default_pdos() {
  PdoAssignment pdos;
  pdos.outputs = {Pdo{0x1600, {{0x7000, 1, 16}, {0x7000, 2, 32}}}};
  pdos.inputs = {Pdo{0x1A00, {{0x6000, 1, 16}, {0x6000, 2, 32}, {0x6000, 3, 32}}}};
  return pdos;
}

struct ProcessBus {
  explicit ProcessBus(std::size_t count = 2, CyclicSettings settings = {})
      : chain(count), transport(chain), link(transport, "test0") {
    const SiiInfo sii = default_sii();
    std::vector<SlavePdoPlan> plans;
    CyclicBus bus;
    for (std::uint16_t i = 0; i < count; ++i) {
      const SlaveAddress address{i, static_cast<std::uint16_t>(0x1001 + i)};
      chain.slaves[i].set_u16(reg::kStationAddress, address.station);
      plans.push_back(SlavePdoPlan{address, &sii, default_pdos()});
      bus.slaves.push_back(address);
      bus.dc_positions.push_back(i);
    }
    layout = plan_process_image(plans);
    for (const SlaveProcessData& slave : layout.slaves) {
      write_process_data_registers(link, slave, layout.logical_start);
    }
    exchange = std::make_unique<CyclicExchange>(transport, layout, bus, settings);
  }

  void set_all(AlState state) {
    for (FakeSlave& slave : chain.slaves) {
      slave.set_u16(reg::kAlStatus, static_cast<std::uint16_t>(state));
    }
  }

  // Runs cycles at manual time steps; returns the last result.
  CycleResult run(int cycles) {
    CycleResult result;
    for (int i = 0; i < cycles; ++i) {
      result = exchange->run_cycle(monotonic_now_ns());
    }
    return result;
  }

  FakeChain chain;
  InProcessTransport transport;
  Link link;
  ProcessImageLayout layout;
  std::unique_ptr<CyclicExchange> exchange;
};

}  // namespace gearshift::ethercat::master::fake
