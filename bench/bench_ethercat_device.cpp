// The master's CPU time for one control cycle of the lever on two AKDs at
// 4 kHz: EthercatDevice::write() + exchange() + read(), i.e. the torque
// conversion, the frame built and sent (LRW of both drives' process data,
// FRMW of the reference clock, BRD of AL status, FPRD of a DC deviation),
// the reply received, matched and checked, the bus supervision, the
// diagnostics published, the inputs decoded, both CiA 402 axes stepped,
// the positions unwrapped and checked for a frozen feedback, the reading
// and the status published.
//
// The device is brought up and enabled against two simulated AKDs
// (rig/simulated_akd.hpp) over an InProcessTransport; then the transport
// stops passing frames to them and answers every frame at once with their
// last reply (its datagram indices, and the data of its NOP datagram, the
// cycle's number, set to the frame's, as no ESC touches a NOP), so the
// figure is the master's work, not a simulated slave's.
//  - EthercatDeviceCycle/FourKilohertz: the drives enabled, torque staged
//    and converted each cycle.
#include <array>
#include <cstdint>
#include <cstring>
#include <span>

#include <benchmark/benchmark.h>

#include "gearshift/ethercat/frame.hpp"
#include "gearshift/ethercat/in_process_transport.hpp"
#include "gearshift/ethercat_device/ethercat_device.hpp"
#include "gearshift/ethercat_master/master.hpp"
#include "gearshift/ethercat_sim/slave_chain.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/rig/simulated_akd.hpp"

namespace {

using namespace gearshift;

// Passes frames to `inner` until freeze(); then answers each frame with the
// last reply seen, its datagram indices and NOP data taken from the frame
// sent.
class PrebuiltReplyTransport final : public ethercat::Transport {
 public:
  explicit PrebuiltReplyTransport(ethercat::Transport& inner) noexcept : inner_(inner) {}

  ethercat::TransportStatus send(std::span<const std::uint8_t> frame) noexcept override {
    if (!frozen_) {
      return inner_.send(frame);
    }
    pending_ = frame.size() == reply_size_;
    if (!pending_) {
      ++mismatched_;
      return ethercat::TransportStatus::ok;  // a frame of another layout: never answered
    }
    std::memcpy(answer_.data(), reply_.data(), reply_size_);
    for (std::size_t i = 0; i < index_count_; ++i) {
      answer_[index_offsets_[i]] = frame[index_offsets_[i]];
    }
    for (std::size_t i = 0; i < nop_count_; ++i) {
      std::memcpy(answer_.data() + nop_data_[i].offset, frame.data() + nop_data_[i].offset,
                  nop_data_[i].length);
    }
    return ethercat::TransportStatus::ok;
  }

  ethercat::ReceiveResult receive(std::span<std::uint8_t> buffer,
                                  std::int64_t deadline_ns) noexcept override {
    if (!frozen_) {
      const ethercat::ReceiveResult result = inner_.receive(buffer, deadline_ns);
      if (result.status == ethercat::TransportStatus::ok) {
        std::memcpy(reply_.data(), buffer.data(), result.size);
        reply_size_ = result.size;
      }
      return result;
    }
    if (!pending_) {
      return {ethercat::TransportStatus::timeout, 0};
    }
    pending_ = false;
    std::memcpy(buffer.data(), answer_.data(), reply_size_);
    return {ethercat::TransportStatus::ok, reply_size_};
  }

  // From now on the last reply answers every frame. False when it does not
  // parse as a frame.
  bool freeze() {
    ethercat::DatagramList list;
    if (ethercat::parse_frame(std::span<std::uint8_t>(reply_.data(), reply_size_), list) !=
        ethercat::FrameError::none) {
      return false;
    }
    // The datagram header's index byte: 1 after the command byte, which
    // starts the 10-byte header in front of the data.
    index_count_ = 0;
    nop_count_ = 0;
    for (const ethercat::DatagramView& datagram : list) {
      const std::uint8_t* header = datagram.data().data() - ethercat::kDatagramHeaderBytes;
      index_offsets_[index_count_++] = static_cast<std::size_t>(header - reply_.data()) + 1;
      if (datagram.command() == ethercat::Command::nop) {
        nop_data_[nop_count_++] = {static_cast<std::size_t>(datagram.data().data() - reply_.data()),
                                   datagram.data().size()};
      }
    }
    frozen_ = true;
    return true;
  }
  std::uint64_t mismatched() const noexcept { return mismatched_; }

 private:
  ethercat::Transport& inner_;
  std::array<std::uint8_t, ethercat::kMaxFrameBytes> reply_{};
  std::array<std::uint8_t, ethercat::kMaxFrameBytes> answer_{};
  std::size_t reply_size_ = 0;
  std::array<std::size_t, ethercat::kMaxDatagramsPerFrame> index_offsets_{};
  std::size_t index_count_ = 0;
  struct Span {
    std::size_t offset = 0;
    std::size_t length = 0;
  };
  std::array<Span, ethercat::kMaxDatagramsPerFrame> nop_data_{};
  std::size_t nop_count_ = 0;
  bool frozen_ = false;
  bool pending_ = false;
  std::uint64_t mismatched_ = 0;
};

void EthercatDeviceCycle(benchmark::State& state) {
  const sim::LeverModel preset = io::load_device_preset("thesis-akd");
  std::vector<ethercat::sim::SlaveConfig> drives;
  for (std::size_t axis = 0; axis < 2; ++axis) {
    rig::AkdSettings akd;
    akd.position = axis;
    akd.rated_torque_nm = preset.axes[axis].motor.rated_torque_nm;
    akd.peak_torque_nm = preset.axes[axis].motor.torque_constant_nm_per_a *
                         preset.axes[axis].amplifier.peak_current_a;
    drives.push_back(rig::akd_slave_config(akd));
  }
  ethercat::sim::SlaveChain chain(std::move(drives));
  ethercat::InProcessTransport wire(chain);
  PrebuiltReplyTransport transport(wire);
  ethercat_device::EthercatDeviceSettings settings;
  settings.rate_hz = 4000.0;
  settings.keep_alive = false;
  settings.master.link.reply_timeout_ns = 5'000'000;
  settings.master.mailbox.poll_interval_ns = 0;
  settings.dc.static_drift_frames = 50;
  settings.dc.sync0_lead_ns = 2'000'000;
  auto device = ethercat_device::open_ethercat_device(transport, "bench0", preset, settings);
  device::DeviceReading reading;
  device->enable();
  for (int k = 0; k < 200; ++k) {
    device->exchange();
    device->read(reading);
  }
  if (!(reading.axes[0].status.enabled && reading.axes[1].status.enabled) || !transport.freeze()) {
    state.SkipWithError("the drives did not enable against the simulated rig");
    return;
  }
  device::TorqueCommand command{{0.5, -0.5}};
  for (auto _ : state) {
    command.joint_torque_nm[0] = -command.joint_torque_nm[0];
    device->write(command);
    device->exchange();
    benchmark::DoNotOptimize(device->read(reading));
    benchmark::ClobberMemory();
  }
  if (transport.mismatched() != 0 || !reading.axes[0].status.enabled) {
    state.SkipWithError("a frame did not match the prebuilt reply");
  }
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK(EthercatDeviceCycle)->Name("EthercatDeviceCycle/FourKilohertz");

}  // namespace
