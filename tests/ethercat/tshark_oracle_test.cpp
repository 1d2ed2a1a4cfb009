// An independent decoder checks the codec: golden frames of every datagram
// type and mailbox message the master sends, as the library's encoders
// build them, with plausible replies from two slaves, are written to a pcap
// and decoded by Debian's tshark (Wireshark's EtherCAT dissectors ecatf,
// ecat and ecat_mailbox); the test asserts the decoded fields.
#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "ethercat/shell_command.hpp"
#include "gearshift/ethercat/frame.hpp"
#include "gearshift/ethercat/mailbox.hpp"
#include "gearshift/ethercat/pcap_writer.hpp"
#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat/sii.hpp"
#include "gearshift/ethercat/wire.hpp"
#include "scratch_directory.hpp"

namespace gearshift::ethercat::tshark_oracle_test {

using Bytes = std::vector<std::uint8_t>;

constexpr std::uint16_t kSlave0 = 0x1001;
constexpr std::uint16_t kSlave1 = 0x1002;
constexpr std::uint16_t kRxMailbox = 0x1000;  // SM0, master -> slave
constexpr std::uint16_t kTxMailbox = 0x1080;  // SM1, slave -> master
constexpr std::size_t kMailboxBytes = 128;
constexpr std::uint32_t kLogicalStart = 0x00010000;

// One datagram of a golden frame: the request as the master builds it, and
// what the slaves put in the reply.
struct Datagram {
  Command command = Command::nop;
  std::uint16_t adp = 0;
  std::uint16_t ado = 0;
  Bytes request;  // the data the master sends (its length is the datagram's)
  Bytes reply;    // the data in the reply (empty: as sent)
  std::uint16_t wkc = 0;
};

class GoldenCapture {
 public:
  // Adds the request frame and its reply; returns the request's frame number
  // in the capture (1-based, as tshark counts).
  int add(const std::vector<Datagram>& datagrams) {
    std::array<std::uint8_t, kMaxFrameBytes> buffer{};
    FrameBuilder builder(buffer);
    for (const Datagram& d : datagrams) {
      const auto length = static_cast<std::uint16_t>(d.request.size());
      const std::span<std::uint8_t> data =
          command_addressing(d.command) == Addressing::logical
              ? builder.append_logical(d.command, next_index_,
                                       static_cast<std::uint32_t>(d.ado) << 16 | d.adp, length)
              : builder.append(d.command, next_index_, d.adp, d.ado, length);
      std::copy(d.request.begin(), d.request.end(), data.begin());
      ++next_index_;
    }
    const auto request = builder.finish();
    frames_.emplace_back(request.begin(), request.end());
    Bytes reply = frames_.back();
    mark_frame_processed(reply);
    DatagramList list;
    EXPECT_EQ(parse_frame(reply, list), FrameError::none);
    for (std::size_t i = 0; i < list.count; ++i) {
      if (!datagrams[i].reply.empty()) {
        std::copy(datagrams[i].reply.begin(), datagrams[i].reply.end(), list[i].data().begin());
      }
      list[i].set_working_counter(datagrams[i].wkc);
    }
    frames_.push_back(reply);
    return static_cast<int>(frames_.size()) - 1;
  }

  void write(const std::string& path) const {
    PcapWriter writer(path);
    // 2024-01-01 00:00:00 UTC, 250 us apart.
    std::int64_t time_ns = 1'704'067'200'000'000'000;
    for (const Bytes& frame : frames_) {
      writer.write(frame, time_ns);
      time_ns += 250'000;
    }
    writer.close();
  }

