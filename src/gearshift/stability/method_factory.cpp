#include "gearshift/stability/method_factory.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/value_range.hpp"

namespace gearshift::stability {

namespace {

struct Named {
  MethodKind kind;
  const char* name;
};
constexpr Named kNames[] = {{MethodKind::None, "none"},         {MethodKind::Fixed, "fixed"},
                            {MethodKind::Adaptive, "adaptive"}, {MethodKind::Tdpa, "tdpa"},
                            {MethodKind::Mbpa, "mbpa"},         {MethodKind::Mmbpa, "mmbpa"}};

// The plausible range of every parameter, by "method:key" (docs/stability.md
// lists them with these reasons). The parser does not know the device: what
// a device's damping and rate allow is the session's judgement (its checks),
// and a bound from Colgate's b > KT/2 + |B| would refuse the 5-60 N s/m that
// the hand's own damping makes work (docs/stability.md, "Parameter ranges").
constexpr ValueRange kVirtualDamping{.min = 0.0, .max = 200.0, .unit = "N s/m"};
constexpr KeyRange kMethodRanges[] = {
    // The grips' own damping is 5-30 N s/m and the gears' identified 5-30 N s/m;
    // 200 N s/m already takes 100 N at a 0.5 m/s shift.
    {"fixed:b", kVirtualDamping},
    {"adaptive:free", kVirtualDamping},
    {"adaptive:gN", kVirtualDamping},
    // alpha_max: default 50, 200 tried on the gearbox; 1000 leaves 5x.
    {"tdpa:amax", positive_up_to(1000.0, "N s/m")},
    {"tdpa:vmin", {.min = 1e-6, .max = 0.1, .unit = "m/s"}},
    // The energy cap: default 1 mJ, a press's stored energy is ~10 mJ.
    {"tdpa:cap", {.min = 0.0, .max = 1.0, .unit = "J"}},
    // The device's own damping at the knob is 0.38-0.57 N s/m on the presets;
    // a credit above the device's damping is not passive (docs/stability.md).
    {"tdpa:credit", {.min = 0.0, .max = 10.0, .unit = "N s/m"}},
    {"tdpa:step", positive_up_to(10.0, "N")},
    {"tdpa:stepfrac", positive_up_to(1.0, "")},
    // The MBPA memory: 8192 cells; wider than 1 mm a cell loses the wall's shape.
    {"mbpa:cell", positive_up_to(1e-3, "m")},
};

void require(bool ok, std::string_view where, std::string_view spec, const std::string& what) {
  if (!ok) {
    throw InputError(std::string(where), "'" + std::string(spec) + "': " + what);
  }
}

// The value of `key` (written `text`) inside the range of `parameter`.
double parse_number(std::string_view text, std::string_view where, std::string_view spec,
                    std::string_view key, std::string_view parameter) {
  const ValueRange* range = nullptr;
  for (const KeyRange& entry : kMethodRanges) {
    if (entry.key == parameter) {
      range = &entry.range;
    }
  }
  if (range == nullptr) {
    throw std::logic_error("no range for method parameter " + std::string(parameter));
  }
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc{} || ptr != end) {
    require(
        false, where, spec,
        std::string(key) + ": expected " + describe(*range) + ", got '" + std::string(text) + "'");
  }
  require(range->contains(value), where, spec,
          std::string(key) + ": " + out_of_range(*range, value));
  return value;
}

}  // namespace

const std::vector<std::string>& method_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const Named& n : kNames) {
      out.emplace_back(n.name);
    }
    return out;
  }();
  return names;
}

RangeTable method_parameter_ranges() { return kMethodRanges; }

const char* to_string(MethodKind kind) noexcept {
  for (const Named& n : kNames) {
    if (n.kind == kind) {
      return n.name;
    }
  }
  return "none";
}

