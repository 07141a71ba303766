// The HTTP server on 127.0.0.1 with a port of its choosing: routes, MJPEG to several viewers,
// the limits (request size, connection count), and a prompt stop.
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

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
    void start(int maxClients = 4, bool preview = false, int maxStreams = 8, int requestTimeoutMs = 5000) {
        HttpSettings s;
        s.port = 0;
        s.maxClients = maxClients;
        s.maxStreams = maxStreams;
        s.maxRequestBytes = 1024;
        s.requestTimeoutMs = requestTimeoutMs;
        HttpContent c;
        c.statusJson = [this] { return metrics_.statusJson(); };
        c.health = [this] { return std::make_pair(alive_.load(), std::string("driving")); };
        c.avatar = &avatar_;
        c.preview = preview ? &preview_ : nullptr;
        c.controlToken = token_;
        c.control = [this](const std::string &action, const std::string &body) {
            std::lock_guard<std::mutex> lock(controlMutex_);
            controls_.push_back(action + ":" + body);
            return ControlAnswer{202, "did " + action};
        };
        auto server = HttpServer::start(s, std::move(c), metrics_);
        ASSERT_TRUE(server) << server.error().message;
        server_ = std::move(*server);
        port_ = server_->port();
        ASSERT_GT(port_, 0);
    }
    // Opens a viewer on `path` and waits until the server counts `streams` viewers in all.
    int openViewer(const std::string &path, int streams) {
        const int fd = ftd::testing::connectLocal(port_);
        const std::string req = "GET " + path + " HTTP/1.1\r\n\r\n";
        ::send(fd, req.data(), req.size(), MSG_NOSIGNAL);
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
        while (metrics_.streamClients < streams && std::chrono::steady_clock::now() < deadline) {
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        return fd;
    }
    Metrics metrics_;
    std::string token_;
    std::mutex controlMutex_;
    std::vector<std::string> controls_;
    JpegChannel avatar_, preview_;
    std::atomic<bool> alive_{true};
    std::unique_ptr<HttpServer> server_;
    int port_ = 0;
};

