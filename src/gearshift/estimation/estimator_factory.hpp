// Velocity estimators by name, as the command line spells them:
//
//   [antispike+]NAME[:key=value[,key=value...]]
//
//   bd          backward difference (v = (x_k - x_{k-1}) / T)
//   foaw-end    FOAW, end-fit line            (estimation/foaw.hpp)
//   foaw-best   FOAW, least-squares line      (estimation/foaw.hpp)
//   foaw-anchored  FOAW, least-squares slope through the newest sample,
//               as the paper's best fit is published (estimation/foaw.hpp)
//   antispike+  prefix: wrap correction, rejection of physically impossible
//               jumps and median-of-3 before the estimator, output clamped to
//               +-vmax (estimation/anti_spike.hpp)
//
// Keys (no spaces; each at most once):
//   n=INT      FOAW n_max, 1..64                       (foaw-* only; default 20)
//   nmin=INT   FOAW n_min, 1..n                        (foaw-* only; default 1)
//   d=COUNTS   noise bound in encoder counts, (0, 1000]  (foaw-* or antispike+; default 1)
//   vmax=V     physical maximum velocity, position units/s, (0, 1000]     (antispike+ only)
//   amax=A     physical maximum acceleration, position units/s^2, (0, 1e6] (antispike+ only)
//   wrap=COUNTS  encoder counter modulus in counts, (0, 2^32] (antispike+ only; default: off)
//
// vmax and amax default to infinity (no limit) when not given; the caller
// supplies the device's physical maxima then. d and wrap are counts and are
// multiplied by the resolution (the position of one count) when parsed.
//
// Examples: bd   foaw-best   foaw-end:n=25   antispike+foaw-best:n=25,d=6
//           antispike+bd:vmax=20,amax=5000,wrap=65536
#pragma once

#include <cstddef>
#include <limits>
#include <memory>
#include <string_view>

#include "gearshift/estimation/velocity_estimator.hpp"

namespace gearshift::estimation {

enum class EstimatorKind { BackwardDifference, FoawEndFit, FoawBestFit, FoawAnchoredFit };

// The syntax above in one line, for error messages and --help.
inline constexpr std::string_view kEstimatorSpecSyntax =
    "[antispike+]bd|foaw-end|foaw-best|foaw-anchored[:key=value,...] with keys n (1..64), "
    "nmin (1..n), "
    "d (counts, (0, 1000]), vmax ((0, 1000]), amax ((0, 1e6]), wrap (counts, (0, 2^32])";

struct EstimatorConfig {
  EstimatorKind kind{EstimatorKind::BackwardDifference};
  bool anti_spike{false};
  std::size_t n_max{20};
  std::size_t n_min{1};
  double noise_bound{0.0};  // d, position units (parse: counts * resolution)
  double max_velocity{std::numeric_limits<double>::infinity()};      // position units/s
  double max_acceleration{std::numeric_limits<double>::infinity()};  // position units/s^2
  double wrap_modulus{0.0};                                          // position units; 0 = off
};

// Throws std::invalid_argument for a configuration the estimators reject
// (e.g. a FOAW without a positive noise bound).
std::unique_ptr<VelocityEstimator> make_velocity_estimator(const EstimatorConfig& config);

// Parses a spec (grammar above). resolution: the position of one encoder count,
// > 0 (std::invalid_argument otherwise). A bad spec throws
// gearshift::InputError(where, ...) naming the spec and what was expected.
EstimatorConfig parse_estimator_spec(std::string_view spec, std::string_view where,
                                     double resolution);

}  // namespace gearshift::estimation
