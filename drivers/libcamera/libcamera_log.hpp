#pragma once
// libcamera's own log lines (its camera manager's start, pipeline handlers' warnings), taken from
// libcamera instead of left to it: by default it writes them on stderr itself, in its own format,
// with ANSI colours, and without the journal's priority prefix, so under journald they arrive
// as unreadable escapes at the wrong priority. routeLibcameraLog() hands every line to a sink
// (the daemon's log), with libcamera's severity and without colours or timestamp.
//
// Which lines libcamera produces is still libcamera's LIBCAMERA_LOG_LEVELS (e.g. "*:WARN").
// routeLibcameraLog replaces any LIBCAMERA_LOG_FILE destination. Call it before the first
// LibcameraContext; the sink is called from libcamera's threads, one whole line at a time, never
// two at once, and must not call back into libcamera. Routing lasts to the end of the process.
#include <functional>
#include <string>
#include <string_view>

namespace ftd::drivers {

enum class LibraryLogLevel { Debug, Info, Warn, Error };

struct LibraryLogLine {
    LibraryLogLevel level = LibraryLogLevel::Info;
    std::string text;  // "CATEGORY message", e.g. "Camera libcamera v0.0.3"
};

// One line of libcamera's stream format, "[0:00:01.123456789] [1234]  WARN Category
// file.cpp:12 message" (ANSI colour codes, if any, removed); FATAL counts as Error. A line that
// does not have that form is kept whole at Info.
LibraryLogLine parseLibcameraLogLine(std::string_view line);

void routeLibcameraLog(std::function<void(const LibraryLogLine &)> sink);

}  // namespace ftd::drivers