TEST_F(HttpTest, ServesItsRoutesOnly) {
    start();
    const std::string page = httpGet(port_, "/");
    EXPECT_EQ(page.rfind("HTTP/1.1 200 OK", 0), 0u);
    EXPECT_NE(page.find("<img id=\"avatar\""), std::string::npos);
    EXPECT_NE(page.find("mjpeg(document.getElementById('avatar'),'/stream.mjpg')"), std::string::npos);
    const std::string screen = httpGet(port_, "/screen");
    EXPECT_EQ(screen.rfind("HTTP/1.1 200 OK", 0), 0u);
    EXPECT_NE(screen.find("object-fit:contain"), std::string::npos);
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
    EXPECT_EQ(httpExchange(port_, "PUT / HTTP/1.1\r\n\r\n").rfind("HTTP/1.1 405", 0), 0u);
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
    start(4, false, 8, 1000);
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
    start(2, false, 2);
    avatar_.publish("JPEG");
    // Two endless streams fill the streams' cap: a third viewer gets 503, everything else still
    // answers (viewers never lock out the page or the health checks).
    const int s1 = openViewer("/stream.mjpg", 1), s2 = openViewer("/stream.mjpg", 2);
    ASSERT_EQ(metrics_.streamClients.load(), 2);
    const std::string third = httpGet(port_, "/stream.mjpg");
    EXPECT_EQ(third.rfind("HTTP/1.1 503", 0), 0u);
    EXPECT_NE(third.find("too many viewers (http.max_streams)"), std::string::npos);
    EXPECT_EQ(httpGet(port_, "/status.json").rfind("HTTP/1.1 200", 0), 0u);
    EXPECT_EQ(httpGet(port_, "/healthz").rfind("HTTP/1.1 200", 0), 0u);
    // Two idle connections fill the other requests' share: the operator's slot answers health
    // and metrics, nothing else.
    const int i1 = ftd::testing::connectLocal(port_), i2 = ftd::testing::connectLocal(port_);
    ASSERT_GE(i1, 0);
    ASSERT_GE(i2, 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // both admitted
    EXPECT_EQ(httpGet(port_, "/healthz").rfind("HTTP/1.1 200", 0), 0u);
    EXPECT_EQ(httpGet(port_, "/metrics").rfind("HTTP/1.1 200", 0), 0u);
    EXPECT_EQ(httpGet(port_, "/status.json").rfind("HTTP/1.1 503", 0), 0u);
    const auto t = std::chrono::steady_clock::now();
    server_->stop();
    EXPECT_LT(std::chrono::steady_clock::now() - t, std::chrono::seconds(1));
    EXPECT_EQ(metrics_.streamClients.load(), 0);
    for (int fd : {s1, s2, i1, i2}) ::close(fd);
}

// With 8 viewers holding streams, /healthz and /metrics answered 503 (one cap for all).
TEST_F(HttpTest, EightViewersDoNotLockOutHealthOrStatus) {
    start(8, false, 8);
    avatar_.publish("JPEG");
    std::vector<int> viewers;
    for (int i = 1; i <= 8; ++i) viewers.push_back(openViewer("/stream.mjpg", i));
    ASSERT_EQ(metrics_.streamClients.load(), 8);
    // Several checks at once, as a monitor and the page do.
    std::vector<std::string> answers(6);
    std::vector<std::thread> checks;
    for (std::size_t i = 0; i < answers.size(); ++i) {
        checks.emplace_back([&, i] {
            answers[i] = httpGet(port_, i % 3 == 0 ? "/healthz" : i % 3 == 1 ? "/metrics" : "/status.json");
        });
    }
    for (std::thread &t : checks) t.join();
    for (const std::string &a : answers) EXPECT_EQ(a.rfind("HTTP/1.1 200", 0), 0u) << a.substr(0, 60);
    EXPECT_EQ(httpGet(port_, "/stream.mjpg").rfind("HTTP/1.1 503", 0), 0u);  // the ninth viewer
    for (int fd : viewers) ::close(fd);
}

TEST_F(HttpTest, ControlsAreOffWithoutAToken) {
    start();
    const std::string r = httpExchange(port_, "POST /control/reload HTTP/1.1\r\nContent-Length: 0\r\n\r\n");
    EXPECT_EQ(r.rfind("HTTP/1.1 404", 0), 0u) << r;
    EXPECT_NE(r.find("http.control_token_file"), std::string::npos);
    EXPECT_TRUE(controls_.empty());
}

TEST_F(HttpTest, ControlsNeedTheTokenAndPost) {
    token_ = "s3cret-token-0123456789";
    start();
    auto post = [&](const std::string &path, const std::string &auth, const std::string &body) {
        return httpExchange(port_, "POST " + path + " HTTP/1.1\r\n" + auth + "Content-Length: " +
                                       std::to_string(body.size()) + "\r\n\r\n" + body);
    };
    EXPECT_EQ(post("/control/reload", "", "").rfind("HTTP/1.1 401", 0), 0u);
    EXPECT_EQ(post("/control/reload", "Authorization: Bearer s3cret-token-012345678\r\n", "")
                  .rfind("HTTP/1.1 401", 0), 0u);  // one character short
    EXPECT_EQ(post("/control/reload", "Authorization: Basic s3cret-token-0123456789\r\n", "")
                  .rfind("HTTP/1.1 401", 0), 0u);
    EXPECT_TRUE(controls_.empty());
    const std::string ok = post("/control/target", "Authorization: Bearer s3cret-token-0123456789\r\n", "mona.png");
    EXPECT_EQ(ok.rfind("HTTP/1.1 202 Accepted", 0), 0u) << ok;
    EXPECT_NE(ok.find("did target"), std::string::npos);
    ASSERT_EQ(controls_.size(), 1u);
    EXPECT_EQ(controls_[0], "target:mona.png");
    // GET on a control is refused: a link or an <img> on another page cannot trigger one.
    EXPECT_EQ(httpGet(port_, "/control/reload").rfind("HTTP/1.1 405", 0), 0u);
    // A body over 1 KiB is refused without reading it.
    const std::string big = post("/control/target", "Authorization: Bearer s3cret-token-0123456789\r\n",
                                 std::string(5000, 'x'));
    EXPECT_EQ(big.rfind("HTTP/1.1 413", 0), 0u) << big.substr(0, 60);
    EXPECT_EQ(controls_.size(), 1u);
}

TEST_F(HttpTest, AControlsBodyMayComeAfterItsHead) {
    token_ = "s3cret-token-0123456789";
    start();
    const int fd = ftd::testing::connectLocal(port_);
    ASSERT_GE(fd, 0);
    const std::string head = "POST /control/target HTTP/1.1\r\nAuthorization: Bearer s3cret-token-0123456789\r\n"
                             "Content-Length: 9\r\n\r\nport";
    ::send(fd, head.data(), head.size(), MSG_NOSIGNAL);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ::send(fd, "rait.jpg", 8, MSG_NOSIGNAL);  // one byte more than Content-Length: ignored
    std::string reply;
    char buf[512];
    for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) reply.append(buf, static_cast<std::size_t>(n));
    ::close(fd);
    EXPECT_EQ(reply.rfind("HTTP/1.1 202", 0), 0u) << reply;
    ASSERT_EQ(controls_.size(), 1u);
    EXPECT_EQ(controls_[0], "target:portrait.");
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
    start(1, false, 1);
    avatar_.publish("JPEG");
    const int viewer = ftd::testing::connectLocal(port_);
    const int idle = ftd::testing::connectLocal(port_);   // holds the other requests' slot
    const int idle2 = ftd::testing::connectLocal(port_);  // holds the operator's slot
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
    ::close(idle2);
}

// Viewers reconnecting in rounds: a stream's slot was held until its thread next tried to send,
// so most of the next round got 503.
TEST_F(HttpTest, AViewerLeavingFreesItsSlotAtOnce) {
    start(2, false, 2);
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
    EXPECT_EQ(r.error().message.rfind("http.bind: not-an-address: does not resolve (", 0), 0u)
        << r.error().message;
}

}  // namespace
