// The recorder from physics: a simulated operator shifts the lumped gearbox
// model (physics/gearbox_model.hpp) and the knob's position and the
// operator's force are sampled like a measurement (Gaussian sensor noise),
// giving a recording in the fixed format (io/recording.hpp) plus the truth
// the extraction must recover: plane positions, engaged positions and, per
// engagement, the synchronization (blocking) interval with its peak force and
// impulse. `gearshift record` is its CLI; docs/recorder.md describes both.
//
// Maneuver spec, steps separated by ';':
//   static:G1,G2,...   engine off: slow N -> G -> N, little synchronization
//   dynamic:G1,G2,...  engine on: a brisk push through the full sync plateau
//   crossgate          slow sweeps across the neutral lane (into R), a short
//                      hold at every plane
// "all" stands for every gear of the model, in file order. Each gear is
// engaged `repetitions` times in a row; crossgate sweeps `repetitions` times.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "gearshift/core/progress.hpp"
#include "gearshift/io/recording.hpp"
#include "gearshift/physics/gearbox_model.hpp"

namespace gearshift::session {

struct RecorderOptions {
  std::string model{"c635"};  // model name (data/models/NAME.toml) or a TOML path
  std::string maneuver;       // the spec above
  int repetitions{1};
  std::string grip{"firm"};  // sim::grip_presets() name
  std::uint64_t seed{1};
  double rate_hz{1000.0};            // sample rate of the recording
  double physics_rate_hz{20000.0};   // integration rate (>= 10 kHz)
  double force_noise_n{1.5};         // Gaussian, standard deviation, each axis
  double position_noise_m{0.00005};  // Gaussian, standard deviation, each axis
  // Trial-to-trial variability (uniform, relative half range).
  double speed_variation{0.15};             // the operator's move speeds
  double hand_variation{0.15};              // grip stiffness/damping and push force
  double speed_difference_variation{0.05};  // Delta-omega of a dynamic engagement
  double aim_error_m{0.0002};  // standard deviation of the operator's aim across the gates
};

struct PlaneTruth {
  std::string name;
  double selection_m{0.0};  // relative to the neutral rest point
};

struct GearTruth {
  std::string name;
  std::string plane;
  int direction{+1};
  double selection_m{0.0};
  double engaged_m{0.0};  // |engagement| at rest fully engaged (bottom of the in-gear detent)
};

// One engagement N -> gear -> N.
struct EngagementTruth {
  std::string gear;
  bool dynamic{false};  // engine on
  int repetition{1};    // 1-based, per gear and maneuver step
  double start_s{0.0};  // the push toward the gear starts
  double end_s{0.0};    // back in neutral
  // The blocker ring blocks the sleeve (Delta-omega != 0) on
  // [sync_start_s, sync_end_s]; false if it never did.
  bool synchronized{false};
  double sync_start_s{0.0};
  double sync_end_s{0.0};
  // Max and integral over the interval of the noise-free operator force along
  // s = direction * engagement as sampled in the recording, linear between
  // samples (the trapezoid rule at the sample times; the partial pieces at
  // both ends use the force interpolated at sync_start_s and sync_end_s).
  double sync_peak_n{0.0};
  double sync_impulse_n_s{0.0};
  double speed_difference_rad_s{0.0};  // at the start of the engagement
  double tooth_alignment{0.0};         // 0 teeth meet gaps .. 1 tip on tip
  // What the cone equations say the knob's blocker-contact impulse is
  // (physics::sync_impulse_n_s); the operator's impulse adds friction.
  double model_sync_impulse_n_s{0.0};
};

struct RecordingTruth {
  std::string model;    // model name ("C635")
  std::string gearbox;  // the gearbox profile / pattern it models ("c635")
  std::string rest_plane;
  std::vector<PlaneTruth> planes;
  std::vector<GearTruth> gears;
  std::vector<EngagementTruth> engagements;  // in time order
};

struct RecordResult {
  io::Recording recording;
  RecordingTruth truth;
  double duration_s{0.0};
};

// Loads the model (io::load_gearbox_model) and records. Throws InputError for
// a bad model file, maneuver ("--maneuver"), repetitions ("--repetitions"),
// grip ("--grip") or rate ("--rate"). `progress` hears how much of the
// maneuver has run (every 1 %); `stop` (may be null) is polled every sample
// and a stop throws gearshift::Stopped.
RecordResult record(const RecorderOptions& options, const ProgressCallback& progress = {},
                    const std::atomic<bool>* stop = nullptr);
// With a model already in memory; `model_origin` goes into "# model:".
RecordResult record(const physics::GearboxModelParams& model, const std::string& model_origin,
                    const RecorderOptions& options, const ProgressCallback& progress = {},
                    const std::atomic<bool>* stop = nullptr);

nlohmann::json to_json(const RecordingTruth& truth);

}  // namespace gearshift::session
