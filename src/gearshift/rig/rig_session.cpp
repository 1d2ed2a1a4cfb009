#include "gearshift/rig/rig_session.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "gearshift/cia402/statusword.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "gearshift/sim/hand.hpp"
#include "gearshift/sim/maneuver.hpp"
#include "gearshift/sim/shift_pattern.hpp"

namespace gearshift::rig {
namespace {

constexpr const char* kAxisNames[kRigAxes] = {"selection", "engagement"};

std::optional<double> period_seconds(const std::optional<std::uint64_t>& period, double period_s) {
  if (!period) {
    return std::nullopt;
  }
  return static_cast<double>(*period) * period_s;
}

nlohmann::json optional_json(const std::optional<double>& value) {
  return value ? nlohmann::json(*value) : nlohmann::json(nullptr);
}

}  // namespace

RigSession::RigSession(const RigOptions& options) : options_(options) {
  sim::LeverModel model = io::load_device_preset(
      options.device.empty() ? std::string(io::kDefaultDevicePreset) : options.device);
  device_name_ = model.name;
  const sim::GripPreset& grip = sim::grip_preset(options.grip);
  std::vector<RigFault> faults;
  for (const std::string& text : options.faults) {
    faults.push_back(parse_rig_fault(text));
  }
  // As the built-in session does (session::SimulationRig): the pattern and
  // the anticipation of the gearbox, the default maneuver for it, the
  // default pacing and planner.
  if (!options.gearbox.empty()) {
    profile_ = io::load_gearbox_profile(options.gearbox, "--gearbox");
    session::check_gearbox_fits_device(*profile_, model);
    gearbox_name_ = profile_->name;
    expectation_ = session::make_gearbox_expectation(*profile_, options.wait_for_knob);
  }
  maneuver_ = !options.maneuver.empty() ? options.maneuver
              : profile_                ? session::default_gearbox_maneuver(*profile_)
                                        : session::default_maneuver();
  const sim::ShiftPattern pattern =
      profile_ ? session::shift_pattern_from(*profile_) : sim::default_shift_pattern();
  RigSetup setup;
  setup.plan = sim::ManeuverPlan::compile(maneuver_, pattern, Vec2{});
  setup.model = std::move(model);
  setup.grip = grip;
  setup.expectation = expectation_.get();
  setup.pacing.wait_for_knob = options.wait_for_knob;
  setup.seed = options.seed;
  setup.faults = std::move(faults);
  rig_ = std::make_unique<SimulatedRig>(std::move(setup));
}

RigSession::~RigSession() = default;

RigSummary summarize(const RigSession& session, const std::string& interface_name,
                     const ethercat::sim::WireRunnerCounts& wire) {
  const SimulatedRig& rig = session.rig();
  const RigCounters& counters = rig.counters();
  const double period_s = static_cast<double>(rig.period_ns()) * 1e-9;
  RigSummary s;
  s.interface_name = interface_name;
  s.device = session.device_name();
  s.gearbox = session.gearbox_name();
  s.grip = session.options().grip;
  s.seed = session.options().seed;
  s.maneuver = session.maneuver();
  s.wire = wire;
  s.frames = counters.frames;
  s.frames_dropped_by_fault = counters.dropped_by_fault;
  s.periods = counters.periods;
  s.period_us = period_s * 1e6;
  s.plan_started = counters.plan_start_period.has_value();
  s.plan_started_after_s = period_seconds(counters.plan_start_period, period_s).value_or(0.0);
  s.rig_time_s = rig.rig_time_s();
  s.plan_duration_s = rig.hand().plan().duration_s();
  s.plan_finished = s.plan_started && rig.hand().finished();
  for (const FaultRecord& record : rig.faults()) {
    s.faults.push_back({record.fault.text, describe(record.fault),
                        period_seconds(record.struck_period, period_s),
                        period_seconds(record.ended_period, period_s)});
  }
  for (std::size_t axis = 0; axis < kRigAxes; ++axis) {
    const AkdDrive& drive = rig.drive(axis);
    s.drives.push_back({kAxisNames[axis],
                        std::string(ethercat::al_state_name(rig.drive_al_state(axis))),
                        cia402::to_string(drive.state()), drive.state_machine().statusword(),
                        drive.fault_number(), drive.state_machine().error_code()});
  }
  s.final_knob_position_m = rig.plant().truth().knob_position_m;
  return s;
}

nlohmann::json to_json(const RigSummary& s) {
  nlohmann::json faults = nlohmann::json::array();
  for (const FaultSummary& f : s.faults) {
    faults.push_back({{"spec", f.spec},
                      {"description", f.description},
                      {"struck_s", optional_json(f.struck_s)},
                      {"ended_s", optional_json(f.ended_s)}});
  }
  nlohmann::json drives = nlohmann::json::array();
  for (const DriveSummary& d : s.drives) {
    drives.push_back({{"axis", d.axis},
                      {"al_state", d.al_state},
                      {"state", d.state},
                      {"statusword", d.statusword},
                      {"fault_number", d.fault_number},
                      {"error_code", d.error_code}});
  }
  return {{"interface", s.interface_name},
          {"device", s.device},
          {"gearbox", s.gearbox.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.gearbox)},
          {"grip", s.grip},
          {"seed", s.seed},
          {"maneuver", s.maneuver},
          {"frames_received", s.wire.frames_received},
          {"frames_answered", s.wire.frames_answered},
          {"frames_dropped", s.wire.frames_dropped},
          {"frames_dropped_by_fault", s.frames_dropped_by_fault},
          {"process_data_frames", s.periods},
          {"period_us", s.period_us},
          {"plan_started", s.plan_started},
          {"plan_started_after_s", s.plan_started_after_s},
          {"rig_time_s", s.rig_time_s},
          {"plan_duration_s", s.plan_duration_s},
          {"plan_finished", s.plan_finished},
          {"faults", faults},
          {"drives", drives},
          {"final_knob_position_m",
           {{"selection", s.final_knob_position_m.x}, {"engagement", s.final_knob_position_m.y}}}};
}

