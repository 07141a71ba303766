#include "firmware/listen_socket.hpp"

#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace ftd::firmware {

Result<int> openListener(const std::string &bind, int port, int backlog) {
    const std::string where = (bind.find(':') != std::string::npos ? "[" + bind + "]" : bind) +
                              ":" + std::to_string(port);
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
    addrinfo *found = nullptr;
    const std::string service = std::to_string(port);
    if (bind.empty()) {
        return makeError(ErrorCode::InvalidArgument, "http.bind: expected an address or a host name, got \"\"");
    }
    if (const int rc = ::getaddrinfo(bind.c_str(), service.c_str(), &hints, &found); rc != 0) {
        return makeError(ErrorCode::InvalidArgument,
                         "http.bind: " + bind + ": does not resolve (" + ::gai_strerror(rc) + ")");
    }
    int lastErrno = 0;
    int fd = -1;
    for (const addrinfo *a = found; a != nullptr && fd < 0; a = a->ai_next) {
        fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
        if (fd < 0) {
            lastErrno = errno;
            continue;
        }
        const int one = 1;
        ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
        if (::bind(fd, a->ai_addr, a->ai_addrlen) != 0 || ::listen(fd, backlog) != 0) {
            lastErrno = errno;
            ::close(fd);
            fd = -1;
        }
    }
    ::freeaddrinfo(found);
    if (fd < 0) {
        return makeError(ErrorCode::IoError,
                         "http: cannot listen on " + where + ": " + std::strerror(lastErrno), lastErrno);
    }
    return fd;
}

int listenerPort(int fd) {
    sockaddr_storage addr{};
    socklen_t len = sizeof addr;
    if (::getsockname(fd, reinterpret_cast<sockaddr *>(&addr), &len) != 0) return -1;
    if (addr.ss_family == AF_INET) return ntohs(reinterpret_cast<sockaddr_in *>(&addr)->sin_port);
    if (addr.ss_family == AF_INET6) return ntohs(reinterpret_cast<sockaddr_in6 *>(&addr)->sin6_port);
    return -1;
}

}  // namespace ftd::firmware
