// Robustness (docs/extraction.md): recordings that are valid files but make no
// sense as gearshift maneuvers (cut, truncated, stuck sensors, spikes,
// scaled, mirrored, gears missing) never crash extraction: each either
// gives a profile the loader accepts, or an InputError with a one-line
// message. Run under ASan/UBSan in `make test`.
#include <cmath>
#include <cstddef>
#include <exception>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/random.hpp"
#include "gearshift/extract/extraction.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/gearbox_writer.hpp"
#include "gearshift/io/recording.hpp"
#include "randomized_budget.hpp"
#include "synthetic_recording.hpp"

namespace gearshift::extract {
namespace {

// A copy of `rec` with samples [from, to) replaced by `make(i)`.
template <typename Make>
io::Recording rebuild(const io::Recording& rec, std::size_t from, std::size_t to, Make make) {
  io::Recording out;
  out.origin = rec.origin;
  out.metadata = rec.metadata;
  for (std::size_t i = 0; i < rec.size(); ++i) {
    if (i >= from && i < to) {
      make(out, i);
    } else {
      out.push_back(rec.time_s[i], rec.selection_m[i], rec.engagement_m[i],
                    rec.force_selection_n[i], rec.force_engagement_n[i]);
    }
  }
  return out;
}

// One random mutation that keeps the file valid (finite values, time strictly
// increasing), so it reaches the extraction rather than the reader.
io::Recording mutate(const io::Recording& rec, Random& random, std::string& what) {
  const std::size_t n = rec.size();
  const auto index = [&](double share) {
    return std::min(n - 1, static_cast<std::size_t>(share * static_cast<double>(n)));
  };
  const std::size_t a = index(random.uniform());
  const std::size_t b = std::min(n, a + 1 + index(0.3 * random.uniform()));
  const auto copy = [&](io::Recording& out, std::size_t i, double sel, double eng, double fs,
                        double fe) { out.push_back(rec.time_s[i], sel, eng, fs, fe); };
  switch (static_cast<int>(random.uniform() * 8.0)) {
    case 0:  // a window cut out: a time gap, a maneuver torn in two
      what = "cut";
      return rebuild(rec, a, b, [](io::Recording&, std::size_t) {});
    case 1:  // truncated: the file ends mid-maneuver
      what = "truncated";
      return rebuild(rec, a, n, [](io::Recording&, std::size_t) {});
    case 2:  // a stuck sensor: the position holds its value
      what = "stuck position";
      return rebuild(rec, a, b, [&](io::Recording& out, std::size_t i) {
        copy(out, i, rec.selection_m[a], rec.engagement_m[a], rec.force_selection_n[i],
             rec.force_engagement_n[i]);
      });
    case 3:  // spikes: single samples far off on every channel
      what = "spikes";
      return rebuild(rec, a, b, [&](io::Recording& out, std::size_t i) {
        const bool spike = random.uniform() < 0.05;
        copy(out, i, rec.selection_m[i] + (spike ? 0.02 : 0.0),
             rec.engagement_m[i] + (spike ? -0.03 : 0.0),
             rec.force_selection_n[i] + (spike ? 400.0 : 0.0),
             rec.force_engagement_n[i] + (spike ? -600.0 : 0.0));
      });
    case 4: {  // positions scaled: a sensor calibrated in the wrong unit
      what = "scaled positions";
      const double k = 0.2 + 2.0 * random.uniform();
      return rebuild(rec, 0, n, [&](io::Recording& out, std::size_t i) {
        copy(out, i, k * rec.selection_m[i], k * rec.engagement_m[i], rec.force_selection_n[i],
             rec.force_engagement_n[i]);
      });
    }
    case 5:  // mirrored engagement: every gear on the wrong side
      what = "mirrored";
      return rebuild(rec, 0, n, [&](io::Recording& out, std::size_t i) {
        copy(out, i, rec.selection_m[i], -rec.engagement_m[i], rec.force_selection_n[i],
             -rec.force_engagement_n[i]);
      });
    case 6:  // forces zero: a load cell unplugged
      what = "no force";
      return rebuild(rec, a, b, [&](io::Recording& out, std::size_t i) {
        copy(out, i, rec.selection_m[i], rec.engagement_m[i], 0.0, 0.0);
      });
    default:  // only a few samples left
      what = "a few samples";
      return rebuild(rec, std::min(n, a + 3), n, [](io::Recording&, std::size_t) {});
  }
}

TEST(ExtractionFuzz, MutatedRecordingsGiveALoadableProfileOrAOneLineError) {
  const gearbox::GearboxProfile pattern = io::load_gearbox_profile("c514");
  testing::SyntheticOptions options;
  options.seed = 21;
  options.rate_hz = 250.0;
  options.static_repetitions = 0;
  options.dynamic_repetitions = 1;
  const io::Recording original = testing::make_synthetic_recording(pattern, options).recording;
  ASSERT_GT(original.size(), 1000U);

  Random random(99);
  ExtractionOptions extraction;
  int profiles = 0;
  int errors = 0;
  for (int run = 0; run < testing_support::randomized_runs(40, 10); ++run) {
    std::string what;
    io::Recording rec = mutate(original, random, what);
    if (random.uniform() < 0.3) {
      std::string more;
      rec = mutate(rec, random, more);
      what += " + " + more;
    }
    SCOPED_TRACE("run " + std::to_string(run) + ": " + what);
    extraction.allow_missing_gears = random.uniform() < 0.5;
    if (rec.size() < 3) {
      continue;
    }
    try {
      const ExtractionResult result = extract_profile({rec}, pattern, extraction);
      // The profile round-trips through the loader's checks.
      EXPECT_NO_THROW(
          io::parse_gearbox_profile(io::format_gearbox_profile(result.profile), "fuzzed profile"));
      ++profiles;
    } catch (const InputError& error) {
      const std::string message = error.what();
      EXPECT_FALSE(message.empty());
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
      ++errors;
    }
  }
  // Both outcomes occur: the mutations are neither all harmless nor all fatal.
  EXPECT_GT(profiles, 0);
  EXPECT_GT(errors, 0);
}

}  // namespace
}  // namespace gearshift::extract
