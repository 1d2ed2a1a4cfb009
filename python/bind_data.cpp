// Recordings, telemetry logs, numeric CSV files, gearbox profiles and device
// presets: read, built from arrays, inspected and written, each through the
// library's own readers and writers (their checks, their messages).
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "bindings.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/gearbox/curve.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/command_files.hpp"
#include "gearshift/io/csv_table.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/gearbox_writer.hpp"
#include "gearshift/io/recording.hpp"
#include "gearshift/report/telemetry_log.hpp"
#include "gearshift/session/simulation_session.hpp"

namespace gearshift::python {
namespace {

// The file a writer may replace: never one the call reads, an existing file
// only with force=True (io::CommandFiles, as the CLI's --force).
void check_output(const std::string& path, bool force, const std::string& argument) {
  io::CommandFiles files("force=True");
  files.output_file(path, argument);
  files.check(force);
}

std::vector<double> column_of(const py::handle& values, const char* name) {
  try {
    return values.cast<std::vector<double>>();
  } catch (const py::cast_error&) {
    throw InputError(name, "expected a sequence of numbers (a list or a 1-D numpy array)");
  }
}

io::Recording make_recording(const py::handle& time_s, const py::handle& selection_m,
                             const py::handle& engagement_m, const py::handle& force_selection_n,
                             const py::handle& force_engagement_n, const py::object& metadata,
                             const std::string& origin) {
  io::Recording recording;
  recording.origin = origin;
  recording.time_s = column_of(time_s, "time_s");
  recording.selection_m = column_of(selection_m, "selection_m");
  recording.engagement_m = column_of(engagement_m, "engagement_m");
  recording.force_selection_n = column_of(force_selection_n, "force_selection_n");
  recording.force_engagement_n = column_of(force_engagement_n, "force_engagement_n");
  if (py::isinstance<py::dict>(metadata)) {
    for (const auto& [key, value] : py::dict(metadata)) {
      recording.add_meta(py::str(key), py::str(value));
    }
  } else if (!metadata.is_none()) {
    for (const py::handle item : metadata) {
      const py::tuple pair = py::tuple(py::reinterpret_borrow<py::object>(item));
      if (pair.size() != 2) {
        throw InputError("metadata", "expected a dict or (key, value) pairs");
      }
      recording.add_meta(py::str(pair[0]), py::str(pair[1]));
    }
  }
  recording.check();
  return recording;
}

// The columns of a recording or a log, each named as in its CSV: a read-only
// attribute each (a numpy copy) and, from columns(), all of them by name in
// the order they were added.
template <typename Class>
class Columns {
 public:
  explicit Columns(py::class_<Class>& cls) : cls_(cls) {}

  template <typename T>
  Columns& add(const char* name, std::vector<T> Class::*member) {
    const auto get = [member](const Class& object) -> py::object {
      return to_array(object.*member);
    };
    cls_.def_property_readonly(name, get);
    getters_.emplace_back(name, get);
    return *this;
  }

  void bind_columns(const char* doc) {
    cls_.def(
        "columns",
        [getters = getters_](const Class& object) {
          py::dict columns;
          for (const auto& [name, get] : getters) {
            columns[name] = get(object);
          }
          return columns;
        },
        doc);
  }

