#include "gearshift/report/report_writer.hpp"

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

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/io/command_files.hpp"
#include "gearshift/report/report_scripts.hpp"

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
    if (stop_requested(stop)) {
      kill(pid, SIGTERM);
      while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      throw Stopped();
    }
    std::this_thread::sleep_for(kPollInterval);
  }
}

fs::path make_partial_dir(const fs::path& target) {
  std::string pattern = target.string() + ".partial-XXXXXX";
  if (mkdtemp(pattern.data()) == nullptr) {
    throw InputError("-o", fmt::format("cannot create a directory beside '{}': {}", target.string(),
                                       std::strerror(errno)));
  }
  return fs::path(pattern);
}

void check_output_dir(const std::string& dir, bool force) {
  io::CommandFiles files;
  files.output_directory(dir, "-o", report_file_patterns());
  files.check(force);
}

// Moves the finished files into an existing `target`, each replacing the
// file of its name there (report.html, the page that names the others,
// last). Every target is checked first, so a name taken by a directory
// stops the move before anything is replaced.
void move_files_into(const fs::path& partial, const fs::path& target,
                     std::vector<std::string> names) {
  std::stable_partition(names.begin(), names.end(),
                        [](const std::string& name) { return name != kHtmlFileName; });
  for (const std::string& name : names) {
    std::error_code error;
    const fs::file_status status = fs::symlink_status(target / name, error);
    if (fs::exists(status) && !fs::is_regular_file(status) && !fs::is_symlink(status)) {
      throw InputError("-o", fmt::format("cannot write '{}': a directory or another file "
                                         "that is not a regular file has its name",
                                         (target / name).string()));
    }
  }
  for (const std::string& name : names) {
    std::error_code error;
    fs::rename(partial / name, target / name, error);
    if (error) {
      throw InputError("-o", fmt::format("cannot move '{}' into '{}': {}", name, target.string(),
                                         error.message()));
    }
  }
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

std::vector<std::string> report_file_patterns() { return {kHtmlFileName, kDataFileName, "*.png"}; }

WrittenReport write_report(const nlohmann::json& data, const std::string& dir,
                           const std::string& python, bool force, const std::atomic<bool>* stop) {
  check_output_dir(dir, force);
  check_python(python);
  const fs::path target = normalized(dir);
  std::error_code error;
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), error);
  }
  const fs::path partial = make_partial_dir(target);
  const RemoveOnExit partial_guard(partial);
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
  // Ctrl-C reaches the script too: its failure is the stop.
  throw_if_stopped(stop);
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
  // Everything the data promised must be there; only that moves into `dir`.
  std::vector<std::string> expected = {kDataFileName, kHtmlFileName};
  for (const nlohmann::json& figure : data.at("figures")) {
    expected.push_back(figure.at("file").get<std::string>());
  }
  for (const std::string& name : expected) {
    const fs::path file = partial / name;
    if (!fs::is_regular_file(file, error) || fs::file_size(file, error) == 0) {
      throw ToolError(fmt::format("the report script did not write {}", name));
    }
  }
  std::sort(expected.begin(), expected.end());
  expected.erase(std::unique(expected.begin(), expected.end()), expected.end());

  // Into place: nothing else may have appeared there meanwhile.
  check_output_dir(dir, force);
  if (!fs::exists(target, error)) {
    fs::rename(partial, target, error);
    if (error) {
      throw InputError("-o",
                       fmt::format("cannot move the report into '{}': {}", dir, error.message()));
    }
  } else {
    move_files_into(partial, target, expected);
  }
  WrittenReport written;
  written.files = expected;
  written.dir = target.string();
  written.html_path = (target / kHtmlFileName).string();
  written.script_s = script_s;
  return written;
}

}  // namespace gearshift::report
