#include "gearshift/gearbox/curve.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/random.hpp"

namespace gearshift::gearbox {
namespace {

constexpr double kExact = 1e-12;

Curve linear(std::vector<double> x, std::vector<double> y) {
  return Curve(std::move(x), std::move(y), Interpolation::Linear, "test");
}

Curve cubic(std::vector<double> x, std::vector<double> y) {
  return Curve(std::move(x), std::move(y), Interpolation::MonotoneCubic, "test");
}

// Monotone data whose secants jump by two orders of magnitude: an
// unconstrained cubic (average-of-secants tangents) dips and overshoots here.
const std::vector<double> kStepX = {0.0, 1.0, 2.0, 3.0, 4.0, 5.0};
const std::vector<double> kStepY = {0.0, 0.1, 0.2, 10.0, 10.1, 20.0};

// The shape of an engagement profile: detent, plateau, drop, pull-in.
const std::vector<double> kProfileX = {0.0,    0.0025, 0.006, 0.014, 0.0155, 0.016,
                                       0.0168, 0.018,  0.031, 0.034, 0.046,  0.05};
const std::vector<double> kProfileY = {0.0,  12.0, 3.0,  4.0,  15.0, 60.0,
                                       60.0, 18.0, 15.0, -8.0, -8.0, 0.0};

TEST(Curve, InterpolationNamesMatchTheFileFormat) {
  EXPECT_STREQ(to_string(Interpolation::Linear), "linear");
  EXPECT_STREQ(to_string(Interpolation::MonotoneCubic), "monotone-cubic");
}

TEST(Curve, LinearIsExactAtKnotsAndOnTheChordBetweenThem) {
  const Curve curve = linear({0.0, 1.0, 3.0}, {0.0, 2.0, -2.0});
  EXPECT_NEAR(curve(0.0), 0.0, kExact);
  EXPECT_NEAR(curve(1.0), 2.0, kExact);
  EXPECT_NEAR(curve(3.0), -2.0, kExact);
  EXPECT_NEAR(curve(0.5), 1.0, kExact);
  EXPECT_NEAR(curve(0.25), 0.5, kExact);
  EXPECT_NEAR(curve(2.0), 0.0, kExact);
  EXPECT_NEAR(curve(2.5), -1.0, kExact);
}

TEST(Curve, HoldsTheEndValuesOutsideTheKnots) {
  for (const Interpolation interpolation : {Interpolation::Linear, Interpolation::MonotoneCubic}) {
    const Curve curve({0.0, 1.0, 3.0}, {5.0, 2.0, -2.0}, interpolation, "test");
    EXPECT_EQ(curve(-1.0), 5.0);
    EXPECT_EQ(curve(-1e9), 5.0);
    EXPECT_EQ(curve(3.5), -2.0);
    EXPECT_EQ(curve(1e9), -2.0);
    EXPECT_EQ(curve.slope(-1.0), 0.0);
    EXPECT_EQ(curve.slope(4.0), 0.0);
    EXPECT_EQ(curve.min_x(), 0.0);
    EXPECT_EQ(curve.max_x(), 3.0);
  }
}

TEST(Curve, LinearSlopeIsTheSegmentSecant) {
  const Curve curve = linear({0.0, 1.0, 3.0}, {0.0, 2.0, -2.0});
  EXPECT_NEAR(curve.slope(0.5), 2.0, kExact);
  EXPECT_NEAR(curve.slope(2.0), -2.0, kExact);
  EXPECT_NEAR(curve.slope(2.9), -2.0, kExact);
}

TEST(Curve, EmptyCurveIsZero) {
  const Curve curve;
  EXPECT_TRUE(curve.empty());
  EXPECT_EQ(curve(0.3), 0.0);
  EXPECT_EQ(curve.slope(0.3), 0.0);
  EXPECT_EQ(curve.peak_abs(), 0.0);
}

TEST(Curve, MonotoneCubicPassesThroughEveryKnot) {
  const Curve curve = cubic(kProfileX, kProfileY);
  for (std::size_t i = 0; i < kProfileX.size(); ++i) {
    EXPECT_NEAR(curve(kProfileX[i]), kProfileY[i], 1e-9) << "knot " << i;
  }
}

TEST(Curve, MonotoneCubicIsMonotoneOnMonotoneData) {
  const Curve curve = cubic(kStepX, kStepY);
  const int samples = 20000;
  double previous = curve(kStepX.front());
  for (int i = 1; i <= samples; ++i) {
    const double x = kStepX.front() + (kStepX.back() - kStepX.front()) * i / samples;
    const double value = curve(x);
    ASSERT_GE(value, previous - kExact) << "at x = " << x;
    ASSERT_GE(curve.slope(x), -kExact) << "at x = " << x;
    previous = value;
  }
}

TEST(Curve, MonotoneCubicNeverLeavesTheRangeOfEachSegment) {
  // Between two knots the curve stays within their values: no overshoot of
  // a plateau, no undershoot of a valley (the profile has both).
  const Curve curve = cubic(kProfileX, kProfileY);
  for (std::size_t k = 0; k + 1 < kProfileX.size(); ++k) {
    const double low = std::min(kProfileY[k], kProfileY[k + 1]);
    const double high = std::max(kProfileY[k], kProfileY[k + 1]);
    for (int i = 0; i <= 200; ++i) {
      const double x = kProfileX[k] + (kProfileX[k + 1] - kProfileX[k]) * i / 200.0;
      const double value = curve(x);
      EXPECT_GE(value, low - 1e-9) << "segment " << k << " x " << x;
      EXPECT_LE(value, high + 1e-9) << "segment " << k << " x " << x;
    }
  }
}

TEST(Curve, MonotoneCubicKeepsAFlatSegmentExactlyFlat) {
  const Curve curve = cubic({0.0, 1.0, 2.0, 3.0}, {0.0, 10.0, 10.0, 0.0});
  for (int i = 0; i <= 100; ++i) {
    const double x = 1.0 + i / 100.0;
    EXPECT_NEAR(curve(x), 10.0, kExact) << "x " << x;
  }
}

TEST(Curve, MonotoneCubicIsContinuouslyDifferentiableAtTheKnots) {
  const Curve curve = cubic(kProfileX, kProfileY);
  for (std::size_t k = 1; k + 1 < kProfileX.size(); ++k) {
    const double x = kProfileX[k];
    // One-sided difference quotients of the values, from each neighbouring
    // segment: second derivatives here are below ~1e9 N/m^2, so with h ~ 1e-10 m
    // they differ by < 1 N/m unless the curve has a kink at the knot.
    const double h = 1e-6 * std::min(x - kProfileX[k - 1], kProfileX[k + 1] - x);
    const double left = (curve(x) - curve(x - h)) / h;
    const double right = (curve(x + h) - curve(x)) / h;
    EXPECT_NEAR(left, right, 1.0 + 1e-4 * std::abs(left)) << "knot " << k;
    EXPECT_NEAR(curve.slope(x - h), curve.slope(x + h), 1.0 + 1e-4 * std::abs(left))
        << "knot " << k;
  }
}

TEST(Curve, SlopeIsTheDerivativeOfTheCurve) {
  for (const Interpolation interpolation : {Interpolation::Linear, Interpolation::MonotoneCubic}) {
    const Curve curve(kProfileX, kProfileY, interpolation, "test");
    for (std::size_t k = 0; k + 1 < kProfileX.size(); ++k) {
      const double width = kProfileX[k + 1] - kProfileX[k];
      for (const double t : {0.2, 0.5, 0.8}) {
        const double x = kProfileX[k] + t * width;
        const double h = 1e-6 * width;
        const double numeric = (curve(x + h) - curve(x - h)) / (2.0 * h);
        EXPECT_NEAR(curve.slope(x), numeric, 1e-5 * (1.0 + std::abs(numeric)))
            << to_string(interpolation) << " segment " << k << " t " << t;
      }
    }
  }
}

TEST(Curve, PeakAbsIsTheLargestMagnitudeOverTheKnots) {
  EXPECT_EQ(linear({0.0, 1.0, 2.0}, {-80.0, 30.0, 12.0}).peak_abs(), 80.0);
  EXPECT_EQ(linear({0.0, 1.0, 2.0}, {-8.0, 30.0, 12.0}).peak_abs(), 30.0);
}

// The error names the key (curve key plus the array) and is one line.
void expect_rejected(const std::vector<double>& x, const std::vector<double>& y,
                     const std::string& expected_key, const std::string& expected_text) {
  for (const Interpolation interpolation : {Interpolation::Linear, Interpolation::MonotoneCubic}) {
    try {
      const Curve curve(x, y, interpolation, "gears[0].push");
      ADD_FAILURE() << "accepted, expected an error at " << expected_key;
    } catch (const InputError& error) {
      const std::string message = error.what();
      EXPECT_EQ(message.rfind(expected_key, 0), 0u) << message;
      EXPECT_NE(message.find(expected_text), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  }
}

TEST(Curve, RejectsFewerThanTwoKnots) {
  expect_rejected({0.0}, {1.0}, "gears[0].push.x_m", "at least 2 knots");
  expect_rejected({}, {}, "gears[0].push.x_m", "at least 2 knots");
}

TEST(Curve, RejectsKnotsThatDoNotStrictlyIncrease) {
  expect_rejected({0.0, 0.015, 0.012}, {0.0, 1.0, 2.0}, "gears[0].push.x_m", "strictly increasing");
  expect_rejected({0.0, 0.01, 0.01}, {0.0, 1.0, 2.0}, "gears[0].push.x_m", "strictly increasing");
}

TEST(Curve, RejectsNonFiniteValues) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  expect_rejected({0.0, nan, 2.0}, {0.0, 1.0, 2.0}, "gears[0].push.x_m[1]", "finite");
  expect_rejected({0.0, 1.0, 2.0}, {0.0, 1.0, nan}, "gears[0].push.force_n[2]", "finite");
  expect_rejected({0.0, 1.0, inf}, {0.0, 1.0, 2.0}, "gears[0].push.x_m[2]", "finite");
}

TEST(Curve, RejectsUnequalLengths) {
  expect_rejected({0.0, 1.0, 2.0}, {0.0, 1.0}, "gears[0].push", "equal lengths");
}

// Reference implementations written independently of the production code:
// a linear scan for the segment, and Fritsch & Carlson's tangents (1980,
// steps 1-5) computed per knot from scratch.
double reference_linear(const std::vector<double>& x, const std::vector<double>& y, double at) {
  if (at <= x.front()) {
    return y.front();
  }
  for (std::size_t k = 0; k + 1 < x.size(); ++k) {
    if (at <= x[k + 1]) {
      return y[k] + (y[k + 1] - y[k]) * (at - x[k]) / (x[k + 1] - x[k]);
    }
  }
  return y.back();
}

std::vector<double> reference_tangents(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  std::vector<double> d(n - 1);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    d[k] = (y[k + 1] - y[k]) / (x[k + 1] - x[k]);
  }
  std::vector<double> m(n);
  for (std::size_t k = 0; k < n; ++k) {
    if (k == 0) {
      m[k] = d[0];
    } else if (k == n - 1) {
      m[k] = d[n - 2];
    } else if ((d[k - 1] > 0.0 && d[k] > 0.0) || (d[k - 1] < 0.0 && d[k] < 0.0)) {
      m[k] = (d[k - 1] + d[k]) / 2.0;
    } else {
      m[k] = 0.0;
    }
  }
  for (std::size_t k = 0; k + 1 < n; ++k) {
    if (d[k] == 0.0) {
      m[k] = 0.0;
      m[k + 1] = 0.0;
    } else {
      const double a = m[k] / d[k];
      const double b = m[k + 1] / d[k];
      if (a * a + b * b > 9.0) {
        const double tau = 3.0 / std::hypot(a, b);
        m[k] = tau * a * d[k];
        m[k + 1] = tau * b * d[k];
      }
    }
  }
  return m;
}

double reference_cubic(const std::vector<double>& x, const std::vector<double>& y,
                       const std::vector<double>& m, double at) {
  if (at <= x.front()) {
    return y.front();
  }
  if (at >= x.back()) {
    return y.back();
  }
  std::size_t k = 0;
  while (at > x[k + 1]) {
    ++k;
  }
  const double h = x[k + 1] - x[k];
  const double t = (at - x[k]) / h;
  // Hermite form written as nested products rather than basis polynomials.
  const double a = y[k];
  const double b = h * m[k];
  const double c = 3.0 * (y[k + 1] - y[k]) - h * (2.0 * m[k] + m[k + 1]);
  const double d = 2.0 * (y[k] - y[k + 1]) + h * (m[k] + m[k + 1]);
  return a + t * (b + t * (c + t * d));
}

TEST(Curve, RandomPointsAgreeWithANaiveReference) {
  Random random(20261212);
  // Random knots with random gaps, values of either sign, plus one flat run.
  std::vector<double> x = {-0.01};
  std::vector<double> y = {0.0};
  for (int i = 0; i < 25; ++i) {
    x.push_back(x.back() + random.uniform(1e-4, 5e-3));
    y.push_back(i == 10 || i == 11 ? y.back() : random.uniform(-100.0, 100.0));
  }
  const Curve linear_curve = linear(x, y);
  const Curve cubic_curve = cubic(x, y);
  const std::vector<double> tangents = reference_tangents(x, y);
  int checked = 0;
  for (int i = 0; i < 100000; ++i) {
    const double at = random.uniform(x.front() - 0.01, x.back() + 0.01);
    const double want_linear = reference_linear(x, y, at);
    const double want_cubic = reference_cubic(x, y, tangents, at);
    if (std::abs(linear_curve(at) - want_linear) > 1e-9 ||
        std::abs(cubic_curve(at) - want_cubic) > 1e-9) {
      ADD_FAILURE() << "at x = " << at << ": linear " << linear_curve(at) << " vs " << want_linear
                    << ", cubic " << cubic_curve(at) << " vs " << want_cubic;
      break;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 100000);
}

}  // namespace
}  // namespace gearshift::gearbox
