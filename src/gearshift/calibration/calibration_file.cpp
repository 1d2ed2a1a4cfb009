#include "gearshift/calibration/calibration_file.hpp"

#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/io/csv_table.hpp"
#include "gearshift/io/input_file.hpp"
#include "gearshift/io/toml_input.hpp"
#include "gearshift/io/toml_output.hpp"

namespace gearshift::calibration {
namespace {

using namespace io::toml_input;  // NOLINT(google-build-using-namespace): the readers' helpers
using io::toml_output::number;
using io::toml_output::number_list;

constexpr std::string_view kFormatTag = "gearshift-calibration";
constexpr std::int64_t kFormatVersion = 1;
// A calibration file with its curves is a few tens of kB (assumption: 1 MB
// is far beyond one).
constexpr std::uintmax_t kMaxFileBytes = 1U << 20U;
const char* const kAxisNames[device::kAxisCount] = {"selection", "engagement"};

// The plausible range of every numeric key (docs/calibration.md lists them).
// Assumptions for a desktop haptic lever unless said otherwise.
constexpr KeyRange kCalibrationRanges[] = {
    {"rate_hz", {.min = 100.0, .max = 10000.0, .unit = "Hz"}},
    // Uncertainties: standard errors, never negative.
    {"uncertainty", {.min = 0.0, .max = 1e6}},
    // A string and a pulley hold grams to kilograms at a knob.
    {"torque.mass_kg", {.min = 0.005, .max = 5.0, .unit = "kg"}},
    {"speed_rad_s", {.min = 0.0, .max = 10.0, .unit = "rad/s"}},
    {"speeds_rad_s", {.min = 0.0, .max = 10.0, .unit = "rad/s"}},
    {"span_rad", {.min = 0.0, .max = 3.2, .unit = "rad"}},
    // A drive set up with a torque constant off by more than 5x is broken.
    {"coefficient", {.min = 0.2, .max = 5.0}},
    {"coefficient_uncertainty", {.min = 0.0, .max = 5.0}},
    // 10 kg at 0.5 m; negative: the weight below the pivot.
    {"mass_times_com_kg_m", {.min = -5.0, .max = 5.0, .unit = "kg*m"}},
    {"mass_times_com_uncertainty_kg_m", {.min = 0.0, .max = 5.0, .unit = "kg*m"}},
    {"angle_rad", {.min = -3.2, .max = 3.2, .unit = "rad"}},
    {"holding_torque_nm", {.min = -1000.0, .max = 1000.0, .unit = "N*m"}},
    {"fitted_torque_nm", {.min = -1000.0, .max = 1000.0, .unit = "N*m"}},
    // Fits of friction may come out slightly negative about a zero.
    {"coulomb_nm", {.min = -10.0, .max = 100.0, .unit = "N*m"}},
    {"coulomb_uncertainty_nm", {.min = 0.0, .max = 100.0, .unit = "N*m"}},
    {"viscous_nm_s_per_rad", {.min = -10.0, .max = 100.0, .unit = "N*m*s/rad"}},
    {"viscous_uncertainty_nm_s_per_rad", {.min = 0.0, .max = 100.0, .unit = "N*m*s/rad"}},
    {"friction_nm", {.min = -1000.0, .max = 1000.0, .unit = "N*m"}},
    {"carrier_speed_rad_s", {.min = 0.0, .max = 10.0, .unit = "rad/s"}},
    {"delay_s", {.min = 0.0, .max = 0.1, .unit = "s"}},
    {"inertia_kg_m2", {.min = -1.0, .max = 10.0, .unit = "kg*m^2"}},
    {"inertia_uncertainty_kg_m2", {.min = 0.0, .max = 10.0, .unit = "kg*m^2"}},
    {"damping_nm_s_per_rad", {.min = -100.0, .max = 100.0, .unit = "N*m*s/rad"}},
    {"damping_uncertainty_nm_s_per_rad", {.min = 0.0, .max = 100.0, .unit = "N*m*s/rad"}},
    {"stiffness_nm_per_rad", {.min = -10000.0, .max = 10000.0, .unit = "N*m/rad"}},
    {"stiffness_uncertainty_nm_per_rad", {.min = 0.0, .max = 10000.0, .unit = "N*m/rad"}},
    {"frequency_hz", {.min = 0.0, .max = 10000.0, .unit = "Hz", .min_exclusive = true}},
    {"magnitude_db", {.min = -400.0, .max = 400.0, .unit = "dB"}},
    {"fitted_magnitude_db", {.min = -400.0, .max = 400.0, .unit = "dB"}},
    {"phase_deg", {.min = -3600.0, .max = 3600.0, .unit = "deg"}},
    {"fitted_phase_deg", {.min = -3600.0, .max = 3600.0, .unit = "deg"}},
    {"rotor_offset_rad", {.min = -7.0, .max = 7.0, .unit = "rad"}},
    {"residual_fraction", {.min = 0.0, .max = 100.0}},
    {"order", {.min = 1.0, .max = 10000.0, .whole = true}},
    {"cogging.sin_nm", {.min = -100.0, .max = 100.0, .unit = "N*m"}},
    {"cogging.cos_nm", {.min = -100.0, .max = 100.0, .unit = "N*m"}},
    // Ripple is relative; beyond 50 % a motor is broken (docs/device-format.md).
    {"ripple.sin", {.min = -0.5, .max = 0.5}},
    {"ripple.cos", {.min = -0.5, .max = 0.5}},
};

std::vector<double> numbers(const Section& section, std::string_view key, bool required) {
  std::vector<double> out;
  const toml::array* items = section.array(key, "of numbers");
  if (items == nullptr) {
    if (required) {
      section.fail(key, "missing (expected an array of numbers)");
    }
    return out;
  }
  for (std::size_t i = 0; i < items->size(); ++i) {
    out.push_back(
        section.checked_number(*items->get(i), fmt::format("{}[{}]", section.key_path(key), i)));
  }
  return out;
}

Estimate estimate(const Section& section, std::string_view key, std::string_view uncertainty_key) {
  return {section.number(key), section.number_or(uncertainty_key, 0.0)};
}

void require_same_length(const Section& section, std::string_view key, std::size_t got,
                         std::size_t expected, std::string_view other) {
  if (got != expected) {
    section.fail(key,
                 fmt::format("expected as many values as {} ({}), got {}", other, expected, got));
  }
}

control::HarmonicSeries read_series(const Section& axis, std::string_view key, bool cogging) {
  std::vector<control::RippleHarmonic> terms;
  const toml::array* items = axis.array(key, "of harmonic tables");
  if (items == nullptr) {
    return {};
  }
  for (std::size_t i = 0; i < items->size(); ++i) {
    const toml::node& item = *items->get(i);
    const auto* table = item.as_table();
    const std::string path = fmt::format("{}[{}]", axis.key_path(key), i);
    if (table == nullptr) {
      throw InputError(location(axis.origin(), &item, path),
                       "expected a table {order, sin, cos}, got " + describe_value(item));
    }
    const Section term = cogging ? axis.nested(*table, path, {"order", "sin_nm", "cos_nm"})
                                 : axis.nested(*table, path, {"order", "sin", "cos"});
    terms.push_back({term.number("order"), term.number(cogging ? "sin_nm" : "sin"),
                     term.number(cogging ? "cos_nm" : "cos")});
  }
  return control::HarmonicSeries(terms, axis.where(key));
}

Calibration read_document(const toml::table& document, const std::string& origin) {
  read_header(document, origin, kFormatTag, kFormatVersion);
  const Section root(
      document, "", origin, kCalibrationRanges,
      {"format", "version", "date", "device", "device_description", "plant", "gearshift_version",
       "command", "rate_hz", "torque", "gravity", "friction", "bode", "ripple"});
  Calibration out;
  out.date = root.string("date", true, "when it was measured, ISO 8601");
  out.device = root.string("device", true, "the device preset it was measured on");
  if (out.device.empty()) {
    root.fail("device", "expected the name of the device preset, got an empty string");
  }
  out.device_description = root.string("device_description", false, "the preset's description");
  out.plant = root.string("plant", false, "the simulated plant, when not the preset's");
  out.gearshift_version = root.string("gearshift_version", false, "the version that measured it");
  out.command_line = root.string("command", false, "the command that measured it");
  out.rate_hz = root.number("rate_hz");

  if (root.find("torque") != nullptr) {
    const Section torque = root.child("torque", "the torque coefficient",
                                      {"mass_kg", "speed_rad_s", "selection", "engagement"});
    TorqueResult t;
    t.mass_kg = torque.number("mass_kg");
    t.speed_rad_s = torque.number("speed_rad_s");
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      const Section axis = torque.child(kAxisNames[i], "one axis's torque coefficient",
                                        {"span_rad", "coefficient", "coefficient_uncertainty"});
      t.span_rad[i] = axis.number("span_rad");
      t.coefficient[i] = estimate(axis, "coefficient", "coefficient_uncertainty");
    }
    out.torque = t;
  }
  if (root.find("gravity") != nullptr) {
    const Section gravity =
        root.child("gravity", "the lever's weight",
                   {"speed_rad_s", "mass_times_com_kg_m", "mass_times_com_uncertainty_kg_m",
                    "selection", "engagement"});
    GravityResult g;
    g.speed_rad_s = gravity.number("speed_rad_s");
    g.mass_times_com_kg_m =
        estimate(gravity, "mass_times_com_kg_m", "mass_times_com_uncertainty_kg_m");
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      const Section axis = gravity.child(kAxisNames[i], "one axis's fit of the weight",
                                         {"mass_times_com_kg_m", "mass_times_com_uncertainty_kg_m",
                                          "angle_rad", "holding_torque_nm", "fitted_torque_nm"});
      g.per_axis[i] = estimate(axis, "mass_times_com_kg_m", "mass_times_com_uncertainty_kg_m");
      g.angle_rad[i] = numbers(axis, "angle_rad", false);
      g.holding_torque_nm[i] = numbers(axis, "holding_torque_nm", false);
      g.fitted_torque_nm[i] = numbers(axis, "fitted_torque_nm", false);
      require_same_length(axis, "holding_torque_nm", g.holding_torque_nm[i].size(),
                          g.angle_rad[i].size(), "angle_rad");
      require_same_length(axis, "fitted_torque_nm", g.fitted_torque_nm[i].size(),
                          g.angle_rad[i].size(), "angle_rad");
    }
    out.gravity = g;
  }
  if (root.find("friction") != nullptr) {
    const Section friction = root.child("friction", "Coulomb and viscous friction",
                                        {"speeds_rad_s", "selection", "engagement"});
    FrictionResult f;
    f.speeds_rad_s = numbers(friction, "speeds_rad_s", true);
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      const Section axis =
          friction.child(kAxisNames[i], "one axis's friction",
                         {"coulomb_nm", "coulomb_uncertainty_nm", "viscous_nm_s_per_rad",
                          "viscous_uncertainty_nm_s_per_rad", "friction_nm"});
      f.axes[i].coulomb_nm = estimate(axis, "coulomb_nm", "coulomb_uncertainty_nm");
      f.axes[i].viscous_nm_s_per_rad =
          estimate(axis, "viscous_nm_s_per_rad", "viscous_uncertainty_nm_s_per_rad");
      f.axes[i].friction_nm = numbers(axis, "friction_nm", false);
      if (!f.axes[i].friction_nm.empty()) {
        require_same_length(axis, "friction_nm", f.axes[i].friction_nm.size(),
                            f.speeds_rad_s.size(), "friction.speeds_rad_s");
      }
    }
    out.friction = f;
  }
  if (root.find("bode") != nullptr) {
    const Section bode = root.child("bode", "the frequency response",
                                    {"carrier_speed_rad_s", "delay_s", "selection", "engagement"});
    BodeResult b;
    b.carrier_speed_rad_s = bode.number("carrier_speed_rad_s");
    b.delay_s = bode.number("delay_s");
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      const Section axis =
          bode.child(kAxisNames[i], "one axis's response and fit",
                     {"inertia_kg_m2", "inertia_uncertainty_kg_m2", "damping_nm_s_per_rad",
                      "damping_uncertainty_nm_s_per_rad", "stiffness_nm_per_rad",
                      "stiffness_uncertainty_nm_per_rad", "frequency_hz", "magnitude_db",
                      "phase_deg", "fitted_magnitude_db", "fitted_phase_deg"});
      AxisBode& a = b.axes[i];
      a.inertia_kg_m2 = estimate(axis, "inertia_kg_m2", "inertia_uncertainty_kg_m2");
      a.damping_nm_s_per_rad =
          estimate(axis, "damping_nm_s_per_rad", "damping_uncertainty_nm_s_per_rad");
      a.stiffness_nm_per_rad =
          estimate(axis, "stiffness_nm_per_rad", "stiffness_uncertainty_nm_per_rad");
      a.frequency_hz = numbers(axis, "frequency_hz", false);
      a.magnitude_db = numbers(axis, "magnitude_db", false);
      a.phase_deg = numbers(axis, "phase_deg", false);
      a.fitted_magnitude_db = numbers(axis, "fitted_magnitude_db", false);
      a.fitted_phase_deg = numbers(axis, "fitted_phase_deg", false);
      for (const auto& [key, values] :
           {std::pair{"magnitude_db", &a.magnitude_db}, std::pair{"phase_deg", &a.phase_deg},
            std::pair{"fitted_magnitude_db", &a.fitted_magnitude_db},
            std::pair{"fitted_phase_deg", &a.fitted_phase_deg}}) {
        require_same_length(axis, key, values->size(), a.frequency_hz.size(), "frequency_hz");
      }
    }
    out.bode = b;
  }
  if (root.find("ripple") != nullptr) {
    const Section ripple =
        root.child("ripple", "the ripple and cogging map", {"selection", "engagement"});
    RippleResult r;
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      const Section axis =
          ripple.child(kAxisNames[i], "one axis's map",
                       {"rotor_offset_rad", "residual_fraction", "cogging", "ripple"});
      r.rotor_offset_rad[i] = axis.number("rotor_offset_rad");
      r.residual_fraction[i] = axis.number_or("residual_fraction", 0.0);
      r.map.axes[i].cogging_nm = read_series(axis, "cogging", true);
      r.map.axes[i].ripple = read_series(axis, "ripple", false);
    }
    out.ripple = r;
  }
  if (out.empty()) {
    root.fail("torque",
              "the file holds no procedure's result (expected at least one of "
              "[torque], [gravity], [friction], [bode], [ripple])");
  }
  return out;
}

