#include "gearshift/render/spring_wall_renderer.hpp"

#include <gtest/gtest.h>

namespace gearshift::render {
namespace {

SpringWallParams spring_only() {
  SpringWallParams p{};
  p.anchor_m = {0.01, -0.02};
  p.spring_n_per_m = 200.0;
  p.spring_damping_n_s_per_m = 3.0;
  p.wall_enabled = false;
  return p;
}

SpringWallParams wall_only(bool on_engagement, double direction) {
  SpringWallParams p{};
  p.spring_n_per_m = 0.0;
  p.spring_damping_n_s_per_m = 0.0;
  p.wall_enabled = true;
  p.wall_on_engagement_axis = on_engagement;
  p.wall_position_m = 0.04 * direction;
  p.wall_direction = direction;
  p.wall_stiffness_n_per_m = 5000.0;
  p.wall_damping_n_s_per_m = 20.0;
  return p;
}

TEST(SpringWallRenderer, SpringPullsTowardTheAnchorWithDamping) {
  SpringWallRenderer renderer(spring_only());
  const Vec2 f = renderer.render({0.0, {0.03, 0.0}, {0.1, -0.2}});
  EXPECT_NEAR(f.x, -200.0 * 0.02 - 3.0 * 0.1, 1e-12);
  EXPECT_NEAR(f.y, -200.0 * 0.02 + 3.0 * 0.2, 1e-12);
  const Vec2 at_rest = renderer.render({0.0, {0.01, -0.02}, {0.0, 0.0}});
  EXPECT_EQ(at_rest, (Vec2{0.0, 0.0}));
}

TEST(SpringWallRenderer, WallIsSilentOutsideAndPushesOutInside) {
  SpringWallRenderer renderer(wall_only(true, +1.0));
  EXPECT_EQ(renderer.render({0.0, {0.0, 0.039}, {0.0, 0.5}}), (Vec2{0.0, 0.0}));
  const Vec2 f = renderer.render({0.0, {0.0, 0.042}, {0.0, 0.0}});
  EXPECT_NEAR(f.y, -5000.0 * 0.002, 1e-9);
  EXPECT_EQ(f.x, 0.0);
}

TEST(SpringWallRenderer, WallDampingNeverTurnsThePushIntoAPull) {
  SpringWallRenderer renderer(wall_only(true, +1.0));
  // Leaving the wall fast: K x = 5 N, B v = 20 N outward, the wall lets go.
  const Vec2 leaving = renderer.render({0.0, {0.0, 0.041}, {0.0, -1.0}});
  EXPECT_EQ(leaving.y, 0.0);
  // Entering adds damping to the push.
  const Vec2 entering = renderer.render({0.0, {0.0, 0.041}, {0.0, 0.1}});
  EXPECT_NEAR(entering.y, -(5000.0 * 0.001 + 20.0 * 0.1), 1e-9);
}

TEST(SpringWallRenderer, WallWorksOnTheSelectionAxisAndInTheNegativeDirection) {
  SpringWallRenderer renderer(wall_only(false, -1.0));  // wall at selection -40 mm
  EXPECT_EQ(renderer.render({0.0, {-0.039, 0.0}, {}}), (Vec2{0.0, 0.0}));
  const Vec2 f = renderer.render({0.0, {-0.043, 0.01}, {}});
  EXPECT_NEAR(f.x, 5000.0 * 0.003, 1e-9);  // pushes toward +selection
  EXPECT_EQ(f.y, 0.0);
}

}  // namespace
}  // namespace gearshift::render
