#include "gearshift/io/csv_logger.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/random.hpp"

namespace gearshift::io {
namespace {

namespace fs = std::filesystem;
using control::TelemetryRing;
using control::TelemetrySample;

// The column list as documented for the log format (names carry units; Vec2 x
// is selection, y is engagement; array index 0 is joint 1).
constexpr const char* kDocumentedColumns[] = {
    "tick",
    "time_s",
    "raw_counts_1",
    "raw_counts_2",
    "joint_angle_1_rad",
    "joint_angle_2_rad",
    "joint_velocity_1_rad_s",
    "joint_velocity_2_rad_s",
    "selection_m",
    "engagement_m",
    "selection_velocity_m_s",
    "engagement_velocity_m_s",
    "rendered_force_selection_n",
    "rendered_force_engagement_n",
    "commanded_force_selection_n",
    "commanded_force_engagement_n",
    "joint_torque_1_nm",
    "joint_torque_2_nm",
    "sensor_force_selection_n",
    "sensor_force_engagement_n",
    "ramp_scale",
    "fault",
    "flags",
};
constexpr std::size_t kColumnCount = std::size(kDocumentedColumns);

// Values that shortest-representation printing is most likely to get wrong.
const double kAwkwardDoubles[] = {
    0.1,
    1e-300,
    -0.0,
    0.0,
    123456.789e10,
    1.0 / 3.0,
    -2.5,
    0.30000000000000004,
    9007199254740993.0,  // 2^53 + 1, not representable: rounds to 2^53
    1e21,
    1e22,
    1e-7,
    std::numeric_limits<double>::max(),
    std::numeric_limits<double>::lowest(),
    std::numeric_limits<double>::min(),
    std::numeric_limits<double>::denorm_min(),
    -std::numeric_limits<double>::denorm_min(),
    2.2250738585072009e-308,  // largest subnormal
    std::ldexp(1.0, 63),
};

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string::size_type begin = 0;
  while (true) {
    const std::string::size_type end = text.find(separator, begin);
    if (end == std::string::npos) {
      parts.push_back(text.substr(begin));
      return parts;
    }
    parts.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream contents;
  contents << in.rdbuf();
  return contents.str();
}

// Lines of a file that must end in a newline; the empty string after the last
// newline is dropped.
std::vector<std::string> read_lines(const fs::path& path) {
  const std::string text = read_file(path);
  EXPECT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n') << "file must end with a complete line";
  std::vector<std::string> lines = split(text, '\n');
  if (!lines.empty() && lines.back().empty()) {
    lines.pop_back();
  }
  return lines;
}

// A finite double with random bits: exercises every exponent and mantissa.
double random_finite_double(Random& random) {
  while (true) {
    const double value = std::bit_cast<double>(random.next_u64());
    if (std::isfinite(value)) {
      return value;
    }
  }
}

// Deterministic sample `index`: a mix of awkward and random-bit doubles.
TelemetrySample make_sample(std::uint64_t index) {
  Random random(index * 7919U + 1U);
  std::size_t field = 0;
  const auto next_double = [&]() {
    ++field;
    if ((index + field) % 3 == 0) {
      return kAwkwardDoubles[(index * 5U + field) % std::size(kAwkwardDoubles)];
    }
    return random_finite_double(random);
  };
  TelemetrySample sample;
  sample.tick = index;
  sample.time_s = static_cast<double>(index) * 0.001;
  sample.raw_counts = {static_cast<std::int32_t>(random.next_u64()),
                       index % 2 == 0 ? std::numeric_limits<std::int32_t>::min()
                                      : std::numeric_limits<std::int32_t>::max()};
  for (double& value : sample.joint_angle_rad) {
    value = next_double();
  }
  for (double& value : sample.joint_velocity_rad_s) {
    value = next_double();
  }
  for (Vec2* v : {&sample.knob_position_m, &sample.knob_velocity_m_s, &sample.rendered_force_n,
                  &sample.commanded_force_n, &sample.sensor_force_n}) {
    v->x = next_double();
    v->y = next_double();
  }
  for (double& value : sample.joint_torque_nm) {
    value = next_double();
  }
  sample.ramp_scale = next_double();
  sample.fault = static_cast<std::uint8_t>(index % 7U);
  sample.flags = static_cast<std::uint8_t>(index % 256U);
  return sample;
}

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

// Parses with the C library (an implementation independent of std::to_chars)
// and requires every character of the field to be consumed.
testing::AssertionResult parse_double(const std::string& field, double& out) {
  char* end = nullptr;
  out = std::strtod(field.c_str(), &end);
  if (field.empty() || end != field.c_str() + field.size()) {
    return testing::AssertionFailure() << "not a number: '" << field << "'";
  }
  return testing::AssertionSuccess();
}

testing::AssertionResult parse_integer(const std::string& field, long long& out) {
  char* end = nullptr;
  errno = 0;
  out = std::strtoll(field.c_str(), &end, 10);
  if (field.empty() || end != field.c_str() + field.size() || errno != 0) {
    return testing::AssertionFailure() << "not an integer: '" << field << "'";
  }
  return testing::AssertionSuccess();
}

testing::AssertionResult parse_unsigned(const std::string& field, unsigned long long& out) {
  char* end = nullptr;
  errno = 0;
  out = std::strtoull(field.c_str(), &end, 10);
  if (field.empty() || field.front() == '-' || end != field.c_str() + field.size() || errno != 0) {
    return testing::AssertionFailure() << "not an unsigned integer: '" << field << "'";
  }
  return testing::AssertionSuccess();
}

// Checks one CSV row against the sample that was pushed, field by field in
// the documented column order, bit for bit (so -0.0 differs from 0.0).
testing::AssertionResult row_matches(const std::string& line, const TelemetrySample& expected) {
  const std::vector<std::string> fields = split(line, ',');
  if (fields.size() != kColumnCount) {
    return testing::AssertionFailure()
           << fields.size() << " fields, header has " << kColumnCount << ": " << line;
  }
  std::size_t column = 0;
  const auto check_double = [&](double want) {
    double got = 0.0;
    const std::size_t index = column++;
    if (auto parsed = parse_double(fields[index], got); !parsed) {
      return parsed << " in column " << kDocumentedColumns[index];
    }
    if (!same_bits(got, want)) {
      return testing::AssertionFailure()
             << kDocumentedColumns[index] << ": read back " << fields[index] << " but pushed "
             << std::hexfloat << want << " (" << std::defaultfloat << want << ")";
    }
    return testing::AssertionSuccess();
  };
  const auto check_unsigned = [&](unsigned long long want) {
    unsigned long long got = 0;
    const std::size_t index = column++;
    if (auto parsed = parse_unsigned(fields[index], got); !parsed) {
      return parsed << " in column " << kDocumentedColumns[index];
    }
    if (got != want) {
      return testing::AssertionFailure()
             << kDocumentedColumns[index] << ": read back " << got << " but pushed " << want;
    }
    return testing::AssertionSuccess();
  };
  const auto check_signed = [&](long long want) {
    long long got = 0;
    const std::size_t index = column++;
    if (auto parsed = parse_integer(fields[index], got); !parsed) {
      return parsed << " in column " << kDocumentedColumns[index];
    }
    if (got != want) {
      return testing::AssertionFailure()
             << kDocumentedColumns[index] << ": read back " << got << " but pushed " << want;
    }
    return testing::AssertionSuccess();
  };

  std::vector<testing::AssertionResult> results;
  results.push_back(check_unsigned(expected.tick));
  results.push_back(check_double(expected.time_s));
  results.push_back(check_signed(expected.raw_counts[0]));
  results.push_back(check_signed(expected.raw_counts[1]));
  results.push_back(check_double(expected.joint_angle_rad[0]));
  results.push_back(check_double(expected.joint_angle_rad[1]));
  results.push_back(check_double(expected.joint_velocity_rad_s[0]));
  results.push_back(check_double(expected.joint_velocity_rad_s[1]));
  results.push_back(check_double(expected.knob_position_m.x));
  results.push_back(check_double(expected.knob_position_m.y));
  results.push_back(check_double(expected.knob_velocity_m_s.x));
  results.push_back(check_double(expected.knob_velocity_m_s.y));
  results.push_back(check_double(expected.rendered_force_n.x));
  results.push_back(check_double(expected.rendered_force_n.y));
  results.push_back(check_double(expected.commanded_force_n.x));
  results.push_back(check_double(expected.commanded_force_n.y));
  results.push_back(check_double(expected.joint_torque_nm[0]));
  results.push_back(check_double(expected.joint_torque_nm[1]));
  results.push_back(check_double(expected.sensor_force_n.x));
  results.push_back(check_double(expected.sensor_force_n.y));
  results.push_back(check_double(expected.ramp_scale));
  results.push_back(check_unsigned(expected.fault));
  results.push_back(check_unsigned(expected.flags));
  for (const auto& result : results) {
    if (!result) {
      return result;
    }
  }
  return testing::AssertionSuccess();
}

// Pushes samples 0..count-1 from a separate thread, the way the control tick
// does, retrying when the ring is full (the real tick would count a drop).
// `pause_every` > 0 sleeps now and then, to vary the interleaving with the
// logger between runs.
void produce(TelemetryRing& ring, std::uint64_t count, std::uint64_t pause_every = 0) {
  std::thread producer([&ring, count, pause_every] {
    for (std::uint64_t i = 0; i < count; ++i) {
      const TelemetrySample sample = make_sample(i);
      while (!ring.try_push(sample)) {
        std::this_thread::yield();
      }
      if (pause_every > 0 && i % pause_every == 0) {
        std::this_thread::sleep_for(std::chrono::microseconds(300));
      }
    }
  });
  producer.join();
}

testing::AssertionResult wait_until_written(const CsvTelemetryLogger& logger, std::uint64_t count) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (logger.samples_written() < count) {
    if (std::chrono::steady_clock::now() > deadline) {
      return testing::AssertionFailure()
             << "logger wrote only " << logger.samples_written() << " of " << count;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return testing::AssertionSuccess();
}

class CsvTelemetryLoggerTest : public testing::Test {
 protected:
  void SetUp() override {
    directory_ =
        fs::temp_directory_path() / ("gearshift_csv_logger_" + std::to_string(::getpid()) + "_" +
                                     testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(directory_);
    fs::create_directories(directory_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(directory_, ignored);
  }

  std::string log_path(const std::string& name) const { return (directory_ / name).string(); }

  fs::path directory_;
  // 8192 samples of ~200 bytes: too big for the stack, as in the application.
  std::unique_ptr<TelemetryRing> ring_ = std::make_unique<TelemetryRing>();
};

TEST(CsvTelemetryLoggerFormat, HeaderListsTheDocumentedColumnsInOrder) {
  std::string expected;
  for (std::size_t i = 0; i < kColumnCount; ++i) {
    expected += (i == 0 ? "" : ",");
    expected += kDocumentedColumns[i];
  }
  EXPECT_EQ(CsvTelemetryLogger::header(), expected);
}

TEST(CsvTelemetryLoggerFormat, RowHasOneFieldPerHeaderColumnAndNoNewline) {
  std::string row;
  CsvTelemetryLogger::format_row(make_sample(3), row);
  EXPECT_EQ(row.find('\n'), std::string::npos);
  EXPECT_EQ(split(row, ',').size(), split(CsvTelemetryLogger::header(), ',').size());
}

TEST(CsvTelemetryLoggerFormat, RowReadsBackBitForBit) {
  std::string row;
  for (std::uint64_t i = 0; i < 500; ++i) {
    const TelemetrySample sample = make_sample(i);
    CsvTelemetryLogger::format_row(sample, row);
    ASSERT_TRUE(row_matches(row, sample)) << "sample " << i;
  }
}

TEST(CsvTelemetryLoggerFormat, RowReplacesPreviousContentsOfTheBuffer) {
  std::string row = "stale text";
  const TelemetrySample sample = make_sample(1);
  CsvTelemetryLogger::format_row(sample, row);
  EXPECT_TRUE(row_matches(row, sample));
}

TEST(CsvTelemetryLoggerFormat, FaultAndFlagsArePrintedAsNumbersUpTo255) {
  TelemetrySample sample;
  sample.fault = 255;
  sample.flags = control::kFlagSensorValid | control::kFlagCurrentLimited;
  std::string row;
  CsvTelemetryLogger::format_row(sample, row);
  const std::vector<std::string> fields = split(row, ',');
  ASSERT_EQ(fields.size(), kColumnCount);
  EXPECT_EQ(fields[kColumnCount - 2], "255");
  EXPECT_EQ(fields[kColumnCount - 1], "9");
}

TEST(CsvTelemetryLoggerFormat, NonFiniteValuesReadBackAsTheSameClass) {
  TelemetrySample sample;
  sample.time_s = std::numeric_limits<double>::infinity();
  sample.joint_angle_rad[0] = -std::numeric_limits<double>::infinity();
  sample.joint_angle_rad[1] = std::numeric_limits<double>::quiet_NaN();
  std::string row;
  CsvTelemetryLogger::format_row(sample, row);
  const std::vector<std::string> fields = split(row, ',');
  ASSERT_EQ(fields.size(), kColumnCount);
  double value = 0.0;
  ASSERT_TRUE(parse_double(fields[1], value));
  EXPECT_EQ(value, std::numeric_limits<double>::infinity());
  ASSERT_TRUE(parse_double(fields[4], value));
  EXPECT_EQ(value, -std::numeric_limits<double>::infinity());
  ASSERT_TRUE(parse_double(fields[5], value));
  EXPECT_TRUE(std::isnan(value));
}

TEST_F(CsvTelemetryLoggerTest, LogsEverySampleInOrderAndReadsBackExactly) {
  constexpr std::uint64_t kSamples = 20000;  // more than twice the ring's capacity
  const std::string path = log_path("run.csv");
  {
    CsvTelemetryLogger logger(path, *ring_);
    produce(*ring_, kSamples);
    ASSERT_TRUE(logger.stop());
    EXPECT_EQ(logger.samples_written(), kSamples);
  }
  ASSERT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".partial"));

  const std::vector<std::string> lines = read_lines(path);
  ASSERT_EQ(lines.size(), kSamples + 1);
  EXPECT_EQ(lines[0], CsvTelemetryLogger::header());
  for (std::uint64_t i = 0; i < kSamples; ++i) {
    ASSERT_TRUE(row_matches(lines[i + 1], make_sample(i))) << "row " << i;
  }
}

TEST_F(CsvTelemetryLoggerTest, ProvenanceLinesComeBeforeTheHeaderOneLineEach) {
  const std::string path = log_path("run.csv");
  {
    CsvTelemetryLogger logger(path, *ring_,
                              {{"device", "thesis-dc"},
                               {"gearbox", "c635"},
                               {"command", "gearshift simulate\n--seed 2\r"}});
    produce(*ring_, 3);
    ASSERT_TRUE(logger.stop());
  }
  const std::vector<std::string> lines = read_lines(path);
  ASSERT_EQ(lines.size(), 3U + 1U + 3U);
  EXPECT_EQ(lines[0], "# device: thesis-dc");
  EXPECT_EQ(lines[1], "# gearbox: c635");
  // A line break inside a value would end the comment and start a row.
  EXPECT_EQ(lines[2], "# command: gearshift simulate --seed 2 ");
  EXPECT_EQ(lines[3], CsvTelemetryLogger::header());
  EXPECT_TRUE(row_matches(lines[4], make_sample(0)));
}

TEST_F(CsvTelemetryLoggerTest, EqualRunsGiveByteIdenticalFilesWhateverTheTiming) {
  constexpr std::uint64_t kSamples = 12000;
  const std::string first = log_path("first.csv");
  const std::string second = log_path("second.csv");
  {
    CsvTelemetryLogger logger(first, *ring_);
    produce(*ring_, kSamples);
    ASSERT_TRUE(logger.stop());
  }
  {
    CsvTelemetryLogger logger(second, *ring_);
    produce(*ring_, kSamples, /*pause_every=*/1000);
    ASSERT_TRUE(logger.stop());
  }
  const std::string first_bytes = read_file(first);
  ASSERT_FALSE(first_bytes.empty());
  EXPECT_TRUE(first_bytes == read_file(second)) << "the two logs differ";
}

TEST_F(CsvTelemetryLoggerTest, OnlyThePartialFileExistsUntilStop) {
  constexpr std::uint64_t kSamples = 100;
  const std::string path = log_path("run.csv");
  CsvTelemetryLogger logger(path, *ring_);
  EXPECT_EQ(logger.path(), path);
  produce(*ring_, kSamples);
  ASSERT_TRUE(wait_until_written(logger, kSamples));

  EXPECT_TRUE(fs::exists(path + ".partial"));
  EXPECT_FALSE(fs::exists(path));

  ASSERT_TRUE(logger.stop());
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".partial"));
  EXPECT_EQ(read_lines(path).size(), kSamples + 1);
}

TEST_F(CsvTelemetryLoggerTest, PreviousCompleteLogIsReplacedOnlyAtStop) {
  const std::string path = log_path("run.csv");
  {
    std::ofstream old_log(path, std::ios::binary);
    old_log << "previous run\n";
  }
  CsvTelemetryLogger logger(path, *ring_);
  produce(*ring_, 10);
  ASSERT_TRUE(wait_until_written(logger, 10));
  EXPECT_EQ(read_file(path), "previous run\n");

  ASSERT_TRUE(logger.stop());
  const std::vector<std::string> lines = read_lines(path);
  ASSERT_EQ(lines.size(), 11U);
  EXPECT_EQ(lines[0], CsvTelemetryLogger::header());
}

TEST_F(CsvTelemetryLoggerTest, OnSampleSeesEverySampleInOrderOnTheLoggerThread) {
  constexpr std::uint64_t kSamples = 10000;
  std::vector<std::uint64_t> seen_ticks;
  seen_ticks.reserve(kSamples);
  std::vector<double> seen_ramp;
  seen_ramp.reserve(kSamples);
  bool called_on_test_thread = false;
  const std::thread::id test_thread = std::this_thread::get_id();

  CsvTelemetryLogger logger(log_path("run.csv"), *ring_, {}, [&](const TelemetrySample& sample) {
    seen_ticks.push_back(sample.tick);
    seen_ramp.push_back(sample.ramp_scale);
    called_on_test_thread = called_on_test_thread || std::this_thread::get_id() == test_thread;
  });
  produce(*ring_, kSamples);
  ASSERT_TRUE(logger.stop());  // joins the logger thread: its writes are visible now

  EXPECT_FALSE(called_on_test_thread);
  ASSERT_EQ(seen_ticks.size(), kSamples);
  for (std::uint64_t i = 0; i < kSamples; ++i) {
    ASSERT_EQ(seen_ticks[i], i);
    ASSERT_TRUE(same_bits(seen_ramp[i], make_sample(i).ramp_scale)) << "sample " << i;
  }
}

TEST_F(CsvTelemetryLoggerTest, DestructorStopsAndPublishesTheLog) {
  const std::string path = log_path("run.csv");
  {
    CsvTelemetryLogger logger(path, *ring_);
    produce(*ring_, 50);
  }
  EXPECT_FALSE(fs::exists(path + ".partial"));
  ASSERT_TRUE(fs::exists(path));
  EXPECT_EQ(read_lines(path).size(), 51U);
}

// A run cut short (a stop, an error) leaves no log: neither the partial
// file nor a new log, and an earlier complete log stays as it was.
TEST_F(CsvTelemetryLoggerTest, DiscardRemovesThePartialFileAndKeepsAnEarlierLog) {
  const std::string path = log_path("run.csv");
  std::ofstream(path) << "an earlier log\n";
  {
    CsvTelemetryLogger logger(path, *ring_);
    produce(*ring_, 50);
    logger.discard();
    EXPECT_FALSE(fs::exists(path + ".partial"));
  }
  EXPECT_EQ(read_file(path), "an earlier log\n");
}

TEST_F(CsvTelemetryLoggerTest, StopTwiceIsHarmless) {
  const std::string path = log_path("run.csv");
  CsvTelemetryLogger logger(path, *ring_);
  produce(*ring_, 20);
  ASSERT_TRUE(logger.stop());
  const std::string after_first_stop = read_file(path);

  EXPECT_TRUE(logger.stop());
  EXPECT_EQ(logger.samples_written(), 20U);
  EXPECT_EQ(read_file(path), after_first_stop);
  EXPECT_FALSE(fs::exists(path + ".partial"));
}

TEST_F(CsvTelemetryLoggerTest, CreatesMissingParentDirectories) {
  const std::string path = log_path("out/nested/run.csv");
  CsvTelemetryLogger logger(path, *ring_);
  produce(*ring_, 5);
  ASSERT_TRUE(logger.stop());
  EXPECT_EQ(read_lines(path).size(), 6U);
}

// Root may write anywhere, so "not writable" is made with a regular file
// where a directory is needed, or a directory where the file must go: those
// fail for every user.
TEST_F(CsvTelemetryLoggerTest, UncreatableFileThrowsOneLineInputErrorNamingThePath) {
  const fs::path blocker = directory_ / "not_a_directory";
  std::ofstream(blocker) << "x";
  const std::string partial_is_a_directory = log_path("taken.csv");
  fs::create_directories(partial_is_a_directory + ".partial");
  for (const std::string& path : {(blocker / "run.csv").string(),
                                  (blocker / "sub" / "run.csv").string(), partial_is_a_directory}) {
    SCOPED_TRACE(path);
    try {
      CsvTelemetryLogger logger(path, *ring_);
      ADD_FAILURE() << "expected InputError";
    } catch (const InputError& error) {
      const std::string message = error.what();
      EXPECT_EQ(error.where(), "--log");
      EXPECT_NE(message.find(path), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  }
}

TEST_F(CsvTelemetryLoggerTest, DirectoryOrEmptyPathThrowsInputError) {
  for (const std::string& path : {directory_.string(), std::string{}, log_path("sub/")}) {
    SCOPED_TRACE(path);
    EXPECT_THROW({ const CsvTelemetryLogger logger(path, *ring_); }, InputError);
  }
}

// A disk that fills up during the run: the process's file size limit
// (RLIMIT_FSIZE, 64 KiB here) fails every write past it with EFBIG, as a
// full disk fails them with ENOSPC. (The partial file is created new, so a
// link to /dev/full at its name would be replaced, not written through.)
TEST_F(CsvTelemetryLoggerTest, WriteFailureReturnsFalseAndPublishesNothing) {
  struct rlimit before {};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &before), 0);
  const auto previous_handler = std::signal(SIGXFSZ, SIG_IGN);  // EFBIG instead of the signal
  struct rlimit small = before;
  small.rlim_cur = 64 * 1024;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  const std::string path = log_path("run.csv");
  bool stopped = true;
  bool stopped_again = true;
  std::uint64_t written = 0;
  // Several times the limit and the stream buffer, so writes fail while the logger runs.
  constexpr std::uint64_t kSamples = 10000;
  {
    CsvTelemetryLogger logger(path, *ring_);
    produce(*ring_, kSamples);
    stopped = logger.stop();
    written = logger.samples_written();
    stopped_again = logger.stop();
  }
  ::setrlimit(RLIMIT_FSIZE, &before);
  std::signal(SIGXFSZ, previous_handler);
  EXPECT_FALSE(stopped);
  EXPECT_LT(written, kSamples) << "rows that failed to write were counted";
  EXPECT_FALSE(stopped_again) << "a second stop() must report the same failure";
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(fs::symlink_status(path + ".partial")));
}

}  // namespace
}  // namespace gearshift::io
