#include "gearshift/session/penetration_attribution.hpp"

namespace gearshift::session {

PenetrationAttribution::Verdict PenetrationAttribution::observe(double time_s, bool missed_reading,
                                                                bool penetrated) noexcept {
  if (missed_reading) {
    if (!in_silence_) {
      in_silence_ = true;
      silence_start_s_ = time_s;
      silence_cycles_ = 0;
    }
    ++silence_cycles_;
    // The silence lasts at least one cycle: counted from its first missed
    // reading to this one, plus the aftermath.
    aftermath_end_s_ =
        time_s + kSilenceAftermathS + kAftermathPerSilence * (time_s - silence_start_s_);
    explained_ = explained_ || in_episode_;
    return Verdict::none;
  }
  if (in_silence_) {
    // The silence lasted from its first missed reading to this reading.
    in_silence_ = false;
    const double length_s = time_s - silence_start_s_;
    if (length_s >= kSignificantSilenceS && silence_cycles_ >= kSignificantSilenceCycles) {
      significant_aftermath_end_s_ = time_s + kSilenceAftermathS + kAftermathPerSilence * length_s;
    }
  }
  if (!penetrated) {
    in_episode_ = false;
    explained_ = false;
    return Verdict::none;
  }
  if (!in_episode_) {
    in_episode_ = true;
    explained_ = time_s <= aftermath_end_s_;
  }
  return explained_ ? Verdict::after_missed_readings : Verdict::unexplained;
}

bool PenetrationAttribution::silenced(double time_s) const noexcept {
  return (in_silence_ && time_s - silence_start_s_ >= kSignificantSilenceS &&
          silence_cycles_ >= kSignificantSilenceCycles) ||
         time_s <= significant_aftermath_end_s_;
}

}  // namespace gearshift::session
