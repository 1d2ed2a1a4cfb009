// A quick kinematic generator of synthetic recordings for the extraction
// tests (independent of the physics recorder): prescribed knob paths N ->
// gate -> gear -> N for the gears of a gearbox profile, forces from that
// profile's curves along the path plus damping, a synchronization hold with a
// force ramp for dynamic engagements, slow crossgate sweeps, and Gaussian
// sensor noise. The "truth" differs from the profile on purpose (planes moved,
// engaged positions changed) so a test can tell measuring from copying.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/recording.hpp"

namespace gearshift::extract::testing {

struct SyntheticOptions {
  std::uint64_t seed{1};
  double rate_hz{1000.0};
  double force_noise_n{1.5};      // contract: 1.5 N
  double position_noise_m{5e-5};  // contract: 0.05 mm
  // Added to each pattern plane's selection (in the pattern's plane order,
  // cycled): the truth layout.
  std::vector<double> plane_offsets_m{0.0007, -0.0004, 0.0, 0.0009};
  // Added to each gear's engaged position (cycled over the gears).
  std::vector<double> engaged_offsets_m{-0.0012, 0.0006, 0.0015, -0.0008};
  std::size_t static_repetitions{1};
  std::size_t dynamic_repetitions{2};
  bool crossgate{true};
  std::vector<std::string> gears;  // empty: every gear of the profile
  // Engagements (counted from 0 over the whole file) that stop short at the
  // blocker and return without engaging (a repetition missing its phases).
  std::vector<std::size_t> aborted;
  // Aim error of the operator across the gate per engagement (standard deviation).
  double aim_sigma_m{0.0002};
};

struct SyntheticEvent {
  std::string gear;
  bool dynamic{false};
  bool aborted{false};
  double start_s{0.0};
  double end_s{0.0};
  double sync_start_s{0.0};  // dynamic only: the hold at the blocker
  double sync_end_s{0.0};
  double sync_peak_n{0.0};       // noise-free force along s, max over the hold
  double sync_impulse_n_s{0.0};  // trapezoid of the noise-free force over the hold
};

struct SyntheticTruth {
  std::vector<double> plane_selection_m;  // per profile plane (sorted as the profile)
  std::vector<double> engaged_m;          // per profile gear
  std::vector<SyntheticEvent> events;
};

struct SyntheticRecording {
  io::Recording recording;
  SyntheticTruth truth;
};

SyntheticRecording make_synthetic_recording(const gearbox::GearboxProfile& profile,
                                            const SyntheticOptions& options);

// The noise-free quasi-static operator force along +selection in the neutral
// lane of the truth: the profile's crossgate (or reverse) curve, each plane's
// neighbourhood moved with its plane.
double truth_selection_force_n(const gearbox::GearboxProfile& profile, const SyntheticTruth& truth,
                               double selection_m);

}  // namespace gearshift::extract::testing
