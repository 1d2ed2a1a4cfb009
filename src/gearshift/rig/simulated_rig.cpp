#include "gearshift/rig/simulated_rig.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "gearshift/ethercat/frame.hpp"

namespace gearshift::rig {
namespace {

namespace ec = gearshift::ethercat;
namespace ecs = gearshift::ethercat::sim;

// Half a nanosecond: fault times compare with the rig's clock, a whole
// number of periods, without round-off deciding a frame.
constexpr double kTimeToleranceS = 0.5e-9;

bool is_logical(ec::Command command) noexcept {
  return command == ec::Command::lrw || command == ec::Command::lrd || command == ec::Command::lwr;
}

std::vector<ecs::SlaveConfig> drive_configs(const RigSetup& setup) {
  std::vector<ecs::SlaveConfig> configs;
  for (std::size_t axis = 0; axis < kRigAxes; ++axis) {
    AkdSettings settings = akd_settings_for(setup.model, axis);
    settings.torque_mode = setup.torque_mode[axis];
    settings.behaviour = setup.behaviour[axis];
    configs.push_back(akd_slave_config(settings));
  }
  return configs;
}

bool strikes(const RigFault& fault, std::size_t axis) noexcept {
  return !fault.axis || *fault.axis == axis;
}

}  // namespace

// The operator on the rig's plan clock: before the plan starts it is held
// at the plan's first instant (the knob where the plan begins).
class SimulatedRig::Hand final : public sim::KnobLoad {
 public:
  Hand(const sim::GripPreset& grip, sim::ManeuverPlan plan, sim::ForceExpectation* expectation,
       const sim::Pacing& pacing)
      : operator_(grip, std::move(plan), expectation, pacing) {}

  Vec2 knob_force_n(const sim::KnobKinematics& knob) noexcept override {
    sim::KnobKinematics on_plan = knob;
    on_plan.time_s = started_ ? std::max(0.0, knob.time_s - start_s_) : 0.0;
    return operator_.knob_force_n(on_plan);
  }
  double attached_mass_kg() const noexcept override { return operator_.attached_mass_kg(); }

  void start(double plant_time_s) noexcept {
    started_ = true;
    start_s_ = plant_time_s;
  }
  const sim::SimulatedOperator& simulated_operator() const noexcept { return operator_; }

