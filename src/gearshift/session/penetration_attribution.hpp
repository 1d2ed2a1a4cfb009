// Which wall penetrations, and which gears' shifts, the bus explains. A cycle
// without a fresh reading writes zero torque (control/control_loop.hpp): a
// hand pushing on a wall, an end stop or a synchronizer then moves on
// unopposed for as long as the readings stay away, and meets the rendering
// again off its path, deeper in a wall or past the ring. What follows a
// silence, until its aftermath is over, is the silence's:
//   aftermath = kSilenceAftermathS + kAftermathPerSilence x the silence's length
// after its last missed reading (a longer silence sends the knob further and
// faster, and it takes longer to come back).
//
// Penetrations are counted by episode: consecutive rendered cycles with a
// wall penetrated beyond the allowed depth. An episode that begins during a
// silence's aftermath is the silence's to its last cycle; one that began
// before a silence is the silence's from its first missed reading on (the
// renderer does not run in a cycle without a reading, so a silence does not
// end an episode). Real-time safe: plain arithmetic.
#pragma once

namespace gearshift::session {

// Assumptions: 10 ms, a few times the quarter period of the knob on a stiff
// wall (0.5 kg on 60 N/mm: 4.5 ms), in which the knob still moves on into
// the wall after the torque is back; and twice the silence again, the knob
// having had that long to gather speed (a 42 ms silence on the simulated rig
// left the knob bouncing between the gate walls at the force limit for 60 ms).
inline constexpr double kSilenceAftermathS = 0.010;
inline constexpr double kAftermathPerSilence = 2.0;
// A silence this long or longer, and of at least kSignificantSilenceCycles
// cycles, counts against the gear being shifted (silenced()). Assumption: in
// 1 ms of zero torque a 100 N push moves a 0.5 kg knob 0.1 mm; the single
// lost cycles of a loaded bus change no peak measurably (0.25 ms at 4 kHz,
// 6 um; one cycle at 1 kHz: no gear's peak moved by more than 0.2 % in the
// veth runs, where a CI run lost 8 single cycles in 4 gears' shifts).
inline constexpr double kSignificantSilenceS = 0.001;
inline constexpr int kSignificantSilenceCycles = 2;

class PenetrationAttribution {
 public:
  enum class Verdict { none, after_missed_readings, unexplained };

  // Once per cycle, in order: `missed_reading`, the cycle had no fresh
  // reading (zero torque, no render); `penetrated`, the cycle's render found
  // a wall penetrated beyond the allowed depth. Returns the cycle's verdict
  // (none without a penetration).
  Verdict observe(double time_s, bool missed_reading, bool penetrated) noexcept;

  // The cycle observed last at `time_s` lies in a silence of at least
  // kSignificantSilenceS and kSignificantSilenceCycles, or within the
  // aftermath of one.
  bool silenced(double time_s) const noexcept;

 private:
  bool in_silence_{false};
  double silence_start_s_{0.0};
  int silence_cycles_{0};
  double aftermath_end_s_{-1.0};              // none yet
  double significant_aftermath_end_s_{-1.0};  // of the last significant silence
  bool in_episode_{false};
  bool explained_{false};
};

}  // namespace gearshift::session
