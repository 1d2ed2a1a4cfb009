// Thousands of randomized runs in closed loop
// (random gearbox, grip and seed; random faults, resets and renderer swaps at
// random times, with random blend times). In every cycle of every run:
//   - no joint torque written exceeds the drive's limit;
//   - no written torque steps by more than the slew limit allows, except the
//     step to zero that a fault or a missed reading takes (zero first);
//   - during a swap, the rendered force steps by no more than the two
//     renderers' own steps plus what the blend allows: the smoothstep's
//     steepest slope, 1.5 / blend time, times the gap between them.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/control/control_loop.hpp"
#include "gearshift/control/telemetry.hpp"
#include "gearshift/core/random.hpp"
#include "gearshift/device/fault_injector.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/render/gearbox_renderer.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "gearshift/sim/hand.hpp"
#include "randomized_budget.hpp"

namespace gearshift::session {
namespace {

// Renders through another renderer and remembers its last output and when.
class RecordingRenderer final : public render::Renderer {
 public:
  explicit RecordingRenderer(const gearbox::GearboxProfile& profile) : inner_(profile) {}
  Vec2 render(const render::KnobState& knob) noexcept override {
    previous = last;
    previous_time_s = last_time_s;
    last = inner_.render(knob);
    last_time_s = knob.time_s;
    return last;
  }
  const char* name() const noexcept override { return "recording"; }
  int context() const noexcept override { return inner_.context(); }
  bool has_stiff_part() const noexcept override { return inner_.has_stiff_part(); }
  Vec2 stiff_force_n() const noexcept override { return inner_.stiff_force_n(); }
  void reset(Vec2 knob_m) noexcept { inner_.reset(knob_m); }

  Vec2 last{};
  double last_time_s{-1.0};
  Vec2 previous{};
  double previous_time_s{-1.0};

