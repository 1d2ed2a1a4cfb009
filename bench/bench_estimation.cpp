// Cost of one velocity-estimator update(), in ns, for each spec the command
// line offers, at the sizes the thesis used (n = 25, thesis 4.2.2.5).
//  - Swing: a quantized 1.5 Hz, 0.3 rad swing at 1 kHz (typical motion; the
//    FOAW window adapts between a few samples and n_max).
//  - Ramp: constant velocity, where the band test passes for every window up
//    to n_max: the worst case of FOAW's O(n_max^2) search, the figure that
//    matters for the tick budget.
// No main(): linked into gearshift_bench next to bench_simulation.cpp.
#include <cmath>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "gearshift/core/constants.hpp"
#include "gearshift/estimation/estimator_factory.hpp"
#include "gearshift/estimation/velocity_estimator.hpp"

namespace {

constexpr double kCount = 1e-4;  // rad per count (assumption, as in tests/estimation)
constexpr double kPeriodS = 1e-3;
constexpr std::size_t kSamples = 4096;

enum class Motion { Swing, Ramp };

std::vector<double> positions(Motion motion) {
  std::vector<double> out;
  out.reserve(kSamples);
  for (std::size_t k = 0; k < kSamples; ++k) {
    const double t = static_cast<double>(k) * kPeriodS;
    const double x = motion == Motion::Swing
                         ? 0.3 * std::sin(gearshift::kTwoPi * 1.5 * t)
                         : 0.77 * t;  // stays far from any counter limit over 4 s
    out.push_back(kCount * std::floor(x / kCount));
  }
  return out;
}

void Update(benchmark::State& state, const std::string& spec, Motion motion) {
  gearshift::estimation::EstimatorConfig config =
      gearshift::estimation::parse_estimator_spec(spec, "bench", kCount);
  if (config.anti_spike) {
    config.max_velocity = 10.0;        // assumption: physical maxima of a gear lever
    config.max_acceleration = 2000.0;  // ditto
  }
  const std::unique_ptr<gearshift::estimation::VelocityEstimator> estimator =
      gearshift::estimation::make_velocity_estimator(config);
  const std::vector<double> samples = positions(motion);
  estimator->reset(samples.front());
  std::size_t k = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(estimator->update(samples[k], kPeriodS));
    if (++k == samples.size()) {  // restart the record (one O(1) reset per 4095 updates)
      k = 1;
      estimator->reset(samples.front());
    }
  }
  state.SetLabel(estimator->name());
}

BENCHMARK_CAPTURE(Update, bd_swing, std::string("bd"), Motion::Swing);
BENCHMARK_CAPTURE(Update, foaw_end_n25_swing, std::string("foaw-end:n=25"), Motion::Swing);
BENCHMARK_CAPTURE(Update, foaw_best_n25_swing, std::string("foaw-best:n=25"), Motion::Swing);
BENCHMARK_CAPTURE(Update, antispike_foaw_best_n25_swing, std::string("antispike+foaw-best:n=25"),
                  Motion::Swing);
BENCHMARK_CAPTURE(Update, foaw_end_n25_ramp, std::string("foaw-end:n=25"), Motion::Ramp);
BENCHMARK_CAPTURE(Update, foaw_best_n25_ramp, std::string("foaw-best:n=25"), Motion::Ramp);
BENCHMARK_CAPTURE(Update, antispike_foaw_best_n25_ramp, std::string("antispike+foaw-best:n=25"),
                  Motion::Ramp);

}  // namespace
