// First-Order Adaptive Windowing (FOAW) velocity estimation:
// F. Janabi-Sharifi, V. Hayward, C.-S. J. Chen, "Discrete-time adaptive
// windowing for velocity estimation", IEEE Trans. Control Systems Technology
// 8(6):1003-1009, 2000 (thesis 4.2.2.5; docs/stability.md).
//
// At sample k the estimator tries windows n = 1, 2, ..., n_max (the last n + 1
// samples), fits a straight line L_n to each and keeps the slope of the largest
// n for which every sample of the window lies inside the uncertainty band
// |y_{k-i} - L_n(t_{k-i})| <= d. The search stops at the first n that fails
// (windows below n_min are accepted without the test). n = 1 is plain backward
// difference, so the estimate never has less resolution than that.
//
//  - End fit: L_n passes through y_k and y_{k-n}; slope (y_k - y_{k-n}) / (t_k - t_{k-n});
//    the band is tested on the samples strictly inside the window.
//  - Best fit: L_n is the full least-squares line (slope AND intercept) through
//    y_k ... y_{k-n}, and the band is tested on all n + 1 samples. This is the
//    paper's definition as Kikuuwe's reference implementation
//    (kikuuwe/Best-fit-FOAW) reads it. The default: the full line gives the
//    longer windows and lower noise; the price is more lag under acceleration
//    than end fit.
//  - Anchored fit (`foaw-anchored`): the line passes through the newest
//    sample y_k with the least-squares slope b_n of the n + 1 samples, and
//    the band is tested on the older samples y_{k-1} ... y_{k-n} (the newest
//    lies on the line). That is how the paper's best-fit FOAW is published
//    and implemented in the open (radarsat1/FOAW, oliverlee/phobos), for
//    results that compare with theirs. It is not the default: a line forced
//    through the newest, noisy sample carries that sample's error into
//    every residual, and its sag under acceleration is the chord's, so its
//    windows come out like end fit's (measured at 1 kHz, Delta = 1e-4 rad:
//    0.64-0.86 of sqrt(8 d / |a|) / T, end fit 0.67-0.89, full line 0.99-1.22).
//  Both least-squares fits take, with uniform T, the paper's slope
//      b_n = [n sum_{i=0..n} y_{k-i} - 2 sum_{i=0..n} i y_{k-i}] / (T n(n+1)(n+2)/6);
//    here it is computed from the actual sample times, so it also holds when
//    dt_s varies.
//
// Noise bound d (position units): the band half-width of the test above. For a
// quantized encoder use one count (d = resolution) with floor or rounding
// quantization alike: the quantization error of any sample differs from that of
// any other by less than one count, which is what a residual from a line through
// noisy samples sees. The paper's ||e||_inf (half a count with rounding) makes
// the band half that wide and the end-fit window collapses even at constant
// velocity (tests/estimation/foaw_test.cpp; best fit suffers much less).
//
// Both fits estimate the velocity at the window centre: lag ~ nT/2, bias ~ a n T / 2
// under acceleration a. At constant acceleration the window settles where the
// chord's sag |a| (nT)^2 / 8 reaches the band, so nT ~ sqrt(8 d / |a|)
// (a derivation, not a figure of the paper; docs/stability.md).
//
// A residual of exactly d counts as inside (a 1e-9 relative margin absorbs the
// rounding of the subtraction; quantized data hit |residual| = d often).
//
// Real-time: fixed-size ring buffer, no allocation, noexcept, bounded work:
// about n_max^2 / 2 residual evaluations when every window passes (constant
// velocity, the worst case; ~2,100 at n_max = 64, ~330 at 25).
#pragma once

#include <array>
#include <cstddef>

#include "gearshift/estimation/velocity_estimator.hpp"

namespace gearshift::estimation {

// Compile-time capacity: the largest n_max (the buffer holds n_max + 1 samples).
inline constexpr std::size_t kFoawMaxWindow = 64;

enum class FoawFit { EndFit, BestFit, AnchoredFit };

struct FoawConfig {
  FoawFit fit{FoawFit::BestFit};
  std::size_t max_window{20};  // n_max, 1..kFoawMaxWindow (thesis: 20-25)
  std::size_t min_window{1};   // n_min, 1..max_window
  double noise_bound{0.0};     // d, position units, > 0 (one encoder count)
};

class FoawEstimator final : public VelocityEstimator {
 public:
  // Throws std::invalid_argument for a configuration outside the ranges above
  // (specs from users are validated earlier, estimation/estimator_factory.hpp).
  explicit FoawEstimator(const FoawConfig& config);

  void reset(double position) noexcept override;
  // A sample with a non-finite position or a non-positive / non-finite dt_s is
  // ignored (not stored); the previous estimate is returned.
  double update(double position, double dt_s) noexcept override;
  const char* name() const noexcept override;

  const FoawConfig& config() const noexcept { return config_; }
  // The window n used for the last returned estimate (0 before two samples).
  std::size_t last_window() const noexcept { return last_window_; }

 private:
  static constexpr std::size_t kBufferSize = kFoawMaxWindow + 1;

  // Slope and window for the newest `available` + 1 samples, given relative to
  // the newest one: offsets[i] = y_{k-i} - y_k, times[i] = t_{k-i} - t_k (<= 0).
  struct Fit {
    double velocity;
    std::size_t window;
  };
  Fit end_fit(const std::array<double, kBufferSize>& offsets,
              const std::array<double, kBufferSize>& times, std::size_t available) const noexcept;
  // The least-squares slope; the line through the samples' centroid (best
  // fit) or through the newest sample (anchored fit).
  Fit least_squares_fit(const std::array<double, kBufferSize>& offsets,
                        const std::array<double, kBufferSize>& times, std::size_t available,
                        bool anchored) const noexcept;

  double band_limit() const noexcept;

  FoawConfig config_;
  std::array<double, kBufferSize> positions_{};  // ring buffer, newest at head_
  std::array<double, kBufferSize> periods_s_{};  // time from the previous sample to this one
  std::size_t head_{0};
  std::size_t count_{0};  // samples stored, <= kBufferSize
  std::size_t last_window_{0};
  double last_velocity_{0.0};
};

}  // namespace gearshift::estimation
