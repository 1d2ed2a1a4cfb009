// A lumped-parameter model of a manual gearbox's shift mechanism as felt at
// the knob: the physics behind the recorder (session/recorder.hpp), the
// "known model" whose synthetic recordings the extraction is scored on.
//
// One point mass at the knob (the knob-reflected mass of lever, linkage,
// rails and sleeve, plus the gripping hand's) moves in the knob plane
// {x: selection, y: engagement}. Forces of the mechanism (thesis 2.5, 3.3;
// docs/recorder.md; the numbers are assumptions):
//   engagement axis, per gear along s = direction * y (>= 0 toward the gear):
//     neutral detent | linkage Coulomb friction, rigid or with optional
//     presliding compliance (the push/return hysteresis: cable hysteresis),
//     and light damping | strut (pre-sync) ramp | blocker ring: a stiff
//     contact that holds the sleeve while the cone friction brings the speed
//     difference to zero, then indexes away | free fly | dog-teeth chamfers
//     (second bump, random tooth alignment per engagement) | in-gear detent
//     pulling in | elastic end stop;
//   selection axis: bias springs toward the rest plane, crossgate detents,
//     a one-way reverse inhibitor before the R plane, Coulomb friction,
//     damping, lateral stops; gate walls couple the axes (no selection
//     beyond the backlash while engaged, no engagement outside a gate).
// Everything is passive: springs and detents derive from a potential,
// contacts are unilateral spring-dampers whose slip only dissipates, friction
// and damping oppose motion. energy_j() is the stored energy (kinetic plus
// potential) for checking that.
//
// Stepping (step()) is real-time safe: noexcept, no allocation, bounded.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "gearshift/core/vec.hpp"

