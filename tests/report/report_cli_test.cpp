// `gearshift report` end to end (docs/report.md): the binary writes
// report.html and a non-empty PNG per figure, writes into a directory that
// holds anything only with --force and then replaces only its own files, and
// fails with one line and nothing written on a bad log (exit 2), a missing
// python / matplotlib (exit 1) or Ctrl-C (exit 130).
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include "cli_process.hpp"
#include "gearshift/io/recording.hpp"
#include "gearshift/report/telemetry_log.hpp"

namespace report_cli_test {

namespace fs = std::filesystem;

using CliRun = gearshift::testing_support::CliResult;

std::string read_file(const fs::path& path) { return gearshift::testing_support::read_text(path); }

// How many '#' lines a CSV starts with (a log's provenance, a recording's metadata).
std::size_t leading_comment_lines(const std::string& text) {
  std::size_t lines = 0;
  for (std::size_t at = 0; at < text.size() && text[at] == '#'; at = text.find('\n', at) + 1) {
    ++lines;
    if (text.find('\n', at) == std::string::npos) {
      break;
    }
  }
  return lines;
}

std::size_t count_lines(const std::string& text) {
  return static_cast<std::size_t>(gearshift::testing_support::count_lines(text));
}

fs::path test_dir() {
  const fs::path dir = fs::path(::testing::TempDir()) /
                       ("gearshift_report_cli_" + std::to_string(::getpid()) + "_" +
                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Runs the CLI with `env` set on top of this process's environment.
CliRun run_cli(const std::vector<std::string>& args,
               const std::vector<std::pair<std::string, std::string>>& env = {}) {
  gearshift::testing_support::CliOptions options;
  options.environment = env;
  return gearshift::testing_support::run_process(
      GEARSHIFT_CLI_PATH, args,
      fs::path(::testing::TempDir()) / ("gearshift_report_cli_io_" + std::to_string(::getpid())),
      options);
}

// A short session on c635 through the CLI: 1st and back, the plan on its own
// clock (the paced default hand goes 7.7 mm into gear 2's gate on its way
// back, a figure of its own in the report).
fs::path simulated_log(const fs::path& dir) {
  const fs::path log = dir / "session.csv";
  const CliRun run = run_cli({"simulate", "--gearbox", "c635", "--grip", "firm", "--method", "tdpa",
                              "--maneuver", "sequence:N,1,N", "--no-wait-for-knob", "--fault-dump",
                              "none", "--log", log.string()});
  EXPECT_EQ(run.status, 0) << run.err;
  return log;
}

// No temporary directory of the report is left beside it.
void expect_no_partial_beside(const fs::path& report) {
  for (const fs::directory_entry& entry : fs::directory_iterator(report.parent_path())) {
    const std::string name = entry.path().filename().string();
    EXPECT_EQ(name.find(report.filename().string() + ".partial"), std::string::npos) << name;
  }
}

// Nothing of the report may exist: neither the directory nor a partial one.
void expect_nothing_written(const fs::path& report) {
  EXPECT_FALSE(fs::exists(report));
  expect_no_partial_beside(report);
}

// The small stability grid of these tests (the default is for the demo).
const std::vector<std::string> kQuickStability = {"--zwidth-dampings", "2", "--zwidth-methods",
                                                  "none"};

TEST(ReportCli, WritesAnHtmlPageWithEveryFigureEmbeddedAndAPngOfEach) {
  const fs::path dir = test_dir();
  const fs::path log = simulated_log(dir);
  // The log itself, as a recording, stands in for one (its overlay, the
  // recording's time figure and the side-by-side metrics appear).
  const fs::path recording = dir / "recording.csv";
  gearshift::io::write_recording(
      recording.string(),
      gearshift::report::to_recording(gearshift::report::read_telemetry_log(log.string())));
  const fs::path report = dir / "report";
  std::vector<std::string> args = {"report",    log.string(), "--recording", recording.string(),
                                   "--profile", "c635",       "-o",          report.string()};
  args.insert(args.end(), kQuickStability.begin(), kQuickStability.end());
  const CliRun run = run_cli(args);
  ASSERT_EQ(run.status, 0) << run.err;
  EXPECT_NE(run.out.find((report / "report.html").string()), std::string::npos) << run.out;

  const nlohmann::json data = nlohmann::json::parse(read_file(report / "report-data.json"));
  const std::string html = read_file(report / "report.html");
  ASSERT_FALSE(html.empty());
  std::size_t pngs = 0;
  for (const nlohmann::json& figure : data.at("figures")) {
    const std::string file = figure.at("file").get<std::string>();
    const std::string png = read_file(report / file);
    ASSERT_GT(png.size(), 1000U) << file;
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << file;
    EXPECT_NE(html.find("data-file=\"" + file + "\""), std::string::npos) << file;
    ++pngs;
  }
  // Gear 1, the pattern, the log's and the recording's time figures, the Z-width.
  EXPECT_EQ(pngs, 5U);
  std::size_t embedded = 0;
  for (std::size_t at = html.find("src=\"data:image/png;base64,"); at != std::string::npos;
       at = html.find("src=\"data:image/png;base64,", at + 1)) {
    ++embedded;
  }
  EXPECT_EQ(embedded, pngs);
  // Self-contained: nothing to fetch, no scripts.
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  EXPECT_EQ(html.find("href=\"http"), std::string::npos);
  EXPECT_EQ(html.find("@import"), std::string::npos);
  EXPECT_NE(html.find("id=\"stability-comparison\""), std::string::npos);
  EXPECT_NE(html.find("id=\"rms-difference\""), std::string::npos);
  // Each row shows the spec it ran; an adaptive method identified at g0 = 0
  // (plain coupling, row for row) is explained under the table, and only then.
  bool adaptive_without_damping = false;
  for (const nlohmann::json& row : data.at("stability").at("comparison").at("rows")) {
    const std::string spec = row.at("spec").get<std::string>();
    EXPECT_NE(html.find("<code>" + spec + "</code>"), std::string::npos) << spec;
    adaptive_without_damping = adaptive_without_damping || spec == "adaptive:g0=0";
  }
  EXPECT_EQ(html.find("id=\"adaptive-note\"") != std::string::npos, adaptive_without_damping);
  EXPECT_NE(html.find("data-gear=\"1\""), std::string::npos);
  expect_no_partial_beside(report);  // the partial directory is gone
}

// A directory that holds anything is written only with --force, and then
// only the report's own files in it are replaced: nothing else there (a
// subfolder included) is removed or changed.
TEST(ReportCli, ADirectoryThatHoldsAnythingNeedsForceAndKeepsEverythingButTheReportsFiles) {
  const fs::path dir = test_dir();
  const fs::path log = simulated_log(dir);
  const fs::path papers = dir / "papers";
  fs::create_directories(papers / "figures");
  std::ofstream(papers / "draft.tex") << "keep me";
  std::ofstream(papers / "figures" / "plot.pdf") << "keep me too";
  std::ofstream(papers / "report.html") << "an earlier page";
  const std::vector<std::string> args = {"report",         log.string(), "--profile",    "c635",
                                         "--no-stability", "-o",         papers.string()};
  const CliRun refused = run_cli(args);
  EXPECT_EQ(refused.status, 2);
  EXPECT_EQ(count_lines(refused.err), 1U) << refused.err;
  EXPECT_NE(refused.err.find("-o: '" + papers.string() + "' exists and is not empty: pass --force"),
            std::string::npos)
      << refused.err;
  EXPECT_EQ(read_file(papers / "report.html"), "an earlier page");

  std::vector<std::string> forced = args;
  forced.push_back("--force");
  const CliRun written = run_cli(forced);
  ASSERT_EQ(written.status, 0) << written.err;
  EXPECT_EQ(read_file(papers / "draft.tex"), "keep me");
  EXPECT_EQ(read_file(papers / "figures" / "plot.pdf"), "keep me too");
  EXPECT_NE(read_file(papers / "report.html").find("<html"), std::string::npos);
  EXPECT_TRUE(fs::exists(papers / "force-gear-1.png"));
  expect_no_partial_beside(papers);
}

// The log lies in the report's directory under a name the report writes:
// refused even with --force, the log unchanged.
TEST(ReportCli, AnInputNamedLikeOneOfTheReportsFilesInItsDirectoryIsRefusedEvenWithForce) {
  const fs::path dir = test_dir();
  const fs::path log = simulated_log(dir);
  const fs::path report = dir / "report";
  fs::create_directories(report);
  fs::copy_file(log, report / "report-data.json");
  const std::string before = read_file(report / "report-data.json");
  const CliRun run = run_cli({"report", (report / "report-data.json").string(), "--no-stability",
                              "-o", report.string(), "--force"});
  EXPECT_EQ(run.status, 2);
  EXPECT_NE(run.err.find("is an input of this command"), std::string::npos) << run.err;
  EXPECT_EQ(read_file(report / "report-data.json"), before);
}

// Ctrl-C while the report is made (its stability experiments) leaves the
// earlier report as it was and no partial directory.
TEST(ReportCli, SigintLeavesTheEarlierReportAndNoPartialDirectory) {
  const fs::path dir = test_dir();
  const fs::path log = simulated_log(dir);
  const fs::path report = dir / "report";
  fs::create_directories(report);
  std::ofstream(report / "report.html") << "the earlier report";
  gearshift::testing_support::CliOptions options;
  options.signal_after_s = 1.0;  // the default experiments take about 10 s
  options.signal_number = SIGINT;
  options.timeout_s = 120.0;
  const CliRun run = gearshift::testing_support::run_process(
      GEARSHIFT_CLI_PATH, {"report", log.string(), "-o", report.string(), "--force"},
      fs::path(::testing::TempDir()) / ("gearshift_report_cli_io_" + std::to_string(::getpid())),
      options);
  EXPECT_EQ(run.status, 130) << run.err;
  EXPECT_NE(run.err.find("gearshift: stopped by SIGINT: nothing written"), std::string::npos)
      << run.err;
  EXPECT_EQ(read_file(report / "report.html"), "the earlier report");
  EXPECT_EQ(std::distance(fs::directory_iterator(report), fs::directory_iterator()), 1);
  expect_no_partial_beside(report);
}

TEST(ReportCli, ABadLogExitsTwoWithOneLineNamingTheFileAndLineAndWritesNothing) {
  const fs::path dir = test_dir();
  const fs::path log = simulated_log(dir);
  std::string text = read_file(log);
  // The second data row, after the provenance lines and the header: its time becomes text.
  const std::size_t comments = leading_comment_lines(text);
  std::size_t second_row = 0;
  for (std::size_t line = 0; line < comments + 2; ++line) {
    second_row = text.find('\n', second_row) + 1;
  }
  const std::size_t time_field = text.find(',', second_row) + 1;
  text.replace(time_field, text.find(',', time_field) - time_field, "soon");
  const fs::path bad = dir / "bad.csv";
  std::ofstream(bad) << text;
  const fs::path report = dir / "report";
  const CliRun run = run_cli({"report", bad.string(), "-o", report.string()});
  EXPECT_EQ(run.status, 2);
  EXPECT_EQ(count_lines(run.err), 1U) << run.err;
  EXPECT_NE(run.err.find(bad.string() + ":" + std::to_string(comments + 3) + ":"),
            std::string::npos)
      << run.err;
  EXPECT_NE(run.err.find("time_s"), std::string::npos) << run.err;
  expect_nothing_written(report);
}

TEST(ReportCli, ARecordingGivenAsTheLogExitsTwoOnItsHeader) {
  const fs::path dir = test_dir();
  const fs::path log = simulated_log(dir);
  gearshift::io::Recording recording =
      gearshift::report::to_recording(gearshift::report::read_telemetry_log(log.string()));
  recording.add_meta("gearbox", "c635");
  const fs::path recording_path = dir / "recording.csv";
  gearshift::io::write_recording(recording_path.string(), recording);
  const fs::path report = dir / "report";
  const CliRun run = run_cli({"report", recording_path.string(), "-o", report.string()});
  EXPECT_EQ(run.status, 2);
  EXPECT_EQ(count_lines(run.err), 1U) << run.err;
  // The header's line: after the metadata lines (the log's provenance and "gearbox").
  const std::string header_line =
      std::to_string(leading_comment_lines(read_file(recording_path)) + 1);
  EXPECT_NE(run.err.find(recording_path.string() + ":" + header_line + ":"), std::string::npos)
      << run.err;
  EXPECT_NE(run.err.find("header"), std::string::npos) << run.err;
  expect_nothing_written(report);
}

TEST(ReportCli, AMissingPythonExitsOneWithOneLineAndWritesNothing) {
  const fs::path dir = test_dir();
  const fs::path log = simulated_log(dir);
  const fs::path report = dir / "report";
  const CliRun run = run_cli({"report", log.string(), "--no-stability", "-o", report.string()},
                             {{"GEARSHIFT_PYTHON", "/nonexistent"}});
  EXPECT_EQ(run.status, 1);
  EXPECT_EQ(count_lines(run.err), 1U) << run.err;
  EXPECT_NE(run.err.find("/nonexistent"), std::string::npos) << run.err;
  expect_nothing_written(report);
}

TEST(ReportCli, AMissingMatplotlibExitsOneWithOneLineAndWritesNothing) {
  const fs::path dir = test_dir();
  const fs::path log = simulated_log(dir);
  // A matplotlib package first on the path that fails to import, as a
  // python3 without it would.
  fs::create_directories(dir / "hide" / "matplotlib");
  std::ofstream(dir / "hide" / "matplotlib" / "__init__.py")
      << "raise ImportError(\"No module named 'matplotlib'\")\n";
  const fs::path report = dir / "report";
  const CliRun run = run_cli(
      {"report", log.string(), "--profile", "c635", "--no-stability", "-o", report.string()},
      {{"PYTHONPATH", (dir / "hide").string()}});
  EXPECT_EQ(run.status, 1);
  EXPECT_EQ(count_lines(run.err), 1U) << run.err;
  EXPECT_NE(run.err.find("matplotlib"), std::string::npos) << run.err;
  expect_nothing_written(report);
}

}  // namespace report_cli_test
