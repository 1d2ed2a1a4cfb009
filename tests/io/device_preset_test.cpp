#include "gearshift/io/device_preset.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/device/device.hpp"
#include "gearshift/io/embedded_presets.hpp"
#include "gearshift/kinematics/spherical_lever.hpp"
#include "gearshift/sim/lever_model.hpp"
#include "input_error_text.hpp"

namespace gearshift::io {
namespace {

using testing_support::line_of;
using testing_support::without_line;

constexpr std::size_t kSelection = static_cast<std::size_t>(device::Axis::Selection);
constexpr std::size_t kEngagement = static_cast<std::size_t>(device::Axis::Engagement);

// Only the required keys, with round numbers; the bad-input cases below each
// change one thing in it.
constexpr std::string_view kMinimalPreset = R"(format = "gearshift-device"
version = 1
name = "minimal"

[geometry]
lever_length_m = 0.2
knob_height_m = 0.03

[gravity]
lever_mass_kg = 0.3
com_distance_m = 0.1

[axis.selection]
lever_inertia_kg_m2 = 0.005
[axis.selection.motor]
torque_constant_nm_per_a = 0.06
rotor_inertia_kg_m2 = 1.4e-5
rated_torque_nm = 0.19
[axis.selection.amplifier]
peak_current_a = 10.0
continuous_current_a = 3.0
bandwidth_hz = 2000.0
[axis.selection.transmission]
ratio = 20.0
[axis.selection.friction]
viscous_nm_s_per_rad = 0.03
coulomb_nm = 0.02
static_nm = 0.03
[axis.selection.encoder]
counts_per_motor_rev = 2000
[axis.selection.limits]
min_rad = -0.3
max_rad = 0.3
stop_stiffness_nm_per_rad = 1000.0
stop_damping_nm_s_per_rad = 2.0

[axis.engagement]
lever_inertia_kg_m2 = 0.006
[axis.engagement.motor]
torque_constant_nm_per_a = 0.06
rotor_inertia_kg_m2 = 1.4e-5
rated_torque_nm = 0.19
[axis.engagement.amplifier]
peak_current_a = 10.0
continuous_current_a = 3.0
bandwidth_hz = 2000.0
[axis.engagement.transmission]
ratio = 20.0
[axis.engagement.friction]
viscous_nm_s_per_rad = 0.03
coulomb_nm = 0.02
static_nm = 0.03
[axis.engagement.encoder]
counts_per_motor_rev = 2000
[axis.engagement.limits]
min_rad = -0.35
max_rad = 0.35
stop_stiffness_nm_per_rad = 1000.0
stop_damping_nm_s_per_rad = 2.0
)";

// Replaces the one occurrence of `from`; fails the test if there is not
// exactly one, so a case cannot pass by mutating nothing.
std::string replace_once(std::string_view text, std::string_view from, std::string_view to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string_view::npos) << "'" << from << "' not in the base preset";
  if (at == std::string_view::npos) return std::string(text);
  EXPECT_EQ(text.find(from, at + 1), std::string_view::npos) << "'" << from << "' is ambiguous";
  std::string out(text);
  out.replace(at, from.size(), to);
  return out;
}

std::string write_temp_file(const std::string& file_name, std::string_view contents) {
  const std::string path = testing::TempDir() + file_name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << contents;
  return path;
}

// The one-line InputError message thrown by `action`, or "" if none.
std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

std::string embedded_text(std::string_view name) {
  for (const EmbeddedPreset& preset : embedded_presets()) {
    if (preset.name == name) return std::string(preset.toml);
  }
  ADD_FAILURE() << "no embedded preset " << name;
  return "";
}

// Largest force the engagement axis can push the knob with, at neutral:
// the amplifier-limited joint torque mapped through the lever's kinematics.
double peak_engagement_knob_force_n(const sim::LeverModel& model) {
  const device::DeviceCapabilities capabilities = model.capabilities();
  const kinematics::SphericalLever lever(model.geometry);
  const Vec2 force = lever.knob_force_from_joint_torque(
      {0.0, 0.0}, {0.0, capabilities.axes[kEngagement].peak_joint_torque_nm()});
  return std::abs(force.y);
}

TEST(DevicePreset, EmbeddedPresetNamesAreSortedAndContainBothThesisSimulators) {
  const std::vector<std::string> names = embedded_preset_names();
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
  EXPECT_NE(std::find(names.begin(), names.end(), "thesis-dc"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "thesis-akd"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), std::string(kDefaultDevicePreset)), names.end());
}

