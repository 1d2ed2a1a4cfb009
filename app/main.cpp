// gearshift: the command-line front end. Thin by design: parsing, dispatch,
// one-line errors with exit status 2; the work lives in the library.
#include <csignal>
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "core/input_error.hpp"

namespace gearshift::app {

std::atomic<bool> g_stop_requested{false};

namespace {

extern "C" void request_stop(int /*signal*/) {
  g_stop_requested.store(true, std::memory_order_relaxed);
}

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = request_stop;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

std::string first_line(std::string text) {
  const auto newline = text.find('\n');
  if (newline != std::string::npos) {
    text.resize(newline);
  }
  return text;
}

int run(int argc, char** argv) {
  CLI::App app{
      "gearshift: real-time control of a haptic gearshift lever.\n"
      "Runs closed-loop sessions on the built-in simulated lever.",
      "gearshift"};
  app.set_version_flag("--version", std::string("gearshift 0.1.0"));
  app.require_subcommand(1, 1);
  app.fallthrough(false);

  Action action;
  add_simulate_command(app, action);
  add_device_command(app, action);
  add_gearbox_command(app, action);
  add_stability_command(app, action);
  add_record_command(app, action);
  add_fit_command(app, action);
  add_extract_command(app, action);
  add_validate_command(app, action);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      return app.exit(e);  // --help, --version
    }
    std::fprintf(stderr, "gearshift: error: %s (see 'gearshift --help')\n",
                 first_line(e.what()).c_str());
    return kExitBadInput;
  }

  install_stop_handlers();
  try {
    return action();
  } catch (const gearshift::InputError& e) {
    std::fprintf(stderr, "gearshift: error: %s\n", first_line(e.what()).c_str());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gearshift: internal error: %s\n", first_line(e.what()).c_str());
    return kExitFault;
  }
}

}  // namespace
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
