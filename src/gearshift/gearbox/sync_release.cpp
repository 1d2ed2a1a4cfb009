#include "gearshift/gearbox/sync_release.hpp"

#include <algorithm>
#include <cstddef>
#include <vector>

namespace gearshift::gearbox {

BlockerLine BlockerLine::of(const GearProfile& gear) noexcept {
  BlockerLine line;
  const std::vector<double>& x = gear.push.x();
  const std::vector<double>& y = gear.push.y();
  const std::size_t none = x.size();
  std::size_t first = none;  // first knot of the largest force in the window
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (x[k] >= gear.sync_start_m && x[k] <= gear.sync_end_m &&
        (first == none || y[k] > y[first])) {
      first = k;
    }
  }
  if (first == none || first == 0 || !(y[first] > y[first - 1])) {
    return line;
  }
  // A plateau (knots at the same force) is the ring's hold as well.
  std::size_t last = first;
  while (last + 1 < x.size() && y[last + 1] == y[first]) {
    ++last;
  }
  if (last + 1 >= x.size()) {
    return line;
  }
  line.valid = true;
  line.foot_m = x[first - 1];
  line.peak_m = x[last];
  line.peak_n = y[last];
  line.release_m = x[last + 1];
  line.release_n = y[last + 1];
  line.stiffness_n_per_m = (y[first] - y[first - 1]) / (x[first] - x[first - 1]);
  return line;
}

double SyncRelease::push_n(const GearProfile& gear, const BlockerLine& line, double s_m,
                           double push_weight, double dt_s) noexcept {
  if (!(gear.sync_impulse_n_s > 0.0) || !line.valid) {
    return gear.push(s_m);
  }
  if (s_m < gear.sync_start_m) {
    reset();  // back before the ring: it blocks again
    return gear.push(s_m);
  }
  if (!released_ && s_m > gear.sync_end_m) {
    released_ = true;  // forced through the window: the ring can hold no more
  }
  if (released_) {
    // Indexed: the force drops where the knob stands (never rises), then
    // follows the branch beyond the knot after the peak.
    return s_m >= line.foot_m && s_m < line.release_m ? std::min(gear.push(s_m), line.release_n)
                                                      : gear.push(s_m);
  }
  // The push loads the cone from the ring's contact on, before the blocker
  // line (the pre-synchronization: the struts press the ring on the cone).
  const double force_n = s_m <= line.peak_m
                             ? gear.push(s_m)
                             : line.peak_n + line.stiffness_n_per_m * (s_m - line.peak_m);
  impulse_n_s_ += std::max(0.0, push_weight * force_n) * std::max(0.0, dt_s);
  if (impulse_n_s_ >= gear.sync_impulse_n_s) {
    released_ = true;
  }
  return force_n;
}

}  // namespace gearshift::gearbox
