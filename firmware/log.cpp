#include "firmware/log.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <mutex>

#include "drivers/libcamera/libcamera_log.hpp"

namespace ftd::firmware::log {
namespace {
std::atomic<int> gLevel{static_cast<int>(Level::Info)};
std::mutex gMutex;
}  // namespace

void setLevel(const std::string &name) {
    Level l = Level::Info;
    if (name == "debug") l = Level::Debug;
    if (name == "warn") l = Level::Warn;
    if (name == "error") l = Level::Error;
    gLevel = static_cast<int>(l);
}

std::string format(Level level, const std::string &line, bool journal) {
    static const char *kPrefix[] = {"<7>", "<6>", "<4>", "<3>"};
    static const char *kWord[] = {"debug", "info", "warn", "error"};
    const int i = static_cast<int>(level);
    return journal ? std::string(kPrefix[i]) + "ftd-puppet: " + line
                   : std::string("ftd-puppet: ") + kWord[i] + ": " + line;
}

void write(Level level, const std::string &line) {
    if (static_cast<int>(level) < gLevel) return;
    // journald (JOURNAL_STREAM) or any other non-terminal: priorities. Decided once.
    static const bool journal = std::getenv("JOURNAL_STREAM") != nullptr || ::isatty(2) != 1;
    const std::string text = format(level, line, journal) + "\n";
    std::lock_guard<std::mutex> lock(gMutex);
    std::fputs(text.c_str(), stderr);
    std::fflush(stderr);
}

void routeLibraryLogs() {
    ::setenv("LIBCAMERA_LOG_NO_COLOR", "1", 0);
    drivers::routeLibcameraLog([](const drivers::LibraryLogLine &l) {
        static constexpr Level kLevels[] = {Level::Debug, Level::Info, Level::Warn, Level::Error};
        write(kLevels[static_cast<int>(l.level)], "libcamera: " + l.text);
    });
}

}  // namespace ftd::firmware::log
