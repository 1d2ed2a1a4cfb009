// Memory-Based Passivation Approach for one axis (Ryu & Yoon; thesis 3.1.4,
// 5.7.3; the reconstruction is in docs/stability.md), in two forms:
//
//  "mbpa"  pointwise: while pressing into the VE force, remember for every
//          memory cell crossed the force the drive actually held; while
//          releasing, display at most the force remembered for the current
//          cell, |F(n)| <= M[i(n)]. Exact when the knob crosses at most one
//          cell per sample (the original needs ~100 kHz).
//  "mmbpa" modified for 1-4 kHz: the release energy is bounded cumulatively,
//          sum_release |F_held| |dx| <= integral of M over the cells crossed,
//          tolerating many cells per sample. The command for the next
//          interval may spend the unspent budget plus the memory of the
//          cells the knob is predicted to cross while it is held:
//            |F(n)| <= (budget + integral_pred M - in flight) / (|v| T)
//          over the cells the knob is predicted to cross until the command
//          has been held, less what the d commands already sent will spend;
//          and never more than the contact's real energy (held force times
//          measured motion, in less out) can pay for.
//
// A contact starts where the VE force becomes non-zero and ends where it
// vanishes or changes sign; the memory is cleared then. The press branch is
// never changed. Penetration is measured from the contact's start along the
// direction the VE force opposes.
#pragma once

#include <array>
#include <cstddef>

#include "gearshift/stability/axis_method.hpp"

namespace gearshift::stability {

struct MbpaParams {
  bool modified{true};                 // false: pointwise "mbpa"; true: "mmbpa"
  double cell_width_m{5.0e-6};         // memory cell, >= the encoder resolution
  double contact_threshold_n{1.0e-6};  // |F_VE| below this is no contact
  int delay_cycles{0};                 // device command delay, for the prediction
  double velocity_floor_m_s{1.0e-4};   // below this the pointwise bound applies
  // Press and release switch only when the depth turns by more than this:
  // the measured position's noise (a few counts) must not flip the branch
  // (the factory uses at least 16 counts, 8 x the presets' 2 counts rms).
  double deadband_m{2.0e-6};
};

class Mbpa final : public AxisMethod {
 public:
  static constexpr std::size_t kCells = 8192;  // 41 mm of penetration at 5 um

  explicit Mbpa(const MbpaParams& params) noexcept;
  void reset(double position_m) noexcept override;
  double apply(const AxisSample& sample) noexcept override;
  const char* name() const noexcept override { return params_.modified ? "mmbpa" : "mbpa"; }
  AxisMethodState state() const noexcept override;

  const MbpaParams& params() const noexcept { return params_; }
  bool in_contact() const noexcept { return in_contact_; }
  // Remembered press force of the cell containing penetration depth_m.
  double memory_n(double depth_m) const noexcept;
  double release_budget_j() const noexcept { return budget_j_; }

 private:
  std::size_t cell_of(double depth_m) const noexcept;
  // Integral of M over [from_m, to_m] of penetration depth, from_m <= to_m.
  double memory_integral(double from_m, double to_m) const noexcept;
  void clear() noexcept;
  // Records the displayed magnitude and returns the signed force.
  double finish(double output, double magnitude) noexcept;

  MbpaParams params_;
  std::array<double, kCells> memory_n_{};
  std::size_t deepest_cell_{0};  // highest cell written in this contact
  bool in_contact_{false};
  double direction_{1.0};  // +1: penetration grows with the axis coordinate
  double origin_m_{0.0};
  double previous_position_m_{0.0};
  double previous_depth_m_{0.0};
  double budget_j_{0.0};
  bool pressing_{true};
  double turning_depth_m_{0.0};               // extreme depth of the current branch
  double press_front_m_{0.0};                 // deepest point of this press
  std::size_t written_through_{0};            // cells below this one are written in this press
  std::array<double, 17> recent_output_n_{};  // |F| sent, newest first (in flight)
  double tank_j_{0.0};  // this contact's energy: operator's work in less the drive's out
  double bound_n_{0.0};
  bool limited_{false};
};

}  // namespace gearshift::stability