namespace gearshift::physics {

// Parameter defaults are typical nominal values (assumptions); the model
// files set every one.
struct ModelPlane {
  std::string name;
  double selection_m{0.0};  // from the neutral rest point
};

// Cone synchronizer constants shared by every gear (Socin & Walters,
// SAE 680008).
struct SynchronizerParams {
  double cone_friction{0.1};           // mu_c
  double cone_half_angle_rad{0.1134};  // alpha (6.5 deg)
  double lever_ratio{5.0};             // i: knob travel per sleeve travel
  double linkage_efficiency{0.85};     // eta: sleeve force = eta * i * knob force
  // The blocker contact at knob level: stiff, so the knob stays nearly still
  // while it blocks (assumption).
  double blocker_stiffness_n_per_m{1.0e5};
  // Hunt-Crossley: damping force = this * penetration * penetration rate.
  double blocker_damping_n_s_per_m2{1.0e6};
  // After Delta-omega = 0 the ring chamfers turn the ring back: the contact
  // then slips once it carries more than this force, which falls to zero
  // over index_travel_m.
  double index_force_n{10.0};
  double index_travel_m{0.0008};
};

// Where the engagement axis's neutral detent sits, a structural choice of
// the model family:
//  - Centre: a ball in a notch of the shift rail, centred on the lane
//    (force -A sin(pi y / w) for |y| < w: it resists leaving neutral);
//  - LaneEdge: a ridge along the lane's edge that every gate's entry climbs
//    over, wherever along the lane the knob meets it (a raised-cosine hill
//    of half width w whose far foot is the lane edge: it resists entering a
//    gate up to its crest and pulls in after it).
enum class NeutralDetent { Centre, LaneEdge };

// Friction of one axis: Coulomb friction_n when sliding, Karnopp stick below
// the breakaway; with a Stribeck velocity, the sliding friction falls from
// the breakaway (static_friction_n) toward friction_n as exp(-(v / v_s)^2).
struct FrictionLaw {
  double static_friction_n{0.0};      // breakaway; 0: the same as friction_n
  double stribeck_velocity_m_s{0.0};  // 0: plain Coulomb
};

// Features of the engagement axis common to every gear, at the knob.
struct EngagementParams {
  NeutralDetent neutral_detent{NeutralDetent::Centre};
  double neutral_detent_peak_n{12.0};
  double neutral_detent_half_width_m{0.0055};  // force zero again at +-this
  double friction_n{3.0};                      // linkage Coulomb friction
  FrictionLaw friction_law;
  // Presliding stiffness of that friction (Dahl's sigma: the slope of the
  // friction force against travel after a reversal, the compliance of
  // cable, seals and bushings before they slip; the force approaches
  // friction_n as 1 - exp(-sigma x / friction_n), dissipating on the way).
  // 0: rigid, the knob sticks (Karnopp).
  double friction_stiffness_n_per_m{0.0};
  double damping_n_s_per_m{8.0};
  double strut_force_n{12.0};     // pre-sync: the struts press the ring on the cone
  double strut_ramp_m{0.001};     // rise (and fall) of the strut force
  double strut_release_m{0.002};  // the strut force ends this far past the blocker
  double dog_stiffness_n_per_m{3.0e4};
  double dog_damping_n_s_per_m{15.0};
  double dog_slip_force_n{12.0};          // force that turns the free gear against its drag
  double dog_chamfer_depth_m{0.0015};     // travel over the chamfers at worst alignment
  double pull_in_force_n{8.0};            // in-gear detent assist (final engagement)
  double pull_in_length_m{0.016};         // starts this far before the engaged position
  double in_gear_detent_width_m{0.0015};  // the steep part around the engaged position
  double end_stop_stiffness_n_per_m{8.0e4};
  double end_stop_damping_n_s_per_m{60.0};
};

struct SelectionParams {
  std::size_t rest_plane{0};
  double friction_n{2.0};
  FrictionLaw friction_law;
  // false: the bias springs and crossgate detents act on the selector only
  // in the neutral lane; entering a gate the rail takes the selector over
  // and their force on the knob fades to zero over spring_release_depth_m
  // (a potential in the selector's coordinate, which the gate holds at its
  // plane: x~ = plane + (x - plane) g(depth), g from 1 to 0 over the depth).
  bool springs_in_gates{true};
  double spring_release_depth_m{0.003};
  double damping_n_s_per_m{5.0};
  double bias_preload_n{10.0};
  double bias_rate_n_per_m{1000.0};
  double neutral_play_m{0.00075};  // half width of the bias spring's soft centre
  double crossgate_detent_peak_n{4.0};
  double crossgate_detent_half_width_m{0.003};
  double neutral_lane_half_width_m{0.008};  // |engagement| below this: free to select
  double gate_half_width_m{0.00075};        // selection play in a gate (backlash)
  double gate_funnel_width_m{0.002};        // extra half width at a gate's mouth
  double gate_funnel_depth_m{0.003};
  double wall_stiffness_n_per_m{6.0e4};
  double wall_damping_n_s_per_m{30.0};
  double stop_min_m{-0.05};
  double stop_max_m{0.05};
};

// A one-way gate before the reverse plane: pushing toward R from `from_m`
// to `to_m` meets a bump of `force_n` (rising and falling over ramp_m at its
// ends); coming back is free. It re-arms once the knob is back before from_m.
struct ReverseInhibitorParams {
  bool present{false};
  double from_m{0.0};
  double to_m{0.0};  // the side of R
  double force_n{35.0};
  double ramp_m{0.001};
};

struct ModelGear {
  std::string name;
  std::size_t plane{0};
  int direction{+1};
  // Positions along s from neutral, increasing (knob level).
  double ring_contact_m{0.015};  // pre-sync: struts push the ring onto the cone
  double blocker_m{0.016};       // sleeve chamfers meet the blocker ring
  double dog_m{0.031};           // sleeve meets the gear's dog teeth
  double engaged_m{0.050};       // bottom of the in-gear detent: rest when engaged
  double end_stop_m{0.054};
  // Synchronizer of this gear.
  double reflected_inertia_kg_m2{0.01};          // J: what the cone must bring to speed
  double speed_difference_dynamic_rad_s{100.0};  // engine on, typical shift
  double speed_difference_static_rad_s{2.0};     // engine off: nearly none
  double cone_count{1.0};                        // effective friction faces
  double cone_radius_m{0.04};
};

struct GearboxModelParams {
  std::string name;     // "C635"
  std::string gearbox;  // the gearbox profile (pattern) it models: "c635"
  std::string description;
  std::string origin;  // the file (or embedded data/models path) it was loaded from
  std::vector<std::string> notes;
  double knob_mass_kg{0.6};  // reflected moving mass, without the hand
  SynchronizerParams synchronizer;
  EngagementParams engagement;
  SelectionParams selection;
  ReverseInhibitorParams reverse_inhibitor;
  std::vector<ModelPlane> planes;
  std::vector<ModelGear> gears;

  // Index of the gear called `name`, or gears.size().
  std::size_t find_gear(const std::string& name) const noexcept;
  // The gear in `plane` toward `direction`, or nullptr.
  const ModelGear* gear_in(std::size_t plane, int direction) const noexcept;
};

// Sync impulse at the knob implied by the cone equations: the integral over
// the blocking interval of the axial force at the knob (blocker contact plus
// strut), int F dt = J * dw * sin(alpha) / (n * mu * R * eta * i)
// (from Socin & Walters, SAE 680008). The operator's impulse adds what the linkage
// friction takes and less the momentum the knob brings into the contact.
double sync_impulse_n_s(const GearboxModelParams& params, std::size_t gear,
                        double speed_difference_rad_s) noexcept;

// Where the synchronizer of a gear is in the current engagement.
enum class SyncPhase { Idle, Blocking, Indexing, Passed };

class GearboxModel {
 public:
  // Throws std::invalid_argument on inconsistent parameters (the loader
  // reports bad files as InputError before this).
  explicit GearboxModel(GearboxModelParams params);

  const GearboxModelParams& params() const noexcept { return params_; }

  // Mass the operator's grip adds to the moving mass (kg).
  void set_attached_mass_kg(double mass_kg) noexcept;
  double moving_mass_kg() const noexcept { return params_.knob_mass_kg + attached_mass_kg_; }