void line(std::string& out, std::string_view key, double value) {
  out += fmt::format("{} = {}\n", key, number(value));
}
void line(std::string& out, std::string_view key, const std::vector<double>& values) {
  out += fmt::format("{} = {}\n", key, number_list(values));
}
void line(std::string& out, std::string_view key, const Estimate& e, std::string_view uncertainty) {
  line(out, key, e.value);
  line(out, uncertainty, e.uncertainty);
}

void series(std::string& out, std::string_view key, const control::HarmonicSeries& s,
            bool cogging) {
  out += std::string(key) + " = [\n";
  for (const control::RippleHarmonic& term : s) {
    out += fmt::format("  {{ order = {}, {} = {}, {} = {} }},\n", number(term.order),
                       cogging ? "sin_nm" : "sin", number(term.sin_coefficient),
                       cogging ? "cos_nm" : "cos", number(term.cos_coefficient));
  }
  out += "]\n";
}

}  // namespace

Calibration parse_calibration(std::string_view toml_text, const std::string& origin) {
  return read_document(parse_document(toml_text, origin), origin);
}

Calibration load_calibration(const std::string& path, const std::string& option) {
  if (path.empty()) {
    throw InputError(option, "expected a calibration file");
  }
  return parse_calibration(io::read_input_file(path, kMaxFileBytes, "calibration file"), path);
}

