// Reading one input file whole, with a guard: every file gearshift reads
// (device presets, gearbox profiles and models, shift patterns, recordings,
// telemetry logs, fault dumps, the CSV given to `fit`) comes through here.
// Only a regular file is read (a symbolic link to one is fine): a FIFO would
// block the read for ever, a character device such as /dev/zero never ends,
// a directory or a socket has no contents to parse. The open does not block
// (O_NONBLOCK, so a FIFO without a writer cannot hold it), the type is taken
// from the open descriptor (fstat, so the file cannot be swapped between the
// check and the read), and the read stops one byte past the bound whatever
// the size says: a file can grow while it is read, and /proc files report 0.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include <sys/types.h>

namespace gearshift::io {

inline constexpr std::uintmax_t kMebibyte = std::uintmax_t{1} << 20;

// The bound of each kind of input, with room above what a real one holds:
// - TOML files (device presets, gearbox profiles and models): the largest
//   shipped one is 9.6 KB, an extracted profile about 14 KB; 1 MiB is room
//   for 70 times that.
inline constexpr std::uintmax_t kMaxTomlFileBytes = kMebibyte;
// - Recordings and any numeric CSV for `fit`: gearshift writes about 41 bytes
//   per sample (measured on data/recordings), so 128 MiB holds 3.2 million
//   samples, 53 minutes at 1 kHz (20 minutes at 100 bytes per sample, for
//   tools that print more digits); the largest shipped one is 1.7 MB.
inline constexpr std::uintmax_t kMaxRecordingBytes = 128 * kMebibyte;
// - Telemetry logs (`simulate --log`, read by `report`): about 353 bytes per
//   control cycle (measured on the demo's log), so 256 MiB holds 760 000
//   cycles, 12 minutes at 1 kHz; the demo's log is 1.8 MB.
inline constexpr std::uintmax_t kMaxTelemetryLogBytes = 256 * kMebibyte;
// - Fault dumps: the last 512 cycles, about 180 KB; 4 MiB is 20 times that.
inline constexpr std::uintmax_t kMaxFaultDumpBytes = 4 * kMebibyte;

// The whole file. Throws InputError(path, "cannot read file (...)") when it
// does not exist, cannot be opened, is not a regular file (the message says
// what it is: a FIFO, a character device, a directory, ...), or holds more
// than `max_bytes` bytes; `kind` names what the file should be in the size
// error ("gearbox profile").
std::string read_input_file(const std::string& path, std::uintmax_t max_bytes,
                            std::string_view kind);

// The rest of a regular file its caller has opened and checked itself (a
// descriptor), bounded as read_input_file is; errors name `origin`. The
// descriptor stays open.
std::string read_open_file(int fd, const std::string& origin, std::uintmax_t max_bytes,
                           std::string_view kind);

// What a file of this st_mode is, for messages: "a directory", "a FIFO",
// "a character device", "a block device", "a socket", "a regular file"
// (else "an unknown kind of file").
std::string_view describe_file_type(mode_t mode) noexcept;

}  // namespace gearshift::io