std::string format_summary(const RigSummary& s) {
  std::string out = fmt::format(
      "{}: {} frames received, {} answered, {} dropped ({} by faults); {} process-data frames of "
      "{:g} us\n",
      s.interface_name, s.wire.frames_received, s.wire.frames_answered, s.wire.frames_dropped,
      s.frames_dropped_by_fault, s.periods, s.period_us);
  if (s.plan_started) {
    out += fmt::format(
        "plan: started after {:.3f} s of process data (both drives in Operation enabled), "
        "{:.3f} s of {:.3f} s run{}\n",
        s.plan_started_after_s, s.rig_time_s, s.plan_duration_s,
        s.plan_finished ? ", finished" : "");
  } else {
    out += "plan: not started (the drives were never both in Operation enabled)\n";
  }
  for (const FaultSummary& f : s.faults) {
    out += fmt::format(
        "fault: {}: {}\n", f.description,
        !f.struck_s ? std::string("not reached")
        : f.ended_s ? fmt::format("struck at {:.4f} s, ended at {:.4f} s", *f.struck_s, *f.ended_s)
                    : fmt::format("struck at {:.4f} s", *f.struck_s));
  }
  for (const DriveSummary& d : s.drives) {
    out += fmt::format("{} drive: {}, {} (statusword 0x{:04X}", d.axis, d.al_state, d.state,
                       d.statusword);
    if (d.fault_number != 0 || d.error_code != 0) {
      out += fmt::format(", AKD fault {}, 0x603F = 0x{:04X}", d.fault_number, d.error_code);
    }
    out += ")\n";
  }
  out += fmt::format("final knob ({:+.1f}, {:+.1f}) mm\n", s.final_knob_position_m.x * 1e3,
                     s.final_knob_position_m.y * 1e3);
  return out;
}

}  // namespace gearshift::rig
