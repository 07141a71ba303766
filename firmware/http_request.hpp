#pragma once
// The request head of the device's HTTP server (http_server.hpp), parsed from the bytes received
// so far, with no I/O: the server appends what recv() gives and asks again until the answer is
// not NeedMore, so the size limit and the request-line rules live here only (and can be fuzzed).
//
//   head         = request-line CRLF *( header-line CRLF ) CRLF      (ends at the first CRLFCRLF)
//   request-line = method SP target SP version                       (runs of spaces or tabs)
//
// The outcome is the HTTP status the server answers with when it is an error:
//   NeedMore  the blank line has not arrived and the bytes so far are within the limit
//   431       the head (through its blank line), or the bytes so far without one, exceed the limit
//   400       a request line that is not three tokens or whose version is not HTTP/1.x
//   405       a method other than GET, HEAD and POST (POST: the operator's controls only)
//   400       also: a Content-Length that is not a decimal number, or given twice differently
//   Ok        method, target and path are set
// Two header lines are read (names case-insensitive): Content-Length (a POST's body follows the
// head; the server reads it, bounded) and Authorization (the operator's token). Bytes after the
// head (a body, a pipelined request) are not looked at here.
// Thread-safety: a pure function over its arguments.

#include <cstddef>
#include <string>
#include <string_view>

namespace ftd::firmware {

enum class HttpOutcome {
    NeedMore,
    Ok,
    BadRequest,        // 400
    MethodNotAllowed,  // 405
    TooLarge,          // 431
};

// The status code of an error outcome (400, 405, 431); 200 for Ok, 0 for NeedMore.
int statusCode(HttpOutcome outcome) noexcept;

struct HttpRequest {
    HttpOutcome outcome = HttpOutcome::NeedMore;
    std::string method;   // "GET" or "HEAD" when Ok; as received for 405
    std::string target;   // the request target as received, e.g. "/status.json?x=1"
    std::string path;     // the target up to its '?' (no decoding, no normalisation)
    std::size_t headBytes = 0;  // bytes of the head through its blank line (0 unless complete)
    long long contentLength = -1;  // -1: no Content-Length line
    std::string authorization;     // the Authorization line's value, spaces around it trimmed

    bool head() const { return method == "HEAD"; }
    bool post() const { return method == "POST"; }
};

// `received`: the bytes of the connection so far. `maxHeadBytes`: the limit (maxRequestBytes).
HttpRequest parseHttpRequest(std::string_view received, std::size_t maxHeadBytes);

}  // namespace ftd::firmware
