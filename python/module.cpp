// The Python module `gearshift` (docs/python.md): the library's recordings,
// telemetry logs, gearbox profiles, fitting, extraction, validation and
// simulation, with numpy arrays for the data and dicts for the summaries
// (the same objects the CLI's --json prints). A thin layer: every check and
// every message is the library's, so a bad input raises gearshift.InputError
// with the one line the CLI prints after "gearshift: error: ".
#include <csignal>
#include <exception>
#include <string>

#include <nlohmann/json.hpp>
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/core/text.hpp"

namespace gearshift::python {
namespace {

std::atomic<bool> g_interrupted{false};
struct sigaction g_previous_sigint {};

extern "C" void on_sigint(int /*signal*/) { g_interrupted.store(true); }

bool on_main_thread() {
  const py::module_ threading = py::module_::import("threading");
  return threading.attr("current_thread")().is(threading.attr("main_thread")());
}

}  // namespace

InterruptScope::InterruptScope() {
  if (!on_main_thread()) {
    return;  // only the main thread hears signals; elsewhere a call runs to its end
  }
  g_interrupted.store(false);
  struct sigaction action {};
  action.sa_handler = on_sigint;
  sigemptyset(&action.sa_mask);
  installed_ = sigaction(SIGINT, &action, &g_previous_sigint) == 0;
}

InterruptScope::~InterruptScope() {
  if (installed_) {
    sigaction(SIGINT, &g_previous_sigint, nullptr);
  }
}

const std::atomic<bool>* InterruptScope::stop() const noexcept {
  return installed_ ? &g_interrupted : nullptr;
}

bool InterruptScope::interrupted() const noexcept { return installed_ && g_interrupted.load(); }

void throw_stopped() { throw Stopped(); }

py::object to_python(const nlohmann::json& value) {
  switch (value.type()) {
    case nlohmann::json::value_t::null:
    case nlohmann::json::value_t::discarded:
      return py::none();
    case nlohmann::json::value_t::boolean:
      return py::bool_(value.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(value.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(value.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float:
      return py::float_(value.get<double>());
    case nlohmann::json::value_t::string:
      return py::str(value.get_ref<const std::string&>());
    case nlohmann::json::value_t::array: {
      py::list list;
      for (const nlohmann::json& item : value) {
        list.append(to_python(item));
      }
      return list;
    }
    case nlohmann::json::value_t::object: {
      py::dict dict;
      for (const auto& [key, item] : value.items()) {
        dict[py::str(key)] = to_python(item);
      }
      return dict;
    }
    case nlohmann::json::value_t::binary:
      break;
  }
  return py::none();
}

py::list metadata_list(const std::vector<std::pair<std::string, std::string>>& metadata) {
  py::list list;
  for (const auto& [key, value] : metadata) {
    list.append(py::make_tuple(key, value));
  }
  return list;
}

}  // namespace gearshift::python

PYBIND11_MODULE(gearshift, module) {
  namespace py = pybind11;
  module.doc() =
      "gearshift: recordings, gearbox profiles, fitting, extraction, validation and simulation "
      "of a haptic gearshift lever (docs/python.md)";
  module.attr("__version__") = GEARSHIFT_VERSION;

  // A ValueError, so that code catching bad values catches it; `where` is the
  // file (with line or key path) or the argument at fault.
  static py::exception<gearshift::InputError> input_error(module, "InputError", PyExc_ValueError);
  input_error.doc() =
      "Bad input: str(error) is the one-line message the CLI prints after 'gearshift: error: '; "
      "error.where names the file (with line or key) or the argument at fault.";
  // By value: pybind11 stores a void (*)(std::exception_ptr).
  // NOLINTNEXTLINE(performance-unnecessary-value-param)
  py::register_exception_translator([](std::exception_ptr thrown) {
    try {
      if (thrown) {
        std::rethrow_exception(thrown);
      }
    } catch (const gearshift::InputError& error) {
      const auto type = py::reinterpret_borrow<py::object>(input_error);
      py::object instance = type(gearshift::first_line(error.what()));
      instance.attr("where") = error.where();
      PyErr_SetObject(input_error.ptr(), instance.ptr());
    } catch (const gearshift::Stopped&) {
      PyErr_SetNone(PyExc_KeyboardInterrupt);
    }
  });

  gearshift::python::bind_data(module);
  gearshift::python::bind_analysis(module);
}
