#include "gearshift/io/csv_logger.hpp"

#include <array>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <system_error>
#include <utility>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/text.hpp"
#include "gearshift/io/partial_file.hpp"

namespace gearshift::io {
namespace {

// Large enough that a 1 kHz log (~300 bytes a row) reaches the disk a few
// times a minute, not on every row.
constexpr std::size_t kFileBufferBytes = std::size_t{1} << 20U;
// A row is at most ~510 characters (18 doubles of <= 24 characters, three
// integers, two bytes, 22 commas), so one reservation covers every row.
constexpr std::size_t kRowReserveBytes = 1024;
// How long the logger thread sleeps when the ring is empty: short against the
// 8 s of slack the ring gives at 1 kHz, long enough not to burn a core.
constexpr std::chrono::microseconds kIdleSleep{500};

constexpr const char* kHeader =
    "tick,time_s,raw_counts_1,raw_counts_2,joint_angle_1_rad,joint_angle_2_rad,"
    "joint_velocity_1_rad_s,joint_velocity_2_rad_s,selection_m,engagement_m,"
    "selection_velocity_m_s,engagement_velocity_m_s,rendered_force_selection_n,"
    "rendered_force_engagement_n,commanded_force_selection_n,commanded_force_engagement_n,"
    "joint_torque_1_nm,joint_torque_2_nm,sensor_force_selection_n,sensor_force_engagement_n,"
    "ramp_scale,fault,flags";

// Shortest round-trip text for a double ("-1.7976931348623157e+308" is the
// longest, 24 characters) or a 64-bit integer (20 digits).
using NumberBuffer = std::array<char, 32>;

template <typename Number>
void append_number(std::string& out, Number value) {
  NumberBuffer buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  // Cannot fail: the buffer holds the longest representation of every type used here.
  out.append(buffer.data(), result.ptr);
}

template <typename Number>
void append_field(std::string& out, Number value) {
  out.push_back(',');
  append_number(out, value);
}

std::string error_text(int error_number) {
  return std::error_code(error_number, std::generic_category()).message();
}

}  // namespace

CsvTelemetryLogger::CsvTelemetryLogger(
    const std::string& path, control::TelemetryRing& ring, const LogMetadata& metadata,
    std::function<void(const control::TelemetrySample&)> on_sample)
    : path_(path), partial_path_(path + ".partial"), ring_(ring), on_sample_(std::move(on_sample)) {
  const std::filesystem::path file_path(path_);
  if (path_.empty() || !file_path.has_filename()) {
    throw InputError("--log", "'" + path_ + "' is not a file path; expected e.g. out/run.csv");
  }
  std::error_code status_error;
  if (std::filesystem::is_directory(file_path, status_error)) {
    throw InputError("--log", "'" + path_ + "' is a directory; expected a file path");
  }
  // The CLI takes paths like out/demo.csv: create the missing directories
  // rather than make every user do it first.
  const std::filesystem::path parent = file_path.parent_path();
  if (!parent.empty()) {
    std::error_code directory_error;
    std::filesystem::create_directories(parent, directory_error);
    if (directory_error) {
      throw InputError("--log", "cannot create '" + partial_path_ + "': cannot create directory '" +
                                    parent.string() + "': " + directory_error.message());
    }
  }

  // Allocate before opening, so nothing below can throw with the file open.
  file_buffer_.resize(kFileBufferBytes);
  row_.reserve(kRowReserveBytes);

  errno = 0;
  file_ = create_partial_file(partial_path_);
  if (file_ == nullptr) {
    throw InputError("--log", "cannot create '" + partial_path_ + "': " + error_text(errno));
  }
  // setvbuf may only fail for bad arguments; the default buffer is still correct then.
  static_cast<void>(std::setvbuf(file_, file_buffer_.data(), _IOFBF, file_buffer_.size()));

  std::string preamble;
  for (const auto& [key, value] : metadata) {
    preamble += "# " + one_line(key) + ": " + one_line(value) + "\n";
  }
  if (std::fputs(preamble.c_str(), file_) == EOF || std::fputs(kHeader, file_) == EOF ||
      std::fputc('\n', file_) == EOF) {
    io_error_ = true;
  }

  try {
    thread_ = std::thread([this] { run(); });
  } catch (...) {
    std::fclose(file_);
    file_ = nullptr;
    std::remove(partial_path_.c_str());
    throw;
  }
}

CsvTelemetryLogger::~CsvTelemetryLogger() {
  try {
    stop();
  } catch (...) {
    // stop() does not throw in practice (join of a joinable thread from
    // another thread); a destructor must not let anything escape.
  }
}

const char* CsvTelemetryLogger::header() noexcept { return kHeader; }

void CsvTelemetryLogger::format_row(const control::TelemetrySample& sample, std::string& out) {
  out.clear();
  append_number(out, sample.tick);
  append_field(out, sample.time_s);
  for (const std::int32_t counts : sample.raw_counts) {
    append_field(out, counts);
  }
  for (const double angle : sample.joint_angle_rad) {
    append_field(out, angle);
  }
  for (const double velocity : sample.joint_velocity_rad_s) {
    append_field(out, velocity);
  }
  for (const Vec2& v : {sample.knob_position_m, sample.knob_velocity_m_s, sample.rendered_force_n,
                        sample.commanded_force_n}) {
    append_field(out, v.x);
    append_field(out, v.y);
  }
  for (const double torque : sample.joint_torque_nm) {
    append_field(out, torque);
  }
  append_field(out, sample.sensor_force_n.x);
  append_field(out, sample.sensor_force_n.y);
  append_field(out, sample.ramp_scale);
  // Widened so that to_chars prints numbers, not characters.
  append_field(out, static_cast<unsigned>(sample.fault));
  append_field(out, static_cast<unsigned>(sample.flags));
}

bool CsvTelemetryLogger::drain_once() {
  bool popped_any = false;
  control::TelemetrySample sample;
  while (ring_.try_pop(sample)) {
    popped_any = true;
    if (!io_error_) {
      format_row(sample, row_);
      row_.push_back('\n');
      if (std::fwrite(row_.data(), 1, row_.size(), file_) == row_.size()) {
        written_.fetch_add(1, std::memory_order_relaxed);
      } else {
        // Keep draining (and feeding on_sample) so the tick's drop counter
        // stays meaningful, but the log is lost: stop() reports it.
        io_error_ = true;
      }
    }
    if (on_sample_) {
      on_sample_(sample);
    }
  }
  return popped_any;
}

void CsvTelemetryLogger::run() {
  try {
    while (!stop_requested_.load(std::memory_order_acquire)) {
      if (!drain_once()) {
        std::this_thread::sleep_for(kIdleSleep);
      }
    }
    // stop() was requested after the producer's last push (same thread or
    // joined), so this final pass sees every sample that left the tick.
    drain_once();
  } catch (...) {
    // Only on_sample or an out-of-memory can throw here; a log that missed
    // rows must not be published as complete.
    io_error_ = true;
  }
}

void CsvTelemetryLogger::discard() {
  if (!stopped_) {
    discarding_ = true;
    stop();
  }
}

bool CsvTelemetryLogger::stop() {
  if (stopped_) {
    return stop_succeeded_;
  }
  stopped_ = true;
  stop_requested_.store(true, std::memory_order_release);
  if (thread_.joinable()) {
    thread_.join();
  }

  bool ok = !io_error_ && !discarding_;
  if (std::fflush(file_) != 0 || std::ferror(file_) != 0) {
    ok = false;
  }
  if (std::fclose(file_) != 0) {
    ok = false;
  }
  file_ = nullptr;
  file_buffer_ = {};  // only after fclose: the stream wrote through it

  if (ok) {
    std::error_code rename_error;
    std::filesystem::rename(partial_path_, path_, rename_error);
    ok = !rename_error;
  }
  if (!ok) {
    // A failed log must not look complete, and must not be half a file
    // either; a previous complete log at path_ is left untouched.
    std::error_code remove_error;
    std::filesystem::remove(partial_path_, remove_error);
  }
  stop_succeeded_ = ok;
  return ok;
}

}  // namespace gearshift::io
