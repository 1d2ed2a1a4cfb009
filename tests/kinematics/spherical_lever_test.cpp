#include "gearshift/kinematics/spherical_lever.hpp"

#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "gearshift/core/constants.hpp"

namespace gearshift::kinematics {
namespace {

constexpr LeverGeometry kGeometry{0.20, 0.03};
// The device joint limits are about +-0.35 rad; test a wider square.
constexpr double kWorkspaceRad = 0.6;
constexpr int kGrid = 41;

template <typename F>
void for_each_pose(F&& f) {
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j) {
      const double t1 = -kWorkspaceRad + 2.0 * kWorkspaceRad * i / (kGrid - 1);
      const double t2 = -kWorkspaceRad + 2.0 * kWorkspaceRad * j / (kGrid - 1);
      f(JointAngles{t1, t2});
    }
  }
}

TEST(SphericalLever, UprightPoseHasKnobOnTopAtRadius) {
  const SphericalLever lever(kGeometry);
  const Vec3 p = lever.knob_position({0.0, 0.0});
  EXPECT_DOUBLE_EQ(p.x, 0.0);
  EXPECT_DOUBLE_EQ(p.y, 0.0);
  EXPECT_DOUBLE_EQ(p.z, -kGeometry.radius_m());
}

TEST(SphericalLever, KnobStaysOnSphereOfLeverRadius) {
  const SphericalLever lever(kGeometry);
  for_each_pose([&](JointAngles q) {
    EXPECT_NEAR(norm(lever.knob_position(q)), kGeometry.radius_m(), 1e-15);
  });
}

// Largest joint-angle error of q -> there -> back over the workspace grid.
template <typename RoundTrip>
double worst_round_trip_error_rad(RoundTrip&& round_trip) {
  double worst = 0.0;
  for_each_pose([&](JointAngles q) {
    const JointAngles back = round_trip(q);
    worst = std::max({worst, std::abs(back.theta1_rad - q.theta1_rad),
                      std::abs(back.theta2_rad - q.theta2_rad)});
  });
  return worst;
}

TEST(SphericalLever, ForwardInverseRoundTripWithinPicoradian) {
  const SphericalLever lever(kGeometry);
  const double worst = worst_round_trip_error_rad(
      [&](JointAngles q) { return lever.joint_angles(lever.knob_position(q)); });
  EXPECT_LE(worst, 1e-12);
  char text[32];
  std::snprintf(text, sizeof text, "%.3e", worst);
  RecordProperty("worst_round_trip_error_rad", text);
}

TEST(SphericalLever, KnobCoordinatesRoundTripWithinPicoradian) {
  const SphericalLever lever(kGeometry);
  const double worst = worst_round_trip_error_rad(
      [&](JointAngles q) { return lever.joint_angles_from_knob(lever.knob_coordinates(q)); });
  EXPECT_LE(worst, 1e-12);
}

TEST(SphericalLever, JointOneMovesSelectionJointTwoMovesEngagement) {
  const SphericalLever lever(kGeometry);
  const double r = kGeometry.radius_m();
  const double small = 1e-4;
  const Vec2 k1 = lever.knob_coordinates({small, 0.0});
  const Vec2 k2 = lever.knob_coordinates({0.0, small});
  EXPECT_NEAR(k1.x, r * small, 1e-10);  // selection
  EXPECT_NEAR(k1.y, 0.0, 1e-12);
  EXPECT_NEAR(k2.x, 0.0, 1e-12);
  EXPECT_NEAR(k2.y, -r * small, 1e-10);  // engagement = p_x = -R c1 s2 / h
}

TEST(SphericalLever, PassiveJointsMatchEquationTwoFour) {
  const SphericalLever lever(kGeometry);
  for_each_pose([&](JointAngles q) {
    const Vec3 p = lever.knob_position(q);
    const PassiveJointAngles passive = lever.passive_joint_angles(p);
    EXPECT_NEAR(std::sin(passive.theta21_rad) * kGeometry.radius_m(), p.x, 1e-14);
    EXPECT_NEAR(-std::sin(passive.theta22_rad) * kGeometry.radius_m(), p.y, 1e-14);
  });
}

TEST(SphericalLever, JacobianMatchesCentralFiniteDifferences) {
  const SphericalLever lever(kGeometry);
  const double h = 1e-6;
  double worst = 0.0;
  for_each_pose([&](JointAngles q) {
    const Mat32 j = lever.position_jacobian(q);
    const Vec3 d1 = (lever.knob_position({q.theta1_rad + h, q.theta2_rad}) -
                     lever.knob_position({q.theta1_rad - h, q.theta2_rad})) /
                    (2.0 * h);
    const Vec3 d2 = (lever.knob_position({q.theta1_rad, q.theta2_rad + h}) -
                     lever.knob_position({q.theta1_rad, q.theta2_rad - h})) /
                    (2.0 * h);
    worst = std::max({worst, norm(j.col0 - d1), norm(j.col1 - d2)});
  });
  // Central differences with h = 1e-6 are accurate to ~1e-10 for this radius.
  EXPECT_LE(worst, 1e-8);
}

