// The adaptive method's per-gear damping from recordings of a real gearbox
// (thesis 5.7.2, table 5.5: force differences against velocity
// differences), not only from simulated shifts: `gearshift stability
// identify --recording`. The extraction's segmentation finds each gear's
// engagements (extraction.hpp); within their travel (the phases of free
// travel, free flight and return: not the blocker's hold or the engaged
// gear's detent and end stop), every sample's position along the gate, its velocity and
// acceleration (centred differences of the smoothed position) and the operator's force go to the
// regression of stability/damping_identification.hpp, which needs passes of one gear at different
// speeds (the repetitions of a recording, static and dynamic engagements).
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "gearshift/extract/extraction.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/recording.hpp"
#include "gearshift/stability/damping_identification.hpp"

namespace gearshift::extract {

struct RecordingDampingOptions {
  ExtractionOptions extraction{};
  // Half-width of each of the three boxes that filter s, v, a and F alike
  // (a centred moving average, the centred differences). The trade-off:
  // wider, the acceleration's noise shrinks (it attenuates the mass's
  // column, and the velocity takes over what it leaves), narrower, the
  // gearbox's force is smeared less over the distance the knob moves in
  // the window, a smear that grows with the speed and so looks like
  // damping. Measured on the recorder's C635 (docs/stability.md): 3 ms
  // recovers 8 and 25 N s/m within 10 % at 0.5 and 1.5 N of force noise;
  // 5 ms gives -20 % at 25 N s/m, 1 ms +/-10 % with the mass lost to noise.
  double smoothing_s{0.003};
};

struct RecordedGearDamping {
  std::string gear;
  int index{-1};  // into the pattern's gears: the adaptive method's context
  stability::GearDampingFit fit{};
  std::size_t repetitions{0};  // engagements the samples came from
};

// Throws InputError as extract_profile does (no recordings, one that cannot
// be segmented, a gear of the pattern without an engagement unless
// options.extraction.allow_missing_gears).
std::vector<RecordedGearDamping> identify_damping_from_recordings(
    const std::vector<io::Recording>& recordings, const gearbox::GearboxProfile& pattern,
    const RecordingDampingOptions& options = {}, const std::atomic<bool>* stop = nullptr);

}  // namespace gearshift::extract
