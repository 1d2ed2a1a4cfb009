// Velocity estimation from sampled, quantized positions. One instance per
// channel (joint). Issue-level choice: backward difference is the baseline;
// anti-spike and FOAW estimators plug in behind the same interface.
#pragma once

namespace gearshift::estimation {

class VelocityEstimator {
 public:
  virtual ~VelocityEstimator() = default;
  // Restart from a known position at rest (after enable or a reset).
  virtual void reset(double position) noexcept = 0;
  // New sample taken dt_s after the previous one; returns the velocity estimate.
  virtual double update(double position, double dt_s) noexcept = 0;
  virtual const char* name() const noexcept = 0;
};

// v_k = (x_k - x_{k-1}) / T.
class BackwardDifference final : public VelocityEstimator {
 public:
  void reset(double position) noexcept override {
    previous_ = position;
    primed_ = true;
  }
  double update(double position, double dt_s) noexcept override {
    const double velocity = (primed_ && dt_s > 0.0) ? (position - previous_) / dt_s : 0.0;
    previous_ = position;
    primed_ = true;
    return velocity;
  }
  const char* name() const noexcept override { return "backward-difference"; }

 private:
  double previous_{0.0};
  bool primed_{false};
};

}  // namespace gearshift::estimation
