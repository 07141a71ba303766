#include "drivers/faults/fault_spec.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace ftd::drivers {

namespace {

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
}

bool parseIndex(std::string_view s, std::int64_t &out) {
    if (s.empty() || s.size() > 18) return false;
    std::int64_t v = 0;
    for (char c : s) {
        if (c < '0' || c > '9') return false;
        v = v * 10 + (c - '0');
    }
    out = v;
    return true;
}

bool parseProbability(std::string_view s, double &out) {
    if (s.empty()) return false;
    const std::string t(s);
    char *end = nullptr;
    errno = 0;
    const double v = std::strtod(t.c_str(), &end);
    if (*end != '\0' || errno != 0 || !std::isfinite(v) || v < 0 || v > 1) return false;
    out = v;
    return true;
}

bool endsWith(std::string_view s, std::string_view suffix) {
    return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// One limit for every way of writing a duration: toString() writes whole seconds as "Ns", so a
// longer limit for milliseconds would print specs that do not parse back.
constexpr std::int64_t kMaxDurationMs = 1'000'000'000;  // 1,000,000 s, over 11 days

bool parseDuration(std::string_view s, std::chrono::milliseconds &out) {
    std::int64_t v = 0;
    if (endsWith(s, "ms")) {
        if (!parseIndex(s.substr(0, s.size() - 2), v)) return false;
    } else if (endsWith(s, "s")) {
        if (!parseIndex(s.substr(0, s.size() - 1), v) || v > kMaxDurationMs / 1000) return false;
        v *= 1000;
    } else {
        if (!parseIndex(s, v)) return false;
    }
    if (v > kMaxDurationMs) return false;
    out = std::chrono::milliseconds(v);
    return true;
}

std::string durationText(std::chrono::milliseconds d) {
    if (d.count() % 1000 == 0 && d.count() > 0) return std::to_string(d.count() / 1000) + "s";
    return std::to_string(d.count()) + "ms";
}

}  // namespace

bool FaultSpec::empty() const noexcept {
    return dropProbability == 0 && dropAt.empty() && duplicateProbability == 0 &&
           duplicateAt.empty() && stalls.empty() && disconnects.empty() && corruptAt.empty() &&
           truncateAt.empty();
}

std::string FaultSpec::toString() const {
    std::vector<std::string> items;
    auto prob = [](const char *k, double p) {
        std::ostringstream os;
        os << k << "=" << p;
        return os.str();
    };
    if (dropProbability > 0) items.push_back(prob("drop", dropProbability));
    for (auto n : dropAt) items.push_back("drop@" + std::to_string(n));
    if (duplicateProbability > 0) items.push_back(prob("dup", duplicateProbability));
    for (auto n : duplicateAt) items.push_back("dup@" + std::to_string(n));
    for (const auto &s : stalls)
        items.push_back("stall=" + durationText(s.duration) + "@" + std::to_string(s.atFrame));
    for (const auto &d : disconnects)
        items.push_back("disconnect=" + std::to_string(d.afterFrames) + "+" +
                        (d.backAfterFrames >= 0 ? std::to_string(d.backAfterFrames) + "f"
                                                : durationText(d.backAfter)));
    for (auto n : corruptAt) items.push_back("corrupt@" + std::to_string(n));
    for (auto n : truncateAt) items.push_back("truncate@" + std::to_string(n));
    if (seed != 1) items.push_back("seed=" + std::to_string(seed));
    std::string s;
    for (const auto &i : items) s += (s.empty() ? "" : ",") + i;
    return s;
}