TEST(DevicePreset, EveryEmbeddedPresetLoadsValidatesAndCarriesItsName) {
  for (const std::string& name : embedded_preset_names()) {
    SCOPED_TRACE(name);
    sim::LeverModel model;
    ASSERT_NO_THROW(model = load_device_preset(name));
    EXPECT_NO_THROW(model.validate());
    EXPECT_EQ(model.name, name);
    EXPECT_FALSE(model.description.empty());
    EXPECT_FALSE(model.sources.empty()) << "every preset cites its datasheets";
    EXPECT_EQ(model.axes[kSelection].name, "selection");
    EXPECT_EQ(model.axes[kEngagement].name, "engagement");
  }
}

TEST(DevicePreset, SecondSimulatorPushesAtLeast150NewtonsAlongEngagement) {
  const sim::LeverModel akd = load_device_preset("thesis-akd");
  EXPECT_GE(peak_engagement_knob_force_n(akd), 150.0);
}

TEST(DevicePreset, FirstSimulatorIsClearlyWeakerThanTheSecond) {
  const double dc_force_n = peak_engagement_knob_force_n(load_device_preset("thesis-dc"));
  const double akd_force_n = peak_engagement_knob_force_n(load_device_preset("thesis-akd"));
  // The thesis: the first simulator "cannot fit all the specifications".
  EXPECT_LT(dc_force_n, 150.0);
  EXPECT_LT(dc_force_n, 0.5 * akd_force_n);
  EXPECT_GT(dc_force_n, 20.0) << "still strong enough to render a synchronizer";
}

TEST(DevicePreset, JointLimitsCoverTheGearshiftTravelAtTheKnob) {
  // Needed: about +-60 mm along engagement and +-45 mm across the gates.
  for (const std::string& name : embedded_preset_names()) {
    SCOPED_TRACE(name);
    const sim::LeverModel model = load_device_preset(name);
    const kinematics::SphericalLever lever(model.geometry);
    const sim::JointLimitParams& engagement = model.axes[kEngagement].limits;
    const sim::JointLimitParams& selection = model.axes[kSelection].limits;
    EXPECT_GE(std::abs(lever.knob_coordinates({0.0, engagement.max_rad}).y), 0.060);
    EXPECT_GE(std::abs(lever.knob_coordinates({0.0, engagement.min_rad}).y), 0.060);
    EXPECT_GE(std::abs(lever.knob_coordinates({selection.max_rad, 0.0}).x), 0.045);
    EXPECT_GE(std::abs(lever.knob_coordinates({selection.min_rad, 0.0}).x), 0.045);
  }
}

TEST(DevicePreset, AkdTorqueCommandResolutionIsOnePerMilleOfRatedTorque) {
  // CiA 402 object 0x6071 is an INTEGER16 in per mille of rated torque.
  const sim::LeverModel akd = load_device_preset("thesis-akd");
  for (const sim::AxisModel& axis : akd.axes) {
    SCOPED_TRACE(axis.name);
    EXPECT_NEAR(axis.amplifier.command_lsb_nm, 0.001 * axis.motor.rated_torque_nm, 1e-12);
  }
}

TEST(DevicePreset, DcTorqueCommandResolutionIsTwelveBitsOverPlusMinusPeakCurrent) {
  const sim::LeverModel dc = load_device_preset("thesis-dc");
  for (const sim::AxisModel& axis : dc.axes) {
    SCOPED_TRACE(axis.name);
    const double expected_lsb_nm =
        2.0 * axis.amplifier.peak_current_a * axis.motor.torque_constant_nm_per_a / 4096.0;
    EXPECT_NEAR(axis.amplifier.command_lsb_nm, expected_lsb_nm, 1e-3 * expected_lsb_nm);
  }
}

TEST(DevicePreset, AkdFeedbackIsNoisyAndRarelySpikyWhileTheOpticalEncoderIsExact) {
  const sim::LeverModel akd = load_device_preset("thesis-akd");
  const sim::LeverModel dc = load_device_preset("thesis-dc");
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    SCOPED_TRACE(akd.axes[i].name);
    const sim::EncoderParams& feedback = akd.axes[i].encoder;
    EXPECT_EQ(feedback.counts_per_motor_rev, 1048576.0) << "0x6063 at FB1.PSCALE = 20";
    EXPECT_GT(feedback.noise_counts_rms, 0.0);
    EXPECT_GT(feedback.spike_probability, 0.0);
    EXPECT_LE(feedback.spike_probability, 1e-3) << "spikes are rare glitches";
    EXPECT_GT(feedback.spike_amplitude_counts, 10.0 * feedback.noise_counts_rms)
        << "a spike must stand out of the noise";
    const sim::EncoderParams& optical = dc.axes[i].encoder;
    EXPECT_EQ(optical.counts_per_motor_rev, 2000.0) << "HEDL 5540: 500 lines x 4";
    EXPECT_EQ(optical.noise_counts_rms, 0.0);
    EXPECT_EQ(optical.spike_probability, 0.0);
  }
}

