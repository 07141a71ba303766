#include "firmware/http_server.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <sstream>
#include <string_view>
#include <thread>

#include "firmware/http_request.hpp"
#include "firmware/listen_socket.hpp"
#include "firmware/status_page.hpp"

namespace ftd::firmware {
namespace {

// A stream waits for the next picture this long at most before it looks whether its viewer is
// still there: a viewer leaving an idle stream frees its slot within this.
constexpr auto kStreamWait = std::chrono::milliseconds(100);
// After a refusal (or any answer) what the client still sends is read and thrown away, up to
// these bounds, before the socket is closed: closing with unread bytes makes the kernel send a
// reset, which can destroy the answer before the client reads it.
constexpr std::size_t kDrainBytes = std::size_t{4} << 20;
constexpr auto kDrainTime = std::chrono::milliseconds(2000);
constexpr std::size_t kMaxLingering = 64;  // beyond this the oldest is closed at once
constexpr int kIoTimeoutMs = 3000;
constexpr const char *kBoundary = "ftdframe";

void setTimeouts(int fd) {
    timeval tv{kIoTimeoutMs / 1000, (kIoTimeoutMs % 1000) * 1000};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
}

bool sendAll(int fd, const char *data, std::size_t size) {
    while (size > 0) {
        const ssize_t n = ::send(fd, data, size, MSG_NOSIGNAL);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return false;
        data += n;
        size -= static_cast<std::size_t>(n);
    }
    return true;
}
bool sendAll(int fd, const std::string &s) { return sendAll(fd, s.data(), s.size()); }

// True when the peer has closed its side of the connection (or the socket failed).
bool hungUp(int fd) {
    pollfd p{fd, POLLRDHUP, 0};
    return ::poll(&p, 1, 0) > 0 && (p.revents & (POLLRDHUP | POLLHUP | POLLERR)) != 0;
}

// The operator's controls take a file name or nothing: a bigger body is refused unread.
constexpr long long kMaxControlBody = 1024;

const char *reasonOf(int code) {
    switch (code) {
        case 200: return "OK";
        case 202: return "Accepted";
        case 400: return "Bad Request";
        case 401: return "Unauthorized";
        case 404: return "Not Found";
        case 405: return "Method Not Allowed";
        case 409: return "Conflict";
        case 413: return "Payload Too Large";
        case 503: return "Service Unavailable";
        default: return code < 300 ? "OK" : code < 500 ? "Bad Request" : "Internal Server Error";
    }
}

// Equal in time independent of where they differ (the token must not be guessable byte by byte
// from answer times); only the length may show, and a token file holds a long one.
bool sameSecret(std::string_view a, std::string_view b) {
    unsigned char diff = a.size() == b.size() ? 0 : 1;
    const std::size_t n = std::max(a.size(), b.size());
    for (std::size_t i = 0; i < n; ++i) {
        const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
        const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
        diff |= static_cast<unsigned char>(x ^ y);
    }
    return diff == 0;
}

bool isStreamPath(const std::string &path) {
    return path == "/stream.mjpg" || path == "/preview.mjpg";
}

// How receiveUntil() ended.
enum class Received { Enough, TimedOut, Closed };

// Appends what the client sends to `into` until `enough()` is true, the client closes (or the
// socket fails, or stop() shuts it down), or `deadline` passes: the one receive loop of the
// request head and of a control's body.
template <typename Enough>
Received receiveUntil(int fd, std::chrono::steady_clock::time_point deadline, std::string &into, Enough enough) {
    char buf[1024];
    while (!enough()) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        pollfd p{fd, POLLIN, 0};
        const int ready = left.count() > 0 ? ::poll(&p, 1, static_cast<int>(left.count())) : 0;
        if (ready < 0 && errno == EINTR) continue;
        if (ready == 0) return Received::TimedOut;
        const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return Received::Closed;
        into.append(buf, static_cast<std::size_t>(n));
    }
    return Received::Enough;
}

std::string response(int code, const char *reason, const std::string &type,
                     const std::string &body, bool head, const char *extraHeaders = "") {
    std::ostringstream o;
    o << "HTTP/1.1 " << code << " " << reason << "\r\n" << extraHeaders << "Content-Type: " << type
      << "\r\nContent-Length: " << body.size()
      << "\r\nCache-Control: no-store\r\nConnection: close\r\nX-Content-Type-Options: nosniff\r\n\r\n";
    if (!head) o << body;
    return o.str();
}

}  // namespace

