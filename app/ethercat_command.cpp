// gearshift ethercat: the EtherCAT master from the command line, and
// simulated slaves to try it on without a rig (docs/ethercat.md).
//   scan IFNAME [--json]                          every slave's identity and state
//   sdo read IFNAME POSITION INDEX:SUBINDEX       one object, typed
//   sdo write IFNAME POSITION INDEX:SUBINDEX VALUE
//   cycle IFNAME --rate HZ --duration S [--json]  bring the bus to OP, exchange
//   slaves IFNAME [--count N] [--inject SPEC]...  serve simulated slaves
//   statusword VALUE [--json]                     decode a CiA 402 statusword
// Exit statuses: 0 done; 1 the bus failed (no slave, a refused state, an SDO
// abort, an SII checksum, a bus fault during the cycle); 2 bad arguments, an
// unknown interface or a missing capability; 130 stopped by Ctrl-C/SIGTERM.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gearshift/cia402/statusword.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/ethercat/coe_value.hpp"
#include "gearshift/ethercat/mailbox.hpp"
#include "gearshift/ethercat/raw_socket_transport.hpp"
#include "gearshift/ethercat/transport.hpp"
#include "gearshift/ethercat_master/error.hpp"
#include "gearshift/ethercat_master/master.hpp"
#include "gearshift/ethercat_master/state_machine.hpp"
#include "gearshift/ethercat_sim/fault_injection.hpp"
#include "gearshift/ethercat_sim/generic_slave.hpp"
#include "gearshift/ethercat_sim/slave_chain.hpp"
#include "gearshift/ethercat_sim/wire_runner.hpp"
#include "gearshift/realtime/realtime_thread.hpp"