 private:
  std::vector<Bytes> frames_;
  std::uint8_t next_index_ = 1;
};

Bytes le(std::uint64_t value, std::size_t bytes) {
  Bytes out(bytes);
  store_le(out, value);
  return out;
}

Bytes concat(const Bytes& a, const Bytes& b) {
  Bytes out = a;
  out.insert(out.end(), b.begin(), b.end());
  return out;
}

Bytes sm_records(const SyncManagerRecord& a, const SyncManagerRecord& b) {
  Bytes out(2 * kSmBytes);
  a.encode(std::span(out).first<kSmBytes>());
  b.encode(std::span(out).subspan<kSmBytes, kSmBytes>());
  return out;
}

Bytes fmmu_record(const FmmuRecord& record) {
  Bytes out(kFmmuBytes);
  record.encode(std::span(out).first<kFmmuBytes>());
  return out;
}

// A mailbox datagram: the whole SM0 written by FPWR, or SM1 read by FPRD.
template <typename Encode>
Datagram mailbox_write(Encode encode) {
  Bytes mailbox(kMailboxBytes);
  encode(std::span(mailbox));
  return {Command::fpwr, kSlave0, kRxMailbox, mailbox, {}, 1};
}
template <typename Encode>
Datagram mailbox_read(Encode encode) {
  Bytes mailbox(kMailboxBytes);
  encode(std::span(mailbox));
  return {Command::fprd, kSlave0, kTxMailbox, Bytes(kMailboxBytes), mailbox, 1};
}

Bytes iota_bytes(std::size_t n, std::uint8_t first) {
  Bytes out(n);
  for (std::size_t i = 0; i < n; ++i) {
    out[i] = static_cast<std::uint8_t>(first + i);
  }
  return out;
}

// Frame numbers of the golden capture's requests (the reply is the next).
struct GoldenFrames {
  int al_control_broadcast, al_status_broadcast, station_address_write, station_address_read,
      mailbox_sms, fmmu, eeprom_command, eeprom_status, eeprom_data, al_control, al_status,
      dc_latch, dc_receive_times, dc_offset, dc_activation, dc_start_time, dc_cycle, armw, frmw,
      lrd, lwr, lrw, cyclic;
  int download_expedited, download_expedited_response, download_normal, download_response,
      download_segment, download_segment_response, download_last_segment,
      download_last_segment_response, upload_expedited, upload_expedited_response, upload_normal,
      upload_normal_response, upload_segment, upload_segment_response, abort, emergency;
};

GoldenFrames build_golden(GoldenCapture& capture) {
  GoldenFrames f{};
  // Scan and addresses.
  f.al_control_broadcast = capture.add({{Command::bwr, 0, reg::kAlControl, le(0x0011, 2), {}, 2}});
  f.al_status_broadcast =
      capture.add({{Command::brd, 0, reg::kAlStatus, Bytes(2), le(0x0001, 2), 2}});
  f.station_address_write = capture.add(
      {{Command::apwr, auto_increment_address(0), reg::kStationAddress, le(kSlave0, 2), {}, 1}});
  f.station_address_read = capture.add({{Command::aprd, auto_increment_address(1),
                                         reg::kStationAddress, Bytes(2), le(kSlave1, 2), 1}});
  // Mailbox SyncManagers in one write, and an FMMU.
  f.mailbox_sms = capture.add(
      {{Command::fpwr,
        kSlave0,
        sm_register(0),
        sm_records({kRxMailbox, kMailboxBytes, kSmControlMailboxWrite, 0, kSmActivateEnable, 0},
                   {kTxMailbox, kMailboxBytes, kSmControlMailboxRead, 0, kSmActivateEnable, 0}),
        {},
        1}});
  f.fmmu = capture.add({{Command::fpwr,
                         kSlave0,
                         fmmu_register(0),
                         fmmu_record({kLogicalStart, 6, 0, 7, 0x1100, 0, kFmmuTypeWrite, 1}),
                         {},
                         1}});
  // SII: read command at word 0x0008, status, data.
  f.eeprom_command = capture.add({{Command::fpwr,
                                   kSlave0,
                                   reg::kEepromControl,
                                   concat(le(eeprom::kCommandRead, 2), le(sii_word::kVendorId, 4)),
                                   {},
                                   1}});
  f.eeprom_status = capture.add({{Command::fprd, kSlave0, reg::kEepromControl, Bytes(2),
                                  le(eeprom::kReadSize8Bytes | eeprom::kCommandRead, 2), 1}});
  f.eeprom_data = capture.add(
      {{Command::fprd, kSlave0, reg::kEepromData, Bytes(8), le(0x00000001E0000001ULL, 8), 1}});
  // AL control and status (a refused PREOP -> SAFEOP).
  f.al_control = capture.add({{Command::fpwr, kSlave1, reg::kAlControl, le(0x0004, 2), {}, 1}});
  f.al_status = capture.add({{Command::fprd, kSlave1, reg::kAlStatus, Bytes(6),
                              Bytes{0x12, 0x00, 0x00, 0x00, 0x1D, 0x00}, 1}});
  // Distributed clocks.
  f.dc_latch = capture.add({{Command::bwr, 0, reg::kDcReceiveTimePort0, Bytes(4), {}, 2}});
  f.dc_receive_times =
      capture.add({{Command::fprd, kSlave1, reg::kDcReceiveTimePort0, Bytes(16),
                    concat(concat(le(0x11223344, 4), le(0x11223544, 4)), Bytes(8)), 1}});
  f.dc_offset = capture.add(
      {{Command::fpwr, kSlave1, reg::kDcSystemTimeOffset, le(0x0000012345678900ULL, 8), {}, 1}});
  f.dc_activation = capture.add({{Command::fpwr, kSlave0, reg::kDcActivation, le(0x03, 1), {}, 1}});
  f.dc_start_time = capture.add(
      {{Command::fpwr, kSlave0, reg::kDcStartTime, le(0x000002540BE40000ULL, 8), {}, 1}});
  f.dc_cycle =
      capture.add({{Command::fpwr, kSlave0, reg::kDcSync0CycleTime, le(250000, 4), {}, 1}});
  f.armw = capture.add({{Command::armw, auto_increment_address(0), reg::kDcSystemTime, Bytes(8),
                         le(0x000002540BE3FF00ULL, 8), 2}});
  f.frmw = capture.add(
      {{Command::frmw, kSlave0, reg::kDcSystemTime, Bytes(8), le(0x000002540BE3FF00ULL, 8), 2}});
  // Process data: logical commands (ADP = low half, ADO = high half).
  const auto low = static_cast<std::uint16_t>(kLogicalStart);
  const auto high = static_cast<std::uint16_t>(kLogicalStart >> 16);
  f.lrd = capture.add({{Command::lrd, low, high, Bytes(10), iota_bytes(10, 0x40), 2}});
  f.lwr = capture.add({{Command::lwr, low, high, iota_bytes(6, 0x10), {}, 2}});
  f.lrw = capture.add({{Command::lrw, low, high, iota_bytes(32, 0x20), {}, 6}});
  // The cyclic frame: LRW, FRMW of the reference clock, BRD of AL status,
  // FPRD of the system time difference.
  f.cyclic = capture.add(
      {{Command::lrw, low, high, iota_bytes(32, 0x20), {}, 6},
       {Command::frmw, kSlave0, reg::kDcSystemTime, Bytes(8), {}, 2},
       {Command::brd, 0, reg::kAlStatus, Bytes(2), le(0x0008, 2), 2},
       {Command::fprd, kSlave1, reg::kDcSystemTimeDifference, Bytes(4), le(0x80000010, 4), 1}});

  // SDO download expedited: 0x7000:01 u16.
  const Bytes two{0x34, 0x12};
  f.download_expedited = capture.add({mailbox_write([&](std::span<std::uint8_t> mailbox) {
    encode_sdo_download_initiate(mailbox, 1, {0x7000, 0x01}, two);
  })});
  f.download_expedited_response = capture.add({mailbox_read([](std::span<std::uint8_t> mailbox) {
    encode_sdo_download_response(mailbox, 1, {0x7000, 0x01});
  })});
  // SDO download normal and segmented: 300 bytes into 0x2000:00 (112 in the
  // initiate, then 119 and the last 69).
  const Bytes scratch = iota_bytes(300, 0);
  f.download_normal = capture.add({mailbox_write([&](std::span<std::uint8_t> mailbox) {
    encode_sdo_download_initiate(mailbox, 2, {0x2000, 0x00}, scratch);
  })});
  f.download_response = capture.add({mailbox_read([](std::span<std::uint8_t> mailbox) {
    encode_sdo_download_response(mailbox, 2, {0x2000, 0x00});
  })});
  f.download_segment = capture.add({mailbox_write([&](std::span<std::uint8_t> mailbox) {
    encode_sdo_download_segment(mailbox, 3, false, std::span(scratch).subspan(112));
  })});
  f.download_segment_response = capture.add({mailbox_read([](std::span<std::uint8_t> mailbox) {
    encode_sdo_download_segment_response(mailbox, 3, false);
  })});
  f.download_last_segment = capture.add({mailbox_write([&](std::span<std::uint8_t> mailbox) {
    encode_sdo_download_segment(mailbox, 4, true, std::span(scratch).subspan(231));
  })});
  f.download_last_segment_response = capture.add({mailbox_read([](std::span<std::uint8_t> mailbox) {
    encode_sdo_download_segment_response(mailbox, 4, true);
  })});
  // SDO upload expedited: 0x1018:01 vendor id.
  f.upload_expedited = capture.add({mailbox_write([](std::span<std::uint8_t> mailbox) {
    encode_sdo_upload_initiate(mailbox, 5, {0x1018, 0x01});
  })});
  const Bytes vendor = le(0xE0000001, 4);
  f.upload_expedited_response = capture.add({mailbox_read([&](std::span<std::uint8_t> mailbox) {
    encode_sdo_upload_response(mailbox, 5, {0x1018, 0x01}, vendor);
  })});
  // SDO upload normal and segmented: a 117-byte 0x1008 (112, then a short 5).
  const Bytes name = iota_bytes(117, 0x41);
  f.upload_normal = capture.add({mailbox_write([](std::span<std::uint8_t> mailbox) {
    encode_sdo_upload_initiate(mailbox, 6, {0x1008, 0x00});
  })});
  f.upload_normal_response = capture.add({mailbox_read([&](std::span<std::uint8_t> mailbox) {
    encode_sdo_upload_response(mailbox, 6, {0x1008, 0x00}, name);
  })});
  f.upload_segment = capture.add({mailbox_write([](std::span<std::uint8_t> mailbox) {
    encode_sdo_upload_segment_request(mailbox, 7, false);
  })});
  f.upload_segment_response = capture.add({mailbox_read([&](std::span<std::uint8_t> mailbox) {
    encode_sdo_upload_segment_response(mailbox, 7, false, std::span(name).subspan(112));
  })});
  // A refused download (answered with an abort), and an emergency.
  f.abort = capture.add({mailbox_read([](std::span<std::uint8_t> mailbox) {
    encode_sdo_abort(mailbox, 1, {0x1C12, 0x00}, sdo_abort::kReadOnly);
  })});
  f.emergency = capture.add({mailbox_read([](std::span<std::uint8_t> mailbox) {
    encode_emergency(mailbox, 2, {0x8130, 0x11, {1, 2, 3, 4, 5}});
  })});
  return f;
}

// The fields asked of tshark, one column each (-T fields). A field that
// occurs several times in a frame prints as a comma-separated list.
constexpr std::array kFields = {
    "frame.number",
    "eth.src",
    "_ws.malformed",
    "_ws.expert.severity",
    "ecatf.length",
    "ecatf.type",
    "ecat.cmd",
    "ecat.idx",
    "ecat.adp",
    "ecat.ado",
    "ecat.lad",
    "ecat.subframe.length",
    "ecat.cnt",
    "ecat.sub1.cmd",
    "ecat.sub1.lad",
    "ecat.sub1.cnt",
    "ecat.sub2.cmd",
    "ecat.sub2.adp",
    "ecat.sub2.ado",
    "ecat.sub2.cnt",
    "ecat.sub3.cmd",
    "ecat.sub3.ado",
    "ecat.sub3.cnt",
    "ecat.sub4.cmd",
    "ecat.sub4.adp",
    "ecat.sub4.ado",
    "ecat.sub4.cnt",
    "ecat.reg.alctrl",
    "ecat.reg.alstatus",
    "ecat.reg.alstatuscode",
    "ecat.reg.physaddr",
    "ecat.syncman.start",
    "ecat.syncman.len",
    "ecat.syncman.ctrlstatus",
    "ecat.syncman.smenable",
    "ecat.fmmu.lstart",
    "ecat.fmmu.llen",
    "ecat.fmmu.pstart",
    "ecat.fmmu.type",
    "ecat.fmmu.activate",
    "ecat.reg.ctrlstat",
    "ecat.reg.addrl",
    "ecat.reg.data0",
    "ecat.reg.data1",
    "ecat.reg.dc.recv0",
    "ecat.reg.dc.recv1",
    "ecat.reg.dc.systime",
    "ecat.reg.dc.systimeoffs",
    "ecat.reg.dc.ctrlerr",
    "ecat.reg.dc.activation",
    "ecat.reg.dc.starttime0",
    "ecat.reg.dc.cyctime0",
    "ecat_mailbox.length",
    "ecat_mailbox.type",
    "ecat_mailbox.counter",
    "ecat_mailbox.coe.type",
    "ecat_mailbox.coe.sdoreq",
    "ecat_mailbox.coe.sdores",
    "ecat_mailbox.coe.sdoccsid",
    "ecat_mailbox.coe.sdoccsid.expedited",
    "ecat_mailbox.coe.sdoccsid.sizeind",
    "ecat_mailbox.coe.sdoccsds",
    "ecat_mailbox.coe.sdoccsds.lastseg",
    "ecat_mailbox.coe.sdoccsds.toggle",
    "ecat_mailbox.coe.sdoccsiu",
    "ecat_mailbox.coe.sdoccsus",
    "ecat_mailbox.coe.sdoccsus_toggle",
    "ecat_mailbox.coe.sdoidx",
    "ecat_mailbox.coe.sdosub",
    "ecat_mailbox.coe.sdodata",
    "ecat_mailbox.coe.sdolength",
    "ecat_mailbox.coe.sdoscsiu",
    "ecat_mailbox.coe.sdoscsds",
    "ecat_mailbox.coe.sdoscsds_toggle",
    "ecat_mailbox.coe.sdoscsus",
    "ecat_mailbox.coe.sdoscsus_lastseg",
    "ecat_mailbox.coe.sdoscsus_bytes",
    "ecat_mailbox.coe.sdoscsus_toggle",
    "ecat_mailbox.coe.dsoldata",
    "ecat_mailbox.coe.abortcode",
};

// tshark's decoding of a capture: one row of kFields per frame.
class Decoded {
 public:
  Decoded(const std::string& pcap, const std::filesystem::path& errors) {
    std::string command = "tshark -r '" + pcap + "' -T fields -E separator=/t";
    for (const char* field : kFields) {
      command += std::string(" -e ") + field;
    }
    command += " 2>'" + errors.string() + "'";
    const test_support::CommandResult result = test_support::run_command(command);
    exit_status_ = result.exit_status;
    std::istringstream lines(result.output);
    std::string line;
    while (std::getline(lines, line)) {
      std::vector<std::string> row;
      std::size_t start = 0;
      while (true) {
        const std::size_t tab = line.find('\t', start);
        row.push_back(line.substr(start, tab == std::string::npos ? tab : tab - start));
        if (tab == std::string::npos) {
          break;
        }
        start = tab + 1;
      }
      row.resize(kFields.size());
      rows_.push_back(row);
    }
  }

