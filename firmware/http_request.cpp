#include "firmware/http_request.hpp"

#include <vector>

namespace ftd::firmware {
namespace {

std::string lowered(std::string_view s) {
    std::string out(s);
    for (char &c : out) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
    return out;
}

std::string_view trimmed(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
}

}  // namespace

int statusCode(HttpOutcome outcome) noexcept {
    switch (outcome) {
        case HttpOutcome::NeedMore:
            return 0;
        case HttpOutcome::Ok:
            return 200;
        case HttpOutcome::BadRequest:
            return 400;
        case HttpOutcome::MethodNotAllowed:
            return 405;
        case HttpOutcome::TooLarge:
            return 431;
    }
    return 0;
}

HttpRequest parseHttpRequest(std::string_view received, std::size_t maxHeadBytes) {
    HttpRequest r;
    const std::size_t end = received.find("\r\n\r\n");
    if (end == std::string_view::npos) {
        // Without a blank line yet, more bytes than the limit can only make a longer head.
        r.outcome = received.size() > maxHeadBytes ? HttpOutcome::TooLarge : HttpOutcome::NeedMore;
        return r;
    }
    r.headBytes = end + 4;
    if (r.headBytes > maxHeadBytes) {
        r.outcome = HttpOutcome::TooLarge;
        return r;
    }
    const std::string_view line = received.substr(0, received.find("\r\n"));
    std::vector<std::string_view> tokens;
    for (std::size_t i = 0; i < line.size();) {
        if (line[i] == ' ' || line[i] == '\t') {
            ++i;
            continue;
        }
        const std::size_t j = line.find_first_of(" \t", i);
        const std::size_t stop = j == std::string_view::npos ? line.size() : j;
        tokens.push_back(line.substr(i, stop - i));
        i = stop;
    }
    if (tokens.size() != 3 || tokens[2].substr(0, 7) != "HTTP/1.") {
        r.outcome = HttpOutcome::BadRequest;
        return r;
    }
    r.method = std::string(tokens[0]);
    r.target = std::string(tokens[1]);
    r.path = r.target.substr(0, r.target.find('?'));
    if (r.method != "GET" && r.method != "HEAD" && r.method != "POST") {
        r.outcome = HttpOutcome::MethodNotAllowed;
        return r;
    }
    // The header lines, between the request line and the blank line.
    std::size_t at = received.find("\r\n") + 2;
    while (at < end) {
        std::size_t eol = received.find("\r\n", at);
        if (eol == std::string_view::npos || eol > end) eol = end;
        const std::string_view header = received.substr(at, eol - at);
        at = eol + 2;
        const std::size_t colon = header.find(':');
        if (colon == std::string_view::npos) continue;
        const std::string name = lowered(header.substr(0, colon));
        const std::string_view value = trimmed(header.substr(colon + 1));
        if (name == "content-length") {
            if (value.empty() || value.size() > 12 ||
                value.find_first_not_of("0123456789") != std::string_view::npos) {
                r.outcome = HttpOutcome::BadRequest;
                return r;
            }
            const long long n = std::stoll(std::string(value));
            if (r.contentLength >= 0 && r.contentLength != n) {
                r.outcome = HttpOutcome::BadRequest;
                return r;
            }
            r.contentLength = n;
        } else if (name == "authorization") {
            r.authorization = std::string(value);
        }
    }
    r.outcome = HttpOutcome::Ok;
    return r;
}

}  // namespace ftd::firmware
