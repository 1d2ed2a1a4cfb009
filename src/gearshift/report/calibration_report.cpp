#include "gearshift/report/calibration_report.hpp"

#include <filesystem>

#include "gearshift/core/constants.hpp"

namespace gearshift::report {
namespace {

nlohmann::json estimate(const calibration::Estimate& e) {
  return {{"value", e.value}, {"uncertainty", e.uncertainty}};
}

const char* const kAxes[device::kAxisCount] = {"selection", "engagement"};

}  // namespace

nlohmann::json calibration_json(const calibration::Calibration& c) {
  nlohmann::json sections = nlohmann::json::object();
  if (c.torque) {
    nlohmann::json t = {{"mass_kg", c.torque->mass_kg}, {"speed_rad_s", c.torque->speed_rad_s}};
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      t[kAxes[i]] = {{"coefficient", estimate(c.torque->coefficient[i])},
                     {"span_rad", c.torque->span_rad[i]}};
    }
    sections["torque"] = t;
  }
  if (c.gravity) {
    nlohmann::json g = {{"mass_times_com_kg_m", estimate(c.gravity->mass_times_com_kg_m)},
                        {"speed_rad_s", c.gravity->speed_rad_s}};
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      g[kAxes[i]] = {{"mass_times_com_kg_m", estimate(c.gravity->per_axis[i])},
                     {"angle_rad", c.gravity->angle_rad[i]},
                     {"holding_torque_nm", c.gravity->holding_torque_nm[i]},
                     {"fitted_torque_nm", c.gravity->fitted_torque_nm[i]}};
    }
    sections["gravity"] = g;
  }
  if (c.friction) {
    nlohmann::json f = {{"speeds_rad_s", c.friction->speeds_rad_s}};
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      const calibration::AxisFriction& a = c.friction->axes[i];
      f[kAxes[i]] = {{"coulomb_nm", estimate(a.coulomb_nm)},
                     {"viscous_nm_s_per_rad", estimate(a.viscous_nm_s_per_rad)},
                     {"friction_nm", a.friction_nm}};
    }
    sections["friction"] = f;
  }
  if (c.bode) {
    nlohmann::json b = {{"carrier_speed_rad_s", c.bode->carrier_speed_rad_s},
                        {"delay_s", c.bode->delay_s}};
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      const calibration::AxisBode& a = c.bode->axes[i];
      b[kAxes[i]] = {{"inertia_kg_m2", estimate(a.inertia_kg_m2)},
                     {"damping_nm_s_per_rad", estimate(a.damping_nm_s_per_rad)},
                     {"stiffness_nm_per_rad", estimate(a.stiffness_nm_per_rad)},
                     {"frequency_hz", a.frequency_hz},
                     {"magnitude_db", a.magnitude_db},
                     {"phase_deg", a.phase_deg},
                     {"fitted_magnitude_db", a.fitted_magnitude_db},
                     {"fitted_phase_deg", a.fitted_phase_deg}};
    }
    sections["bode"] = b;
  }
  if (c.ripple) {
    nlohmann::json r = nlohmann::json::object();
    constexpr int kPoints = 360;
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      const control::AxisRippleMap& map = c.ripple->map.axes[i];
      nlohmann::json angle = nlohmann::json::array();
      nlohmann::json cogging = nlohmann::json::array();
      nlohmann::json ripple = nlohmann::json::array();
      for (int k = 0; k <= kPoints; ++k) {
        const double phi = kTwoPi * k / kPoints;
        angle.push_back(360.0 * k / kPoints);
        cogging.push_back(map.cogging_nm.evaluate(phi));
        ripple.push_back(map.ripple.evaluate(phi));
      }
      r[kAxes[i]] = {{"residual_fraction", c.ripple->residual_fraction[i]},
                     {"cogging_rms_nm", map.cogging_nm.rms()},
                     {"ripple_rms", map.ripple.rms()},
                     {"rotor_angle_deg", angle},
                     {"cogging_nm", cogging},
                     {"ripple", ripple}};
    }
    sections["ripple"] = r;
  }
  return sections;
}

nlohmann::json build_calibration_report_data(const calibration::Calibration& c,
                                             const std::string& path) {
  nlohmann::json data = {
      {"kind", "calibration"},
      {"report", {{"gearshift_version", GEARSHIFT_VERSION}}},
      {"inputs",
       {{"calibration",
         {{"path", std::filesystem::absolute(path).string()},
          {"date", c.date},
          {"device", c.device},
          {"device_description", c.device_description},
          {"plant", c.plant},
          {"rate_hz", c.rate_hz},
          {"measured_by", c.gearshift_version},
          {"command", c.command_line}}}}},
      {"notes", nlohmann::json::array()},
  };
  const nlohmann::json sections = calibration_json(c);
  nlohmann::json figures = nlohmann::json::array();
  // One plot per procedure in the file, in the procedures' order.
  for (const char* procedure : {"torque", "gravity", "friction", "bode", "ripple"}) {
    if (sections.contains(procedure)) {
      const std::string kind = std::string("calibration-") + procedure;
      figures.push_back({{"kind", kind}, {"file", kind + ".png"}});
    }
  }
  if (c.bode && !c.ripple) {
    data["notes"].push_back(
        "The Bode plot was measured without a ripple map: the motors' cogging disturbs it "
        "(docs/calibration.md).");
  }
  data["calibration"] = sections;
  data["figures"] = figures;
  return data;
}

}  // namespace gearshift::report
