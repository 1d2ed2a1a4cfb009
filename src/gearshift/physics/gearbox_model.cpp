#include "gearshift/physics/gearbox_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "gearshift/core/constants.hpp"

namespace gearshift::physics {
namespace {

double sign_of(double value) noexcept { return value < 0.0 ? -1.0 : 1.0; }

// Unilateral spring-damper: the force pushing out of a penetration `pen`
// growing at `pen_rate`, never pulling (so the damper never holds the knob
// in the wall).
double contact_n(double pen_m, double pen_rate_m_s, double stiffness, double damping) noexcept {
  if (pen_m <= 0.0) {
    return 0.0;
  }
  return std::max(0.0, stiffness * pen_m + damping * pen_rate_m_s);
}

double contact_potential_j(double pen_m, double stiffness) noexcept {
  return pen_m > 0.0 ? 0.5 * stiffness * pen_m * pen_m : 0.0;
}

// Ball-in-notch detent centred at 0: F = -A sin(pi u / w) for |u| < w, so
// the force resists leaving the notch, peaks at |u| = w / 2 and is zero
// beyond w. Potential U = A w / pi (1 - cos(pi u / w)).
double detent_n(double u, double peak_n, double half_width_m) noexcept {
  if (std::abs(u) >= half_width_m) {
    return 0.0;
  }
  return -peak_n * std::sin(kPi * u / half_width_m);
}

double detent_potential_j(double u, double peak_n, double half_width_m) noexcept {
  const double depth = peak_n * half_width_m / kPi;
  if (std::abs(u) >= half_width_m) {
    return 2.0 * depth;
  }
  return depth * (1.0 - std::cos(kPi * u / half_width_m));
}

// One Karnopp friction update of a velocity: friction of at most the
// breakaway over dt stops the axis (stick), else the sliding friction at the
// trial speed (Coulomb, or Stribeck's fall from the breakaway) opposes the
// motion, never reversing it.
double apply_friction(double velocity_trial, double friction_n, const FrictionLaw& law, double dt_s,
                      double mass_kg) noexcept {
  const double breakaway_n = law.static_friction_n > 0.0 ? law.static_friction_n : friction_n;
  if (std::abs(velocity_trial) <= breakaway_n * dt_s / mass_kg) {
    return 0.0;
  }
  double sliding_n = friction_n;
  if (law.stribeck_velocity_m_s > 0.0) {
    const double ratio = velocity_trial / law.stribeck_velocity_m_s;
    sliding_n += (breakaway_n - friction_n) * std::exp(-ratio * ratio);
  }
  const double slowed = velocity_trial - sign_of(velocity_trial) * sliding_n * dt_s / mass_kg;
  return slowed * velocity_trial > 0.0 ? slowed : 0.0;
}

void require(bool ok, const std::string& what) {
  if (!ok) {
    throw std::invalid_argument("gearbox model: " + what);
  }
}

}  // namespace

std::size_t GearboxModelParams::find_gear(const std::string& gear_name) const noexcept {
  for (std::size_t g = 0; g < gears.size(); ++g) {
    if (gears[g].name == gear_name) {
      return g;
    }
  }
  return gears.size();
}

const ModelGear* GearboxModelParams::gear_in(std::size_t plane, int direction) const noexcept {
  for (const ModelGear& gear : gears) {
    if (gear.plane == plane && gear.direction == direction) {
      return &gear;
    }
  }
  return nullptr;
}

double sync_impulse_n_s(const GearboxModelParams& params, std::size_t gear,
                        double speed_difference_rad_s) noexcept {
  // Cone torque T_c = n mu_c F_s R_c / sin(alpha) with the sleeve force
  // F_s = eta i F_knob (Socin & Walters, SAE 680008; docs/recorder.md),
  // and J d(dw)/dt = -T_c, so the knob impulse that brings dw to zero
  // is int F_knob dt = J dw sin(alpha) / (n mu_c R_c eta i), whatever the push.
  const SynchronizerParams& sync = params.synchronizer;
  const ModelGear& g = params.gears[gear];
  return g.reflected_inertia_kg_m2 * speed_difference_rad_s * std::sin(sync.cone_half_angle_rad) /
         (g.cone_count * sync.cone_friction * g.cone_radius_m * sync.linkage_efficiency *
          sync.lever_ratio);
}

void GearboxModel::Profile::finish() {
  potential.assign(x.size(), 0.0);
  for (std::size_t k = 1; k < x.size(); ++k) {
    // U = -int F dx, trapezoid exact for a linear segment.
    potential[k] = potential[k - 1] - 0.5 * (force[k] + force[k - 1]) * (x[k] - x[k - 1]);
  }
}

double GearboxModel::Profile::force_at(double at) const noexcept {
  if (x.empty() || at <= x.front() || at >= x.back()) {
    return 0.0;
  }
  const auto upper = std::upper_bound(x.begin(), x.end(), at);
  const auto k = static_cast<std::size_t>(upper - x.begin()) - 1;
  const double t = (at - x[k]) / (x[k + 1] - x[k]);
  return force[k] + t * (force[k + 1] - force[k]);
}

double GearboxModel::Profile::potential_at(double at) const noexcept {
  if (x.empty() || at <= x.front()) {
    return 0.0;
  }
  if (at >= x.back()) {
    return potential.back();
  }
  const auto upper = std::upper_bound(x.begin(), x.end(), at);
  const auto k = static_cast<std::size_t>(upper - x.begin()) - 1;
  const double d = at - x[k];
  const double slope = (force[k + 1] - force[k]) / (x[k + 1] - x[k]);
  return potential[k] - (force[k] * d + 0.5 * slope * d * d);
}

GearboxModel::GearboxModel(GearboxModelParams params) : params_(std::move(params)) {
  const GearboxModelParams& p = params_;
  require(p.knob_mass_kg > 0.0, "knob mass must be positive");
  require(!p.planes.empty(), "no planes");
  require(!p.gears.empty(), "no gears");
  require(p.selection.rest_plane < p.planes.size(), "rest plane out of range");
  const SelectionParams& sel = p.selection;
  const EngagementParams& eng = p.engagement;
  if (eng.neutral_detent == NeutralDetent::Centre) {
    require(sel.neutral_lane_half_width_m > eng.neutral_detent_half_width_m * 0.5,
            "the neutral lane must hold the neutral detent's crest");
  } else {
    require(sel.neutral_lane_half_width_m > eng.neutral_detent_half_width_m * 2.0,
            "the neutral lane must hold the lane-edge ridge");
  }
  require(sel.springs_in_gates || sel.spring_release_depth_m > 0.0,
          "the selection springs' release depth must be positive");
  require(eng.friction_stiffness_n_per_m == 0.0 || eng.friction_law.stribeck_velocity_m_s == 0.0,
          "engagement friction is either presliding (Dahl) or Stribeck, not both");
  for (const ModelGear& gear : p.gears) {
    require(gear.plane < p.planes.size(), "gear " + gear.name + ": plane out of range");
    require(gear.direction == 1 || gear.direction == -1, "gear " + gear.name + ": direction");
    require(sel.neutral_lane_half_width_m < gear.ring_contact_m &&
                gear.ring_contact_m + eng.strut_ramp_m <= gear.blocker_m &&
                gear.blocker_m + eng.strut_release_m + eng.strut_ramp_m < gear.dog_m &&
                gear.dog_m < gear.engaged_m && gear.engaged_m < gear.end_stop_m,
            "gear " + gear.name +
                ": positions must increase lane < ring < blocker < dog < "
                "engaged < end stop");
    require(gear.engaged_m - eng.pull_in_length_m > gear.blocker_m + eng.strut_release_m,
            "gear " + gear.name + ": the pull-in must start after the strut release");
    require(eng.in_gear_detent_width_m < eng.pull_in_length_m * 0.5 &&
                gear.engaged_m + eng.in_gear_detent_width_m < gear.end_stop_m + 0.01,
            "gear " + gear.name + ": in-gear detent width");
    require(gear.reflected_inertia_kg_m2 > 0.0 && gear.cone_count > 0.0 && gear.cone_radius_m > 0.0,
            "gear " + gear.name + ": synchronizer");
  }
  const ReverseInhibitorParams& inh = p.reverse_inhibitor;
  if (inh.present) {
    const double length = std::abs(inh.to_m - inh.from_m);
    require(length > 2.0 * inh.ramp_m && inh.ramp_m > 0.0, "reverse inhibitor band");
    inhibitor_sign_ = sign_of(inh.to_m - inh.from_m);
    // Along q = distance travelled toward R from from_m.
    // A bump: up over ramp_m, level, down again over ramp_m by the end.
    inhibitor_.x = {0.0, inh.ramp_m, length - inh.ramp_m, length};
    inhibitor_.force = {0.0, -inh.force_n, -inh.force_n, 0.0};
    inhibitor_.finish();
  }
  // Per gear: the strut ramp (pre-sync) and the in-gear detent, force along s.
  for (const ModelGear& gear : p.gears) {
    Profile strut;
    const double release_m = gear.blocker_m + eng.strut_release_m;
    strut.x = {gear.ring_contact_m, gear.ring_contact_m + eng.strut_ramp_m, release_m,
               release_m + eng.strut_ramp_m};
    strut.force = {0.0, -eng.strut_force_n, -eng.strut_force_n, 0.0};
    strut.finish();
    Profile detent;
    const double start_m = gear.engaged_m - eng.pull_in_length_m;
    const double w = eng.in_gear_detent_width_m;
    // Beyond the end stop the force stays (the stop holds the knob there).
    detent.x = {start_m, start_m + 0.25 * eng.pull_in_length_m, gear.engaged_m - w,
                gear.engaged_m + w, gear.end_stop_m + 0.02};
    detent.force = {0.0, eng.pull_in_force_n, eng.pull_in_force_n, -eng.pull_in_force_n,
                    -eng.pull_in_force_n};
    detent.finish();
    gear_profiles_.push_back(std::move(strut));
    gear_profiles_.push_back(std::move(detent));
  }
  states_.resize(p.gears.size());
  for (std::size_t g = 0; g < p.gears.size(); ++g) {
    states_[g].armed_speed_difference_rad_s = p.gears[g].speed_difference_dynamic_rad_s;
  }
  reset({});
}

void GearboxModel::set_attached_mass_kg(double mass_kg) noexcept {
  attached_mass_kg_ = std::max(0.0, mass_kg);
}

void GearboxModel::reset(Vec2 position_m) noexcept {
  time_s_ = 0.0;
  position_m_ = position_m;
  velocity_m_s_ = {};
  mechanism_force_n_ = {};
  friction_force_n_ = 0.0;
  blocker_force_n_ = 0.0;
  inhibitor_armed_ = true;
  for (std::size_t g = 0; g < states_.size(); ++g) {
    rearm(g);
  }
  active_gear_ = gear_at(position_m_);
  if (active_gear_ >= 0) {
    // Starting inside a gate past the blocker: that gear is engaged.
    const auto g = static_cast<std::size_t>(active_gear_);
    const ModelGear& gear = params_.gears[g];
    const double s = gear.direction * position_m_.y;
    if (s > gear.blocker_m) {
      states_[g].phase = SyncPhase::Passed;
      states_[g].speed_difference_rad_s = 0.0;
    }
    if (s > gear.dog_m) {
      states_[g].dog_passed = true;
    }
  }
}

void GearboxModel::arm_gear(std::size_t gear, double speed_difference_rad_s,
                            double tooth_alignment) noexcept {
  if (gear >= states_.size()) {
    return;
  }
  states_[gear].armed_speed_difference_rad_s = std::max(0.0, speed_difference_rad_s);
  states_[gear].armed_alignment = std::clamp(tooth_alignment, 0.0, 1.0);
  if (static_cast<int>(gear) != active_gear_) {
    rearm(gear);
  }
}

void GearboxModel::rearm(std::size_t gear) noexcept {
  GearState& state = states_[gear];
  const ModelGear& g = params_.gears[gear];
  state.phase = SyncPhase::Idle;
  state.speed_difference_rad_s = state.armed_speed_difference_rad_s;
  state.blocker_surface_m = g.blocker_m;
  state.dog_passed = false;
  state.dog_surface_m = g.dog_m;
  state.dog_travel_m = state.armed_alignment * params_.engagement.dog_chamfer_depth_m;
}

std::size_t GearboxModel::nearest_plane(double selection_m) const noexcept {
  std::size_t best = 0;
  double best_distance = std::abs(selection_m - params_.planes[0].selection_m);
  for (std::size_t p = 1; p < params_.planes.size(); ++p) {
    const double distance = std::abs(selection_m - params_.planes[p].selection_m);
    if (distance < best_distance) {
      best_distance = distance;
      best = p;
    }
  }
  return best;
}

int GearboxModel::gear_at(Vec2 position_m) const noexcept {
  if (std::abs(position_m.y) <= params_.selection.neutral_lane_half_width_m) {
    return -1;
  }
  const std::size_t plane = nearest_plane(position_m.x);
  const int direction = position_m.y > 0.0 ? 1 : -1;
  for (std::size_t g = 0; g < params_.gears.size(); ++g) {
    if (params_.gears[g].plane == plane && params_.gears[g].direction == direction) {
      return static_cast<int>(g);
    }
  }
  return -1;
}

double GearboxModel::selection_elastic_n(double x) const noexcept {
  const SelectionParams& sel = params_.selection;
  // Bias springs toward the rest plane: soft inside the neutral play, then
  // preload + rate (bias springs toward 3-4, as workshop manuals describe
  // them; the preload and the rate are assumptions).
  const double d = x - params_.planes[sel.rest_plane].selection_m;
  const double a = std::abs(d);
  const double bias = a <= sel.neutral_play_m
                          ? sel.bias_preload_n * a / sel.neutral_play_m
                          : sel.bias_preload_n + sel.bias_rate_n_per_m * (a - sel.neutral_play_m);
  double force = -sign_of(d) * bias;
  for (std::size_t p = 0; p < params_.planes.size(); ++p) {
    if (p != sel.rest_plane) {
      force += detent_n(x - params_.planes[p].selection_m, sel.crossgate_detent_peak_n,
                        sel.crossgate_detent_half_width_m);
    }
  }
  return force;
}

double GearboxModel::selection_potential_j(double x) const noexcept {
  const SelectionParams& sel = params_.selection;
  const double a = std::abs(x - params_.planes[sel.rest_plane].selection_m);
  double energy = 0.0;
  if (a <= sel.neutral_play_m) {
    energy = 0.5 * sel.bias_preload_n * a * a / sel.neutral_play_m;
  } else {
    const double beyond = a - sel.neutral_play_m;
    energy = 0.5 * sel.bias_preload_n * sel.neutral_play_m + sel.bias_preload_n * beyond +
             0.5 * sel.bias_rate_n_per_m * beyond * beyond;
  }
  for (std::size_t p = 0; p < params_.planes.size(); ++p) {
    if (p != sel.rest_plane) {
      energy += detent_potential_j(x - params_.planes[p].selection_m, sel.crossgate_detent_peak_n,
                                   sel.crossgate_detent_half_width_m);
    }
  }
  return energy;
}

GearboxModel::SelectorCoordinate GearboxModel::selector_coordinate(Vec2 p) const noexcept {
  const SelectionParams& sel = params_.selection;
  const double depth = std::abs(p.y) - sel.neutral_lane_half_width_m;
  if (sel.springs_in_gates || depth <= 0.0) {
    return {p.x, 1.0, 0.0};
  }
  const double plane_m = params_.planes[nearest_plane(p.x)].selection_m;
  const double offset = p.x - plane_m;
  if (std::abs(offset) > sel.gate_half_width_m + sel.gate_funnel_width_m) {
    return {p.x, 1.0, 0.0};  // against the lane's wall between the gates
  }
  if (depth >= sel.spring_release_depth_m) {
    return {plane_m, 0.0, 0.0};
  }
  const double g = 1.0 - depth / sel.spring_release_depth_m;
  return {plane_m + offset * g, g, -offset * sign_of(p.y) / sel.spring_release_depth_m};
}

double GearboxModel::ridge_offset_m(double y) const noexcept {
  // The ridge's crest lies one half width inside the lane's edge.
  return std::abs(y) - (params_.selection.neutral_lane_half_width_m -
                        params_.engagement.neutral_detent_half_width_m);
}

double GearboxModel::neutral_detent_n(double y) const noexcept {
  const EngagementParams& eng = params_.engagement;
  const double peak = eng.neutral_detent_peak_n;
  const double w = eng.neutral_detent_half_width_m;
  // A ridge is a notch turned over (-detent_n): it resists up to the crest
  // and pulls in after it.
  return eng.neutral_detent == NeutralDetent::Centre
             ? detent_n(y, peak, w)
             : -sign_of(y) * detent_n(ridge_offset_m(y), peak, w);
}

double GearboxModel::neutral_detent_potential_j(double y) const noexcept {
  const EngagementParams& eng = params_.engagement;
  const double peak = eng.neutral_detent_peak_n;
  const double w = eng.neutral_detent_half_width_m;
  return eng.neutral_detent == NeutralDetent::Centre
             ? detent_potential_j(y, peak, w)
             : detent_potential_j(w, peak, w) - detent_potential_j(ridge_offset_m(y), peak, w);
}

double GearboxModel::inhibitor_force_n(double x) const noexcept {
  if (!params_.reverse_inhibitor.present || !inhibitor_armed_) {
    return 0.0;
  }
  const double q = inhibitor_sign_ * (x - params_.reverse_inhibitor.from_m);
  return inhibitor_sign_ * inhibitor_.force_at(q);
}

double GearboxModel::inhibitor_potential_j(double x) const noexcept {
  if (!params_.reverse_inhibitor.present || !inhibitor_armed_) {
    return 0.0;
  }
  return inhibitor_.potential_at(inhibitor_sign_ * (x - params_.reverse_inhibitor.from_m));
}

double GearboxModel::gear_elastic_n(std::size_t gear, double s) const noexcept {
  return gear_profiles_[2 * gear].force_at(s) + gear_profiles_[2 * gear + 1].force_at(s);
}

double GearboxModel::gear_potential_j(std::size_t gear, double s) const noexcept {
  return gear_profiles_[2 * gear].potential_at(s) + gear_profiles_[2 * gear + 1].potential_at(s);
}

// Gate walls, lateral stops and blocked directions; adds the stored spring
// energy to *potential_j when given.
Vec2 GearboxModel::wall_force(Vec2 p, Vec2 v, double* potential_j) const noexcept {
  const SelectionParams& sel = params_.selection;
  const double k = sel.wall_stiffness_n_per_m;
  const double c = sel.wall_damping_n_s_per_m;
  Vec2 force{};
  double energy = 0.0;
  // Lateral stops of the selection travel.
  const double below = sel.stop_min_m - p.x;
  const double above = p.x - sel.stop_max_m;
  force.x += contact_n(below, -v.x, k, c) - contact_n(above, v.x, k, c);
  energy += contact_potential_j(below, k) + contact_potential_j(above, k);

  const double beyond_lane = std::abs(p.y) - sel.neutral_lane_half_width_m;
  if (beyond_lane > 0.0) {
    const double side = sign_of(p.y);
    const std::size_t plane = nearest_plane(p.x);
    const bool has_gear = params_.gear_in(plane, side > 0.0 ? 1 : -1) != nullptr;
    // Penetration of the engagement wall at the lane's edge (no gear there,
    // or the knob is between gates).
    const double engagement_pen = beyond_lane;
    double lateral_pen = -1.0;
    Vec2 lateral_gradient{};
    if (has_gear) {
      // The gate, widened by a funnel at its mouth (a chamfer of the gate
      // plate: a sloped wall, so its force also has an engagement part).
      const double dx = p.x - params_.planes[plane].selection_m;
      double half_width = sel.gate_half_width_m;
      double slope = 0.0;
      if (beyond_lane < sel.gate_funnel_depth_m) {
        half_width += sel.gate_funnel_width_m * (1.0 - beyond_lane / sel.gate_funnel_depth_m);
        slope = sel.gate_funnel_width_m / sel.gate_funnel_depth_m;
      }
      lateral_pen = std::abs(dx) - half_width;
      lateral_gradient = {sign_of(dx), slope * side};
    }
    if (!has_gear || (lateral_pen > 0.0 && engagement_pen < lateral_pen)) {
      // Out of the wall the shortest way: back into the lane.
      const double push = contact_n(engagement_pen, side * v.y, k, c);
      force.y -= side * push;
      energy += contact_potential_j(engagement_pen, k);
    } else if (lateral_pen > 0.0) {
      const double push = contact_n(lateral_pen, dot(lateral_gradient, v), k, c);
      force -= lateral_gradient * push;
      energy += contact_potential_j(lateral_pen, k);
    }
  }
  if (potential_j != nullptr) {
    *potential_j += energy;
  }
  return force;
}

Vec2 GearboxModel::elastic_force_at(Vec2 position_m) const noexcept {
  // Selection springs and detents through the selector's coordinate
  // (F = -dU(x~)/d(x, y)); the inhibitor acts on the knob's own x.
  const SelectorCoordinate selector = selector_coordinate(position_m);
  const double selector_n = selection_elastic_n(selector.x);
  Vec2 force{selector_n * selector.dx + inhibitor_force_n(position_m.x),
             selector_n * selector.dy + neutral_detent_n(position_m.y)};
  const int gear = gear_at(position_m);
  if (gear >= 0) {
    const auto g = static_cast<std::size_t>(gear);
    const double direction = params_.gears[g].direction;
    force.y += direction * gear_elastic_n(g, direction * position_m.y);
  }
  return force;
}

double GearboxModel::energy_j() const noexcept {
  const Vec2 p = position_m_;
  const Vec2 v = velocity_m_s_;
  double energy = 0.5 * moving_mass_kg() * dot(v, v);
  if (params_.engagement.friction_stiffness_n_per_m > 0.0) {
    // Dahl's storage function f^2 / (2 sigma): the element dissipates
    // f^2 |v| / F_c, so kinetic plus potential plus this never grows.
    energy +=
        0.5 * friction_force_n_ * friction_force_n_ / params_.engagement.friction_stiffness_n_per_m;
  }
  energy += selection_potential_j(selector_coordinate(p).x) + inhibitor_potential_j(p.x);
  energy += neutral_detent_potential_j(p.y);
  wall_force(p, v, &energy);
  if (active_gear_ >= 0) {
    const auto g = static_cast<std::size_t>(active_gear_);
    const ModelGear& gear = params_.gears[g];
    const GearState& state = states_[g];
    const double s = gear.direction * p.y;
    energy += gear_potential_j(g, s);
    if (state.phase != SyncPhase::Passed) {
      energy += contact_potential_j(s - state.blocker_surface_m,
                                    params_.synchronizer.blocker_stiffness_n_per_m);
    }
    if (!state.dog_passed) {
      energy +=
          contact_potential_j(s - state.dog_surface_m, params_.engagement.dog_stiffness_n_per_m);
    }
    energy +=
        contact_potential_j(s - gear.end_stop_m, params_.engagement.end_stop_stiffness_n_per_m);
  }
  return energy;
}

void GearboxModel::step(Vec2 operator_force_n, double dt_s) noexcept {
  if (!(dt_s > 0.0)) {
    return;
  }
  const Vec2 p = position_m_;
  const Vec2 v = velocity_m_s_;
  const EngagementParams& eng = params_.engagement;
  const SelectionParams& sel = params_.selection;
  const SynchronizerParams& sync = params_.synchronizer;

  Vec2 mechanism = elastic_force_at(p);
  mechanism.x -= sel.damping_n_s_per_m * v.x;
  mechanism.y -= eng.damping_n_s_per_m * v.y;
  mechanism += wall_force(p, v, nullptr);

  // Contacts of the engaged gear's synchronizer, dog teeth and end stop, along s.
  blocker_force_n_ = 0.0;
  if (active_gear_ >= 0) {
    const auto g = static_cast<std::size_t>(active_gear_);
    const ModelGear& gear = params_.gears[g];
    const GearState& state = states_[g];
    const double direction = gear.direction;
    const double s = direction * p.y;
    const double v_s = direction * v.y;
    double along_s = 0.0;
    if (state.phase != SyncPhase::Passed) {
      // Hunt-Crossley damping (proportional to the penetration): no force
      // step at first contact, so the impact is not a damper's jolt.
      const double pen = s - state.blocker_surface_m;
      blocker_force_n_ = contact_n(pen, v_s, sync.blocker_stiffness_n_per_m,
                                   sync.blocker_damping_n_s_per_m2 * std::max(0.0, pen));
      along_s -= blocker_force_n_;
    }
    if (!state.dog_passed) {
      along_s -= contact_n(s - state.dog_surface_m, v_s, eng.dog_stiffness_n_per_m,
                           eng.dog_damping_n_s_per_m);
    }
    along_s -= contact_n(s - gear.end_stop_m, v_s, eng.end_stop_stiffness_n_per_m,
                         eng.end_stop_damping_n_s_per_m);
    mechanism.y += direction * along_s;
  }
  mechanism_force_n_ = mechanism;

  // Semi-implicit Euler with Karnopp friction on the selection axis and, on
  // the engagement axis, Karnopp friction (rigid) or Dahl's presliding
  // friction (its force f opposes the motion, rising toward friction_n).
  const double mass = moving_mass_kg();
  Vec2 total = operator_force_n + mechanism;
  const bool presliding_friction = eng.friction_stiffness_n_per_m > 0.0;
  if (presliding_friction) {
    total.y -= friction_force_n_;
  }
  velocity_m_s_ = {
      apply_friction(v.x + dt_s * total.x / mass, sel.friction_n, sel.friction_law, dt_s, mass),
      presliding_friction ? v.y + dt_s * total.y / mass
                          : apply_friction(v.y + dt_s * total.y / mass, eng.friction_n,
                                           eng.friction_law, dt_s, mass)};
  position_m_ = p + velocity_m_s_ * dt_s;
  time_s_ += dt_s;
  if (presliding_friction && eng.friction_n > 0.0) {
    // Dahl (1968): df/dx = sigma (1 - f sgn(dx) / F_c), solved exactly over
    // the step: f relaxes toward +-F_c as exp(-sigma |dx| / F_c).
    const double dx = position_m_.y - p.y;
    if (dx != 0.0) {
      const double target = dx > 0.0 ? eng.friction_n : -eng.friction_n;
      const double decay =
          std::exp(-eng.friction_stiffness_n_per_m * std::abs(dx) / eng.friction_n);
      friction_force_n_ = target - (target - friction_force_n_) * decay;
    }
  }

  // Synchronizer: the cone torque from this step's blocker force brings the
  // speed difference down (J d(dw)/dt = -T_c, T_c = n mu F_s R / sin(alpha),
  // F_s = eta i F_knob; Socin & Walters, SAE 680008).
  if (active_gear_ >= 0) {
    const auto g = static_cast<std::size_t>(active_gear_);
    const ModelGear& gear = params_.gears[g];
    GearState& state = states_[g];
    const double s = gear.direction * position_m_.y;
    if (state.phase == SyncPhase::Idle && s > state.blocker_surface_m) {
      state.phase = state.speed_difference_rad_s > 0.0 ? SyncPhase::Blocking : SyncPhase::Indexing;
    }
    if (state.phase == SyncPhase::Blocking && blocker_force_n_ > 0.0) {
      // The struts press the ring on the cone too: the axial force on the
      // ring is the chamfer contact's plus the strut's.
      const double axial_knob_n = blocker_force_n_ - gear_profiles_[2 * g].force_at(s);
      const double sleeve_force_n = sync.linkage_efficiency * sync.lever_ratio * axial_knob_n;
      const double cone_torque_n_m = gear.cone_count * sync.cone_friction * sleeve_force_n *
                                     gear.cone_radius_m / std::sin(sync.cone_half_angle_rad);
      state.speed_difference_rad_s -= dt_s * cone_torque_n_m / gear.reflected_inertia_kg_m2;
      if (state.speed_difference_rad_s <= 0.0) {
        state.speed_difference_rad_s = 0.0;
        state.phase = SyncPhase::Indexing;
      }
    }
    if (state.phase == SyncPhase::Indexing) {
      // The ring chamfers give way: the contact slips above a cap that
      // falls to zero over the index travel (elasto-plastic, dissipative).
      const double travelled = state.blocker_surface_m - gear.blocker_m;
      const double cap_n =
          sync.index_force_n * std::max(0.0, 1.0 - travelled / sync.index_travel_m);
      const double k = sync.blocker_stiffness_n_per_m;
      if (k * (s - state.blocker_surface_m) > cap_n) {
        state.blocker_surface_m = s - cap_n / k;
      }
      if (state.blocker_surface_m - gear.blocker_m >= sync.index_travel_m) {
        state.phase = SyncPhase::Passed;
      }
    }
    if (!state.dog_passed && s > state.dog_surface_m) {
      // The chamfers turn the free gear (slip above the drag force) until
      // the teeth find the gaps: after alignment * chamfer depth of travel.
      const double k = eng.dog_stiffness_n_per_m;
      if (k * (s - state.dog_surface_m) > eng.dog_slip_force_n) {
        state.dog_surface_m = s - eng.dog_slip_force_n / k;
      }
      if (state.dog_surface_m - gear.dog_m >= state.dog_travel_m ||
          s - gear.dog_m >= state.dog_travel_m) {
        state.dog_passed = true;
      }
    }
  }

  // Latches: the reverse inhibitor re-arms once the knob is back on its
  // near side and disarms (its spring energy lost) once pushed through.
  if (params_.reverse_inhibitor.present) {
    const double q = inhibitor_sign_ * (position_m_.x - params_.reverse_inhibitor.from_m);
    const double length =
        std::abs(params_.reverse_inhibitor.to_m - params_.reverse_inhibitor.from_m);
    if (inhibitor_armed_ && q >= length) {
      inhibitor_armed_ = false;
    } else if (!inhibitor_armed_ && q <= 0.0) {
      inhibitor_armed_ = true;
    }
  }
  // A gear back in neutral (before its ring) meets a fresh synchronization.
  const int gear_now = gear_at(position_m_);
  for (std::size_t g = 0; g < states_.size(); ++g) {
    const GearState& state = states_[g];
    const bool used = state.phase != SyncPhase::Idle || state.dog_passed ||
                      state.dog_surface_m != params_.gears[g].dog_m;
    if (!used) {
      continue;
    }
    const bool away =
        static_cast<int>(g) != gear_now ||
        params_.gears[g].direction * position_m_.y < params_.gears[g].ring_contact_m - 0.002;
    if (away) {
      rearm(g);
    }
  }
  active_gear_ = gear_now;
}

}  // namespace gearshift::physics