MethodSpec parse_method_spec(std::string_view spec, std::string_view where,
                             std::string_view also_valid) {
  const std::size_t colon = spec.find(':');
  const std::string_view name = spec.substr(0, colon);
  MethodSpec out;
  bool known = false;
  for (const Named& n : kNames) {
    if (name == n.name) {
      out.kind = n.kind;
      known = true;
    }
  }
  if (!known) {
    std::string valid;
    for (const Named& n : kNames) {
      valid += (valid.empty() ? "" : ", ") + std::string(n.name);
    }
    if (!also_valid.empty()) {
      valid += ", or " + std::string(also_valid);
    }
    throw InputError(std::string(where), "unknown stability method '" + std::string(name) +
                                             "': expected one of " + valid +
                                             " (optionally followed by :key=value,...)");
  }
  if (colon == std::string_view::npos) {
    return out;
  }
  std::string_view rest = spec.substr(colon + 1);
  require(!rest.empty(), where, spec, "expected key=value after ':'");
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    const std::string_view item = rest.substr(0, comma);
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
    const std::size_t eq = item.find('=');
    require(eq != std::string_view::npos && eq > 0, where, spec,
            "expected key=value, got '" + std::string(item) + "'");
    const std::string_view key = item.substr(0, eq);
    const std::string_view text = item.substr(eq + 1);
    const std::string bad_key =
        "unknown key '" + std::string(key) + "' for " + std::string(name) + ": expected ";
    switch (out.kind) {
      case MethodKind::None:
        require(false, where, spec, "'none' takes no parameters");
        break;
      case MethodKind::Fixed: {
        require(key == "b", where, spec, bad_key + "b");
        out.fixed_damping_n_s_per_m = parse_number(text, where, spec, key, "fixed:b");
        break;
      }
      case MethodKind::Adaptive: {
        if (key == "free") {
          out.adaptive.free_n_s_per_m = parse_number(text, where, spec, key, "adaptive:free");
        } else if (key.size() >= 2 && key[0] == 'g') {
          int index = -1;
          const auto [ptr, ec] = std::from_chars(key.data() + 1, key.data() + key.size(), index);
          require(ec == std::errc{} && ptr == key.data() + key.size() && index >= 0 &&
                      index < static_cast<int>(kMaxDampingContexts),
                  where, spec, bad_key + "free or g0..g" + std::to_string(kMaxDampingContexts - 1));
          out.adaptive.per_context_n_s_per_m[static_cast<std::size_t>(index)] =
              parse_number(text, where, spec, key, "adaptive:gN");
        } else {
          require(false, where, spec,
                  bad_key + "free or g0..g" + std::to_string(kMaxDampingContexts - 1));
        }
        out.adaptive_given = true;
        break;
      }
      case MethodKind::Tdpa: {
        if (key == "ref") {
          require(text == "ve" || text == "zero", where, spec, "ref must be 've' or 'zero'");
          out.tdpa.reference =
              text == "ve" ? EnergyReference::VirtualEnvironment : EnergyReference::Zero;
          break;
        }
        const auto value = [&](std::string_view parameter) {
          return parse_number(text, where, spec, key, parameter);
        };
        if (key == "amax") {
          out.tdpa.max_damping_n_s_per_m = value("tdpa:amax");
        } else if (key == "vmin") {
          out.tdpa.velocity_floor_m_s = value("tdpa:vmin");
        } else if (key == "cap") {
          out.tdpa.energy_cap_j = value("tdpa:cap");
        } else if (key == "credit") {
          out.tdpa.damping_credit_n_s_per_m = value("tdpa:credit");
          out.tdpa_credit_given = true;
        } else if (key == "step") {
          out.tdpa.max_force_step_n = value("tdpa:step");
        } else if (key == "stepfrac") {
          out.tdpa.max_force_step_fraction = value("tdpa:stepfrac");
        } else {
          require(false, where, spec, bad_key + "amax, vmin, cap, credit, step, stepfrac or ref");
        }
        break;
      }
      case MethodKind::Mbpa:
      case MethodKind::Mmbpa: {
        require(key == "cell", where, spec, bad_key + "cell");
        out.mbpa.cell_width_m = parse_number(text, where, spec, key, "mbpa:cell");
        out.mbpa_cell_given = true;
        break;
      }
    }
  }
  return out;
}

std::unique_ptr<AxisMethod> make_axis_method(const MethodSpec& spec, const AxisContext& axis) {
  switch (spec.kind) {
    case MethodKind::None:
      return std::make_unique<NoMethod>();
    case MethodKind::Fixed:
      return std::make_unique<FixedDamping>(spec.fixed_damping_n_s_per_m);
    case MethodKind::Adaptive:
      return std::make_unique<AdaptiveDamping>(spec.adaptive);
    case MethodKind::Tdpa: {
      const TdpaParams params = spec.tdpa;
      return std::make_unique<Tdpa>(params);
    }
    case MethodKind::Mbpa:
    case MethodKind::Mmbpa: {
      MbpaParams params = spec.mbpa;
      params.modified = spec.kind == MethodKind::Mmbpa;
      params.delay_cycles = axis.command_delay_cycles;
      if (!spec.mbpa_cell_given) {
        params.cell_width_m = std::max(params.cell_width_m, axis.resolution_m);
      }
      // Assumption: measured-position noise of a few counts (the presets
      // have 2 counts rms), so a dead band of 16 counts, at least 2 um.
      // Measured: 4 or 8 counts let noise flip the branch and the wall
      // creeps or chatters at 4 kHz (docs/stability.md).
      params.deadband_m = std::max(params.deadband_m, 16.0 * axis.resolution_m);
      return std::make_unique<Mbpa>(params);
    }
  }
  return std::make_unique<NoMethod>();
}

std::unique_ptr<AxisStabilityFilter> make_stability_filter(const MethodSpec& selection,
                                                           const MethodSpec& engagement,
                                                           const AxisContext& selection_axis,
                                                           const AxisContext& engagement_axis) {
  return std::make_unique<AxisStabilityFilter>(make_axis_method(selection, selection_axis),
                                               make_axis_method(engagement, engagement_axis));
}

}  // namespace gearshift::stability
