// Runs the gearshift binary as a child process for end-to-end tests: stdout
// and stderr into files, an optional environment on top of this process's,
// an optional signal after a delay, an optional deadline after which the
// child is killed (so a test of something that used to hang fails instead of
// hanging), with its whole process group if asked. Shared by tests/app and
// tests/report.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

namespace gearshift::testing_support {

struct CliResult {
  int status{-1};  // exit status, or 128 + the signal that ended it
  std::string out;
  std::string err;
  bool timed_out{false};  // killed at CliOptions::timeout_s
  double elapsed_s{0.0};  // from the start to the exit
};

struct CliOptions {
  std::vector<std::pair<std::string, std::string>> environment;
  // >= 0: send `signal_number` this long after the start (or after
  // `wait_for_log` holds 200 rows, so a slow start cannot starve the run).
  double signal_after_s{-1.0};
  int signal_number{SIGINT};
  std::filesystem::path wait_for_log;  // LOG (read as LOG.partial while it runs)
  // Non-empty: the delay starts once the child's stderr holds this text (a
  // --progress line: the command is working), so a slow start cannot make
  // the signal come before the work.
  std::string wait_for_stderr;
  // > 0: the child is killed (SIGKILL) this long after the start.
  double timeout_s{-1.0};
  // The child leads a process group of its own, and the timeout kills the
  // whole group: a script's children (servers, captures) do not outlive it.
  bool own_process_group{false};
};

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

inline int count_lines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

// Starts `executable args...` with stdout and stderr in the given files and
// `environment` on top of this process's; returns the child's pid.
inline pid_t spawn_process(const std::string& executable, const std::vector<std::string>& args,
                           const std::filesystem::path& out_path,
                           const std::filesystem::path& err_path,
                           const std::vector<std::pair<std::string, std::string>>& environment,
                           bool own_process_group = false) {
  std::vector<std::string> storage{executable};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : storage) {
    argv.push_back(a.data());
  }
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (own_process_group) {
      ::setpgid(0, 0);
    }
    for (const auto& [key, value] : environment) {
      ::setenv(key.c_str(), value.c_str(), 1);
    }
    const int out_fd = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err_fd = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out_fd, 1);
    ::dup2(err_fd, 2);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  if (own_process_group && pid > 0) {
    ::setpgid(pid, pid);  // in both, so that neither's order matters
  }
  return pid;
}

// The optimized gearshift binary when the build names one
// (GEARSHIFT_OPTIMIZED_CLI_PATH: the sanitizer trees of `make test`, which
// build it first), else `fallback`. For a test's fixtures (a recording to
// analyse) and for outcome checks of long simulations, which the optimized
// build computes as the sanitized one does: the sanitizers see the same
// paths in the suite's shorter runs, at a fraction of make test's budget.
inline std::string optimized_cli_or(const std::string& fallback) {
#ifdef GEARSHIFT_OPTIMIZED_CLI_PATH
  std::error_code error;
  if (std::filesystem::exists(GEARSHIFT_OPTIMIZED_CLI_PATH, error)) {
    return GEARSHIFT_OPTIMIZED_CLI_PATH;
  }
#endif
  return fallback;
}

