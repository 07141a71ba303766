#pragma once
// V4l2Source: live capture from a V4L2 video node (USB webcams through uvcvideo, and any driver
// offering single-planar capture with mmap streaming).
//
// configure() opens the node (by path, or by the card name QUERYCAP reports), checks it is a
// streaming capture node, negotiates format/size (S_FMT) and rate (S_PARM), allocates N mmap
// buffers (REQBUFS, QUERYBUF, mmap). start() queues them and STREAMON; nextFrame() polls with the
// timeout and DQBUFs; the Frame's destructor QBUFs its buffer again. Dropped frames are found
// from gaps in the driver's sequence numbers; buffers the driver flags as errors, or that are
// shorter than the format needs, are re-queued and counted as dropped. An unplugged device
// (ENODEV) gives Disconnected; start() then reopens it (Disconnected while it is still absent).
//
// Frames that outlive stop() or the source keep their buffer mapped until released (the
// kernel keeps orphaned buffers since Linux 5.0; on older kernels reconfiguring while frames are
// held gives Busy). Thread-safety: see FrameSource.

#include <chrono>
#include <memory>
#include <string>

#include "drivers/camera/frame_source.hpp"
#include "drivers/v4l2/v4l2_device.hpp"
#include "drivers/v4l2/v4l2_query.hpp"

namespace ftd::drivers {

class V4l2Source final : public FrameSource {
  public:
    // `device`: a path ("/dev/video0"; anything starting with '/') or a card name, matched
    // exactly, then case-insensitively, against the usable capture nodes of `system`.
    V4l2Source(std::shared_ptr<V4l2System> system, std::string device);
    ~V4l2Source() override;
    V4l2Source(const V4l2Source &) = delete;
    V4l2Source &operator=(const V4l2Source &) = delete;

    std::string name() const override;
    Result<StreamFormat> configure(const SourceConfig &config) override;
    Result<void> start() override;
    void stop() noexcept override;
    Result<Frame> nextFrame(std::chrono::milliseconds timeout) override;

    // What QUERYCAP and the enumeration said at the last open; empty before configure().
    const V4l2DeviceInfo &deviceInfo() const noexcept;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace ftd::drivers
