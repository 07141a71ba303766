#pragma once
// Whole-file reads and atomic whole-file writes, the one place the offline tools and the firmware
// touch the file system for models, .fap files and configs (core/ reads and writes streams).
// Thread-safe: no shared state; concurrent writes to the same path leave one complete file.

#include <chrono>
#include <string>

#include "core/common/result.hpp"

namespace ftd::drivers {

// How long a read from a pipe, a socket or a device path (a FIFO nobody writes, `<(cmd)` of a
// command that hangs) may wait for its next bytes. Regular files never wait on this: a read from
// one is the kernel's. Fixed: a program reading a model or a picture should not sit on a pipe.
constexpr std::chrono::milliseconds kInputStallLimit{5000};

// The file's bytes. NotFound when it does not exist, IoError otherwise; messages name the path.
// Files larger than maxBytes are refused (InvalidArgument) so that a wrong path to a huge file
// cannot exhaust memory. A path that is a pipe or a device is read as it comes, but the read
// fails (Timeout, naming the limit) when no bytes come for `stall`.
Result<std::string> readFile(const std::string &path,
                             std::size_t maxBytes = std::size_t{1} << 30,
                             std::chrono::milliseconds stall = kInputStallLimit);

// For readers that take a std::istream (dlib's and the model's): succeeds at once for a regular
// file or a folder (which the stream then refuses); for a pipe or a device it waits up to `stall`
// for its first bytes, so that opening the stream does not block for ever; Timeout naming the
// limit otherwise. NotFound / IoError as readFile.
Result<void> waitForInput(const std::string &path, std::chrono::milliseconds stall = kInputStallLimit);

// Writes bytes to a temporary file beside `path`, fsyncs it and renames it over `path`, so that
// readers see the old file or the new one, never a part. On failure `path` is untouched and the
// temporary file removed.
Result<void> writeFileAtomic(const std::string &path, const std::string &bytes);

}  // namespace ftd::drivers
