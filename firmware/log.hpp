#pragma once
// The daemon's log: one line per event on stderr. When stderr is not a terminal (journald, a
// pipe, a file) each line starts with the sd-daemon priority prefix "<N>" (sd-daemon(3):
// <7> debug, <6> info, <4> warning, <3> error), so journald files it at the right level;
// on a terminal the level is written as a word. Lines from libraries (libcamera's, through
// routeLibraryLogs()) go through here too, so every line has its priority and none carries
// ANSI colours.
// Thread-safety: any thread; lines are never interleaved.
#include <string>

namespace ftd::firmware::log {

enum class Level { Debug = 0, Info = 1, Warn = 2, Error = 3 };
void setLevel(const std::string &name);  // debug | info | warn | error
void write(Level level, const std::string &line);
inline void debug(const std::string &l) { write(Level::Debug, l); }
inline void info(const std::string &l) { write(Level::Info, l); }
inline void warn(const std::string &l) { write(Level::Warn, l); }
inline void error(const std::string &l) { write(Level::Error, l); }

// The line as written: "<6>ftd-puppet: LINE" (journal) or "ftd-puppet: info: LINE".
std::string format(Level level, const std::string &line, bool journal);

// libcamera's lines into this log, at their own level, as "libcamera: CATEGORY message"; also
// sets LIBCAMERA_LOG_NO_COLOR for anything libcamera writes before that. Call once, first thing.
void routeLibraryLogs();

}  // namespace ftd::firmware::log
