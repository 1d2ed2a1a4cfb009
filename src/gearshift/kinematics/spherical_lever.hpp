// Kinematics of the spherical 2-DOF gearshift lever (thesis section 2.4,
// eq. 2.1-2.4). Two actuated revolute joints: joint 1 turns about
// s11 = (1,0,0) and tilts the knob across the gates (selection axis), joint 2
// turns about s12 = (0,1,0) and tilts it along a gate (engagement axis).
//
// Frame (the thesis figure 2.9 did not survive, so this is our reading of the
// equations): at theta1 = theta2 = 0 the knob sits at p = (0, 0, -R), i.e. the
// lever stands upright along -z; gravity therefore points along +z.
//
// Knob coordinates (what recordings and rendering use), in metres:
//   selection  = p_y  (positive toward the higher gears' planes)
//   engagement = p_x  (positive toward the odd gears)
// They are the knob's displacement from the neutral rest point projected on
// the horizontal plane, as a linear sensor at the knob would measure it.
// A Vec2 in knob space always means {x: selection, y: engagement}.
#pragma once

#include "gearshift/core/vec.hpp"

namespace gearshift::kinematics {

struct LeverGeometry {
  double lever_length_m{0.20};  // pivot centre to the knob's base
  double knob_height_m{0.03};   // passive prismatic extension of the knob
  // Distance from the pivot to the knob's grip point: the sphere radius R.
  constexpr double radius_m() const noexcept { return lever_length_m + knob_height_m; }
};

struct JointAngles {
  double theta1_rad{0.0};  // actuated joint 1, about s11 = x
  double theta2_rad{0.0};  // actuated joint 2, about s12 = y
};

// Passive joints of the spherical linkage, eq. 2.4.
struct PassiveJointAngles {
  double theta21_rad{0.0};
  double theta22_rad{0.0};
};

// Knob position and its Jacobian from one evaluation of the joint trig
// functions (the plant needs both at every physics sub-step).
struct LeverPose {
  Vec3 position_m{};  // p = R s31
  Mat32 jacobian{};   // dp/dtheta
};

inline constexpr Vec2 to_vec(JointAngles q) noexcept { return {q.theta1_rad, q.theta2_rad}; }
inline constexpr JointAngles to_joint_angles(Vec2 v) noexcept { return {v.x, v.y}; }

class SphericalLever {
 public:
  constexpr explicit SphericalLever(LeverGeometry geometry) noexcept : geometry_(geometry) {}

  constexpr const LeverGeometry& geometry() const noexcept { return geometry_; }
  constexpr double radius_m() const noexcept { return geometry_.radius_m(); }

  // p = R s31, s31 = (s21 x s22) / |s21 x s22| (eq. 2.3).
  Vec3 knob_position(JointAngles q) const noexcept;
  // Inverse kinematics, eq. 2.4 (atan2 form, valid on the upper hemisphere p_z < 0).
  JointAngles joint_angles(const Vec3& p) const noexcept;
  PassiveJointAngles passive_joint_angles(const Vec3& p) const noexcept;

  // Knob (selection, engagement) coordinates <-> joint angles.
  Vec2 knob_coordinates(JointAngles q) const noexcept;
  JointAngles joint_angles_from_knob(Vec2 knob_m) const noexcept;
  // True when the knob point lies on the reachable upper hemisphere with a
  // margin that keeps the knob Jacobian well conditioned.
  bool knob_reachable(Vec2 knob_m) const noexcept;

  // dp/dtheta (3x2): column i is the derivative with respect to joint i.
  Mat32 position_jacobian(JointAngles q) const noexcept;
  LeverPose pose(JointAngles q) const noexcept;
  // Knob space views of a pose: {selection = p_y, engagement = p_x}.
  static constexpr Vec2 knob_from_cartesian(const Vec3& p) noexcept { return {p.y, p.x}; }
  static constexpr Vec2 knob_velocity_at(const LeverPose& pose,
                                         Vec2 joint_velocity_rad_s) noexcept {
    return knob_from_cartesian(pose.jacobian * joint_velocity_rad_s);
  }
  static constexpr Vec2 joint_torque_from_knob_force_at(const LeverPose& pose,
                                                        Vec2 knob_force_n) noexcept {
    return pose.jacobian.transpose_times({knob_force_n.y, knob_force_n.x, 0.0});
  }
  // d(selection, engagement)/d(theta1, theta2) (2x2).
  Mat2 knob_jacobian(JointAngles q) const noexcept;

  Vec2 knob_velocity(JointAngles q, Vec2 joint_velocity_rad_s) const noexcept;
  // Virtual work: tau = J^T F, with F the knob force along (selection, engagement).
  Vec2 joint_torque_from_knob_force(JointAngles q, Vec2 knob_force_n) const noexcept;
  // F = J^-T tau; the knob Jacobian is regular everywhere on the workspace.
  Vec2 knob_force_from_joint_torque(JointAngles q, Vec2 joint_torque_nm) const noexcept;

  // Lever statics: a point mass m at distance com_m from the pivot along the
  // lever. Potential energy (zero at the pivot height) and the joint torque
  // gravity exerts, tau_g = -dU/dtheta = (com/R) J^T (0, 0, m g).
  double gravity_potential_j(JointAngles q, double mass_kg, double com_m) const noexcept;
  Vec2 gravity_joint_torque(JointAngles q, double mass_kg, double com_m) const noexcept;

 private:
  LeverGeometry geometry_;
};

}  // namespace gearshift::kinematics
