// A closed-loop session on the simulated lever: a device preset, a simulated
// operator running a maneuver, the minimal renderer, the control loop, a
// driver (simulated or wall-clock time) and the CSV logger, assembled and run.
// The CLI, the benchmarks and the end-to-end tests share it.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "gearshift/calibration/calibration.hpp"
#include "gearshift/control/control_loop.hpp"
#include "gearshift/control/drivers.hpp"
#include "gearshift/control/telemetry.hpp"
#include "gearshift/control/timing_stats.hpp"
#include "gearshift/device/fault_injector.hpp"
#include "gearshift/estimation/velocity_estimator.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/csv_logger.hpp"
#include "gearshift/realtime/realtime_thread.hpp"
#include "gearshift/render/gearbox_renderer.hpp"
#include "gearshift/render/spring_wall_renderer.hpp"
#include "gearshift/sim/lever_model.hpp"
#include "gearshift/sim/maneuver.hpp"
#include "gearshift/sim/simulated_lever.hpp"
#include "gearshift/sim/simulated_operator.hpp"
#include "gearshift/stability/method_factory.hpp"
#include "gearshift/stability/stability_filter.hpp"

namespace gearshift::session {

struct SimulationOptions {
  std::string device;                 // preset name or TOML path; empty = default preset
  std::optional<double> rate_hz;      // default: the preset's default rate
  std::optional<double> duration_s;   // default: the maneuver's length + settle time
  std::vector<std::string> maneuver;  // empty = default_maneuver()
  std::string grip{"relaxed"};
  std::uint64_t seed{1};
  std::string log_path;  // empty = no CSV log
  // Where the last cycles go when a fault latches (io/fault_dump.hpp);
  // empty = no dump.
  std::string fault_dump_path;
  bool realtime{false};  // wall clock with absolute deadlines
  // With realtime: the control thread's SCHED_FIFO priority (1..99) and the
  // CPU it is pinned to (-1: any); realtime/realtime_thread.hpp.
  int realtime_priority{80};
  int realtime_cpu{-1};
  // With realtime: a command held longer than this latches ControlStall
  // (control/drivers.hpp); 0: never. check_stall_limit() says what is valid.
  double stall_limit_s{control::DriverSettings{}.stall_limit_s};
  std::string gearbox;  // profile name or TOML path; empty = spring-wall demo renderer
  // Stability method per knob axis (stability/method_factory.hpp grammar),
  // or "auto": tdpa when a gearbox is rendered (its walls and end stops,
  // 60-80 N/mm, bounce as plain sampled walls under the selection springs'
  // preload: docs/gearbox-rendering.md), none on the spring-wall demo. The
  // per-axis fields override `stability` when not empty.
  std::string stability{"auto"};
  std::string selection_stability;
  std::string engagement_stability;
  // Velocity estimator (estimation/estimator_factory.hpp grammar).
  std::string estimator{"bd"};
  // Motor torque ripple and cogging compensation: "off", "identify" (the
  // thesis's calibration: sweeps on a calibration copy of the simulated
  // device, once per device and process), "model" (the plant's own map, the
  // ideal), or "auto" (identify when a gearbox is rendered, off otherwise).
  std::string ripple_compensation{"auto"};
  // The operator waits for a lagging knob (sim::Pacing), as a driver does,
  // and anticipates the force at the knob rather than at its plan; the
  // session then runs until the plan is done plus the settle time, at most
  // kMaxPacedStretch times the plan's length. Off here: the plan runs on its
  // own clock, so that an experiment times its pushes and compares a
  // rendering along a known path. `gearshift simulate` turns it on by
  // default: unpaced, a plan that ran on while the synchronizer held the
  // knob left gears unreached (C635 with the relaxed grip reached 1 2 5 6 R).
  bool wait_for_knob{false};
  // Peak speed of the planner's moves and shifts (sim::PlannerSettings);
  // default 0.5 m/s.
  std::optional<double> shift_speed_m_s;
  // Replaces default_renderer_params() when there is no gearbox.
  std::optional<render::SpringWallParams> spring_wall;
  // No fresh reading for longer than this latches device_timeout
  // (control::WatchdogConfig).
  double communication_timeout_s{control::WatchdogConfig{}.communication_timeout_s};
  // The command that asked for the session, for the log's provenance lines
  // (the CLI gives its own); empty = not written.
  std::string command_line;
  // A calibration of the device (calibration/calibration_file.hpp, loaded
  // with --calibration): the rendering then uses its torque coefficient,
  // gravity, damping and friction and its ripple map (apply_calibration);
  // null: the preset's figures. calibration_path names it in the log.
  std::shared_ptr<const calibration::Calibration> calibration;
  std::string calibration_path;
  // The simulated plant when it is not the preset's (a test of a wrong
  // preset, calibration/bench.hpp plant_with_preset_drives); empty: the
  // preset's own.
  std::string plant;
};

// The ripple compensation `mode` becomes with `calibration` (may be null):
// "auto" takes the calibration's map when it has one; "calibration"
// without one is an InputError naming --ripple-compensation.
std::string resolve_ripple_mode(const std::string& mode,
                                const calibration::Calibration* calibration, bool renders_gearbox,
                                bool simulated);

// The compensator `mode` ("off", "identify", "model") gives for this device
// at this rate; "identify" is computed once per device name and process.
control::RippleCompensator make_ripple_compensator(const sim::LeverModel& model,
                                                   const std::string& mode, double rate_hz);

// The method spec a knob axis runs: its own option (--selection-method,
// --engagement-method) when given, else --method for both; "auto" is tdpa
// with a gearbox and none without (SimulationOptions::stability).
std::string axis_method_spec(const SimulationOptions& options, const std::string& axis_spec,
                             bool renders_gearbox);

// The stability method a knob axis runs, parsed (InputError naming
// `option`, or --method when the axis has no spec of its own).
stability::MethodSpec parse_axis_method_spec(const SimulationOptions& options,
                                             const std::string& axis_spec, const char* option,
                                             bool renders_gearbox);
// InputError naming the option unless the control stack's own options
// (--method, --selection-method, --engagement-method, --estimator) parse as
// ControlStack parses them: a session on a bus checks them before it opens
// the bus.
void check_control_options(const SimulationOptions& options, const device::DeviceCapabilities& caps,
                           bool renders_gearbox);

// The control rate a session runs at: `rate_hz` or the preset's default;
// InputError("--rate", ...) unless the device supports that cycle time
// (listing the supported rates).
double resolve_control_rate(const sim::LeverModel& model, std::optional<double> rate_hz);

// The device facts the stability methods need, per knob axis {selection,
// engagement}: knob-equivalent damping b / R^2 and resolution R * dtheta.
std::array<stability::AxisContext, 2> stability_axis_contexts(
    const device::DeviceCapabilities& caps, double rate_hz);

// InputError("--stall-limit", ...) unless `limit_s` is 0 (never) or in
// [2 periods, 10 s]: shorter than two periods would trip on an ordinary
// wake-up, and a stall of seconds is no protection.
void check_stall_limit(double limit_s, double rate_hz);
// InputError("--communication-timeout", ...) unless `timeout_s` is in
// [2 periods, 1 s].
void check_communication_timeout(double timeout_s, double rate_hz);

// The representative session `make demo` runs: a shift sequence through the
// generic H, a press into the virtual wall, and an engagement sweep.
const std::vector<std::string>& default_maneuver();
// Renderer used until gearbox rendering exists: a soft centring spring and a
// wall beyond the 5-6 plane (selection +35 mm).
render::SpringWallParams default_renderer_params();
// With a gearbox: every gear of the profile in order, then reverse:
// "sequence:N,1,2,...,N,R,N".
std::vector<std::string> default_gearbox_maneuver(const gearbox::GearboxProfile& profile);
// Where the operator finds each gear: plane selection and engaged position.
sim::ShiftPattern shift_pattern_from(const gearbox::GearboxProfile& profile);
// The operator's internal model of `profile` (a renderer of its own fed with
// the planned path, or with the knob when the operator waits for it). The
// profile must outlive it.
std::unique_ptr<sim::ForceExpectation> make_gearbox_expectation(
    const gearbox::GearboxProfile& profile, bool follows_the_knob);
// {min, max} of the knob's selection and of its engagement at the device's
// joint limits (an axis may map to the knob with either sign).
std::array<Vec2, 2> knob_workspace(const sim::LeverModel& model);
// The largest |selection| and |engagement| the knob reaches on both sides of
// neutral: on each axis the nearer joint limit.
Vec2 knob_reach_m(const sim::LeverModel& model);
// InputError unless the profile's pattern lies inside the device's
// workspace at the knob (io::check_gearbox_fits_workspace).
void check_gearbox_fits_device(const gearbox::GearboxProfile& profile,
                               const sim::LeverModel& model);
// The force each knob axis may be given: kForceHeadroom of the weaker
// joint's peak torque at the knob, at most 150 N (the safety envelope's
// max_knob_force_n, per axis).
double knob_force_budget_n(const device::DeviceCapabilities& caps);
// The largest |force| of any of the profile's curves (its knots).
double profile_peak_force_n(const gearbox::GearboxProfile& profile);
// A part of the profile whose largest force (over its curves' knots) the
// device cannot give at the knob: rendered clipped, so the synchronizer,
// the detents or the inhibitor it holds feel weaker than the profile says,
// and a hand can push through at the limit.
struct ForceShortfall {
  std::string part;    // "gear 1", "crossgate", "reverse inhibitor"
  std::string where;   // which curve: "push", "pull", "across the gate"
  double peak_n{0.0};  // the part's largest |force|
};
// Every part of the profile above knob_force_budget_n, in the profile's order
// (gears, then the crossgate and the reverse inhibitor); empty when it fits.
std::vector<ForceShortfall> force_shortfalls(const gearbox::GearboxProfile& profile,
                                             const sim::LeverModel& model);
// A one-line warning naming the parts of force_shortfalls, else empty.
// `simulate` prints it and renders the profile clipped; `gearbox check
// --device` fails on it.
std::string force_budget_warning(const gearbox::GearboxProfile& profile,
                                 const sim::LeverModel& model);
// Time the lever is left to settle after the maneuver when no duration is given.
inline constexpr double kSettleTimeS = 0.5;
inline constexpr double kMaxPacedStretch = 4.0;

// The control side of a session on any device, wired together with stable
// addresses: the renderer (the gearbox, or the spring-and-wall scene), the
// stability method, the velocity estimators, the telemetry ring and the
// control loop, configured from the device's preset. Uses the options'
// control fields only (stability, estimator, ripple_compensation,
// spring_wall). `gearbox` (may be null) must outlive it; the gearbox
// renderer starts from `initial_knob_m`.
class ControlStack {
 public:
  ControlStack(device::Device& device, const sim::LeverModel& model,
               const SimulationOptions& options, double rate_hz,
               const gearbox::GearboxProfile* gearbox, Vec2 initial_knob_m = {});
  ControlStack(const ControlStack&) = delete;
  ControlStack& operator=(const ControlStack&) = delete;
  ~ControlStack();

