// How many runs a randomized test makes. The optimized build (`make
// test-release`) runs the full count: there the test is the acceptance
// evidence (thousands of random contacts, faults, swaps). Under
// AddressSanitizer or ThreadSanitizer the same code runs 5-10 times slower
// and the sanitizers look for memory errors, undefined behaviour and races,
// which a tenth of the runs (every code path many times over) finds as well;
// that keeps `make test`, which runs the suite under both sanitizers on 2
// cores, inside its budget. The safety envelope's randomized test runs its
// full count under AddressSanitizer too (randomized_runs_in_ci), so `make
// test` itself carries that acceptance evidence.
#pragma once

#include <cstddef>
#include <vector>

namespace gearshift::testing_support {

#if defined(__SANITIZE_THREAD__)
inline constexpr bool kThreadSanitizedBuild = true;
#else
inline constexpr bool kThreadSanitizedBuild = false;
#endif

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr bool kSanitizedBuild = true;
#else
inline constexpr bool kSanitizedBuild = false;
#endif

// `full` in the optimized build, a tenth (at least `floor`) under a sanitizer.
constexpr int randomized_runs(int full, int floor = 50) noexcept {
  if (!kSanitizedBuild) {
    return full;
  }
  return full / 10 > floor ? full / 10 : (floor < full ? floor : full);
}

// `full` in the optimized and the AddressSanitizer builds, a tenth (at least
// `floor`) under ThreadSanitizer.
constexpr int randomized_runs_in_ci(int full, int floor = 50) noexcept {
  if (!kThreadSanitizedBuild) {
    return full;
  }
  return full / 10 > floor ? full / 10 : (floor < full ? floor : full);
}

// The cases of a parameter sweep of single-threaded simulations that a run
// under ThreadSanitizer takes: every `stride`-th (at least the first). TSan
// looks for races; one simulation of a family exercises the same code as the
// others, and the sweep runs in full in the optimized and the ASan builds.
template <typename Case>
std::vector<Case> sweep_under_tsan(std::vector<Case> cases, std::size_t stride = 4) {
  if (!kThreadSanitizedBuild || cases.empty()) {
    return cases;
  }
  std::vector<Case> kept;
  for (std::size_t i = 0; i < cases.size(); i += stride) {
    kept.push_back(cases[i]);
  }
  return kept;
}

}  // namespace gearshift::testing_support