TEST(DevicePreset, BusDelaysTheAkdByOneCycleAndTheDspNotAtAll) {
  const sim::LeverModel akd = load_device_preset("thesis-akd");
  const sim::LeverModel dc = load_device_preset("thesis-dc");
  EXPECT_EQ(akd.command_delay_cycles, 1);
  EXPECT_EQ(dc.command_delay_cycles, 0);
  const std::vector<double> akd_recommended{0.00025, 0.0005, 0.001, 0.002, 0.004};
  EXPECT_EQ(akd.supported_cycle_times_s, akd_recommended);
  for (const sim::LeverModel* model : {&akd, &dc}) {
    EXPECT_TRUE(model->capabilities().supports_cycle_time(1.0 / model->default_rate_hz));
  }
}

TEST(DevicePreset, EachPresetModelsItsMotorsTorqueDisturbance) {
  const sim::LeverModel akd = load_device_preset("thesis-akd");
  const sim::LeverModel dc = load_device_preset("thesis-dc");
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    // Brushless AKM: slotted stator, so cogging as well as ripple.
    EXPECT_FALSE(akd.axes[i].motor.ripple.empty());
    EXPECT_FALSE(akd.axes[i].motor.cogging.empty());
    // Ironless brushed RE: commutation ripple, no cogging.
    EXPECT_FALSE(dc.axes[i].motor.ripple.empty());
    EXPECT_TRUE(dc.axes[i].motor.cogging.empty());
  }
}

TEST(DevicePreset, LoadsFromAFilePath) {
  const std::string text =
      replace_once(embedded_text("thesis-dc"), "name = \"thesis-dc\"", "name = \"bench-copy\"");
  const std::string path = write_temp_file("device_preset_test_copy.toml", text);
  const sim::LeverModel copy = load_device_preset(path);
  const sim::LeverModel original = load_device_preset("thesis-dc");
  EXPECT_EQ(copy.name, "bench-copy");
  EXPECT_EQ(copy.axes[kEngagement].transmission.ratio,
            original.axes[kEngagement].transmission.ratio);
  EXPECT_EQ(copy.axes[kSelection].motor.ripple.size(),
            original.axes[kSelection].motor.ripple.size());
}

TEST(DevicePreset, EmbeddedCopyMatchesTheFileInTheSourceTree) {
  const char* source_dir = std::getenv("GEARSHIFT_SOURCE_DIR");
  if (source_dir == nullptr) GTEST_SKIP() << "GEARSHIFT_SOURCE_DIR is set by ctest";
  for (const std::string& name : embedded_preset_names()) {
    SCOPED_TRACE(name);
    const sim::LeverModel file =
        load_device_preset(std::string(source_dir) + "/data/devices/" + name + ".toml");
    const sim::LeverModel embedded = load_device_preset(name);
    EXPECT_EQ(file.description, embedded.description);
    EXPECT_EQ(file.axes[kEngagement].motor.torque_constant_nm_per_a,
              embedded.axes[kEngagement].motor.torque_constant_nm_per_a);
    EXPECT_EQ(file.axes[kSelection].encoder.initial_count,
              embedded.axes[kSelection].encoder.initial_count);
  }
}

