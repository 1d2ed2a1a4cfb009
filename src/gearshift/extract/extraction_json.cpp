#include <optional>

#include <nlohmann/json.hpp>

#include "gearshift/extract/extraction.hpp"

namespace gearshift::extract {
namespace {

nlohmann::json optional_number(const std::optional<double>& value) {
  return value ? nlohmann::json(*value) : nlohmann::json(nullptr);
}

}  // namespace

nlohmann::json to_json(const ExtractionResult& result) {
  nlohmann::json out;
  out["samples"] = result.samples;
  out["profile"] = result.profile.name;
  nlohmann::json planes = nlohmann::json::array();
  for (const PlaneResult& plane : result.planes) {
    planes.push_back(
        {{"name", plane.name},
         {"selection_m", plane.selection_m},
         {"source", std::string(to_string(plane.source))},
         {"engagements", plane.engagements},
         {"engagements_selection_m", plane.engagements_selection_m
                                         ? nlohmann::json(*plane.engagements_selection_m)
                                         : nlohmann::json(nullptr)}});
  }
  out["planes"] = planes;
  nlohmann::json gears = nlohmann::json::array();
  for (const GearResult& gear : result.gears) {
    nlohmann::json repetitions = nlohmann::json::array();
    for (const RepetitionResult& rep : gear.repetitions) {
      nlohmann::json item{{"recording", rep.recording},
                          {"repetition", rep.repetition},
                          {"start_s", rep.start_s},
                          {"end_s", rep.end_s},
                          {"used", rep.used},
                          {"dynamic", rep.dynamic},
                          {"selection_m", rep.selection_m},
                          {"deepest_m", rep.deepest_m},
                          {"engaged_m", optional_number(rep.engaged_m)}};
      nlohmann::json phases = nlohmann::json::array();
      for (const PhaseSpan& span : rep.phases) {
        phases.push_back(std::string(to_string(span.phase)));
      }
      item["phases"] = phases;
      if (rep.sync) {
        item["sync"] = {{"start_s", rep.sync->start_s},
                        {"end_s", rep.sync->end_s},
                        {"position_m", rep.sync->position_m},
                        {"peak_n", rep.sync->peak_n},
                        {"impulse_n_s", rep.sync->impulse_n_s}};
      } else {
        item["sync"] = nullptr;
      }
      repetitions.push_back(item);
    }
    gears.push_back({{"name", gear.name},
                     {"plane", gear.plane},
                     {"direction", gear.direction},
                     {"from_pattern", gear.from_pattern},
                     {"repetitions", gear.repetitions.size()},
                     {"used_repetitions", gear.used_repetitions},
                     {"engaged_m", gear.engaged_m},
                     {"dynamic_repetitions", gear.dynamic_repetitions},
                     {"sync_peak_n", optional_number(gear.sync_peak_n)},
                     {"sync_impulse_n_s", optional_number(gear.sync_impulse_n_s)},
                     {"blocker_stiffness_n_per_m", optional_number(gear.blocker_stiffness_n_per_m)},
                     {"push_knots", gear.push_knots},
                     {"pull_knots", gear.pull_knots},
                     {"repetition_details", repetitions}});
  }
  out["gears"] = gears;
  out["crossgate"] = {{"measured", result.crossgate_measured},
                      {"samples", result.crossgate_samples},
                      {"knots", result.crossgate_knots},
                      {"reverse_knots", result.reverse_knots}};
  out["warnings"] = result.warnings;
  return out;
}

}  // namespace gearshift::extract
