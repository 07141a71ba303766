#pragma once
// HttpServer: the device's small web server, for the kiosk's operators on the local network.
// Routes (GET and HEAD, and POST for the controls; everything else is 404, or 405 for another
// method; a request head that takes longer than 5 s to arrive gets 408):
//   /             the status page (status_page.hpp): live avatar, camera preview, state, FAP bars
//   /screen       the avatar alone, full window, for a browser in kiosk mode (status_page.hpp)
//   /stream.mjpg  the avatar as MJPEG (multipart/x-mixed-replace), several viewers at once
//   /preview.mjpg the camera with the 32 FPs as MJPEG (404 when the preview is off)
//   /status.json  state, fps, latency, counters and FAPs (what the page polls)
//   /healthz      200 "ok" while the pipeline is alive, 503 with the reason otherwise
//   /metrics      Prometheus text format
//   POST /control/recalibrate, /control/reload, /control/target (body: a portrait's file name)
//                 the operator's controls, only when HttpContent::controlToken is set, and only
//                 with "Authorization: Bearer TOKEN" (compared in constant time; 401 otherwise,
//                 404 while the controls are off); bodies up to 1 KiB (413 beyond)
// It binds HttpSettings::bind (127.0.0.1 by default) and refuses requests longer than
// maxRequestBytes (431). The streams (/stream.mjpg, /preview.mjpg) have their own cap,
// maxStreams (503 "too many viewers" beyond it), apart from maxClients for everything else, so
// viewers never lock out the page, /status.json or the health checks; one more connection
// still is kept for the operator's /healthz and /metrics (anything else on it gets 503).
// Connections end cleanly: a finished answer is followed at once by the end of the stream (the
// client reading to EOF does not wait), and a refusal (400, 405, 408, 431, 503) is followed by
// reading and discarding what the client still sends (up to 4 MiB, for up to 2 s), so that the
// client sees the status rather than a reset. A stream viewer's slot is free the moment the
// viewer hangs up.
// One accept thread (which also does the discarding), one thread per connection (at most
// maxClients + 1).
// Thread-safety: start()/stop() from one thread; the content callbacks are called from the
// connection threads and must be thread-safe. Nothing throws across threads.

#include <poll.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "core/common/result.hpp"
#include "firmware/config.hpp"
#include "firmware/metrics.hpp"

namespace ftd::firmware {

// The latest JPEG of one stream, handed from the output thread to any number of viewers.
// Thread-safety: all calls from any thread.
class JpegChannel {
  public:
    void publish(std::string jpeg);
    // The same JPEG the video is given (shared, not copied). Requires non-null.
    void publish(std::shared_ptr<const std::string> jpeg);
    // Waits until a JPEG newer than `seen` is there (then updates `seen`), up to `timeout`, or
    // until close(). Null when none came.
    std::shared_ptr<const std::string> next(std::uint64_t &seen, std::chrono::milliseconds timeout);
    // The newest JPEG (null before the first) and, when asked, its sequence number for next().
    std::shared_ptr<const std::string> latest(std::uint64_t *sequence = nullptr) const;
    void close();
    // The viewers streaming this channel now (HttpServer counts them): the producer encodes a
    // channel's pictures only while it has one.
    int watchers() const noexcept { return watchers_.load(); }
    void watch(int delta) noexcept { watchers_ += delta; }

  private:
    mutable std::mutex mutex_;
    std::condition_variable changed_;
    std::shared_ptr<const std::string> jpeg_;
    std::uint64_t sequence_ = 0;
    bool closed_ = false;
    std::atomic<int> watchers_{0};
};

// The answer to an operator's control: an HTTP status (202 accepted, 400/404 a bad request,
// 409 busy, ...) and a one-line text.
struct ControlAnswer {
    int status = 202;
    std::string text;
};

struct HttpContent {
    std::function<std::string()> statusJson;
    std::function<std::pair<bool, std::string>()> health;  // (alive, reason)
    JpegChannel *avatar = nullptr;   // required
    JpegChannel *preview = nullptr;  // null: /preview.mjpg is 404
    // The operator's controls: off while controlToken is empty (or control is null). Called
    // with the action ("recalibrate", "reload", "target") and the request's body, from a
    // connection thread, after the token was checked.
    std::string controlToken;
    std::function<ControlAnswer(const std::string &action, const std::string &body)> control;
};

class HttpServer {
  public:
    // Binds and starts accepting. IoError naming the address when it cannot bind.
    static Result<std::unique_ptr<HttpServer>> start(const HttpSettings &settings,
                                                     HttpContent content, Metrics &metrics);
    ~HttpServer();  // stop()
    HttpServer(const HttpServer &) = delete;
    HttpServer &operator=(const HttpServer &) = delete;

    int port() const { return port_; }  // the bound port (useful with port 0)
    // Stops accepting, ends every connection (streams included) and joins the threads.
    void stop();

  private:
    HttpServer(const HttpSettings &settings, HttpContent content, Metrics &metrics)
        : settings_(settings), content_(std::move(content)), metrics_(metrics) {}
    struct Connection;
    void acceptLoop();
    void admit(int fd);
    void serve(Connection &c);
    void stream(Connection &c, JpegChannel &channel);
    void answerControl(int fd, const struct HttpRequest &request, const std::string &received);
    bool takeStreamSlot(Connection &c);
    // A 408's text: `what` did not arrive within http.request_timeout_ms, and the key that raises it.
    std::string timeoutText(const char *what) const;
    void reapFinished();
    bool releaseHungUpViewers();
    void linger(int fd);
    void serviceLingering(const ::pollfd *fds, std::size_t count);
    void wake();

    HttpSettings settings_;
    HttpContent content_;
    Metrics &metrics_;
    int listenFd_ = -1;
    int wakeFd_[2] = {-1, -1};  // a pipe that wakes the accept loop on stop()
    int port_ = 0;
    std::atomic<bool> stopping_{false};
    std::thread acceptThread_;

    struct Connection {
        int fd = -1;
        bool reserved = false;                // the operator's slot: /healthz and /metrics only
        std::thread thread;
        std::atomic<bool> streaming{false};  // in stream(): may be released on a hang-up
        std::atomic<bool> holdsStream{false};  // counted in streams_ (released with the slot)
        std::atomic<bool> released{false};   // its slot given back (once, by whoever first)
        std::atomic<bool> done{false};
    };
    void release(Connection &c);
    std::mutex connectionsMutex_;
    std::list<Connection> connections_;
    std::atomic<int> active_{0};   // connections admitted (reserved one aside)
    std::atomic<int> streams_{0};  // of them, viewers holding a stream slot
    std::atomic<bool> reservedBusy_{false};

    // Answered connections the accept thread drains until the client closes (accept thread only).
    struct Lingering {
        int fd = -1;
        std::chrono::steady_clock::time_point until;
        std::size_t drained = 0;
    };
    std::vector<Lingering> lingering_;
};

}  // namespace ftd::firmware
