#pragma once
// FrameSource: anything that delivers camera frames — a V4L2 device, a libcamera camera, a replayed
// clip (the fake camera) or a fault-injecting decorator around any of them. All follow one
// life cycle, so the device and the tests run the same code:
//
//   configure(config)  -> the StreamFormat chosen (may differ from the request: nearest size/fps)
//   start()            -> frames begin to arrive (configures with defaults if not configured)
//   nextFrame(timeout) -> one Frame, or Timeout (stall), Disconnected (unplugged; end of a clip),
//                         and the caller decides whether to retry (stop(), then start() again)
//   stop()             -> no more frames; frames still held remain valid
//
// Sequence numbers count the frames a source produced in one start()..stop() run (V4L2 restarts
// them at 0 after start()); a gap between two consecutive frames is reported as Frame::dropped().
//
// Thread-safety: a source is driven from one thread at a time (configure/start/stop/nextFrame must
// not run concurrently). Frames may be released on any thread, also after stop() and after the
// source is destroyed. No call throws; errors come back as Result.

#include <chrono>
#include <string>

#include "core/common/result.hpp"
#include "drivers/camera/frame.hpp"
#include "drivers/camera/pixel_format.hpp"

namespace ftd::drivers {

class FrameSource {
  public:
    virtual ~FrameSource() = default;  // stops the source

    // Short human-readable identity for logs and errors, e.g. "v4l2:/dev/video0 (HD Webcam)".
    virtual std::string name() const = 0;

    // Requires: not started. Opens the device if needed and negotiates the format. Errors:
    // NotFound (no such device or clip), Busy (used by another program), Unsupported (no format
    // the source can convert, or the one requested is not offered), InvalidArgument (bad config).
    virtual Result<StreamFormat> configure(const SourceConfig &config) = 0;

    // Starts streaming; a no-op when started. After Disconnected it reopens the device (and
    // returns Disconnected while the device is still absent).
    virtual Result<void> start() = 0;

    // Stops streaming; a no-op when stopped. Never fails: errors of a dying device are ignored.
    virtual void stop() noexcept = 0;

    // Waits up to `timeout` for the next frame. Timeout when none arrived (retrying may help),
    // Disconnected when the device went away or a clip ended (see endOfStream()),
    // InvalidArgument when not started.
    virtual Result<Frame> nextFrame(std::chrono::milliseconds timeout) = 0;

    // True once a finite source (a clip without loop) has delivered its last frame, so that a
    // Disconnected from nextFrame() means "done", not "unplugged".
    virtual bool endOfStream() const noexcept { return false; }
};

}  // namespace ftd::drivers