  control::ControlLoop& loop() noexcept { return *loop_; }
  render::GearboxRenderer* gearbox_renderer() noexcept { return gearbox_renderer_; }
  stability::AxisStabilityFilter& stability() noexcept { return *stability_; }
  render::Renderer& renderer() noexcept { return *renderer_; }
  control::TelemetryRing& telemetry() noexcept { return *telemetry_; }

 private:
  std::unique_ptr<render::Renderer> renderer_;
  render::GearboxRenderer* gearbox_renderer_{nullptr};
  std::unique_ptr<stability::AxisStabilityFilter> stability_;
  std::array<std::unique_ptr<estimation::VelocityEstimator>, device::kAxisCount> estimators_;
  std::unique_ptr<control::TelemetryRing> telemetry_;
  std::unique_ptr<control::ControlLoop> loop_;
};

// Everything of one simulated rig, wired together, with stable addresses:
// the plant, the simulated operator on its knob, a fault injector between
// them and the control stack.
class SimulationRig {
 public:
  // `gearbox` (may be null) selects gearbox rendering; it must outlive the rig.
  SimulationRig(const sim::LeverModel& model, const SimulationOptions& options, double rate_hz,
                const gearbox::GearboxProfile* gearbox = nullptr,
                const sim::PlannerSettings& planner = {});
  SimulationRig(const SimulationRig&) = delete;
  SimulationRig& operator=(const SimulationRig&) = delete;
  ~SimulationRig();

