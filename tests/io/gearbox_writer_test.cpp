#include "gearshift/io/gearbox_writer.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/gearbox/curve.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/gearbox_loader.hpp"

namespace gearshift::io {
namespace {

using gearbox::Curve;
using gearbox::GearboxProfile;
using gearbox::GearProfile;

void expect_same_curve(const Curve& a, const Curve& b, const std::string& what) {
  EXPECT_EQ(a.x(), b.x()) << what;
  EXPECT_EQ(a.y(), b.y()) << what;
  EXPECT_EQ(a.interpolation(), b.interpolation()) << what;
}

// Every field the format holds, compared exactly (not within a tolerance:
// the writer promises a lossless round trip).
void expect_same_profile(const GearboxProfile& a, const GearboxProfile& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  EXPECT_EQ(a.notes, b.notes);
  EXPECT_EQ(a.interpolation, b.interpolation);
  ASSERT_EQ(a.planes.size(), b.planes.size());
  for (std::size_t p = 0; p < a.planes.size(); ++p) {
    EXPECT_EQ(a.planes[p].name, b.planes[p].name);
    EXPECT_EQ(a.planes[p].selection_m, b.planes[p].selection_m);
  }
  EXPECT_EQ(a.rest_plane, b.rest_plane);
  const gearbox::VirtualGrid& ga = a.grid;
  const gearbox::VirtualGrid& gb = b.grid;
  EXPECT_EQ(ga.neutral_lane_half_width_m, gb.neutral_lane_half_width_m);
  EXPECT_EQ(ga.gate_half_width_m, gb.gate_half_width_m);
  EXPECT_EQ(ga.plane_hysteresis_m, gb.plane_hysteresis_m);
  EXPECT_EQ(ga.branch_hysteresis_m, gb.branch_hysteresis_m);
  EXPECT_EQ(ga.wall_stiffness_n_per_m, gb.wall_stiffness_n_per_m);
  EXPECT_EQ(ga.wall_damping_n_s_per_m, gb.wall_damping_n_s_per_m);
  EXPECT_EQ(ga.allowed_penetration_m, gb.allowed_penetration_m);
  EXPECT_EQ(ga.selection_min_m, gb.selection_min_m);
  EXPECT_EQ(ga.selection_max_m, gb.selection_max_m);
  ASSERT_EQ(a.gears.size(), b.gears.size());
  for (std::size_t i = 0; i < a.gears.size(); ++i) {
    const GearProfile& x = a.gears[i];
    const GearProfile& y = b.gears[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.plane, y.plane);
    EXPECT_EQ(x.direction, y.direction);
    EXPECT_EQ(x.engaged_m, y.engaged_m);
    EXPECT_EQ(x.engage_threshold_m, y.engage_threshold_m);
    EXPECT_EQ(x.disengage_threshold_m, y.disengage_threshold_m);
    EXPECT_EQ(x.sync_start_m, y.sync_start_m);
    EXPECT_EQ(x.sync_end_m, y.sync_end_m);
    EXPECT_EQ(x.end_stop_m, y.end_stop_m);
    EXPECT_EQ(x.end_stop_stiffness_n_per_m, y.end_stop_stiffness_n_per_m);
    EXPECT_EQ(x.end_stop_damping_n_s_per_m, y.end_stop_damping_n_s_per_m);
    EXPECT_EQ(x.damping_n_s_per_m, y.damping_n_s_per_m);
    EXPECT_EQ(x.backlash_m, y.backlash_m);
    expect_same_curve(x.push, y.push, "gear " + x.name + " push");
    expect_same_curve(x.pull, y.pull, "gear " + x.name + " pull");
  }
  EXPECT_EQ(a.selection.damping_n_s_per_m, b.selection.damping_n_s_per_m);
  expect_same_curve(a.selection.crossgate, b.selection.crossgate, "crossgate");
  expect_same_curve(a.selection.reverse, b.selection.reverse, "reverse");
  EXPECT_EQ(a.selection.reverse_boundary_m, b.selection.reverse_boundary_m);
  EXPECT_EQ(a.selection.reverse_side, b.selection.reverse_side);
}

GearboxProfile round_trip(const GearboxProfile& profile) {
  return parse_gearbox_profile(format_gearbox_profile(profile), "round-trip.toml");
}

// A fresh directory per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    path_ =
        std::filesystem::temp_directory_path() /
        ("gearshift-writer-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

TEST(GearboxWriter, RoundTripsEveryShippedProfileExactly) {
  for (const std::string& name : embedded_gearbox_names()) {
    SCOPED_TRACE(name);
    const GearboxProfile original = load_gearbox_profile(name);
    expect_same_profile(original, round_trip(original));
  }
}

TEST(GearboxFingerprint, IsTheSameForTheSameContentWhateverTheFilesCommentsOrLayout) {
  const GearboxProfile c635 = load_gearbox_profile("c635");
  const std::string text = format_gearbox_profile(c635);
  const GearboxProfile reparsed =
      parse_gearbox_profile("# a comment the writer does not keep\n\n" + text, "edited.toml");
  EXPECT_EQ(gearbox_profile_fingerprint(reparsed), gearbox_profile_fingerprint(c635));
  EXPECT_EQ(gearbox_profile_fingerprint(c635).rfind("fnv1a64:", 0), 0U);
  EXPECT_EQ(gearbox_profile_fingerprint(c635).size(), 8U + 16U);
}

TEST(GearboxFingerprint, ChangesWithOneKnotAndDiffersBetweenShippedProfiles) {
  const GearboxProfile c635 = load_gearbox_profile("c635");
  GearboxProfile edited = c635;
  GearProfile& first = edited.gears.front();
  std::vector<double> y = first.push.y();
  y[y.size() / 2] += 0.5;
  first.push = Curve(first.push.x(), y, first.push.interpolation(), "gears[0].push");
  EXPECT_NE(gearbox_profile_fingerprint(edited), gearbox_profile_fingerprint(c635));
  std::vector<std::string> fingerprints;
  for (const std::string& name : embedded_gearbox_names()) {
    fingerprints.push_back(gearbox_profile_fingerprint(load_gearbox_profile(name)));
  }
  std::sort(fingerprints.begin(), fingerprints.end());
  EXPECT_EQ(std::adjacent_find(fingerprints.begin(), fingerprints.end()), fingerprints.end());
}

TEST(GearboxWriter, KeepsMonotoneCubicInterpolation) {
  GearboxProfile profile = load_gearbox_profile("c635");
  profile.interpolation = gearbox::Interpolation::MonotoneCubic;
  EXPECT_EQ(round_trip(profile).interpolation, gearbox::Interpolation::MonotoneCubic);
}

TEST(GearboxWriter, RoundTripsNumbersThatNeedEveryDigit) {
  GearboxProfile profile = load_gearbox_profile("c635");
  GearProfile& gear = profile.gears.front();
  // Values whose short decimal forms would not read back as the same double,
  // a tiny one and one with nine significant digits (inside the keys'
  // ranges), and an integral value (must stay a number).
  gear.damping_n_s_per_m = 0.1 + 0.2;
  gear.backlash_m = 1.0 / 3.0 * 1e-3;
  gear.end_stop_stiffness_n_per_m = 123456.789;
  gear.end_stop_damping_n_s_per_m = 4.9e-9;
  std::vector<double> x = gear.push.x();
  std::vector<double> y = gear.push.y();
  y[1] = std::nextafter(y[1], 100.0);
  gear.push = Curve(x, y, profile.interpolation, "push");
  const GearboxProfile back = round_trip(profile);
  expect_same_profile(profile, back);
}

TEST(GearboxWriter, EscapesQuotesBackslashesAndControlCharactersInText) {
  GearboxProfile profile = load_gearbox_profile("c514");
  profile.name = "C514 \"tuned\" \\ v2";
  profile.description = "tab\there, bell\a, unicode \xc3\xa9";
  profile.notes = {"line one\nline two", "", "carriage\rreturn"};
  const GearboxProfile back = round_trip(profile);
  EXPECT_EQ(back.name, profile.name);
  EXPECT_EQ(back.description, profile.description);
  EXPECT_EQ(back.notes, profile.notes);
}

TEST(GearboxWriter, WrittenFileLoadsBackFromDisk) {
  const TempDir dir;
  const std::string path = dir.file("profile.toml");
  const GearboxProfile original = load_gearbox_profile("c635");
  write_gearbox_profile(path, original);
  const GearboxProfile loaded = load_gearbox_profile(path);
  expect_same_profile(original, loaded);
  EXPECT_EQ(loaded.origin, path);
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
}

TEST(GearboxWriter, RefusesAnInvalidProfileWithTheKeyAndWritesNothing) {
  const TempDir dir;
  const std::string path = dir.file("bad.toml");
  GearboxProfile profile = load_gearbox_profile("c635");
  profile.gears[2].end_stop_m = profile.gears[2].engaged_m - 0.001;
  try {
    write_gearbox_profile(path, profile);
    FAIL() << "expected an InputError";
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find("gears[2].end_stop_m"), std::string::npos) << message;
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
}

TEST(GearboxWriter, RefusesANonFiniteValueNamingItsKey) {
  const TempDir dir;
  const std::string path = dir.file("nan.toml");
  GearboxProfile profile = load_gearbox_profile("c514");
  profile.grid.wall_stiffness_n_per_m = std::numeric_limits<double>::quiet_NaN();
  try {
    write_gearbox_profile(path, profile);
    FAIL() << "expected an InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("grid.wall_stiffness_n_per_m"), std::string::npos)
        << error.what();
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(GearboxWriter, AFailedWriteLeavesTheOldFileIntact) {
  const TempDir dir;
  const std::string path = dir.file("profile.toml");
  const GearboxProfile good = load_gearbox_profile("c635");
  write_gearbox_profile(path, good);
  GearboxProfile bad = good;
  bad.gears[0].engage_threshold_m = bad.gears[0].disengage_threshold_m;
  EXPECT_THROW(write_gearbox_profile(path, bad), InputError);
  expect_same_profile(good, load_gearbox_profile(path));
}

TEST(GearboxWriter, ReportsAnUnwritableDestination) {
  const TempDir dir;
  std::ofstream(dir.file("plain-file")) << "a file, not a directory\n";
  const std::string path = dir.file("plain-file/profile.toml");
  EXPECT_THROW(write_gearbox_profile(path, load_gearbox_profile("c635")), InputError);
}

TEST(GearboxWriter, CreatesTheDirectoriesItsPathNames) {
  const TempDir dir;
  const std::string path = dir.file("no-such-dir/nor-this/profile.toml");
  write_gearbox_profile(path, load_gearbox_profile("c635"));
  EXPECT_EQ(load_gearbox_profile(path).name, load_gearbox_profile("c635").name);
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
}

}  // namespace
}  // namespace gearshift::io
