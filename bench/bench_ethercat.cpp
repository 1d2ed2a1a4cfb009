// Cost of the EtherCAT cyclic frame for two slaves, as the master builds
// and reads it every cycle: LRW of the 32-byte logical image (2 x 6 output
// bytes, then 2 x 10 input bytes), FRMW of the DC reference clock's system
// time 0x0910 (8 bytes), BRD of AL status 0x0130 (2 bytes) and FPRD of the
// system time difference 0x092C (4 bytes).
//  - EthercatCyclicFrame/Encode: reset, four appends with the outputs
//    copied into the LRW, finish.
//  - EthercatCyclicFrame/Decode: parse the reply, check each datagram's
//    command, index and working counter, copy the inputs out, read the AL
//    status and the time difference.
//  - EthercatCyclicFrame/EncodeDecode: both, one cycle's codec work.
#include <array>
#include <cstdint>
#include <cstring>

#include <benchmark/benchmark.h>

#include "gearshift/ethercat/frame.hpp"
#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat/wire.hpp"

namespace {

using namespace gearshift::ethercat;

constexpr std::uint32_t kLogicalStart = 0x00010000;
constexpr std::uint16_t kOutputBytes = 12;  // 2 slaves x 6
constexpr std::uint16_t kInputBytes = 20;   // 2 slaves x 10
constexpr std::uint16_t kImageBytes = kOutputBytes + kInputBytes;
constexpr std::uint16_t kReferenceClock = 0x1001;
constexpr std::uint16_t kExpectedLrwWkc = 2 * 2 + 1 * 2;  // 2 x outputs + 1 x inputs
constexpr std::uint16_t kSlaves = 2;

struct Cycle {
  std::array<std::uint8_t, kMaxFrameBytes> tx{};
  std::array<std::uint8_t, kMaxFrameBytes> rx{};
  std::size_t rx_size = 0;
  std::array<std::uint8_t, kOutputBytes> outputs{};
  std::array<std::uint8_t, kInputBytes> inputs{};
  std::uint8_t index = 0;
  std::uint16_t dc_slave = 0x1001;
};

std::size_t encode(Cycle& cycle, FrameBuilder& builder) {
  builder.reset();
  const auto base = cycle.index;
  const std::span<std::uint8_t> image =
      builder.append_logical(Command::lrw, base, kLogicalStart, kImageBytes);
  std::memcpy(image.data(), cycle.outputs.data(), kOutputBytes);
  builder.append(Command::frmw, static_cast<std::uint8_t>(base + 1), kReferenceClock,
                 reg::kDcSystemTime, 8);
  builder.append(Command::brd, static_cast<std::uint8_t>(base + 2), 0, reg::kAlStatus, 2);
  builder.append(Command::fprd, static_cast<std::uint8_t>(base + 3), cycle.dc_slave,
                 reg::kDcSystemTimeDifference, 4);
  return builder.finish().size();
}

// True when every datagram came back as sent with the expected WKC.
bool decode(Cycle& cycle, std::uint16_t& al_status, std::uint32_t& time_difference) {
  DatagramList list;
  if (parse_frame(std::span(cycle.rx.data(), cycle.rx_size), list) != FrameError::none ||
      list.count != 4) {
    return false;
  }
  constexpr std::array<Command, 4> kCommands{Command::lrw, Command::frmw, Command::brd,
                                             Command::fprd};
  constexpr std::array<std::uint16_t, 4> kWkcs{kExpectedLrwWkc, kSlaves, kSlaves, 1};
  bool ok = true;
  for (std::size_t i = 0; i < 4; ++i) {
    ok = ok && list[i].command() == kCommands[i] &&
         list[i].index() == static_cast<std::uint8_t>(cycle.index + i) &&
         list[i].working_counter() == kWkcs[i];
  }
  std::memcpy(cycle.inputs.data(), list[0].data().data() + kOutputBytes, kInputBytes);
  al_status = load_le16(list[2].data().data());
  time_difference = load_le32(list[3].data().data());
  return ok;
}

// The reply the two slaves would return for the frame in `cycle.tx`.
void make_reply(Cycle& cycle, std::size_t size) {
  cycle.rx = cycle.tx;
  cycle.rx_size = size;
  mark_frame_processed(std::span(cycle.rx.data(), size));
  DatagramList list;
  parse_frame(std::span(cycle.rx.data(), size), list);
  for (std::size_t i = 0; i < kInputBytes; ++i) {
    list[0].data()[kOutputBytes + i] = static_cast<std::uint8_t>(i);
  }
  store_le16(list[2].data().data(), static_cast<std::uint16_t>(AlState::op));
  list[0].set_working_counter(kExpectedLrwWkc);
  list[1].set_working_counter(kSlaves);
  list[2].set_working_counter(kSlaves);
  list[3].set_working_counter(1);
}

void EthercatCyclicFrame(benchmark::State& state, bool do_encode, bool do_decode) {
  Cycle cycle;
  FrameBuilder builder(cycle.tx);
  make_reply(cycle, encode(cycle, builder));
  std::uint16_t al_status = 0;
  std::uint32_t time_difference = 0;
  for (auto _ : state) {
    if (do_encode) {
      cycle.outputs[0] = static_cast<std::uint8_t>(cycle.outputs[0] + 1);
      benchmark::DoNotOptimize(encode(cycle, builder));
    }
    if (do_decode && !decode(cycle, al_status, time_difference)) {
      state.SkipWithError("the reply did not decode as expected");
      break;
    }
    benchmark::DoNotOptimize(cycle.inputs);
    benchmark::DoNotOptimize(al_status);
    benchmark::DoNotOptimize(time_difference);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK_CAPTURE(EthercatCyclicFrame, Encode, true, false);
BENCHMARK_CAPTURE(EthercatCyclicFrame, Decode, false, true);
BENCHMARK_CAPTURE(EthercatCyclicFrame, EncodeDecode, true, true);

}  // namespace
