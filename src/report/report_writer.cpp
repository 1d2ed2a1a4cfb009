#include "report/report_writer.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>
#include <thread>

#include <fcntl.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/input_error.hpp"
#include "report/report_scripts.hpp"

namespace gearshift::report {
namespace {

namespace fs = std::filesystem;

constexpr const char* kMainScript = "report.py";
// The script's exit status when matplotlib (or numpy) cannot be imported.
constexpr int kMissingModuleStatus = 3;
constexpr std::chrono::milliseconds kPollInterval{20};

// Removes a directory tree when it goes out of scope, unless released.
class RemoveOnExit {
 public:
  explicit RemoveOnExit(fs::path path) : path_(std::move(path)) {}
  RemoveOnExit(const RemoveOnExit&) = delete;
  RemoveOnExit& operator=(const RemoveOnExit&) = delete;
  ~RemoveOnExit() {
    if (!path_.empty()) {
      std::error_code ignored;
      fs::remove_all(path_, ignored);
    }
  }
  void release() { path_.clear(); }

 private:
  fs::path path_;
};

// `dir` without a trailing separator, so that siblings can be named after it.
fs::path normalized(const std::string& dir) {
  fs::path path(dir);
  if (!path.has_filename()) {
    path = path.parent_path();
  }
  return path;
}

std::string last_line(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  std::string last;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") != std::string::npos) {
      last = line;
    }
  }
  return last;
}

std::string read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void write_all(const fs::path& path, std::string_view text) {
  std::ofstream out(path, std::ios::binary);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) {
    throw InputError(path.string(), "cannot write the file");
  }
}

fs::path make_temp_dir() {
  std::string pattern = (fs::temp_directory_path() / "gearshift-report-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    throw ToolError(fmt::format("cannot create a temporary directory for the report script: {}",
                                std::strerror(errno)));
  }
  return fs::path(pattern);
}

// Runs argv with stdout and stderr into `log`, returns the wait status.
int run_script(const std::vector<std::string>& argv, const fs::path& log,
               const std::atomic<bool>* stop) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  // The process's environment (environ, <unistd.h>), passed on to the script.
  std::vector<std::string> environment;
  for (char** entry = environ; entry != nullptr && *entry != nullptr; ++entry) {
    if (std::strncmp(*entry, "MPLBACKEND=", 11) != 0 &&
        std::strncmp(*entry, "PYTHONDONTWRITEBYTECODE=", 24) != 0) {
      environment.emplace_back(*entry);
    }
  }
  environment.emplace_back("MPLBACKEND=Agg");             // no display: draw into files only
  environment.emplace_back("PYTHONDONTWRITEBYTECODE=1");  // the scripts' copy is temporary
  std::vector<char*> argv_pointers;
  argv_pointers.reserve(argv.size() + 1);
  for (const std::string& arg : argv) {
    argv_pointers.push_back(const_cast<char*>(arg.c_str()));
  }
  argv_pointers.push_back(nullptr);
  std::vector<char*> env_pointers;
  env_pointers.reserve(environment.size() + 1);
  for (const std::string& entry : environment) {
    env_pointers.push_back(const_cast<char*>(entry.c_str()));
  }
  env_pointers.push_back(nullptr);
  pid_t pid = 0;
  const int spawn_error = posix_spawn(&pid, argv[0].c_str(), &actions, nullptr,
                                      argv_pointers.data(), env_pointers.data());
  posix_spawn_file_actions_destroy(&actions);
  if (spawn_error != 0) {
    throw ToolError(fmt::format("python: cannot run {}: {}", argv[0], std::strerror(spawn_error)));
  }
  int status = 0;
  while (true) {
    const pid_t done = waitpid(pid, &status, WNOHANG);
    if (done == pid) {
      return status;
    }
    if (done < 0 && errno != EINTR) {
      throw ToolError(
          fmt::format("python: waiting for {} failed: {}", argv[0], std::strerror(errno)));
    }
    if (stop != nullptr && stop->load()) {
      kill(pid, SIGTERM);
      while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      throw Interrupted();
    }
    std::this_thread::sleep_for(kPollInterval);
  }
}

bool is_empty_directory(const fs::path& path) {
  std::error_code error;
  return fs::is_directory(path, error) && fs::is_empty(path, error) && !error;
}

}  // namespace

std::string python_interpreter() {
  const char* value = std::getenv(kPythonEnvironmentVariable);
  return value != nullptr && *value != '\0' ? std::string(value) : std::string(kDefaultPython);
}