Result<FaultSpec> parseFaultSpec(std::string_view text) {
    FaultSpec spec;
    if (trim(text).empty()) return spec;
    std::size_t start = 0;
    while (start <= text.size()) {
        const std::size_t comma = text.find(',', start);
        const std::string_view item = trim(text.substr(
            start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
        start = comma == std::string_view::npos ? text.size() + 1 : comma + 1;
        const std::string quoted = "'" + std::string(item) + "'";
        auto bad = [&](const std::string &why) {
            return makeError(ErrorCode::InvalidArgument, "faults: " + quoted + ": " + why);
        };
        if (item.empty())
            return makeError(ErrorCode::InvalidArgument,
                             "faults: empty item in '" + std::string(text) + "'");
        const std::size_t sep = item.find_first_of("=@");
        const std::string key(item.substr(0, sep));
        const char how = sep == std::string_view::npos ? '\0' : item[sep];
        const std::string_view value =
            sep == std::string_view::npos ? std::string_view{} : item.substr(sep + 1);
        const std::string v(value);
        std::int64_t n = 0;
        if (key == "drop" || key == "dup") {
            if (how == '=') {
                double p = 0;
                if (!parseProbability(value, p))
                    return bad("'" + key + "' expects a probability in [0, 1], got '" + v + "'");
                (key == "drop" ? spec.dropProbability : spec.duplicateProbability) = p;
            } else if (how == '@') {
                if (!parseIndex(value, n))
                    return bad("'" + key + "@' expects a frame index, got '" + v + "'");
                (key == "drop" ? spec.dropAt : spec.duplicateAt).push_back(n);
            } else {
                return bad("'" + key + "' needs '=PROBABILITY' or '@FRAME'");
            }
        } else if (key == "stall") {
            if (how != '=') return bad("'stall' needs '=DURATION@FRAME' (e.g. stall=500@120)");
            const std::size_t at = value.find('@');
            if (at == std::string_view::npos)
                return bad("'stall' needs '@FRAME' after the duration (e.g. stall=500@120)");
            FaultSpec::Stall s;
            if (!parseDuration(value.substr(0, at), s.duration))
                return bad("'stall' expects a duration (500, 500ms or 2s), got '" +
                           std::string(value.substr(0, at)) + "'");
            if (!parseIndex(value.substr(at + 1), s.atFrame))
                return bad("'stall' expects a frame index after '@', got '" +
                           std::string(value.substr(at + 1)) + "'");
            spec.stalls.push_back(s);
        } else if (key == "disconnect") {
            if (how != '=')
                return bad("'disconnect' needs '=FRAME+BACK' (e.g. disconnect=300+50f)");
            const std::size_t plus = value.find('+');
            if (plus == std::string_view::npos)
                return bad("'disconnect' needs '+BACK' after the frame (e.g. disconnect=300+50f)");
            FaultSpec::Disconnect d;
            if (!parseIndex(value.substr(0, plus), d.afterFrames))
                return bad("'disconnect' expects a frame index, got '" +
                           std::string(value.substr(0, plus)) + "'");
            const std::string_view back = value.substr(plus + 1);
            if (endsWith(back, "f")) {
                if (!parseIndex(back.substr(0, back.size() - 1), d.backAfterFrames))
                    return bad("'disconnect' expects frames before 'f', got '" + std::string(back) +
                               "'");
            } else if (!parseDuration(back, d.backAfter)) {
                return bad(
                    "'disconnect' expects how long it stays away (50f, 500ms or 2s), "
                    "got '" +
                    std::string(back) + "'");
            }
            spec.disconnects.push_back(d);
        } else if (key == "corrupt" || key == "truncate") {
            if (how != '@' || !parseIndex(value, n))
                return bad("'" + key + "' expects '@FRAME' (e.g. " + key + "@40)" +
                           (how == '@' ? ", got '" + v + "'" : std::string()));
            (key == "corrupt" ? spec.corruptAt : spec.truncateAt).push_back(n);
        } else if (key == "seed") {
            if (how != '=' || !parseIndex(value, n))
                return bad("'seed' expects '=INTEGER'" +
                           (how == '=' ? ", got '" + v + "'" : std::string()));
            spec.seed = static_cast<std::uint64_t>(n);
        } else {
            return bad("unknown fault '" + key +
                       "' (expected drop, dup, stall, disconnect, corrupt, truncate or seed)");
        }
    }
    return spec;
}

}  // namespace ftd::drivers