 private:
  render::GearboxRenderer inner_;
};

constexpr int kRigs = 20;
// 2000 runs in the optimized and the ASan builds, 200 under TSan
// (tests/randomized_budget.hpp).
constexpr int kRunsPerRig = testing_support::randomized_runs_in_ci(100, 10);
constexpr int kCyclesPerRun = 300;

struct Totals {
  std::uint64_t cycles{0};
  std::uint64_t faults{0};
  std::uint64_t swaps{0};
  std::uint64_t blending_cycles{0};
  std::uint64_t slew_limited_cycles{0};
  double largest_torque_fraction{0.0};
  double largest_swap_margin_n{0.0};  // closest approach to the blend bound
};

TEST(RandomizedSafety, TorqueStaysInItsLimitsStepsWithinTheSlewLimitAndSwapsBlendWithoutAStep) {
  const sim::LeverModel model = io::load_device_preset("thesis-akd");
  const std::vector<gearbox::GearboxProfile> profiles = {io::load_gearbox_profile("c635"),
                                                         io::load_gearbox_profile("c514"),
                                                         io::load_gearbox_profile("c510")};
  const std::vector<sim::GripPreset>& grips = sim::grip_presets();
  const device::Injection injections[] = {
      device::Injection::Timeout, device::Injection::Stale, device::Injection::CommunicationError,
      device::Injection::DriveFault, device::Injection::EncoderSpike};
  Random random(20261212);
  Totals totals;

  for (int r = 0; r < kRigs; ++r) {
    const gearbox::GearboxProfile& profile =
        profiles[static_cast<std::size_t>(random.uniform() * 3.0) % 3];
    SimulationOptions options{};
    options.grip =
        grips[static_cast<std::size_t>(random.uniform() * grips.size()) % grips.size()].name;
    options.seed = 100 + static_cast<std::uint64_t>(r);
    options.stability = random.uniform() < 0.5 ? "tdpa" : "none";
    options.ripple_compensation = "model";
    SCOPED_TRACE("rig " + std::to_string(r) + ": " + profile.name + ", " + options.grip + ", " +
                 options.stability);
    SimulationRig rig(model, options, 1000.0, &profile);
    control::ControlLoop& loop = rig.loop();
    const device::FaultInjector& written = rig.fault_injector();
    ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
    const double period = rig.period_s();
    const std::array<double, 2> max_torque = {model.capabilities().axes[0].peak_joint_torque_nm(),
                                              model.capabilities().axes[1].peak_joint_torque_nm()};
    // The session's slew limit: zero to peak in 2 ms.
    const std::array<double, 2> max_step = {max_torque[0] / 0.002 * period,
                                            max_torque[1] / 0.002 * period};

    std::vector<std::unique_ptr<RecordingRenderer>> renderers;
    RecordingRenderer* current = nullptr;   // the test's renderer the loop renders with
    RecordingRenderer* outgoing = nullptr;  // the one being blended out
    bool swap_in_progress = false;
    std::array<double, 2> previous_torque{0.0, 0.0};
    Vec2 previous_rendered{};
    bool have_previous_rendered = false;
    std::uint64_t k = 0;
    int reset_at = -1;

    for (int run = 0; run < kRunsPerRig; ++run) {
      const int event_at = static_cast<int>(random.uniform() * kCyclesPerRun);
      const double event = random.uniform();
      for (int c = 0; c < kCyclesPerRun; ++c, ++k) {
        const double t = static_cast<double>(k) * period;
        if (c == event_at) {
          if (event < 0.45) {
            // A swap to a fresh renderer of a random profile, random blend.
            const gearbox::GearboxProfile& next_profile =
                profiles[static_cast<std::size_t>(random.uniform() * 3.0) % 3];
            auto next = std::make_unique<RecordingRenderer>(next_profile);
            next->reset(loop.counters().last_knob_position_m);
            if (!swap_in_progress && loop.request_renderer_swap(next.get())) {
              swap_in_progress = true;
              outgoing = current;
              current = next.get();
              renderers.push_back(std::move(next));
              ++totals.swaps;
            }
          } else if (event < 0.8) {
            rig.fault_injector().inject(
                injections[static_cast<std::size_t>(random.uniform() * 5.0) % 5],
                1 + static_cast<int>(random.uniform() * 30.0), 0.1 + random.uniform());
          } else if (event < 0.9) {
            loop.request_trip(control::FaultCause::ExternalFault);
          }
        }
        if (loop.fault() != control::FaultCause::None && reset_at < 0) {
          ++totals.faults;
          reset_at = c + 1 + static_cast<int>(random.uniform() * 50.0);
          rig.fault_injector().clear();
        }
        if (reset_at >= 0 && c >= reset_at) {
          loop.request_reset();
          reset_at = -1;
        }
        rig.cycle(t);
        ++totals.cycles;

        // Torque limits and slew.
        const device::TorqueCommand& command = written.last_command();
        const bool zero = command.joint_torque_nm[0] == 0.0 && command.joint_torque_nm[1] == 0.0;
        for (std::size_t i = 0; i < 2; ++i) {
          const double torque = command.joint_torque_nm[i];
          ASSERT_LE(std::abs(torque), max_torque[i] + 1e-9) << "cycle " << k;
          totals.largest_torque_fraction =
              std::max(totals.largest_torque_fraction, std::abs(torque) / max_torque[i]);
          if (!zero) {
            ASSERT_LE(std::abs(torque - previous_torque[i]), max_step[i] + 1e-9)
                << "cycle " << k << " joint " << i + 1;
          }
          previous_torque[i] = torque;
        }

        // The blend, from the cycle's telemetry.
        control::TelemetrySample sample{};
        control::TelemetrySample newest{};
        bool got = false;
        while (rig.telemetry().try_pop(sample)) {
          newest = sample;
          got = true;
        }
        ASSERT_TRUE(got);
        if ((newest.flags & control::kFlagMotionLimited) != 0) {
          ++totals.slew_limited_cycles;
        }
        const bool rendered_this_cycle =
            current != nullptr && current->last_time_s == t && newest.fault == 0;
        if ((newest.flags & control::kFlagSwapBlending) != 0 && outgoing != nullptr &&
            rendered_this_cycle && have_previous_rendered && outgoing->last_time_s == t &&
            outgoing->previous_time_s == t - period) {
          ++totals.blending_cycles;
          const Vec2 a = outgoing->last;
          const Vec2 a_before = outgoing->previous;
          const bool b_continuous = current->previous_time_s == t - period;
          const Vec2 b = current->last;
          const Vec2 b_before = b_continuous ? current->previous : current->last;
          const double own_step = std::max(norm(a - a_before), norm(b - b_before));
          const double gap = std::max(norm(b - a), norm(b_before - a_before));
          // The swap took the default 50 ms blend (ControlConfig::swap_blend_s).
          const double allowed = own_step + 1.5 * period / 0.05 * gap + 1e-9;
          const double step = norm(newest.rendered_force_n - previous_rendered);
          ASSERT_LE(step, allowed) << "cycle " << k;
          totals.largest_swap_margin_n = std::max(totals.largest_swap_margin_n, step - own_step);
        }
        if (swap_in_progress && loop.take_retired_renderer() != nullptr) {
          swap_in_progress = false;  // blend done: the old renderer is back with us
          outgoing = nullptr;
        }
        previous_rendered = newest.rendered_force_n;
        have_previous_rendered = newest.fault == 0;
      }
    }
  }
  // The runs exercised what they claim to.
  EXPECT_EQ(totals.cycles, static_cast<std::uint64_t>(kRigs) * kRunsPerRig * kCyclesPerRun);
  // (Floors well under what seed 20261212 gives: 250 faults, 126 swaps,
  // 3102 checked blending cycles.)
  const std::uint64_t scale = testing_support::kSanitizedBuild ? 10 : 1;
  EXPECT_GT(totals.faults, 100U / scale);
  EXPECT_GT(totals.swaps, 60U / scale);
  EXPECT_GT(totals.blending_cycles, 1500U / scale);
  EXPECT_GT(totals.largest_torque_fraction, 0.2);
  std::printf(
      "randomized safety: %llu cycles, %llu faults, %llu swaps, %llu blending cycles, "
      "largest torque %.0f %% of the limit\n",
      static_cast<unsigned long long>(totals.cycles),
      static_cast<unsigned long long>(totals.faults), static_cast<unsigned long long>(totals.swaps),
      static_cast<unsigned long long>(totals.blending_cycles),
      100.0 * totals.largest_torque_fraction);
}

}  // namespace
}  // namespace gearshift::session
