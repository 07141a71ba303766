#include "drivers/camera/source_uri.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <set>

namespace ftd::drivers {

namespace {

int hexValue(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

// Decodes %XX escapes; false (with `bad` set to the escape) for a broken one.
bool percentDecode(std::string_view in, std::string &out, std::string &bad) {
    out.clear();
    for (std::size_t i = 0; i < in.size(); ++i) {
        if (in[i] != '%') {
            out += in[i];
            continue;
        }
        const int hi = i + 1 < in.size() ? hexValue(in[i + 1]) : -1;
        const int lo = i + 2 < in.size() ? hexValue(in[i + 2]) : -1;
        if (hi < 0 || lo < 0) {
            bad = std::string(in.substr(i, 3));
            return false;
        }
        out += static_cast<char>(hi * 16 + lo);
        i += 2;
    }
    return true;
}

bool parseInt(const std::string &s, long lo, long hi, long &out) {
    if (s.empty()) return false;
    char *end = nullptr;
    errno = 0;
    const long v = std::strtol(s.c_str(), &end, 10);
    if (*end != '\0' || errno != 0 || v < lo || v > hi) return false;
    out = v;
    return true;
}

bool parseNumber(const std::string &s, double &out) {
    if (s.empty()) return false;
    char *end = nullptr;
    errno = 0;
    const double v = std::strtod(s.c_str(), &end);
    if (*end != '\0' || errno != 0 || !std::isfinite(v)) return false;
    out = v;
    return true;
}

bool parseBool(const std::string &s, bool &out) {
    if (s == "1" || s == "true" || s == "yes") return out = true, true;
    if (s == "0" || s == "false" || s == "no") return out = false, true;
    return false;
}

}  // namespace

std::string_view toString(SourceKind kind) noexcept {
    switch (kind) {
        case SourceKind::Auto:
            return "auto";
        case SourceKind::V4l2:
            return "v4l2";
        case SourceKind::Libcamera:
            return "libcamera";
        case SourceKind::Replay:
            return "replay";
    }
    return "?";
}

Result<SourceUri> parseSourceUri(std::string_view text) {
    SourceUri uri;
    uri.text = std::string(text);
    auto bad = [&](const std::string &why) {
        return makeError(ErrorCode::InvalidArgument, "source: " + uri.text + ": " + why);
    };
    if (text.empty())
        return bad("empty URI (expected auto, v4l2:DEVICE, libcamera:[CAMERA] or replay:PATH)");
    const std::size_t q = text.find('?');
    const std::string_view head = text.substr(0, q);
    const std::string_view query =
        q == std::string_view::npos ? std::string_view{} : text.substr(q + 1);
    const std::size_t colon = head.find(':');
    const std::string scheme(head.substr(0, colon));
    const std::string_view rawTarget =
        colon == std::string_view::npos ? std::string_view{} : head.substr(colon + 1);
    if (scheme == "auto" && colon == std::string_view::npos) {
        uri.kind = SourceKind::Auto;
    } else if (colon == std::string_view::npos) {
        return bad("no scheme (expected auto, v4l2:DEVICE, libcamera:[CAMERA] or replay:PATH)");
    } else if (scheme == "v4l2") {
        uri.kind = SourceKind::V4l2;
    } else if (scheme == "libcamera") {
        uri.kind = SourceKind::Libcamera;
    } else if (scheme == "replay") {
        uri.kind = SourceKind::Replay;
    } else {
        return bad("unknown scheme '" + scheme + "' (expected auto, v4l2, libcamera or replay)");
    }
    std::string escape;
    if (!percentDecode(rawTarget, uri.target, escape)) return bad("bad escape '" + escape + "'");
    if (uri.kind == SourceKind::V4l2 && uri.target.empty())
        return bad("no device after 'v4l2:' (e.g. v4l2:/dev/video0)");
    if (uri.kind == SourceKind::Replay && uri.target.empty())
        return bad("no path after 'replay:' (e.g. replay:clip.mp4)");
    uri.replay.path = uri.target;

    std::set<std::string> seen;
    std::size_t start = 0;
    while (!query.empty() && start <= query.size()) {
        const std::size_t amp = query.find('&', start);
        const std::string_view param = query.substr(
            start, amp == std::string_view::npos ? std::string_view::npos : amp - start);
        start = amp == std::string_view::npos ? query.size() + 1 : amp + 1;
        if (param.empty()) return bad("empty parameter");
        const std::size_t eq = param.find('=');
        if (eq == std::string_view::npos)
            return bad("parameter '" + std::string(param) + "' has no '=VALUE'");
        const std::string key(param.substr(0, eq));
        std::string value;
        if (!percentDecode(param.substr(eq + 1), value, escape))
            return bad("bad escape '" + escape + "' in '" + key + "'");
        if (!seen.insert(key).second) return bad("'" + key + "' given twice");
        const bool replayKey =
            key == "loop" || key == "realtime" || key == "first" || key == "last" ||
            key == "max_megapixels";
        if (replayKey && uri.kind != SourceKind::Replay)
            return bad("'" + key + "' applies to replay: sources only");
        long n = 0;
        double x = 0;
        if (key == "width" || key == "height") {
            if (!parseInt(value, 1, 16384, n))
                return bad("'" + key + "' expects an integer in 1..16384, got '" + value + "'");
            (key == "width" ? uri.config.width : uri.config.height) = static_cast<int>(n);
        } else if (key == "fps") {
            if (!parseNumber(value, x)) return bad("'fps' expects a number, got '" + value + "'");
            if (x <= 0 || x > 1000)
                return bad("'fps' expects a number in (0, 1000], got '" + value + "'");
            uri.config.fps = x;
        } else if (key == "format") {
            auto f = parsePixelFormat(value);
            if (!f) return bad("'format': " + f.error().message);
            uri.config.pixelFormat = *f;
        } else if (key == "buffers") {
            if (!parseInt(value, kMinBufferCount, kMaxBufferCount, n))
                return bad("'buffers' expects an integer in " + std::to_string(kMinBufferCount) +
                           ".." + std::to_string(kMaxBufferCount) + ", got '" + value + "'");
            uri.config.bufferCount = static_cast<int>(n);
        } else if (key == "faults") {
            auto f = parseFaultSpec(value);
            if (!f) return bad(f.error().message);
            uri.faults = std::move(*f);
        } else if (key == "loop" || key == "realtime") {
            bool b = false;
            if (!parseBool(value, b))
                return bad("'" + key + "' expects 0, 1, true, false, yes or no, got '" + value +
                           "'");
            (key == "loop" ? uri.replay.loop : uri.replay.realtime) = b;
        } else if (key == "first" || key == "last") {
            if (!parseInt(value, 0, 1L << 40, n))
                return bad("'" + key + "' expects a frame index >= 0, got '" + value + "'");
            (key == "first" ? uri.replay.firstFrame : uri.replay.lastFrame) = n;
        } else if (key == "max_megapixels") {
            if (!parseInt(value, 1, 1000, n))
                return bad("'max_megapixels' expects an integer in 1..1000, got '" + value + "'");
            uri.replay.maxFramePixels = n * 1'000'000;
        } else {
            return bad(
                "unknown key '" + key +
                "' (expected width, height, fps, format, buffers, "
                "faults" +
                std::string(uri.kind == SourceKind::Replay ? ", loop, realtime, first, last, max_megapixels" : "") +
                ")");
        }
    }
    if (uri.kind == SourceKind::Replay && uri.replay.lastFrame >= 0 &&
        uri.replay.lastFrame < uri.replay.firstFrame)
        return bad("'last' (" + std::to_string(uri.replay.lastFrame) + ") is before 'first' (" +
                   std::to_string(uri.replay.firstFrame) + ")");
    return uri;
}

}  // namespace ftd::drivers
