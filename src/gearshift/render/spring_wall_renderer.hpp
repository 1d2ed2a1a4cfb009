// The minimal renderer that proves the loop before gearbox rendering exists:
// a spring-damper to an anchor point plus one unilateral virtual wall,
//   F = -K_s (x - x_0) - B_s v  +  wall,
//   wall = -K_w (x_n - x_w) - B_w v_n  while penetrating, never pulling.
#pragma once

#include "gearshift/render/renderer.hpp"

namespace gearshift::render {

struct SpringWallParams {
  Vec2 anchor_m{0.0, 0.0};
  double spring_n_per_m{150.0};
  double spring_damping_n_s_per_m{1.0};
  bool wall_enabled{true};
  bool wall_on_engagement_axis{true};  // false: the wall is normal to selection
  double wall_position_m{0.04};
  double wall_direction{+1.0};  // +1: wall blocks motion toward +axis
  double wall_stiffness_n_per_m{8000.0};
  double wall_damping_n_s_per_m{5.0};
};

class SpringWallRenderer final : public Renderer {
 public:
  explicit SpringWallRenderer(const SpringWallParams& params) noexcept : params_(params) {}
  Vec2 render(const KnobState& knob) noexcept override;
  const char* name() const noexcept override { return "spring-wall"; }
  // 0 while the knob is inside the wall, -1 outside.
  int context() const noexcept override { return in_wall_ ? 0 : -1; }
  const SpringWallParams& params() const noexcept { return params_; }

 private:
  SpringWallParams params_;
  bool in_wall_{false};
};

}  // namespace gearshift::render
