#include "gearshift/estimation/anti_spike.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace gearshift::estimation {

namespace {

double median3(double a, double b, double c) noexcept {
  return std::max(std::min(a, b), std::min(std::max(a, b), c));
}

}  // namespace

AntiSpikeFilter::AntiSpikeFilter(const AntiSpikeConfig& config) : config_(config) {
  if (!(config.max_velocity > 0.0)) {
    throw std::invalid_argument("anti-spike: max_velocity must be positive");
  }
  if (!(config.max_acceleration > 0.0)) {
    throw std::invalid_argument("anti-spike: max_acceleration must be positive");
  }
  if (!(config.noise_bound >= 0.0) || !std::isfinite(config.noise_bound)) {
    throw std::invalid_argument("anti-spike: noise_bound must be finite and >= 0");
  }
  if (!(config.wrap_modulus >= 0.0) || !std::isfinite(config.wrap_modulus)) {
    throw std::invalid_argument("anti-spike: wrap_modulus must be finite and >= 0");
  }
  if (config.max_consecutive_rejections < 0) {
    throw std::invalid_argument("anti-spike: max_consecutive_rejections must be >= 0");
  }
}

void AntiSpikeFilter::reset(double position) noexcept {
  primed_ = false;
  last_outcome_ = SampleOutcome::Ignored;
  if (!std::isfinite(position)) {
    return;
  }
  // The velocity is left unknown even though the interface calls this "at
  // rest": the lever may move when the loop is enabled, and rejecting a real
  // motion until the stage restarts would cost more than skipping the
  // acceleration test for one sample.
  wrap_offset_ = 0.0;
  restart_at(position);
}

void AntiSpikeFilter::restart_at(double position) noexcept {
  primed_ = true;
  accepted_ = position;
  accepted_velocity_ = 0.0;
  velocity_known_ = false;
  accepted_interval_s_ = 0.0;
  since_accepted_s_ = 0.0;
  consecutive_rejections_ = 0;
  recent_.fill(position);
  last_output_ = position;
}

double AntiSpikeFilter::median_output(double stage_output) noexcept {
  recent_[0] = recent_[1];
  recent_[1] = recent_[2];
  recent_[2] = stage_output;
  last_output_ = config_.median_of_3 ? median3(recent_[0], recent_[1], recent_[2]) : stage_output;
  return last_output_;
}

double AntiSpikeFilter::filter(double position, double dt_s,
                               double extrapolation_velocity) noexcept {
  if (!primed_) {
    if (!std::isfinite(position)) {
      last_outcome_ = SampleOutcome::Ignored;
      return last_output_;
    }
    wrap_offset_ = 0.0;
    restart_at(position);
    ++restarts_;
    last_outcome_ = SampleOutcome::Restarted;
    return last_output_;
  }
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    last_outcome_ = SampleOutcome::Ignored;
    return last_output_;
  }

  const double elapsed_s = since_accepted_s_ + dt_s;  // tau
  const double predicted = accepted_ + accepted_velocity_ * elapsed_s;
  const double noise = config_.noise_bound;

  // 1. Counter wrap, relative to the prediction.
  double offset = wrap_offset_;
  double unwrapped = position + offset;
  if (config_.wrap_modulus > 0.0 && std::isfinite(unwrapped)) {
    const double turns = std::nearbyint((unwrapped - predicted) / config_.wrap_modulus);
    offset -= turns * config_.wrap_modulus;
    unwrapped = position + offset;
  }

  // 2. Plausibility. Written so that NaN fails every test.
  bool plausible = std::abs(unwrapped - accepted_) <= config_.max_velocity * elapsed_s + noise;
  if (plausible && velocity_known_ && std::isfinite(config_.max_acceleration)) {
    const double velocity_noise =
        accepted_interval_s_ > 0.0 ? noise * elapsed_s / accepted_interval_s_ : 0.0;
    const double allowed =
        config_.max_acceleration * elapsed_s * (elapsed_s + accepted_interval_s_) / 2.0 + noise +
        velocity_noise;
    plausible = std::abs(unwrapped - predicted) <= allowed;
  }

  if (plausible) {
    const double velocity = (unwrapped - accepted_) / elapsed_s;
    accepted_velocity_ = std::clamp(velocity, -config_.max_velocity, config_.max_velocity);
    velocity_known_ = true;
    accepted_interval_s_ = elapsed_s;
    accepted_ = unwrapped;
    wrap_offset_ = offset;
    since_accepted_s_ = 0.0;
    consecutive_rejections_ = 0;
    last_outcome_ = SampleOutcome::Accepted;
    return median_output(unwrapped);
  }

  if (consecutive_rejections_ < config_.max_consecutive_rejections) {
    ++consecutive_rejections_;
    ++rejected_samples_;
    since_accepted_s_ = elapsed_s;
    last_outcome_ = SampleOutcome::Rejected;
    // The replacement's error is x_a's quantization plus the velocity error
    // times tau: with an accurate hint it looks like an ordinary sample to the
    // estimator downstream, with v_a it may be a count further off.
    const double velocity =
        std::isfinite(extrapolation_velocity)
            ? std::clamp(extrapolation_velocity, -config_.max_velocity, config_.max_velocity)
            : accepted_velocity_;
    return median_output(accepted_ + velocity * elapsed_s);
  }

  // Too many in a row: this is where the signal really is (or, for a run of
  // non-finite samples, hold the prediction).
  if (std::isfinite(unwrapped)) {
    wrap_offset_ = offset;
    restart_at(unwrapped);
  } else {
    restart_at(predicted);
  }
  ++restarts_;
  last_outcome_ = SampleOutcome::Restarted;
  return last_output_;
}

AntiSpikeEstimator::AntiSpikeEstimator(const AntiSpikeConfig& config,
                                       std::unique_ptr<VelocityEstimator> inner)
    : filter_(config), inner_(std::move(inner)) {
  if (!inner_) {
    throw std::invalid_argument("anti-spike: inner estimator is null");
  }
  name_ = std::string("antispike+") + inner_->name();
}

void AntiSpikeEstimator::reset(double position) noexcept {
  filter_.reset(position);
  last_velocity_ = 0.0;
  if (std::isfinite(position)) {
    inner_->reset(position);
  }
}

double AntiSpikeEstimator::update(double position, double dt_s) noexcept {
  const double cleaned = filter_.filter(position, dt_s, last_velocity_);
  switch (filter_.last_outcome()) {
    case SampleOutcome::Ignored:
      return last_velocity_;
    case SampleOutcome::Restarted:
      inner_->reset(cleaned);
      last_velocity_ = 0.0;
      return last_velocity_;
    case SampleOutcome::Accepted:
    case SampleOutcome::Rejected:
      break;
  }
  const double limit = filter_.config().max_velocity;
  last_velocity_ = std::clamp(inner_->update(cleaned, dt_s), -limit, limit);
  return last_velocity_;
}

}  // namespace gearshift::estimation
