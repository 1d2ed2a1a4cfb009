// Writing a report directory (docs/report.md): report-data.json from the C++
// side, then the embedded plotting script (report_scripts(), written to a
// temporary directory) run by Debian's python3 with matplotlib draws the
// PNGs and report.html. Nothing is half-written: everything goes into a fresh
// sibling DIR.partial-XXXXXX and moves into DIR only when complete. DIR may
// be absent or empty; a DIR that holds anything needs `force`, and then only
// the report's own files in it are replaced (report_file_patterns()):
// nothing else there, subfolders included, is touched.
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

// The files a report writes in its directory, as io::CommandFiles patterns:
// report.html, report-data.json and the figures (*.png).
std::vector<std::string> report_file_patterns();

struct WrittenReport {
  std::string dir;
  std::string html_path;
  std::vector<std::string> files;  // names inside dir, sorted
  double script_s{0.0};            // time the plotting script took
};

// Writes `data` and runs the script into DIR.partial-XXXXXX, checks that
// report.html and every PNG of data["figures"] exist and are not empty, and
// moves them into `dir`: the temporary directory is renamed to `dir` when
// `dir` is absent, else the files move in one by one (report.html last),
// each replacing the file of that name. On any failure before that the
// temporary directory is removed and `dir` is left as it was. Throws
// InputError for the output directory (io::CommandFiles' rules with
// `force`), ToolError for python / matplotlib / the script. `stop` (may be
// null) is polled while the script runs; a stop kills it and throws
// gearshift::Stopped.
WrittenReport write_report(const nlohmann::json& data, const std::string& dir,
                           const std::string& python, bool force,
                           const std::atomic<bool>* stop = nullptr);

}  // namespace gearshift::report
