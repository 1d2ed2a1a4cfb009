// A simulated rig assembled from the options of `gearshift rig` (the same
// device presets, grips, maneuvers and gearboxes as `gearshift simulate`,
// resolved the same way, so that a rig run and a simulate run with the same
// options meet the same hand), and what it reports when it stops. Not
// real-time: set-up and summary only; the rig itself serves frames.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "gearshift/ethercat_sim/wire_runner.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/rig/rig_fault.hpp"
#include "gearshift/rig/simulated_rig.hpp"
#include "gearshift/sim/simulated_operator.hpp"

namespace gearshift::rig {

struct RigOptions {
  std::string device;  // preset name or TOML path; empty = the default preset
  std::string grip{"relaxed"};
  std::vector<std::string> maneuver;  // empty: simulate's default for the gearbox (or none)
  // The gearbox as the driver knows the car: its shift pattern names the
  // gears of a maneuver, and the operator anticipates its forces. Empty: the
  // generic H pattern, no anticipation.
  std::string gearbox;
  std::uint64_t seed{1};
  std::vector<std::string> faults;  // --fault specs
  // The operator waits for a lagging knob (sim::Pacing), as with
  // `simulate --wait-for-knob`.
  bool wait_for_knob{false};
};

class RigSession {
 public:
  // Validates everything (InputError naming the option: --device, --grip,
  // --maneuver, --gearbox, --fault) before anything serves.
  explicit RigSession(const RigOptions& options);
  ~RigSession();
  RigSession(const RigSession&) = delete;
  RigSession& operator=(const RigSession&) = delete;

  SimulatedRig& rig() noexcept { return *rig_; }
  const SimulatedRig& rig() const noexcept { return *rig_; }
  const std::string& device_name() const noexcept { return device_name_; }
  const std::string& gearbox_name() const noexcept { return gearbox_name_; }
  const std::vector<std::string>& maneuver() const noexcept { return maneuver_; }
  const RigOptions& options() const noexcept { return options_; }

 private:
  RigOptions options_;
  std::string device_name_;
  std::string gearbox_name_;
  std::vector<std::string> maneuver_;
  std::optional<gearbox::GearboxProfile> profile_;
  std::unique_ptr<sim::ForceExpectation> expectation_;
  std::unique_ptr<SimulatedRig> rig_;
};

struct DriveSummary {
  std::string axis;      // "selection", "engagement"
  std::string al_state;  // "OP", "SAFEOP", ...
  std::string state;     // CiA 402, snake_case
  std::uint16_t statusword{0};
  std::uint16_t fault_number{0};  // 0x2001:01
  std::uint16_t error_code{0};    // 0x603F
};

struct FaultSummary {
  std::string spec;
  std::string description;
  std::optional<double> struck_s;  // on the rig's clock
  std::optional<double> ended_s;
};

struct RigSummary {
  std::string interface_name;
  std::string device;
  std::string gearbox;  // empty: none
  std::string grip;
  std::uint64_t seed{0};
  std::vector<std::string> maneuver;
  ethercat::sim::WireRunnerCounts wire{};
  std::uint64_t frames{0};
  std::uint64_t frames_dropped_by_fault{0};
  std::uint64_t periods{0};  // process-data frames
  double period_us{0.0};
  bool plan_started{false};
  double plan_started_after_s{0.0};  // process data before the plan (periods x period)
  double rig_time_s{0.0};            // since the plan started
  double plan_duration_s{0.0};
  bool plan_finished{false};
  std::vector<FaultSummary> faults;
  std::vector<DriveSummary> drives;
  Vec2 final_knob_position_m{};
};

RigSummary summarize(const RigSession& session, const std::string& interface_name,
                     const ethercat::sim::WireRunnerCounts& wire);
nlohmann::json to_json(const RigSummary& summary);
// The human-readable summary, several lines, each ending in '\n'.
std::string format_summary(const RigSummary& summary);

}  // namespace gearshift::rig
