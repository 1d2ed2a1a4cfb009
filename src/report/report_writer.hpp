// Writing a report directory (docs/report.md): report-data.json from the C++
// side, then the embedded plotting script (report_scripts(), written to a
// temporary directory) run by Debian's python3 with matplotlib draws the
// PNGs and report.html. Nothing is half-written: everything goes into the
// sibling DIR.partial-PID, which replaces DIR only when complete, and only if
// DIR is absent or is an earlier gearshift report (holds report-data.json).
#pragma once

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace gearshift::report {

// A tool the report needs (python3, matplotlib) is missing or failed: not
// the user's input, so the CLI exits 1 rather than 2. One line.
class ToolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr const char* kDefaultPython = "/usr/bin/python3";
inline constexpr const char* kPythonEnvironmentVariable = "GEARSHIFT_PYTHON";
inline constexpr const char* kDataFileName = "report-data.json";
inline constexpr const char* kHtmlFileName = "report.html";

// $GEARSHIFT_PYTHON if set and not empty, else /usr/bin/python3 (the `python3`
// on PATH may lack matplotlib).
std::string python_interpreter();

// ToolError unless `python` is an executable file.
void check_python(const std::string& python);

// InputError("-o", ...) unless `dir` is absent or an earlier report
// (a directory holding report-data.json).
void check_output_dir(const std::string& dir);

struct WrittenReport {
  std::string dir;
  std::string html_path;
  std::vector<std::string> files;  // names inside dir, sorted
  double script_s{0.0};            // time the plotting script took
};

// Writes `data` and runs the script into DIR.partial-PID, checks that
// report.html and every PNG of data["figures"] exist and are not empty, and
// renames it to `dir` (replacing an earlier report). On any failure the
// partial directory is removed and `dir` is left as it was. Throws
// InputError for the output directory, ToolError for python / matplotlib /
// the script. `stop` (may be null) is polled while the script runs; a stop
// kills it and throws Interrupted.
class Interrupted : public std::runtime_error {
 public:
  Interrupted() : std::runtime_error("interrupted") {}
};
WrittenReport write_report(const nlohmann::json& data, const std::string& dir,
                           const std::string& python, const std::atomic<bool>* stop = nullptr);

}  // namespace gearshift::report