TEST(SphericalLever, KnobJacobianMatchesFiniteDifferencesOfKnobCoordinates) {
  const SphericalLever lever(kGeometry);
  const double h = 1e-6;
  for_each_pose([&](JointAngles q) {
    const Mat2 j = lever.knob_jacobian(q);
    const Vec2 d1 = (lever.knob_coordinates({q.theta1_rad + h, q.theta2_rad}) -
                     lever.knob_coordinates({q.theta1_rad - h, q.theta2_rad})) /
                    (2.0 * h);
    const Vec2 d2 = (lever.knob_coordinates({q.theta1_rad, q.theta2_rad + h}) -
                     lever.knob_coordinates({q.theta1_rad, q.theta2_rad - h})) /
                    (2.0 * h);
    EXPECT_NEAR(j.a, d1.x, 1e-8);
    EXPECT_NEAR(j.c, d1.y, 1e-8);
    EXPECT_NEAR(j.b, d2.x, 1e-8);
    EXPECT_NEAR(j.d, d2.y, 1e-8);
  });
}

TEST(SphericalLever, PoseViewsAgreeWithTheJointAngleFunctions) {
  const SphericalLever lever(kGeometry);
  for_each_pose([&](JointAngles q) {
    const LeverPose pose = lever.pose(q);
    const Vec2 knob = SphericalLever::knob_from_cartesian(pose.position_m);
    EXPECT_NEAR(knob.x, lever.knob_coordinates(q).x, 1e-15);
    EXPECT_NEAR(knob.y, lever.knob_coordinates(q).y, 1e-15);
    const Vec2 v = SphericalLever::knob_velocity_at(pose, {0.4, -0.9});
    EXPECT_NEAR(v.x, lever.knob_velocity(q, {0.4, -0.9}).x, 1e-15);
    EXPECT_NEAR(v.y, lever.knob_velocity(q, {0.4, -0.9}).y, 1e-15);
    const Vec2 tau = SphericalLever::joint_torque_from_knob_force_at(pose, {30.0, -70.0});
    EXPECT_NEAR(tau.x, lever.joint_torque_from_knob_force(q, {30.0, -70.0}).x, 1e-13);
    EXPECT_NEAR(tau.y, lever.joint_torque_from_knob_force(q, {30.0, -70.0}).y, 1e-13);
  });
}

TEST(SphericalLever, KnobForceTorqueForceRoundTrip) {
  const SphericalLever lever(kGeometry);
  const Vec2 forces[] = {{10.0, 0.0}, {0.0, -150.0}, {37.5, 80.0}, {-1e-3, 2e-3}};
  for_each_pose([&](JointAngles q) {
    for (const Vec2& f : forces) {
      const Vec2 tau = lever.joint_torque_from_knob_force(q, f);
      const Vec2 back = lever.knob_force_from_joint_torque(q, tau);
      EXPECT_NEAR(back.x, f.x, 1e-10 * (1.0 + std::abs(f.x)));
      EXPECT_NEAR(back.y, f.y, 1e-10 * (1.0 + std::abs(f.y)));
    }
  });
}

TEST(SphericalLever, TorqueMappingConservesPower) {
  // Virtual work: F . v_knob == tau . omega for any motion.
  const SphericalLever lever(kGeometry);
  for_each_pose([&](JointAngles q) {
    const Vec2 omega{0.7, -1.3};
    const Vec2 force{25.0, -60.0};
    const Vec2 v = lever.knob_velocity(q, omega);
    const Vec2 tau = lever.joint_torque_from_knob_force(q, force);
    EXPECT_NEAR(dot(force, v), dot(tau, omega), 1e-12);
  });
}

TEST(SphericalLever, GravityTorqueIsNegativeGradientOfPotential) {
  const SphericalLever lever(kGeometry);
  const double mass = 0.35;
  const double com = 0.10;
  const double h = 1e-6;
  for_each_pose([&](JointAngles q) {
    const Vec2 tau = lever.gravity_joint_torque(q, mass, com);
    const double du1 = (lever.gravity_potential_j({q.theta1_rad + h, q.theta2_rad}, mass, com) -
                        lever.gravity_potential_j({q.theta1_rad - h, q.theta2_rad}, mass, com)) /
                       (2.0 * h);
    const double du2 = (lever.gravity_potential_j({q.theta1_rad, q.theta2_rad + h}, mass, com) -
                        lever.gravity_potential_j({q.theta1_rad, q.theta2_rad - h}, mass, com)) /
                       (2.0 * h);
    EXPECT_NEAR(tau.x, -du1, 1e-8);
    EXPECT_NEAR(tau.y, -du2, 1e-8);
  });
}

TEST(SphericalLever, UprightLeverIsUnstableEquilibriumUnderGravity) {
  // The knob stands above the pivot: tilting it lets gravity pull it further.
  const SphericalLever lever(kGeometry);
  EXPECT_NEAR(norm(lever.gravity_joint_torque({0.0, 0.0}, 0.35, 0.1)), 0.0, 1e-15);
  const Vec2 tau = lever.gravity_joint_torque({0.05, 0.0}, 0.35, 0.1);
  EXPECT_GT(tau.x, 0.0);
}

TEST(SphericalLever, ReachabilityRejectsPointsBeyondTheHorizonMargin) {
  const SphericalLever lever(kGeometry);
  EXPECT_TRUE(lever.knob_reachable({0.04, 0.06}));
  EXPECT_FALSE(lever.knob_reachable({kGeometry.radius_m(), 0.0}));
  EXPECT_FALSE(lever.knob_reachable({std::nan(""), 0.0}));
}

}  // namespace
}  // namespace gearshift::kinematics
