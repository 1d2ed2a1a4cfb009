// Stability methods by name, as the command line spells them:
//
//   NAME[:key=value[,key=value...]]
//
//   none                      plain virtual coupling
//   fixed[:b=N_S_PER_M]       constant damping (default 5 N s/m)
//   adaptive[:free=B,g0=B,g1=B,...]
//                             damping per renderer context (engaged gear index
//                             g0.., or contact for a wall); values identified
//                             by the caller when not given
//   tdpa[:amax=,vmin=,cap=,credit=,step=,stepfrac=,ref=ve|zero]
//                             time-domain passivity (stability/tdpa.hpp)
//   mbpa[:cell=M]             memory-based, pointwise
//   mmbpa[:cell=M]            memory-based, cumulative energy bound (1-4 kHz)
//
// Keys: amax = alpha_max (N s/m), vmin = velocity floor (m/s), cap = energy
// cap (J), credit = device damping credit (N s/m; default 0, the
// conservative choice: the display's own work then never exceeds zero), step = PC force slew per
// sample (N), cell = MBPA memory cell (m). Each value has a plausible range
// (method_parameter_ranges(), docs/stability.md); anything else is an
// InputError naming the spec, the key and the range.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "gearshift/core/value_range.hpp"
#include "gearshift/stability/adaptive_damping.hpp"
#include "gearshift/stability/axis_method.hpp"
#include "gearshift/stability/mbpa.hpp"
#include "gearshift/stability/stability_filter.hpp"
#include "gearshift/stability/tdpa.hpp"

namespace gearshift::stability {

enum class MethodKind { None, Fixed, Adaptive, Tdpa, Mbpa, Mmbpa };

// The plausible range of each parameter, by "method:key" ("fixed:b",
// "adaptive:gN" for g0..g15, "mbpa:cell" also for mmbpa).
RangeTable method_parameter_ranges();

// The method names in the order of docs/stability.md.
const std::vector<std::string>& method_names();
const char* to_string(MethodKind kind) noexcept;

struct MethodSpec {
  MethodKind kind{MethodKind::None};
  double fixed_damping_n_s_per_m{5.0};
  AdaptiveDampingTable adaptive{};
  bool adaptive_given{false};  // false: the caller identifies the table
  TdpaParams tdpa{};
  bool tdpa_credit_given{false};
  MbpaParams mbpa{};
  bool mbpa_cell_given{false};
};

// What the methods need to know about the device, per knob axis.
struct AxisContext {
  double rate_hz{1000.0};
  int command_delay_cycles{0};
  double device_damping_n_s_per_m{0.0};  // knob-equivalent physical damping
  double resolution_m{0.0};              // knob-equivalent encoder count
};

// Throws InputError(where, ...) naming the spec and what was expected.
// `also_valid` names what else the caller accepts in place of a method (a
// session's "auto"), so an unknown name's one line lists it too.
MethodSpec parse_method_spec(std::string_view spec, std::string_view where,
                             std::string_view also_valid = {});

// Fills defaults that depend on the device (credit, cell width, delay).
std::unique_ptr<AxisMethod> make_axis_method(const MethodSpec& spec, const AxisContext& axis);

std::unique_ptr<AxisStabilityFilter> make_stability_filter(const MethodSpec& selection,
                                                           const MethodSpec& engagement,
                                                           const AxisContext& selection_axis,
                                                           const AxisContext& engagement_axis);

}  // namespace gearshift::stability