 private:
  sim::SimulatedOperator operator_;
  bool started_{false};
  double start_s_{0.0};
};

AkdSettings akd_settings_for(const sim::LeverModel& model, std::size_t axis) {
  const sim::AxisModel& a = model.axes.at(axis);
  AkdSettings settings;
  settings.position = axis;
  settings.rated_torque_nm = a.motor.rated_torque_nm;
  settings.peak_torque_nm = a.amplifier.peak_current_a * a.motor.torque_constant_nm_per_a;
  settings.counts_per_motor_rev =
      static_cast<std::uint32_t>(std::llround(a.encoder.counts_per_motor_rev));
  return settings;
}

SimulatedRig::SimulatedRig(RigSetup setup)
    : model_(std::move(setup.model)),
      chain_(std::make_unique<ecs::SlaveChain>(drive_configs(setup))) {
  for (std::size_t axis = 0; axis < kRigAxes; ++axis) {
    drives_[axis] = dynamic_cast<AkdDrive*>(&chain_->slave(axis).application());
    slaves_[axis] = &chain_->slave(axis);
    if (drives_[axis] == nullptr) {
      throw std::logic_error("simulated rig: a drive without its AKD application");
    }
  }
  // The bus adds a cycle of command delay; the total is the preset's.
  sim::LeverModel plant_model = model_;
  plant_model.command_delay_cycles = std::max(0, model_.command_delay_cycles - 1);
  plant_ = std::make_unique<sim::SimulatedLever>(plant_model, setup.seed);
  hand_ =
      std::make_unique<Hand>(setup.grip, std::move(setup.plan), setup.expectation, setup.pacing);
  plant_->attach_load(hand_.get());
  plant_->enable();  // the drives decide the torque: zero unless enabled
  faults_.reserve(setup.faults.size() + kMaxArmedFaults);
  for (RigFault& fault : setup.faults) {
    faults_.push_back({std::move(fault), std::nullopt, std::nullopt});
  }
}

SimulatedRig::~SimulatedRig() = default;

const sim::SimulatedOperator& SimulatedRig::hand() const noexcept {
  return hand_->simulated_operator();
}

std::int64_t SimulatedRig::period_ns() const noexcept {
  const std::int64_t selection = drives_[0]->cycle_time_ns();
  return selection > 0 ? selection : drives_[1]->cycle_time_ns();
}

double SimulatedRig::rig_time_s() const noexcept {
  if (!counters_.plan_start_period) {
    return 0.0;
  }
  return static_cast<double>(counters_.periods - *counters_.plan_start_period) *
         static_cast<double>(period_ns()) * 1e-9;
}

ec::AlState SimulatedRig::drive_al_state(std::size_t axis) const noexcept {
  return slaves_[axis]->state();
}

bool SimulatedRig::is_process_data_frame(std::span<std::uint8_t> frame) const noexcept {
  if (period_ns() <= 0) {
    return false;
  }
  bool exchanging = false;
  for (std::size_t axis = 0; axis < kRigAxes; ++axis) {
    const ec::AlState state = drive_al_state(axis);
    exchanging = exchanging || state == ec::AlState::safeop || state == ec::AlState::op;
  }
  if (!exchanging) {
    return false;
  }
  ec::DatagramList datagrams;
  if (ec::parse_frame(frame, datagrams) != ec::FrameError::none) {
    return false;
  }
  for (const ec::DatagramView& datagram : datagrams) {
    if (is_logical(datagram.command())) {
      return true;
    }
  }
  return false;
}

bool SimulatedRig::arm_fault(const RigFault& fault) {
  std::size_t slot = armed_count_.load(std::memory_order_relaxed);
  do {
    if (slot >= kMaxArmedFaults) {
      return false;
    }
  } while (!armed_count_.compare_exchange_weak(slot, slot + 1, std::memory_order_relaxed));
  armed_[slot].fault = fault;
  armed_[slot].posted.store(true, std::memory_order_release);
  return true;
}

void SimulatedRig::take_armed_faults() noexcept {
  for (ArmedFault& armed : armed_) {
    if (armed.taken || !armed.posted.load(std::memory_order_acquire)) {
      continue;
    }
    armed.taken = true;
    FaultRecord record{std::move(armed.fault), std::nullopt, std::nullopt};
    record.fault.start_s += rig_time_s();
    // Within the capacity reserved: no allocation.
    faults_.push_back(std::move(record));
  }
}

void SimulatedRig::update_faults() noexcept {
  if (!counters_.plan_start_period) {
    return;  // the rig's clock starts with the plan
  }
  const std::uint64_t period = counters_.periods - *counters_.plan_start_period;
  const double now_s = rig_time_s();
  std::array<bool, kRigAxes> drive_fault{};
  std::array<bool, kRigAxes> safe_torque_off{};
  std::array<bool, kRigAxes> frozen{};
  bool drop = false;
  for (FaultRecord& record : faults_) {
    const RigFault& fault = record.fault;
    const bool begun = now_s + kTimeToleranceS >= fault.start_s;
    const bool over = fault.length_s && now_s + kTimeToleranceS >= fault.start_s + *fault.length_s;
    if (!begun || over) {
      if (over && record.struck_period && !record.ended_period) {
        record.ended_period = period;
      }
      continue;
    }
    const bool strikes_now = !record.struck_period;
    if (strikes_now) {
      record.struck_period = period;
    }
    for (std::size_t axis = 0; axis < kRigAxes; ++axis) {
      if (!strikes(fault, axis)) {
        continue;
      }
      switch (fault.kind) {
        case RigFaultKind::drive_fault:
          drive_fault[axis] = true;
          if (strikes_now) {
            drives_[axis]->raise_fault(fault.code);
          }
          break;
        case RigFaultKind::safe_torque_off:
          safe_torque_off[axis] = true;
          break;
        case RigFaultKind::freeze_position:
          frozen[axis] = true;
          break;
        case RigFaultKind::drop_frames:
          break;
      }
    }
    drop = drop || fault.kind == RigFaultKind::drop_frames;
  }
  for (std::size_t axis = 0; axis < kRigAxes; ++axis) {
    if (drive_fault_[axis] && !drive_fault[axis]) {
      drives_[axis]->clear_fault_cause();
    }
    if (safe_torque_off_[axis] != safe_torque_off[axis]) {
      drives_[axis]->set_safe_torque_off(safe_torque_off[axis]);
    }
    if (position_frozen_[axis] != frozen[axis]) {
      drives_[axis]->freeze_position(frozen[axis]);
    }
  }
  drive_fault_ = drive_fault;
  safe_torque_off_ = safe_torque_off;
  position_frozen_ = frozen;
  dropping_frames_ = drop;
}

void SimulatedRig::run_period() noexcept {
  device::TorqueCommand command{};
  for (std::size_t axis = 0; axis < kRigAxes; ++axis) {
    // Outputs count only in OP: in SAFEOP the drive holds them safe.
    const double motor_nm =
        drive_al_state(axis) == ec::AlState::op ? drives_[axis]->commanded_motor_torque_nm() : 0.0;
    applied_motor_torque_nm_[axis] = motor_nm;
    command.joint_torque_nm[axis] = motor_nm * model_.axes[axis].transmission.ratio;
  }
  plant_->write(command);
  plant_->advance(static_cast<double>(period_ns()) * 1e-9);
  ++counters_.periods;
  plant_->read(reading_);
  const sim::PlantTruth& truth = plant_->truth();
  for (std::size_t axis = 0; axis < kRigAxes; ++axis) {
    const AkdDrive& drive = *drives_[axis];
    const double motor_velocity_rad_s =
        truth.axes[axis].velocity_rad_s * model_.axes[axis].transmission.ratio;
    MotorFeedback feedback;
    feedback.position_counts = reading_.axes[axis].raw_counts;
    feedback.velocity_units = akd::velocity_units(motor_velocity_rad_s, drive.scaling());
    feedback.torque_per_mille =
        akd::torque_per_mille(reading_.axes[axis].motor_torque_actual_nm, drive.scaling(),
                              std::numeric_limits<std::int16_t>::max());
    drives_[axis]->latch_feedback(feedback);
    slaves_[axis]->refresh_inputs();
  }
}

bool SimulatedRig::process_frame(std::span<std::uint8_t> frame, std::int64_t now_ns) noexcept {
  ++counters_.frames;
  const bool process_data = is_process_data_frame(frame);
  if (process_data) {
    take_armed_faults();
    update_faults();
    run_period();
  }
  if (dropping_frames_) {
    ++counters_.dropped_by_fault;
    chain_->advance(now_ns);  // the drives' watchdogs still see the time pass
    return false;
  }
  const bool returned = chain_->process_frame(frame, now_ns);
  counters_.answered += returned ? 1 : 0;
  if (process_data && !counters_.plan_start_period &&
      drives_[0]->state() == cia402::State::OperationEnabled &&
      drives_[1]->state() == cia402::State::OperationEnabled) {
    counters_.plan_start_period = counters_.periods;
    hand_->start(plant_->time_s());
  }
  return returned;
}

void SimulatedRig::advance(std::int64_t now_ns) noexcept { chain_->advance(now_ns); }

}  // namespace gearshift::rig
