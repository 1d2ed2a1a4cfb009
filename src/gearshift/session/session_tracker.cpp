#include "gearshift/session/session_tracker.hpp"

#include <algorithm>
#include <cmath>

#include "gearshift/session/simulation_session.hpp"

namespace gearshift::session {
namespace {
// Gear changes a session may record (a sequence is a few dozen).
constexpr std::size_t kMaxRecordedEngagements = 4096;
}  // namespace

SessionTracker::SessionTracker(std::size_t gear_count)
    : peaks_n_(gear_count, 0.0), silenced_gears_(gear_count, 0) {
  engaged_sequence_.reserve(gear_count > 0 ? kMaxRecordedEngagements : 0);
}

void SessionTracker::after_tick(const control::ControlLoop& loop,
                                const render::GearboxRenderer* gearbox) noexcept {
  const control::TelemetrySample& sample = loop.last_sample();
  max_requested_force_n_ = std::max(max_requested_force_n_, norm(sample.rendered_force_n));
  max_ramp_scale_ = std::max(max_ramp_scale_, sample.ramp_scale);
  if (gearbox == nullptr) {
    return;
  }
  const gearbox::GearboxState& state = gearbox->state();
  if (state.engaged_gear != gearbox::kNoGear && state.engaged_gear != last_engaged_ &&
      engaged_sequence_.size() < engaged_sequence_.capacity()) {
    engaged_sequence_.push_back(state.engaged_gear);
  }
  last_engaged_ = state.engaged_gear;
  if (state.gear != gearbox::kNoGear && static_cast<std::size_t>(state.gear) < peaks_n_.size()) {
    double& peak = peaks_n_[static_cast<std::size_t>(state.gear)];
    peak = std::max(peak, std::abs(loop.counters().last_commanded_force_n.y));
  }
  const std::uint32_t penetrations = gearbox->violations().wall_penetration;
  const bool penetrated = gearbox == counted_gearbox_ && penetrations > counted_penetrations_;
  counted_gearbox_ = gearbox;  // a swapped-in renderer starts its own count
  counted_penetrations_ = penetrations;
  const bool missed = (sample.flags & control::kFlagMissedReading) != 0;
  switch (attribution_.observe(sample.time_s, missed, penetrated)) {
    case PenetrationAttribution::Verdict::after_missed_readings:
      ++wall_penetration_after_missed_;
      break;
    case PenetrationAttribution::Verdict::unexplained:
      if (wall_gave_way_below_limits(*gearbox, sample)) {
        ++wall_penetration_;
      }
      break;
    case PenetrationAttribution::Verdict::none:
      break;
  }
  if (state.gear != gearbox::kNoGear && static_cast<std::size_t>(state.gear) < peaks_n_.size() &&
      attribution_.silenced(sample.time_s)) {
    silenced_gears_[static_cast<std::size_t>(state.gear)] = 1;
  }
}

}  // namespace gearshift::session
