#pragma once
// The HTTP server's listening socket, apart from the server so `ftd-puppet --check` opens it
// exactly the way the running daemon does (and so finds what would stop the daemon at start:
// a name that does not resolve, an address this machine does not have, a port in use).
//
// openListener(): `bind` is an IPv4 or IPv6 literal ("127.0.0.1", "0.0.0.0", "::1", "::") or a
// host name ("localhost"), resolved with getaddrinfo (AI_PASSIVE); the first address that binds
// is used (for "localhost": 127.0.0.1 before ::1, as the resolver orders them). An IPv6 socket
// on "::" is dual-stack unless the system says otherwise (net.ipv6.bindv6only). port 0 takes
// any free port. SO_REUSEADDR is set (a restart finds its old port in TIME_WAIT).
// Ensures: a listening, close-on-exec socket; the caller owns the fd and closes it.
// Errors: InvalidArgument "http.bind: NAME: does not resolve (...)" or IoError
// "http: cannot listen on BIND:PORT: <strerror>" with its errno. Thread-safe.
#include <string>

#include "core/common/result.hpp"

namespace ftd::firmware {

Result<int> openListener(const std::string &bind, int port, int backlog = 16);

// The port a listening socket got (for port 0), or -1.
int listenerPort(int fd);

}  // namespace ftd::firmware
