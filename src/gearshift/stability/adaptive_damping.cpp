#include "gearshift/stability/adaptive_damping.hpp"

#include <algorithm>
#include <cmath>

namespace gearshift::stability {

namespace {

// Solves the symmetric 3x3 (or 2x2) normal equations by Gaussian elimination
// with partial pivoting. Returns false when singular.
bool solve(std::array<std::array<double, 4>, 3>& m, std::size_t n, std::array<double, 3>& x) {
  for (std::size_t col = 0; col < n; ++col) {
    std::size_t pivot = col;
    for (std::size_t row = col + 1; row < n; ++row) {
      if (std::fabs(m[row][col]) > std::fabs(m[pivot][col])) {
        pivot = row;
      }
    }
    if (std::fabs(m[pivot][col]) < 1e-300) {
      return false;
    }
    std::swap(m[col], m[pivot]);
    for (std::size_t row = 0; row < n; ++row) {
      if (row == col) {
        continue;
      }
      const double factor = m[row][col] / m[col][col];
      for (std::size_t k = col; k <= n; ++k) {
        m[row][k] -= factor * m[col][k];
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = m[i][n] / m[i][i];
  }
  return true;
}

}  // namespace

DampingFit fit_damping(std::span<const double> position_m, std::span<const double> velocity_m_s,
                       std::span<const double> force_n, bool with_position) {
  DampingFit fit;
  const std::size_t count = std::min({position_m.size(), velocity_m_s.size(), force_n.size()});
  if (count < 4) {
    return fit;
  }
  // Regressors: dv, [dx], 1. Centre them for conditioning.
  const std::size_t n = with_position ? 3 : 2;
  const std::size_t rows = count - 1;
  double mean_dv = 0.0;
  double mean_dx = 0.0;
  double mean_df = 0.0;
  for (std::size_t k = 1; k < count; ++k) {
    mean_dv += velocity_m_s[k] - velocity_m_s[k - 1];
    mean_dx += position_m[k] - position_m[k - 1];
    mean_df += force_n[k] - force_n[k - 1];
  }
  mean_dv /= static_cast<double>(rows);
  mean_dx /= static_cast<double>(rows);
  mean_df /= static_cast<double>(rows);
  std::array<std::array<double, 4>, 3> normal{};
  double total = 0.0;
  for (std::size_t k = 1; k < count; ++k) {
    const double dv = velocity_m_s[k] - velocity_m_s[k - 1] - mean_dv;
    const double dx = position_m[k] - position_m[k - 1] - mean_dx;
    const double df = force_n[k] - force_n[k - 1] - mean_df;
    const std::array<double, 2> r{dv, dx};
    const std::size_t m = n - 1;  // centred: the intercept drops out
    for (std::size_t i = 0; i < m; ++i) {
      for (std::size_t j = 0; j < m; ++j) {
        normal[i][j] += r[i] * r[j];
      }
      normal[i][m] += r[i] * df;
    }
    total += df * df;
  }
  const std::size_t m = n - 1;
  std::array<double, 3> x{};
  if (!solve(normal, m, x)) {
    return fit;
  }
  double residual = 0.0;
  for (std::size_t k = 1; k < count; ++k) {
    const double dv = velocity_m_s[k] - velocity_m_s[k - 1] - mean_dv;
    const double dx = position_m[k] - position_m[k - 1] - mean_dx;
    const double df = force_n[k] - force_n[k - 1] - mean_df;
    const double predicted = x[0] * dv + (with_position ? x[1] * dx : 0.0);
    residual += (df - predicted) * (df - predicted);
  }
  fit.damping_n_s_per_m = -x[0];
  fit.stiffness_n_per_m = with_position ? -x[1] : 0.0;
  fit.r_squared = total > 0.0 ? 1.0 - residual / total : 0.0;
  fit.samples = rows;
  return fit;
}

}  // namespace gearshift::stability
