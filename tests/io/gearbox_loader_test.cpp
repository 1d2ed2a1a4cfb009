#include "gearshift/io/gearbox_loader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/random.hpp"
#include "gearshift/gearbox/curve.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/embedded_presets.hpp"
#include "gearshift/io/gearbox_writer.hpp"
#include "input_error_text.hpp"

namespace gearshift::io {
namespace {

using gearbox::Curve;
using gearbox::GearboxProfile;
using gearbox::GearProfile;

// The workspace of the shipped devices at the knob (assumption:
// +-58 mm engagement, +-55 mm selection).
constexpr double kDeviceSelectionM = 0.055;
constexpr double kDeviceEngagementM = 0.058;
// Synchronization plateau 25-150 N (typical, assumption); the shipped profiles
// keep <= 120 N so the 170 N device keeps margin (assumption).
constexpr double kMinSyncPeakN = 25.0;
constexpr double kMaxSyncPeakN = 150.0;
constexpr double kMaxShippedForceN = 120.0;

// The thesis's three boxes and the second model family's RD6 (data/models/rd6.toml).
const std::vector<std::string> kShipped = {"c510", "c514", "c635", "rd6"};

GearboxProfile load(const std::string& name) { return load_gearbox_profile(name); }

double largest_push_peak(const GearboxProfile& profile) {
  double peak = 0.0;
  for (const GearProfile& gear : profile.gears) {
    peak = std::max(peak, gear.push.peak_abs());
  }
  return peak;
}

const gearbox::Plane& reverse_plane(const GearboxProfile& profile) {
  return profile.planes.at(profile.find_gear("R")->plane);
}

double smallest_pitch(const GearboxProfile& profile) {
  double pitch = 1.0;
  for (std::size_t i = 1; i < profile.planes.size(); ++i) {
    pitch = std::min(pitch, profile.planes[i].selection_m - profile.planes[i - 1].selection_m);
  }
  return pitch;
}

TEST(GearboxLoader, ShipsTheThreeThesisGearboxesAndTheSecondFamilysRd6) {
  EXPECT_EQ(embedded_gearbox_names(), kShipped);
  EXPECT_EQ(kDefaultGearbox, "c635");
  for (const std::string& name : kShipped) {
    const GearboxProfile profile = load(name);
    EXPECT_EQ(profile.origin, "data/gearboxes/" + name + ".toml");
    EXPECT_FALSE(profile.name.empty());
    EXPECT_FALSE(profile.notes.empty()) << name << ": assumptions must be documented";
    EXPECT_EQ(profile.planes.at(profile.rest_plane).name, "3-4") << name;
  }
}

TEST(GearboxLoader, EmbeddedCopyMatchesTheFileInTheSourceTree) {
  const char* source_dir = std::getenv("GEARSHIFT_SOURCE_DIR");
  if (source_dir == nullptr) GTEST_SKIP() << "GEARSHIFT_SOURCE_DIR is set by ctest";
  for (const EmbeddedPreset& shipped : embedded_gearboxes()) {
    const std::string path = std::string(source_dir) + "/" + std::string(shipped.origin);
    std::ifstream in(path, std::ios::binary);
    ASSERT_TRUE(in) << path;
    const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    EXPECT_EQ(text, shipped.toml) << path;
    // And the file path loads the same way as the name.
    const GearboxProfile from_file = load_gearbox_profile(path);
    EXPECT_EQ(from_file.origin, path);
    EXPECT_EQ(from_file.gears.size(), load(std::string(shipped.name)).gears.size());
  }
}

TEST(GearboxLoader, ShippedGearboxesHaveTheirGearsByName) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> expected = {
      {"c510", {"1", "2", "3", "4", "5", "R"}},
      {"c514", {"1", "2", "3", "4", "5", "R"}},
      {"c635", {"1", "2", "3", "4", "5", "6", "R"}},
      {"rd6", {"1", "2", "3", "4", "5", "6", "R"}},
  };
  for (const auto& [name, gears] : expected) {
    const GearboxProfile profile = load(name);
    EXPECT_EQ(profile.gears.size(), gears.size()) << name;
    for (const std::string& gear_name : gears) {
      const GearProfile* gear = profile.find_gear(gear_name);
      ASSERT_NE(gear, nullptr) << name << " gear " << gear_name;
      EXPECT_EQ(gear->name, gear_name);
      EXPECT_EQ(profile.gear_in(gear->plane, gear->direction), gear) << name << " " << gear_name;
    }
    EXPECT_EQ(profile.find_gear("7"), nullptr);
    EXPECT_EQ(profile.find_gear(""), nullptr);
  }
}

TEST(GearboxLoader, ShippedGearboxesDifferInLayoutAndFeel) {
  const GearboxProfile c510 = load("c510");
  const GearboxProfile c514 = load("c514");
  const GearboxProfile c635 = load("c635");
  // Where R sits: C635 left and forward, C514 right and rearward, C510 left and rearward.
  EXPECT_EQ(&reverse_plane(c635), &c635.planes.front());
  EXPECT_EQ(c635.find_gear("R")->direction, +1);
  EXPECT_EQ(&reverse_plane(c514), &c514.planes.back());
  EXPECT_EQ(c514.find_gear("R")->direction, -1);
  EXPECT_EQ(&reverse_plane(c510), &c510.planes.front());
  EXPECT_EQ(c510.find_gear("R")->direction, -1);
  EXPECT_EQ(c635.selection.reverse_side, -1);
  EXPECT_EQ(c514.selection.reverse_side, +1);
  // C510 has the smallest pitch and the softest feel.
  EXPECT_LT(smallest_pitch(c510), smallest_pitch(c514));
  EXPECT_LT(smallest_pitch(c510), smallest_pitch(c635));
  EXPECT_LT(largest_push_peak(c510), largest_push_peak(c514));
  EXPECT_LT(largest_push_peak(c514), largest_push_peak(c635));
  // The C635's inhibitor is the firmest.
  EXPECT_GT(c635.selection.reverse.peak_abs(), c514.selection.reverse.peak_abs());
  EXPECT_GT(c514.selection.reverse.peak_abs(), c510.selection.reverse.peak_abs());
}

TEST(GearboxLoader, ShippedGearProfilesAreFiniteAndInTheDomainRange) {
  for (const std::string& name : kShipped) {
    const GearboxProfile profile = load(name);
    for (const GearProfile& gear : profile.gears) {
      const std::string label = name + " gear " + gear.name;
      EXPECT_GE(gear.push.peak_abs(), kMinSyncPeakN) << label;
      EXPECT_LE(gear.push.peak_abs(), kMaxSyncPeakN) << label;
      EXPECT_LE(gear.push.peak_abs(), kMaxShippedForceN) << label;
      EXPECT_LE(gear.pull.peak_abs(), kMaxShippedForceN) << label;
      EXPECT_LE(gear.end_stop_m, kDeviceEngagementM) << label;
      double push_peak_position = 0.0;
      for (int i = 0; i <= 2000; ++i) {
        const double s = gear.end_stop_m * i / 2000.0;
        const double push = gear.push(s);
        const double pull = gear.pull(s);
        ASSERT_TRUE(std::isfinite(push) && std::isfinite(pull)) << label << " s " << s;
        // Friction hysteresis: the way back never needs more force along +s.
        EXPECT_LE(pull, push + 1e-9) << label << " s " << s;
        if (std::abs(push) >= gear.push.peak_abs() - 1e-9) {
          push_peak_position = s;
        }
      }
      // The push peak is the synchronizer plateau, inside its window.
      EXPECT_GE(push_peak_position, gear.sync_start_m - 0.001) << label;
      EXPECT_LE(push_peak_position, gear.sync_end_m + 0.001) << label;
      // The way out has no synchronization plateau.
      EXPECT_LT(gear.pull(0.5 * (gear.sync_start_m + gear.sync_end_m)), 0.5 * kMinSyncPeakN)
          << label;
    }
  }
}

TEST(GearboxLoader, ShippedCrossgateBiasesTowardTheRestPlane) {
  for (const std::string& name : kShipped) {
    const GearboxProfile profile = load(name);
    const double rest = profile.planes.at(profile.rest_plane).selection_m;
    for (const gearbox::Plane& plane : profile.planes) {
      const double at = plane.selection_m;
      const bool reverse_region =
          (at - profile.selection.reverse_boundary_m) * profile.selection.reverse_side > 0.0;
      const double force =
          reverse_region ? profile.selection.reverse(at) : profile.selection.crossgate(at);
      if (at > rest) {
        EXPECT_GT(force, 0.0) << name << " plane " << plane.name;
      } else if (at < rest) {
        EXPECT_LT(force, 0.0) << name << " plane " << plane.name;
      } else {
        EXPECT_NEAR(force, 0.0, 1e-9) << name;
      }
    }
    // The inhibitor: crossing into R takes clearly more than the bias at the boundary.
    const double at_boundary = profile.selection.crossgate(profile.selection.reverse_boundary_m);
    EXPECT_GT(profile.selection.reverse.peak_abs(), std::abs(at_boundary) + 15.0) << name;
    EXPECT_LE(profile.selection.reverse.peak_abs(), kMaxShippedForceN) << name;
  }
}

TEST(GearboxLoader, ShippedGearboxesFitTheDeviceWorkspace) {
  for (const std::string& name : kShipped) {
    EXPECT_NO_THROW(check_gearbox_fits_workspace(load(name), kDeviceSelectionM, kDeviceEngagementM))
        << name;
  }
}

void expect_error_at(const std::function<void()>& action, const std::string& expected_prefix,
                     const std::string& expected_text) {
  try {
    action();
    ADD_FAILURE() << "accepted, expected an error at " << expected_prefix;
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_EQ(message.rfind(expected_prefix, 0), 0u) << message;
    EXPECT_NE(message.find(expected_text), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

TEST(GearboxLoader, WorkspaceCheckNamesTheKeyThatDoesNotFit) {
  const GearboxProfile c635 = load("c635");
  expect_error_at([&] { check_gearbox_fits_workspace(c635, kDeviceSelectionM, 0.040); },
                  "data/gearboxes/c635.toml: gears[0].end_stop_m",
                  "outside the device's engagement workspace of 0.04 m");
  expect_error_at([&] { check_gearbox_fits_workspace(c635, 0.030, kDeviceEngagementM); },
                  "data/gearboxes/c635.toml: grid.selection_min_m",
                  "-0.046 m is outside the device's selection workspace of 0.03 m");
  const GearboxProfile c514 = load("c514");
  expect_error_at([&] { check_gearbox_fits_workspace(c514, 0.040, kDeviceEngagementM); },
                  "data/gearboxes/c514.toml: grid.selection_max_m", "selection workspace");
}

// Only what a valid profile needs, with round numbers; the bad-input cases
// below each change one thing in it.
constexpr std::string_view kMinimalProfile = R"(format = "gearshift-gearbox"
version = 1
name = "minimal"

[grid]
neutral_lane_half_width_m = 0.006
gate_half_width_m = 0.004
plane_hysteresis_m = 0.002
branch_hysteresis_m = 0.0005
wall_stiffness_n_per_m = 60000
wall_damping_n_s_per_m = 30
allowed_penetration_m = 0.003
selection_min_m = -0.03
selection_max_m = 0.01
rest_plane = "1-2"

[[planes]]
name = "1-2"
selection_m = 0.0

[[planes]]
name = "R"
selection_m = -0.02

[[gears]]
name = "1"
plane = "1-2"
direction = 1
engaged_m = 0.05
engage_threshold_m = 0.04
disengage_threshold_m = 0.03
sync_start_m = 0.015
sync_end_m = 0.017
end_stop_m = 0.054
end_stop_stiffness_n_per_m = 60000
end_stop_damping_n_s_per_m = 30
damping_n_s_per_m = 5
backlash_m = 0.0015
push = { x_m = [0.0, 0.016, 0.054], force_n = [0.0, 60.0, 30.0] }
pull = { x_m = [0.0, 0.054], force_n = [0.0, 20.0] }

[[gears]]
name = "R"
plane = "R"
direction = -1
engaged_m = 0.048
engage_threshold_m = 0.038
disengage_threshold_m = 0.028
sync_start_m = 0.016
sync_end_m = 0.018
end_stop_m = 0.052
end_stop_stiffness_n_per_m = 50000
end_stop_damping_n_s_per_m = 20
damping_n_s_per_m = 4
backlash_m = 0.001
push = { x_m = [0.0, 0.017, 0.052], force_n = [0.0, 50.0, 25.0] }
pull = { x_m = [0.0, 0.052], force_n = [0.0, 15.0] }

[selection]
damping_n_s_per_m = 3
crossgate = { x_m = [-0.01, 0.01], force_n = [-10.0, 10.0] }
reverse = { boundary_m = -0.01, side = -1, x_m = [-0.03, -0.01], force_n = [-40.0, -10.0] }
)";

constexpr std::string_view kOrigin = "test.toml";

GearboxProfile parse(std::string_view text) {
  return parse_gearbox_profile(text, std::string(kOrigin));
}

TEST(GearboxLoader, MinimalProfileParsesWithEveryField) {
  const GearboxProfile profile = parse(kMinimalProfile);
  EXPECT_EQ(profile.name, "minimal");
  EXPECT_EQ(profile.origin, kOrigin);
  EXPECT_EQ(profile.interpolation, gearbox::Interpolation::Linear);
  ASSERT_EQ(profile.planes.size(), 2u);
  // Sorted by selection: R (-0.02) before 1-2 (0).
  EXPECT_EQ(profile.planes[0].name, "R");
  EXPECT_EQ(profile.planes[1].name, "1-2");
  EXPECT_EQ(profile.rest_plane, 1u);
  EXPECT_EQ(profile.grid.wall_stiffness_n_per_m, 60000.0);  // integer accepted
  EXPECT_EQ(profile.grid.selection_min_m, -0.03);
  const GearProfile* reverse = profile.find_gear("R");
  ASSERT_NE(reverse, nullptr);
  EXPECT_EQ(reverse->plane, 0u);
  EXPECT_EQ(reverse->direction, -1);
  EXPECT_EQ(reverse->engaged_m, 0.048);
  EXPECT_EQ(reverse->engage_threshold_m, 0.038);
  EXPECT_EQ(reverse->disengage_threshold_m, 0.028);
  EXPECT_EQ(reverse->sync_start_m, 0.016);
  EXPECT_EQ(reverse->sync_end_m, 0.018);
  EXPECT_EQ(reverse->end_stop_m, 0.052);
  EXPECT_EQ(reverse->end_stop_stiffness_n_per_m, 50000.0);
  EXPECT_EQ(reverse->end_stop_damping_n_s_per_m, 20.0);
  EXPECT_EQ(reverse->damping_n_s_per_m, 4.0);
  EXPECT_EQ(reverse->backlash_m, 0.001);
  EXPECT_EQ(reverse->push(0.017), 50.0);
  EXPECT_EQ(reverse->pull(0.052), 15.0);
  EXPECT_EQ(profile.selection.reverse_boundary_m, -0.01);
  EXPECT_EQ(profile.selection.reverse_side, -1);
  EXPECT_EQ(profile.selection.damping_n_s_per_m, 3.0);
  EXPECT_EQ(profile.selection.crossgate(0.0), 0.0);
  EXPECT_EQ(profile.selection.reverse(-0.03), -40.0);
}

TEST(GearboxLoader, SyncImpulseIsOptionalAndRoundTrips) {
  const GearboxProfile plain = parse(kMinimalProfile);
  EXPECT_EQ(plain.gears[0].sync_impulse_n_s, 0.0);  // released where the branch drops
  std::string text(kMinimalProfile);
  text.replace(text.find("backlash_m = 0.0015"), std::string("backlash_m = 0.0015").size(),
               "backlash_m = 0.0015\nsync_impulse_n_s = 9.5");
  const GearboxProfile timed = parse(text);
  const GearProfile* first = timed.find_gear("1");
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(first->sync_impulse_n_s, 9.5);
  EXPECT_EQ(timed.find_gear("R")->sync_impulse_n_s, 0.0);
  const GearboxProfile again = parse(format_gearbox_profile(timed));
  EXPECT_EQ(again.find_gear("1")->sync_impulse_n_s, 9.5);
  EXPECT_EQ(again.find_gear("R")->sync_impulse_n_s, 0.0);
}

TEST(GearboxLoader, InterpolationAppliesToEveryCurve) {
  std::string text(kMinimalProfile);
  text.replace(text.find("name = \"minimal\""), 16,
               "name = \"minimal\"\ninterpolation = \"monotone-cubic\"");
  const GearboxProfile profile = parse(text);
  EXPECT_EQ(profile.interpolation, gearbox::Interpolation::MonotoneCubic);
  EXPECT_EQ(profile.gears[0].push.interpolation(), gearbox::Interpolation::MonotoneCubic);
  EXPECT_EQ(profile.gears[1].pull.interpolation(), gearbox::Interpolation::MonotoneCubic);
  EXPECT_EQ(profile.selection.crossgate.interpolation(), gearbox::Interpolation::MonotoneCubic);
  EXPECT_EQ(profile.selection.reverse.interpolation(), gearbox::Interpolation::MonotoneCubic);
}

struct BadInput {
  std::string label;
  std::vector<std::pair<std::string, std::string>> replacements;  // find -> replace, in order
  std::string where;  // expected after "test.toml: " (or "test.toml:" for syntax errors)
  std::string what;   // expected somewhere in the message
};

std::string apply(std::string text, const BadInput& bad) {
  for (const auto& [find, replace] : bad.replacements) {
    const std::size_t at = text.find(find);
    EXPECT_NE(at, std::string::npos) << bad.label << ": '" << find << "' not in the profile";
    EXPECT_EQ(text.find(find, at + 1), std::string::npos)
        << bad.label << ": '" << find << "' is not unique";
    if (at != std::string::npos) {
      text.replace(at, find.size(), replace);
    }
  }
  return text;
}

TEST(GearboxLoader, RejectsBadInputWithOneLineNamingTheFileAndKey) {
  const std::vector<BadInput> cases = {
      {"wrong format",
       {{"\"gearshift-gearbox\"", "\"gearshift-device\""}},
       "format",
       "expected \"gearshift-gearbox\", got \"gearshift-device\""},
      {"version 3",
       {{"version = 1", "version = 3"}},
       "version",
       "unknown format version 3 (this build reads versions 1 to 2)"},
      {"across in version 1",
       {{"pull = { x_m = [0.0, 0.054], force_n = [0.0, 20.0] }",
         "pull = { x_m = [0.0, 0.054], force_n = [0.0, 20.0] }\n"
         "across = { x_m = [0.006, 0.054], force_n = [0.0, 0.0] }"}},
       "gears[0].across",
       "needs format version 2 (the file says version = 1)"},
      {"lane detent in version 1",
       {{"rest_plane = \"1-2\"", "rest_plane = \"1-2\"\nlane_detent = \"lane\""}},
       "grid.lane_detent",
       "needs format version 2"},
      {"lane detent unknown",
       {{"version = 1", "version = 2"},
        {"rest_plane = \"1-2\"", "rest_plane = \"1-2\"\nlane_detent = \"edge\""}},
       "grid.lane_detent",
       "expected \"gate\" or \"lane\", got \"edge\""},
      {"across short of the lane",
       {{"version = 1", "version = 2"},
        {"pull = { x_m = [0.0, 0.054], force_n = [0.0, 20.0] }",
         "pull = { x_m = [0.0, 0.054], force_n = [0.0, 20.0] }\n"
         "across = { x_m = [0.01, 0.054], force_n = [0.0, 0.0] }"}},
       "gears[0].across",
       "[grid.neutral_lane_half_width_m, end_stop_m]"},
      {"unknown key",
       {{"backlash_m = 0.0015", "backlash_mm = 0.0015"}},
       "gears[0].backlash_mm",
       "did you mean 'backlash_m'"},
      {"unknown root key",
       {{"name = \"minimal\"", "name = \"minimal\"\ncolour = 1"}},
       "colour",
       "unknown key"},
      {"missing key", {{"sync_end_m = 0.017\n", ""}}, "gears[0].sync_end_m", "missing"},
      {"missing table",
       {{"pull = { x_m = [0.0, 0.054], force_n = [0.0, 20.0] }\n", ""}},
       "gears[0].pull",
       "missing"},
      {"wrong type",
       {{"damping_n_s_per_m = 3\n", "damping_n_s_per_m = \"three\"\n"}},
       "selection.damping_n_s_per_m",
       "got the string \"three\""},
      {"negative stiffness",
       {{"wall_stiffness_n_per_m = 60000", "wall_stiffness_n_per_m = -1"}},
       "grid.wall_stiffness_n_per_m",
       "expected a number in [1000, 500000] N/m, got -1"},
      {"negative damping",
       {{"damping_n_s_per_m = 5", "damping_n_s_per_m = -5"}},
       "gears[0].damping_n_s_per_m",
       "expected a number in [0, 200] N*s/m, got -5"},
      {"negative sync impulse",
       {{"backlash_m = 0.0015", "backlash_m = 0.0015\nsync_impulse_n_s = -2"}},
       "gears[0].sync_impulse_n_s",
       "expected a number in [0, 100] N*s, got -2"},
      {"nan number",
       {{"backlash_m = 0.001\n", "backlash_m = nan\n"}},
       "gears[1].backlash_m",
       "got nan"},
      {"non-increasing knots",
       {{"x_m = [0.0, 0.016, 0.054], force_n = [0.0, 60.0, 30.0]",
         "x_m = [0.0, 0.016, 0.012, 0.054], force_n = [0.0, 60.0, 50.0, 30.0]"}},
       "gears[0].push.x_m",
       "strictly increasing knots, got 0.012 after 0.016"},
      {"unequal knot lengths",
       {{"force_n = [0.0, 20.0]", "force_n = [0.0, 20.0, 30.0]"}},
       "gears[0].pull",
       "equal lengths"},
      {"one knot",
       {{"x_m = [0.0, 0.052], force_n = [0.0, 15.0]", "x_m = [0.0], force_n = [0.0]"}},
       "gears[1].pull.x_m",
       "at least 2 knots"},
      {"knot not a number",
       {{"force_n = [0.0, 60.0, 30.0]", "force_n = [0.0, \"60\", 30.0]"}},
       "gears[0].push.force_n[1]",
       "expected a number in [-300, 300] N, got the string \"60\""},
      {"curve short of the end stop",
       {{"[0.0, 0.016, 0.054]", "[0.0, 0.016, 0.05]"}},
       "gears[0].push.x_m",
       "cover [0, end_stop_m]"},
      {"gear in a missing plane",
       {{"\nplane = \"1-2\"", "\nplane = \"3-4\""}},
       "gears[0].plane",
       "no plane named \"3-4\" (expected one of R, 1-2)"},
      {"direction not +-1",
       {{"direction = 1", "direction = 0"}},
       "gears[0].direction",
       "expected +1 or -1, got 0"},
      {"two gears in one slot",
       {{"plane = \"R\"", "plane = \"1-2\""}, {"direction = -1", "direction = 1"}},
       "gears[1].direction",
       "already has gear \"1\""},
      {"gear defined twice",
       {{"name = \"R\"\nplane", "name = \"1\"\nplane"}},
       "gears[1].name",
       "defined twice"},
      {"engage below disengage",
       {{"engage_threshold_m = 0.04", "engage_threshold_m = 0.02"}},
       "gears[0].engage_threshold_m",
       "more than disengage_threshold_m"},
      {"disengage inside the neutral lane",
       {{"disengage_threshold_m = 0.028", "disengage_threshold_m = 0.005"}},
       "gears[1].disengage_threshold_m",
       "more than grid.neutral_lane_half_width_m"},
      {"engaged before the engage threshold",
       {{"engaged_m = 0.05", "engaged_m = 0.039"}},
       "gears[0].engaged_m",
       "at least engage_threshold_m"},
      {"end stop before engaged",
       {{"end_stop_m = 0.054", "end_stop_m = 0.05"}},
       "gears[0].end_stop_m",
       "more than engaged_m"},
      {"sync window reversed",
       {{"sync_end_m = 0.017", "sync_end_m = 0.014"}},
       "gears[0].sync_end_m",
       "more than sync_start_m"},
      {"sync after the engage threshold",
       {{"sync_end_m = 0.018", "sync_end_m = 0.039"}},
       "gears[1].engage_threshold_m",
       "more than sync_end_m"},
      {"rest plane missing",
       {{"rest_plane = \"1-2\"", "rest_plane = \"3-4\""}},
       "grid.rest_plane",
       "no plane named \"3-4\""},
      {"planes too close",
       {{"selection_m = -0.02", "selection_m = -0.005"}},
       "planes[1].selection_m",
       "at least 2 * grid.gate_half_width_m"},
      {"plane outside the lane",
       {{"selection_m = -0.02", "selection_m = -0.028"}},
       "planes[1].selection_m",
       "outside the lane"},
      {"plane name twice",
       {{"name = \"R\"\nselection_m", "name = \"1-2\"\nselection_m"}},
       "planes[1].name",
       "defined twice"},
      {"plane without a gear",
       {{"selection_max_m = 0.01", "selection_max_m = 0.03"},
        {"[[gears]]\nname = \"1\"",
         "[[planes]]\nname = \"3-4\"\nselection_m = 0.02\n\n[[gears]]\nname = \"1\""}},
       "planes[2].name",
       "has no gear"},
      {"lane limits reversed",
       {{"selection_max_m = 0.01", "selection_max_m = -0.04"}},
       "grid.selection_max_m",
       "more than selection_min_m"},
      {"discontinuous crossgate and reverse",
       {{"[-40.0, -10.0]", "[-40.0, -12.0]"}},
       "selection.reverse.force_n",
       "agree within 0.5 N"},
      {"reverse side away from R",
       {{"side = -1", "side = 1"}},
       "selection.reverse.side",
       "expected side = -1"},
      {"reverse boundary inside a gate",
       {{"boundary_m = -0.01", "boundary_m = -0.017"}},
       "selection.reverse.boundary_m",
       "inside the gate of plane \"R\""},
      {"crossgate short of the lane",
       {{"x_m = [-0.01, 0.01]", "x_m = [-0.01, 0.005]"}},
       "selection.crossgate.x_m",
       "cover"},
      {"reverse missing with a gear R",
       {{"reverse = { boundary_m = -0.01, side = -1, x_m = [-0.03, -0.01], force_n = [-40.0, "
         "-10.0] }\n",
         ""}},
       "selection.reverse",
       "missing"},
      {"interpolation unknown",
       {{"name = \"minimal\"", "name = \"m\"\ninterpolation = \"spline\""}},
       "interpolation",
       "expected \"linear\" or \"monotone-cubic\""},
  };
  for (const BadInput& bad : cases) {
    SCOPED_TRACE(bad.label);
    const std::string text = apply(std::string(kMinimalProfile), bad);
    expect_error_at(
        [&] {
          try {
            parse(text);
          } catch (const InputError& error) {
            // The line is checked by ErrorsNameTheLineOfTheKey.
            throw InputError("", testing_support::without_line(error.what(), std::string(kOrigin)));
          }
        },
        std::string(kOrigin) + ": " + bad.where, bad.what);
  }
}

TEST(GearboxLoader, SyntaxErrorNamesTheLine) {
  std::string text(kMinimalProfile);
  text.replace(text.find("name = \"minimal\""), 16, "name = \"minimal");
  expect_error_at([&] { parse(text); }, "test.toml:3:", "TOML syntax error");
}

TEST(GearboxLoader, VersionTwoAddsCurvesAcrossTheGatesAndLaneWideDetentsAndVersionOneStillLoads) {
  const GearboxProfile v1 = parse(std::string(kMinimalProfile));
  EXPECT_EQ(v1.format_version(), 1);
  EXPECT_TRUE(v1.gears[0].across.empty());
  EXPECT_EQ(v1.grid.lane_detent, gearbox::LaneDetent::Gate);
  std::string text(kMinimalProfile);
  const auto replace = [&text](const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace("version = 1", "version = 2");
  replace("rest_plane = \"1-2\"", "rest_plane = \"1-2\"\nlane_detent = \"lane\"");
  replace("pull = { x_m = [0.0, 0.054], force_n = [0.0, 20.0] }",
          "pull = { x_m = [0.0, 0.054], force_n = [0.0, 20.0] }\n"
          "across = { x_m = [0.006, 0.009, 0.054], force_n = [-10.0, 0.0, 0.0] }");
  const GearboxProfile v2 = parse(text);
  EXPECT_EQ(v2.format_version(), 2);
  EXPECT_EQ(v2.grid.lane_detent, gearbox::LaneDetent::Lane);
  ASSERT_FALSE(v2.gears[0].across.empty());
  EXPECT_DOUBLE_EQ(v2.gears[0].across(0.0075), -5.0);
  EXPECT_TRUE(v2.gears[1].across.empty());
  // The writer keeps each at its version, and what it writes reads back the same.
  const std::string written_v1 = format_gearbox_profile(v1);
  EXPECT_NE(written_v1.find("\nversion = 1\n"), std::string::npos);
  const std::string written_v2 = format_gearbox_profile(v2);
  EXPECT_NE(written_v2.find("\nversion = 2\n"), std::string::npos);
  const GearboxProfile reread = parse_gearbox_profile(written_v2, "written.toml");
  EXPECT_EQ(reread.grid.lane_detent, gearbox::LaneDetent::Lane);
  EXPECT_EQ(reread.gears[0].across.x(), v2.gears[0].across.x());
  EXPECT_EQ(reread.gears[0].across.y(), v2.gears[0].across.y());
}

TEST(GearboxLoader, AFileNamedWithoutDirectoryOrSuffixLoadsAndAShippedNameWinsOverIt) {
  const std::filesystem::path before = std::filesystem::current_path();
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) /
                                    ("gearshift_bare_name_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::filesystem::current_path(dir);
  std::string text = format_gearbox_profile(load_gearbox_profile("c514"));
  std::ofstream("mybox") << text;
  std::ofstream("c635") << text;  // a file named like a shipped profile
  const GearboxProfile mine = load_gearbox_profile("mybox", "--pattern");
  const GearboxProfile shipped = load_gearbox_profile("c635");
  std::filesystem::current_path(before);
  std::filesystem::remove_all(dir);
  EXPECT_EQ(mine.name, load_gearbox_profile("c514").name);
  EXPECT_EQ(mine.origin, "mybox");
  EXPECT_EQ(shipped.name, load_gearbox_profile("c635").name);
  EXPECT_NE(shipped.origin, "c635");
}

TEST(GearboxLoader, UnknownEmbeddedNameListsTheValidOnes) {
  expect_error_at([] { load_gearbox_profile("c999"); }, "gearbox: unknown gearbox 'c999'",
                  "expected one of c510, c514, c635, rd6 or a path to a .toml file");
  // The caller names the option that gave the name.
  expect_error_at([] { load_gearbox_profile("c999", "--pattern"); },
                  "--pattern: unknown gearbox 'c999'", "expected one of");
  expect_error_at([] { load_gearbox_profile("/nonexistent/x.toml"); }, "/nonexistent/x.toml",
                  "no such file");
}

// ---- Fuzz: mutated copies of the shipped files ----

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string::npos) {
      lines.push_back(text.substr(start));
      break;
    }
    lines.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return lines;
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string text;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    text += lines[i];
    if (i + 1 < lines.size()) {
      text += '\n';
    }
  }
  return text;
}

std::size_t pick(Random& random, std::size_t count) {
  return count == 0 ? 0 : static_cast<std::size_t>(random.next_u64() % count);
}

// Start offsets and lengths of the numbers in the text (outside comments is
// not distinguished: a number in a comment is a harmless mutation).
std::vector<std::pair<std::size_t, std::size_t>> number_tokens(const std::string& text) {
  std::vector<std::pair<std::size_t, std::size_t>> tokens;
  std::size_t i = 0;
  while (i < text.size()) {
    const bool starts =
        (std::isdigit(static_cast<unsigned char>(text[i])) != 0 ||
         ((text[i] == '-' || text[i] == '+') && i + 1 < text.size() &&
          std::isdigit(static_cast<unsigned char>(text[i + 1])) != 0)) &&
        (i == 0 || (std::isalnum(static_cast<unsigned char>(text[i - 1])) == 0 &&
                    text[i - 1] != '_' && text[i - 1] != '-' && text[i - 1] != '.'));
    if (!starts) {
      ++i;
      continue;
    }
    std::size_t end = i + 1;
    while (end < text.size() &&
           (std::isdigit(static_cast<unsigned char>(text[end])) != 0 || text[end] == '.' ||
            text[end] == 'e' || text[end] == '-' || text[end] == '+')) {
      ++end;
    }
    tokens.emplace_back(i, end - i);
    i = end;
  }
  return tokens;
}

std::string mutate(const std::string& original, Random& random) {
  std::vector<std::string> lines = split_lines(original);
  switch (pick(random, 7)) {
    case 0:  // delete a line
      lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(pick(random, lines.size())));
      return join_lines(lines);
    case 1: {  // duplicate a line
      const std::size_t at = pick(random, lines.size());
      lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(at), lines[at]);
      return join_lines(lines);
    }
    case 2:  // swap two lines
      std::swap(lines[pick(random, lines.size())], lines[pick(random, lines.size())]);
      return join_lines(lines);
    case 3:  // truncate
      return original.substr(0, pick(random, original.size()));
    case 4: {  // flip a character to any ASCII byte (control characters included)
      std::string text = original;
      text[pick(random, text.size())] = static_cast<char>(1 + pick(random, 127));
      return text;
    }
    default: {  // replace a number (twice as likely: most keys are numbers)
      std::string text = original;
      const auto tokens = number_tokens(text);
      const auto [at, length] = tokens[pick(random, tokens.size())];
      static const std::vector<std::string> replacements = {
          "-1", "0", "1", "1e9", "nan", "inf", "\"text\"", "-0.03", "0.0155", "120.0", "2"};
      std::string replacement = replacements[pick(random, replacements.size())];
      if (pick(random, 3) == 0) {  // another plausible number
        replacement = std::to_string(random.uniform(-0.1, 0.1));
      }
      text.replace(at, length, replacement);
      return text;
    }
  }
}

