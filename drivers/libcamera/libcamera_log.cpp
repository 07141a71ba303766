#include "drivers/libcamera/libcamera_log.hpp"

#include <algorithm>
#include <mutex>
#include <ostream>
#include <streambuf>
#include <vector>

#include <libcamera/logging.h>

namespace ftd::drivers {
namespace {

std::string withoutEscapes(std::string_view s) {
    std::string out;
    out.reserve(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '\x1b') {  // CSI: ESC [ parameters final-byte
            if (i + 1 < s.size() && s[i + 1] == '[') {
                i += 2;
                while (i < s.size() && !(s[i] >= 0x40 && s[i] <= 0x7E)) ++i;
            }
            continue;
        }
        if (s[i] == '\r' || s[i] == '\n') continue;
        out += s[i];
    }
    return out;
}

// Collects libcamera's writes into lines. libcamera writes each message whole, with its newline,
// from whichever thread logs; the mutex keeps two threads' bytes apart anyway.
class LineBuffer : public std::streambuf {
  public:
    explicit LineBuffer(std::function<void(const LibraryLogLine &)> sink) : sink_(std::move(sink)) {}

  protected:
    int_type overflow(int_type c) override {
        if (c == traits_type::eof()) return traits_type::not_eof(c);
        const char ch = traits_type::to_char_type(c);
        xsputn(&ch, 1);
        return c;
    }
    std::streamsize xsputn(const char *s, std::streamsize n) override {
        std::lock_guard<std::mutex> lock(mutex_);
        for (std::streamsize i = 0; i < n; ++i) {
            if (s[i] == '\n') {
                if (!pending_.empty()) sink_(parseLibcameraLogLine(pending_));
                pending_.clear();
            } else {
                pending_ += s[i];
            }
        }
        return n;
    }

  private:
    std::mutex mutex_;
    std::string pending_;
    std::function<void(const LibraryLogLine &)> sink_;
};

}  // namespace

LibraryLogLine parseLibcameraLogLine(std::string_view raw) {
    const std::string line = withoutEscapes(raw);
    LibraryLogLine out{LibraryLogLevel::Info, line};
    // "[time] [thread] SEVERITY Category file:line message"
    std::size_t pos = 0;
    for (int bracket = 0; bracket < 2; ++bracket) {
        if (pos >= line.size() || line[pos] != '[') return out;
        const auto close = line.find(']', pos);
        if (close == std::string::npos) return out;
        pos = close + 1;
        while (pos < line.size() && line[pos] == ' ') ++pos;
    }
    auto word = [&]() {
        const auto end = std::min(line.find(' ', pos), line.size());
        std::string w = line.substr(pos, end - pos);
        pos = end;
        while (pos < line.size() && line[pos] == ' ') ++pos;
        return w;
    };
    const std::string severity = word();
    LibraryLogLevel level;
    if (severity == "DEBUG") level = LibraryLogLevel::Debug;
    else if (severity == "INFO") level = LibraryLogLevel::Info;
    else if (severity == "WARN") level = LibraryLogLevel::Warn;
    else if (severity == "ERROR" || severity == "FATAL") level = LibraryLogLevel::Error;
    else return out;
    const std::string category = word();
    word();  // file.cpp:123, left out: the message says what
    if (category.empty()) return out;
    out.level = level;
    out.text = category + (pos < line.size() ? " " + line.substr(pos) : std::string());
    return out;
}

namespace {
// Never destroyed: libcamera's logger may write from its threads until the process ends. Held
// here rather than only by libcamera, so LeakSanitizer sees them reachable, as they are.
LineBuffer *routedBuffer = nullptr;
std::ostream *routedStream = nullptr;
}  // namespace

void routeLibcameraLog(std::function<void(const LibraryLogLine &)> sink) {
    auto *buffer = new LineBuffer(std::move(sink));
    auto *stream = new std::ostream(buffer);
    libcamera::logSetStream(stream, false);
    // A second call replaces the route; the first one's objects stay (libcamera may hold them
    // in a thread still writing) and stay reachable through these.
    static std::vector<std::pair<LineBuffer *, std::ostream *>> earlier;
    if (routedBuffer) earlier.emplace_back(routedBuffer, routedStream);
    routedBuffer = buffer;
    routedStream = stream;
}

}  // namespace ftd::drivers
