// Device preset loader (docs/device-format.md): TOML -> sim::LeverModel.
//
// Every table is read through a Section that knows its allowed keys, so a typo
// is reported as an unknown key before the (then missing) required key, and
// every error names the file and the full key path on one line.
#include "io/device_preset.hpp"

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

#include "core/input_error.hpp"
#include "io/embedded_presets.hpp"
#include "io/toml_input.hpp"
#include "sim/lever_model.hpp"

namespace gearshift::io {
namespace {

using namespace toml_input;  // NOLINT(google-build-using-namespace): io-internal helpers

constexpr std::string_view kFormatTag = "gearshift-device";
constexpr std::int64_t kFormatVersion = 1;
constexpr int kMinPhysicsSubsteps = 20;  // sim/lever_model.hpp: ">= 20"
constexpr int kMaxPhysicsSubsteps = 1000;
// Harmonic orders above this are not a motor's ripple but a typo.
constexpr double kMaxHarmonicOrder = 10000.0;

std::vector<sim::Harmonic> read_harmonics(const Section& parent, std::string_view key,
                                          NumberSpec amplitude_spec) {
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
      throw InputError(parent.origin() + ": " + path,
                       "expected a table {cycles_per_motor_rev, amplitude, phase_rad}, got " +
                           describe_type(item.type()));
    }
    const Section harmonic(*entry, path, parent.origin(),
                           {"cycles_per_motor_rev", "amplitude", "phase_rad"});
    sim::Harmonic h;
    h.cycles_per_motor_rev = harmonic.number(
        "cycles_per_motor_rev", {Domain::WholePositive, "cycles per motor revolution"});
    if (h.cycles_per_motor_rev > kMaxHarmonicOrder) {
      harmonic.fail("cycles_per_motor_rev",
                    fmt::format("expected at most {} cycles per motor revolution, got {}",
                                kMaxHarmonicOrder, number_text(h.cycles_per_motor_rev)));
    }
    h.amplitude = harmonic.number("amplitude", amplitude_spec);
    h.phase_rad = harmonic.number_or("phase_rad", {Domain::Finite, "rad"}, 0.0);
    harmonics.push_back(h);
  }
  return harmonics;
}