 private:
  py::class_<Class>& cls_;
  std::vector<std::pair<const char*, std::function<py::object(const Class&)>>> getters_;
};

py::object optional_meta(const std::optional<std::string>& value) {
  return value ? py::object(py::str(*value)) : py::object(py::none());
}

void bind_recordings(py::module_& m) {
  py::class_<io::Recording> recording(
      m, "Recording",
      "A force/position recording of a gearshift (docs/recording-format.md): "
      "knob positions from neutral [m], the operator's forces on the knob [N]");
  recording
      .def(py::init(&make_recording), py::arg("time_s"), py::arg("selection_m"),
           py::arg("engagement_m"), py::arg("force_selection_n"), py::arg("force_engagement_n"),
           py::arg("metadata") = py::none(), py::arg("origin") = "<memory>",
           "A recording from five equal-length columns (time strictly increasing); metadata a "
           "dict or a list of (key, value) pairs. InputError names the column at fault.")
      .def_readonly("origin", &io::Recording::origin, "The file it was read from")
      .def_property_readonly(
          "metadata", [](const io::Recording& r) { return metadata_list(r.metadata); },
          "'# key: value' lines as (key, value) tuples, in file order")
      .def(
          "meta",
          [](const io::Recording& r, const std::string& key) { return optional_meta(r.meta(key)); },
          py::arg("key"), "The first metadata value with this key, or None")
      .def("__len__", &io::Recording::size)
      .def(
          "save",
          [](const io::Recording& r, const std::filesystem::path& path, bool force) {
            check_output(path.string(), force, "path");
            io::write_recording(path.string(), r);
          },
          py::arg("path"), py::arg("force") = false,
          "Writes the recording as CSV (atomically); an existing file only with force=True")
      .def("__repr__", [](const io::Recording& r) {
        return fmt::format("<gearshift.Recording {} samples from {}>", r.size(), r.origin);
      });
  Columns<io::Recording>(recording)
      .add("time_s", &io::Recording::time_s)
      .add("selection_m", &io::Recording::selection_m)
      .add("engagement_m", &io::Recording::engagement_m)
      .add("force_selection_n", &io::Recording::force_selection_n)
      .add("force_engagement_n", &io::Recording::force_engagement_n)
      .bind_columns(
          "Every column as a numpy array, by its CSV name (pandas.DataFrame(r.columns()))");

  m.def(
      "read_recording",
      [](const std::filesystem::path& path) {
        return run_interruptible(
            [&](const std::atomic<bool>* stop) { return io::read_recording(path.string(), stop); });
      },
      py::arg("path"), "Reads a recording CSV (docs/recording-format.md)");

  py::class_<report::TelemetryLog> log(
      m, "TelemetryLog", "A telemetry log, one row per control cycle (docs/telemetry.md)");
  log.def_readonly("origin", &report::TelemetryLog::origin)
      .def_property_readonly(
          "metadata", [](const report::TelemetryLog& l) { return metadata_list(l.metadata); },
          "The provenance lines ('# key: value') as (key, value) tuples")
      .def(
          "meta",
          [](const report::TelemetryLog& l, const std::string& key) {
            return optional_meta(l.meta(key));
          },
          py::arg("key"), "The first provenance value with this key, or None")
      .def("to_recording", &report::to_recording,
           "The log as a Recording: measured knob position, the load cell's force")
      .def("__len__", &report::TelemetryLog::size)
      .def("__repr__", [](const report::TelemetryLog& l) {
        return fmt::format("<gearshift.TelemetryLog {} cycles from {}>", l.size(), l.origin);
      });
  using report::TelemetryLog;
  Columns<TelemetryLog>(log)
      .add("time_s", &TelemetryLog::time_s)
      .add("selection_m", &TelemetryLog::selection_m)
      .add("engagement_m", &TelemetryLog::engagement_m)
      .add("commanded_force_selection_n", &TelemetryLog::commanded_force_selection_n)
      .add("commanded_force_engagement_n", &TelemetryLog::commanded_force_engagement_n)
      .add("sensor_force_selection_n", &TelemetryLog::sensor_force_selection_n)
      .add("sensor_force_engagement_n", &TelemetryLog::sensor_force_engagement_n)
      .add("ramp_scale", &TelemetryLog::ramp_scale)
      .add("fault", &TelemetryLog::fault)
      .add("flags", &TelemetryLog::flags)
      .bind_columns("Every column as a numpy array, by its CSV name");

  m.def(
      "read_telemetry",
      [](const std::filesystem::path& path) {
        return run_interruptible([&](const std::atomic<bool>* stop) {
          return report::read_telemetry_log(path.string(), stop);
        });
      },
      py::arg("path"), "Reads a telemetry log (gearshift simulate --log)");

  m.def(
      "read_csv",
      [](const std::filesystem::path& path) {
        const io::CsvTable table = run_interruptible([&](const std::atomic<bool>* stop) {
          return io::read_numeric_csv(path.string(), stop);
        });
        py::dict columns;
        for (std::size_t c = 0; c < table.header.size(); ++c) {
          columns[py::str(table.header[c])] = to_array(table.columns[c]);
        }
        return columns;
      },
      py::arg("path"),
      "A numeric CSV file (one header row, '#' comment lines first) as {column: numpy array}");
}

// A curve at a number (a float back) or at every element of an array (an
// array of the same shape back).
py::object evaluate_curve(const gearbox::Curve& curve, const py::object& x) {
  if (py::isinstance<py::float_>(x) || py::isinstance<py::int_>(x)) {
    return py::float_(curve(x.cast<double>()));
  }
  const auto at = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(x);
  if (!at) {
    throw InputError("x_m", "expected a number or an array of numbers");
  }
  py::array_t<double> force(std::vector<py::ssize_t>(at.shape(), at.shape() + at.ndim()));
  const double* in = at.data();
  double* out = force.mutable_data();
  for (py::ssize_t i = 0; i < at.size(); ++i) {
    out[i] = curve(in[i]);
  }
  return force;
}

void bind_gearboxes(py::module_& m) {
  py::enum_<gearbox::Interpolation>(m, "Interpolation")
      .value("LINEAR", gearbox::Interpolation::Linear)
      .value("MONOTONE_CUBIC", gearbox::Interpolation::MonotoneCubic);

  py::class_<gearbox::Curve>(m, "Curve",
                             "A profile curve: the operator's force [N] against position [m]")
      .def_property_readonly(
          "x_m", [](const gearbox::Curve& c) { return to_array(c.x()); }, "The knots' positions")
      .def_property_readonly(
          "force_n", [](const gearbox::Curve& c) { return to_array(c.y()); }, "The knots' forces")
      .def_property_readonly("interpolation", &gearbox::Curve::interpolation)
      .def_property_readonly("peak_abs_n", &gearbox::Curve::peak_abs,
                             "Largest |force| of the knots")
      .def("__call__", &evaluate_curve, py::arg("x_m"),
           "The force at x (a number, or an array of any shape), end values held outside")
      .def("__len__", [](const gearbox::Curve& c) { return c.x().size(); })
      .def("__bool__", [](const gearbox::Curve& c) { return !c.empty(); });

  py::class_<gearbox::GearProfile>(m, "Gear", "One gear of a profile (docs/gearbox-format.md)")
      .def_readonly("name", &gearbox::GearProfile::name)
      .def_readonly("plane", &gearbox::GearProfile::plane, "Index into Gearbox.planes")
      .def_readonly("direction", &gearbox::GearProfile::direction,
                    "+1: engaged at +engagement, -1: at -engagement")
      .def_readonly("engaged_m", &gearbox::GearProfile::engaged_m)
      .def_readonly("engage_threshold_m", &gearbox::GearProfile::engage_threshold_m)
      .def_readonly("disengage_threshold_m", &gearbox::GearProfile::disengage_threshold_m)
      .def_readonly("sync_start_m", &gearbox::GearProfile::sync_start_m)
      .def_readonly("sync_end_m", &gearbox::GearProfile::sync_end_m)
      .def_readonly("sync_impulse_n_s", &gearbox::GearProfile::sync_impulse_n_s)
      .def_readonly("end_stop_m", &gearbox::GearProfile::end_stop_m)
      .def_readonly("end_stop_stiffness_n_per_m", &gearbox::GearProfile::end_stop_stiffness_n_per_m)
      .def_readonly("end_stop_damping_n_s_per_m", &gearbox::GearProfile::end_stop_damping_n_s_per_m)
      .def_readonly("damping_n_s_per_m", &gearbox::GearProfile::damping_n_s_per_m)
      .def_readonly("backlash_m", &gearbox::GearProfile::backlash_m)
      .def_readonly("push", &gearbox::GearProfile::push, "Force along s moving toward the gear")
      .def_readonly("pull", &gearbox::GearProfile::pull, "Force along s moving back to neutral")
      .def_readonly("across", &gearbox::GearProfile::across,
                    "Force across the gate against s (empty: the selection springs)")
      .def("__repr__", [](const gearbox::GearProfile& g) {
        return fmt::format("<gearshift.Gear {}>", g.name);
      });

  py::class_<gearbox::GearboxProfile>(m, "Gearbox",
                                      "A gearbox profile: what makes the lever feel like one "
                                      "gearbox (docs/gearbox-format.md)")
      .def_static(
          "from_toml",
          [](const std::string& text, const std::string& origin) {
            return io::parse_gearbox_profile(text, origin);
          },
          py::arg("text"), py::arg("origin") = "<string>",
          "A profile from TOML text; InputError names origin, line and key")
      .def_readonly("name", &gearbox::GearboxProfile::name)
      .def_readonly("description", &gearbox::GearboxProfile::description)
      .def_readonly("notes", &gearbox::GearboxProfile::notes)
      .def_readonly("origin", &gearbox::GearboxProfile::origin, "The file or built-in name")
      .def_property_readonly("format_version", &gearbox::GearboxProfile::format_version)
      .def_property_readonly("fingerprint", &io::gearbox_profile_fingerprint,
                             "fnv1a64 of the profile's content, as telemetry logs record it")
      .def_property_readonly(
          "planes",
          [](const gearbox::GearboxProfile& p) {
            py::list planes;
            for (const gearbox::Plane& plane : p.planes) {
              planes.append(py::dict(py::arg("name") = plane.name,
                                     py::arg("selection_m") = plane.selection_m));
            }
            return planes;
          },
          "[{name, selection_m}] in order of selection")
      .def_readonly("gears", &gearbox::GearboxProfile::gears)
      .def(
          "gear",
          [](const gearbox::GearboxProfile& p, const std::string& name) {
            const gearbox::GearProfile* gear = p.find_gear(name);
            if (gear == nullptr) {
              throw InputError("gear", fmt::format("{} has no gear '{}'", p.name, name));
            }
            return *gear;
          },
          py::arg("name"), "The gear called name ('1', 'R')")
      .def_property_readonly(
          "crossgate", [](const gearbox::GearboxProfile& p) { return p.selection.crossgate; },
          "Force along +selection against selection in the lane")
      .def_property_readonly(
          "reverse", [](const gearbox::GearboxProfile& p) { return p.selection.reverse; },
          "Force crossing into R (the inhibitor), beyond reverse_boundary_m")
      .def_property_readonly(
          "reverse_boundary_m",
          [](const gearbox::GearboxProfile& p) { return p.selection.reverse_boundary_m; })
      .def_property_readonly("peak_force_n", &session::profile_peak_force_n,
                             "Largest |force| of any curve's knots")
      .def(
          "force_shortfalls",
          [](const gearbox::GearboxProfile& p, const std::string& device) {
            const sim::LeverModel model = io::load_device_preset(device, "device");
            py::list parts;
            for (const session::ForceShortfall& s : session::force_shortfalls(p, model)) {
              parts.append(py::dict(py::arg("part") = s.part, py::arg("where") = s.where,
                                    py::arg("peak_n") = s.peak_n));
            }
            return parts;
          },
          py::arg("device") = std::string(io::kDefaultDevicePreset),
          "The parts whose peak force the device cannot give at the knob (gearbox check --device)")
      .def("to_toml", &io::format_gearbox_profile, "The profile as gearshift writes it")
      .def(
          "save",
          [](const gearbox::GearboxProfile& p, const std::filesystem::path& path, bool force) {
            check_output(path.string(), force, "path");
            io::write_gearbox_profile(path.string(), p);
          },
          py::arg("path"), py::arg("force") = false,
          "Writes the profile as TOML (checked, atomically); an existing file only with force=True")
      .def("__repr__", [](const gearbox::GearboxProfile& p) {
        return fmt::format("<gearshift.Gearbox {} ({} gears) from {}>", p.name, p.gears.size(),
                           p.origin);
      });

  m.def(
      "load_gearbox",
      [](const std::filesystem::path& name_or_path) {
        return io::load_gearbox_profile(name_or_path.string(), "gearbox");
      },
      py::arg("name_or_path"), "A built-in profile by name (gearbox_names()) or a TOML file");
  m.def("gearbox_names", &io::embedded_gearbox_names, "The built-in gearbox profiles");
  m.def("device_names", &io::embedded_preset_names, "The built-in device presets");
}

}  // namespace

void bind_data(py::module_& module) {
  bind_recordings(module);
  bind_gearboxes(module);
}

}  // namespace gearshift::python
