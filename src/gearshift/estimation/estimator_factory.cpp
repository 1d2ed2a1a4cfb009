#include "gearshift/estimation/estimator_factory.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>
#include <system_error>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/value_range.hpp"
#include "gearshift/estimation/anti_spike.hpp"
#include "gearshift/estimation/foaw.hpp"

namespace gearshift::estimation {

namespace {

constexpr std::string_view kAntiSpikePrefix = "antispike+";

// Plausible ranges of the keys (docs/stability.md). Positions are joint
// radians in a session: a hand-driven lever moves at ~4 rad/s (a 1 m/s shift)
// and the session's defaults are 20 rad/s and 2000 rad/s^2; the bounds leave
// 50x and 500x. A noise bound of 1000 counts is a broken sensor; the counter
// modulus of a 32-bit register is 2^32.
constexpr ValueRange kNoiseBound = positive_up_to(1000.0, "encoder counts");
constexpr ValueRange kMaxVelocity = positive_up_to(1000.0, "position units/s");
constexpr ValueRange kMaxAcceleration = positive_up_to(1e6, "position units/s^2");
constexpr ValueRange kWrapModulus = positive_up_to(4294967296.0, "encoder counts");

// The spec in quotes on one line (a CLI argument may hold anything).
std::string quoted(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    out += (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) ? '?' : c;
  }
  return out + "\"";
}

class SpecParser {
 public:
  SpecParser(std::string_view spec, std::string_view where) : spec_(spec), where_(where) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(std::string(where_), "estimator spec " + quoted(spec_) + ": " + what +
                                              " (syntax: " + std::string(kEstimatorSpecSyntax) +
                                              ")");
  }

  std::size_t integer(std::string_view key, std::string_view value, std::size_t lo,
                      std::size_t hi) const {
    unsigned long long parsed = 0;
    const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), parsed);
    if (value.empty() || error != std::errc{} || end != value.data() + value.size() ||
        parsed < lo || parsed > hi) {
      fail(std::string(key) + "=" + std::string(value) +
           " is not allowed; expected an integer from " + std::to_string(lo) + " to " +
           std::to_string(hi));
    }
    return static_cast<std::size_t>(parsed);
  }

  double number(std::string_view key, std::string_view value, const ValueRange& range) const {
    double parsed = 0.0;
    const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), parsed);
    if (value.empty() || error != std::errc{} || end != value.data() + value.size()) {
      fail(std::string(key) + ": expected " + describe(range) + ", got " + quoted(value));
    }
    if (!range.contains(parsed)) {
      fail(std::string(key) + ": " + out_of_range(range, parsed));
    }
    return parsed;
  }

 private:
  std::string_view spec_;
  std::string_view where_;
};

}  // namespace

std::unique_ptr<VelocityEstimator> make_velocity_estimator(const EstimatorConfig& config) {
  std::unique_ptr<VelocityEstimator> estimator;
  switch (config.kind) {
    case EstimatorKind::BackwardDifference:
      estimator = std::make_unique<BackwardDifference>();
      break;
    case EstimatorKind::FoawEndFit:
      estimator = std::make_unique<FoawEstimator>(
          FoawConfig{FoawFit::EndFit, config.n_max, config.n_min, config.noise_bound});
      break;
    case EstimatorKind::FoawBestFit:
      estimator = std::make_unique<FoawEstimator>(
          FoawConfig{FoawFit::BestFit, config.n_max, config.n_min, config.noise_bound});
      break;
    case EstimatorKind::FoawAnchoredFit:
      estimator = std::make_unique<FoawEstimator>(
          FoawConfig{FoawFit::AnchoredFit, config.n_max, config.n_min, config.noise_bound});
      break;
  }
  if (!estimator) {
    throw std::invalid_argument("velocity estimator: unknown kind");
  }
  if (config.anti_spike) {
    AntiSpikeConfig stage{};
    stage.wrap_modulus = config.wrap_modulus;
    stage.max_velocity = config.max_velocity;
    stage.max_acceleration = config.max_acceleration;
    stage.noise_bound = config.noise_bound;
    estimator = std::make_unique<AntiSpikeEstimator>(stage, std::move(estimator));
  }
  return estimator;
}