namespace gearshift::app {
namespace {

namespace ec = gearshift::ethercat;
namespace ecm = gearshift::ethercat::master;

constexpr std::size_t kMaxSimulatedSlaves = 8;  // the bus size the master is built for
constexpr double kMaxCycleDurationS = 24.0 * 3600.0;
// After the last cycle, how long replies still count as late rather than
// lost (longer than any round trip seen on a loaded machine).
constexpr std::int64_t kDrainWindowNs = 20'000'000;
constexpr const char* kNotAnswering = "not answering";  // a slave's final state when it is silent

std::string hex32(std::uint32_t value) { return fmt::format("0x{:08X}", value); }

std::vector<std::string> mailbox_protocol_names(std::uint16_t bits) {
  std::vector<std::string> names;
  const std::pair<std::uint16_t, const char*> table[] = {
      {ec::mailbox_protocol::kAoe, "AoE"}, {ec::mailbox_protocol::kEoe, "EoE"},
      {ec::mailbox_protocol::kCoe, "CoE"}, {ec::mailbox_protocol::kFoe, "FoE"},
      {ec::mailbox_protocol::kSoe, "SoE"}, {ec::mailbox_protocol::kVoe, "VoE"}};
  for (const auto& [bit, name] : table) {
    if ((bits & bit) != 0) {
      names.emplace_back(name);
    }
  }
  return names;
}

std::string join(const std::vector<std::string>& items, const char* separator) {
  std::string text;
  for (const std::string& item : items) {
    text += (text.empty() ? "" : separator) + item;
  }
  return text;
}

}  // namespace

int run_on_bus(const std::function<int()>& body) {
  try {
    return body();
  } catch (const ec::TransportError& e) {
    std::fprintf(stderr, "gearshift: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const ecm::Error& e) {
    std::fprintf(stderr, "gearshift: bus error: %s\n", e.what());
    return kExitFault;
  } catch (const ec::SiiError& e) {
    std::fprintf(stderr, "gearshift: bus error: %s\n", e.what());
    return kExitFault;
  }
}

namespace {

// ---- scan ----

struct ScanArgs {
  std::string interface_name;
  bool json = false;
};

nlohmann::json slave_json(const ecm::SlaveInfo& slave) {
  return {{"position", slave.position},
          {"station_address", slave.station_address},
          {"vendor_id", slave.sii.vendor_id},
          {"product_code", slave.sii.product_code},
          {"revision", slave.sii.revision},
          {"serial", slave.sii.serial},
          {"name", slave.sii.name},
          {"state", std::string(ec::al_state_name(slave.al.state))},
          {"error", slave.al.error},
          {"al_status_code", slave.al.code},
          {"mailbox_protocols", mailbox_protocol_names(slave.sii.mailbox_protocols)},
          {"distributed_clocks", slave.esc.distributed_clocks()}};
}

int run_scan(const ScanArgs& args) {
  return run_on_bus([&] {
    ec::RawSocketTransport transport(args.interface_name);
    ecm::Master bus(transport, args.interface_name);
    const std::vector<ecm::SlaveInfo>& slaves = bus.scan();
    if (args.json) {
      nlohmann::json list = nlohmann::json::array();
      for (const ecm::SlaveInfo& slave : slaves) {
        list.push_back(slave_json(slave));
      }
      std::printf(
          "%s\n",
          nlohmann::json{{"interface", args.interface_name}, {"slaves", list}}.dump(2).c_str());
      return kExitOk;
    }
    std::printf("%s: %zu slave%s\n", args.interface_name.c_str(), slaves.size(),
                slaves.size() == 1 ? "" : "s");
    std::printf("%-4s %-8s %-10s %-10s %-10s %-10s %-11s %-8s %s\n", "pos", "station", "vendor",
                "product", "revision", "serial", "state", "mailbox", "name");
    for (const ecm::SlaveInfo& slave : slaves) {
      const std::vector<std::string> protocols =
          mailbox_protocol_names(slave.sii.mailbox_protocols);
      std::printf("%-4u 0x%04X   %-10s %-10s %-10s %-10u %-11s %-8s %s%s\n", slave.position,
                  slave.station_address, hex32(slave.sii.vendor_id).c_str(),
                  hex32(slave.sii.product_code).c_str(), hex32(slave.sii.revision).c_str(),
                  slave.sii.serial, ecm::describe(slave.al).c_str(),
                  protocols.empty() ? "-" : join(protocols, ",").c_str(), slave.sii.name.c_str(),
                  slave.esc.distributed_clocks() ? " (DC)" : "");
    }
    return kExitOk;
  });
}

// ---- sdo read / write ----

struct SdoArgs {
  std::string interface_name;
  unsigned position = 0;
  std::string address_text;
  std::string value_text;
  std::string type_name;
  bool json = false;
};

std::optional<ec::CoeType> parse_type_option(const std::string& name) {
  if (name.empty()) {
    return std::nullopt;
  }
  const std::optional<ec::CoeType> type = ec::parse_coe_type(name);
  if (!type) {
    throw InputError("--type",
                     fmt::format("expected one of {}, got '{}'", ec::coe_type_names(), name));
  }
  return type;
}

ecm::SdoClient& sdo_client_for(ecm::Master& bus, const SdoArgs& args) {
  const std::vector<ecm::SlaveInfo>& slaves = bus.scan();
  if (args.position >= slaves.size()) {
    throw InputError("POSITION",
                     fmt::format("expected a slave position below {} (the bus on {} has "
                                 "{} slave{}), got {}",
                                 slaves.size(), args.interface_name, slaves.size(),
                                 slaves.size() == 1 ? "" : "s", args.position));
  }
  if (!slaves[args.position].has_coe()) {
    throw ecm::Error(fmt::format("{}: has no CoE mailbox, so no SDO",
                                 ecm::slave_label(slaves[args.position].address())));
  }
  return bus.sdo(args.position);
}

int run_sdo_read(const SdoArgs& args) {
  const ec::SdoAddress address = ec::parse_sdo_address(args.address_text, "INDEX:SUBINDEX");
  const std::optional<ec::CoeType> type = parse_type_option(args.type_name);
  return run_on_bus([&] {
    ec::RawSocketTransport transport(args.interface_name);
    ecm::Master bus(transport, args.interface_name);
    const std::vector<std::uint8_t> bytes = sdo_client_for(bus, args).upload(address);
    const ec::CoeType shown =
        type.value_or(ec::unsigned_type_of_size(bytes.size()).value_or(ec::CoeType::octets));
    const std::string value = ec::format_coe_value(shown, bytes);
    if (args.json) {
      std::vector<int> raw(bytes.begin(), bytes.end());
      std::printf("%s\n", nlohmann::json{{"interface", args.interface_name},
                                         {"position", args.position},
                                         {"index", address.index},
                                         {"subindex", address.subindex},
                                         {"type", std::string(ec::coe_type_name(shown))},
                                         {"size", bytes.size()},
                                         {"bytes", raw},
                                         {"value", value}}
                              .dump(2)
                              .c_str());
    } else {
      std::printf("%s = %s  [%s, %zu byte%s]\n", ec::format_sdo_address(address).c_str(),
                  value.c_str(), std::string(ec::coe_type_name(shown)).c_str(), bytes.size(),
                  bytes.size() == 1 ? "" : "s");
    }
    bus.shutdown();
    return kExitOk;
  });
}

int run_sdo_write(const SdoArgs& args) {
  const ec::SdoAddress address = ec::parse_sdo_address(args.address_text, "INDEX:SUBINDEX");
  const std::optional<ec::CoeType> type = parse_type_option(args.type_name);
  // Typed: the value is checked before the bus is touched.
  std::vector<std::uint8_t> bytes;
  if (type) {
    bytes = ec::encode_coe_value(*type, args.value_text, "VALUE");
  }
  return run_on_bus([&] {
    ec::RawSocketTransport transport(args.interface_name);
    ecm::Master bus(transport, args.interface_name);
    ecm::SdoClient& sdo = sdo_client_for(bus, args);
    ec::CoeType written = type.value_or(ec::CoeType::octets);
    if (!type) {
      // Untyped: the object's current size says which unsigned type it is.
      const std::vector<std::uint8_t> current = sdo.upload(address);
      const std::optional<ec::CoeType> inferred = ec::unsigned_type_of_size(current.size());
      if (!inferred) {
        throw InputError("--type", fmt::format("{} holds {} bytes, not an integer of 1, 2, 4 or 8: "
                                               "give its type ({})",
                                               ec::format_sdo_address(address), current.size(),
                                               ec::coe_type_names()));
      }
      written = *inferred;
      bytes = ec::encode_coe_value(written, args.value_text, "VALUE");
    }
    sdo.download(address, bytes);
    std::printf("%s := %s  [%s, %zu byte%s]\n", ec::format_sdo_address(address).c_str(),
                ec::format_coe_value(written, bytes).c_str(),
                std::string(ec::coe_type_name(written)).c_str(), bytes.size(),
                bytes.size() == 1 ? "" : "s");
    bus.shutdown();
    return kExitOk;
  });
}

// ---- cycle ----

struct CycleArgs {
  std::string interface_name;
  double rate_hz = 1000.0;
  double duration_s = 1.0;
  int priority = 80;
  int cpu = -1;
  bool no_realtime = false;
  int lost_frames_limit = ecm::SupervisionSettings{}.lost_frames_limit;
  bool json = false;
};

nlohmann::json steps_json(const ecm::BringUpReport& report) {
  nlohmann::json steps = nlohmann::json::array();
  for (const ecm::BringUpStep& step : report.steps) {
    steps.push_back({{"step", step.name},
                     {"duration_ms", static_cast<double>(step.duration_ns) / 1e6},
                     {"detail", step.detail}});
  }
  return steps;
}

nlohmann::json histogram_us_json(const ecm::DurationHistogram& histogram) {
  if (histogram.count() == 0) {
    return nullptr;
  }
  return {{"samples", histogram.count()},
          {"p50", static_cast<double>(histogram.percentile_ns(0.50)) / 1e3},
          {"p99", static_cast<double>(histogram.percentile_ns(0.99)) / 1e3},
          {"p999", static_cast<double>(histogram.percentile_ns(0.999)) / 1e3},
          {"max", static_cast<double>(histogram.max_ns()) / 1e3}};
}

int run_cycle(const CycleArgs& args) {
  constexpr ValueRange kRate{ecm::CycleRunnerSettings::kMinRateHz,
                             ecm::CycleRunnerSettings::kMaxRateHz, "Hz"};
  constexpr ValueRange kDuration{0.0, kMaxCycleDurationS, "s", true};
  require_in_range("--rate", args.rate_hz, kRate);
  require_in_range("--duration", args.duration_s, kDuration);
  return run_on_bus([&]() -> int {
    ec::RawSocketTransport transport(args.interface_name);
    ecm::MasterSettings settings;
    if (!args.json) {
      settings.on_step = [](const ecm::BringUpStep& step) {
        std::fprintf(stderr, "  %-36s %8.1f ms  %s\n", step.name.c_str(),
                     static_cast<double>(step.duration_ns) / 1e6, step.detail.c_str());
      };
    }
    ecm::Master bus(transport, args.interface_name, settings);
    // The scan (reset to INIT, station addresses, every SII) is the first
    // step of the bring-up from INIT.
    const std::int64_t scan_start_ns = ec::monotonic_now_ns();
    const std::size_t slave_count = bus.scan().size();
    const ecm::BringUpStep scan_step{
        "scan (INIT, addresses, SII)", ec::monotonic_now_ns() - scan_start_ns,
        fmt::format("{} slave{}", slave_count, slave_count == 1 ? "" : "s")};
    if (settings.on_step) {
      settings.on_step(scan_step);
    }
    ecm::BusConfig config;
    config.cycle_time_ns = std::llround(1e9 / args.rate_hz);
    config.supervision.lost_frames_limit = args.lost_frames_limit;
    bus.configure(config);
    ecm::BringUpReport bring_up = bus.bring_up_to(ec::AlState::op);
    bring_up.steps.insert(bring_up.steps.begin(), scan_step);
    bring_up.total_ns += scan_step.duration_ns;
    if (!args.json) {
      std::fprintf(stderr, "%s: %zu slaves in OP after %.1f ms; cycling at %.0f Hz for %g s\n",
                   args.interface_name.c_str(), bus.slaves().size(),
                   static_cast<double>(bring_up.total_ns) / 1e6, args.rate_hz, args.duration_s);
    }

    ecm::CycleRunnerSettings runner_settings;
    runner_settings.rate_hz = args.rate_hz;
    runner_settings.realtime.enabled = !args.no_realtime;
    runner_settings.realtime.priority = args.priority;
    runner_settings.realtime.cpu = args.cpu;
    runner_settings.max_cycles =
        static_cast<std::uint64_t>(std::llround(args.rate_hz * args.duration_s));
    bus.cyclic().request_statistics_reset();
    ecm::CycleRunner runner(bus.cyclic(), runner_settings);
    runner.start();
    for (const std::string& message : runner.realtime().messages) {
      std::fprintf(stderr, "gearshift: warning: %s\n", message.c_str());
    }
    bool interrupted = false;
    while (!runner.finished()) {
      if (g_stop_requested.load()) {
        interrupted = true;
        break;
      }
      if (bus.cyclic().fault() != ecm::BusFault::none) {
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    runner.stop();
    ecm::CyclicExchange& exchange = bus.cyclic();
    // Replies still on their way when the last cycle ended are late, not lost.
    exchange.drain_late_frames(ec::monotonic_now_ns() + kDrainWindowNs);
    exchange.refresh_round_trip_summary();
    const ecm::BusDiagnostics diagnostics = exchange.diagnostics();
    const ecm::RunnerStatistics& timing = runner.statistics();

    // The states as the cycle left them, before the orderly shutdown; one
    // per slave, so that a slave that no longer answers does not hide the
    // states of those that do.
    nlohmann::json final_states = nlohmann::json::array();
    std::string shutdown_error;
    ecm::StateMachine states(bus.link());
    for (const ecm::SlaveInfo& slave : bus.slaves()) {
      try {
        final_states.push_back(ecm::describe(states.status(slave.address())));
      } catch (const ecm::Error& e) {
        final_states.push_back(kNotAnswering);
        if (shutdown_error.empty()) {
          shutdown_error = e.what();
        }
      }
    }
    try {
      bus.shutdown();
    } catch (const ecm::Error& e) {
      if (shutdown_error.empty()) {
        shutdown_error = e.what();
      }
    }

    // A frame not back by its cycle's deadline is missed by its cycle; one
    // of those that came back later is late, the others are lost.
    const std::uint64_t missed = diagnostics.frames_missed;
    const std::uint64_t late = diagnostics.frames_late;
    const std::uint64_t lost = diagnostics.frames_lost();
    const bool faulted = diagnostics.fault.cause != ecm::BusFault::none;
    nlohmann::json dc_per_slave = nlohmann::json::array();
    for (std::size_t i = 0; i < diagnostics.slave_count; ++i) {
      const ecm::SlaveDiagnostics& slave = diagnostics.slaves[i];
      if (slave.dc) {
        dc_per_slave.push_back({{"position", i},
                                {"dc_deviation_ns_max", slave.dc_deviation_ns_max},
                                {"dc_deviation_ns_last", slave.dc_deviation_ns}});
      }
    }
    const nlohmann::json result = {
        {"interface", args.interface_name},
        {"rate_hz", args.rate_hz},
        {"lost_frames_limit", args.lost_frames_limit},
        {"duration_s", args.duration_s},
        {"slaves", bus.slaves().size()},
        {"bring_up",
         {{"duration_ms", static_cast<double>(bring_up.total_ns) / 1e6},
          {"reached", std::string(ec::al_state_name(bring_up.reached))},
          {"steps", steps_json(bring_up)}}},
        {"cycles", diagnostics.cycles},
        {"frames_sent", diagnostics.frames_sent},
        {"frames_returned", diagnostics.frames_returned},
        {"frames_lost", lost},
        {"frames_late", late},
        {"frames_missed_deadline", missed},
        {"longest_missed_run", diagnostics.longest_missed_run},
        {"frames_foreign", diagnostics.frames_foreign},
        {"wkc_mismatches", diagnostics.wkc_mismatches},
        {"expected_lrw_working_counter", diagnostics.expected_lrw_working_counter},
        {"round_trip_us",
         {{"p50", static_cast<double>(diagnostics.round_trip.p50_ns) / 1e3},
          {"p99", static_cast<double>(diagnostics.round_trip.p99_ns) / 1e3},
          {"max", static_cast<double>(diagnostics.round_trip.max_ns) / 1e3}}},
        {"wakeup_latency_us", histogram_us_json(timing.wakeup_latency)},
        {"cycle_work_us", histogram_us_json(timing.cycle_work)},
        {"overruns", timing.overruns},
        {"dc_deviation_ns_max", diagnostics.dc_deviation_ns_max},
        {"dc_per_slave", dc_per_slave},
        {"realtime",
         {{"sched_fifo", runner.realtime().sched_fifo},
          {"priority", runner.realtime().priority},
          {"memory_locked", runner.realtime().memory_locked},
          {"messages", runner.realtime().messages}}},
        {"fault", faulted ? nlohmann::json(ecm::describe(diagnostics.fault)) : nlohmann::json()},
        {"fault_cause", std::string(ecm::bus_fault_name(diagnostics.fault.cause))},
        {"interrupted", interrupted},
        {"final_states", final_states},
        {"shutdown_error",
         shutdown_error.empty() ? nlohmann::json() : nlohmann::json(shutdown_error)}};
    if (args.json) {
      std::printf("%s\n", result.dump(2).c_str());
    } else {
      std::printf("%s: %llu cycles at %.0f Hz, %zu slaves\n", args.interface_name.c_str(),
                  static_cast<unsigned long long>(diagnostics.cycles), args.rate_hz,
                  bus.slaves().size());
      std::printf(
          "  frames: %llu sent, %llu returned, %llu lost, %llu late, %llu working-counter "
          "mismatches\n",
          static_cast<unsigned long long>(diagnostics.frames_sent),
          static_cast<unsigned long long>(diagnostics.frames_returned),
          static_cast<unsigned long long>(lost), static_cast<unsigned long long>(late),
          static_cast<unsigned long long>(diagnostics.wkc_mismatches));
      std::printf("  round trip: p50 %.1f us, p99 %.1f us, max %.1f us\n",
                  static_cast<double>(diagnostics.round_trip.p50_ns) / 1e3,
                  static_cast<double>(diagnostics.round_trip.p99_ns) / 1e3,
                  static_cast<double>(diagnostics.round_trip.max_ns) / 1e3);
      if (timing.wakeup_latency.count() > 0) {
        std::printf("  wake-up latency: p50 %.1f us, p99 %.1f us, max %.1f us; %llu overruns\n",
                    static_cast<double>(timing.wakeup_latency.percentile_ns(0.50)) / 1e3,
                    static_cast<double>(timing.wakeup_latency.percentile_ns(0.99)) / 1e3,
                    static_cast<double>(timing.wakeup_latency.max_ns()) / 1e3,
                    static_cast<unsigned long long>(timing.overruns));
      }
      std::printf("  DC deviation: max %lld ns\n",
                  static_cast<long long>(diagnostics.dc_deviation_ns_max));
      std::printf("  final states: %s\n", final_states.dump().c_str());
    }
    if (faulted) {
      std::fprintf(stderr, "gearshift: bus fault: %s\n", ecm::describe(diagnostics.fault).c_str());
      return kExitFault;
    }
    if (!shutdown_error.empty()) {
      std::fprintf(stderr, "gearshift: bus error: %s\n", shutdown_error.c_str());
      return kExitFault;
    }
    return interrupted ? kExitInterrupted : kExitOk;
  });
}

// ---- slaves ----

struct SlavesArgs {
  std::string interface_name;
  unsigned count = 2;
  std::vector<std::string> injects;
  int priority = 80;
  bool no_realtime = false;
};

int run_slaves(const SlavesArgs& args) {
  std::vector<ec::sim::FaultSpec> faults;
  for (const std::string& text : args.injects) {
    ec::sim::FaultSpec spec = ec::sim::parse_fault_spec(text, "--inject");
    ec::sim::check_fault_spec(spec, args.count, "--inject");
    faults.push_back(spec);
  }
  return run_on_bus([&] {
    ec::RawSocketTransport transport(args.interface_name, ec::RawSocketTransport::Role::slaves);
    std::vector<ec::sim::SlaveConfig> configs;
    for (unsigned i = 0; i < args.count; ++i) {
      configs.push_back(ec::sim::generic_io_slave_config(i));
    }
    ec::sim::SlaveChain chain(std::move(configs));
    ec::sim::WireRunner runner(transport, chain, faults);
    // Real ESCs answer in hardware within a microsecond; the simulated ones
    // answer from this thread, so it runs SCHED_FIFO with locked memory when
    // the process may, or the round trips measure Linux's scheduler.
    realtime::RealtimeSettings realtime;
    realtime.enabled = !args.no_realtime;
    realtime.priority = args.priority;
    const realtime::RealtimeReport report = realtime::make_current_thread_realtime(realtime);
    for (const std::string& message : report.messages) {
      std::fprintf(stderr, "gearshift: warning: %s\n", message.c_str());
    }
    std::printf("serving %u simulated slave%s on %s (Ctrl-C stops)\n", args.count,
                args.count == 1 ? "" : "s", args.interface_name.c_str());
    for (const ec::sim::FaultSpec& spec : faults) {
      std::printf("  fault: %s\n", ec::sim::describe_fault(spec).c_str());
    }
    std::fflush(stdout);
    const ec::sim::WireRunnerCounts counts = runner.run(g_stop_requested);
    std::printf("%s: %llu frames received, %llu answered, %llu dropped, %llu faults applied\n",
                args.interface_name.c_str(),
                static_cast<unsigned long long>(counts.frames_received),
                static_cast<unsigned long long>(counts.frames_answered),
                static_cast<unsigned long long>(counts.frames_dropped),
                static_cast<unsigned long long>(counts.faults_applied));
    return kExitOk;
  });
}

// ---- statusword ----

struct StatuswordArgs {
  std::string value_text;
  bool given = false;
  bool json = false;
};

constexpr const char* kStatuswordExpected =
    "expected a 16-bit statusword, 0x0000 to 0xFFFF or 0 to 65535";

std::uint16_t parse_statusword(const std::string& text) {
  try {
    const std::vector<std::uint8_t> bytes =
        ec::encode_coe_value(ec::CoeType::u16, text, "STATUSWORD");
    return static_cast<std::uint16_t>(bytes[0] | (bytes[1] << 8U));
  } catch (const InputError&) {
    throw InputError("STATUSWORD", fmt::format("{}, got '{}'", kStatuswordExpected, text));
  }
}

int run_statusword(const StatuswordArgs& args) {
  if (!args.given) {
    throw InputError("STATUSWORD", fmt::format("{}, got nothing", kStatuswordExpected));
  }
  const std::uint16_t statusword = parse_statusword(args.value_text);
  if (!args.json) {
    std::printf("%s\n", cia402::describe_statusword(statusword).c_str());
    return kExitOk;
  }
  const cia402::State state = cia402::decode_state(statusword);
  nlohmann::json bits = nlohmann::json::array();
  for (unsigned bit = 0; bit < 16; ++bit) {
    if ((statusword & (1U << bit)) != 0) {
      bits.push_back({{"bit", bit}, {"name", cia402::statusword_bit_name(bit)}});
    }
  }
  std::printf("%s\n", nlohmann::json{{"statusword", statusword},
                                     {"hex", fmt::format("0x{:04X}", statusword)},
                                     {"state", cia402::to_string(state)},
                                     {"state_name", cia402::display_name(state)},
                                     {"bits", bits}}
                          .dump(2)
                          .c_str());
  return kExitOk;
}

CLI::Option* add_interface(CLI::App* cmd, std::string& name) {
  return cmd
      ->add_option("IFNAME", name, "Network interface of the EtherCAT bus (e.g. enp3s0, ecm0)")
      ->required();
}

}  // namespace

void add_ethercat_command(CLI::App& parent, Action& action) {
  CLI::App* ethercat = parent.add_subcommand(
      "ethercat",
      "The EtherCAT master: scan a bus, read and write SDOs, run the cyclic exchange; "
      "simulated slaves to try it on; decode a CiA 402 statusword (docs/ethercat.md)");
  ethercat->require_subcommand(1, 1);

  auto scan = std::make_shared<ScanArgs>();
  CLI::App* scan_cmd = ethercat->add_subcommand(
      "scan",
      "List every slave: position, station address, identity, name, AL state, mailbox "
      "protocols (resets the bus to INIT)");
  add_interface(scan_cmd, scan->interface_name);
  scan_cmd->add_flag("--json", scan->json, "Print JSON");
  scan_cmd->callback([scan, &action] { action = [scan] { return run_scan(*scan); }; });

  CLI::App* sdo_cmd = ethercat->add_subcommand("sdo", "Read or write one CoE object of a slave");
  sdo_cmd->require_subcommand(1, 1);
  const auto add_sdo_options = [](CLI::App* cmd, SdoArgs& args) {
    add_interface(cmd, args.interface_name);
    cmd->add_option("POSITION", args.position, "Slave position on the bus (0 = first)")
        ->required()
        ->check(integer_range(0U, static_cast<unsigned>(ecm::kMaxSlaves - 1)))
        ->type_name(integer_range_name(0U, static_cast<unsigned>(ecm::kMaxSlaves - 1)));
    cmd->add_option("INDEX:SUBINDEX", args.address_text,
                    "Object address in hexadecimal, e.g. 0x1018:01 or 6060:0")
        ->required();
  };
  auto read = std::make_shared<SdoArgs>();
  CLI::App* read_cmd = sdo_cmd->add_subcommand("read", "Upload one object and print its value");
  add_sdo_options(read_cmd, *read);
  read_cmd->add_option("--type", read->type_name,
                       fmt::format("How to show the value: {} (default: unsigned of the object's "
                                   "size, else octets)",
                                   ec::coe_type_names()));
  read_cmd->add_flag("--json", read->json, "Print JSON");
  read_cmd->callback([read, &action] { action = [read] { return run_sdo_read(*read); }; });

  auto write = std::make_shared<SdoArgs>();
  CLI::App* write_cmd = sdo_cmd->add_subcommand("write", "Download one value into an object");
  add_sdo_options(write_cmd, *write);
  write_cmd
      ->add_option("VALUE", write->value_text,
                   "The value: an integer (decimal or 0x-hex), a number, text, or hex bytes")
      ->required();
  write_cmd->add_option("--type", write->type_name,
                        fmt::format("Type of VALUE: {} (default: unsigned of the object's current "
                                    "size)",
                                    ec::coe_type_names()));
  write_cmd->callback([write, &action] { action = [write] { return run_sdo_write(*write); }; });

  auto cycle = std::make_shared<CycleArgs>();
  CLI::App* cycle_cmd = ethercat->add_subcommand(
      "cycle",
      "Bring every slave to OP and exchange process data at a fixed rate, then report "
      "frames, working counters, round trips and DC deviation");
  add_interface(cycle_cmd, cycle->interface_name);
  cycle_cmd->add_option("--rate", cycle->rate_hz, "Bus cycle rate in Hz (250 to 8000)")
      ->capture_default_str();
  cycle_cmd->add_option("--duration", cycle->duration_s, "How long to cycle, in s")
      ->capture_default_str();
  cycle_cmd->add_option("--priority", cycle->priority, "SCHED_FIFO priority of the cycle thread")
      ->check(integer_range(1, 99))
      ->type_name(integer_range_name(1, 99))
      ->capture_default_str();
  cycle_cmd->add_option("--cpu", cycle->cpu, "Pin the cycle thread to this CPU")
      ->check(integer_range(0, 1023))
      ->type_name(integer_range_name(0, 1023));
  cycle_cmd
      ->add_option("--lost-frames-limit", cycle->lost_frames_limit,
                   "Consecutive cycles without their frame back by the deadline that latch "
                   "the frames_lost fault")
      ->check(integer_range(1, 100000))
      ->type_name(integer_range_name(1, 100000))
      ->capture_default_str();
  cycle_cmd->add_flag("--no-realtime", cycle->no_realtime,
                      "Run the cycle thread with normal scheduling and unlocked memory");
  cycle_cmd->add_flag("--json", cycle->json, "Print JSON");
  cycle_cmd->callback([cycle, &action] { action = [cycle] { return run_cycle(*cycle); }; });

  auto slaves = std::make_shared<SlavesArgs>();
  CLI::App* slaves_cmd = ethercat->add_subcommand(
      "slaves",
      "Serve simulated EtherCAT slaves on a network interface (e.g. one end of a veth "
      "pair) until Ctrl-C, so that the master can be tried without a rig");
  add_interface(slaves_cmd, slaves->interface_name);
  slaves_cmd->add_option("--count", slaves->count, "Number of slaves in the line")
      ->check(integer_range(1U, static_cast<unsigned>(kMaxSimulatedSlaves)))
      ->type_name(integer_range_name(1U, static_cast<unsigned>(kMaxSimulatedSlaves)))
      ->capture_default_str();
  slaves_cmd->add_option(
      "--inject", slaves->injects,
      std::string("Inject a fault (repeatable): ") + std::string(ec::sim::fault_spec_help()));
  slaves_cmd->callback([slaves, &action] { action = [slaves] { return run_slaves(*slaves); }; });

  auto statusword = std::make_shared<StatuswordArgs>();
  CLI::App* statusword_cmd = ethercat->add_subcommand(
      "statusword",
      "Decode a CiA 402 statusword (0x6041): the drive state and every set bit; no bus needed");
  // Not ->required(): a missing value gets the same error as a bad one,
  // naming what is expected.
  CLI::Option* value =
      statusword_cmd->add_option("STATUSWORD", statusword->value_text,
                                 "The statusword: 0x-hexadecimal (0x0637) or decimal (1591)");
  statusword_cmd->add_flag("--json", statusword->json, "Print JSON");
  statusword_cmd->callback([statusword, value, &action] {
    statusword->given = value->count() > 0;
    action = [statusword] { return run_statusword(*statusword); };
  });
}

}  // namespace gearshift::app
