#pragma once
// Frame: one picture from a FrameSource. A Frame is the only owner of the buffer it came in; the
// buffer goes back to its source when the Frame is destroyed or release()d, on whatever thread
// that happens. Holding a Frame after its source was stopped or destroyed is safe: the buffer
// stays mapped until the Frame lets go (it is simply not reused).
//
// Thread-safety: a Frame is not shared between threads (bgr() and grey() fill a cache), but it
// may be moved to another thread and destroyed there. Sources are safe against that.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "drivers/camera/convert.hpp"
#include "drivers/camera/pixel_format.hpp"

namespace ftd::drivers {

// The memory behind one frame. Sources derive from it; the destructor gives the buffer back (it
// must not throw and may run on any thread, after the source is gone).
class FrameBuffer {
  public:
    virtual ~FrameBuffer() = default;
    virtual const std::uint8_t *data() const noexcept = 0;
    virtual std::size_t capacity() const noexcept = 0;
    // NV12's UV plane when the source keeps it apart from the Y plane; null otherwise.
    virtual const std::uint8_t *uvPlane() const noexcept { return nullptr; }
    // A cv::Mat sharing (reference-counting) this memory, when the memory is a cv::Mat already;
    // an empty Mat otherwise. Lets BGR frames from files reach the consumer without a copy.
    virtual cv::Mat sharedMat() const { return {}; }
};

// What is known about one frame besides its pixels.
struct FrameInfo {
    std::uint64_t sequence = 0;             // the source's frame counter (see FrameSource)
    std::chrono::nanoseconds timestamp{0};  // capture time on the source's monotonic clock
    std::uint64_t dropped = 0;  // frames the source lost just before this one (sequence gap)
    PixelFormat pixelFormat = PixelFormat::Bgr24;
    int width = 0;
    int height = 0;
    std::size_t stride = 0;     // bytes per line of the first plane; 0 for MJPEG
    std::size_t bytesUsed = 0;  // valid bytes in the buffer
};

class Frame {
  public:
    Frame() = default;  // an empty frame (empty() is true)
    // Requires buffer to hold info.bytesUsed readable bytes; the Frame takes it over.
    Frame(FrameInfo info, std::unique_ptr<FrameBuffer> buffer) noexcept;
    ~Frame();
    Frame(Frame &&other) noexcept;
    Frame &operator=(Frame &&other) noexcept;
    Frame(const Frame &) = delete;
    Frame &operator=(const Frame &) = delete;

    // A frame over a BGR (CV_8UC3) or grey (CV_8UC1) image, sharing its pixels (no copy); the
    // image must not be written to afterwards. Other types or an empty image give an empty Frame.
    static Frame fromMat(const cv::Mat &image, std::uint64_t sequence,
                         std::chrono::nanoseconds timestamp);
    // A frame owning a copy of raw bytes; info.bytesUsed is set to bytes.size().
    static Frame fromBytes(FrameInfo info, std::vector<std::uint8_t> bytes);

    bool empty() const noexcept { return buffer_ == nullptr; }
    const FrameInfo &info() const noexcept { return info_; }
    std::uint64_t sequence() const noexcept { return info_.sequence; }
    std::chrono::nanoseconds timestamp() const noexcept { return info_.timestamp; }
    std::uint64_t dropped() const noexcept { return info_.dropped; }
    PixelFormat pixelFormat() const noexcept { return info_.pixelFormat; }
    cv::Size size() const noexcept { return {info_.width, info_.height}; }

    // The raw bytes; valid while this Frame holds its buffer (not after release()), null if empty.
    const std::uint8_t *data() const noexcept;
    ImageView view() const noexcept;

    // The picture as 8-bit BGR / grey, converted on first call and cached. The Mat owns or
    // shares reference-counted pixels: it stays valid after the Frame is released or destroyed.
    // Do not write to it (it may be the cached copy or the source's own image). ParseError for a
    // corrupt buffer (short YUYV, undecodable MJPEG); InvalidArgument for an empty frame.
    Result<cv::Mat> bgr() const;
    Result<cv::Mat> grey() const;

    // A deep copy holding no source buffer (so it costs the source nothing to keep).
    Frame clone() const;

    // Gives the buffer back now; the Frame becomes empty. Mats from bgr()/grey() stay valid.
    void release() noexcept;

    // For sources and decorators that lose frames: the count of frames lost before this one.
    void setDropped(std::uint64_t n) noexcept { info_.dropped = n; }

  private:
    FrameInfo info_;
    std::unique_ptr<FrameBuffer> buffer_;
    mutable cv::Mat bgr_, grey_;
};

}  // namespace ftd::drivers