  // Knob at rest at `position_m`, time 0, every gear re-armed; a knob placed
  // in a gate past the blocker (dog teeth) has that gear synchronized (meshed).
  void reset(Vec2 position_m = {}) noexcept;
  // The speed difference and the dog-tooth alignment (0: teeth meet gaps,
  // 1: tip to tip, worst) the next engagement of `gear` meets; takes effect
  // whenever that gear is back in neutral.
  void arm_gear(std::size_t gear, double speed_difference_rad_s, double tooth_alignment) noexcept;

  // Advances by dt with `operator_force_n` applied to the knob over the step
  // (semi-implicit Euler; stiff contacts want dt <= 1e-4 s).
  void step(Vec2 operator_force_n, double dt_s) noexcept;

  double time_s() const noexcept { return time_s_; }
  Vec2 position_m() const noexcept { return position_m_; }
  Vec2 velocity_m_s() const noexcept { return velocity_m_s_; }
  // Force of the mechanism on the knob over the last step (without friction).
  Vec2 mechanism_force_n() const noexcept { return mechanism_force_n_; }

  // The elastic (position-dependent, conservative) mechanism force at a
  // point, with the current latch states: what an operator who knows the
  // gearbox anticipates. Contacts, friction and damping are left out.
  Vec2 elastic_force_at(Vec2 position_m) const noexcept;

  // The reverse inhibitor's part of elastic_force_at (selection, N).
  double reverse_inhibitor_force_n(double selection_m) const noexcept {
    return inhibitor_force_n(selection_m);
  }

  // Kinetic plus potential energy stored in the mechanism (J).
  double energy_j() const noexcept;

  // The gear whose gate the knob is in beyond the neutral lane, or -1.
  int active_gear() const noexcept { return active_gear_; }
  SyncPhase sync_phase(std::size_t gear) const noexcept { return states_[gear].phase; }
  double remaining_speed_difference_rad_s(std::size_t gear) const noexcept {
    return states_[gear].speed_difference_rad_s;
  }
  // Knob-level force of the blocker contact over the last step (>= 0).
  double blocker_force_n() const noexcept { return blocker_force_n_; }
  bool reverse_inhibitor_armed() const noexcept { return inhibitor_armed_; }

 private:
  // Piecewise-linear force along one coordinate with its potential
  // (U(x) = -int F dx from the first knot); zero outside the knots.
  struct Profile {
    std::vector<double> x;
    std::vector<double> force;
    std::vector<double> potential;
    void finish();
    double force_at(double at) const noexcept;
    double potential_at(double at) const noexcept;
  };
  struct GearState {
    SyncPhase phase{SyncPhase::Idle};
    double speed_difference_rad_s{0.0};
    double blocker_surface_m{0.0};
    bool dog_passed{false};
    double dog_surface_m{0.0};
    double dog_travel_m{0.0};  // chamfer travel this engagement
    double armed_speed_difference_rad_s{0.0};
    double armed_alignment{0.5};
  };

  void rearm(std::size_t gear) noexcept;
  int gear_at(Vec2 position_m) const noexcept;
  std::size_t nearest_plane(double selection_m) const noexcept;
  double selection_elastic_n(double x) const noexcept;
  double selection_potential_j(double x) const noexcept;
  // The selector's coordinate x~ at a knob position (x itself unless the
  // springs let go in the gates) and d(x~)/dx, d(x~)/dy.
  struct SelectorCoordinate {
    double x{0.0};
    double dx{1.0};
    double dy{0.0};
  };
  SelectorCoordinate selector_coordinate(Vec2 p) const noexcept;
  double ridge_offset_m(double y) const noexcept;  // from the lane-edge ridge's crest
  double neutral_detent_n(double y) const noexcept;
  double neutral_detent_potential_j(double y) const noexcept;
  Vec2 wall_force(Vec2 p, Vec2 v, double* potential_j) const noexcept;
  double gear_elastic_n(std::size_t gear, double s) const noexcept;
  double gear_potential_j(std::size_t gear, double s) const noexcept;
  double inhibitor_force_n(double x) const noexcept;
  double inhibitor_potential_j(double x) const noexcept;

  GearboxModelParams params_;
  double attached_mass_kg_{0.0};
  std::vector<Profile> gear_profiles_;  // strut ramp + in-gear detent, per gear
  Profile inhibitor_;                   // along the distance travelled toward R
  double inhibitor_sign_{-1.0};
  std::vector<GearState> states_;
  double time_s_{0.0};
  Vec2 position_m_{};
  Vec2 velocity_m_s_{};
  Vec2 mechanism_force_n_{};
  // The engagement friction's force against +y motion (Dahl), |f| <= friction_n.
  double friction_force_n_{0.0};
  double blocker_force_n_{0.0};
  int active_gear_{-1};
  bool inhibitor_armed_{true};
};

}  // namespace gearshift::physics
