#pragma once
// The FAP outputs: a .fap recorder (MPEG-4 FAP text file, core/mpeg4/fap_file.hpp) and a UDP FAP
// stream, so that one device can capture and another render.
//
// UDP datagram (one per frame, ASCII, one line, at most ~400 bytes):
//   FTDFAP1 <sequence> <capture time s> <state> <31 product FAP values in FAPU, kProductFaps order>
// A receiver (UdpFapReceiver) parses it back; anything else is ignored.
// Thread-safety: each object is used from one thread (the output thread; a receiver from its own).

#include <cstdint>
#include <optional>
#include <string>

#include "core/common/result.hpp"
#include "core/mpeg4/fap_file.hpp"

namespace ftd::firmware {

// Keeps the frames in memory (a few hundred bytes each) and writes the file atomically on
// close(), so the path never holds half a recording.
class FapRecorder {
  public:
    FapRecorder(std::string path, double fps);
    // `faps` null: a frame without FAPs (written with an empty mask).
    void add(const mpeg4::FapVector *faps);
    Result<void> close();  // writes the file; a no-op once closed or without frames
    std::int64_t frames() const { return static_cast<std::int64_t>(sequence_.frames.size()); }

  private:
    std::string path_;
    mpeg4::FapSequence sequence_;
    bool closed_ = false;
};

struct FapPacket {
    std::uint64_t sequence = 0;
    double time = 0.0;
    std::string state;
    mpeg4::FapVector faps{};
};
std::string encodeFapPacket(const FapPacket &packet);
std::optional<FapPacket> decodeFapPacket(const std::string &datagram);

class UdpFapSender {
  public:
    // HOST:PORT with an IPv4 host or a name resolved once here. IoError/InvalidArgument.
    static Result<UdpFapSender> open(const std::string &hostPort);
    UdpFapSender(UdpFapSender &&other) noexcept;
    UdpFapSender &operator=(UdpFapSender &&other) noexcept;
    ~UdpFapSender();
    // Best effort, like the stream it is: a failed send is counted, never fatal.
    bool send(const FapPacket &packet);
    std::uint64_t failures() const { return failures_; }

  private:
    UdpFapSender() = default;
    int fd_ = -1;
    std::uint64_t failures_ = 0;
};

// Listens on 127.0.0.1:port (0 = any; see port()) for FAP datagrams.
class UdpFapReceiver {
  public:
    static Result<UdpFapReceiver> open(int port);
    UdpFapReceiver(UdpFapReceiver &&other) noexcept;
    ~UdpFapReceiver();
    int port() const { return port_; }
    // The next valid packet within `timeoutMs`, or nullopt.
    std::optional<FapPacket> receive(int timeoutMs);

  private:
    UdpFapReceiver() = default;
    int fd_ = -1;
    int port_ = 0;
};

}  // namespace ftd::firmware
