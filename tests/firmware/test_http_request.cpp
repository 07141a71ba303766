// parseHttpRequest: the request head of the HTTP server, byte for byte (no sockets).
#include <gtest/gtest.h>

#include "firmware/http_request.hpp"

using namespace ftd::firmware;

namespace {

HttpOutcome outcome(std::string_view bytes, std::size_t limit = 64) {
    return parseHttpRequest(bytes, limit).outcome;
}

}  // namespace

TEST(HttpRequest, ParsesAGetWithAQuery) {
    const HttpRequest r = parseHttpRequest("GET /status.json?x=1 HTTP/1.1\r\nHost: a\r\n\r\n", 100);
    EXPECT_EQ(r.outcome, HttpOutcome::Ok);
    EXPECT_EQ(statusCode(r.outcome), 200);
    EXPECT_EQ(r.method, "GET");
    EXPECT_EQ(r.target, "/status.json?x=1");
    EXPECT_EQ(r.path, "/status.json");
    EXPECT_EQ(r.headBytes, 42u);
    EXPECT_FALSE(r.head());
}

TEST(HttpRequest, HeadAndHttp10) {
    const HttpRequest r = parseHttpRequest("HEAD / HTTP/1.0\r\n\r\n", 100);
    EXPECT_EQ(r.outcome, HttpOutcome::Ok);
    EXPECT_TRUE(r.head());
    EXPECT_EQ(r.path, "/");
}

TEST(HttpRequest, WaitsForTheBlankLine) {
    EXPECT_EQ(outcome(""), HttpOutcome::NeedMore);
    EXPECT_EQ(outcome("GET / HTTP/1.1\r\n"), HttpOutcome::NeedMore);
    EXPECT_EQ(outcome("GET / HTTP/1.1\r\n\r"), HttpOutcome::NeedMore);
    EXPECT_EQ(statusCode(HttpOutcome::NeedMore), 0);
}

TEST(HttpRequest, TheLimitCountsTheHeadThroughItsBlankLine) {
    const std::string req = "GET / HTTP/1.1\r\n\r\n";  // 18 bytes
    EXPECT_EQ(outcome(req, 18), HttpOutcome::Ok);
    EXPECT_EQ(outcome(req, 17), HttpOutcome::TooLarge);
    EXPECT_EQ(statusCode(HttpOutcome::TooLarge), 431);
    // Bytes after the head (a body) do not count.
    EXPECT_EQ(outcome(req + std::string(100, 'b'), 18), HttpOutcome::Ok);
    // No blank line yet: within the limit it waits, beyond it no head can fit.
    EXPECT_EQ(outcome(std::string(18, 'a'), 18), HttpOutcome::NeedMore);
    EXPECT_EQ(outcome(std::string(19, 'a'), 18), HttpOutcome::TooLarge);
}

TEST(HttpRequest, BadRequestLines) {
    EXPECT_EQ(outcome("garbage\r\n\r\n"), HttpOutcome::BadRequest);
    EXPECT_EQ(statusCode(HttpOutcome::BadRequest), 400);
    EXPECT_EQ(outcome("\r\n\r\n"), HttpOutcome::BadRequest);
    EXPECT_EQ(outcome("GET /\r\n\r\n"), HttpOutcome::BadRequest);
    EXPECT_EQ(outcome("GET / HTTP/2\r\n\r\n"), HttpOutcome::BadRequest);
    EXPECT_EQ(outcome("GET / HTTP/1.1 extra\r\n\r\n"), HttpOutcome::BadRequest);
    // The version is checked before the method: a POST that is not HTTP/1.x is a bad request.
    EXPECT_EQ(outcome("POST / SPDY\r\n\r\n"), HttpOutcome::BadRequest);
}

TEST(HttpRequest, SpacesAndTabsSeparateTheTokens) {
    const HttpRequest r = parseHttpRequest("GET \t /a?b?c  HTTP/1.1\r\n\r\n", 100);
    EXPECT_EQ(r.outcome, HttpOutcome::Ok);
    EXPECT_EQ(r.target, "/a?b?c");
    EXPECT_EQ(r.path, "/a");
}

TEST(HttpRequest, OtherMethodsAre405) {
    const HttpRequest r = parseHttpRequest("PUT / HTTP/1.1\r\n\r\n", 100);
    EXPECT_EQ(r.outcome, HttpOutcome::MethodNotAllowed);
    EXPECT_EQ(statusCode(r.outcome), 405);
    EXPECT_EQ(r.method, "PUT");
    EXPECT_EQ(outcome("get / HTTP/1.1\r\n\r\n"), HttpOutcome::MethodNotAllowed);  // case matters
    EXPECT_EQ(outcome("POST /control/reload HTTP/1.1\r\n\r\n"), HttpOutcome::Ok);  // the controls
}

TEST(HttpRequest, ReadsContentLengthAndAuthorizationOnly) {
    const HttpRequest r = parseHttpRequest(
        "POST /control/target HTTP/1.1\r\nHost: x\r\ncontent-LENGTH:  12 \r\n"
        "Authorization: Bearer abc\t\r\n\r\nmona.png", 1000);
    ASSERT_EQ(r.outcome, HttpOutcome::Ok);
    EXPECT_TRUE(r.post());
    EXPECT_EQ(r.contentLength, 12);
    EXPECT_EQ(r.authorization, "Bearer abc");
    EXPECT_EQ(parseHttpRequest("GET / HTTP/1.1\r\n\r\n", 100).contentLength, -1);
    // A length that is not a plain decimal number, or two that disagree, is a bad request.
    EXPECT_EQ(outcome("POST /c HTTP/1.1\r\nContent-Length: -1\r\n\r\n"), HttpOutcome::BadRequest);
    EXPECT_EQ(outcome("POST /c HTTP/1.1\r\nContent-Length: 1e3\r\n\r\n"), HttpOutcome::BadRequest);
    EXPECT_EQ(outcome("POST /c HTTP/1.1\r\nContent-Length: 99999999999999\r\n\r\n"),
              HttpOutcome::BadRequest);
    EXPECT_EQ(outcome("POST /c HTTP/1.1\r\nContent-Length: 1\r\nContent-Length: 2\r\n\r\n"),
              HttpOutcome::BadRequest);
    EXPECT_EQ(outcome("POST /c HTTP/1.1\r\nContent-Length: 2\r\nContent-Length: 2\r\n\r\n"),
              HttpOutcome::Ok);
}

TEST(HttpRequest, OnlyTheFirstLineIsTheRequestLine) {
    EXPECT_EQ(outcome("GET / HTTP/1.1\r\nX: GET / HTTP/1.1 y\r\n\r\n"), HttpOutcome::Ok);
    EXPECT_EQ(outcome("GET /\r\nHTTP/1.1\r\n\r\n"), HttpOutcome::BadRequest);
}