  control::ControlLoop& loop() noexcept { return control_->loop(); }
  sim::SimulatedLever& plant() noexcept { return *plant_; }
  sim::SimulatedOperator& simulated_operator() noexcept { return *operator_; }
  // Null unless the rig renders a gearbox.
  render::GearboxRenderer* gearbox_renderer() noexcept { return control_->gearbox_renderer(); }
  stability::AxisStabilityFilter& stability() noexcept { return control_->stability(); }
  render::Renderer& renderer() noexcept { return control_->renderer(); }
  control::TelemetryRing& telemetry() noexcept { return control_->telemetry(); }
  // Between the plant and the loop: arms bus and drive faults for tests and
  // the dashboard's test hook (device/fault_injector.hpp).
  device::FaultInjector& fault_injector() noexcept { return *injector_; }
  double period_s() const noexcept { return period_s_; }

  // One cycle as the simulated-time driver runs it: tick, then physics.
  void cycle(double time_s) noexcept {
    loop().tick(time_s);
    plant_->advance(period_s_);
  }

 private:
  double period_s_;
  std::unique_ptr<sim::SimulatedLever> plant_;
  std::unique_ptr<sim::SimulatedOperator> operator_;
  // The operator's internal model of the gearbox (a second renderer fed with
  // the planned path), null without a gearbox.
  std::unique_ptr<sim::ForceExpectation> expectation_;
  std::unique_ptr<device::FaultInjector> injector_;
  std::unique_ptr<ControlStack> control_;
};

struct StepSummary {
  std::string text;
  double start_s{0.0};
  double end_s{0.0};
  Vec2 target_m{};
  Vec2 final_knob_position_m{};
  double peak_commanded_force_n{0.0};
  double peak_operator_force_n{0.0};
};

struct GearPeak {
  std::string gear;
  double peak_engagement_force_n{0.0};  // largest commanded engagement force while moving it
};

// What a session checks about itself after the run, so that one that
// rendered nothing or broke its gearbox's interlock does not pass for a
// success (docs/safety.md, "Session checks"; `simulate` exits with status 1).
struct SessionChecks {
  // Rendered force. requested: the largest force the renderer asked for;
  // delivered: the largest the device was commanded; reference: what the
  // delivered force is judged against, the request or, with a gearbox, the
  // profile's own peak (its knots) when that is smaller (a hand pushing deep
  // into a wall asks for more than any device gives). Judged only when the
  // request was substantial (kSubstantialForceN).
  double requested_force_n{0.0};
  double delivered_force_n{0.0};
  double reference_force_n{0.0};
  bool rendered_force{true};
  // With a gearbox: the soft start ramped the forces in fully at some point
  // (max_ramp_scale reached 1). A session that ended first (shorter than
  // the ramp, or faulted within it) never rendered its profile, whatever it
  // asked for: it fails rendered_force too.
  double max_ramp_scale{1.0};
  bool ramped_in{true};
  // The interlock, with a gearbox: two gears engaged, the plane changed
  // while a gear was engaged, and ticks with a wall penetrated beyond the
  // allowed depth while the device was below its knob-force and joint-torque
  // limits (it could have pushed harder: the wall or its method let the knob
  // through). A device at its limit, overpowered by the hand, counts in the
  // renderer's wall_penetration only: a limit of the device, which
  // `gearbox check --device` warns about, not a failure of the session.
  bool has_gearbox{false};
  std::uint32_t two_gears{0};
  std::uint32_t gate_crossing_engaged{0};
  std::uint32_t wall_penetration_below_limit{0};
  // Ticks with a wall penetrated beyond the allowed depth during or just
  // after cycles without a fresh reading (a bus or device silence: zero
  // torque meanwhile, by design): the silence's, not the rendering's, and
  // not counted above (session/penetration_attribution.hpp).
  std::uint32_t wall_penetration_after_missed_readings{0};
  bool interlock{true};

