#pragma once

#include <numbers>

namespace gearshift {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;
// Standard gravity, ISO 80000-3 / CGPM 1901.
inline constexpr double kStandardGravity_m_s2 = 9.80665;

}  // namespace gearshift
