// How many runs a randomized test makes. The optimized build runs the full
// count: there the test is the acceptance evidence (thousands of random
// contacts, faults, swaps). Under AddressSanitizer or ThreadSanitizer the
// same code runs 5-10 times slower and the sanitizers look for memory
// errors, undefined behaviour and races, which a tenth of the runs (every
// code path many times over) finds as well; that keeps `make test`, which
// runs the suite three times on 2 cores, inside its budget.
#pragma once

namespace gearshift::testing_support {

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

}  // namespace gearshift::testing_support
