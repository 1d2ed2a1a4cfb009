// What the binding translation units share: numpy arrays from the library's
// vectors, Python objects from its JSON summaries, and a call into the
// library that Ctrl-C can stop.
#pragma once

#include <algorithm>
#include <atomic>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

namespace gearshift::python {

namespace py = pybind11;

// A new numpy array holding a copy of `values` (the caller may change it
// without touching the library's object).
template <typename T>
py::array_t<T> to_array(const std::vector<T>& values) {
  py::array_t<T> array(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), array.mutable_data());
  return array;
}

// A JSON value as the json module would load it: dict, list, str, int,
// float, bool or None.
py::object to_python(const nlohmann::json& value);

// '#' metadata lines ("key: value" pairs in file order) as a list of
// (key, value) tuples: a key may repeat.
py::list metadata_list(const std::vector<std::pair<std::string, std::string>>& metadata);

// Runs `work` with the GIL released; while it runs, Ctrl-C (SIGINT, when
// called from the main thread) sets the stop flag the library polls, and the
// library's gearshift::Stopped becomes KeyboardInterrupt. `work` takes the
// flag: work(const std::atomic<bool>* stop).
class InterruptScope {
 public:
  InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;
  ~InterruptScope();
  const std::atomic<bool>* stop() const noexcept;
  bool interrupted() const noexcept;

 private:
  bool installed_{false};
};

[[noreturn]] void throw_stopped();

template <typename Work>
auto run_interruptible(Work&& work) {
  InterruptScope scope;
  auto result = [&]() {
    py::gil_scoped_release release;
    return work(scope.stop());
  }();
  if (scope.interrupted()) {
    throw_stopped();  // a run that returns early on a stop (simulate) ends here
  }
  return result;
}

void bind_data(py::module_& module);      // recordings, logs, CSV, gearboxes, devices
void bind_analysis(py::module_& module);  // fit, extract, validate, simulate

}  // namespace gearshift::python