void check_python(const std::string& python) {
  struct stat info {};
  if (stat(python.c_str(), &info) != 0 || !S_ISREG(info.st_mode) ||
      access(python.c_str(), X_OK) != 0) {
    throw ToolError(
        fmt::format("python: {} is not an executable file; the report's figures need python3 with "
                    "matplotlib (Debian: apt install python3-matplotlib), or set {} to one",
                    python, kPythonEnvironmentVariable));
  }
}

void check_output_dir(const std::string& dir) {
  if (dir.empty()) {
    throw InputError("-o", "expected an output directory, e.g. -o out/report");
  }
  const fs::path path = normalized(dir);
  std::error_code error;
  const fs::file_status status = fs::status(path, error);
  if (!fs::exists(status)) {
    return;
  }
  if (!fs::is_directory(status)) {
    throw InputError("-o", fmt::format("'{}' exists and is not a directory; expected a new "
                                       "directory or an earlier report",
                                       dir));
  }
  if (!fs::exists(path / kDataFileName, error) && !is_empty_directory(path)) {
    throw InputError("-o", fmt::format("'{}' exists and is not a gearshift report (no {}); "
                                       "choose a new directory or remove it",
                                       dir, kDataFileName));
  }
}

WrittenReport write_report(const nlohmann::json& data, const std::string& dir,
                           const std::string& python, const std::atomic<bool>* stop) {
  check_output_dir(dir);
  check_python(python);
  const fs::path target = normalized(dir);
  const fs::path partial = fs::path(target.string() + ".partial-" + std::to_string(getpid()));
  std::error_code error;
  fs::remove_all(partial, error);
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), error);
  }
  if (!fs::create_directory(partial, error) || error) {
    throw InputError("-o", fmt::format("cannot create '{}': {}", partial.string(),
                                       error ? error.message() : "it exists"));
  }
  RemoveOnExit partial_guard(partial);
  write_all(partial / kDataFileName, data.dump());

  const fs::path scripts = make_temp_dir();
  const RemoveOnExit scripts_guard(scripts);
  for (const EmbeddedFile& file : report_scripts()) {
    write_all(scripts / std::string(file.path), file.content);
  }
  const fs::path log = scripts / "script.log";
  const auto start = std::chrono::steady_clock::now();
  const int status = run_script({python, (scripts / kMainScript).string(),
                                 (partial / kDataFileName).string(), partial.string()},
                                log, stop);
  const double script_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stop != nullptr && stop->load()) {
    throw Interrupted();  // Ctrl-C reaches the script too: its failure is the stop
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string output = last_line(read_all(log));
    if (WIFEXITED(status) && WEXITSTATUS(status) == kMissingModuleStatus) {
      throw ToolError(fmt::format("python: {}: {}", python, output));
    }
    if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
      throw ToolError(fmt::format("python: cannot run {}", python));
    }
    throw ToolError(fmt::format("the report script failed ({} {}){}{}",
                                WIFEXITED(status) ? "exit status" : "signal",
                                WIFEXITED(status) ? WEXITSTATUS(status) : WTERMSIG(status),
                                output.empty() ? "" : ": ", output));
  }
  // Everything the data promised must be there.
  std::vector<std::string> expected = {kHtmlFileName};
  for (const nlohmann::json& figure : data.at("figures")) {
    expected.push_back(figure.at("file").get<std::string>());
  }
  for (const std::string& name : expected) {
    const fs::path file = partial / name;
    if (!fs::is_regular_file(file, error) || fs::file_size(file, error) == 0) {
      throw ToolError(fmt::format("the report script did not write {}", name));
    }
  }
  WrittenReport written;
  for (const fs::directory_entry& entry : fs::directory_iterator(partial)) {
    written.files.push_back(entry.path().filename().string());
  }
  std::sort(written.files.begin(), written.files.end());

  // Into place. An earlier report is moved aside first and removed once the
  // new one is there, so a failed rename leaves the earlier one.
  check_output_dir(dir);  // nothing else appeared there meanwhile
  const fs::path old = fs::path(target.string() + ".old-" + std::to_string(getpid()));
  const bool replacing = fs::exists(target, error);
  if (replacing) {
    fs::remove_all(old, error);
    fs::rename(target, old, error);
    if (error) {
      throw InputError("-o", fmt::format("cannot replace '{}': {}", dir, error.message()));
    }
  }
  fs::rename(partial, target, error);
  if (error) {
    const std::string message = error.message();
    if (replacing) {
      fs::rename(old, target, error);
    }
    throw InputError("-o", fmt::format("cannot move the report into '{}': {}", dir, message));
  }
  partial_guard.release();
  if (replacing) {
    fs::remove_all(old, error);
  }
  written.dir = target.string();
  written.html_path = (target / kHtmlFileName).string();
  written.script_s = script_s;
  return written;
}

}  // namespace gearshift::report
