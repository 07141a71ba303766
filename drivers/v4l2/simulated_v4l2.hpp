#pragma once
// A simulated V4L2 camera behind the V4l2Device / V4l2System interfaces, for tests, benchmarks
// and demos on machines without a camera. It follows the kernel's single-planar mmap streaming
// semantics (videobuf2 as used by uvcvideo), so that V4l2Source runs unchanged:
//
//  - VIDIOC_QUERYCAP, ENUM_FMT, ENUM_FRAMESIZES (discrete or stepwise), ENUM_FRAMEINTERVALS;
//  - G/S/TRY_FMT adjust to the nearest offered size and fall back to the first format for an
//    unknown fourcc (as drivers do: TRY/S_FMT never fail for an unknown format); S_FMT and
//    REQBUFS give EBUSY while another file owns the buffer queue or while streaming;
//  - G/S_PARM with V4L2_CAP_TIMEPERFRAME, the nearest offered rate;
//  - REQBUFS (MMAP only), QUERYBUF, mmap/munmap, QBUF, DQBUF (EAGAIN when no buffer is done: the
//    node is always open non-blocking), STREAMON (sequence restarts at 0), STREAMOFF (every
//    buffer back to the application); REQBUFS(0) orphans mapped buffers (Linux >= 5.0) or, with
//    orphanBuffers = false, fails with EBUSY as older kernels did;
//  - poll: POLLERR when not streaming, POLLIN when a buffer is done;
//  - unplug(): the node disappears (open gives ENOENT), every call on an open file gives ENODEV
//    and poll POLLERR|POLLHUP; mappings stay readable until munmap, as with the kernel.
//
// The "sensor" is capture(): one frame time. It fills the oldest queued buffer with a test
// scene encoded in the negotiated format (YUYV, NV12, GREY, BGR24, BGRX32 or MJPEG) or, when no
// buffer is queued, drops the frame while the sequence number still advances, as hardware does.
// With autoCapture (the default), poll() captures at once when a buffer is queued, so streaming
// needs no producer thread; tests switch it off to control timing.
//
// Thread-safety: everything is thread-safe; capture(), unplug() and replug() may be called from a
// test thread while a source streams on another.

#include <linux/videodev2.h>

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "drivers/v4l2/v4l2_device.hpp"
#include "drivers/v4l2/v4l2_query.hpp"

namespace ftd::drivers {

struct SimFormatSpec {
    std::uint32_t fourcc = V4L2_PIX_FMT_YUYV;
    std::string description;
    std::vector<std::pair<int, int>> sizes;  // discrete sizes
    std::optional<V4l2SizeRange> range;      // used when sizes is empty
    std::vector<double> fps = {30, 15};      // offered at every size, fastest first
};

struct SimCameraSpec {
    std::string driver = "ftd-sim";
    std::string card = "FTD Simulated Camera";
    std::string busInfo = "platform:ftd-sim";
    std::uint32_t deviceCaps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
    bool notV4l2 = false;  // a node that answers QUERYCAP with ENOTTY
    std::vector<SimFormatSpec> formats = defaultFormats();
    std::size_t strideAlign = 1;  // bytesperline rounded up to a multiple of this
    std::uint32_t maxBuffers = 32;
    bool exclusiveOpen = false;  // a second open() fails with EBUSY
    bool orphanBuffers = true;   // REQBUFS(0) with mapped buffers succeeds (else EBUSY)
    bool autoCapture = true;     // poll() captures a frame at once when a buffer is queued

    // YUYV (320x240, 640x480 @30/15; 1280x720 @10/5), MJPEG (320x240, 640x480, 1280x720 @30/15),
    // NV12 (320x240, 640x480 @30/15), GREY (640x480 @30): what a typical USB webcam offers.
    static std::vector<SimFormatSpec> defaultFormats();
};

// The test scene for frame `sequence`: smooth colour gradients (so chroma subsampling costs
// little) and a white square whose position moves with the sequence number.
cv::Mat simulatedScene(cv::Size size, std::uint64_t sequence);

// Encodes a BGR image in a V4L2 format with the given bytes per line; the bytes a frame uses.
// Used by the simulated sensor and by the conversion benchmarks.
std::vector<std::uint8_t> encodeForV4l2(const cv::Mat &bgr, std::uint32_t fourcc,
                                        std::size_t bytesPerLine);

enum class SimFault {
    ErrorFlag,   // the next frame carries V4L2_BUF_FLAG_ERROR
    ShortFrame,  // the next frame's bytesused is a third of the image size
    BadJpeg,     // the next frame's payload is not a JPEG (any format)
};

class SimV4l2Device;
class SimV4l2System;

class SimV4l2Camera : public std::enable_shared_from_this<SimV4l2Camera> {
  public:
    explicit SimV4l2Camera(SimCameraSpec spec);