void JpegChannel::publish(std::string jpeg) {
    publish(std::make_shared<const std::string>(std::move(jpeg)));
}

void JpegChannel::publish(std::shared_ptr<const std::string> p) {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        jpeg_ = std::move(p);
        ++sequence_;
    }
    changed_.notify_all();
}

std::shared_ptr<const std::string> JpegChannel::next(std::uint64_t &seen,
                                                     std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait_for(lock, timeout, [&] { return closed_ || (jpeg_ && sequence_ != seen); });
    if (closed_ || !jpeg_ || sequence_ == seen) return nullptr;
    seen = sequence_;
    return jpeg_;
}

std::shared_ptr<const std::string> JpegChannel::latest(std::uint64_t *sequence) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (sequence) *sequence = sequence_;
    return jpeg_;
}

void JpegChannel::close() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        closed_ = true;
    }
    changed_.notify_all();
}

Result<std::unique_ptr<HttpServer>> HttpServer::start(const HttpSettings &settings,
                                                      HttpContent content, Metrics &metrics) {
    std::unique_ptr<HttpServer> s(new HttpServer(settings, std::move(content), metrics));
    auto fd = openListener(settings.bind, settings.port);
    if (!fd) return fd.error();
    s->listenFd_ = *fd;
    s->port_ = listenerPort(s->listenFd_);
    if (::pipe2(s->wakeFd_, O_CLOEXEC | O_NONBLOCK) != 0) return makeError(ErrorCode::IoError, "http: pipe", errno);
    s->acceptThread_ = std::thread([p = s.get()] {
        // Named so that top, perf and ftd_bench_firmware tell the page's cost from the pipeline's.
        pthread_setname_np(pthread_self(), "ftd-http");
        p->acceptLoop();
    });
    return s;
}

HttpServer::~HttpServer() {
    stop();
    for (int fd : {listenFd_, wakeFd_[0], wakeFd_[1]}) {
        if (fd >= 0) ::close(fd);
    }
}

void HttpServer::wake() {
    const char c = 'x';
    [[maybe_unused]] const ssize_t n = ::write(wakeFd_[1], &c, 1);  // full pipe: already woken
}

void HttpServer::stop() {
    if (stopping_.exchange(true)) return;
    if (wakeFd_[1] >= 0) wake();
    if (content_.avatar) content_.avatar->close();
    if (content_.preview) content_.preview->close();
    if (acceptThread_.joinable()) acceptThread_.join();
    std::lock_guard<std::mutex> lock(connectionsMutex_);
    for (Connection &c : connections_) ::shutdown(c.fd, SHUT_RDWR);
    for (Connection &c : connections_) {
        if (c.thread.joinable()) c.thread.join();
        ::close(c.fd);
    }
    connections_.clear();
    for (const Lingering &l : lingering_) ::close(l.fd);
    lingering_.clear();
}

void HttpServer::release(Connection &c) {
    if (c.released.exchange(true)) return;
    if (c.holdsStream) --streams_;
    if (c.reserved) {
        reservedBusy_ = false;
    } else {
        --active_;
    }
}

void HttpServer::reapFinished() {
    std::lock_guard<std::mutex> lock(connectionsMutex_);
    for (auto it = connections_.begin(); it != connections_.end();) {
        if (it->done) {
            it->thread.join();
            linger(it->fd);  // closed only after the join, so stop() never shuts a reused fd
            it = connections_.erase(it);
        } else {
            ++it;
        }
    }
}