// What every accepted profile must satisfy, whatever its text looked like.
void expect_valid(const GearboxProfile& profile, const std::string& label) {
  const auto increasing = [](const Curve& curve) {
    const auto finite = [](double value) { return std::isfinite(value); };
    return curve.x().size() >= 2 && curve.x().size() == curve.y().size() &&
           std::adjacent_find(curve.x().begin(), curve.x().end(),
                              [](double a, double b) { return !(b > a); }) == curve.x().end() &&
           std::all_of(curve.x().begin(), curve.x().end(), finite) &&
           std::all_of(curve.y().begin(), curve.y().end(), finite);
  };
  const gearbox::VirtualGrid& grid = profile.grid;
  ASSERT_FALSE(profile.planes.empty()) << label;
  ASSERT_LT(profile.rest_plane, profile.planes.size()) << label;
  EXPECT_LT(grid.selection_min_m, grid.selection_max_m) << label;
  EXPECT_GT(grid.wall_stiffness_n_per_m, 0.0) << label;
  for (std::size_t i = 0; i < profile.planes.size(); ++i) {
    if (i > 0) {
      EXPECT_GE(profile.planes[i].selection_m - profile.planes[i - 1].selection_m,
                2.0 * grid.gate_half_width_m)
          << label;
    }
    EXPECT_NE(profile.gear_in(i, +1) != nullptr || profile.gear_in(i, -1) != nullptr, false)
        << label << ": plane without a gear";
  }
  std::set<std::string> names;
  std::set<std::pair<std::size_t, int>> slots;
  for (const GearProfile& gear : profile.gears) {
    EXPECT_TRUE(names.insert(gear.name).second) << label << ": gear name twice";
    EXPECT_TRUE(slots.insert({gear.plane, gear.direction}).second) << label << ": slot twice";
    ASSERT_LT(gear.plane, profile.planes.size()) << label;
    EXPECT_TRUE(gear.direction == 1 || gear.direction == -1) << label;
    EXPECT_LT(grid.neutral_lane_half_width_m, gear.disengage_threshold_m) << label;
    EXPECT_LT(gear.disengage_threshold_m, gear.engage_threshold_m) << label;
    EXPECT_LE(gear.engage_threshold_m, gear.engaged_m) << label;
    EXPECT_LT(gear.engaged_m, gear.end_stop_m) << label;
    EXPECT_LT(gear.sync_start_m, gear.sync_end_m) << label;
    EXPECT_LT(gear.sync_end_m, gear.engage_threshold_m) << label;
    EXPECT_GT(gear.end_stop_stiffness_n_per_m, 0.0) << label;
    for (const Curve* curve : {&gear.push, &gear.pull}) {
      EXPECT_TRUE(increasing(*curve)) << label << " gear " << gear.name;
      EXPECT_LE(curve->min_x(), 0.0) << label;
      EXPECT_GE(curve->max_x(), gear.end_stop_m) << label;
    }
  }
  EXPECT_TRUE(increasing(profile.selection.crossgate)) << label;
  if (profile.find_gear("R") != nullptr) {
    EXPECT_TRUE(increasing(profile.selection.reverse)) << label;
    const double boundary = profile.selection.reverse_boundary_m;
    EXPECT_LE(std::abs(profile.selection.crossgate(boundary) - profile.selection.reverse(boundary)),
              0.5)
        << label;
  }
}

