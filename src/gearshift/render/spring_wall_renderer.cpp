#include "gearshift/render/spring_wall_renderer.hpp"

#include <algorithm>

namespace gearshift::render {

Vec2 SpringWallRenderer::render(const KnobState& knob) noexcept {
  const SpringWallParams& p = params_;
  Vec2 force = (knob.position_m - p.anchor_m) * (-p.spring_n_per_m) +
               knob.velocity_m_s * (-p.spring_damping_n_s_per_m);
  if (p.wall_enabled) {
    const double x = p.wall_on_engagement_axis ? knob.position_m.y : knob.position_m.x;
    const double v = p.wall_on_engagement_axis ? knob.velocity_m_s.y : knob.velocity_m_s.x;
    // Penetration and velocity measured into the wall.
    const double depth = (x - p.wall_position_m) * p.wall_direction;
    in_wall_ = depth > 0.0;
    if (depth > 0.0) {
      const double into = v * p.wall_direction;
      // A wall only pushes out: damping may not turn the force into a pull.
      const double push =
          std::max(0.0, p.wall_stiffness_n_per_m * depth + p.wall_damping_n_s_per_m * into);
      const double wall = -push * p.wall_direction;
      if (p.wall_on_engagement_axis) {
        force.y += wall;
      } else {
        force.x += wall;
      }
    }
  }
  return force;
}

}  // namespace gearshift::render