TEST(DevicePreset, OptionalKeysTakeTheirDocumentedDefaults) {
  const sim::LeverModel model = parse_device_preset(kMinimalPreset, "minimal.toml");
  EXPECT_EQ(model.default_rate_hz, 1000.0);
  EXPECT_EQ(model.supported_cycle_times_s, std::vector<double>{0.001});
  EXPECT_EQ(model.command_delay_cycles, 0);
  EXPECT_EQ(model.physics_substeps, 20);
  EXPECT_TRUE(model.has_knob_force_sensor);
  EXPECT_TRUE(model.description.empty());
  EXPECT_TRUE(model.sources.empty());
  for (const sim::AxisModel& axis : model.axes) {
    SCOPED_TRACE(axis.name);
    EXPECT_TRUE(axis.motor.model.empty());
    EXPECT_TRUE(axis.motor.ripple.empty());
    EXPECT_TRUE(axis.motor.cogging.empty());
    EXPECT_EQ(axis.amplifier.command_lsb_nm, 0.0);
    EXPECT_EQ(axis.transmission.pulley_inertia_kg_m2, 0.0);
    EXPECT_EQ(axis.friction.stick_velocity_rad_s, sim::FrictionParams{}.stick_velocity_rad_s);
    EXPECT_EQ(axis.encoder.noise_counts_rms, 0.0);
    EXPECT_EQ(axis.encoder.spike_probability, 0.0);
    EXPECT_EQ(axis.encoder.spike_amplitude_counts, 0.0);
    EXPECT_EQ(axis.encoder.initial_count, 0);
  }
}

TEST(DevicePreset, IntegersAreAcceptedWhereNumbersAreExpected) {
  const std::string text =
      replace_once(replace_once(kMinimalPreset, "[axis.engagement.transmission]\nratio = 20.0",
                                "[axis.engagement.transmission]\nratio = 12"),
                   "peak_current_a = 10.0\ncontinuous_current_a = 3.0\nbandwidth_hz = 2000.0\n"
                   "[axis.engagement.transmission]",
                   "peak_current_a = 10\ncontinuous_current_a = 3\nbandwidth_hz = 2000\n"
                   "[axis.engagement.transmission]");
  const sim::LeverModel model = parse_device_preset(text, "integers.toml");
  EXPECT_EQ(model.axes[kEngagement].transmission.ratio, 12.0);
  EXPECT_EQ(model.axes[kEngagement].amplifier.peak_current_a, 10.0);
}

TEST(DevicePreset, ReadsHarmonicsWrittenAsArraysOfTables) {
  const std::string text = replace_once(kMinimalPreset, "rated_torque_nm = 0.19\n[axis.selection.",
                                        "rated_torque_nm = 0.19\n"
                                        "[[axis.selection.motor.cogging]]\n"
                                        "cycles_per_motor_rev = 18\namplitude = 0.01\n"
                                        "[[axis.selection.motor.cogging]]\n"
                                        "cycles_per_motor_rev = 36\namplitude = 0.004\n"
                                        "phase_rad = 0.5\n"
                                        "[axis.selection.");
  const sim::LeverModel model = parse_device_preset(text, "cogging.toml");
  const std::vector<sim::Harmonic>& cogging = model.axes[kSelection].motor.cogging;
  ASSERT_EQ(cogging.size(), 2u);
  EXPECT_EQ(cogging[0].cycles_per_motor_rev, 18.0);
  EXPECT_EQ(cogging[0].phase_rad, 0.0);
  EXPECT_EQ(cogging[1].amplitude, 0.004);
  EXPECT_EQ(cogging[1].phase_rad, 0.5);
}

struct BadPreset {
  std::string label;
  std::string text;
  std::vector<std::string> expected;  // substrings of the one-line message
};

