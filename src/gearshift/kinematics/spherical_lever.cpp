#include "gearshift/kinematics/spherical_lever.hpp"

#include <algorithm>
#include <cmath>

#include "gearshift/core/constants.hpp"

namespace gearshift::kinematics {
namespace {

struct Trig {
  double s1, c1, s2, c2;
};

Trig trig(JointAngles q) noexcept {
  return {std::sin(q.theta1_rad), std::cos(q.theta1_rad), std::sin(q.theta2_rad),
          std::cos(q.theta2_rad)};
}

// u = s21 x s22 with s21 = (0, -c1, -s1), s22 = (-c2, 0, s2) (eq. 2.1-2.2).
Vec3 axis_cross(const Trig& t) noexcept { return {-t.c1 * t.s2, t.s1 * t.c2, -t.c1 * t.c2}; }

// |u|, eq. 2.3: h^2 = c1^2 + c2^2 - c1^2 c2^2 (= c1^2 + s1^2 c2^2).
double axis_cross_norm(const Trig& t) noexcept {
  return std::sqrt(t.c1 * t.c1 + t.s1 * t.s1 * t.c2 * t.c2);
}

// Keep 5 degrees away from the horizon, where p_z -> 0 and the inverse
// kinematics lose precision; the device's own joint limits are far tighter.
constexpr double kHorizonMarginRad = 5.0 * kPi / 180.0;

}  // namespace

Vec3 SphericalLever::knob_position(JointAngles q) const noexcept {
  const Trig t = trig(q);
  return axis_cross(t) * (radius_m() / axis_cross_norm(t));
}

LeverPose SphericalLever::pose(JointAngles q) const noexcept {
  const Trig t = trig(q);
  const Vec3 u = axis_cross(t);
  const double h = axis_cross_norm(t);
  // du/dtheta1, du/dtheta2
  const Vec3 du1{t.s1 * t.s2, t.c1 * t.c2, t.s1 * t.c2};
  const Vec3 du2{-t.c1 * t.c2, -t.s1 * t.s2, t.c1 * t.s2};
  // dh/dtheta1 = -s1 c1 s2^2 / h, dh/dtheta2 = -s1^2 s2 c2 / h
  const double dh1 = -t.s1 * t.c1 * t.s2 * t.s2 / h;
  const double dh2 = -t.s1 * t.s1 * t.s2 * t.c2 / h;
  const double r = radius_m();
  // p = R u / h; d(R u / h) = R (du / h - u dh / h^2)
  return {u * (r / h), {(du1 / h - u * (dh1 / (h * h))) * r, (du2 / h - u * (dh2 / (h * h))) * r}};
}

JointAngles SphericalLever::joint_angles(const Vec3& p) const noexcept {
  // theta1 = atan(-p_y / p_z), theta2 = atan(p_x / p_z) (eq. 2.4) written with
  // atan2 so the quadrant is right on the upper hemisphere (p_z < 0).
  return {std::atan2(p.y, -p.z), std::atan2(-p.x, -p.z)};
}

PassiveJointAngles SphericalLever::passive_joint_angles(const Vec3& p) const noexcept {
  const double r = radius_m();
  return {std::asin(std::clamp(p.x / r, -1.0, 1.0)), std::asin(std::clamp(-p.y / r, -1.0, 1.0))};
}

Vec2 SphericalLever::knob_coordinates(JointAngles q) const noexcept {
  return knob_from_cartesian(knob_position(q));
}

JointAngles SphericalLever::joint_angles_from_knob(Vec2 knob_m) const noexcept {
  const double r = radius_m();
  const double px = knob_m.y;
  const double py = knob_m.x;
  const double pz = -std::sqrt(std::max(0.0, r * r - px * px - py * py));
  return joint_angles({px, py, pz});
}

bool SphericalLever::knob_reachable(Vec2 knob_m) const noexcept {
  const double r = radius_m();
  const double max_planar = r * std::cos(kHorizonMarginRad);
  return is_finite(knob_m) && dot(knob_m, knob_m) <= max_planar * max_planar;
}

Mat32 SphericalLever::position_jacobian(JointAngles q) const noexcept { return pose(q).jacobian; }

Mat2 SphericalLever::knob_jacobian(JointAngles q) const noexcept {
  const Mat32 j = position_jacobian(q);
  // Rows: selection = p_y, engagement = p_x.
  return {j.col0.y, j.col1.y, j.col0.x, j.col1.x};
}

Vec2 SphericalLever::knob_velocity(JointAngles q, Vec2 joint_velocity_rad_s) const noexcept {
  return knob_jacobian(q) * joint_velocity_rad_s;
}

Vec2 SphericalLever::joint_torque_from_knob_force(JointAngles q, Vec2 knob_force_n) const noexcept {
  return knob_jacobian(q).transposed() * knob_force_n;
}

Vec2 SphericalLever::knob_force_from_joint_torque(JointAngles q,
                                                  Vec2 joint_torque_nm) const noexcept {
  return knob_jacobian(q).transposed().inverse() * joint_torque_nm;
}

double SphericalLever::gravity_potential_j(JointAngles q, double mass_kg,
                                           double com_m) const noexcept {
  // Height above the pivot is -z; U = m g (com/R) (-p_z).
  const Vec3 p = knob_position(q);
  return mass_kg * kStandardGravity_m_s2 * (com_m / radius_m()) * (-p.z);
}

Vec2 SphericalLever::gravity_joint_torque(JointAngles q, double mass_kg,
                                          double com_m) const noexcept {
  const Mat32 j = position_jacobian(q);
  const Vec3 weight{0.0, 0.0, mass_kg * kStandardGravity_m_s2};
  return j.transpose_times(weight) * (com_m / radius_m());
}

}  // namespace gearshift::kinematics
