// Device preset loader (docs/device-format.md): TOML -> sim::LeverModel.
//
// Every table is read through a Section that knows its allowed keys, so a typo
// is reported as an unknown key before the (then missing) required key; every
// number is read inside its key's range (kDeviceRanges); every error names the
// file, the line and the full key path on one line.
#include "gearshift/io/device_preset.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/value_range.hpp"
#include "gearshift/io/embedded_presets.hpp"
#include "gearshift/io/toml_input.hpp"
#include "gearshift/sim/lever_model.hpp"

namespace gearshift::io {
namespace {

using namespace toml_input;  // NOLINT(google-build-using-namespace): io-internal helpers

constexpr std::string_view kFormatTag = "gearshift-device";
constexpr std::int64_t kFormatVersion = 1;
constexpr int kMinPhysicsSubsteps = 20;  // sim/lever_model.hpp: ">= 20"
constexpr int kMaxPhysicsSubsteps = 1000;
// CiA 402 object 0x6063 (position actual internal value) is an INTEGER32, the
// register the counts come from (CiA 402; Kollmorgen AKD webhelp, object 6063h).
constexpr std::int64_t kMinRegisterCount = -2147483648LL;
constexpr std::int64_t kMaxRegisterCount = 2147483647LL;
// Peak force at the knob, Kt * peak current * ratio / R, per axis. Below 1 N
// no haptic device is built (assumption; a Phantom Omni gives 3.3 N, recalled);
// above 1000 N it is five times what a hand pushes on a gear lever (up to
// ~150-200 N; assumption).
constexpr double kMinPeakKnobForceN = 1.0;
constexpr double kMaxPeakKnobForceN = 1000.0;
// A torque reference coarser than 1 % of the peak torque renders a
// synchronizer plateau in a handful of steps (assumption; the presets' DAC and
// per-mille unit are 0.03-0.05 %).
constexpr double kMaxLsbFractionOfPeak = 0.01;
// Encoder noise above one degree of motor angle is a broken sensor (assumption;
// resolvers are specified to a few to 20 arcmin).
constexpr double kMaxNoiseFractionOfRevolution = 1.0 / 360.0;

// The plausible range of every numeric key (docs/device-format.md lists them
// with these reasons). All are assumptions for a desktop haptic lever unless a
// source is named.
constexpr KeyRange kDeviceRanges[] = {
    // Haptic loops run at 0.1-10 kHz (the thesis at 1-4 kHz; the AKD's
    // EtherCAT cycles are 0.25-4 ms, Kollmorgen AKD EtherCAT manual 4.9-4.11).
    {"default_rate_hz", {.min = 100.0, .max = 10000.0, .unit = "Hz"}},
    {"supported_cycle_times_s", {.min = 1e-4, .max = 0.01, .unit = "s"}},
    // Gear levers stand 0.2-0.3 m above the pivot (assumption).
    {"geometry.lever_length_m", {.min = 0.05, .max = 1.0, .unit = "m"}},
    {"geometry.knob_height_m", {.min = 0.0, .max = 0.3, .unit = "m"}},
    {"gravity.lever_mass_kg", {.min = 0.0, .max = 10.0, .unit = "kg"}},
    {"gravity.com_distance_m", {.min = 0.0, .max = 1.3, .unit = "m"}},
    // 10 kg at 0.3 m is 0.9 kg*m^2; the presets have 0.005-0.006.
    {"lever_inertia_kg_m2", positive_up_to(1.0, "kg*m^2")},
    // Motors that exist: from coreless micro motors (maxon RE 8, ~2 mN*m/A,
    // rotor ~1e-8 kg*m^2) to large servo motors (Kollmorgen AKM8, a few
    // N*m/A, rotor ~1e-2 kg*m^2); recalled from the catalogues.
    {"motor.torque_constant_nm_per_a", {.min = 0.001, .max = 10.0, .unit = "N*m/A"}},
    {"motor.rotor_inertia_kg_m2", {.min = 1e-9, .max = 0.01, .unit = "kg*m^2"}},
    {"motor.rated_torque_nm", {.min = 0.001, .max = 100.0, .unit = "N*m"}},
    {"cycles_per_motor_rev",
     {.min = 1.0, .max = 10000.0, .unit = "cycles per motor revolution", .whole = true}},
    // Beyond 50 % the motor is broken, not rippling (sim::LeverModel::validate).
    {"ripple.amplitude", {.min = 0.0, .max = 0.5, .kind = "a relative amplitude"}},
    {"cogging.amplitude", {.min = 0.0, .max = 5.0, .unit = "N*m"}},
    {"phase_rad", {.min = -kTwoPi, .max = kTwoPi, .unit = "rad"}},
    // From small motor drivers to 100 A servo drives; current loops close at
    // 0.5-5 kHz (the AKD's default 2 kHz, AKD User Guide 8.7.1).
    {"amplifier.peak_current_a", {.min = 0.01, .max = 100.0, .unit = "A"}},
    {"amplifier.continuous_current_a", {.min = 0.01, .max = 100.0, .unit = "A"}},
    {"amplifier.bandwidth_hz", {.min = 10.0, .max = 20000.0, .unit = "Hz"}},
    {"amplifier.command_lsb_nm", {.min = 0.0, .max = 1.0, .unit = "N*m"}},
    // Cable capstans reduce 5:1 to 30:1; 1..100 covers direct drive to a
    // gearhead.
    {"transmission.ratio", {.min = 1.0, .max = 100.0, .unit = "motor rad per joint rad"}},
    {"transmission.pulley_inertia_kg_m2", {.min = 0.0, .max = 1e-3, .unit = "kg*m^2"}},
    // Joint-side friction: 5 N*m is 22 N at a 0.23 m knob, a stiff device
    // (the presets have 0.02-0.16).
    {"friction.viscous_nm_s_per_rad", {.min = 0.0, .max = 5.0, .unit = "N*m*s/rad"}},
    {"friction.coulomb_nm", {.min = 0.0, .max = 5.0, .unit = "N*m"}},
    {"friction.static_nm", {.min = 0.0, .max = 5.0, .unit = "N*m"}},
    {"friction.stick_velocity_rad_s", {.min = 1e-7, .max = 0.1, .unit = "rad/s"}},
    // From a one-line quadrature encoder to 32-bit absolute feedback.
    {"encoder.counts_per_motor_rev",
     {.min = 4.0, .max = 4294967296.0, .unit = "counts per motor revolution", .whole = true}},
    {"encoder.noise_counts_rms", {.min = 0.0, .max = 10000.0, .unit = "counts rms"}},
    // More than one glitch in ten readings is a broken cable, not a sensor.
    {"encoder.spike_probability", {.min = 0.0, .max = 0.1, .kind = "a probability"}},
    {"encoder.spike_amplitude_counts", {.min = 0.0, .max = 4294967296.0, .unit = "counts"}},
    // +-1.5 rad is +-86 degrees of lever travel, far beyond a gear lever's.
    {"limits.min_rad", {.min = -1.5, .max = 0.0, .unit = "rad", .max_exclusive = true}},
    {"limits.max_rad", positive_up_to(1.5, "rad")},
    // 2e4 N*m/rad is 380 N/mm at a 0.23 m knob, twice the stiffest gearbox
    // wall (200 N/mm, assumption); the presets' bumpers have 1000.
    {"limits.stop_stiffness_nm_per_rad", positive_up_to(2e4, "N*m/rad")},
    {"limits.stop_damping_nm_s_per_rad", {.min = 0.0, .max = 100.0, .unit = "N*m*s/rad"}},
};

std::vector<sim::Harmonic> read_harmonics(const Section& parent, std::string_view key,
                                          double max_amplitude, std::string_view max_name) {
  std::vector<sim::Harmonic> harmonics;
  const toml::array* items =
      parent.array(key, "of tables {cycles_per_motor_rev, amplitude, phase_rad}");
  if (items == nullptr) {
    return harmonics;
  }
  harmonics.reserve(items->size());
  for (std::size_t i = 0; i < items->size(); ++i) {
    const std::string path = fmt::format("{}[{}]", parent.key_path(key), i);
    const toml::node& item = *items->get(i);
    const auto* entry = item.as_table();
    if (entry == nullptr) {
      throw InputError(location(parent.origin(), &item, path),
                       "expected a table {cycles_per_motor_rev, amplitude, phase_rad}, got " +
                           describe_type(item.type()));
    }
    const Section harmonic =
        parent.nested(*entry, path, {"cycles_per_motor_rev", "amplitude", "phase_rad"});
    sim::Harmonic h;
    h.cycles_per_motor_rev = harmonic.number("cycles_per_motor_rev");
    h.amplitude = harmonic.number("amplitude");
    if (!max_name.empty()) {
      require_at_most(harmonic, "amplitude", h.amplitude, max_amplitude, max_name, "N*m");
    }
    h.phase_rad = harmonic.number_or("phase_rad", 0.0);
    harmonics.push_back(h);
  }
  return harmonics;
}

sim::AxisModel read_axis(const Section& axes, std::string_view axis_name, std::string_view meaning,
                         double radius_m) {
  const Section axis = axes.child(axis_name, meaning,
                                  {"lever_inertia_kg_m2", "motor", "amplifier", "transmission",
                                   "friction", "encoder", "limits"});
  sim::AxisModel model;
  model.name = std::string(axis_name);
  model.lever_inertia_kg_m2 = axis.number("lever_inertia_kg_m2");

  const Section motor = axis.child("motor", "the actuator's datasheet figures",
                                   {"model", "torque_constant_nm_per_a", "rotor_inertia_kg_m2",
                                    "rated_torque_nm", "ripple", "cogging"});
  model.motor.model = motor.string("model", false, "motor model and datasheet reference");
  model.motor.torque_constant_nm_per_a = motor.number("torque_constant_nm_per_a");
  model.motor.rotor_inertia_kg_m2 = motor.number("rotor_inertia_kg_m2");
  model.motor.rated_torque_nm = motor.number("rated_torque_nm");
  model.motor.ripple = read_harmonics(motor, "ripple", 0.0, "");
  // A detent torque above the continuous torque would stop the motor turning.
  model.motor.cogging =
      read_harmonics(motor, "cogging", model.motor.rated_torque_nm, "motor.rated_torque_nm");

  const Section amplifier = axis.child(
      "amplifier", "the current amplifier or drive",
      {"model", "peak_current_a", "continuous_current_a", "bandwidth_hz", "command_lsb_nm"});
  model.amplifier.model = amplifier.string("model", false, "amplifier model");
  model.amplifier.peak_current_a = amplifier.number("peak_current_a");
  model.amplifier.continuous_current_a = amplifier.number("continuous_current_a");
  require_at_most(amplifier, "continuous_current_a", model.amplifier.continuous_current_a,
                  model.amplifier.peak_current_a, "peak_current_a", "A");
  model.amplifier.bandwidth_hz = amplifier.number("bandwidth_hz");
  model.amplifier.command_lsb_nm = amplifier.number_or("command_lsb_nm", 0.0);
  const double peak_motor_torque_nm =
      model.motor.torque_constant_nm_per_a * model.amplifier.peak_current_a;
  require_at_most(amplifier, "command_lsb_nm", model.amplifier.command_lsb_nm,
                  kMaxLsbFractionOfPeak * peak_motor_torque_nm,
                  "1 % of the peak torque motor.torque_constant_nm_per_a * peak_current_a", "N*m");

  const Section transmission =
      axis.child("transmission", "the cable capstan", {"ratio", "pulley_inertia_kg_m2"});
  model.transmission.ratio = transmission.number("ratio");
  model.transmission.pulley_inertia_kg_m2 = transmission.number_or("pulley_inertia_kg_m2", 0.0);
  // The force budget at the knob, where a single range cannot judge it.
  const double peak_knob_force_n = peak_motor_torque_nm * model.transmission.ratio / radius_m;
  if (!(peak_knob_force_n >= kMinPeakKnobForceN && peak_knob_force_n <= kMaxPeakKnobForceN)) {
    transmission.fail("ratio",
                      fmt::format("gives a peak knob force (motor.torque_constant_nm_per_a * "
                                  "amplifier.peak_current_a * ratio / (geometry.lever_length_m + "
                                  "knob_height_m)) of {:.4g} N, expected one in [{}, {}] N",
                                  peak_knob_force_n, number_text(kMinPeakKnobForceN),
                                  number_text(kMaxPeakKnobForceN)));
  }

  const Section friction =
      axis.child("friction", "joint-side friction",
                 {"viscous_nm_s_per_rad", "coulomb_nm", "static_nm", "stick_velocity_rad_s"});
  model.friction.viscous_nm_s_per_rad = friction.number("viscous_nm_s_per_rad");
  model.friction.coulomb_nm = friction.number("coulomb_nm");
  model.friction.static_nm = friction.number("static_nm");
  if (!(model.friction.static_nm >= model.friction.coulomb_nm)) {
    friction.fail("static_nm", fmt::format("expected at least coulomb_nm ({} N*m), got {} N*m",
                                           number_text(model.friction.coulomb_nm),
                                           number_text(model.friction.static_nm)));
  }
  model.friction.stick_velocity_rad_s =
      friction.number_or("stick_velocity_rad_s", sim::FrictionParams{}.stick_velocity_rad_s);

  const Section encoder =
      axis.child("encoder", "the position sensor on the motor",
                 {"model", "counts_per_motor_rev", "noise_counts_rms", "spike_probability",
                  "spike_amplitude_counts", "initial_count"});
  model.encoder.model = encoder.string("model", false, "encoder model");
  const double counts = encoder.number("counts_per_motor_rev");
  model.encoder.counts_per_motor_rev = counts;
  model.encoder.noise_counts_rms = encoder.number_or("noise_counts_rms", 0.0);
  require_at_most(encoder, "noise_counts_rms", model.encoder.noise_counts_rms,
                  kMaxNoiseFractionOfRevolution * counts,
                  "one degree of motor angle, counts_per_motor_rev / 360", "counts");
  model.encoder.spike_probability = encoder.number_or("spike_probability", 0.0);
  model.encoder.spike_amplitude_counts = encoder.number_or("spike_amplitude_counts", 0.0);
  require_at_most(encoder, "spike_amplitude_counts", model.encoder.spike_amplitude_counts, counts,
                  "one motor revolution, counts_per_motor_rev", "counts");
  model.encoder.initial_count =
      encoder.integer_or("initial_count", kMinRegisterCount, kMaxRegisterCount,
                         "32-bit encoder register at angle 0", 0);

  const Section limits =
      axis.child("limits", "the mechanical end stops",
                 {"min_rad", "max_rad", "stop_stiffness_nm_per_rad", "stop_damping_nm_s_per_rad"});
  model.limits.min_rad = limits.number("min_rad");
  model.limits.max_rad = limits.number("max_rad");
  model.limits.stop_stiffness_nm_per_rad = limits.number("stop_stiffness_nm_per_rad");
  model.limits.stop_damping_nm_s_per_rad = limits.number("stop_damping_nm_s_per_rad");
  return model;
}

std::vector<double> read_cycle_times(const Section& root, double default_rate_hz) {
  const double default_period_s = 1.0 / default_rate_hz;
  const toml::array* items = root.array("supported_cycle_times_s", "of periods in s");
  if (items == nullptr) {
    return {default_period_s};
  }
  if (items->empty()) {
    root.fail("supported_cycle_times_s", "expected at least one cycle time in s, got []");
  }
  std::vector<double> periods;
  periods.reserve(items->size());
  for (std::size_t i = 0; i < items->size(); ++i) {
    periods.push_back(
        root.checked_number(*items->get(i), fmt::format("supported_cycle_times_s[{}]", i)));
  }
  std::sort(periods.begin(), periods.end());
  for (std::size_t i = 1; i < periods.size(); ++i) {
    if (periods[i] == periods[i - 1]) {
      root.fail("supported_cycle_times_s",
                fmt::format("cycle time {} s is listed twice", number_text(periods[i])));
    }
  }
  const bool has_default = std::any_of(periods.begin(), periods.end(), [&](double period) {
    return std::abs(period - default_period_s) <= 1e-9 * default_period_s;
  });
  if (!has_default) {
    root.fail("default_rate_hz",
              fmt::format("{} Hz (period {} s) is not in supported_cycle_times_s",
                          number_text(default_rate_hz), number_text(default_period_s)));
  }
  return periods;
}

sim::LeverModel read_model(const toml::table& document, const std::string& origin) {
  read_header(document, origin, kFormatTag, kFormatVersion);
  const Section root(document, "", origin, kDeviceRanges,
                     {"format", "version", "name", "description", "sources", "default_rate_hz",
                      "supported_cycle_times_s", "command_delay_cycles", "physics_substeps",
                      "has_knob_force_sensor", "geometry", "gravity", "axis"});
  sim::LeverModel model;
  model.name = root.string("name", true, "the preset's name");
  if (model.name.empty()) {
    root.fail("name", "expected a non-empty string");
  }
  model.description = root.string("description", false, "one line about the device");
  if (const toml::array* sources = root.array("sources", "of strings")) {
    for (std::size_t i = 0; i < sources->size(); ++i) {
      const toml::node& item = *sources->get(i);
      const auto* text = item.as_string();
      if (text == nullptr) {
        root.fail(fmt::format("sources[{}]", i),
                  "expected a string (datasheet or paper), got " + describe_type(item.type()));
      }
      model.sources.push_back(text->get());
    }
  }

  model.default_rate_hz = root.number_or("default_rate_hz", sim::LeverModel{}.default_rate_hz);
  model.supported_cycle_times_s = read_cycle_times(root, model.default_rate_hz);
  model.command_delay_cycles =
      static_cast<int>(root.integer_or("command_delay_cycles", 0, sim::kMaxCommandDelayCycles,
                                       "whole control cycles between write and effect", 0));
  model.physics_substeps = static_cast<int>(
      root.integer_or("physics_substeps", kMinPhysicsSubsteps, kMaxPhysicsSubsteps,
                      "integration steps per control cycle", sim::LeverModel{}.physics_substeps));
  model.has_knob_force_sensor =
      root.boolean_or("has_knob_force_sensor", sim::LeverModel{}.has_knob_force_sensor);

  const Section geometry =
      root.child("geometry", "lever_length_m, knob_height_m", {"lever_length_m", "knob_height_m"});
  model.geometry.lever_length_m = geometry.number("lever_length_m");
  model.geometry.knob_height_m = geometry.number("knob_height_m");

  const Section gravity =
      root.child("gravity", "lever_mass_kg, com_distance_m", {"lever_mass_kg", "com_distance_m"});
  model.gravity.lever_mass_kg = gravity.number("lever_mass_kg");
  model.gravity.com_distance_m = gravity.number("com_distance_m");

  const Section axes =
      root.child("axis", "[axis.selection] and [axis.engagement]", {"selection", "engagement"});
  const double radius_m = model.geometry.radius_m();
  model.axes[static_cast<std::size_t>(device::Axis::Selection)] =
      read_axis(axes, "selection", "joint 1, across the gates", radius_m);
  model.axes[static_cast<std::size_t>(device::Axis::Engagement)] =
      read_axis(axes, "engagement", "joint 2, along a gate", radius_m);
  return model;
}

}  // namespace

sim::LeverModel parse_device_preset(std::string_view toml_text, const std::string& origin) {
  sim::LeverModel model = read_model(parse_document(toml_text, origin), origin);
  try {
    model.validate();
  } catch (const InputError& error) {
    // validate() names the key path; add the file in front of it.
    const std::string text = error.what();
    const std::string& where = error.where();
    const std::string message =
        where.empty() || text.size() < where.size() + 2 ? text : text.substr(where.size() + 2);
    throw InputError(where.empty() ? origin : origin + ": " + where, message);
  }
  return model;
}

sim::LeverModel load_device_preset(const std::string& name_or_path, const std::string& option) {
  return load_named(name_or_path, embedded_presets(), kMaxTomlFileBytes, "device preset",
                    "device preset", parse_device_preset, option);
}

std::vector<std::string> embedded_preset_names() { return sorted_names(embedded_presets()); }

RangeTable device_preset_ranges() { return kDeviceRanges; }

}  // namespace gearshift::io
