#include "gearshift/stability/damping_identification.hpp"

#include <cmath>

namespace gearshift::stability {

GearDampingRegression::GearDampingRegression(std::size_t gears, double bin_m, std::size_t bins)
    : bin_m_(bin_m), bin_count_(bins), counts_(gears, 0) {
  bins_.resize(gears);
  for (auto& directions : bins_) {
    for (std::vector<Bin>& direction : directions) {
      direction.assign(bins, Bin{});
    }
  }
}

bool GearDampingRegression::add(std::size_t gear, double s_m, double v_m_s, double a_m_s2,
                                double force_n) {
  if (gear >= bins_.size() || !(std::abs(v_m_s) >= kMinSpeedMS) || !std::isfinite(a_m_s2) ||
      !std::isfinite(force_n) || !std::isfinite(s_m)) {
    return false;
  }
  const auto index =
      static_cast<long>(std::floor(s_m / bin_m_)) + static_cast<long>(bin_count_ / 2);
  if (index < 0 || index >= static_cast<long>(bin_count_)) {
    return false;
  }
  Bin& bin = bins_[gear][v_m_s > 0.0 ? 1 : 0][static_cast<std::size_t>(index)];
  const std::array<double, kColumns> x{s_m, v_m_s, a_m_s2, force_n};
  bin.n += 1.0;
  for (std::size_t i = 0; i < kColumns; ++i) {
    bin.sum[i] += x[i];
    for (std::size_t j = 0; j < kColumns; ++j) {
      bin.product[i][j] += x[i] * x[j];
    }
  }
  ++counts_[gear];
  return true;
}

GearDampingFit GearDampingRegression::fit(std::size_t gear) const {
  std::array<std::array<double, kColumns>, kColumns> pooled{};
  for (const std::vector<Bin>& direction : bins_.at(gear)) {
    for (const Bin& bin : direction) {
      if (bin.n < 4.0) {
        continue;
      }
      std::array<std::array<double, kColumns>, kColumns> c{};
      for (std::size_t i = 0; i < kColumns; ++i) {
        for (std::size_t j = 0; j < kColumns; ++j) {
          c[i][j] = bin.product[i][j] - bin.sum[i] * bin.sum[j] / bin.n;
        }
      }
      // A bin whose samples all sit at one position has no line: only its
      // mean is taken out.
      const double k = c[kS][kS] > 1e-12 * bin.n ? 1.0 / c[kS][kS] : 0.0;
      for (std::size_t i = kV; i < kColumns; ++i) {
        for (std::size_t j = kV; j < kColumns; ++j) {
          pooled[i][j] += c[i][j] - c[i][kS] * c[kS][j] * k;
        }
      }
    }
  }
  // The 2 x 2 normal equations for (slope on v, slope on a).
  const double det = pooled[kV][kV] * pooled[kA][kA] - pooled[kV][kA] * pooled[kV][kA];
  double slope_v = 0.0;
  double slope_a = 0.0;
  if (det > 1e-12 * pooled[kV][kV] * pooled[kA][kA] && det > 0.0) {
    slope_v = (pooled[kA][kA] * pooled[kV][kF] - pooled[kV][kA] * pooled[kA][kF]) / det;
    slope_a = (pooled[kV][kV] * pooled[kA][kF] - pooled[kV][kA] * pooled[kV][kF]) / det;
  } else if (pooled[kV][kV] > 0.0) {
    slope_v = pooled[kV][kF] / pooled[kV][kV];
  }
  const double explained = slope_v * pooled[kV][kF] + slope_a * pooled[kA][kF];
  GearDampingFit out;
  out.damping_n_s_per_m = slope_v;
  out.mass_kg = slope_a;
  out.r_squared = pooled[kF][kF] > 0.0 ? explained / pooled[kF][kF] : 0.0;
  out.samples = counts_.at(gear);
  return out;
}

}  // namespace gearshift::stability
