#include "stability/method_factory.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>

#include "core/input_error.hpp"

namespace gearshift::stability {

namespace {

struct Named {
  MethodKind kind;
  const char* name;
};
constexpr Named kNames[] = {{MethodKind::None, "none"},         {MethodKind::Fixed, "fixed"},
                            {MethodKind::Adaptive, "adaptive"}, {MethodKind::Tdpa, "tdpa"},
                            {MethodKind::Mbpa, "mbpa"},         {MethodKind::Mmbpa, "mmbpa"}};

double parse_number(std::string_view text, std::string_view where, std::string_view spec,
                    std::string_view key) {
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc{} || ptr != end || !std::isfinite(value)) {
    throw InputError(std::string(where), "'" + std::string(spec) + "': " + std::string(key) +
                                             " must be a finite number, got '" + std::string(text) +
                                             "'");
  }
  return value;
}

void require(bool ok, std::string_view where, std::string_view spec, const std::string& what) {
  if (!ok) {
    throw InputError(std::string(where), "'" + std::string(spec) + "': " + what);
  }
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
        out.fixed_damping_n_s_per_m = parse_number(text, where, spec, key);
        require(out.fixed_damping_n_s_per_m >= 0.0, where, spec, "b must be >= 0 N s/m");
        break;
      }
      case MethodKind::Adaptive: {
        const double value = parse_number(text, where, spec, key);
        require(value >= 0.0, where, spec, std::string(key) + " must be >= 0 N s/m");
        if (key == "free") {
          out.adaptive.free_n_s_per_m = value;
        } else if (key.size() >= 2 && key[0] == 'g') {
          int index = -1;
          const auto [ptr, ec] = std::from_chars(key.data() + 1, key.data() + key.size(), index);
          require(ec == std::errc{} && ptr == key.data() + key.size() && index >= 0 &&
                      index < static_cast<int>(kMaxDampingContexts),
                  where, spec, bad_key + "free or g0..g" + std::to_string(kMaxDampingContexts - 1));
          out.adaptive.per_context_n_s_per_m[static_cast<std::size_t>(index)] = value;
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
        const double value = parse_number(text, where, spec, key);
        if (key == "amax") {
          require(value > 0.0, where, spec, "amax must be > 0 N s/m");
          out.tdpa.max_damping_n_s_per_m = value;
        } else if (key == "vmin") {
          require(value > 0.0, where, spec, "vmin must be > 0 m/s");
          out.tdpa.velocity_floor_m_s = value;
        } else if (key == "cap") {
          require(value >= 0.0, where, spec, "cap must be >= 0 J");
          out.tdpa.energy_cap_j = value;
        } else if (key == "credit") {
          require(value >= 0.0, where, spec, "credit must be >= 0 N s/m");
          out.tdpa.damping_credit_n_s_per_m = value;
          out.tdpa_credit_given = true;
        } else if (key == "step") {
          require(value > 0.0, where, spec, "step must be > 0 N");
          out.tdpa.max_force_step_n = value;
        } else if (key == "stepfrac") {
          require(value > 0.0, where, spec, "stepfrac must be > 0");
          out.tdpa.max_force_step_fraction = value;
        } else {
          require(false, where, spec, bad_key + "amax, vmin, cap, credit, step, stepfrac or ref");
        }
        break;
      }
      case MethodKind::Mbpa:
      case MethodKind::Mmbpa: {
        require(key == "cell", where, spec, bad_key + "cell");
        const double value = parse_number(text, where, spec, key);
        require(value > 0.0 && value <= 1e-3, where, spec, "cell must be in (0, 1e-3] m");
        out.mbpa.cell_width_m = value;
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