std::vector<BadPreset> bad_presets() {
  const std::string_view base = kMinimalPreset;
  std::vector<BadPreset> cases;
  cases.push_back(
      {"wrong format string",
       replace_once(base, "format = \"gearshift-device\"", "format = \"gearshift-pro\""),
       {"bad.toml: format: ", "\"gearshift-device\"", "\"gearshift-pro\""}});
  cases.push_back({"missing format",
                   replace_once(base, "format = \"gearshift-device\"\n", ""),
                   {"bad.toml: format: missing"}});
  cases.push_back({"unknown version",
                   replace_once(base, "version = 1", "version = 2"),
                   {"bad.toml: version: ", "version 2"}});
  cases.push_back({"version as a string",
                   replace_once(base, "version = 1", "version = \"1\""),
                   {"bad.toml: version: ", "expected an integer"}});
  cases.push_back(
      {"typo in a motor key",
       replace_once(base, "[axis.selection.motor]\ntorque_constant_nm_per_a",
                    "[axis.selection.motor]\ntorque_constnt"),
       {"bad.toml: axis.selection.motor.torque_constnt: unknown key", "torque_constant_nm_per_a"}});
  cases.push_back(
      {"typo at the top level",
       replace_once(base, "name = \"minimal\"", "name = \"minimal\"\nphysics_substep = 20"),
       {"bad.toml: physics_substep: unknown key", "physics_substeps"}});
  cases.push_back(
      {"unknown axis",
       replace_once(base, "[axis.selection]\n", "[axis.gearbox]\nx = 1\n[axis.selection]\n"),
       {"bad.toml: axis.gearbox: unknown key", "selection", "engagement"}});
  cases.push_back({"wrong type",
                   replace_once(base, "lever_length_m = 0.2", "lever_length_m = \"long\""),
                   {"bad.toml: geometry.lever_length_m: expected a number in [0.05, 1] m, got the "
                    "string \"long\""}});
  cases.push_back({"boolean as a string",
                   replace_once(base, "name = \"minimal\"",
                                "name = \"minimal\"\n"
                                "has_knob_force_sensor = \"yes\""),
                   {"bad.toml: has_knob_force_sensor: expected true or false"}});
  cases.push_back(
      {"integer key given a fraction",
       replace_once(base, "name = \"minimal\"", "name = \"minimal\"\ncommand_delay_cycles = 1.5"),
       {"bad.toml: command_delay_cycles: expected an integer", "got a floating-point number"}});
  cases.push_back(
      {"delay beyond the delay line",
       replace_once(base, "name = \"minimal\"", "name = \"minimal\"\ncommand_delay_cycles = 99"),
       {"bad.toml: command_delay_cycles: ", "got 99"}});
  cases.push_back({"missing required key",
                   replace_once(base,
                                "rotor_inertia_kg_m2 = 1.4e-5\nrated_torque_nm = 0.19\n"
                                "[axis.engagement.amplifier]",
                                "rotor_inertia_kg_m2 = 1.4e-5\n[axis.engagement.amplifier]"),
                   {"bad.toml: axis.engagement.motor.rated_torque_nm: missing (expected a number "
                    "in [0.001, 100] N*m)"}});
  cases.push_back(
      {"missing table",
       replace_once(base, "[axis.selection.encoder]\ncounts_per_motor_rev = 2000\n", ""),
       {"bad.toml: axis.selection.encoder: missing"}});
  cases.push_back({"negative inertia",
                   replace_once(base, "[axis.selection]\nlever_inertia_kg_m2 = 0.005",
                                "[axis.selection]\nlever_inertia_kg_m2 = -0.005"),
                   {"bad.toml: axis.selection.lever_inertia_kg_m2: expected a number in (0, 1] "
                    "kg*m^2, got -0.005"}});
  cases.push_back(
      {"static friction below coulomb",
       replace_once(base, "coulomb_nm = 0.02\nstatic_nm = 0.03\n[axis.engagement.encoder]",
                    "coulomb_nm = 0.02\nstatic_nm = 0.01\n[axis.engagement.encoder]"),
       {"bad.toml: axis.engagement.friction.static_nm: expected at least coulomb_nm (0.02 N*m), "
        "got 0.01 N*m"}});
  cases.push_back({"end stop on the wrong side",
                   replace_once(base, "min_rad = -0.3\n", "min_rad = 0.1\n"),
                   {"bad.toml: axis.selection.limits.min_rad: "}});
  cases.push_back(
      {"fractional ripple order",
       replace_once(base, "rated_torque_nm = 0.19\n[axis.selection.",
                    "rated_torque_nm = 0.19\nripple = [ { cycles_per_motor_rev = 6.5, "
                    "amplitude = 0.02 } ]\n[axis.selection."),
       {"bad.toml: axis.selection.motor.ripple[0].cycles_per_motor_rev: ", "whole", "6.5"}});
  cases.push_back(
      {"ripple larger than the torque",
       replace_once(base, "rated_torque_nm = 0.19\n[axis.selection.",
                    "rated_torque_nm = 0.19\nripple = [ { cycles_per_motor_rev = 6, "
                    "amplitude = 0.02 }, { cycles_per_motor_rev = 12, amplitude = 1.5 } "
                    "]\n[axis.selection."),
       {"bad.toml: axis.selection.motor.ripple[1].amplitude: ", "1.5"}});
  cases.push_back({"ripple entry that is not a table",
                   replace_once(base, "rated_torque_nm = 0.19\n[axis.selection.",
                                "rated_torque_nm = 0.19\nripple = [ 6 ]\n[axis.selection."),
                   {"bad.toml: axis.selection.motor.ripple[0]: expected a table", "an integer"}});
  cases.push_back({"typo inside a ripple entry",
                   replace_once(base, "rated_torque_nm = 0.19\n[axis.selection.",
                                "rated_torque_nm = 0.19\nripple = [ { cycles_per_motor_rev = 6, "
                                "amplitud = 0.02 } ]\n[axis.selection."),
                   {"bad.toml: axis.selection.motor.ripple[0].amplitud: unknown key"}});
  cases.push_back({"infinite number",
                   replace_once(base, "bandwidth_hz = 2000.0\n[axis.selection.",
                                "bandwidth_hz = inf\n[axis.selection."),
                   {"bad.toml: axis.selection.amplifier.bandwidth_hz: ", "got inf"}});
  cases.push_back({"default rate not among the cycle times",
                   replace_once(base, "name = \"minimal\"",
                                "name = \"minimal\"\ndefault_rate_hz = 3000\n"
                                "supported_cycle_times_s = [0.001, 0.0005]"),
                   {"bad.toml: default_rate_hz: ", "supported_cycle_times_s"}});
  cases.push_back({"cycle time that is not a number",
                   replace_once(base, "name = \"minimal\"",
                                "name = \"minimal\"\nsupported_cycle_times_s = [0.001, \"fast\"]"),
                   {"bad.toml: supported_cycle_times_s[1]: ", "string"}});
  return cases;
}

