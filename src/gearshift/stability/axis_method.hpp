// One axis of the port between the device and the virtual environment (VE),
// seen once per control sample. Every stability method (docs/stability.md)
// is an AxisMethod; the 2-D StabilityFilter runs one per knob axis, so the
// method can differ between selection and engagement.
//
// Sign convention (Hannaford & Ryu 2002, restated for impedance display;
// docs/stability.md): forces are those the display applies to the operator's hand at
// the knob. Over one sample the display does work W = F_held * dx on the
// operator; the port absorbs energy when W < 0. A passive spring rendered
// ideally gives sum(-F_held * dx) = K x^2 / 2 >= 0.
#pragma once

namespace gearshift::stability {

struct AxisSample {
  double position_m{0.0};        // measured (quantized) knob coordinate on this axis
  double velocity_m_s{0.0};      // estimated knob velocity on this axis
  double rendered_force_n{0.0};  // F_VE(n): what the virtual environment asks for
  // Force actually displayed over the interval that just ended, i.e. the
  // command the drive held while the knob moved from the previous sample to
  // this one (already delayed by the device's command latency).
  double held_force_n{0.0};
  double dt_s{0.001};
  int context{-1};  // engaged gear index (-1: none / free); adaptive damping keys on it
};

// What a method did on the last sample, for telemetry and tests.
struct AxisMethodState {
  double observed_energy_j{0.0};  // passivity observer / tank (0 if the method has none)
  double added_damping_n_s_per_m{0.0};
  double force_bound_n{0.0};  // |F| bound in effect (0: unbounded)
  bool active{false};         // the method changed the force this sample
};

class AxisMethod {
 public:
  virtual ~AxisMethod() = default;
  // Forget all memory; the knob is at position_m (after enable or reset).
  virtual void reset(double position_m) noexcept = 0;
  // Returns the force to display for the coming interval.
  virtual double apply(const AxisSample& sample) noexcept = 0;
  virtual const char* name() const noexcept = 0;
  virtual AxisMethodState state() const noexcept { return {}; }
};

// "none": plain virtual coupling, F = F_VE.
class NoMethod final : public AxisMethod {
 public:
  void reset(double /*position_m*/) noexcept override {}
  double apply(const AxisSample& sample) noexcept override { return sample.rendered_force_n; }
  const char* name() const noexcept override { return "none"; }
};

// "fixed": a constant virtual damping, F = F_VE - B v (thesis 5.7.1).
class FixedDamping final : public AxisMethod {
 public:
  explicit FixedDamping(double damping_n_s_per_m) noexcept : damping_(damping_n_s_per_m) {}
  void reset(double /*position_m*/) noexcept override {}
  double apply(const AxisSample& sample) noexcept override {
    return sample.rendered_force_n - damping_ * sample.velocity_m_s;
  }
  const char* name() const noexcept override { return "fixed"; }
  AxisMethodState state() const noexcept override { return {0.0, damping_, 0.0, damping_ != 0.0}; }

 private:
  double damping_;
};

}  // namespace gearshift::stability
