// The data of `gearshift report` (docs/report.md): everything the figures and
// tables of the report show, computed here as one JSON document
// (report-data.json) that the embedded plotting script (src/gearshift/report/python/)
// only draws. Sections:
//   - gears: per gear of the profile, force vs gear coordinate s of the log
//     (and the recording), split into push and pull strokes per engagement by
//     validation::segment_recording, the profile's push/pull curves, the phase
//     windows, the shift-quality metrics side by side and the RMS difference
//     of the two force curves;
//   - pattern: the virtual grid's walls (gates, neutral lane, lateral stops)
//     as polylines and the knob paths;
//   - time: position and force over time (commanded and operator), soft-start
//     ramps and faults;
//   - stability: the thesis's comparison on one wall contact and the
//     closed-loop Z-width (session/stability_experiments.hpp) on the log's
//     device, with Colgate's and the stability line and the port-energy
//     boundary (stability/port_energy.hpp);
//   - figures: the list of PNGs the script must draw, by kind.
// Off-line (allocates, runs simulations).
#pragma once

#include <atomic>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/recording.hpp"
#include "gearshift/report/telemetry_log.hpp"

namespace gearshift::report {

// Follows project(VERSION) in the top-level CMakeLists.txt and the CLI's
// --version (app/main.cpp).
#ifdef GEARSHIFT_VERSION
inline constexpr std::string_view kGearshiftVersion = GEARSHIFT_VERSION;
#else
inline constexpr std::string_view kGearshiftVersion = "0.1.0";
#endif
inline constexpr std::string_view kReportFormat = "gearshift-report";
inline constexpr int kReportFormatVersion = 1;

// Grid sizes of the stability experiments (docs/report.md, "Timing"): the
// defaults keep the whole demo report under ~30 s in a Release build.
struct StabilityGrid {
  bool enabled{true};
  // The simulated operator's grip on the wall: the fingertip is the one with
  // which plain virtual coupling goes unstable at 5 x Colgate
  // (docs/stability.md), the contrast of the thesis's fig. 7.6-7.8.
  std::string grip{"fingertip"};
  double comparison_stiffness_factor{5.0};  // wall K of the comparison, x 2 b / T
  double fixed_damping_n_s_per_m{5.0};      // as `gearshift stability compare`
  // Z-width: this many wall dampings B from 0 to max_damping_factor * b,
  // spaced quadratically (denser near 0, where Colgate's line lives);
  // 0 = no Z-width.
  int zwidth_dampings{8};
  double max_damping_factor{4.0};
  std::vector<std::string> zwidth_methods{"none", "tdpa", "mmbpa"};
  // max_stable_wall_stiffness's geometric bisection (as `stability limit`).
  double search_low_n_per_m{100.0};
  double search_high_n_per_m{1.0e6};
  double search_tolerance{0.02};
};

struct ReportOptions {
  std::string log_path;
  std::string recording_path;  // empty: none
  std::string profile;         // name or TOML file; empty: the inputs' "gearbox" metadata
  std::string device;          // preset or TOML; empty: the log's "device" metadata or thesis-akd
  std::string output_dir;      // for the header only
  StabilityGrid stability;
  std::string generated_utc;  // empty: now (ISO 8601)
};

struct ReportInputs {
  TelemetryLog log;
  std::optional<io::Recording> recording;
  std::optional<gearbox::GearboxProfile> profile;
  // Where the profile came from: "--profile", "metadata of <file>", or empty.
  std::string profile_source;
  std::string device;              // preset name or file, resolved
  std::vector<std::string> notes;  // said in the report (e.g. why a section is missing)
};

// Reads the log, the recording and the profile (InputError naming the file
// and line, or the option). Without --profile, a `gearbox:` metadata line of
// the log or the recording names it; one that does not load becomes a note.
// `stop` (may be null) is polled while the files are parsed; a stop throws
// gearshift::Stopped.
ReportInputs load_report_inputs(const ReportOptions& options,
                                const std::atomic<bool>* stop = nullptr);

// The log's control rate from its median sample interval, Hz.
double median_rate_hz(const std::vector<double>& time_s);

// Sections (each also used alone by the tests).
nlohmann::json gear_section(const ReportInputs& inputs);
nlohmann::json pattern_section(const ReportInputs& inputs);
nlohmann::json time_section(const ReportInputs& inputs);
// Throws InputError for a bad device, grip or method. `stop` (may be null)
// is polled every control cycle of every run; a stop throws
// gearshift::Stopped.
nlohmann::json stability_section(const std::string& device, std::optional<double> rate_hz,
                                 const StabilityGrid& grid,
                                 const std::atomic<bool>* stop = nullptr);

// The quadratically spaced wall dampings of the Z-width: B_i = max * (i / (n-1))^2.
std::vector<double> zwidth_dampings(double device_damping_n_s_per_m, const StabilityGrid& grid);

// RMS difference of two force-vs-s curves of one stroke, over the bins of s
// (kRmsBinM wide) that both hold: the mean force per bin of each, then the
// RMS of the differences.
inline constexpr double kRmsBinM = 0.0005;
struct CurveSamples {
  std::vector<double> s_m;
  std::vector<double> force_n;
};
struct CurveDifference {
  int bins{0};
  double rms_n{0.0};
  double peak_n{0.0};  // largest |mean force| of the second curve over the shared bins
};
CurveDifference binned_rms_difference(const CurveSamples& a, const CurveSamples& b);

// Everything: header, inputs, notes, the sections and the figure list.
nlohmann::json build_report_data(const ReportInputs& inputs, const ReportOptions& options,
                                 const std::atomic<bool>* stop = nullptr);

// File-name-safe form of a gear name ("R" -> "R", "5/6" -> "5_6").
std::string file_stem(std::string_view name);

}  // namespace gearshift::report
