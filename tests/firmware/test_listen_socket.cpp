// The HTTP server's listening socket (firmware/listen_socket.hpp): what `ftd-puppet --check`
// and the running daemon open alike.
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "firmware/listen_socket.hpp"

using namespace ftd;
using namespace ftd::firmware;

namespace {

TEST(ListenSocket, NamesAndBothFamiliesListen) {
    for (const char *bind : {"127.0.0.1", "localhost", "::1", "::", "0.0.0.0"}) {
        SCOPED_TRACE(bind);
        auto fd = openListener(bind, 0);
        ASSERT_TRUE(fd) << fd.error().message;
        EXPECT_GT(listenerPort(*fd), 0);
        ::close(*fd);
    }
}

TEST(ListenSocket, APortInUseSaysWhy) {
    auto first = openListener("127.0.0.1", 0);
    ASSERT_TRUE(first) << first.error().message;
    const int port = listenerPort(*first);
    auto second = openListener("127.0.0.1", port);
    ASSERT_FALSE(second);
    EXPECT_EQ(second.error().code, ErrorCode::IoError);
    EXPECT_EQ(second.error().errnoValue, EADDRINUSE);
    EXPECT_EQ(second.error().message,
              "http: cannot listen on 127.0.0.1:" + std::to_string(port) + ": Address already in use");
    ::close(*first);
}

TEST(ListenSocket, AnAddressThisMachineHasNotIsRefusedWithItsReason) {
    // 192.0.2.1 is TEST-NET-1 (RFC 5737): never a local address.
    auto r = openListener("192.0.2.1", 8080);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "http: cannot listen on 192.0.2.1:8080: Cannot assign requested address");
    auto v6 = openListener("2001:db8::1", 8080);
    ASSERT_FALSE(v6);
    EXPECT_EQ(v6.error().message, "http: cannot listen on [2001:db8::1]:8080: Cannot assign requested address");
}

TEST(ListenSocket, ANameThatDoesNotResolve) {
    // .invalid never resolves (RFC 6761); the resolver's own reason follows in brackets.
    auto r = openListener("kiosk.invalid", 8080);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
    EXPECT_EQ(r.error().message.rfind("http.bind: kiosk.invalid: does not resolve (", 0), 0u)
        << r.error().message;
    auto empty = openListener("", 8080);
    ASSERT_FALSE(empty);
    EXPECT_EQ(empty.error().message, "http.bind: expected an address or a host name, got \"\"");
}

}  // namespace
