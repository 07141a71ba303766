#include "firmware/config.hpp"

#include <sys/stat.h>

#include <cmath>
#include <algorithm>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <optional>
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "drivers/camera/source_uri.hpp"
#include "drivers/files/file_io.hpp"
#include "firmware/fap_outputs.hpp"

namespace ftd::firmware {
namespace {

using nlohmann::json;

// A value as it appears in an error message: JSON, at most 60 bytes. Strings from overrides are
// the command line's bytes, not necessarily UTF-8: dump() would throw on them, so invalid bytes
// show as U+FFFD; the cut backs off to a character boundary so the message stays valid UTF-8.
std::string shown(const json &v) {
    std::string s = v.dump(-1, ' ', false, json::error_handler_t::replace);
    if (s.size() > 60) {
        std::size_t n = 57;
        while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
        s = s.substr(0, n) + "...";
    }
    return s;
}

// Outside text as it appears in an error line (a key path, an override): at most 80 characters
// ("..." after a cut at a character boundary), control bytes as \xNN, so that a 10 MB key or one
// with a newline in it still gives one short line.
std::string echoed(std::string_view text) {
    constexpr std::size_t kMax = 80;
    std::string out;
    std::size_t shownChars = 0, i = 0;
    for (; i < text.size() && shownChars < kMax; ++i) {
        const auto c = static_cast<unsigned char>(text[i]);
        if (c < 0x20 || c == 0x7F) {
            char hex[8];
            std::snprintf(hex, sizeof hex, "\\x%02X", c);
            out += hex;
        } else {
            out += static_cast<char>(c);
        }
        if ((c & 0xC0) != 0x80) ++shownChars;
    }
    while (i < text.size() && (static_cast<unsigned char>(text[i]) & 0xC0) == 0x80) out += text[i++];
    if (i < text.size()) out += "...";
    return out;
}

Error bad(const std::string &path, const std::string &what) {
    return makeError(ErrorCode::InvalidArgument, "config: " + echoed(path) + ": " + what);
}

// One key: how to read it into the Config, with its checks. Returns an empty string when fine,
// else what was expected.
using Binder = std::function<std::string(const json &, Config &)>;


template <typename Section>
Binder intKey(Section Config::*section, int Section::*field, long lo, long hi) {
    return [=](const json &v, Config &c) -> std::string {
        std::ostringstream want;
        if (hi == std::numeric_limits<int>::max()) {
            want << "expected an integer >= " << lo;
        } else {
            want << "expected an integer in [" << lo << ", " << hi << "]";
        }
        if (!v.is_number_integer()) return want.str() + ", got " + shown(v);
        const auto x = v.get<long long>();
        if (x < lo || x > hi) return want.str() + ", got " + shown(v);
        (c.*section).*field = static_cast<int>(x);
        return {};
    };
}

template <typename Section>
Binder numberKey(Section Config::*section, double Section::*field, double lo, double hi) {
    return [=](const json &v, Config &c) -> std::string {
        std::ostringstream want;
        want << "expected a number in [" << lo << ", " << hi << "]";
        if (!v.is_number()) return want.str() + ", got " + shown(v);
        const double x = v.get<double>();
        if (!std::isfinite(x) || x < lo || x > hi) return want.str() + ", got " + shown(v);
        (c.*section).*field = x;
        return {};
    };
}

template <typename Section>
Binder boolKey(Section Config::*section, bool Section::*field) {
    return [=](const json &v, Config &c) -> std::string {
        if (!v.is_boolean()) return "expected true or false, got " + shown(v);
        (c.*section).*field = v.get<bool>();
        return {};
    };
}

template <typename Section>
Binder stringKey(Section Config::*section, std::string Section::*field,
                 std::vector<std::string> choices = {}) {
    return [=](const json &v, Config &c) -> std::string {
        std::string want = "expected a string";
        if (!choices.empty()) {
            want = "expected one of";
            for (std::size_t i = 0; i < choices.size(); ++i) {
                want += (i ? ", " : " ") + choices[i];
            }
        }
        if (!v.is_string()) return want + ", got " + shown(v);
        const auto s = v.get<std::string>();
        // A path with a NUL in it would be cut there by every system call that takes it.
        if (s.find('\0') != std::string::npos) return want + " without NUL (\\u0000), got " + shown(v);
        if (!choices.empty() && std::find(choices.begin(), choices.end(), s) == choices.end()) {
            return want + ", got " + shown(v);
        }
        (c.*section).*field = s;
        return {};
    };
}

const std::map<std::string, std::map<std::string, Binder>> &schema() {
    static const std::map<std::string, std::map<std::string, Binder>> s = {
        {"source",
         {{"uri", stringKey(&Config::source, &SourceSettings::uri)},
          {"frame_timeout_ms", intKey(&Config::source, &SourceSettings::frameTimeoutMs, 10, 60000)},
          {"retry_initial_ms", intKey(&Config::source, &SourceSettings::retryInitialMs, 10, 60000)},
          {"retry_max_ms", intKey(&Config::source, &SourceSettings::retryMaxMs, 10, 600000)}}},
        {"tracker",
         {{"landmarks", stringKey(&Config::tracker, &TrackerSettings::landmarks)},
          {"redetect_every", intKey(&Config::tracker, &TrackerSettings::redetectEvery, 1,
                                    std::numeric_limits<int>::max())},
          {"lost_after", intKey(&Config::tracker, &TrackerSettings::lostAfter, 1, 1000)},
          {"search_width", numberKey(&Config::tracker, &TrackerSettings::searchWidth, 80, 10000)},
          {"pick", stringKey(&Config::tracker, &TrackerSettings::pick, {"largest", "central"})},
          {"smoothing", boolKey(&Config::tracker, &TrackerSettings::smoothing)},
          {"fov_degrees", numberKey(&Config::tracker, &TrackerSettings::fovDegrees, 0,
                                    mpeg4::kMaxHorizontalFovDegrees)}}},
        {"avatar",
         {{"model", stringKey(&Config::avatar, &AvatarSettings::model)},
          {"target", stringKey(&Config::avatar, &AvatarSettings::target)},
          {"method", stringKey(&Config::avatar, &AvatarSettings::method, {"ftd", "geometry"})},
          {"ease_seconds", numberKey(&Config::avatar, &AvatarSettings::easeSeconds, 0, 10)},
          {"max_width", intKey(&Config::avatar, &AvatarSettings::maxWidth, 64, 4096)},
          {"max_model_mb", intKey(&Config::avatar, &AvatarSettings::maxModelMb, 1, 16384)},
          {"max_target_megapixels",
           intKey(&Config::avatar, &AvatarSettings::maxTargetMegapixels, 1, 1000)},
          {"head_roll_degrees", numberKey(&Config::avatar, &AvatarSettings::headRollDegrees, 0, 30)},
          {"head_yaw_degrees", numberKey(&Config::avatar, &AvatarSettings::headYawDegrees, 0, 30)},
          {"head_pitch_degrees", numberKey(&Config::avatar, &AvatarSettings::headPitchDegrees, 0, 30)},
          {"response", boolKey(&Config::avatar, &AvatarSettings::response)},
          {"mouth_units", stringKey(&Config::avatar, &AvatarSettings::mouthUnits, {"face", "mns"})},
          {"lid_units", stringKey(&Config::avatar, &AvatarSettings::lidUnits, {"face", "irisd"})},
          {"brow_units", stringKey(&Config::avatar, &AvatarSettings::browUnits, {"face", "ens"})},
          {"targets_dir", stringKey(&Config::avatar, &AvatarSettings::targetsDir)}}},
        {"http",
         {{"enabled", boolKey(&Config::http, &HttpSettings::enabled)},
          {"bind", stringKey(&Config::http, &HttpSettings::bind)},
          {"port", intKey(&Config::http, &HttpSettings::port, 0, 65535)},
          {"max_clients", intKey(&Config::http, &HttpSettings::maxClients, 1, 256)},
          {"max_streams", intKey(&Config::http, &HttpSettings::maxStreams, 1, 256)},
          {"control_token_file", stringKey(&Config::http, &HttpSettings::controlTokenFile)},
          {"max_request_bytes",
           intKey(&Config::http, &HttpSettings::maxRequestBytes, 256, 1 << 20)},
          {"request_timeout_ms",
           intKey(&Config::http, &HttpSettings::requestTimeoutMs, 100, 600000)},
          {"jpeg_quality", intKey(&Config::http, &HttpSettings::jpegQuality, 10, 100)},
          {"preview", boolKey(&Config::http, &HttpSettings::preview)}}},
        {"output",
         {{"video", stringKey(&Config::output, &OutputSettings::video)},
          {"fap", stringKey(&Config::output, &OutputSettings::fap)},
          {"udp", stringKey(&Config::output, &OutputSettings::udp)},
          {"video_fps", numberKey(&Config::output, &OutputSettings::videoFps, 1, 120)},
          {"video_quality", intKey(&Config::output, &OutputSettings::videoQuality, 10, 100)},
          {"display", boolKey(&Config::output, &OutputSettings::display)},
          {"display_driver", stringKey(&Config::output, &OutputSettings::displayDriver,
                                       {"auto", "kmsdrm", "x11", "wayland", "offscreen"})},
          {"display_width", intKey(&Config::output, &OutputSettings::displayWidth, 0, 16384)},
          {"display_height", intKey(&Config::output, &OutputSettings::displayHeight, 0, 16384)},
          {"display_inset", boolKey(&Config::output, &OutputSettings::displayInset)},
          {"display_banner", boolKey(&Config::output, &OutputSettings::displayBanner)}}},
        {"pipeline",
         {{"queue_depth", intKey(&Config::pipeline, &PipelineSettings::queueDepth, 1, 16)},
          {"stop_after_seconds",
           numberKey(&Config::pipeline, &PipelineSettings::stopAfterSeconds, 0, 1e6)}}},
    };
    return s;
}

std::string resolve(const std::string &path, const std::string &baseDir) {
    if (path.empty() || path[0] == '/' || baseDir.empty()) return path;
    return baseDir + "/" + path;
}

bool isFile(const std::string &path) {
    struct stat st {};
    return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

}  // namespace

Result<Config> parseConfig(std::string_view text, const std::vector<std::string> &overrides,
                           const std::string &baseDir, const std::string &name) {
    json root;
    // nlohmann keeps the last of two equal keys without a word: the parser callback sees every
    // key, so a second one in the same object is reported, with its path.
    std::vector<std::pair<std::string, std::set<std::string>>> objects;  // the path, keys seen
    std::string lastKey, duplicate;
    const json::parser_callback_t seeKeys = [&](int, json::parse_event_t event, json &parsed) {
        if (event == json::parse_event_t::object_start) {
            const std::string parent = objects.empty() ? "" : objects.back().first;
            objects.push_back({objects.size() <= 1 ? lastKey : parent + "." + lastKey, {}});
        } else if (event == json::parse_event_t::object_end && !objects.empty()) {
            objects.pop_back();
        } else if (event == json::parse_event_t::key && !objects.empty()) {
            lastKey = parsed.get<std::string>();
            if (!objects.back().second.insert(lastKey).second && duplicate.empty()) {
                duplicate = objects.back().first.empty() ? lastKey : objects.back().first + "." + lastKey;
            }
        }
        return true;
    };
    try {
        root = json::parse(text.begin(), text.end(), seeKeys);
    } catch (const json::exception &e) {
        // Malformed text is a parse_error; a number too large for a double ("1e999") is an
        // out_of_range (406) from the same parser. nlohmann's message is one line:
        // "[json.exception.parse_error.101] parse error at ...".
        std::string what = e.what();
        if (const auto p = what.find("] "); p != std::string::npos) what = what.substr(p + 2);
        // Its "last read: '...'" quotes the input: a 10 MB token would be a 10 MB line.
        if (const auto p = what.find("last read: '"); p != std::string::npos) {
            const std::size_t from = p + 12, to = what.rfind('\'');
            if (to != std::string::npos && to >= from) {
                what = what.substr(0, from) + echoed(std::string_view(what).substr(from, to - from)) + what.substr(to);
            }
        }
        return makeError(ErrorCode::ParseError, "config: " + echoed(name) + ": " + what);
    }
    if (!duplicate.empty()) return bad(duplicate, "duplicate key (each key once)");
    if (!root.is_object()) return bad(name, "expected a JSON object at the top, got " + shown(root));

    // Overrides go into the tree first, so they are checked exactly like the file's keys. A
    // relative path given on the command line means the current folder, as in any command.
    std::set<std::string> overridden;
    for (const std::string &o : overrides) {
        const auto eq = o.find('=');
        const auto dot = o.find('.');
        if (eq == std::string::npos || eq == 0) {
            return bad(o, "an override is SECTION.KEY=VALUE (or a top-level KEY=VALUE: log_level, status_log_level)");
        }
        const std::string value = o.substr(eq + 1);
        json v;
        try {
            v = json::parse(value);
        } catch (const json::exception &) {  // parse_error, or out_of_range for "1e999"
            v = value;  // a bare word is a string
        }
        if (dot == std::string::npos || dot > eq) {
            // A top-level key (log_level=debug): checked below like the file's own.
            const std::string key = o.substr(0, eq);
            root[key] = v;
            overridden.insert(key);
            continue;
        }
        const std::string section = o.substr(0, dot), key = o.substr(dot + 1, eq - dot - 1);
        if (!root.contains(section)) root[section] = json::object();
        if (!root[section].is_object()) return bad(section, "expected an object, got " + shown(root[section]));
        root[section][key] = v;
        overridden.insert(section + "." + key);
    }

    Config c;
    for (const auto &[section, value] : root.items()) {
        if (section == "log_level" || section == "status_log_level") {
            const bool status = section == "status_log_level";
            const char *want = status ? "expected one of debug, info, got "
                                      : "expected one of debug, info, warn, error, got ";
            if (!value.is_string()) return bad(section, want + shown(value));
            const auto s = value.get<std::string>();
            if (s != "debug" && s != "info" && (status || (s != "warn" && s != "error"))) {
                return bad(section, want + shown(value));
            }
            (status ? c.statusLogLevel : c.logLevel) = s;
            continue;
        }
        const auto it = schema().find(section);
        if (it == schema().end()) return bad(section, "unknown key");
        if (!value.is_object()) return bad(section, "expected an object, got " + shown(value));
        for (const auto &[key, v] : value.items()) {
            const auto k = it->second.find(key);
            if (k == it->second.end()) return bad(section + "." + key, "unknown key");
            if (const std::string why = k->second(v, c); !why.empty()) {
                return bad(section + "." + key, why);
            }
        }
    }

    // Cross-key checks and files.
    if (c.source.retryMaxMs < c.source.retryInitialMs) {
        return bad("source.retry_max_ms", "expected at least source.retry_initial_ms (" +
                                              std::to_string(c.source.retryInitialMs) + "), got " +
                                              std::to_string(c.source.retryMaxMs));
    }
    if (c.source.uri.empty()) return bad("source.uri", "expected a source URI, got \"\"");
    {
        std::optional<Error> e;
        if (isUdpSourceUri(c.source.uri)) {
            if (auto u = parseUdpSourceUri(c.source.uri); !u) e = u.error();
        } else if (auto u = drivers::parseSourceUri(c.source.uri); !u) {
            e = u.error();
        }
        if (e) {
            // Both parsers begin with "source: ", which the key path already says.
            std::string why = e->message;
            if (why.rfind("source: ", 0) == 0) why.erase(0, 8);
            return bad("source.uri", why);
        }
    }
    for (auto [key, path] : {std::pair<const char *, std::string *>{"avatar.model", &c.avatar.model},
                             {"avatar.target", &c.avatar.target},
                             {"tracker.landmarks", &c.tracker.landmarks},
                             {"output.video", &c.output.video},
                             {"output.fap", &c.output.fap},
                             {"avatar.targets_dir", &c.avatar.targetsDir},
                             {"http.control_token_file", &c.http.controlTokenFile}}) {
        *path = resolve(*path, overridden.count(key) ? std::string() : baseDir);
    }
    const std::pair<const char *, const std::string *> files[] = {
        {"avatar.model", &c.avatar.model},
        {"avatar.target", &c.avatar.target},
        {"tracker.landmarks", &c.tracker.landmarks}};
    for (const auto &[key, path] : files) {
        if (path->empty()) return bad(key, "required (a file path)");
        if (!isFile(*path)) return bad(key, "no such file: " + *path);
    }
    if ((c.output.displayWidth > 0) != (c.output.displayHeight > 0)) {
        return bad("output.display_width", "expected output.display_width and output.display_height "
                                           "both 0 (full screen) or both > 0, got " +
                                               std::to_string(c.output.displayWidth) + " x " +
                                               std::to_string(c.output.displayHeight));
    }
    if (!c.http.controlTokenFile.empty() && !isFile(c.http.controlTokenFile)) {
        return bad("http.control_token_file", "no such file: " + c.http.controlTokenFile);
    }
    if (!c.output.udp.empty()) {
        if (!parseUdpEndpoint(c.output.udp)) {
            return bad("output.udp", "expected HOST:PORT, got " + shown(json(c.output.udp)));
        }
    }
    return c;
}

Result<Config> loadConfig(const std::string &path, const std::vector<std::string> &overrides) {
    auto text = drivers::readFile(path);
    if (!text) return makeError(ErrorCode::NotFound, "config: " + path + ": cannot read: " + text.error().message);
    std::string dir;
    if (const auto slash = path.find_last_of('/'); slash != std::string::npos) dir = path.substr(0, slash);
    if (dir.empty() && !path.empty() && path[0] == '/') dir = "/";
    return parseConfig(*text, overrides, dir, path);
}

}  // namespace ftd::firmware