    // One frame time of the sensor. True when a buffer was filled; false when the frame was
    // dropped (no buffer queued: the sequence number still advances) or nothing streams.
    bool capture();
    void unplug();
    void replug();
    void injectFault(SimFault fault);  // applies to the next frame that fills a buffer
    void setAutoCapture(bool on);

    struct Stats {
        int opens = 0;      // successful open() calls
        int openFiles = 0;  // files open now
        int qbufs = 0, dqbufs = 0, streamOns = 0, streamOffs = 0;
        std::size_t liveMappings = 0;  // mmaps not yet unmapped (any generation)
        std::uint32_t allocated = 0, queued = 0, done = 0;
        bool streaming = false;
        bool present = true;
        std::uint64_t captured = 0;  // frames that filled a buffer
        std::uint64_t droppedByHardware = 0;
    };
    Stats stats() const;
    v4l2_pix_format currentFormat() const;
    double currentFps() const;
    // The scene frame `sequence` shows at the current format's size.
    cv::Mat expectedScene(std::uint64_t sequence) const;
    const SimCameraSpec &spec() const { return spec_; }

  private:
    friend class SimV4l2Device;
    friend class SimV4l2System;
    struct Buffer {
        std::shared_ptr<std::vector<std::uint8_t>> memory;
        enum class State { Dequeued, Queued, Done } state = State::Dequeued;
        std::uint32_t bytesUsed = 0, flags = 0, sequence = 0;
        timeval timestamp{};
        int mapped = 0;
    };

    // The calls of SimV4l2Device, with the file's identity: a number and the generation it
    // was opened in (a replugged camera is a new generation; older files get ENODEV).
    Result<std::pair<int, std::uint64_t>> openFile();  // file number and generation
    void closeFile(int file, std::uint64_t generation);
    int ioctl(int file, std::uint64_t generation, unsigned long request, void *arg);
    std::shared_ptr<std::vector<std::uint8_t>> map(int file, std::uint64_t generation,
                                                   std::size_t length, off_t offset, int &error);
    void unmapped(std::shared_ptr<std::vector<std::uint8_t>> memory);
    int poll(int file, std::uint64_t generation, int timeoutMs, short &revents);

    // Requires mutex_ held.
    bool captureLocked();
    void adjustFormat(v4l2_pix_format &pix) const;
    const SimFormatSpec *findFormat(std::uint32_t fourcc) const;
    bool sizeOffered(const SimFormatSpec &f, int w, int h) const;
    double nearestFps(double want) const;
    void freeBuffers();
    void resetState();

    const SimCameraSpec spec_;
    mutable std::mutex mutex_;
    std::condition_variable changed_;
    bool present_ = true;
    std::uint64_t generation_ = 1;
    int nextFile_ = 1;
    int owner_ = 0;  // file owning the buffer queue; 0 none
    v4l2_pix_format format_{};
    double fps_ = 0;
    std::vector<Buffer> buffers_;
    std::deque<std::uint32_t> queued_, done_;
    bool streaming_ = false;
    bool autoCapture_;
    std::uint32_t sequence_ = 0;
    std::optional<SimFault> fault_;
    Stats stats_;
};

class SimV4l2System final : public V4l2System {
  public:
    // Adds a node; its path shows in listDevices(). Returns the camera for test control.
    std::shared_ptr<SimV4l2Camera> addCamera(const std::string &path, SimCameraSpec spec = {});
    std::shared_ptr<SimV4l2Camera> camera(const std::string &path) const;

    Result<std::shared_ptr<V4l2Device>> open(const std::string &path) override;
    std::vector<std::string> listDevices() override;

  private:
    mutable std::mutex mutex_;
    std::map<std::string, std::shared_ptr<SimV4l2Camera>> cameras_;
};

}  // namespace ftd::drivers
