// The push/return branch blend of a gear as a play operator: the direction
// of travel along s turns only after `hysteresis_m` of travel back from the
// extremum since the last reversal, whatever the speed or the step size, and
// the return branch's weight is the fraction of that band travelled back. It
// is continuous across a reversal (|change| <= |ds| / hysteresis per update)
// and rate-independent: the linkage's friction with presliding as the
// renderer gives it, F = (1 - beta) push(s) + beta pull(s).
// Used by the state machine (gears) and the renderer (the neutral detent).
// Real-time safe.
#pragma once

namespace gearshift::gearbox {

struct BranchPlay {
  int travel{+1};          // +1 toward the gear (push), -1 back to neutral (return)
  double extremum_m{0.0};  // extremum of s since the last reversal

  // Moves to s_m and returns the return branch's weight in [0, 1].
  double update(double s_m, double hysteresis_m) noexcept {
    if (travel > 0) {
      if (s_m > extremum_m) {
        extremum_m = s_m;
      } else if (s_m < extremum_m - hysteresis_m) {
        travel = -1;
        extremum_m = s_m;
      }
    } else {
      if (s_m < extremum_m) {
        extremum_m = s_m;
      } else if (s_m > extremum_m + hysteresis_m) {
        travel = +1;
        extremum_m = s_m;
      }
    }
    return blend_at(s_m, hysteresis_m);
  }

  // The return branch's weight at s_m without moving (0 at a maximum of a
  // push, 1 once travel has turned out).
  double blend_at(double s_m, double hysteresis_m) const noexcept {
    double blend = 0.0;
    if (hysteresis_m > 0.0) {
      blend =
          travel > 0 ? (extremum_m - s_m) / hysteresis_m : 1.0 - (s_m - extremum_m) / hysteresis_m;
    } else {
      blend = travel > 0 ? 0.0 : 1.0;
    }
    return blend < 0.0 ? 0.0 : (blend > 1.0 ? 1.0 : blend);
  }
};

}  // namespace gearshift::gearbox