sim::AxisModel read_axis(const Section& axes, std::string_view axis_name,
                         std::string_view meaning) {
  const Section axis(axes.table(axis_name, meaning), axes.key_path(axis_name), axes.origin(),
                     {"lever_inertia_kg_m2", "motor", "amplifier", "transmission", "friction",
                      "encoder", "limits"});
  sim::AxisModel model;
  model.name = std::string(axis_name);
  model.lever_inertia_kg_m2 = axis.number("lever_inertia_kg_m2", {Domain::Positive, "kg*m^2"});

  const Section motor(axis.table("motor", "the actuator's datasheet figures"),
                      axis.key_path("motor"), axis.origin(),
                      {"model", "torque_constant_nm_per_a", "rotor_inertia_kg_m2",
                       "rated_torque_nm", "ripple", "cogging"});
  model.motor.model = motor.string("model", false, "motor model and datasheet reference");
  model.motor.torque_constant_nm_per_a =
      motor.number("torque_constant_nm_per_a", {Domain::Positive, "N*m/A"});
  model.motor.rotor_inertia_kg_m2 =
      motor.number("rotor_inertia_kg_m2", {Domain::Positive, "kg*m^2"});
  model.motor.rated_torque_nm = motor.number("rated_torque_nm", {Domain::Positive, "N*m"});
  model.motor.ripple = read_harmonics(motor, "ripple", {Domain::RelativeRipple, ""});
  model.motor.cogging = read_harmonics(motor, "cogging", {Domain::NonNegative, "N*m"});

  const Section amplifier(
      axis.table("amplifier", "the current amplifier or drive"), axis.key_path("amplifier"),
      axis.origin(),
      {"model", "peak_current_a", "continuous_current_a", "bandwidth_hz", "command_lsb_nm"});
  model.amplifier.model = amplifier.string("model", false, "amplifier model");
  model.amplifier.peak_current_a = amplifier.number("peak_current_a", {Domain::Positive, "A"});
  model.amplifier.continuous_current_a =
      amplifier.number("continuous_current_a", {Domain::Positive, "A"});
  model.amplifier.bandwidth_hz = amplifier.number("bandwidth_hz", {Domain::Positive, "Hz"});
  model.amplifier.command_lsb_nm =
      amplifier.number_or("command_lsb_nm", {Domain::NonNegative, "N*m"}, 0.0);

  const Section transmission(axis.table("transmission", "the cable capstan"),
                             axis.key_path("transmission"), axis.origin(),
                             {"ratio", "pulley_inertia_kg_m2"});
  model.transmission.ratio =
      transmission.number("ratio", {Domain::Positive, "motor rad per joint rad"});
  model.transmission.pulley_inertia_kg_m2 =
      transmission.number_or("pulley_inertia_kg_m2", {Domain::NonNegative, "kg*m^2"}, 0.0);

  const Section friction(
      axis.table("friction", "joint-side friction"), axis.key_path("friction"), axis.origin(),
      {"viscous_nm_s_per_rad", "coulomb_nm", "static_nm", "stick_velocity_rad_s"});
  model.friction.viscous_nm_s_per_rad =
      friction.number("viscous_nm_s_per_rad", {Domain::NonNegative, "N*m*s/rad"});
  model.friction.coulomb_nm = friction.number("coulomb_nm", {Domain::NonNegative, "N*m"});
  model.friction.static_nm = friction.number("static_nm", {Domain::NonNegative, "N*m"});
  model.friction.stick_velocity_rad_s =
      friction.number_or("stick_velocity_rad_s", {Domain::Positive, "rad/s"},
                         sim::FrictionParams{}.stick_velocity_rad_s);

  const Section encoder(axis.table("encoder", "the position sensor on the motor"),
                        axis.key_path("encoder"), axis.origin(),
                        {"model", "counts_per_motor_rev", "noise_counts_rms", "spike_probability",
                         "spike_amplitude_counts", "initial_count"});
  model.encoder.model = encoder.string("model", false, "encoder model");
  model.encoder.counts_per_motor_rev = encoder.number(
      "counts_per_motor_rev", {Domain::WholePositive, "counts per motor revolution"});
  model.encoder.noise_counts_rms =
      encoder.number_or("noise_counts_rms", {Domain::NonNegative, "counts rms"}, 0.0);
  model.encoder.spike_probability =
      encoder.number_or("spike_probability", {Domain::Probability, ""}, 0.0);
  model.encoder.spike_amplitude_counts =
      encoder.number_or("spike_amplitude_counts", {Domain::NonNegative, "counts"}, 0.0);
  model.encoder.initial_count = encoder.integer_or(
      "initial_count", std::numeric_limits<std::int64_t>::min(),
      std::numeric_limits<std::int64_t>::max(), "encoder register at angle 0", 0);

  const Section limits(
      axis.table("limits", "the mechanical end stops"), axis.key_path("limits"), axis.origin(),
      {"min_rad", "max_rad", "stop_stiffness_nm_per_rad", "stop_damping_nm_s_per_rad"});
  model.limits.min_rad = limits.number("min_rad", {Domain::Finite, "rad"});
  model.limits.max_rad = limits.number("max_rad", {Domain::Finite, "rad"});
  model.limits.stop_stiffness_nm_per_rad =
      limits.number("stop_stiffness_nm_per_rad", {Domain::NonNegative, "N*m/rad"});
  model.limits.stop_damping_nm_s_per_rad =
      limits.number("stop_damping_nm_s_per_rad", {Domain::NonNegative, "N*m*s/rad"});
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
    periods.push_back(root.checked_number(
        *items->get(i), fmt::format("supported_cycle_times_s[{}]", i), {Domain::Positive, "s"}));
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
  const Section root(document, "", origin,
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

  model.default_rate_hz = root.number_or("default_rate_hz", {Domain::Positive, "Hz"},
                                         sim::LeverModel{}.default_rate_hz);
  model.supported_cycle_times_s = read_cycle_times(root, model.default_rate_hz);
  model.command_delay_cycles =
      static_cast<int>(root.integer_or("command_delay_cycles", 0, sim::kMaxCommandDelayCycles,
                                       "whole control cycles between write and effect", 0));
  model.physics_substeps = static_cast<int>(
      root.integer_or("physics_substeps", kMinPhysicsSubsteps, kMaxPhysicsSubsteps,
                      "integration steps per control cycle", sim::LeverModel{}.physics_substeps));
  model.has_knob_force_sensor =
      root.boolean_or("has_knob_force_sensor", sim::LeverModel{}.has_knob_force_sensor);

  const Section geometry(root.table("geometry", "lever_length_m, knob_height_m"), "geometry",
                         origin, {"lever_length_m", "knob_height_m"});
  model.geometry.lever_length_m = geometry.number("lever_length_m", {Domain::Positive, "m"});
  model.geometry.knob_height_m = geometry.number("knob_height_m", {Domain::NonNegative, "m"});

  const Section gravity(root.table("gravity", "lever_mass_kg, com_distance_m"), "gravity", origin,
                        {"lever_mass_kg", "com_distance_m"});
  model.gravity.lever_mass_kg = gravity.number("lever_mass_kg", {Domain::NonNegative, "kg"});
  model.gravity.com_distance_m = gravity.number("com_distance_m", {Domain::NonNegative, "m"});

  const Section axes(root.table("axis", "[axis.selection] and [axis.engagement]"), "axis", origin,
                     {"selection", "engagement"});
  model.axes[static_cast<std::size_t>(device::Axis::Selection)] =
      read_axis(axes, "selection", "joint 1, across the gates");
  model.axes[static_cast<std::size_t>(device::Axis::Engagement)] =
      read_axis(axes, "engagement", "joint 2, along a gate");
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

}  // namespace gearshift::io