std::string format_calibration(const Calibration& c) {
  std::string out;
  out += "# Measured by gearshift calibrate (docs/calibration.md). Uncertainties are one\n";
  out += "# standard error. Load it with --calibration on simulate, run and serve.\n";
  out += fmt::format("format = {}\nversion = {}\n", io::toml_output::quoted(kFormatTag),
                     kFormatVersion);
  out += "date = " + io::toml_output::quoted(c.date) + "\n";
  out += "device = " + io::toml_output::quoted(c.device) + "\n";
  out += "device_description = " + io::toml_output::quoted(c.device_description) + "\n";
  if (!c.plant.empty()) {
    out += "plant = " + io::toml_output::quoted(c.plant) + "\n";
  }
  out += "gearshift_version = " + io::toml_output::quoted(c.gearshift_version) + "\n";
  out += "command = " + io::toml_output::quoted(c.command_line) + "\n";
  line(out, "rate_hz", c.rate_hz);
  if (c.torque) {
    out += "\n# The joint torque the drive applies per N*m commanded (calibrate torque).\n";
    out += "[torque]\n";
    line(out, "mass_kg", c.torque->mass_kg);
    line(out, "speed_rad_s", c.torque->speed_rad_s);
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      out += fmt::format("\n[torque.{}]\n", kAxisNames[i]);
      line(out, "span_rad", c.torque->span_rad[i]);
      line(out, "coefficient", c.torque->coefficient[i], "coefficient_uncertainty");
    }
  }
  if (c.gravity) {
    out += "\n# The lever's mass times its centre-of-mass distance (calibrate gravity).\n";
    out += "[gravity]\n";
    line(out, "speed_rad_s", c.gravity->speed_rad_s);
    line(out, "mass_times_com_kg_m", c.gravity->mass_times_com_kg_m,
         "mass_times_com_uncertainty_kg_m");
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      out += fmt::format("\n[gravity.{}]\n", kAxisNames[i]);
      line(out, "mass_times_com_kg_m", c.gravity->per_axis[i], "mass_times_com_uncertainty_kg_m");
      line(out, "angle_rad", c.gravity->angle_rad[i]);
      line(out, "holding_torque_nm", c.gravity->holding_torque_nm[i]);
      line(out, "fitted_torque_nm", c.gravity->fitted_torque_nm[i]);
    }
  }
  if (c.friction) {
    out += "\n# Coulomb and viscous friction at the joints (calibrate friction).\n";
    out += "[friction]\n";
    line(out, "speeds_rad_s", c.friction->speeds_rad_s);
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      const AxisFriction& f = c.friction->axes[i];
      out += fmt::format("\n[friction.{}]\n", kAxisNames[i]);
      line(out, "coulomb_nm", f.coulomb_nm, "coulomb_uncertainty_nm");
      line(out, "viscous_nm_s_per_rad", f.viscous_nm_s_per_rad, "viscous_uncertainty_nm_s_per_rad");
      line(out, "friction_nm", f.friction_nm);
    }
  }
  if (c.bode) {
    out += "\n# The joints' frequency response and the inertia, damping and stiffness fitted\n";
    out += "# to it (calibrate bode).\n";
    out += "[bode]\n";
    line(out, "carrier_speed_rad_s", c.bode->carrier_speed_rad_s);
    line(out, "delay_s", c.bode->delay_s);
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      const AxisBode& a = c.bode->axes[i];
      out += fmt::format("\n[bode.{}]\n", kAxisNames[i]);
      line(out, "inertia_kg_m2", a.inertia_kg_m2, "inertia_uncertainty_kg_m2");
      line(out, "damping_nm_s_per_rad", a.damping_nm_s_per_rad, "damping_uncertainty_nm_s_per_rad");
      line(out, "stiffness_nm_per_rad", a.stiffness_nm_per_rad, "stiffness_uncertainty_nm_per_rad");
      line(out, "frequency_hz", a.frequency_hz);
      line(out, "magnitude_db", a.magnitude_db);
      line(out, "phase_deg", a.phase_deg);
      line(out, "fitted_magnitude_db", a.fitted_magnitude_db);
      line(out, "fitted_phase_deg", a.fitted_phase_deg);
    }
  }
  if (c.ripple) {
    out += "\n# The motors' ripple and cogging by rotor angle (calibrate ripple): cogging in\n";
    out += "# joint N*m, ripple relative to the command.\n";
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      out += fmt::format("\n[ripple.{}]\n", kAxisNames[i]);
      line(out, "rotor_offset_rad", c.ripple->rotor_offset_rad[i]);
      line(out, "residual_fraction", c.ripple->residual_fraction[i]);
      series(out, "cogging", c.ripple->map.axes[i].cogging_nm, true);
      series(out, "ripple", c.ripple->map.axes[i].ripple, false);
    }
  }
  return out;
}

void write_calibration(const std::string& path, const Calibration& calibration) {
  const std::string text = format_calibration(calibration);
  // A result that would not load (a figure out of its range) is refused
  // with the loader's message before anything is written.
  static_cast<void>(parse_calibration(text, path));
  io::write_file_atomically(path, text);
}

void require_device(const Calibration& calibration, const std::string& device_name,
                    const std::string& origin) {
  if (calibration.device != device_name) {
    throw InputError(origin, "measured on the device '" + one_line(calibration.device) +
                                 "', not on '" + one_line(device_name) +
                                 "': calibrate this device (gearshift calibrate all --device " +
                                 one_line(device_name) + ")");
  }
}

}  // namespace gearshift::calibration
