#include "firmware/log.hpp"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <mutex>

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

void write(Level level, const std::string &line) {
    if (static_cast<int>(level) < gLevel) return;
    static const bool journal = std::getenv("JOURNAL_STREAM") != nullptr;
    static const char *kPrefix[] = {"<7>", "<6>", "<4>", "<3>"};
    static const char *kWord[] = {"debug", "info", "warn", "error"};
    const int i = static_cast<int>(level);
    std::lock_guard<std::mutex> lock(gMutex);
    if (journal) {
        std::fprintf(stderr, "%sftd-puppet: %s\n", kPrefix[i], line.c_str());
    } else {
        std::fprintf(stderr, "ftd-puppet: %s: %s\n", kWord[i], line.c_str());
    }
    std::fflush(stderr);
}

}  // namespace ftd::firmware::log