  int exit_status() const noexcept { return exit_status_; }
  std::size_t frames() const noexcept { return rows_.size(); }

  // The field of frame `number` (1-based) as tshark printed it.
  std::string operator()(int number, const std::string& field) const {
    const auto column = std::find(kFields.begin(), kFields.end(), field);
    if (column == kFields.end()) {
      ADD_FAILURE() << "field " << field << " is not asked of tshark";
      return {};
    }
    if (number < 1 || static_cast<std::size_t>(number) > rows_.size()) {
      ADD_FAILURE() << "no frame " << number;
      return {};
    }
    return rows_[static_cast<std::size_t>(number) - 1]
                [static_cast<std::size_t>(std::distance(kFields.begin(), column))];
  }

 private:
  int exit_status_ = -1;
  std::vector<std::vector<std::string>> rows_;
};

// A request frame `n` and its reply `n + 1`: the same datagram, sent with
// WKC 0 from the master's address and returned with `wkc` and the processed
// bit.
void expect_exchange(const Decoded& d, int n, const char* cmd, const char* adp, const char* ado,
                     const char* length, const char* wkc) {
  SCOPED_TRACE("frame " + std::to_string(n) + " (" + cmd + ")");
  for (const int frame : {n, n + 1}) {
    EXPECT_EQ(d(frame, "ecat.cmd"), cmd);
    EXPECT_EQ(d(frame, "ecat.adp"), adp);
    EXPECT_EQ(d(frame, "ecat.ado"), ado);
    EXPECT_EQ(d(frame, "ecat.subframe.length"), length);
    EXPECT_EQ(d(frame, "ecatf.type"), "0x0001");
  }
  EXPECT_EQ(d(n, "ecat.idx"), d(n + 1, "ecat.idx"));
  EXPECT_EQ(d(n, "eth.src"), "04:00:00:00:00:01");
  EXPECT_EQ(d(n + 1, "eth.src"), "06:00:00:00:00:01");
  EXPECT_EQ(d(n, "ecat.cnt"), "0");
  EXPECT_EQ(d(n + 1, "ecat.cnt"), wkc);
}

void expect_logical_exchange(const Decoded& d, int n, const char* cmd, const char* length,
                             const char* wkc) {
  SCOPED_TRACE("frame " + std::to_string(n) + " (" + cmd + ")");
  for (const int frame : {n, n + 1}) {
    EXPECT_EQ(d(frame, "ecat.cmd"), cmd);
    EXPECT_EQ(d(frame, "ecat.lad"), "0x00010000");
    EXPECT_EQ(d(frame, "ecat.adp"), "") << "a logical address is not split into ADP/ADO";
    EXPECT_EQ(d(frame, "ecat.subframe.length"), length);
  }
  EXPECT_EQ(d(n + 1, "ecat.cnt"), wkc);
}

struct Expected {
  int frame = 0;
  const char* field = "";
  const char* value = "";
};

// A mailbox message: its header as tshark decodes it (mailbox length,
// counter, CoE service) and CoE fields named without "ecat_mailbox.coe.".
struct MailboxExpected {
  struct Header {
    const char* length = "";
    const char* counter = "";
    const char* coe_service = "";
  };
  int frame = 0;
  Header header;
  std::vector<std::pair<const char*, const char*>> coe_fields;
};

class TsharkOracle : public testing::Test {
 protected:
  void SetUp() override {
    if (!test_support::on_path("tshark")) {
      FAIL() << "tshark not found: run scripts/install-deps.sh";
    }
  }
  testing_support::ScratchDirectory dir_{"tshark_oracle"};
};

TEST_F(TsharkOracle, DecodesEveryDatagramTypeAndMailboxMessageAsTheCodecMeantThem) {
  GoldenCapture capture;
  const GoldenFrames f = build_golden(capture);
  const std::string pcap = (dir_.path() / "golden.pcap").string();
  capture.write(pcap);
  const Decoded d(pcap, dir_.path() / "tshark.err");
  ASSERT_EQ(d.exit_status(), 0) << "tshark failed";
  ASSERT_EQ(d.frames(), 2U * static_cast<std::size_t>(f.emergency / 2 + 1));
  for (int frame = 1; frame <= static_cast<int>(d.frames()); ++frame) {
    EXPECT_EQ(d(frame, "_ws.malformed"), "") << "frame " << frame;
    EXPECT_EQ(d(frame, "_ws.expert.severity"), "") << "frame " << frame;
  }

  // Datagrams: command, addresses, length, working counter.
  expect_exchange(d, f.al_control_broadcast, "0x08", "0x0000", "0x0120", "2", "2");
  expect_exchange(d, f.al_status_broadcast, "0x07", "0x0000", "0x0130", "2", "2");
  expect_exchange(d, f.station_address_write, "0x02", "0x0000", "0x0010", "2", "1");
  expect_exchange(d, f.station_address_read, "0x01", "0xffff", "0x0010", "2", "1");
  expect_exchange(d, f.mailbox_sms, "0x05", "0x1001", "0x0800", "16", "1");
  expect_exchange(d, f.fmmu, "0x05", "0x1001", "0x0600", "16", "1");
  expect_exchange(d, f.eeprom_command, "0x05", "0x1001", "0x0502", "6", "1");
  expect_exchange(d, f.eeprom_status, "0x04", "0x1001", "0x0502", "2", "1");
  expect_exchange(d, f.eeprom_data, "0x04", "0x1001", "0x0508", "8", "1");
  expect_exchange(d, f.al_control, "0x05", "0x1002", "0x0120", "2", "1");
  expect_exchange(d, f.al_status, "0x04", "0x1002", "0x0130", "6", "1");
  expect_exchange(d, f.dc_latch, "0x08", "0x0000", "0x0900", "4", "2");
  expect_exchange(d, f.dc_receive_times, "0x04", "0x1002", "0x0900", "16", "1");
  expect_exchange(d, f.dc_offset, "0x05", "0x1002", "0x0920", "8", "1");
  expect_exchange(d, f.dc_activation, "0x05", "0x1001", "0x0981", "1", "1");
  expect_exchange(d, f.dc_start_time, "0x05", "0x1001", "0x0990", "8", "1");
  expect_exchange(d, f.dc_cycle, "0x05", "0x1001", "0x09a0", "4", "1");
  expect_exchange(d, f.armw, "0x0d", "0x0000", "0x0910", "8", "2");
  expect_exchange(d, f.frmw, "0x0e", "0x1001", "0x0910", "8", "2");
  expect_logical_exchange(d, f.lrd, "0x0a", "10", "2");
  expect_logical_exchange(d, f.lwr, "0x0b", "6", "2");
  expect_logical_exchange(d, f.lrw, "0x0c", "32", "6");

  // The cyclic frame, datagram by datagram: 4 x 12 header and WKC bytes
  // and 46 data bytes = 94 (0x5e).
  for (const int frame : {f.cyclic, f.cyclic + 1}) {
    EXPECT_EQ(d(frame, "ecatf.length"), "0x005e");
    EXPECT_EQ(d(frame, "ecat.sub1.cmd"), "0x0c");
    EXPECT_EQ(d(frame, "ecat.sub1.lad"), "0x00010000");
    EXPECT_EQ(d(frame, "ecat.sub2.cmd"), "0x0e");
    EXPECT_EQ(d(frame, "ecat.sub2.adp"), "0x1001");
    EXPECT_EQ(d(frame, "ecat.sub2.ado"), "0x0910");
    EXPECT_EQ(d(frame, "ecat.sub3.cmd"), "0x07");
    EXPECT_EQ(d(frame, "ecat.sub3.ado"), "0x0130");
    EXPECT_EQ(d(frame, "ecat.sub4.cmd"), "0x04");
    EXPECT_EQ(d(frame, "ecat.sub4.adp"), "0x1002");
    EXPECT_EQ(d(frame, "ecat.sub4.ado"), "0x092c");
    EXPECT_EQ(d(frame, "ecat.subframe.length"), "32,8,2,4");
  }

  // Mailbox datagrams: SM0 written whole, SM1 read whole.
  expect_exchange(d, f.download_expedited, "0x05", "0x1001", "0x1000", "128", "1");
  expect_exchange(d, f.download_expedited_response, "0x04", "0x1001", "0x1080", "128", "1");

  // Register contents and mailbox messages: frame, field, value.
  const std::vector<Expected> expected = {
      // Register contents.
      {f.al_control_broadcast, "ecat.reg.alctrl", "0x0011"},
      {f.al_status_broadcast + 1, "ecat.reg.alstatus", "0x0001"},
      {f.station_address_write, "ecat.reg.physaddr", "0x1001"},
      {f.station_address_read + 1, "ecat.reg.physaddr", "0x1002"},
      {f.mailbox_sms, "ecat.syncman.start", "0x1000,0x1080"},
      {f.mailbox_sms, "ecat.syncman.len", "0x0080,0x0080"},
      {f.mailbox_sms, "ecat.syncman.ctrlstatus", "0x0026,0x0022"},
      {f.mailbox_sms, "ecat.syncman.smenable", "0x0001,0x0001"},
      {f.fmmu, "ecat.fmmu.lstart", "0x00010000"},
      {f.fmmu, "ecat.fmmu.llen", "0x0006"},
      {f.fmmu, "ecat.fmmu.pstart", "0x1100"},
      {f.fmmu, "ecat.fmmu.type", "0x02"},
      {f.fmmu, "ecat.fmmu.activate", "0x01"},
      {f.eeprom_command, "ecat.reg.ctrlstat", "0x0100"},
      {f.eeprom_command, "ecat.reg.addrl", "0x0008"},
      {f.eeprom_status + 1, "ecat.reg.ctrlstat", "0x0140"},
      {f.eeprom_data + 1, "ecat.reg.data0", "0x0001"},
      {f.eeprom_data + 1, "ecat.reg.data1", "0xe000"},
      {f.al_control, "ecat.reg.alctrl", "0x0004"},
      {f.al_status + 1, "ecat.reg.alstatus", "0x0012"},
      {f.al_status + 1, "ecat.reg.alstatuscode", "0x001d"},
      {f.dc_receive_times + 1, "ecat.reg.dc.recv0", "0x11223344"},
      {f.dc_receive_times + 1, "ecat.reg.dc.recv1", "0x11223544"},
      {f.dc_offset, "ecat.reg.dc.systimeoffs", "0x0000012345678900"},
      {f.dc_activation, "ecat.reg.dc.activation", "0x03"},
      {f.dc_start_time, "ecat.reg.dc.starttime0", "0x000002540be40000"},
      {f.dc_cycle, "ecat.reg.dc.cyctime0", "0x0003d090"},  // 250 000 ns
      {f.armw + 1, "ecat.reg.dc.systime", "0x000002540be3ff00"},
      {f.frmw + 1, "ecat.reg.dc.systime", "0x000002540be3ff00"},
      // The cyclic frame's working counters and register contents.
      {f.cyclic, "ecat.cnt", "0,0,0,0"},
      {f.cyclic + 1, "ecat.sub1.cnt", "6"},
      {f.cyclic + 1, "ecat.sub2.cnt", "2"},
      {f.cyclic + 1, "ecat.sub3.cnt", "2"},
      {f.cyclic + 1, "ecat.sub4.cnt", "1"},
      {f.cyclic + 1, "ecat.reg.alstatus", "0x0008"},
      {f.cyclic + 1, "ecat.reg.dc.ctrlerr", "0x80000010"},
  };
  for (const Expected& e : expected) {
    EXPECT_EQ(d(e.frame, e.field), e.value) << "frame " << e.frame << " " << e.field;
  }

  // Mailbox: every SDO message in SM0 (written) or SM1 (read back).
  const std::vector<MailboxExpected> mailboxes = {
      {f.download_expedited,
       {"10", "1", "2"},
       {{"sdoreq", "1"},
        {"sdoccsid", "0x2b"},
        {"sdoccsid.expedited", "1"},
        {"sdoccsid.sizeind", "1"},
        {"sdoidx", "0x7000"},
        {"sdosub", "0x01"},
        {"sdodata", "0x1234"}}},
      {f.download_expedited_response + 1,
       {"10", "1", "3"},
       {{"sdores", "3"}, {"sdoidx", "0x7000"}, {"sdosub", "0x01"}}},
      // Complete size 300 (0x12c), 112 bytes in the initiate: length 10 + 112.
      {f.download_normal,
       {"122", "2", "2"},
       {{"sdoreq", "1"},
        {"sdoccsid", "0x21"},
        {"sdoccsid.expedited", "0"},
        {"sdoidx", "0x2000"},
        {"sdolength", "0x0000012c"}}},
      {f.download_response + 1, {"10", "2", "3"}, {{"sdores", "3"}, {"sdoidx", "0x2000"}}},
      // A full segment of 119 bytes: length 3 + 119.
      {f.download_segment,
       {"122", "3", "2"},
       {{"sdoreq", "0"},
        {"sdoccsds", "0x00"},
        {"sdoccsds.lastseg", "0"},
        {"sdoccsds.toggle", "0"}}},
      {f.download_segment_response + 1,
       {"10", "3", "3"},
       {{"sdores", "1"}, {"sdoscsds", "0x20"}, {"sdoscsds_toggle", "0"}}},
      // The last 69 bytes, toggled: length 3 + 69.
      {f.download_last_segment,
       {"72", "4", "2"},
       {{"sdoccsds", "0x11"}, {"sdoccsds.lastseg", "1"}, {"sdoccsds.toggle", "1"}}},
      {f.download_last_segment_response + 1,
       {"10", "4", "3"},
       {{"sdoscsds", "0x30"}, {"sdoscsds_toggle", "1"}}},
      {f.upload_expedited,
       {"10", "5", "2"},
       {{"sdoreq", "2"}, {"sdoccsiu", "0x40"}, {"sdoidx", "0x1018"}, {"sdosub", "0x01"}}},
      {f.upload_expedited_response + 1,
       {"10", "5", "3"},
       {{"sdores", "2"}, {"sdoscsiu", "0x43"}, {"sdodata", "0xe0000001"}}},
      {f.upload_normal, {"10", "6", "2"}, {{"sdoreq", "2"}, {"sdoidx", "0x1008"}}},
      // Complete size 117 (0x75), 112 bytes in the response.
      {f.upload_normal_response + 1,
       {"122", "6", "3"},
       {{"sdoscsiu", "0x41"}, {"sdoidx", "0x1008"}, {"sdolength", "0x00000075"}}},
      {f.upload_segment,
       {"10", "7", "2"},
       {{"sdoreq", "3"}, {"sdoccsus", "0x60"}, {"sdoccsus_toggle", "0"}}},
      // The last 5 bytes: 2 of the 7 unused, padded with zeros.
      {f.upload_segment_response + 1,
       {"10", "7", "3"},
       {{"sdores", "0"},
        {"sdoscsus", "0x05"},
        {"sdoscsus_lastseg", "1"},
        {"sdoscsus_bytes", "2"},
        {"sdoscsus_toggle", "0"},
        {"dsoldata", "b1b2b3b4b50000"}}},
      // The slave's abort, as an SDO request (service 2).
      {f.abort + 1, {"10", "1", "2"}, {{"sdoreq", "4"}, {"abortcode", "0x06010002"}}},
      // tshark 4.0 decodes an emergency's CoE service only, not its body.
      {f.emergency + 1, {"10", "2", "1"}, {}},
  };
  for (const MailboxExpected& e : mailboxes) {
    SCOPED_TRACE("mailbox in frame " + std::to_string(e.frame));
    EXPECT_EQ(d(e.frame, "ecat_mailbox.length"), e.header.length);
    EXPECT_EQ(d(e.frame, "ecat_mailbox.type"), "3");  // CoE
    EXPECT_EQ(d(e.frame, "ecat_mailbox.counter"), e.header.counter);
    EXPECT_EQ(d(e.frame, "ecat_mailbox.coe.type"), e.header.coe_service);
    for (const auto& [field, value] : e.coe_fields) {
      EXPECT_EQ(d(e.frame, std::string("ecat_mailbox.coe.") + field), value) << field;
    }
  }
}

TEST_F(TsharkOracle, FlagsAFrameCutShortAsMalformedSoTheCleanCheckAboveCanFail) {
  std::array<std::uint8_t, kMaxFrameBytes> buffer{};
  FrameBuilder builder(buffer);
  builder.append_logical(Command::lrw, 1, kLogicalStart, 32);
  const auto frame = builder.finish();
  const std::string pcap = (dir_.path() / "cut.pcap").string();
  {
    PcapWriter writer(pcap);
    writer.write(frame.first(30), 0);  // the datagram runs past the frame
    writer.write(frame, 0);
    writer.close();
  }
  const Decoded d(pcap, dir_.path() / "tshark.err");
  ASSERT_EQ(d.frames(), 2U);
  EXPECT_NE(d(1, "_ws.malformed"), "");
  EXPECT_EQ(d(2, "_ws.malformed"), "");
  EXPECT_EQ(d(2, "ecat.cmd"), "0x0c");
}

}  // namespace gearshift::ethercat::tshark_oracle_test
