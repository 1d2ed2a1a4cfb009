// Cost of the free-knot fit (the target of docs/fitting.md: 2000 noisy points,
// every segment count 1..12, polish on, under 100 ms on one core).
//  - Profile: a five-knot engagement-like force profile (detent, drop,
//    synchronizer rise, fall) with 1.5 N Gaussian noise, the recorder's
//    force noise (docs/recorder.md).
//  - PureNoise: the same noise on a flat line, where many knot sets are
//    nearly as good and the programme's pruning has the least grip (the
//    slowest case we know of).
//  - MonotoneCubic: the profile refitted with the monotone cubic shape.
// No main(): linked into gearshift_bench next to bench_simulation.cpp.
#include <cstddef>
#include <vector>

#include <benchmark/benchmark.h>

#include "gearshift/core/random.hpp"
#include "gearshift/fit/monotone_cubic_fit.hpp"
#include "gearshift/fit/piecewise_linear_fit.hpp"

namespace {

constexpr std::size_t kPoints = 2000;
constexpr double kForceNoiseN = 1.5;  // the recorder's force noise (docs/recorder.md)

enum class Shape { Profile, PureNoise };

struct Points {
  std::vector<double> x;
  std::vector<double> y;
};

Points points(Shape shape) {
  gearshift::fit::PiecewiseLinearFit truth;
  truth.knots_x = {-0.02, 0.004, 0.011, 0.018, 0.03};  // m (assumption: a typical push branch)
  truth.knots_y = {5.0, 40.0, 12.0, 60.0, 20.0};       // N
  gearshift::Random random(2026);
  Points p;
  for (std::size_t i = 0; i < kPoints; ++i) {
    const double x = random.uniform(-0.02, 0.03);
    p.x.push_back(x);
    p.y.push_back((shape == Shape::Profile ? truth(x) : 20.0) + kForceNoiseN * random.normal());
  }
  return p;
}

void FitPiecewiseLinear(benchmark::State& state, Shape shape) {
  const Points p = points(shape);
  gearshift::fit::FitOptions options;
  options.min_segments = 1;
  options.max_segments = 12;
  options.polish = true;
  for (auto _ : state) {
    benchmark::DoNotOptimize(gearshift::fit::fit_piecewise_linear(p.x, p.y, options));
  }
}

void FitMonotoneCubic(benchmark::State& state) {
  const Points p = points(Shape::Profile);
  gearshift::fit::FitOptions options;
  options.max_segments = 12;
  for (auto _ : state) {
    benchmark::DoNotOptimize(gearshift::fit::fit_monotone_cubic(p.x, p.y, options));
  }
}

}  // namespace

BENCHMARK_CAPTURE(FitPiecewiseLinear, profile_2000_points_1_to_12, Shape::Profile)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(FitPiecewiseLinear, pure_noise_2000_points_1_to_12, Shape::PureNoise)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(FitMonotoneCubic)->Unit(benchmark::kMillisecond);
