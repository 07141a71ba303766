// The HTTP server on 127.0.0.1 with a port of its choosing: routes, MJPEG to several viewers,
// the limits (request size, connection count), and a prompt stop.
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "firmware/http_server.hpp"
#include "tests/firmware/http_client.hpp"

using namespace ftd;
using namespace ftd::firmware;
using ftd::testing::countOf;
using ftd::testing::httpExchange;
using ftd::testing::httpGet;

namespace {

// Sends the whole request and reads to the end as a strict client does: `reset` says whether any
// send or recv met a reset (ECONNRESET, EPIPE) instead of the clean end of the answer.
std::string strictExchange(int port, const std::string &request, bool &reset) {
    reset = false;
    const int fd = ftd::testing::connectLocal(port);
    if (fd < 0) return {};
    for (std::size_t done = 0; done < request.size();) {
        const ssize_t n = ::send(fd, request.data() + done, request.size() - done, MSG_NOSIGNAL);
        if (n <= 0) {
            reset = reset || errno == ECONNRESET || errno == EPIPE;
            break;
        }
        done += static_cast<std::size_t>(n);
    }
    std::string out;
    char buf[4096];
    while (true) {
        const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
        if (n < 0) reset = reset || errno == ECONNRESET;
        if (n <= 0) break;
        out.append(buf, static_cast<std::size_t>(n));
    }
    ::close(fd);
    return out;
}

class HttpTest : public ::testing::Test {
  protected:
    void start(int maxClients = 4, bool preview = false, int requestTimeoutMs = 5000) {
        HttpSettings s;
        s.port = 0;
        s.maxClients = maxClients;
        s.maxRequestBytes = 1024;
        s.requestTimeoutMs = requestTimeoutMs;
        HttpContent c;
        c.statusJson = [this] { return metrics_.statusJson(); };
        c.health = [this] { return std::make_pair(alive_.load(), std::string("driving")); };
        c.avatar = &avatar_;
        c.preview = preview ? &preview_ : nullptr;
        auto server = HttpServer::start(s, std::move(c), metrics_);
        ASSERT_TRUE(server) << server.error().message;
        server_ = std::move(*server);
        port_ = server_->port();
        ASSERT_GT(port_, 0);
    }
    Metrics metrics_;
    JpegChannel avatar_, preview_;
    std::atomic<bool> alive_{true};
    std::unique_ptr<HttpServer> server_;
    int port_ = 0;
};

TEST_F(HttpTest, ServesItsRoutesOnly) {
    start();
    const std::string page = httpGet(port_, "/");
    EXPECT_EQ(page.rfind("HTTP/1.1 200 OK", 0), 0u);
    EXPECT_NE(page.find("<img id=\"avatar\" src=\"/stream.mjpg\""), std::string::npos);
    EXPECT_NE(httpGet(port_, "/healthz").find("200 OK"), std::string::npos);
    alive_ = false;
    EXPECT_NE(httpGet(port_, "/healthz").find("503"), std::string::npos);
    const std::string metrics = httpGet(port_, "/metrics");
    EXPECT_NE(metrics.find("text/plain; version=0.0.4"), std::string::npos);
    EXPECT_NE(metrics.find("ftd_frames_captured_total 0"), std::string::npos);
    EXPECT_NE(httpGet(port_, "/status.json").find("\"state\":\"starting\""), std::string::npos);
    EXPECT_EQ(httpGet(port_, "/etc/passwd").rfind("HTTP/1.1 404", 0), 0u);
    EXPECT_EQ(httpGet(port_, "/../metrics").rfind("HTTP/1.1 404", 0), 0u);
    EXPECT_EQ(httpGet(port_, "/preview.mjpg").rfind("HTTP/1.1 404", 0), 0u);  // preview off
    EXPECT_EQ(httpExchange(port_, "POST / HTTP/1.1\r\n\r\n").rfind("HTTP/1.1 405", 0), 0u);
    EXPECT_EQ(httpExchange(port_, "garbage\r\n\r\n").rfind("HTTP/1.1 400", 0), 0u);
    const std::string head = httpExchange(port_, "HEAD / HTTP/1.1\r\n\r\n");
    EXPECT_EQ(head.rfind("HTTP/1.1 200", 0), 0u);
    EXPECT_EQ(head.find("<html"), std::string::npos);
}

TEST_F(HttpTest, RefusesLongRequests) {
    start();
    const std::string big = "GET / HTTP/1.1\r\nX: " + std::string(4000, 'a') + "\r\n\r\n";
    EXPECT_EQ(httpExchange(port_, big).rfind("HTTP/1.1 431", 0), 0u);
    EXPECT_GE(metrics_.httpRejected.load(), 1u);
}

// Slowloris: a client that sends its head a byte a second never trips the 3 s receive timeout;
// the 5 s deadline on the whole head ends it with a 408, freeing its connection.
// The deadline is http.request_timeout_ms (1 s here), and the 408 names it and its key.
TEST_F(HttpTest, ATricklingClientIsCutOffAtTheHeadDeadline) {
    start(4, false, 1000);
    const int fd = ftd::testing::connectLocal(port_);
    ASSERT_GE(fd, 0);
    const std::string head = "GET / HTTP/1.1\r\nX-Slow: aaaaaaaaaaaaaaaaaaaaaaaa\r\n\r\n";
    std::string reply;
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < head.size() && reply.empty(); ++i) {
        if (::send(fd, &head[i], 1, MSG_NOSIGNAL) != 1) break;
        pollfd p{fd, POLLIN, 0};
        if (::poll(&p, 1, 1000) > 0) {
            char buf[512];
            const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
            if (n > 0) reply.assign(buf, static_cast<std::size_t>(n));
        }
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ::close(fd);
    EXPECT_EQ(reply.rfind("HTTP/1.1 408", 0), 0u) << reply;
    EXPECT_NE(reply.find("request head not complete within 1000 ms (http.request_timeout_ms raises "
                         "the limit)"),
              std::string::npos)
        << reply;
    EXPECT_GE(seconds, 0.9);
    EXPECT_LT(seconds, 4.0);  // the head would have taken ~50 s at this pace
    EXPECT_GE(metrics_.httpRejected.load(), 1u);
}

TEST_F(HttpTest, StreamsToSeveralViewers) {
    start(4);
    std::atomic<bool> run{true};
    std::thread publisher([&] {
        int i = 0;
        while (run) {
            avatar_.publish("JPEG" + std::to_string(i++));
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
    });
    std::string a, b;
    std::thread va([&] { a = httpExchange(port_, "GET /stream.mjpg HTTP/1.1\r\n\r\n", 3000); });
    std::thread vb([&] { b = httpExchange(port_, "GET /stream.mjpg HTTP/1.1\r\n\r\n", 3000); });
    va.join();
    vb.join();
    run = false;
    publisher.join();
    for (const std::string *s : {&a, &b}) {
        EXPECT_NE(s->find("multipart/x-mixed-replace; boundary=ftdframe"), std::string::npos);
        EXPECT_GE(countOf(*s, "--ftdframe\r\nContent-Type: image/jpeg"), 5);
    }
}

TEST_F(HttpTest, LimitsConnectionsAndStopsPromptly) {
    start(2);
    avatar_.publish("JPEG");
    // Two endless streams fill the server; the third connection gets 503.
    const int s1 = ftd::testing::connectLocal(port_), s2 = ftd::testing::connectLocal(port_);
    ASSERT_GE(s1, 0);
    ASSERT_GE(s2, 0);
    const std::string req = "GET /stream.mjpg HTTP/1.1\r\n\r\n";
    ::send(s1, req.data(), req.size(), MSG_NOSIGNAL);
    ::send(s2, req.data(), req.size(), MSG_NOSIGNAL);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    while (metrics_.streamClients < 2 && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_EQ(metrics_.streamClients.load(), 2);
    // The operator's slot: health and metrics still answer, nothing else does.
    EXPECT_EQ(httpGet(port_, "/healthz").rfind("HTTP/1.1 200", 0), 0u);
    EXPECT_EQ(httpGet(port_, "/metrics").rfind("HTTP/1.1 200", 0), 0u);
    EXPECT_EQ(httpGet(port_, "/status.json").rfind("HTTP/1.1 503", 0), 0u);
    EXPECT_EQ(httpGet(port_, "/stream.mjpg").rfind("HTTP/1.1 503", 0), 0u);
    const auto t = std::chrono::steady_clock::now();
    server_->stop();
    EXPECT_LT(std::chrono::steady_clock::now() - t, std::chrono::seconds(1));
    EXPECT_EQ(metrics_.streamClients.load(), 0);
    ::close(s1);
    ::close(s2);
}

// The server closed a finished connection only when its accept loop next woke (a 1 s poll), so
// a client reading to EOF waited about 1005 ms per request. (The bound here is loose on
// purpose: it separates "at once" from "at the next poll" even under a sanitizer.)
TEST_F(HttpTest, AFinishedAnswerEndsTheConnectionAtOnce) {
    start();
    httpGet(port_, "/healthz");  // the first request wakes the accept loop; time the next ones
    for (int i = 0; i < 3; ++i) {
        const auto t = std::chrono::steady_clock::now();
        const std::string reply = httpGet(port_, "/healthz");  // reads until EOF
        const auto took = std::chrono::steady_clock::now() - t;
        EXPECT_EQ(reply.rfind("HTTP/1.1 200", 0), 0u);
        EXPECT_LT(took, std::chrono::milliseconds(500));
    }
}

// A refusal left the rest of the request unread, and closing a socket with unread bytes sends
// a reset: a 2 MB head got a reset instead of its 431.
TEST_F(HttpTest, ARefusalIsAnsweredNotReset) {
    start();
    const std::string huge = "GET / HTTP/1.1\r\nX: " + std::string(2 << 20, 'a') + "\r\n\r\n";
    for (int i = 0; i < 3; ++i) {
        bool reset = false;
        const std::string reply = strictExchange(port_, huge, reset);
        EXPECT_EQ(reply.rfind("HTTP/1.1 431", 0), 0u) << reply.substr(0, 80);
        EXPECT_FALSE(reset);
    }
}

TEST_F(HttpTest, ARefusedConnectionGetsItsStatusNotAReset) {
    start(1);
    avatar_.publish("JPEG");
    const int viewer = ftd::testing::connectLocal(port_);
    const int idle = ftd::testing::connectLocal(port_);  // holds the operator's slot
    ASSERT_GE(viewer, 0);
    ASSERT_GE(idle, 0);
    const std::string req = "GET /stream.mjpg HTTP/1.1\r\n\r\n";
    ::send(viewer, req.data(), req.size(), MSG_NOSIGNAL);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    while (metrics_.streamClients < 1 && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_EQ(metrics_.streamClients.load(), 1);
    // Refused at accept, before the server read a byte of its 200 kB head.
    const std::string big = "GET / HTTP/1.1\r\nX: " + std::string(200 << 10, 'b') + "\r\n\r\n";
    for (int i = 0; i < 3; ++i) {
        bool reset = false;
        EXPECT_EQ(strictExchange(port_, big, reset).rfind("HTTP/1.1 503", 0), 0u);
        EXPECT_FALSE(reset);
    }
    ::close(viewer);
    ::close(idle);
}

// Viewers reconnecting in rounds: a stream's slot was held until its thread next tried to send,
// so most of the next round got 503.
TEST_F(HttpTest, AViewerLeavingFreesItsSlotAtOnce) {
    start(2);
    avatar_.publish("JPEG");  // and no other picture: the streams idle between rounds
    const std::string req = "GET /stream.mjpg HTTP/1.1\r\n\r\n";
    int streams = 0, refused = 0;
    for (int round = 0; round < 10; ++round) {
        int fds[2];
        for (int &fd : fds) {
            fd = ftd::testing::connectLocal(port_);
            ASSERT_GE(fd, 0);
            ::send(fd, req.data(), req.size(), MSG_NOSIGNAL);
        }
        for (int fd : fds) {
            char buf[512];
            const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
            const std::string got(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
            if (got.rfind("HTTP/1.1 200", 0) == 0) ++streams;
            if (got.rfind("HTTP/1.1 503", 0) == 0) ++refused;
            ::close(fd);
        }
    }
    EXPECT_EQ(streams, 20);
    EXPECT_EQ(refused, 0);
}

TEST(HttpBind, RefusesABadAddress) {
    Metrics m;
    JpegChannel c;
    HttpSettings s;
    s.bind = "not-an-address";
    HttpContent content;
    content.avatar = &c;
    auto r = HttpServer::start(s, content, m);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "http: not-an-address: not an IPv4 address");
}

}  // namespace
