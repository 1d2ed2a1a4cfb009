// The shipped presets drive the simulated lever as specified: readings are
// quantized to each preset's own encoder resolution.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "gearshift/core/constants.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/sim/simulated_lever.hpp"

namespace gearshift::io {
namespace {

class PresetPlant : public ::testing::TestWithParam<std::string> {};

TEST_P(PresetPlant, EncoderReadingsAreWholeCountsOfThePresetsResolution) {
  const sim::LeverModel model = load_device_preset(GetParam());
  sim::PlantOptions options{};
  options.encoder_noise = false;
  sim::SimulatedLever lever(model, 3, options);
  for (const double angle : {0.0, 1e-5, -0.0123456, 0.2, -0.29}) {
    lever.set_state({angle, -angle}, {0.0, 0.0});
    device::DeviceReading reading{};
    ASSERT_EQ(lever.read(reading), device::IoResult::Ok);
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      const sim::AxisModel& axis = model.axes[i];
      const double counts_per_rad =
          axis.encoder.counts_per_motor_rev * axis.transmission.ratio / kTwoPi;
      const double counts = reading.axes[i].angle_rad * counts_per_rad;
      EXPECT_NEAR(counts, std::round(counts), 1e-6) << GetParam() << " axis " << i;
      const double true_angle = i == 0 ? angle : -angle;
      EXPECT_EQ(std::llround(counts),
                static_cast<long long>(std::floor(true_angle * counts_per_rad)))
          << GetParam() << " axis " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(ShippedPresets, PresetPlant,
                         ::testing::Values(std::string("thesis-dc"), std::string("thesis-akd")));

}  // namespace
}  // namespace gearshift::io