TEST(DevicePreset, BadInputsAreReportedOnOneLineWithOriginAndKeyPath) {
  // The base preset itself is valid, so each failure below comes from its mutation.
  ASSERT_NO_THROW(parse_device_preset(kMinimalPreset, "bad.toml"));
  for (const BadPreset& bad : bad_presets()) {
    SCOPED_TRACE(bad.label);
    const std::string message =
        without_line(error_of([&] { parse_device_preset(bad.text, "bad.toml"); }), "bad.toml");
    ASSERT_FALSE(message.empty()) << "accepted";
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    for (const std::string& part : bad.expected) {
      EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
    }
  }
}

TEST(DevicePreset, SyntaxErrorsGiveTheLineAndColumn) {
  const std::string text = replace_once(kMinimalPreset, "[gravity]\n", "[gravity\n");
  const std::size_t at = text.find("[gravity");
  const auto line =
      1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n');
  const std::string message = error_of([&] { parse_device_preset(text, "broken.toml"); });
  ASSERT_FALSE(message.empty());
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  EXPECT_EQ(message.rfind("broken.toml:" + std::to_string(line) + ":", 0), 0u) << message;
  EXPECT_NE(message.find("TOML syntax error"), std::string::npos) << message;
}

TEST(DevicePreset, MissingFileNamesThePath) {
  const std::string path = testing::TempDir() + "device_preset_test_does_not_exist.toml";
  const std::string message = error_of([&] { load_device_preset(path); });
  EXPECT_EQ(message.rfind(path + ": cannot read file", 0), 0u) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos);
}

TEST(DevicePreset, ADirectoryIsNotAPresetFile) {
  const std::string message = error_of([] { load_device_preset(testing::TempDir()); });
  EXPECT_NE(message.find("cannot read file"), std::string::npos) << message;
}

TEST(DevicePreset, ErrorsInAFileNameThatFileItsLineAndTheKey) {
  const std::string text = replace_once(kMinimalPreset, "ratio = 20.0\n[axis.selection.",
                                        "ratio = -20.0\n[axis.selection.");
  const std::string path = write_temp_file("device_preset_test_bad.toml", text);
  const std::string message = error_of([&] { load_device_preset(path); });
  EXPECT_EQ(message.rfind(path + ":" + std::to_string(line_of(text, "ratio = -20.0")) +
                              ": axis.selection.transmission.ratio: ",
                          0),
            0u)
      << message;
}

TEST(DevicePreset, NameEndingInTomlIsReadAsAFileNotAnEmbeddedPreset) {
  const std::string message = error_of([] { load_device_preset("thesis-akd.toml"); });
  EXPECT_NE(message.find("cannot read file"), std::string::npos) << message;
}

TEST(DevicePreset, UnknownPresetNameListsTheValidOnes) {
  const std::string message = error_of([] { load_device_preset("thesis-xyz"); });
  EXPECT_NE(message.find("unknown device preset 'thesis-xyz'"), std::string::npos) << message;
  for (const std::string& name : embedded_preset_names()) {
    EXPECT_NE(message.find(name), std::string::npos) << message;
  }
  EXPECT_NE(message.find(".toml"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos);
}

}  // namespace
}  // namespace gearshift::io
