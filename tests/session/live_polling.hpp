// Watching a live session from a test: it runs on the wall clock, so a test
// polls its frames until what it waits for shows or a generous timeout
// passes.
#pragma once

#include <chrono>
#include <functional>
#include <string>
#include <thread>

#include "gearshift/session/live_session.hpp"

namespace gearshift::session::testing_support {

// Polls until `done` holds or `timeout` passes.
inline bool eventually(const std::function<bool()>& done,
                       std::chrono::milliseconds timeout = std::chrono::seconds(15)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (done()) {
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return done();
}

// The engaged gear's name, "N" in neutral.
inline std::string gear_of(const LiveFrame& frame) {
  return frame.gear != nullptr ? frame.gear : "N";
}

}  // namespace gearshift::session::testing_support