bool HttpServer::releaseHungUpViewers() {
    // A viewer that closed its stream is gone even if its thread, waiting for the next picture,
    // has not noticed yet: its slot is free now (a viewer reconnecting would otherwise find its
    // own old connection still counted). Only streams: a plain request is answered at once.
    std::lock_guard<std::mutex> lock(connectionsMutex_);
    std::vector<pollfd> fds;
    std::vector<Connection *> who;
    for (Connection &c : connections_) {
        if (c.streaming && !c.released && !c.done) {
            fds.push_back({c.fd, POLLRDHUP, 0});
            who.push_back(&c);
        }
    }
    if (fds.empty() || ::poll(fds.data(), fds.size(), 0) <= 0) return false;
    bool any = false;
    for (std::size_t i = 0; i < fds.size(); ++i) {
        if ((fds[i].revents & (POLLRDHUP | POLLHUP | POLLERR)) == 0) continue;
        ::shutdown(who[i]->fd, SHUT_RDWR);  // its thread's next send fails and it ends
        release(*who[i]);
        any = true;
    }
    return any;
}

void HttpServer::linger(int fd) {
    ::shutdown(fd, SHUT_WR);
    if (lingering_.size() >= kMaxLingering) {
        ::close(lingering_.front().fd);
        lingering_.erase(lingering_.begin());
    }
    lingering_.push_back({fd, std::chrono::steady_clock::now() + kDrainTime, 0});
}

void HttpServer::serviceLingering(const pollfd *fds, std::size_t count) {
    const auto now = std::chrono::steady_clock::now();
    std::vector<Lingering> keep;
    for (std::size_t i = 0; i < lingering_.size(); ++i) {
        Lingering &l = lingering_[i];
        bool finished = now >= l.until;
        if (!finished && i < count && fds[i].revents != 0) {
            char buf[16384];
            while (true) {
                const ssize_t n = ::recv(l.fd, buf, sizeof buf, MSG_DONTWAIT);
                if (n > 0) {
                    l.drained += static_cast<std::size_t>(n);
                    if (l.drained > kDrainBytes) {
                        finished = true;
                        break;
                    }
                    continue;
                }
                if (n < 0 && errno == EINTR) continue;
                if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
                finished = true;  // the client closed (0), or the socket failed
                break;
            }
        }
        if (finished) {
            ::close(l.fd);
        } else {
            keep.push_back(l);
        }
    }
    lingering_.swap(keep);
}

void HttpServer::acceptLoop() {
    std::vector<pollfd> fds;
    while (!stopping_) {
        fds.assign({{listenFd_, POLLIN, 0}, {wakeFd_[0], POLLIN, 0}});
        int timeout = 1000;
        const auto now = std::chrono::steady_clock::now();
        for (const Lingering &l : lingering_) {
            fds.push_back({l.fd, POLLIN | POLLRDHUP, 0});
            const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(l.until - now).count();
            timeout = static_cast<int>(std::clamp<long long>(left + 1, 0, timeout));
        }
        const int n = ::poll(fds.data(), fds.size(), timeout);
        if (stopping_) break;
        if (fds[1].revents & POLLIN) {
            char b[256];
            while (::read(wakeFd_[0], b, sizeof b) > 0) {
            }
        }
        serviceLingering(fds.data() + 2, fds.size() - 2);
        reapFinished();
        if (n <= 0 || !(fds[0].revents & POLLIN)) continue;
        const int fd = ::accept4(listenFd_, nullptr, nullptr, SOCK_CLOEXEC);
        if (fd < 0) continue;
        admit(fd);
    }
}

bool HttpServer::takeStreamSlot(Connection &c) {
    // A viewer reconnecting may find its own old stream still counted: look for hang-ups first.
    if (streams_ >= settings_.maxStreams) releaseHungUpViewers();
    if (streams_.fetch_add(1) >= settings_.maxStreams) {
        --streams_;
        return false;
    }
    c.holdsStream = true;
    return true;
}

