// The analyses: fitting a curve, extracting a profile from recordings,
// validating a profile against a recording, and simulating a session. Each
// calls the library exactly as its CLI command does and returns the summary
// that command prints with --json, as a dict; the long ones release the GIL
// and stop on Ctrl-C.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "bindings.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/extract/extraction.hpp"
#include "gearshift/fit/curve_fit.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/command_files.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/gearbox_writer.hpp"
#include "gearshift/io/recording.hpp"
#include "gearshift/report/telemetry_log.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "gearshift/validation/replay.hpp"

namespace gearshift::python {
namespace {

namespace fs = std::filesystem;

// A directory of its own under the system's temporary directory, removed
// with everything in it when the call ends (however it ends).
class TemporaryDirectory {
 public:
  TemporaryDirectory() {
    std::string pattern = (fs::temp_directory_path() / "gearshift-python-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) {
      throw std::runtime_error("cannot create a temporary directory under " +
                               fs::temp_directory_path().string());
    }
    path_ = pattern;
  }
  TemporaryDirectory(const TemporaryDirectory&) = delete;
  TemporaryDirectory& operator=(const TemporaryDirectory&) = delete;
  ~TemporaryDirectory() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  fs::path file(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

// A str or an os.PathLike (pathlib.Path) as a path, else nothing.
std::optional<std::string> path_of(const py::handle& given) {
  if (py::isinstance<py::str>(given)) {
    return given.cast<std::string>();
  }
  if (py::hasattr(given, "__fspath__")) {
    return py::str(py::module_::import("os").attr("fspath")(given)).cast<std::string>();
  }
  return std::nullopt;
}

// A profile given as a Gearbox or as a name or path.
gearbox::GearboxProfile profile_from(const py::handle& given, const char* argument) {
  if (py::isinstance<gearbox::GearboxProfile>(given)) {
    return given.cast<gearbox::GearboxProfile>();
  }
  if (const std::optional<std::string> path = path_of(given)) {
    return io::load_gearbox_profile(*path, argument);
  }
  throw InputError(argument, "expected a gearshift.Gearbox, a built-in name or a TOML path");
}

// A recording given as a Recording or as a path.
io::Recording recording_from(const py::handle& given, const char* argument) {
  if (py::isinstance<io::Recording>(given)) {
    return given.cast<io::Recording>();
  }
  if (const std::optional<std::string> path = path_of(given)) {
    return run_interruptible(
        [&](const std::atomic<bool>* stop) { return io::read_recording(*path, stop); });
  }
  throw InputError(argument, "expected a gearshift.Recording or the path of a recording CSV");
}

// ---------------------------------------------------------------------------
// fit

// "A..B" as the CLI's --segments: an int N or a pair (A, B).
void set_segments(const py::handle& segments, fit::FitOptions& options) {
  std::size_t low = 0;
  std::size_t high = 0;
  try {
    if (py::isinstance<py::int_>(segments)) {
      low = high = segments.cast<std::size_t>();
    } else {
      const auto pair = segments.cast<std::pair<std::size_t, std::size_t>>();
      low = pair.first;
      high = pair.second;
    }
  } catch (const py::cast_error&) {
    low = 0;
  }
  if (low < 1 || high < low || high > fit::kMaxCurveFitSegments) {
    throw InputError(
        "segments", fmt::format("expected N or (A, B) with 1 <= A <= B <= {}, got {}",
                                fit::kMaxCurveFitSegments, py::repr(segments).cast<std::string>()));
  }
  options.min_segments = low;
  options.max_segments = high;
}

py::dict fit_curve(const std::vector<double>& x, const std::vector<double>& y,
                   const py::object& segments, double min_length, const std::string& shape) {
  fit::FitOptions options;
  set_segments(segments, options);
  if (!std::isfinite(min_length) || min_length < 0.0) {
    throw InputError("min_length",
                     fmt::format("expected a finite length >= 0 in x's units, got {}", min_length));
  }
  options.min_segment_length = min_length;
  if (shape != "linear" && shape != "cubic") {
    throw InputError("shape", fmt::format("expected linear or cubic, got '{}'", shape));
  }
  const fit::CurveShape curve_shape =
      shape == "linear" ? fit::CurveShape::Linear : fit::CurveShape::MonotoneCubic;
  const fit::CurveFit result = run_interruptible([&](const std::atomic<bool>* stop) {
    return fit::fit_curve(x, y, options, curve_shape, stop);
  });
  py::list fits;
  for (const fit::CurveFitRow& row : result.fits) {
    py::dict f;
    f["segments"] = row.segments;
    f["sse"] = row.sse;
    f[curve_shape == fit::CurveShape::Linear ? "sse_before_polish" : "sse_linear_knots"] =
        row.sse_start;
    f["criterion"] = row.criterion;
    f["knots_x"] = to_array(row.knots_x);
    f["knots_y"] = to_array(row.knots_y);
    fits.append(f);
  }
  py::dict out;
  out["points"] = result.points;
  out["shape"] = shape;
  out["min_length"] = min_length;
  out["noise_sigma"] = result.noise_sigma;
  out["chosen_segments"] = result.fits[result.chosen].segments;
  out["fits"] = fits;
  return out;
}

// ---------------------------------------------------------------------------
// extract

py::tuple extract(const py::iterable& recordings, const py::object& pattern,
                  bool allow_missing_gears) {
  const gearbox::GearboxProfile pattern_profile = profile_from(pattern, "pattern");
  std::vector<io::Recording> inputs;
  for (const py::handle given : recordings) {
    inputs.push_back(recording_from(given, "recordings"));
  }
  extract::ExtractionOptions options;
  options.allow_missing_gears = allow_missing_gears;
  const extract::ExtractionResult result = run_interruptible([&](const std::atomic<bool>* stop) {
    return extract::extract_profile(inputs, pattern_profile, options, {}, stop);
  });
  nlohmann::json summary = extract::to_json(result);
  summary["pattern"] = pattern_profile.origin;
  nlohmann::json origins = nlohmann::json::array();
  for (const io::Recording& r : inputs) {
    origins.push_back(r.origin);
  }
  summary["recordings"] = origins;
  return py::make_tuple(result.profile, to_python(summary));
}

// ---------------------------------------------------------------------------
// validate

py::tuple validate(const py::object& profile, const py::object& recording,
                   const std::string& device, std::optional<double> rate_hz,
                   const std::string& method, const std::string& estimator,
                   const std::string& ripple_compensation, std::uint64_t seed) {
  const gearbox::GearboxProfile validated = profile_from(profile, "profile");
  const io::Recording recorded = recording_from(recording, "recording");
  validation::ReplayOptions options;
  options.device = device;
  options.rate_hz = rate_hz;
  options.stability = method;
  options.estimator = estimator;
  options.ripple_compensation = ripple_compensation;
  options.seed = seed;
  const validation::Validation result = run_interruptible([&](const std::atomic<bool>* stop) {
    return validation::validate_profile(validated, recorded, options, {}, stop);
  });
  nlohmann::json summary = validation::to_json(result);
  summary["warnings"] = validation::validation_warnings(result, validated);
  return py::make_tuple(to_python(summary), result.replay.rendered);
}

// ---------------------------------------------------------------------------
// simulate

struct SimulateArgs {
  py::object gearbox;
  std::string device;
  std::string grip;
  std::string method;
  std::string selection_method;
  std::string engagement_method;
  std::string estimator;
  std::string ripple_compensation;
  std::optional<double> rate_hz;
  std::optional<double> duration_s;
  std::vector<std::string> maneuver;
  std::uint64_t seed{1};
  bool wait_for_knob{true};
  std::optional<double> shift_speed_m_s;
  std::optional<std::filesystem::path> log;
  bool force{false};
  bool telemetry{true};  // read the log back into a TelemetryLog
};

// The call as the log's provenance records it: the arguments given.
std::string call_text(const SimulateArgs& a, const std::string& gearbox) {
  std::vector<std::string> parts;
  const auto add = [&parts](const char* name, const py::object& value) {
    parts.push_back(fmt::format("{}={}", name, py::repr(value).cast<std::string>()));
  };
  if (!gearbox.empty()) {
    add("gearbox", py::str(gearbox));
  }
  if (!a.device.empty()) {
    add("device", py::str(a.device));
  }
  add("grip", py::str(a.grip));
  add("method", py::str(a.method));
  if (!a.maneuver.empty()) {
    add("maneuver", py::cast(a.maneuver));
  }
  if (a.duration_s) {
    add("duration_s", py::float_(*a.duration_s));
  }
  if (a.rate_hz) {
    add("rate_hz", py::float_(*a.rate_hz));
  }
  add("seed", py::int_(a.seed));
  add("wait_for_knob", py::bool_(a.wait_for_knob));
  return fmt::format("python: gearshift.simulate({})", fmt::join(parts, ", "));
}

py::tuple simulate(const SimulateArgs& a) {
  TemporaryDirectory scratch;
  session::SimulationOptions options;
  if (py::isinstance<gearbox::GearboxProfile>(a.gearbox)) {
    // A profile in memory runs from a file of its own; the log records its
    // name and fingerprint, whatever the file is called.
    const auto profile = a.gearbox.cast<gearbox::GearboxProfile>();
    options.gearbox = scratch.file(profile.name + ".toml").string();
    io::write_gearbox_profile(options.gearbox, profile);
  } else if (const std::optional<std::string> path = path_of(a.gearbox)) {
    options.gearbox = *path;
  } else if (!a.gearbox.is_none()) {
    throw InputError("gearbox",
                     "expected a gearshift.Gearbox, a built-in name, a TOML path or None");
  }
  options.device = a.device;
  options.grip = a.grip;
  options.stability = a.method;
  options.selection_stability = a.selection_method;
  options.engagement_stability = a.engagement_method;
  options.estimator = a.estimator;
  options.ripple_compensation = a.ripple_compensation;
  options.rate_hz = a.rate_hz;
  options.duration_s = a.duration_s;
  options.maneuver = a.maneuver;
  options.seed = a.seed;
  options.wait_for_knob = a.wait_for_knob;
  options.shift_speed_m_s = a.shift_speed_m_s;
  options.command_line = call_text(a, options.gearbox);
  if (a.log) {
    io::CommandFiles files("force=True");
    files.named_input(options.gearbox);
    files.named_input(options.device);
    files.output_file(a.log->string(), "log");
    files.check(a.force);
    options.log_path = a.log->string();
  } else if (a.telemetry) {
    options.log_path = scratch.file("telemetry.csv").string();
  }
  const session::SimulationResult result = run_interruptible(
      [&](const std::atomic<bool>* stop) { return session::run_simulation(options, stop); });
  nlohmann::json summary = session::to_json(result);
  if (!a.log) {
    summary["log"] = nullptr;  // the temporary file is gone; the telemetry is returned
  }
  if (!a.telemetry) {
    return py::make_tuple(to_python(summary), py::none());
  }
  // A log read back holds at most 256 MiB (report::read_telemetry_log): about
  // 12 minutes at 1 kHz. Longer runs take telemetry=False (with a log to keep).
  report::TelemetryLog telemetry = run_interruptible([&](const std::atomic<bool>* stop) {
    return report::read_telemetry_log(options.log_path, stop);
  });
  return py::make_tuple(to_python(summary), std::move(telemetry));
}

}  // namespace

void bind_analysis(py::module_& m) {
  m.attr("DISCRIMINATION_THRESHOLD_PERCENT") = validation::kDiscriminationThresholdPercent;

  m.def("fit", &fit_curve, py::arg("x"), py::arg("y"), py::kw_only(),
        py::arg("segments") = py::make_tuple(1, 12), py::arg("min_length") = 0.0,
        py::arg("shape") = "linear",
        "Free-knot least-squares fits of y over x for each segment count (docs/fitting.md), as "
        "`gearshift fit --json` gives them: {points, shape, noise_sigma, chosen_segments, fits: "
        "[{segments, sse, criterion, knots_x, knots_y, ...}]}");
  m.def("extract", &extract, py::arg("recordings"), py::kw_only(), py::arg("pattern"),
        py::arg("allow_missing_gears") = false,
        "A gearbox profile from recordings (Recording objects or paths) on a shift pattern "
        "(docs/extraction.md): (Gearbox, summary as `gearshift extract --json` prints it)");
  m.def("validate", &validate, py::arg("profile"), py::arg("recording"), py::kw_only(),
        py::arg("device") = "", py::arg("rate_hz") = py::none(), py::arg("method") = "tdpa",
        py::arg("estimator") = "bd", py::arg("ripple_compensation") = "auto", py::arg("seed") = 1,
        "Replays a recording on the simulated lever rendering the profile and compares "
        "(docs/validation.md): (report as `gearshift validate --json` prints it, with "
        "'warnings'; the rendered Recording)");
  m.def(
      "simulate",
      [](const py::object& gearbox, const std::string& device, const std::string& grip,
         const std::string& method, const std::string& selection_method,
         const std::string& engagement_method, const std::string& estimator,
         const std::string& ripple_compensation, std::optional<double> rate_hz,
         std::optional<double> duration_s, std::vector<std::string> maneuver, std::uint64_t seed,
         bool wait_for_knob, std::optional<double> shift_speed_m_s,
         std::optional<std::filesystem::path> log, bool force, bool telemetry) {
        return simulate({gearbox, device, grip, method, selection_method, engagement_method,
                         estimator, ripple_compensation, rate_hz, duration_s, std::move(maneuver),
                         seed, wait_for_knob, shift_speed_m_s, std::move(log), force, telemetry});
      },
      py::arg("gearbox") = py::none(), py::kw_only(), py::arg("device") = "",
      py::arg("grip") = "relaxed", py::arg("method") = "auto", py::arg("selection_method") = "",
      py::arg("engagement_method") = "", py::arg("estimator") = "bd",
      py::arg("ripple_compensation") = "auto", py::arg("rate_hz") = py::none(),
      py::arg("duration_s") = py::none(), py::arg("maneuver") = std::vector<std::string>{},
      py::arg("seed") = 1, py::arg("wait_for_knob") = true, py::arg("shift_speed_m_s") = py::none(),
      py::arg("log") = py::none(), py::arg("force") = false, py::arg("telemetry") = true,
      "A closed-loop session on the simulated lever, as `gearshift simulate` runs it "
      "(docs/simulator.md): (summary as `simulate --json` prints it, TelemetryLog of every "
      "cycle, or None with telemetry=False). log=PATH keeps the telemetry CSV (an existing "
      "file only with force=True). A log read back holds at most 256 MiB (about 12 min at "
      "1 kHz): longer runs take telemetry=False.");
}

}  // namespace gearshift::python
