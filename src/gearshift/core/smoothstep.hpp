// The C1-continuous ramp 0 -> 1 (smoothstep, 3s^2 - 2s^3 on [0, 1], clamped):
// its slope vanishes at both ends, so whatever it scales starts and stops
// without a jerk (the soft start, the renderer swap blend, calibration moves).
// Its steepest slope is 1.5, at s = 0.5.
#pragma once

#include <algorithm>

namespace gearshift {

inline double smoothstep(double x) noexcept {
  const double s = std::clamp(x, 0.0, 1.0);
  return s * s * (3.0 - 2.0 * s);
}

}  // namespace gearshift