  bool passed() const noexcept { return rendered_force && ramped_in && interlock; }
};

// Below this the session asked for no force worth judging (a hold in free
// space); the shipped profiles' detent crests alone are 9-14 N.
inline constexpr double kSubstantialForceN = 5.0;
// The delivered force must reach this fraction of the reference: a device
// that cannot give a quarter of a profile's peak renders no recognisable
// synchronizer or wall (assumption; thesis-dc gives 0.6 of C635's 93 N).
inline constexpr double kMinDeliveredFraction = 0.25;

// Whether this tick's wall or end stop is penetrated beyond the profile's
// allowed depth while the device was below its knob-force and joint-torque
// limits (the ticks SessionChecks::wall_penetration_below_limit counts).
// Real-time safe: a live session may count them on the control thread.
bool wall_gave_way_below_limits(const render::GearboxRenderer& gearbox,
                                const control::TelemetrySample& sample) noexcept;

// The checks from the run's figures (`profile_peak_force_n` <= 0 without a
// gearbox; `max_ramp_scale`, how far the soft start got, is judged with a
// gearbox only). Pure: the session and the tests share it.
SessionChecks judge_session(double requested_force_n, double delivered_force_n,
                            double profile_peak_force_n,
                            const render::GearboxViolations* violations,
                            std::uint32_t wall_penetration_below_limit,
                            double max_ramp_scale = 1.0);
// One line naming the first failed check and its figures, empty when all pass.
std::string failed_check_message(const SessionChecks& checks);

// What the control side assumes of one axis of the device (the preset's
// figures, or the calibration's where one is loaded), at the knob: the
// torque coefficient the commands are divided by, the device's damping and
// Coulomb friction, and the stiffest wall these make passive at the rate
// (stability::check_passivity's binding limit with B = 0: Colgate's 2 b / T,
// the quantization bound 2 f_c / Delta or the delay's rule of thumb).
struct AxisAssumptions {
  double torque_coefficient{1.0};
  double damping_n_s_per_m{0.0};
  double coulomb_n{0.0};
  double largest_passive_wall_n_per_m{0.0};
  std::string passive_wall_limit;
};
std::array<AxisAssumptions, device::kAxisCount> device_assumptions(
    const device::DeviceCapabilities& preset, const calibration::Calibration* calibration,
    double rate_hz);

struct SimulationResult {
  std::string device;
  std::string device_description;
  std::string grip;
  // The stability method each knob axis ran ("auto" resolved).
  std::string selection_stability;
  std::string engagement_stability;
  std::vector<std::string> maneuver;
  std::uint64_t seed{0};
  bool realtime{false};
  double control_rate_hz{0.0};
  int physics_substeps{0};
  std::uint64_t ticks{0};
  double sim_time_s{0.0};
  double wall_time_s{0.0};
  double realtime_factor{0.0};
  std::uint64_t overruns{0};
  std::uint64_t missed_deadlines{0};
  // Wall clock only: the cycle timing figures, and what the control thread
  // obtained of its real-time settings.
  control::CycleTimingSummary timing{};
  realtime::RealtimeReport realtime_report{};
  std::uint64_t telemetry_dropped{0};  // samples the log lost (0 without a log)
  std::uint64_t samples_logged{0};
  double max_knob_force_n{0.0};      // largest commanded knob force
  double max_operator_force_n{0.0};  // largest force of the hand on the knob
  Vec2 final_knob_position_m{};      // measured, {selection, engagement}
  std::string fault{"none"};
  bool stopped_early{false};
  std::string log_path;
  std::string fault_dump_path;  // written (a fault latched), else empty
  std::vector<StepSummary> steps;
  std::string gearbox;                            // profile name, empty without one
  std::vector<std::string> gears_reached;         // gears in the order they became engaged
  std::vector<GearPeak> peak_engagement_force_n;  // per gear of the profile
  render::GearboxViolations violations{};
  SessionChecks checks{};
  // Measured knob position every kPathSampleS, for the summary's map.
  std::vector<Vec2> knob_path_m;
  // What the rendering assumed of the device, and the calibration and the
  // simulated plant when they were given.
  std::array<AxisAssumptions, device::kAxisCount> assumed{};
  std::string calibration_path;
  std::string plant;
};

inline constexpr double kPathSampleS = 0.005;

// Validates the options (InputError naming the option on bad values),
// assembles the rig and runs it. `stop` (may be null) ends the run early; the
// log is still complete up to that point.
SimulationResult run_simulation(const SimulationOptions& options,
                                const std::atomic<bool>* stop = nullptr);

// The telemetry log's provenance lines (io::CsvTelemetryLogger writes them
// as "# key: value" before the header; docs/telemetry.md): gearshift's
// version, the command line, the device, the gearbox (as given, a file as an
// absolute path, with its name and io::gearbox_profile_fingerprint; without
// one, the spring-wall scene's spring and wall), the stability method of each
// axis, the estimator, the ripple compensation, the rate and the clock; and
// with a simulated operator (`maneuver` not null) its grip, seed and maneuver.
io::LogMetadata log_provenance(const SimulationOptions& options, const sim::LeverModel& model,
                               double rate_hz, const gearbox::GearboxProfile* profile,
                               const std::vector<std::string>* maneuver);

nlohmann::json to_json(const SimulationResult& result);
nlohmann::json to_json(const SessionChecks& checks);
// {two_gears, gate_crossing_engaged, wall_penetration}: the summaries'
// "violation_counts".
nlohmann::json violation_counts_json(const render::GearboxViolations& violations);
// The cycle timing figures (microseconds) and what the control thread obtained
// of its real-time settings, as the JSON summaries print them.
nlohmann::json to_json(const control::CycleTimingSummary& timing);
nlohmann::json to_json(const realtime::RealtimeReport& report);

}  // namespace gearshift::session