void HttpServer::admit(int fd) {
    setTimeouts(fd);
    // Streams hold at most maxStreams of these, so maxClients stay for everything else.
    const int capacity = settings_.maxClients + settings_.maxStreams;
    if (active_ >= capacity) releaseHungUpViewers();
    bool reserved = false;
    if (active_ >= capacity) {
        if (reservedBusy_.exchange(true)) {
            ++metrics_.httpRejected;
            // Small enough for the socket's buffer: this send does not wait for the client.
            sendAll(fd, response(503, "Service Unavailable", "text/plain", "too many connections\n", false));
            linger(fd);
            return;
        }
        reserved = true;
    } else {
        ++active_;
    }
    std::lock_guard<std::mutex> lock(connectionsMutex_);
    connections_.emplace_back();
    Connection &c = connections_.back();
    c.fd = fd;
    c.reserved = reserved;
    c.thread = std::thread([this, &c] {
        pthread_setname_np(pthread_self(), "ftd-http");
        serve(c);
        // The slot is free before the client can see the end: one that reads to EOF and at
        // once asks again (a health check after a stream) must find it free.
        release(c);
        ::shutdown(c.fd, SHUT_WR);  // the client reading to the end has it now
        c.done = true;
        wake();  // the accept loop reaps and closes it now, not at its next timeout
    });
}

void HttpServer::serve(Connection &c) {
    const int fd = c.fd;
    // The request head: received until parseHttpRequest() has an answer (http_request.hpp holds
    // the size limit and the request-line rules). Only the controls read a body (answerControl).
    const auto limit = static_cast<std::size_t>(settings_.maxRequestBytes);
    std::string received;
    HttpRequest request;
    // The whole head must arrive within http.request_timeout_ms: a per-recv timeout alone lets a
    // client that trickles a byte every few seconds hold one of the few connections for hours.
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::milliseconds(settings_.requestTimeoutMs);
    const Received got = receiveUntil(fd, deadline, received, [&] {
        request = parseHttpRequest(received, limit);
        return request.outcome != HttpOutcome::NeedMore;
    });
    if (got == Received::Closed) return;  // closed, timed out, or shut down by stop()
    if (got == Received::TimedOut) {
        ++metrics_.httpRejected;
        sendAll(fd, response(408, "Request Timeout", "text/plain", timeoutText("request head") + "\n", false));
        return;
    }
    switch (request.outcome) {
        case HttpOutcome::TooLarge:
            ++metrics_.httpRejected;
            sendAll(fd, response(431, "Request Header Fields Too Large", "text/plain",
                                 "request too large\n", false));
            return;
        case HttpOutcome::BadRequest:
            ++metrics_.httpRejected;
            sendAll(fd, response(400, "Bad Request", "text/plain", "bad request\n", false));
            return;
        case HttpOutcome::MethodNotAllowed:
            ++metrics_.httpRequests;
            sendAll(fd, response(405, "Method Not Allowed", "text/plain", "GET, HEAD or POST only\n", false));
            return;
        case HttpOutcome::NeedMore:  // not after the loop
        case HttpOutcome::Ok:
            break;
    }
    const bool head = request.head();
    const std::string &path = request.path;
    const bool control = path.rfind("/control/", 0) == 0;
    if (request.post() != control && !c.reserved) {
        ++metrics_.httpRequests;
        sendAll(fd, response(405, "Method Not Allowed", "text/plain",
                             control ? "POST only\n" : "GET or HEAD only\n", head,
                             control ? "Allow: POST\r\n" : "Allow: GET, HEAD\r\n"));
        return;
    }
    if (c.reserved && path != "/healthz" && path != "/metrics") {
        ++metrics_.httpRejected;
        sendAll(fd, response(503, "Service Unavailable", "text/plain", "too many connections\n", head));
        return;
    }
    ++metrics_.httpRequests;
    if (path == "/") {
        sendAll(fd, response(200, "OK", "text/html; charset=utf-8", statusPageHtml(), head));
    } else if (path == "/status.json") {
        sendAll(fd, response(200, "OK", "application/json", content_.statusJson(), head));
    } else if (path == "/metrics") {
        sendAll(fd, response(200, "OK", "text/plain; version=0.0.4", metrics_.prometheus(), head));
    } else if (path == "/healthz") {
        const auto [alive, why] = content_.health();
        sendAll(fd, alive ? response(200, "OK", "text/plain", "ok " + why + "\n", head)
                          : response(503, "Service Unavailable", "text/plain", why + "\n", head));
    } else if (path == "/screen") {
        sendAll(fd, response(200, "OK", "text/html; charset=utf-8", screenPageHtml(), head));
    } else if (isStreamPath(path) && (path == "/stream.mjpg" ? content_.avatar : content_.preview)) {
        JpegChannel &channel = path == "/stream.mjpg" ? *content_.avatar : *content_.preview;
        if (head) {
            sendAll(fd, response(200, "OK", "multipart/x-mixed-replace", "", true));
        } else if (!takeStreamSlot(c)) {
            ++metrics_.httpRejected;
            sendAll(fd, response(503, "Service Unavailable", "text/plain",
                                 "too many viewers (http.max_streams)\n", false, "Retry-After: 2\r\n"));
        } else {
            stream(c, channel);
        }
    } else if (control) {
        answerControl(fd, request, received);
    } else {
        sendAll(fd, response(404, "Not Found", "text/plain", "not found\n", head));
    }
}

