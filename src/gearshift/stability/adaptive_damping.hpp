// Adaptive damping (thesis 5.7.2, table 5.5): a virtual damper whose
// coefficient depends on the engaged gear, each identified from a recording
// or a simulated run by a linear fit of delta-force against delta-velocity.
//   F = F_VE - B(context) v
#pragma once

#include <array>
#include <cstddef>
#include <span>

#include "gearshift/stability/axis_method.hpp"

namespace gearshift::stability {

inline constexpr std::size_t kMaxDampingContexts = 16;

struct AdaptiveDampingTable {
  double free_n_s_per_m{0.0};  // context -1: no gear engaged / not in contact
  std::array<double, kMaxDampingContexts> per_context_n_s_per_m{};
  double at(int context) const noexcept {
    if (context < 0 || static_cast<std::size_t>(context) >= kMaxDampingContexts) {
      return free_n_s_per_m;
    }
    return per_context_n_s_per_m[static_cast<std::size_t>(context)];
  }
};

class AdaptiveDamping final : public AxisMethod {
 public:
  explicit AdaptiveDamping(const AdaptiveDampingTable& table) noexcept : table_(table) {}
  void reset(double /*position_m*/) noexcept override { damping_ = 0.0; }
  double apply(const AxisSample& sample) noexcept override {
    damping_ = table_.at(sample.context);
    return sample.rendered_force_n - damping_ * sample.velocity_m_s;
  }
  const char* name() const noexcept override { return "adaptive"; }
  AxisMethodState state() const noexcept override { return {0.0, damping_, 0.0, damping_ != 0.0}; }
  const AdaptiveDampingTable& table() const noexcept { return table_; }

 private:
  AdaptiveDampingTable table_;
  double damping_{0.0};
};

// Least-squares line through the sample-to-sample differences,
//   dF_k = B dv_k + K dx_k + c,
// so a position-dependent force (a spring, a profile's slope) does not bias
// the damping. The thesis fitted dF against dv alone (table 5.5); with
// dx = 0 columns (or `with_position = false`) this reduces to that fit.
struct DampingFit {
  double damping_n_s_per_m{0.0};  // B: -slope, so a dissipative force gives B > 0
  double stiffness_n_per_m{0.0};  // -dF/dx part (0 when not fitted)
  double r_squared{0.0};
  std::size_t samples{0};
};

// Forces are those on the operator (the display's sign convention), so a
// damper F = -B v gives B > 0. Needs at least 3 samples, else samples = 0.
DampingFit fit_damping(std::span<const double> position_m, std::span<const double> velocity_m_s,
                       std::span<const double> force_n, bool with_position = true);

}  // namespace gearshift::stability
