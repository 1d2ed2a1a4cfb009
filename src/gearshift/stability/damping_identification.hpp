// The per-gear damping of the adaptive method (thesis 5.7.2, table 5.5:
// the fit of force differences against velocity differences between
// passes), from samples of shifts: the simulated operator's
// (session::identify_gear_damping) or a recording's
// (extract::identify_damping_from_recordings).
//
// Samples are binned per gear, per direction of travel and by position
// along the gate: within one bin the gearbox's force is the same on every
// pass, so what differs with the velocity between passes is the damping,
// and what differs with the acceleration is the mass the hand moves. Least
// squares with one line in position per bin: dF = B dv + m da about each
// bin's force-position line (which takes out the profile's slope inside a
// bin: a synchronizer ramp rises ~200 N over 2 mm and would otherwise count
// as force "explained" by whichever pass was faster there). v, a and F are
// each taken as residuals of their regression on s within the bin
// (Frisch-Waugh), then pooled over the bins. Off the tick (allocates).
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace gearshift::stability {

struct GearDampingFit {
  double damping_n_s_per_m{0.0};  // B: force per velocity along the gate
  double mass_kg{0.0};            // the acceleration's column: the mass the hand moves
  double r_squared{0.0};          // of the force differences the fit explains
  std::size_t samples{0};
};

class GearDampingRegression {
 public:
  // `gears` contexts; bins of `bin_m` over +-bins/2 of them around s = 0.
  explicit GearDampingRegression(std::size_t gears, double bin_m = 0.002, std::size_t bins = 64);

  // One sample of gear `gear` at position s along the gate, its velocity
  // and acceleration there and the operator's force along the gate (the
  // force that pushes the knob, positive along +s). Samples outside the
  // bins or slower than min_speed are left out; returns whether it counts.
  bool add(std::size_t gear, double s_m, double v_m_s, double a_m_s2, double force_n);

  GearDampingFit fit(std::size_t gear) const;
  std::size_t gears() const noexcept { return bins_.size(); }

  // Slower than this the knob is held (a blocker, a detent, the operator's
  // turn), not passed: no velocity difference to learn from.
  static constexpr double kMinSpeedMS = 0.01;

 private:
  enum Column : std::size_t { kS, kV, kA, kF, kColumns };
  struct Bin {
    double n{0.0};
    std::array<double, kColumns> sum{};
    std::array<std::array<double, kColumns>, kColumns> product{};
  };
  double bin_m_;
  std::size_t bin_count_;
  // [gear][direction][bin]
  std::vector<std::array<std::vector<Bin>, 2>> bins_;
  std::vector<std::size_t> counts_;
};

}  // namespace gearshift::stability
