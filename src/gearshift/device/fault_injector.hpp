// A device in front of another that, on request, misbehaves the way a bus or
// a drive can: reads that time out, readings that stop changing (stale), a
// communication error, a drive fault bit, an encoder spike. Everything else
// passes through. It is how the fault-injection tests and the
// dashboard's test hook reach the control loop's watchdogs without touching
// the loop. Any thread may arm an injection (atomics); it takes effect on the
// next read, on the control thread. Real-time safe.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "gearshift/device/device.hpp"

namespace gearshift::device {

enum class Injection : std::uint8_t {
  None = 0,
  Timeout,             // read() returns Timeout
  Stale,               // read() returns Ok with the previous reading, unchanged
  CommunicationError,  // read() returns CommunicationError
  DriveFault,          // both drives report a fault
  EncoderSpike,        // joint 2's angle is off by spike_rad
};

class FaultInjector final : public Device {
 public:
  explicit FaultInjector(Device& inner) noexcept : inner_(inner) {}

  // The next `reads` reads misbehave as `what` (EncoderSpike: by spike_rad).
  void inject(Injection what, int reads, double spike_rad = 0.2) noexcept;
  void clear() noexcept { remaining_.store(0); }
  int remaining() const noexcept { return remaining_.load(); }

  const DeviceCapabilities& capabilities() const noexcept override { return inner_.capabilities(); }
  IoResult enable() noexcept override { return inner_.enable(); }
  IoResult disable() noexcept override { return inner_.disable(); }
  IoResult read(DeviceReading& out) noexcept override;
  void exchange() noexcept override { inner_.exchange(); }
  void reset_faults() noexcept override { inner_.reset_faults(); }
  std::string describe_fault() override { return inner_.describe_fault(); }
  IoResult write(const TorqueCommand& command) noexcept override {
    last_command_ = command;
    ++writes_;
    return inner_.write(command);
  }
  // What the loop last wrote and how often (for the thread that ticks).
  const TorqueCommand& last_command() const noexcept { return last_command_; }
  std::uint64_t writes() const noexcept { return writes_; }

 private:
  Device& inner_;
  std::atomic<std::uint8_t> what_{0};
  std::atomic<int> remaining_{0};
  std::atomic<double> spike_rad_{0.0};
  DeviceReading last_{};
  TorqueCommand last_command_{};
  std::uint64_t writes_{0};
};

}  // namespace gearshift::device
