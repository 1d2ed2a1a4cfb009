// Validation of numeric configuration fields for the stability analyses: an
// InputError naming the field and what was expected. Off the tick only.
#pragma once

#include <cmath>
#include <string>

#include "gearshift/core/input_error.hpp"

namespace gearshift::stability::detail {

inline void require_finite(double value, const char* field) {
  if (!std::isfinite(value)) {
    throw InputError(field, "must be a finite number, got " + std::to_string(value));
  }
}

inline void require_non_negative(double value, const char* field) {
  require_finite(value, field);
  if (value < 0.0) {
    throw InputError(field, "must be >= 0, got " + std::to_string(value));
  }
}

inline void require_positive(double value, const char* field) {
  require_finite(value, field);
  if (value <= 0.0) {
    throw InputError(field, "must be > 0, got " + std::to_string(value));
  }
}

inline void require_int_range(int value, int lo, int hi, const char* field) {
  if (value < lo || value > hi) {
    throw InputError(field, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                                "], got " + std::to_string(value));
  }
}

}  // namespace gearshift::stability::detail
