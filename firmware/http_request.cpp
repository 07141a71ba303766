#include "firmware/http_request.hpp"

#include <vector>

namespace ftd::firmware {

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
    r.outcome = r.method == "GET" || r.method == "HEAD" ? HttpOutcome::Ok
                                                        : HttpOutcome::MethodNotAllowed;
    return r;
}

}  // namespace ftd::firmware
