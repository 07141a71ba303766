#include "firmware/fap_outputs.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <sstream>

#include "drivers/files/file_io.hpp"

namespace ftd::firmware {

FapRecorder::FapRecorder(std::string path, double fps) : path_(std::move(path)) {
    sequence_.name = "ftd-puppet";
    sequence_.fps = fps;
}

void FapRecorder::add(const mpeg4::FapVector *faps) {
    const int n = static_cast<int>(sequence_.frames.size());
    if (faps) {
        sequence_.frames.push_back(mpeg4::toFapFrame(n, *faps));
    } else {
        mpeg4::FapFrame empty;
        empty.number = n;
        sequence_.frames.push_back(empty);
    }
}

Result<void> FapRecorder::close() {
    if (closed_ || sequence_.frames.empty()) return {};
    closed_ = true;
    std::ostringstream out;
    mpeg4::writeFap(out, sequence_);
    return drivers::writeFileAtomic(path_, out.str());
}

std::string encodeFapPacket(const FapPacket &p) {
    std::ostringstream o;
    o.precision(6);
    o << "FTDFAP1 " << p.sequence << " " << std::fixed << p.time << " " << p.state;
    for (double v : p.faps) o << " " << static_cast<long>(std::lround(v));
    return o.str();
}

std::optional<FapPacket> decodeFapPacket(const std::string &datagram) {
    std::istringstream in(datagram);
    std::string magic;
    FapPacket p;
    if (!(in >> magic) || magic != "FTDFAP1" || !(in >> p.sequence >> p.time >> p.state)) {
        return std::nullopt;
    }
    for (double &v : p.faps) {
        long x = 0;
        if (!(in >> x)) return std::nullopt;
        v = static_cast<double>(x);
    }
    std::string extra;
    if (in >> extra) return std::nullopt;
    return p;
}

Result<UdpFapSender> UdpFapSender::open(const std::string &hostPort) {
    const auto colon = hostPort.rfind(':');
    if (colon == std::string::npos) {
        return makeError(ErrorCode::InvalidArgument, "udp: expected HOST:PORT, got " + hostPort);
    }
    addrinfo hints{};
    hints.ai_family = AF_INET;
    hints.ai_socktype = SOCK_DGRAM;
    addrinfo *found = nullptr;
    const std::string host = hostPort.substr(0, colon), port = hostPort.substr(colon + 1);
    if (const int rc = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &found); rc != 0) {
        return makeError(ErrorCode::NotFound, "udp: " + hostPort + ": " + gai_strerror(rc));
    }
    UdpFapSender s;
    s.fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    const bool ok = s.fd_ >= 0 && ::connect(s.fd_, found->ai_addr, found->ai_addrlen) == 0;
    const int e = errno;
    ::freeaddrinfo(found);
    if (!ok) return makeError(ErrorCode::IoError, "udp: " + hostPort, e);
    return s;
}

UdpFapSender::UdpFapSender(UdpFapSender &&o) noexcept : fd_(o.fd_), failures_(o.failures_) {
    o.fd_ = -1;
}
UdpFapSender &UdpFapSender::operator=(UdpFapSender &&o) noexcept {
    if (this != &o) {
        if (fd_ >= 0) ::close(fd_);
        fd_ = o.fd_;
        failures_ = o.failures_;
        o.fd_ = -1;
    }
    return *this;
}
UdpFapSender::~UdpFapSender() {
    if (fd_ >= 0) ::close(fd_);
}

bool UdpFapSender::send(const FapPacket &packet) {
    const std::string d = encodeFapPacket(packet);
    // MSG_DONTWAIT: the output thread never blocks on the network.
    if (::send(fd_, d.data(), d.size(), MSG_DONTWAIT | MSG_NOSIGNAL) !=
        static_cast<ssize_t>(d.size())) {
        ++failures_;
        return false;
    }
    return true;
}

Result<UdpFapReceiver> UdpFapReceiver::open(int port) {
    UdpFapReceiver r;
    r.fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (r.fd_ < 0) return makeError(ErrorCode::IoError, "udp: socket", errno);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::bind(r.fd_, reinterpret_cast<sockaddr *>(&a), sizeof a) != 0) {
        return makeError(ErrorCode::IoError, "udp: bind 127.0.0.1:" + std::to_string(port), errno);
    }
    socklen_t len = sizeof a;
    ::getsockname(r.fd_, reinterpret_cast<sockaddr *>(&a), &len);
    r.port_ = ntohs(a.sin_port);
    return r;
}

UdpFapReceiver::UdpFapReceiver(UdpFapReceiver &&o) noexcept : fd_(o.fd_), port_(o.port_) {
    o.fd_ = -1;
}
UdpFapReceiver::~UdpFapReceiver() {
    if (fd_ >= 0) ::close(fd_);
}

std::optional<FapPacket> UdpFapReceiver::receive(int timeoutMs) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeoutMs) <= 0) return std::nullopt;
    char buf[2048];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) return std::nullopt;
    return decodeFapPacket(std::string(buf, static_cast<std::size_t>(n)));
}

}  // namespace ftd::firmware
