// The report's data (src/gearshift/report/report_data.hpp) from a short simulated
// session on c635: the documented per-gear series, the pattern's walls, the
// time series, the metrics, the curve difference and the stability section.
#include "gearshift/report/report_data.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/gearbox_writer.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "gearshift/session/stability_experiments.hpp"
#include "gearshift/validation/replay.hpp"
#include "gearshift/validation/shift_quality.hpp"

namespace report_data_test {

namespace fs = std::filesystem;
using gearshift::report::ReportInputs;
using gearshift::report::ReportOptions;
using nlohmann::json;

// Rounding of the series in the JSON (report_data.cpp): 0.1 um, 0.1 mN.
constexpr double kPositionQuantumM = 0.5e-7;
constexpr double kForceQuantumN = 0.5e-4;

fs::path scratch(const std::string& name) {
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("gearshift_report_data_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

class ReportData : public ::testing::Test {
 protected:
  // One session per test process: neutral, 1st, neutral, 4th (the other
  // direction of the gate), neutral, on c635 with the demo's grip and method.
  static void SetUpTestSuite() {
    log_path_ = new std::string(scratch("session.csv").string());
    gearshift::session::SimulationOptions options;
    options.gearbox = "c635";
    options.grip = "firm";
    options.stability = "tdpa";
    options.maneuver = {"sequence:N,1,N,4,N"};
    options.log_path = *log_path_;
    const gearshift::session::SimulationResult result = gearshift::session::run_simulation(options);
    ASSERT_EQ(result.fault, "none");
    ASSERT_EQ(result.gears_reached, (std::vector<std::string>{"1", "4"}));
  }
  static void TearDownTestSuite() {
    delete log_path_;
    log_path_ = nullptr;
  }

  static ReportInputs inputs_with_profile() {
    ReportOptions options;
    options.log_path = *log_path_;
    options.profile = "c635";
    return gearshift::report::load_report_inputs(options);
  }

  static const json& gear(const json& section, const std::string& name) {
    for (const json& g : section.at("gears")) {
      if (g.at("gear") == name) {
        return g;
      }
    }
    throw std::runtime_error("no gear " + name);
  }

  static std::string* log_path_;
};

std::string* ReportData::log_path_ = nullptr;

TEST_F(ReportData, ListsEachEngagedGearWithOnePushAndOnePullStrokePerEngagement) {
  const json section = gearshift::report::gear_section(inputs_with_profile());
  ASSERT_TRUE(section.is_object());
  std::vector<std::string> names;
  for (const json& g : section.at("gears")) {
    names.push_back(g.at("gear").get<std::string>());
  }
  EXPECT_EQ(names, (std::vector<std::string>{"1", "4"}));
  EXPECT_EQ(section.at("gears_not_reached"), json::array({"2", "3", "5", "6", "R"}));
  const gearshift::gearbox::GearboxProfile profile = gearshift::io::load_gearbox_profile("c635");
  for (const std::string& name : names) {
    const json& g = gear(section, name);
    EXPECT_EQ(g.at("engagements").at("log"), 1);
    EXPECT_TRUE(g.at("engagements").at("recording").is_null());
    const json& strokes = g.at("series").at("log");
    ASSERT_EQ(strokes.size(), 2U) << name;
    EXPECT_EQ(strokes[0].at("stroke"), "push");
    EXPECT_EQ(strokes[1].at("stroke"), "pull");
    const json& push = strokes[0];
    const json& pull = strokes[1];
    ASSERT_EQ(push.at("s_m").size(), push.at("force_n").size());
    ASSERT_EQ(pull.at("s_m").size(), pull.at("force_n").size());
    // The push runs to the deepest point, beyond the engage threshold, and
    // the return starts there.
    const double deepest = push.at("s_m").back().get<double>();
    const double threshold = profile.find_gear(name)->engage_threshold_m;
    EXPECT_GT(deepest, threshold) << name;
    EXPECT_DOUBLE_EQ(pull.at("s_m").front().get<double>(), deepest);
    for (const json& s : push.at("s_m")) {
      EXPECT_LE(s.get<double>(), deepest);
    }
    EXPECT_LT(pull.at("s_m").back().get<double>(), 0.25 * threshold);
  }
}

TEST_F(ReportData, GearSeriesAreTheLoadCellForceAlongTheGearCoordinate) {
  const ReportInputs inputs = inputs_with_profile();
  const json section = gearshift::report::gear_section(inputs);
  // Gear 4 lies toward -engagement (direction -1): s = -engagement, F = -force.
  for (const auto& [name, direction] :
       std::vector<std::pair<std::string, double>>{{"1", +1.0}, {"4", -1.0}}) {
    const json& g = gear(section, name);
    EXPECT_EQ(g.at("direction").get<double>(), direction);
    int checked = 0;
    for (const json& stroke : g.at("series").at("log")) {
      for (std::size_t i = 0; i < stroke.at("s_m").size(); i += 7) {
        const double s = stroke.at("s_m")[i].get<double>();
        const double f = stroke.at("force_n")[i].get<double>();
        bool found = false;
        for (std::size_t k = 0; k < inputs.log.size() && !found; ++k) {
          found =
              std::abs(direction * inputs.log.engagement_m[k] - s) <= kPositionQuantumM &&
              std::abs(direction * inputs.log.sensor_force_engagement_n[k] - f) <= kForceQuantumN;
        }
        EXPECT_TRUE(found) << "gear " << name << ": (" << s << " m, " << f << " N)";
        ++checked;
      }
    }
    EXPECT_GT(checked, 10);
  }
}

TEST_F(ReportData, RenderedSeriesAreTheCommandedForceInTheOperatorsSignAlongTheGear) {
  const ReportInputs inputs = inputs_with_profile();
  const json section = gearshift::report::gear_section(inputs);
  for (const auto& [name, direction] :
       std::vector<std::pair<std::string, double>>{{"1", +1.0}, {"4", -1.0}}) {
    const json& g = gear(section, name);
    ASSERT_EQ(g.at("series").at("log_rendered").size(), g.at("series").at("log").size());
    int checked = 0;
    for (const json& stroke : g.at("series").at("log_rendered")) {
      for (std::size_t i = 0; i < stroke.at("s_m").size(); i += 7) {
        const double s = stroke.at("s_m")[i].get<double>();
        const double f = stroke.at("force_n")[i].get<double>();
        bool found = false;
        for (std::size_t k = 0; k < inputs.log.size() && !found; ++k) {
          found = std::abs(direction * inputs.log.engagement_m[k] - s) <= kPositionQuantumM &&
                  std::abs(-direction * inputs.log.commanded_force_engagement_n[k] - f) <=
                      kForceQuantumN;
        }
        EXPECT_TRUE(found) << "gear " << name << ": (" << s << " m, " << f << " N)";
        ++checked;
      }
    }
    EXPECT_GT(checked, 10);
  }
}

TEST_F(ReportData, MetricsAreTheShiftQualityOfTheLogAlongEachGear) {
  const ReportInputs inputs = inputs_with_profile();
  const json section = gearshift::report::gear_section(inputs);
  const gearshift::validation::ShiftQuality quality = gearshift::validation::compute_shift_quality(
      gearshift::report::to_recording(inputs.log), *inputs.profile);
  ASSERT_EQ(quality.gears.size(), 2U);
  for (const gearshift::validation::GearMetrics& m : quality.gears) {
    const json& g = gear(section, m.gear);
    EXPECT_EQ(g.at("metrics").at("log"), gearshift::validation::to_json(m));
    EXPECT_TRUE(g.at("metrics").at("recording").is_null());
    EXPECT_TRUE(g.at("rms_difference").is_null());
    // A full shift through the synchronizer: a sync peak and positive effort.
    ASSERT_TRUE(m.sync_peak_n.has_value()) << m.gear;
    EXPECT_GT(*m.sync_peak_n, 0.0);
    ASSERT_TRUE(m.effort_j.has_value());
    EXPECT_GT(*m.effort_j, 0.0);
  }
  EXPECT_GT(section.at("crossgate").at("log").at("samples").get<int>(), 0);
}

TEST_F(ReportData, ProfileCurvesLieOnTheProfilesPushAndPullBranches) {
  const ReportInputs inputs = inputs_with_profile();
  const json section = gearshift::report::gear_section(inputs);
  const gearshift::gearbox::GearProfile& gear1 = *inputs.profile->find_gear("1");
  const json& curves = gear(section, "1").at("profile_curves");
  for (const auto& [branch, curve] :
       std::vector<std::pair<std::string, const gearshift::gearbox::Curve*>>{
           {"push", &gear1.push}, {"pull", &gear1.pull}}) {
    const json& c = curves.at(branch);
    ASSERT_GT(c.at("s_m").size(), curve->x().size());
    for (std::size_t i = 0; i < c.at("s_m").size(); ++i) {
      const double s = c.at("s_m")[i].get<double>();
      EXPECT_NEAR(c.at("force_n")[i].get<double>(), (*curve)(s), 1e-3) << branch << " at " << s;
    }
    // Every knot is drawn (the kinks of a piecewise-linear curve).
    for (const double knot : curve->x()) {
      const bool drawn = std::any_of(c.at("s_m").begin(), c.at("s_m").end(), [&](const json& s) {
        return std::abs(s.get<double>() - knot) <= kPositionQuantumM;
      });
      EXPECT_TRUE(drawn) << branch << " knot " << knot;
    }
    EXPECT_GE(c.at("s_m").back().get<double>(), gear1.end_stop_m);
  }
}

TEST_F(ReportData, ALogComparedWithItsOwnRecordingDiffersByNothing) {
  ReportInputs inputs = inputs_with_profile();
  inputs.recording = gearshift::report::to_recording(inputs.log);
  const json section = gearshift::report::gear_section(inputs);
  for (const std::string name : {"1", "4"}) {
    const json& difference = gear(section, name).at("rms_difference");
    ASSERT_TRUE(difference.is_object()) << name;
    EXPECT_GT(difference.at("all").at("bins").get<int>(), 20);
    EXPECT_LT(difference.at("all").at("rms_n").get<double>(), 1e-9);
    EXPECT_EQ(gear(section, name).at("metrics").at("log"),
              gear(section, name).at("metrics").at("recording"));
  }
}

TEST_F(ReportData, AConstantForceOffsetInTheRecordingIsItsRmsDifference) {
  ReportInputs inputs = inputs_with_profile();
  gearshift::io::Recording recording = gearshift::report::to_recording(inputs.log);
  constexpr double kOffsetN = 2.0;
  for (double& f : recording.force_engagement_n) {
    f += kOffsetN;
  }
  inputs.recording = recording;
  const json section = gearshift::report::gear_section(inputs);
  for (const std::string name : {"1", "4"}) {
    const json& difference = gear(section, name).at("rms_difference");
    for (const char* stroke : {"push", "pull", "all"}) {
      EXPECT_NEAR(difference.at(stroke).at("rms_n").get<double>(), kOffsetN, 1e-9)
          << name << " " << stroke;
    }
  }
}

TEST(ReportCurveDifference, BinsThatOnlyOneCurveFillDoNotCount) {
  gearshift::report::CurveSamples a{{0.0001, 0.0002, 0.0101}, {1.0, 3.0, 50.0}};
  gearshift::report::CurveSamples b{{0.0003, 0.0201}, {4.0, -7.0}};
  const gearshift::report::CurveDifference d = gearshift::report::binned_rms_difference(a, b);
  // Only the first 0.5 mm bin holds both: mean 2 N against 4 N.
  EXPECT_EQ(d.bins, 1);
  EXPECT_DOUBLE_EQ(d.rms_n, 2.0);
  EXPECT_DOUBLE_EQ(d.peak_n, 4.0);
}

// A copy of `log` without its provenance lines: a log as other tools write it.
fs::path without_provenance(const std::string& log, const std::string& name) {
  const fs::path out_path = scratch(name);
  std::ifstream in(log);
  std::ofstream out(out_path);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind('#', 0) != 0) {
      out << line << "\n";
    }
  }
  return out_path;
}

TEST_F(ReportData, WithoutAProfileTheGearFiguresAreSkippedAndANoteSaysWhy) {
  ReportOptions options;
  options.log_path = without_provenance(*log_path_, "no-provenance.csv").string();
  options.stability.enabled = false;
  const ReportInputs inputs = gearshift::report::load_report_inputs(options);
  EXPECT_FALSE(inputs.profile.has_value());
  const json data = gearshift::report::build_report_data(inputs, options);
  EXPECT_TRUE(data.at("gears").is_null());
  EXPECT_TRUE(data.at("pattern").at("grid").is_null());
  const std::string notes = data.at("notes").dump();
  EXPECT_NE(notes.find("No gearbox profile"), std::string::npos) << notes;
  std::set<std::string> kinds;
  for (const json& f : data.at("figures")) {
    kinds.insert(f.at("kind").get<std::string>());
  }
  EXPECT_EQ(kinds, (std::set<std::string>{"pattern", "time"}));
}

TEST_F(ReportData, AGearboxMetadataLineOfTheLogSelectsTheProfile) {
  const fs::path with_meta = scratch("with-meta.csv");
  {
    std::ifstream in(*log_path_);
    std::ofstream out(with_meta);
    out << "# gearbox: C635\n" << in.rdbuf();
  }
  ReportOptions options;
  options.log_path = with_meta.string();
  const ReportInputs inputs = gearshift::report::load_report_inputs(options);
  ASSERT_TRUE(inputs.profile.has_value());
  EXPECT_EQ(inputs.profile->name, gearshift::io::load_gearbox_profile("c635").name);
  EXPECT_EQ(inputs.profile_source, "metadata of " + with_meta.string());
}

TEST_F(ReportData, AGearboxMetadataLineThatDoesNotLoadBecomesANote) {
  const fs::path with_meta = scratch("bad-meta.csv");
  {
    std::ifstream in(*log_path_);
    std::ofstream out(with_meta);
    out << "# gearbox: no-such-box\n" << in.rdbuf();
  }
  ReportOptions options;
  options.log_path = with_meta.string();
  const ReportInputs inputs = gearshift::report::load_report_inputs(options);
  EXPECT_FALSE(inputs.profile.has_value());
  ASSERT_FALSE(inputs.notes.empty());
  EXPECT_NE(inputs.notes.front().find("no-such-box"), std::string::npos) << inputs.notes.front();
}

TEST(ReportProvenance, ALogOfAnotherDeviceAndGearboxGivesAReportNamingBoth) {
  const fs::path log = scratch("thesis-dc-c635.csv");
  gearshift::session::SimulationOptions session;
  session.device = "thesis-dc";
  session.gearbox = "c635";
  session.maneuver = {"hold:0.2"};
  session.command_line = "gearshift simulate --device thesis-dc --gearbox c635";
  session.log_path = log.string();
  ASSERT_EQ(gearshift::session::run_simulation(session).fault, "none");

  ReportOptions options;
  options.log_path = log.string();
  options.stability.enabled = false;
  const ReportInputs inputs = gearshift::report::load_report_inputs(options);
  EXPECT_EQ(inputs.device, "thesis-dc");
  ASSERT_TRUE(inputs.profile.has_value());
  EXPECT_EQ(inputs.profile->name, gearshift::io::load_gearbox_profile("c635").name);
  EXPECT_EQ(inputs.profile_source, "metadata of " + log.string());
  const json data = gearshift::report::build_report_data(inputs, options);
  EXPECT_EQ(data.at("inputs").at("device").at("name"), "thesis-dc");
  EXPECT_EQ(data.at("inputs").at("profile").at("name"), inputs.profile->name);
  const json& metadata = data.at("inputs").at("log").at("metadata");
  EXPECT_EQ(metadata.at("command"), session.command_line);
  EXPECT_EQ(metadata.at("gearbox_fingerprint"),
            gearshift::io::gearbox_profile_fingerprint(*inputs.profile));
  EXPECT_EQ(metadata.at("engagement_method"), "tdpa");
  EXPECT_EQ(metadata.at("seed"), "1");
  EXPECT_EQ(data.at("notes").dump().find("fingerprint"), std::string::npos) << data.at("notes");
}

TEST_F(ReportData, AProfileOtherThanTheOneTheLogRenderedIsSaidInANote) {
  ReportOptions options;
  options.log_path = *log_path_;
  options.profile = "c514";
  const ReportInputs inputs = gearshift::report::load_report_inputs(options);
  const std::string notes = json(inputs.notes).dump();
  EXPECT_NE(notes.find("rendered with a gearbox of fingerprint"), std::string::npos) << notes;
  EXPECT_NE(notes.find("'c635'"), std::string::npos) << notes;
}

TEST_F(ReportData, AnUnknownProfileOptionIsAnInputError) {
  ReportOptions options;
  options.log_path = *log_path_;
  options.profile = "no-such-box";
  EXPECT_THROW((void)gearshift::report::load_report_inputs(options), gearshift::InputError);
}

TEST_F(ReportData, GatesOpenTheLaneWallAndRunToTheEndStop) {
  const ReportInputs inputs = inputs_with_profile();
  const json pattern = gearshift::report::pattern_section(inputs);
  const json& grid = pattern.at("grid");
  ASSERT_TRUE(grid.is_object());
  const gearshift::gearbox::GearboxProfile& profile = *inputs.profile;
  const double lane = profile.grid.neutral_lane_half_width_m;
  const double half_width = profile.grid.gate_half_width_m;
  std::vector<json> gates;
  std::vector<json> lane_walls;
  for (const json& wall : grid.at("walls")) {
    (wall.at("kind") == "gate" ? gates : lane_walls).push_back(wall);
  }
  ASSERT_EQ(gates.size(), profile.gears.size());
  for (std::size_t g = 0; g < profile.gears.size(); ++g) {
    const auto& gear = profile.gears[g];
    const double x = profile.planes[gear.plane].selection_m;
    double deepest = 0.0;
    for (std::size_t i = 0; i < gates[g].at("x_m").size(); ++i) {
      EXPECT_LE(std::abs(gates[g].at("x_m")[i].get<double>() - x), half_width + 1e-7);
      deepest = std::max(deepest, gear.direction * gates[g].at("y_m")[i].get<double>());
    }
    EXPECT_NEAR(deepest, gear.end_stop_m, 1e-7) << gear.name;
    // No lane wall on the gear's side crosses its gate's opening.
    for (const json& wall : lane_walls) {
      if (wall.at("kind") != "lane" || wall.at("y_m")[0].get<double>() * gear.direction < 0.0) {
        continue;
      }
      EXPECT_NEAR(std::abs(wall.at("y_m")[0].get<double>()), lane, 1e-7);
      const double from = wall.at("x_m")[0].get<double>();
      const double to = wall.at("x_m")[1].get<double>();
      EXPECT_TRUE(to <= x - half_width + 1e-7 || from >= x + half_width - 1e-7)
          << "lane wall [" << from << ", " << to << "] crosses the gate of " << gear.name;
    }
  }
  EXPECT_EQ(pattern.at("paths").at("log").at("samples"), inputs.log.size());
}

TEST_F(ReportData, TheSoftStartShowsAsARampFromTheFirstSample) {
  const ReportInputs inputs = inputs_with_profile();
  const json time = gearshift::report::time_section(inputs);
  const json& log = time.at("log");
  ASSERT_FALSE(log.at("ramp_intervals").empty());
  EXPECT_DOUBLE_EQ(log.at("ramp_intervals")[0][0].get<double>(), inputs.log.time_s.front());
  EXPECT_TRUE(log.at("faults").empty());
  EXPECT_EQ(log.at("points"), inputs.log.size());  // short: nothing decimated
  EXPECT_EQ(log.at("time_s").size(), inputs.log.size());
}

TEST(ReportTimeSection, DecimatingALongLogKeepsEveryPeak) {
  ReportInputs inputs;
  constexpr std::size_t kRows = 200000;
  gearshift::report::TelemetryLog& log = inputs.log;
  for (std::size_t k = 0; k < kRows; ++k) {
    log.time_s.push_back(1e-3 * static_cast<double>(k));
    log.selection_m.push_back(0.0);
    log.engagement_m.push_back(1e-3 * std::sin(1e-3 * static_cast<double>(k)));
    log.commanded_force_selection_n.push_back(0.0);
    log.commanded_force_engagement_n.push_back(k == 123457 ? 90.0 : 1.0);
    log.sensor_force_selection_n.push_back(k == 7 ? -40.0 : 0.0);
    log.sensor_force_engagement_n.push_back(0.0);
    log.ramp_scale.push_back(1.0);
    log.fault.push_back(k >= 150000 ? 10 : 0);
    log.flags.push_back(1);
    log.line_of_row.push_back(k + 2);
  }
  const json time = gearshift::report::time_section(inputs);
  const json& out = time.at("log");
  EXPECT_LE(out.at("points").get<std::size_t>(), 20000U + 200U);
  EXPECT_EQ(out.at("time_s").size(), out.at("points").get<std::size_t>());
  const auto extreme = [](const json& values, double sign) {
    double m = -1e300;
    for (const json& v : values) {
      m = std::max(m, sign * v.get<double>());
    }
    return sign * m;
  };
  EXPECT_DOUBLE_EQ(extreme(out.at("commanded_force_engagement_n"), +1.0), 90.0);
  EXPECT_DOUBLE_EQ(extreme(out.at("operator_force_selection_n"), -1.0), -40.0);
  // Both ends of the log are kept.
  EXPECT_DOUBLE_EQ(out.at("time_s").front().get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(out.at("time_s").back().get<double>(), 1e-3 * (kRows - 1));
  ASSERT_EQ(out.at("faults").size(), 1U);
  EXPECT_EQ(out.at("faults")[0].at("cause"), "velocity_limit");
  EXPECT_DOUBLE_EQ(out.at("faults")[0].at("time_s").get<double>(), 150.0);
  EXPECT_EQ(out.at("faults")[0].at("line"), 150002);
}

TEST(ReportZwidth, DampingsRunQuadraticallyFromZeroToTheMaximum) {
  gearshift::report::StabilityGrid grid;
  grid.zwidth_dampings = 5;
  grid.max_damping_factor = 4.0;
  const std::vector<double> b = gearshift::report::zwidth_dampings(0.5, grid);
  ASSERT_EQ(b.size(), 5U);
  EXPECT_EQ(b.front(), 0.0);
  EXPECT_DOUBLE_EQ(b.back(), 2.0);
  EXPECT_DOUBLE_EQ(b[1] / b[4], 1.0 / 16.0);
  EXPECT_TRUE(std::is_sorted(b.begin(), b.end()));
  grid.zwidth_dampings = 1;
  EXPECT_EQ(gearshift::report::zwidth_dampings(0.5, grid), std::vector<double>{0.0});
}

TEST_F(ReportData, TheFullDataListsOneForceFigurePerGearAndTheStabilityRuns) {
  ReportOptions options;
  options.log_path = *log_path_;
  options.profile = "c635";
  options.stability.zwidth_dampings = 1;
  options.stability.zwidth_methods = {"none"};
  const ReportInputs inputs = gearshift::report::load_report_inputs(options);
  const json data = gearshift::report::build_report_data(inputs, options);
  std::multiset<std::string> kinds;
  std::set<std::string> files;
  for (const json& f : data.at("figures")) {
    kinds.insert(f.at("kind").get<std::string>());
    files.insert(f.at("file").get<std::string>());
  }
  EXPECT_EQ(kinds.count("gear-force"), 2U);
  EXPECT_EQ(kinds.count("pattern"), 1U);
  EXPECT_EQ(kinds.count("time"), 1U);
  EXPECT_EQ(kinds.count("zwidth"), 1U);
  EXPECT_EQ(files.size(), data.at("figures").size());  // no two figures share a file
  EXPECT_EQ(data.at("report").at("format"), "gearshift-report");
  EXPECT_EQ(data.at("inputs").at("log").at("samples"), inputs.log.size());
  EXPECT_NEAR(data.at("inputs").at("log").at("rate_hz").get<double>(), 1000.0, 1e-6);

  const json& stability = data.at("stability");
  const double colgate = gearshift::session::colgate_stiffness_n_per_m("thesis-akd", 1000.0);
  EXPECT_DOUBLE_EQ(stability.at("colgate_stiffness_n_per_m").get<double>(), colgate);
  const json& rows = stability.at("comparison").at("rows");
  ASSERT_EQ(rows.size(), 5U);
  EXPECT_EQ(rows[0].at("label"), "virtual coupling");
  for (const json& row : rows) {
    EXPECT_DOUBLE_EQ(row.at("stiffness_n_per_m").get<double>(), 5.0 * colgate);
    EXPECT_EQ(row.at("grip"), "fingertip");
  }
  const json& zwidth = stability.at("zwidth");
  ASSERT_EQ(zwidth.at("methods").size(), 1U);
  const json& point = zwidth.at("methods")[0].at("points")[0];
  EXPECT_EQ(point.at("damping_n_s_per_m").get<double>(), 0.0);
  EXPECT_GE(point.at("max_stable_stiffness_n_per_m").get<double>(), 100.0);
  EXPECT_GT(zwidth.at("runs").get<int>(), 1);
  EXPECT_DOUBLE_EQ(zwidth.at("colgate_line")[0].at("stiffness_n_per_m").get<double>(), colgate);
  // The port-energy boundary reproduces Colgate's 2b/T at B = 0 (docs/stability.md:
  // 0.99945 of it).
  for (const json& criterion : zwidth.at("port_energy")) {
    EXPECT_NEAR(criterion.at("points")[0].at("max_stiffness_n_per_m").get<double>() / colgate, 1.0,
                0.01)
        << criterion.at("criterion");
  }
}

}  // namespace report_data_test
