// Fuzz target: the HTTP server's request head (firmware::parseHttpRequest), fed as the server
// feeds it: the received bytes grow in chunks and the parser is asked after each, up to the first
// answer that is not NeedMore. Byte 0 picks the chunk size; the limit is 1 KiB (the tests'
// maxRequestBytes) so that the 431 path is reached. The documented outcomes are checked.
#include <algorithm>
#include <cstdlib>
#include <string_view>

#include "firmware/http_request.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    using namespace ftd::firmware;
    if (size < 1) return 0;
    const std::size_t chunk = 1 + data[0] % 64;
    const std::string_view all(reinterpret_cast<const char *>(data + 1), size - 1);
    constexpr std::size_t kLimit = 1024;
    for (std::size_t n = 0;; n = std::min(all.size(), n + chunk)) {
        const HttpRequest r = parseHttpRequest(all.substr(0, n), kLimit);
        if (r.outcome == HttpOutcome::NeedMore) {
            if (n > kLimit) std::abort();
            if (n == all.size()) break;
            continue;
        }
        if (r.outcome == HttpOutcome::Ok) {
            if (r.method != "GET" && r.method != "HEAD" && r.method != "POST") std::abort();
            if (r.contentLength < -1) std::abort();
            if (r.target.compare(0, r.path.size(), r.path) != 0) std::abort();
            if (r.headBytes == 0 || r.headBytes > kLimit || r.headBytes > n) std::abort();
        }
        if (statusCode(r.outcome) == 0) std::abort();
        break;
    }
    return 0;
}
