// Anti-spike stage for sampled positions, ahead of a velocity estimator
// (thesis 4.2.2.5; docs/stability.md). Per sample:
//
//  1. Counter wrap: with a modulus M > 0 (the encoder counter's range in
//     position units, e.g. 2^32 counts * resolution), the sample is moved by the
//     whole number of M that brings it nearest the predicted position, so a
//     wrap-around never reaches the estimator. Needs v_max * T < M / 2 to be
//     unambiguous.
//  2. Plausibility: a sample is physically impossible, and rejected, when
//       |x - x_a| > v_max * tau + d                                        (velocity)
//     or, once the velocity is known,
//       |x - (x_a + v_a tau)| > a_max * tau * (tau + tau_a) / 2 + d + d * tau / tau_a
//     (acceleration), where x_a is the last accepted position, tau the time since
//     it, v_a = (x_a - x_a') / tau_a the velocity between the last two accepted
//     samples (clamped to +-v_max) and d the noise bound. The second test is
//     |dv| > a_max * dt between the two backward differences (whose centres are
//     (tau + tau_a) / 2 apart), written in position so that the quantization
//     noise of the three samples involved (d + d tau / tau_a) is allowed for
//     explicitly. A rejected sample is replaced by the extrapolation x_a + v tau,
//     with v the caller's velocity estimate when given, else v_a.
//     After max_consecutive_rejections rejections in a row the next implausible
//     sample is accepted as a new level (a genuine jump, e.g. re-homing, or
//     limits set too tight): the stage restarts there with the velocity unknown,
//     so a real step is followed within a bounded number of samples.
//     Non-finite samples are always rejected; after the bounded number the
//     stage holds its prediction as the new level.
//  3. Median of 3 over the stage's outputs (removes what is left of single-sample
//     glitches below the plausibility limits; costs about one sample of delay).
//
// Noise bound d (position units): the largest difference between the noise on
// two samples; one count for a quantized encoder (floor or rounding), the same
// meaning as FOAW's band (estimation/foaw.hpp).
//
// Real-time: fixed memory, no allocation, constant work, noexcept.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include "gearshift/estimation/velocity_estimator.hpp"

namespace gearshift::estimation {

struct AntiSpikeConfig {
  double wrap_modulus{0.0};  // position units; 0 = no wrap correction
  double max_velocity{std::numeric_limits<double>::infinity()};      // v_max, units/s, > 0
  double max_acceleration{std::numeric_limits<double>::infinity()};  // a_max, units/s^2, > 0
  double noise_bound{0.0};                                           // d, position units, >= 0
  // Assumption: a glitch lasts at most 3 samples on an encoder line; a longer
  // departure is taken as real.
  int max_consecutive_rejections{3};
  bool median_of_3{true};
};

enum class SampleOutcome {
  Accepted,   // plausible, passed on
  Rejected,   // implausible, replaced by the extrapolation
  Restarted,  // first sample, or a new level accepted after too many rejections
  Ignored,    // non-positive or non-finite dt_s: state unchanged, last output repeated
};

class AntiSpikeFilter {
 public:
  // Throws std::invalid_argument for a non-positive limit, a negative noise
  // bound or modulus, or a negative rejection count.
  explicit AntiSpikeFilter(const AntiSpikeConfig& config);

  // Known position; the velocity is treated as unknown (the first sample gets
  // only the velocity test). A non-finite position leaves the stage unprimed:
  // the next finite sample restarts it.
  void reset(double position) noexcept;
  // The cleaned (unwrapped, glitch-free, median-filtered) position.
  // extrapolation_velocity: the velocity used to replace a rejected sample
  // (clamped to +-v_max); when not finite, v_a. AntiSpikeEstimator passes its
  // last estimate, which is far less noisy than a backward difference.
  double filter(double position, double dt_s,
                double extrapolation_velocity = std::numeric_limits<double>::quiet_NaN()) noexcept;

  const AntiSpikeConfig& config() const noexcept { return config_; }
  SampleOutcome last_outcome() const noexcept { return last_outcome_; }
  std::uint64_t rejected_samples() const noexcept { return rejected_samples_; }
  std::uint64_t restarts() const noexcept { return restarts_; }

 private:
  double median_output(double stage_output) noexcept;
  void restart_at(double position) noexcept;

  AntiSpikeConfig config_;
  bool primed_{false};
  double wrap_offset_{0.0};        // added to the raw sample to unwrap it
  double accepted_{0.0};           // x_a, unwrapped
  double accepted_velocity_{0.0};  // v_a
  bool velocity_known_{false};
  double accepted_interval_s_{0.0};  // tau_a
  double since_accepted_s_{0.0};     // time from x_a to the previous sample
  int consecutive_rejections_{0};
  std::array<double, 3> recent_{};  // stage outputs before the median, newest last
  double last_output_{0.0};
  SampleOutcome last_outcome_{SampleOutcome::Ignored};
  std::uint64_t rejected_samples_{0};
  std::uint64_t restarts_{0};
};

// Runs the anti-spike stage, then an inner estimator on the cleaned position,
// and clamps the result to +-max_velocity (the physical maximum). When the
// stage restarts at a new level the inner estimator is reset there (the
// velocity across a discontinuity is meaningless) and the output is 0. An
// ignored sample (bad dt_s) repeats the last output.
class AntiSpikeEstimator final : public VelocityEstimator {
 public:
  // Throws std::invalid_argument for a null inner estimator or a bad config.
  AntiSpikeEstimator(const AntiSpikeConfig& config, std::unique_ptr<VelocityEstimator> inner);

  void reset(double position) noexcept override;
  double update(double position, double dt_s) noexcept override;
  const char* name() const noexcept override { return name_.c_str(); }  // "antispike+<inner>"

  const AntiSpikeFilter& filter() const noexcept { return filter_; }
  const VelocityEstimator& inner() const noexcept { return *inner_; }

 private:
  AntiSpikeFilter filter_;
  std::unique_ptr<VelocityEstimator> inner_;
  std::string name_;
  double last_velocity_{0.0};
};

}  // namespace gearshift::estimation
