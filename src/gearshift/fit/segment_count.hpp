// Choosing the number of segments of a free-knot fit (docs/fitting.md,
// "Choosing the segment count"). A Schwarz (1978) criterion with the noise
// variance taken as known from the difference-based estimate (Rice 1984):
//
//   IC(K) = SSE_K / sigma^2 + p(K) ln n,   p(K) = (K + 1) + 2 (K - 1) = 3 K - 1
//
// K + 1 knot values, and each of the K - 1 interior knot positions counted
// as two parameters: a knot position chosen by search costs more degrees of
// freedom than a coefficient (Friedman 1991, "Multivariate adaptive
// regression splines", Ann. Stat. 19(1), sec. 3.6: 2 to 3 per knot). n is the
// number of points. Measured on pure noise over a line (docs/fitting.md):
// one interior knot at 1 parameter each picked a spurious knot in about 1
// case in 100, at 2 each in none of 120.
#pragma once

#include <cstddef>
#include <vector>

namespace gearshift::fit {

// p(K) above: parameters charged for a continuous K-segment fit.
std::size_t free_parameters(std::size_t segments) noexcept;

// IC(K) above. A sigma of 0 (noise-free data) is replaced by a floor of
// 1e-12 of the data's own scale `y_scale` so the criterion stays finite.
double segment_count_criterion(double sse, std::size_t segments, std::size_t points,
                               double noise_sigma, double y_scale) noexcept;

// Index of the smallest criterion among candidate fits given by their SSE and
// segment counts (same length, not empty); ties go to fewer segments.
std::size_t choose_segment_count(const std::vector<double>& sse,
                                 const std::vector<std::size_t>& segments, std::size_t points,
                                 double noise_sigma, double y_scale);

}  // namespace gearshift::fit
