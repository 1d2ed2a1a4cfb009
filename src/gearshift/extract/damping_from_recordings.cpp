#include "gearshift/extract/damping_from_recordings.hpp"

#include "gearshift/extract/segmentation.hpp"

namespace gearshift::extract {

std::vector<RecordedGearDamping> identify_damping_from_recordings(
    const std::vector<io::Recording>& recordings, const gearbox::GearboxProfile& pattern,
    const RecordingDampingOptions& options, const std::atomic<bool>* stop) {
  const ExtractionResult extraction =
      extract_profile(recordings, pattern, options.extraction, {}, stop);
  stability::GearDampingRegression regression(extraction.gears.size());
  std::vector<RecordedGearDamping> out(extraction.gears.size());
  for (const io::Recording& recording : recordings) {
    // Position along the gate, smoothed, and its two centred differences;
    // each of s, v, a and F ends up filtered by the same kernel (three
    // boxes of +-smoothing_s: a centred difference is a box too), so that
    // the relation F = f(s) + B v + m a holds between the filtered signals.
    // With the force smoothed less than the acceleration, the part of the
    // knob's inertia the smoothing takes out of a is left in F, where it
    // follows the velocity through each shift and biases B.
    const std::vector<double>& t = recording.time_s;
    const double h = options.smoothing_s;
    const std::vector<double> s1 = moving_average(t, recording.engagement_m, h);
    const std::vector<double> v1 = central_difference(t, s1, h);
    const std::vector<double> a = central_difference(t, v1, h);
    const std::vector<double> v = moving_average(t, v1, h);
    const std::vector<double> s = moving_average(t, moving_average(t, s1, h), h);
    const std::vector<double> f = moving_average(
        t, moving_average(t, moving_average(t, recording.force_engagement_n, h), h), h);
    for (std::size_t g = 0; g < extraction.gears.size(); ++g) {
      for (const RepetitionResult& rep : extraction.gears[g].repetitions) {
        if (rep.recording != recording.origin || !rep.used) {
          continue;
        }
        ++out[g].repetitions;
        // The travel of the shift, not its contacts: the blocker's hold
        // (Sync) and the engaged gear's detent and end stop (Engaged) are
        // stiff contacts whose force follows the penetration, not the
        // gearbox's damping.
        for (const PhaseSpan& span : rep.phases) {
          if (span.phase != Phase::Return) {
            continue;
          }
          for (std::size_t k = span.begin; k < span.end && k < recording.size(); ++k) {
            regression.add(g, s[k], v[k], a[k], f[k]);
          }
        }
      }
    }
  }
  for (std::size_t g = 0; g < extraction.gears.size(); ++g) {
    out[g].gear = extraction.gears[g].name;
    out[g].index = static_cast<int>(g);
    out[g].fit = regression.fit(g);
  }
  return out;
}

}  // namespace gearshift::extract
