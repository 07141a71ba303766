#pragma once
// The daemon's log: one line per event on stderr. Under systemd (JOURNAL_STREAM set) each line
// starts with the sd-daemon priority prefix "<N>", so journald files it at the right level;
// on a terminal the level is written as a word.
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

}  // namespace ftd::firmware::log
