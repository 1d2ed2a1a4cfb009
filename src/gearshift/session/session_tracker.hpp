// What a session keeps about itself while it runs, on any device: the gears
// in the order they became engaged, each gear's peak commanded engagement
// force, the largest force the renderer asked for, how far the soft start
// got, the ticks in which a wall gave way below the device's limits
// (SessionChecks), and those in which it gave way after missed readings
// (penetration_attribution.hpp). Called once per cycle on the control thread: it never
// allocates (the capacities are reserved by the constructor).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "gearshift/control/control_loop.hpp"
#include "gearshift/render/gearbox_renderer.hpp"
#include "gearshift/session/penetration_attribution.hpp"

namespace gearshift::session {

class SessionTracker {
 public:
  // `gear_count`: the profile's gears (0 without a gearbox).
  explicit SessionTracker(std::size_t gear_count);

  // After each tick; `gearbox` is null without a gearbox.
  void after_tick(const control::ControlLoop& loop,
                  const render::GearboxRenderer* gearbox) noexcept;

  const std::vector<int>& engaged_sequence() const noexcept { return engaged_sequence_; }
  const std::vector<double>& peak_engagement_force_n() const noexcept { return peaks_n_; }
  double max_requested_force_n() const noexcept { return max_requested_force_n_; }
  double max_ramp_scale() const noexcept { return max_ramp_scale_; }
  // Ticks with a wall penetrated beyond the allowed depth while the device
  // was below its limits, none of them explained by missed readings.
  std::uint32_t wall_penetration_below_limit() const noexcept { return wall_penetration_; }
  // Ticks with a wall penetrated beyond the allowed depth during or just
  // after cycles without a fresh reading (zero torque meanwhile).
  std::uint32_t wall_penetration_after_missed_readings() const noexcept {
    return wall_penetration_after_missed_;
  }
  // Per gear index: a reading went missing while the gear was being shifted
  // into or held, or the shift began in a silence's aftermath, so that its
  // peak force is the silence's as much as the rendering's.
  const std::vector<std::uint8_t>& gears_with_missed_readings() const noexcept {
    return silenced_gears_;
  }

 private:
  std::vector<int> engaged_sequence_;  // gear indices as they became engaged
  std::vector<double> peaks_n_;        // per gear index
  int last_engaged_{-1};
  double max_requested_force_n_{0.0};
  double max_ramp_scale_{0.0};
  std::uint32_t wall_penetration_{0};
  std::uint32_t wall_penetration_after_missed_{0};
  std::vector<std::uint8_t> silenced_gears_;  // per gear index, 1: silenced
  PenetrationAttribution attribution_;
  // The renderer's own penetration count after the last tick: it grows in
  // the ticks whose render penetrated (a tick without a reading renders
  // nothing, and its renderer's last() is the previous tick's).
  const render::GearboxRenderer* counted_gearbox_{nullptr};
  std::uint32_t counted_penetrations_{0};
};

}  // namespace gearshift::session