std::string HttpServer::timeoutText(const char *what) const {
    return std::string(what) + " not complete within " + std::to_string(settings_.requestTimeoutMs) +
           " ms (http.request_timeout_ms raises the limit)";
}

void HttpServer::answerControl(int fd, const HttpRequest &request, const std::string &received) {
    auto answer = [&](int code, const std::string &text, const char *extra = "") {
        sendAll(fd, response(code, reasonOf(code), "text/plain", text + "\n", false, extra));
    };
    if (content_.controlToken.empty() || !content_.control) {
        answer(404, "the controls are off (http.control_token_file)");
        return;
    }
    if (request.contentLength > kMaxControlBody) {
        ++metrics_.httpRejected;
        answer(413, "a control's body is at most " + std::to_string(kMaxControlBody) + " bytes");
        return;
    }
    // The body: what came with the head, then the rest, within http.request_timeout_ms.
    std::string body = received.substr(std::min(received.size(), request.headBytes));
    const auto want = static_cast<std::size_t>(std::max(0LL, request.contentLength));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(settings_.requestTimeoutMs);
    const Received got = receiveUntil(fd, deadline, body, [&] { return body.size() >= want; });
    if (got == Received::Closed) return;
    if (got == Received::TimedOut) {
        ++metrics_.httpRejected;
        answer(408, timeoutText("control's body"));
        return;
    }
    body.resize(std::min(body.size(), want));
    const std::string_view given = request.authorization;
    const bool bearer = given.rfind("Bearer ", 0) == 0;
    if (!sameSecret(bearer ? given.substr(7) : std::string_view(), content_.controlToken)) {
        ++metrics_.httpRejected;
        // A wrong token costs its sender time: guessing stays slow even from many connections.
        std::this_thread::sleep_for(std::chrono::milliseconds(250));
        answer(401, "a control needs the operator's token (Authorization: Bearer TOKEN)",
               "WWW-Authenticate: Bearer realm=\"ftd-puppet\"\r\n");
        return;
    }
    const std::string action = request.path.substr(std::string("/control/").size());
    ControlAnswer a;
    try {
        a = content_.control(action, body);
    } catch (const std::exception &e) {
        a = {500, std::string("control failed: ") + e.what()};
    }
    answer(a.status, a.text);
}

void HttpServer::stream(Connection &c, JpegChannel &channel) {
    const int fd = c.fd;
    c.streaming = true;
    ++metrics_.streamClients;
    channel.watch(1);
    std::string headers = std::string("HTTP/1.1 200 OK\r\nContent-Type: multipart/x-mixed-replace; "
                                      "boundary=") +
                          kBoundary + "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n";
    bool ok = sendAll(fd, headers);
    std::uint64_t seen = 0;
    // A viewer joining while the pipeline is idle (source lost) gets the last picture at once.
    auto jpeg = channel.latest(&seen);
    while (ok && !stopping_ && !hungUp(fd)) {
        if (jpeg) {
            std::ostringstream part;
            part << "--" << kBoundary << "\r\nContent-Type: image/jpeg\r\nContent-Length: "
                 << jpeg->size() << "\r\n\r\n";
            ok = sendAll(fd, part.str()) && sendAll(fd, *jpeg) && sendAll(fd, "\r\n", 2);
            if (ok) ++metrics_.streamFramesSent;
        }
        jpeg = channel.next(seen, kStreamWait);
    }
    channel.watch(-1);
    --metrics_.streamClients;
}

}  // namespace ftd::firmware