// Runs `executable args...`, its output kept in `io_dir` (created).
inline CliResult run_process(const std::string& executable, const std::vector<std::string>& args,
                             const std::filesystem::path& io_dir, const CliOptions& options = {}) {
  static int counter = 0;
  std::filesystem::create_directories(io_dir);
  const std::filesystem::path out_path = io_dir / ("stdout" + std::to_string(counter) + ".txt");
  const std::filesystem::path err_path = io_dir / ("stderr" + std::to_string(counter) + ".txt");
  ++counter;
  const auto started = std::chrono::steady_clock::now();
  const pid_t pid = spawn_process(executable, args, out_path, err_path, options.environment,
                                  options.own_process_group);
  if (options.signal_after_s >= 0.0) {
    if (!options.wait_for_log.empty()) {
      const std::filesystem::path partial = options.wait_for_log.string() + ".partial";
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
      while (std::chrono::steady_clock::now() < give_up && count_lines(read_text(partial)) <= 200) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    if (!options.wait_for_stderr.empty()) {
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
      while (std::chrono::steady_clock::now() < give_up &&
             read_text(err_path).find(options.wait_for_stderr) == std::string::npos) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(options.signal_after_s));
    ::kill(pid, options.signal_number);
  }
  CliResult result;
  int wait_status = 0;
  if (options.timeout_s > 0.0) {
    const auto deadline = started + std::chrono::duration<double>(options.timeout_s);
    while (::waitpid(pid, &wait_status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() >= deadline) {
        ::kill(options.own_process_group ? -pid : pid, SIGKILL);
        ::waitpid(pid, &wait_status, 0);
        result.timed_out = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  } else {
    ::waitpid(pid, &wait_status, 0);
  }
  result.elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  result.status = WIFEXITED(wait_status) ? WEXITSTATUS(wait_status) : 128 + WTERMSIG(wait_status);
  result.out = read_text(out_path);
  result.err = read_text(err_path);
  return result;
}

// A child process that runs while the test talks to it (e.g. `serve`):
// stdout and stderr go to files in `io_dir`; the destructor kills what is
// still running, so a failing test leaves no process behind.
class SpawnedProcess {
 public:
  SpawnedProcess(const std::string& executable, const std::vector<std::string>& args,
                 const std::filesystem::path& io_dir)
      : out_path_(io_dir / "spawned-stdout.txt"), err_path_(io_dir / "spawned-stderr.txt") {
    std::filesystem::create_directories(io_dir);
    pid_ = spawn_process(executable, args, out_path_, err_path_, {});
  }
  SpawnedProcess(const SpawnedProcess&) = delete;
  SpawnedProcess& operator=(const SpawnedProcess&) = delete;
  ~SpawnedProcess() {
    if (pid_ > 0 && !status_) {
      ::kill(pid_, SIGKILL);
      int ignored = 0;
      ::waitpid(pid_, &ignored, 0);
    }
  }

  pid_t pid() const noexcept { return pid_; }
  std::string out() const { return read_text(out_path_); }
  std::string err() const { return read_text(err_path_); }
  void signal(int number) const { ::kill(pid_, number); }

  // The first stdout line that contains `text`, once it is there (empty if
  // it is not within `limit` or the process ended first).
  std::string wait_for_line(const std::string& text, std::chrono::milliseconds limit) {
    const auto give_up = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < give_up) {
      const std::string output = out();
      const std::size_t at = output.find(text);
      if (at != std::string::npos) {
        const std::size_t begin = output.rfind('\n', at);
        const std::size_t end = output.find('\n', at);
        if (end != std::string::npos) {
          const std::size_t from = begin == std::string::npos ? 0 : begin + 1;
          return output.substr(from, end - from);
        }
      }
      if (exited()) {
        return {};
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return {};
  }

  // The exit status (or 128 + signal) once the process has ended within
  // `limit`; nothing if it is still running then.
  std::optional<int> wait(std::chrono::milliseconds limit) {
    const auto give_up = std::chrono::steady_clock::now() + limit;
    while (!exited()) {
      if (std::chrono::steady_clock::now() >= give_up) {
        return std::nullopt;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return status_;
  }

 private:
  bool exited() {
    if (status_) {
      return true;
    }
    int wait_status = 0;
    if (::waitpid(pid_, &wait_status, WNOHANG) != pid_) {
      return false;
    }
    status_ = WIFEXITED(wait_status) ? WEXITSTATUS(wait_status) : 128 + WTERMSIG(wait_status);
    return true;
  }

  std::filesystem::path out_path_;
  std::filesystem::path err_path_;
  pid_t pid_{-1};
  std::optional<int> status_;
};

}  // namespace gearshift::testing_support
