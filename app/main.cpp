// gearshift: the command-line front end. Thin by design: parsing, dispatch,
// one-line errors with exit status 2; the work lives in the library.
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "gearshift/control/stop_signal.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/core/text.hpp"

namespace gearshift::app {

std::atomic<bool> g_stop_requested{false};

namespace {

std::string g_command_line;

// A word as a POSIX shell reads it back: as it is when it holds only safe
// characters, else in single quotes (a quote inside as '\'').
std::string shell_quoted(const std::string& word) {
  const bool safe = !word.empty() && word.find_first_not_of(
                                         "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                         "0123456789@%+=:,./_-") == std::string::npos;
  if (safe) {
    return word;
  }
  std::string out = "'";
  for (const char c : word) {
    out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  }
  return out + "'";
}

int run(int argc, char** argv) {
  g_command_line = "gearshift";
  for (int i = 1; i < argc; ++i) {
    g_command_line += " " + shell_quoted(argv[i]);
  }
  CLI::App app{
      "gearshift: real-time control of a haptic gearshift lever.\n"
      "Runs closed-loop sessions on the built-in simulated lever.",
      "gearshift"};
  app.set_version_flag("--version", std::string("gearshift ") + GEARSHIFT_VERSION);
  app.require_subcommand(1, 1);
  app.fallthrough(false);

  Action action;
  add_simulate_command(app, action);
  add_run_command(app, action);
  add_calibrate_command(app, action);
  add_device_command(app, action);
  add_gearbox_command(app, action);
  add_stability_command(app, action);
  add_record_command(app, action);
  add_fit_command(app, action);
  add_extract_command(app, action);
  add_validate_command(app, action);
  add_latency_command(app, action);
  add_serve_command(app, action);
  add_report_command(app, action);
  add_ethercat_command(app, action);
  add_rig_command(app, action);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      return app.exit(e);  // --help, --version
    }
    // The help of the (sub)command whose arguments were wrong.
    std::string command = "gearshift";
    for (const CLI::App* at = &app; !at->get_subcommands().empty();) {
      at = at->get_subcommands().front();
      command += " " + at->get_name();
    }
    std::fprintf(stderr, "gearshift: error: %s (see '%s --help')\n", first_line(e.what()).c_str(),
                 command.c_str());
    return kExitBadInput;
  }

  control::install_stop_signal_handlers(g_stop_requested);
  try {
    return action();
  } catch (const gearshift::Stopped&) {
    // The command threw before writing (or removed what it had begun).
    std::fprintf(stderr, "gearshift: stopped by %s: nothing written\n",
                 control::stop_signal_name(control::stop_signal_number()));
    return kExitInterrupted;
  } catch (const gearshift::InputError& e) {
    std::fprintf(stderr, "gearshift: error: %s\n", first_line(e.what()).c_str());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gearshift: internal error: %s\n", first_line(e.what()).c_str());
    return kExitFault;
  }
}

}  // namespace

const std::string& command_line() { return g_command_line; }

}  // namespace gearshift::app

int main(int argc, char** argv) {
  // Nothing escapes main: even building the parser could throw (bad_alloc).
  try {
    return gearshift::app::run(argc, argv);
  } catch (...) {
    std::fputs("gearshift: internal error: unexpected exception\n", stderr);
    return gearshift::app::kExitFault;
  }
}
