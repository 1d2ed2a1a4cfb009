#include "gearshift/io/gearbox_model_loader.hpp"

#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/csv_table.hpp"
#include "gearshift/io/embedded_presets.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/physics/gearbox_model.hpp"
#include "input_error_text.hpp"

namespace gearshift::io {
namespace {

// The text of a shipped model as compiled into the binary.
std::string shipped_text(const std::string& name) {
  for (const EmbeddedPreset& preset : embedded_gearbox_models()) {
    if (preset.name == name) {
      return std::string(preset.toml);
    }
  }
  ADD_FAILURE() << "no embedded model " << name;
  return "";
}

// The message of the InputError `parse` throws, or "" if it does not.
template <typename Parse>
std::string error_of(Parse&& parse) {
  try {
    parse();
  } catch (const InputError& error) {
    // These cases check the key path and the text; the line is checked by
    // the io tests of the loaders' shared helpers.
    return testing_support::without_line(error.what(), "x.toml");
  }
  return "";
}

// The shipped C635 model's text with `from` replaced by `to` (once).
std::string edited_c635(const std::string& from, const std::string& to) {
  std::string text = shipped_text("c635");
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) {
    text.replace(at, from.size(), to);
  }
  return text;
}

TEST(GearboxModelLoader, ShippedModelsMatchTheirGearboxPatterns) {
  for (const std::string name : {"c635", "c514", "rd6"}) {
    const physics::GearboxModelParams model = load_gearbox_model(name);
    const gearbox::GearboxProfile profile = load_gearbox_profile(model.gearbox);
    EXPECT_EQ(model.gearbox, name);
    ASSERT_EQ(model.gears.size(), profile.gears.size()) << name;
    ASSERT_EQ(model.planes.size(), profile.planes.size()) << name;
    EXPECT_EQ(model.planes[model.selection.rest_plane].name,
              profile.planes[profile.rest_plane].name);
    for (const physics::ModelGear& gear : model.gears) {
      const gearbox::GearProfile* twin = profile.find_gear(gear.name);
      ASSERT_NE(twin, nullptr) << name << " gear " << gear.name;
      EXPECT_EQ(gear.direction, twin->direction) << name << " gear " << gear.name;
      EXPECT_EQ(model.planes[gear.plane].name, profile.planes[twin->plane].name)
          << name << " gear " << gear.name;
      // Same layout within a few millimetres (the model is the "real" box).
      EXPECT_NEAR(model.planes[gear.plane].selection_m, profile.planes[twin->plane].selection_m,
                  0.003);
      EXPECT_NEAR(gear.engaged_m, twin->engaged_m, 0.003);
    }
    // Constructible (the model's own consistency checks pass).
    EXPECT_NO_THROW(physics::GearboxModel{model});
  }
}

TEST(GearboxModelLoader, ShippedSyncImpulsesFollowThePerGearScaling) {
  // Assumed multipliers (docs/gearbox-format.md): 1st x1.3-1.6, 2nd x1.1-1.5,
  // 3rd-4th x0.8-1.0, 5th-6th x0.5-0.8 of a base; impulses 3-15 N*s (assumption).
  for (const std::string name : {"c635", "c514"}) {
    const physics::GearboxModelParams model = load_gearbox_model(name);
    const auto impulse = [&](const std::string& gear) {
      const std::size_t g = model.find_gear(gear);
      return physics::sync_impulse_n_s(model, g, model.gears[g].speed_difference_dynamic_rad_s);
    };
    const double base = impulse("3");
    EXPECT_GT(impulse("1") / base, 1.3) << name;
    EXPECT_GT(impulse("1"), impulse("2")) << name;
    EXPECT_GT(impulse("2"), impulse("4")) << name;
    EXPECT_GT(impulse("4"), impulse("5")) << name;
    for (const physics::ModelGear& gear : model.gears) {
      const double value = impulse(gear.name);
      EXPECT_GE(value, 3.0) << name << " " << gear.name;
      EXPECT_LE(value, 15.0) << name << " " << gear.name;
    }
  }
}

TEST(GearboxModelLoader, MissingKeyNamesFileAndKeyPath) {
  const std::string text = edited_c635("blocker_m = 0.016\n", "");
  const std::string message = error_of([&] { parse_gearbox_model(text, "x.toml"); });
  EXPECT_NE(message.find("x.toml: gears[0].blocker_m: missing"), std::string::npos) << message;
}

TEST(GearboxModelLoader, PositionsOutOfOrderAreRejectedAtTheirKey) {
  const std::string text = edited_c635("dog_m = 0.031\n", "dog_m = 0.017\n");
  const std::string message = error_of([&] { parse_gearbox_model(text, "x.toml"); });
  EXPECT_NE(message.find("x.toml: gears[0].dog_m: expected more than blocker_m"), std::string::npos)
      << message;
}

TEST(GearboxModelLoader, FrictionStiffnessIsOptionalAndNeverNegative) {
  // The shipped models have rigid linkage friction (Karnopp): no key.
  EXPECT_EQ(
      parse_gearbox_model(shipped_text("c635"), "x.toml").engagement.friction_stiffness_n_per_m,
      0.0);
  const std::string friction = "friction_n = 3.0 ";
  const std::string with_key =
      edited_c635(friction, "friction_stiffness_n_per_m = 10000.0\n" + friction);
  EXPECT_EQ(parse_gearbox_model(with_key, "x.toml").engagement.friction_stiffness_n_per_m, 1.0e4);
  const std::string message = error_of([&] {
    parse_gearbox_model(edited_c635(friction, "friction_stiffness_n_per_m = -1.0\n" + friction),
                        "x.toml");
  });
  EXPECT_NE(message.find("x.toml: engagement.friction_stiffness_n_per_m"), std::string::npos)
      << message;
}

TEST(GearboxModelLoader, SecondFamilyKeysAreReadAndCheckedAtTheirKeys) {
  const physics::GearboxModelParams rd6 = load_gearbox_model("rd6");
  EXPECT_EQ(rd6.engagement.neutral_detent, physics::NeutralDetent::LaneEdge);
  EXPECT_FALSE(rd6.selection.springs_in_gates);
  EXPECT_GT(rd6.engagement.friction_law.static_friction_n, rd6.engagement.friction_n);
  EXPECT_GT(rd6.selection.friction_law.stribeck_velocity_m_s, 0.0);
  // The first family's files leave them out: centre detent, springs everywhere, Coulomb.
  const physics::GearboxModelParams c635 = parse_gearbox_model(shipped_text("c635"), "x.toml");
  EXPECT_EQ(c635.engagement.neutral_detent, physics::NeutralDetent::Centre);
  EXPECT_TRUE(c635.selection.springs_in_gates);
  EXPECT_EQ(c635.engagement.friction_law.stribeck_velocity_m_s, 0.0);

  const std::string friction = "friction_n = 3.0 ";
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"neutral_detent = \"middle\"\n" + friction,
       "x.toml: engagement.neutral_detent: expected \"centre\" or \"lane-edge\", got \"middle\""},
      {"static_friction_n = 2.0\n" + friction,
       "x.toml: engagement.static_friction_n: expected a breakaway of at least friction_n (3 N), "
       "got 2 N"},
      {"friction_stiffness_n_per_m = 10000.0\nstribeck_velocity_m_s = 0.01\n" + friction,
       "x.toml: engagement.stribeck_velocity_m_s: expected either presliding friction"},
      {"stribeck_velocity_m_s = -0.01\n" + friction, "x.toml: engagement.stribeck_velocity_m_s"},
  };
  for (const auto& [insert, expected] : bad) {
    const std::string message =
        error_of([&] { parse_gearbox_model(edited_c635(friction, insert), "x.toml"); });
    EXPECT_NE(message.find(expected), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  const std::string lane = "neutral_lane_half_width_m = 0.008";
  const std::string message = error_of(
      [&] { parse_gearbox_model(edited_c635(lane, "springs_in_gates = 1\n" + lane), "x.toml"); });
  EXPECT_NE(message.find("x.toml: selection.springs_in_gates: expected true or false"),
            std::string::npos)
      << message;
}

TEST(GearboxModelLoader, TypoIsAnUnknownKeyWithASuggestion) {
  const std::string text = edited_c635("cone_friction = 0.1", "cone_frction = 0.1");
  const std::string message = error_of([&] { parse_gearbox_model(text, "x.toml"); });
  EXPECT_NE(message.find("x.toml: synchronizer.cone_frction: unknown key (did you mean "
                         "'cone_friction'?)"),
            std::string::npos)
      << message;
}

TEST(GearboxModelLoader, GearInAnUnknownPlaneListsThePlanes) {
  const std::string text = edited_c635("plane = \"1-2\"", "plane = \"1/2\"");
  const std::string message = error_of([&] { parse_gearbox_model(text, "x.toml"); });
  EXPECT_NE(message.find("x.toml: gears[0].plane: no plane named \"1/2\" (expected one of R, "
                         "1-2, 3-4, 5-6)"),
            std::string::npos)
      << message;
}

TEST(GearboxModelLoader, InhibitorMustLeadTowardR) {
  const std::string text =
      edited_c635("from_m = -0.027\nto_m = -0.032", "from_m = 0.022\nto_m = 0.025");
  const std::string message = error_of([&] { parse_gearbox_model(text, "x.toml"); });
  EXPECT_NE(message.find("x.toml: reverse_inhibitor.to_m: expected the band from_m -> to_m to "
                         "lead toward the R plane"),
            std::string::npos)
      << message;
}

TEST(GearboxModelLoader, WrongFormatTagIsReportedFirst) {
  const std::string message = error_of(
      [] { parse_gearbox_model("format = \"gearshift-gearbox\"\nversion = 1\n", "x.toml"); });
  EXPECT_NE(message.find("x.toml: format: expected \"gearshift-gearbox-model\""), std::string::npos)
      << message;
}

TEST(GearboxModelLoader, SyntaxErrorNamesLineAndColumn) {
  const std::string message = error_of([] {
    parse_gearbox_model("format = \"gearshift-gearbox-model\"\nversion = = 1\n", "x.toml");
  });
  EXPECT_NE(message.find("x.toml:2:"), std::string::npos) << message;
  EXPECT_NE(message.find("TOML syntax error"), std::string::npos) << message;
}

TEST(GearboxModelLoader, UnknownBareNameListsTheShippedModels) {
  const std::string message = error_of([] { load_gearbox_model("no-such-box"); });
  EXPECT_NE(message.find("--model: unknown gearbox model 'no-such-box': expected one of c514, "
                         "c635, rd6 or a path to a .toml file"),
            std::string::npos)
      << message;
}

TEST(GearboxModelLoader, BareNameLoadsTheEmbeddedModelFromAnyDirectory) {
  const physics::GearboxModelParams model = load_gearbox_model("c514");
  EXPECT_EQ(model.name, "C514");
  EXPECT_EQ(model.origin, "data/models/c514.toml");
  EXPECT_EQ(embedded_gearbox_model_names(), (std::vector<std::string>{"c514", "c635", "rd6"}));
}

TEST(GearboxModelLoader, MissingFileNamesThePath) {
  const std::string message = error_of([] { load_gearbox_model("/nonexistent/m.toml"); });
  EXPECT_NE(message.find("/nonexistent/m.toml"), std::string::npos) << message;
}

}  // namespace
}  // namespace gearshift::io
