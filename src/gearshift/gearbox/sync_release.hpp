// Impulse-timed release of the synchronizer's blocker ring (assumption: in a
// dynamic engagement the impulse of the push on the ring, the integral of
// F dt, not its peak, is the invariant, as the cone equations of Socin and
// Walters, SAE 680008, imply: the cone brings the speeds together in
// t = J / F, so a harder push releases sooner; docs/gearbox-rendering.md).
//
// A gear with sync_impulse_n_s > 0 renders its push branch through the ring:
//   - blocking: inside the sync window the push force integrates into the
//     impulse (the pre-synchronization loads the cone from the ring's
//     contact on); the push branch climbs the blocker line and goes on
//     climbing beyond its peak (the ring is a wall until it indexes);
//   - released: once the impulse reaches sync_impulse_n_s the ring indexes,
//     and the push branch below the knot after the peak is that knot's value
//     (the force drops where the knob stands, then follows the branch).
// Back below sync_start_m the ring blocks again. Without an impulse the
// branch is the position profile as written.
//
// Real-time safe: noexcept, no allocation; `BlockerLine::of` scans the push
// knots once per gear change.
#pragma once

#include "gearshift/gearbox/gearbox_profile.hpp"

namespace gearshift::gearbox {

// The blocker line in a gear's push branch: the rise from the knot before the
// branch's largest force inside the sync window (foot_m) to that force, held
// up to peak_m (a plateau of equal knots, as hand-written profiles have), and
// the knot after it, where the branch is once the ring has indexed.
struct BlockerLine {
  bool valid{false};
  double foot_m{0.0};
  double peak_m{0.0};
  double peak_n{0.0};  // the push branch's force at peak_m (a knot's value)
  double release_m{0.0};
  double release_n{0.0};          // ... and at release_m
  double stiffness_n_per_m{0.0};  // slope of the line (> 0)

  static BlockerLine of(const GearProfile& gear) noexcept;
};

class SyncRelease {
 public:
  // Forget the ring's state (a new gear under way, or a reset).
  void reset() noexcept {
    impulse_n_s_ = 0.0;
    released_ = false;
  }

  // The push branch's force at s this tick, and the ring's state advanced by
  // `dt_s` with the share `push_weight` (1 - return blend) of that force
  // pushing on it. `line` must be BlockerLine::of(gear).
  double push_n(const GearProfile& gear, const BlockerLine& line, double s_m, double push_weight,
                double dt_s) noexcept;

  double impulse_n_s() const noexcept { return impulse_n_s_; }
  bool released() const noexcept { return released_; }

 private:
  double impulse_n_s_{0.0};
  bool released_{false};
};

}  // namespace gearshift::gearbox