EstimatorConfig parse_estimator_spec(std::string_view spec, std::string_view where,
                                     double resolution) {
  if (!(resolution > 0.0) || !std::isfinite(resolution)) {
    throw std::invalid_argument("parse_estimator_spec: resolution must be positive and finite");
  }
  const SpecParser parser(spec, where);
  EstimatorConfig config{};

  std::string_view body = spec;
  if (body.starts_with(kAntiSpikePrefix)) {
    config.anti_spike = true;
    body.remove_prefix(kAntiSpikePrefix.size());
  }
  const std::size_t colon = body.find(':');
  const std::string_view name = body.substr(0, colon);
  if (name == "bd") {
    config.kind = EstimatorKind::BackwardDifference;
  } else if (name == "foaw-end") {
    config.kind = EstimatorKind::FoawEndFit;
  } else if (name == "foaw-best") {
    config.kind = EstimatorKind::FoawBestFit;
  } else if (name == "foaw-anchored") {
    config.kind = EstimatorKind::FoawAnchoredFit;
  } else {
    parser.fail("unknown estimator " + quoted(name) +
                "; expected bd, foaw-end, foaw-best or foaw-anchored, optionally prefixed by "
                "antispike+");
  }
  const bool foaw = config.kind != EstimatorKind::BackwardDifference;

  double noise_counts = 1.0;  // one count: the quantization step (estimation/foaw.hpp)
  bool n_min_given = false;
  std::array<bool, 6> seen{};  // n, nmin, d, vmax, amax, wrap
  if (colon != std::string_view::npos) {
    std::string_view rest = body.substr(colon + 1);
    if (rest.empty()) {
      parser.fail("nothing after ':'; expected key=value[,key=value...]");
    }
    while (true) {
      const std::size_t comma = rest.find(',');
      const std::string_view item = rest.substr(0, comma);
      const std::size_t equals = item.find('=');
      if (equals == std::string_view::npos || equals == 0) {
        parser.fail("expected key=value, got " + quoted(item));
      }
      const std::string_view key = item.substr(0, equals);
      const std::string_view value = item.substr(equals + 1);

      int slot = -1;
      if (key == "n") {
        slot = 0;
      } else if (key == "nmin") {
        slot = 1;
      } else if (key == "d") {
        slot = 2;
      } else if (key == "vmax") {
        slot = 3;
      } else if (key == "amax") {
        slot = 4;
      } else if (key == "wrap") {
        slot = 5;
      } else {
        parser.fail("unknown key " + quoted(key) + "; expected n, nmin, d, vmax, amax or wrap");
      }
      if (seen[static_cast<std::size_t>(slot)]) {
        parser.fail("key " + quoted(key) + " given twice; expected each key at most once");
      }
      seen[static_cast<std::size_t>(slot)] = true;
      if (slot <= 1 && !foaw) {
        parser.fail("key " + quoted(key) +
                    " applies to foaw-end, foaw-best and foaw-anchored only");
      }
      if (slot == 2 && !foaw && !config.anti_spike) {
        parser.fail(
            "key \"d\" applies to foaw-end, foaw-best, foaw-anchored or the antispike+ prefix "
            "only");
      }
      if (slot >= 3 && !config.anti_spike) {
        parser.fail("key " + quoted(key) + " needs the antispike+ prefix");
      }

      switch (slot) {
        case 0:
          config.n_max = parser.integer(key, value, 1, kFoawMaxWindow);
          break;
        case 1:
          config.n_min = parser.integer(key, value, 1, kFoawMaxWindow);
          n_min_given = true;
          break;
        case 2:
          noise_counts = parser.number(key, value, kNoiseBound);
          break;
        case 3:
          config.max_velocity = parser.number(key, value, kMaxVelocity);
          break;
        case 4:
          config.max_acceleration = parser.number(key, value, kMaxAcceleration);
          break;
        default:
          config.wrap_modulus = parser.number(key, value, kWrapModulus) * resolution;
          break;
      }
      if (comma == std::string_view::npos) {
        break;
      }
      rest = rest.substr(comma + 1);
    }
  }
  if (n_min_given && config.n_min > config.n_max) {
    parser.fail("nmin=" + std::to_string(config.n_min) +
                " exceeds n=" + std::to_string(config.n_max) + "; expected 1 <= nmin <= n");
  }
  config.noise_bound = noise_counts * resolution;
  return config;
}

}  // namespace gearshift::estimation
