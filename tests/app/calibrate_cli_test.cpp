// gearshift calibrate and --calibration end to end (docs/calibration.md): a
// simulated device whose preset is wrong (friction doubled, torque constant
// 10 % high) renders C635 measurably closer to the true device once its
// calibration is loaded; bad calibration files get the one-line error.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "cli_process.hpp"
#include "gearshift/io/embedded_presets.hpp"
#include "input_error_text.hpp"
#include "shipped_files.hpp"
#include "source_tree.hpp"

namespace gearshift::app_calibrate {

namespace fs = std::filesystem;
using nlohmann::json;
using testing_support::CliResult;

fs::path scratch() {
  const fs::path dir = fs::path(::testing::TempDir()) /
                       ("gearshift_calibrate_" + std::to_string(::getpid()) + "_" +
                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(dir);
  return dir;
}

CliResult gearshift(const std::vector<std::string>& args) {
  return testing_support::run_process(GEARSHIFT_CLI_PATH, args, scratch());
}

// A file of the test's scratch directory (the CLI runs in the test's own
// working directory).
std::string at(const std::string& name) { return (scratch() / name).string(); }

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

std::string fmt_damping(double damping) {
  char text[64];
  std::snprintf(text, sizeof(text), "damping_n_s_per_m = %.1f ", damping);
  return text;
}

std::string written(const std::string& name, const std::string& text) {
  const fs::path path = scratch() / name;
  std::ofstream(path) << text;
  return path.string();
}

// thesis-akd as a careless preset would have it: another name, Kt 10 %
// high (the drives convert commands with it), friction doubled.
std::string misconfigured_preset() {
  std::string text = testing_support::shipped_text(io::embedded_presets(), "thesis-akd");
  text = replaced(text, "name = \"thesis-akd\"", "name = \"thesis-akd-misconfigured\"");
  for (int axis = 0; axis < 2; ++axis) {
    text = replaced(text, "torque_constant_nm_per_a = 0.56 ", "torque_constant_nm_per_a = 0.616 ");
    text = replaced(text, "viscous_nm_s_per_rad = 0.02 ", "viscous_nm_s_per_rad = 0.04 ");
    text = replaced(text, "coulomb_nm = 0.06 ", "coulomb_nm = 0.12 ");
    text = replaced(text, "static_nm = 0.08 ", "static_nm = 0.16 ");
  }
  return written("misconfigured.toml", text);
}

json simulate_c635(const std::vector<std::string>& device_args) {
  std::vector<std::string> args{"simulate", "--gearbox", "c635", "--grip", "firm", "--json"};
  args.insert(args.end(), device_args.begin(), device_args.end());
  const CliResult r = gearshift(args);
  EXPECT_EQ(r.status, 0) << r.err;
  return json::parse(r.out, nullptr, false);
}

TEST(CliCalibrate, AMisconfiguredPresetRendersC635CloserToTheTrueDeviceWithItsCalibration) {
  const std::string preset = misconfigured_preset();
  // The torque coefficient, then the friction with it divided out.
  const CliResult torque = gearshift({"calibrate", "torque", "--device", preset, "--plant",
                                      "thesis-akd", "-o", at("torque.toml")});
  ASSERT_EQ(torque.status, 0) << torque.err;
  const CliResult friction =
      gearshift({"calibrate", "friction", "--device", preset, "--plant", "thesis-akd",
                 "--calibration", at("torque.toml"), "-o", at("calibration.toml"), "--json"});
  ASSERT_EQ(friction.status, 0) << friction.err;
  const json measured = json::parse(friction.out);
  EXPECT_NEAR(measured["torque"]["engagement"]["coefficient"]["value"].get<double>(), 1.0 / 1.1,
              0.02 / 1.1);
  EXPECT_EQ(measured["output"], at("calibration.toml"));

  const json truth = simulate_c635({"--device", "thesis-akd"});
  const json wrong = simulate_c635({"--device", preset, "--plant", "thesis-akd"});
  const json calibrated = simulate_c635(
      {"--device", preset, "--plant", "thesis-akd", "--calibration", at("calibration.toml")});
  EXPECT_EQ(calibrated["device_assumed"]["calibration"], at("calibration.toml"));
  // Peak engagement force of each gear: the calibrated rendering's mean
  // error against the true device's under half the uncalibrated one's.
  double wrong_error = 0.0;
  double calibrated_error = 0.0;
  int gears = 0;
  for (const auto& [gear, peak] : truth["peak_engagement_force_n"].items()) {
    const double t = peak.get<double>();
    wrong_error += std::abs(wrong["peak_engagement_force_n"][gear].get<double>() - t) / t;
    calibrated_error += std::abs(calibrated["peak_engagement_force_n"][gear].get<double>() - t) / t;
    ++gears;
  }
  ASSERT_EQ(gears, 7);
  std::printf(
      "[ calibration ] peak engagement force error: %.1f %% wrong preset, %.1f %% "
      "calibrated\n",
      100.0 * wrong_error / gears, 100.0 * calibrated_error / gears);
  EXPECT_LT(calibrated_error, 0.5 * wrong_error);
  EXPECT_LT(calibrated_error / gears, 0.05);
  // The largest passive wall the rendering assumes (the passivity bound
  // from the device's damping): twice the truth with the doubled friction,
  // the truth's within 5 % with the calibration.
  for (const char* axis : {"selection", "engagement"}) {
    const double t = truth["device_assumed"][axis]["largest_passive_wall_n_per_m"];
    const double w = wrong["device_assumed"][axis]["largest_passive_wall_n_per_m"];
    const double c = calibrated["device_assumed"][axis]["largest_passive_wall_n_per_m"];
    std::printf(
        "[ calibration ] %s largest passive wall: %.0f true, %.0f wrong, %.0f calibrated "
        "N/m\n",
        axis, t, w, c);
    EXPECT_NEAR(w, 2.0 * t, 0.05 * t) << axis;
    EXPECT_NEAR(c, t, 0.05 * t) << axis;
  }
  EXPECT_EQ(calibrated["gears_reached"], truth["gears_reached"]);
}

// ---- stability identify --recording ----

// A recording of C635's model with its engagement damping set to
// `damping`: every gear, engine off and on, three times each.
std::string recording_with_damping(double damping, const std::string& name) {
  std::string model =
      testing_support::read_text(testing_support::source_dir() + "/data/models/c635.toml");
  model = replaced(model, "damping_n_s_per_m = 8.0 ", fmt_damping(damping));
  const std::string model_file = written(name + ".toml", model);
  // The recording is the fixture: the optimized recorder makes it.
  const CliResult r = testing_support::run_process(
      testing_support::optimized_cli_or(GEARSHIFT_CLI_PATH),
      {"record", "--model", model_file, "--maneuver", "static:all;dynamic:all", "--repetitions",
       "3", "--seed", "11", "-o", at(name + ".csv")},
      scratch());
  EXPECT_EQ(r.status, 0) << r.err;
  return at(name + ".csv");
}

void expect_identified_damping(double damping) {
  const std::string recording =
      recording_with_damping(damping, "damping" + std::to_string(static_cast<int>(damping)));
  const CliResult r =
      gearshift({"stability", "identify", "--gearbox", "c635", "--recording", recording, "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const json got = json::parse(r.out);
  ASSERT_EQ(got["gears"].size(), 7U);
  for (const json& gear : got["gears"]) {
    const double b = gear["damping_n_s_per_m"];
    std::printf("[ calibration ] damping %g N s/m, gear %s: %.2f\n", damping,
                gear["gear"].get<std::string>().c_str(), b);
    EXPECT_NEAR(b, damping, 0.10 * damping) << "gear " << gear["gear"];
    EXPECT_GE(gear["engagements"].get<int>(), 6);
  }
  EXPECT_EQ(got["method"].get<std::string>().rfind("adaptive:g0=", 0), 0U);
}

TEST(CliCalibrate, IdentifyFromRecordingsRecoversEachGearsDampingOf8NsPerMWithinTenPercent) {
  expect_identified_damping(8.0);
}

TEST(CliCalibrate, IdentifyFromRecordingsRecoversEachGearsDampingOf25NsPerMWithinTenPercent) {
  expect_identified_damping(25.0);
}

// A calibration file of thesis-akd with its torque section only, as
// `calibrate torque` writes it.
std::string torque_calibration() {
  const CliResult r = gearshift({"calibrate", "torque", "-o", at("good.toml")});
  EXPECT_EQ(r.status, 0) << r.err;
  return testing_support::read_text(scratch() / "good.toml");
}

void expect_refused(const CliResult& r, const std::string& expected) {
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.err, "gearshift: error: " + expected + "\n");
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(CliCalibrate, BadCalibrationFilesGetTheOneLineErrorWithFileLineAndKey) {
  const std::string good = torque_calibration();
  ASSERT_FALSE(good.empty());
  struct Case {
    std::string from;
    std::string to;
    std::string expected;  // after "FILE:LINE: "
  };
  const std::string first_coefficient =
      good.substr(good.find("coefficient = "),
                  good.find('\n', good.find("coefficient = ")) - good.find("coefficient = "));
  const std::vector<Case> cases = {
      {"format = \"gearshift-calibration\"", "format = \"gearshift-device\"",
       "format: expected \"gearshift-calibration\", got \"gearshift-device\""},
      {"version = 1", "version = 7",
       "version: unknown format version 7 (this build reads version 1)"},
      {first_coefficient, "coefficient = 50.0",
       "torque.selection.coefficient: expected a number in [0.2, 5], got 50"},
      {"mass_kg = 0.05", "mass_kg = -1.0",
       "torque.mass_kg: expected a number in [0.005, 5] kg, got -1"},
      {"mass_kg = 0.05", "mass_kg = 0.05\nmass_g = 50", "torque.mass_g: unknown key"},
  };
  for (const Case& c : cases) {
    const std::string text = replaced(good, c.from, c.to);
    const std::string file = written("bad.toml", text);
    const CliResult r = gearshift({"simulate", "--gearbox", "c635", "--calibration", file});
    EXPECT_EQ(r.status, 2) << c.to << "\n" << r.err;
    // FILE:LINE: for a key in the file.
    const std::string where =
        c.expected.rfind("format", 0) == 0 || c.expected.rfind("version", 0) == 0
            ? file + ":" + std::to_string(testing_support::line_of(text, c.to.substr(0, 7)))
            : file + ":" +
                  std::to_string(testing_support::line_of(text, c.to.substr(c.to.rfind('\n') + 1)));
    EXPECT_EQ(r.err.rfind("gearshift: error: " + where + ": ", 0), 0U) << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(r.out.empty());
  }
  // A file without any procedure's result, and one of another device.
  const std::string empty = written("empty.toml", good.substr(0, good.find("[torque]")));
  const CliResult none = gearshift({"simulate", "--gearbox", "c635", "--calibration", empty});
  EXPECT_EQ(none.status, 2);
  EXPECT_NE(none.err.find("holds no procedure's result"), std::string::npos) << none.err;
  const std::string akd = written("akd.toml", good);
  expect_refused(
      gearshift({"simulate", "--device", "thesis-dc", "--gearbox", "c635", "--calibration", akd}),
      akd +
          ": measured on the device 'thesis-akd', not on 'thesis-dc': calibrate this "
          "device (gearshift calibrate all --device thesis-dc)");
  // run and serve check it before the bus or the session starts.
  expect_refused(gearshift({"run", "--device", "ethercat:gearshift-none", "--preset", "thesis-dc",
                            "--gearbox", "c635", "--calibration", akd}),
                 akd +
                     ": measured on the device 'thesis-akd', not on 'thesis-dc': calibrate this "
                     "device (gearshift calibrate all --device thesis-dc)");
  expect_refused(gearshift({"serve", "--device", "thesis-dc", "--calibration", akd}),
                 akd +
                     ": measured on the device 'thesis-akd', not on 'thesis-dc': calibrate this "
                     "device (gearshift calibrate all --device thesis-dc)");
  const CliResult missing =
      gearshift({"simulate", "--gearbox", "c635", "--calibration", at("missing.toml")});
  EXPECT_EQ(missing.status, 2);
  EXPECT_EQ(missing.err.rfind("gearshift: error: " + at("missing.toml"), 0), 0U) << missing.err;
}

TEST(CliCalibrate, TheCommandRefusesBadArgumentsBeforeAnythingMoves) {
  expect_refused(gearshift({"calibrate", "wobble"}),
                 "procedure: unknown procedure 'wobble': expected ripple, torque, gravity, "
                 "friction, bode or all");
  expect_refused(gearshift({"calibrate", "torque", "--mass", "20"}),
                 "--mass: expected a number in [0.005, 5] kg, got 20");
  expect_refused(gearshift({"calibrate", "torque", "--torque-limit", "0.9"}),
                 "--torque-limit: expected a number in [0.05, 0.5], got 0.9");
  const CliResult bus = gearshift({"calibrate", "all", "--device", "ethercat:veth0"});
  EXPECT_EQ(bus.status, 2);
  EXPECT_NE(bus.err.find("--yes: the device 'ethercat:veth0' is not simulated"), std::string::npos)
      << bus.err;
  // An output that exists is kept unless --force.
  written("kept.toml", "mine");
  const CliResult kept = gearshift({"calibrate", "torque", "-o", at("kept.toml")});
  EXPECT_EQ(kept.status, 2);
  EXPECT_EQ(testing_support::read_text(scratch() / "kept.toml"), "mine");
}

}  // namespace gearshift::app_calibrate

namespace gearshift::app_calibrate {

TEST(CliDeviceCompare, ComparesTheThesisSimulatorsAtTheKnobWithThePassiveWallOfEachRate) {
  const CliResult r = gearshift({"device", "compare", "thesis-dc", "thesis-akd", "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const json got = json::parse(r.out);
  ASSERT_EQ(got["devices"].size(), 2U);
  const json& dc = got["devices"][0];
  const json& akd = got["devices"][1];
  EXPECT_EQ(dc["device"], "thesis-dc");
  EXPECT_EQ(akd["device"], "thesis-akd");
  // The AKD rig pushes harder and resolves finer (thesis 4.1.2.1).
  EXPECT_GT(akd["engagement"]["peak_knob_force_n"].get<double>(),
            dc["engagement"]["peak_knob_force_n"].get<double>());
  EXPECT_LT(akd["engagement"]["resolution_um"].get<double>(),
            dc["engagement"]["resolution_um"].get<double>());
  // Every supported rate has its wall, the binding limit's: Colgate's 2 b / T
  // without a command delay (thesis-dc), b / ((1/2 + d) T) with one (the
  // AKD's cycle of delay).
  for (const json& wall : dc["largest_passive_wall"]) {
    const double rate = wall["rate_hz"];
    EXPECT_NEAR(wall["engagement_n_per_m"].get<double>(),
                2.0 * dc["engagement"]["damping_n_s_per_m"].get<double>() * rate, 1e-6 * rate);
  }
  for (const json& wall : akd["largest_passive_wall"]) {
    const double rate = wall["rate_hz"];
    EXPECT_NEAR(wall["engagement_n_per_m"].get<double>(),
                akd["engagement"]["damping_n_s_per_m"].get<double>() * rate / 1.5, 1e-6 * rate);
  }
  EXPECT_EQ(akd["largest_passive_wall"].size(), 5U);
  const CliResult table = gearshift({"device", "compare", "thesis-dc", "thesis-akd"});
  EXPECT_NE(table.out.find("passive wall at 250 Hz [N/m]         (rate not supported)"),
            std::string::npos)
      << table.out;
  const CliResult one = gearshift({"device", "compare", "thesis-dc"});
  EXPECT_EQ(one.status, 2);
  const CliResult unknown = gearshift({"device", "compare", "thesis-dc", "nothing"});
  EXPECT_EQ(unknown.status, 2);
  EXPECT_NE(unknown.err.find("unknown device preset 'nothing'"), std::string::npos) << unknown.err;
}

}  // namespace gearshift::app_calibrate

namespace gearshift::app_calibrate {

TEST(CliCalibrate, TheReportOfACalibrationPlotsEachProcedureWithItsFigures) {
  // Two procedures: the report has their figures and no others.
  ASSERT_EQ(gearshift({"calibrate", "torque", "-o", at("t.toml")}).status, 0);
  const CliResult both =
      gearshift({"calibrate", "friction", "--calibration", at("t.toml"), "-o", at("tf.toml")});
  ASSERT_EQ(both.status, 0) << both.err;
  const CliResult r = gearshift({"report", "--calibration", at("tf.toml"), "-o", at("report")});
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string html = testing_support::read_text(scratch() / "report" / "report.html");
  for (const char* figure : {"calibration-torque.png", "calibration-friction.png"}) {
    EXPECT_TRUE(fs::exists(scratch() / "report" / figure)) << figure;
    EXPECT_GT(fs::file_size(scratch() / "report" / figure), 10000U) << figure;
    EXPECT_NE(html.find(std::string("data-file=\"") + figure + "\""), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(scratch() / "report" / "calibration-bode.png"));
  const json data =
      json::parse(testing_support::read_text(scratch() / "report" / "report-data.json"));
  const double coefficient = data["calibration"]["torque"]["engagement"]["coefficient"]["value"];
  // The page's table shows the file's figure with its uncertainty.
  char cell[32];
  std::snprintf(cell, sizeof(cell), "%.4f &plusmn;", coefficient);
  EXPECT_NE(html.find(cell), std::string::npos) << cell;
  EXPECT_NE(html.find("Coulomb friction [N m]"), std::string::npos);
  // Neither a log nor a calibration: the one line.
  const CliResult none = gearshift({"report", "-o", at("nothing")});
  EXPECT_EQ(none.status, 2);
  EXPECT_EQ(
      none.err,
      "gearshift: error: log: expected a telemetry log (LOG.csv) or --calibration CAL.toml\n");
}

}  // namespace gearshift::app_calibrate
