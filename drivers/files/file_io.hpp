#pragma once
// Whole-file reads and atomic whole-file writes, the one place the offline tools and the firmware
// touch the file system for models, .fap files and configs (core/ reads and writes streams).
// Thread-safe: no shared state; concurrent writes to the same path leave one complete file.

#include <string>

#include "core/common/result.hpp"

namespace ftd::drivers {

// The file's bytes. NotFound when it does not exist, IoError otherwise; messages name the path.
// Files larger than maxBytes are refused (InvalidArgument) so that a wrong path to a huge file
// cannot exhaust memory.
Result<std::string> readFile(const std::string &path,
                             std::size_t maxBytes = std::size_t{1} << 30);

// Writes bytes to a temporary file beside `path`, fsyncs it and renames it over `path`, so that
// readers see the old file or the new one, never a part. On failure `path` is untouched and the
// temporary file removed.
Result<void> writeFileAtomic(const std::string &path, const std::string &bytes);

}  // namespace ftd::drivers