TEST(GearboxLoader, MutatedShippedFilesNeverCrashAndFailOnOneLine) {
  constexpr int kMutationsPerFile = 350;
  Random random(0x6765617262);  // fixed seed: the same mutants every run
  for (const EmbeddedPreset& shipped : embedded_gearboxes()) {
    const std::string original(shipped.toml);
    const std::string origin(shipped.origin);
    int rejected = 0;
    for (int i = 0; i < kMutationsPerFile; ++i) {
      const std::string text = mutate(original, random);
      const std::string label = origin + " mutant " + std::to_string(i);
      try {
        const GearboxProfile profile = parse_gearbox_profile(text, origin);
        expect_valid(profile, label);
      } catch (const InputError& error) {
        ++rejected;
        const std::string message = error.what();
        EXPECT_EQ(message.rfind(origin + ":", 0), 0u) << label << ": " << message;
        EXPECT_EQ(message.find_first_of("\n\r"), std::string::npos) << label << ": " << message;
        EXPECT_GT(message.size(), origin.size() + 10) << label << ": " << message;
      } catch (const std::exception& error) {
        ADD_FAILURE() << label << ": escaped as " << error.what();
      }
    }
    // Comments, notes and blank lines make some mutants harmless, but most
    // touch a value that matters.
    EXPECT_GT(rejected, kMutationsPerFile / 2) << origin << ": only " << rejected << " rejected";
    std::printf("%s: %d of %d mutants rejected\n", origin.c_str(), rejected, kMutationsPerFile);
  }
}

}  // namespace
}  // namespace gearshift::io
