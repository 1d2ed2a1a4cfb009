// A user's program embedding gearshift: load a shipped gearbox, run a short
// closed-loop session on the simulated lever, read the result. Exit 0 only
// if the session ran, rendered the gearbox and engaged a gear, and the
// program was compiled with its own release flags (CONSUMER_RELEASE_FLAGS,
// set by scripts/test-consumer.sh in CMAKE_CXX_FLAGS_RELEASE).
#include <cstdio>
#include <exception>

#include <gearshift/session/simulation_session.hpp>

#ifndef CONSUMER_RELEASE_FLAGS
#error "the consumer's own release flags were not used"
#endif

int main() {
  try {
    gearshift::session::SimulationOptions options;
    options.gearbox = "c635";
    options.grip = "firm";
    options.maneuver = {"sequence:1,N"};
    const gearshift::session::SimulationResult result = gearshift::session::run_simulation(options);
    std::printf("consumer: %llu ticks at %.0f Hz on %s, gears reached:",
                static_cast<unsigned long long>(result.ticks), result.control_rate_hz,
                result.device.c_str());
    for (const auto& gear : result.gears_reached) {
      std::printf(" %s", gear.c_str());
    }
    std::printf(", fault %s\n", result.fault.c_str());
    const bool ok = result.ticks > 0 && result.fault == "none" && result.checks.passed() &&
                    !result.gears_reached.empty() && result.gears_reached.front() == "1";
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
