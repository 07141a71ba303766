#include "drivers/v4l2/v4l2_source.hpp"

#include <linux/videodev2.h>
#include <poll.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <mutex>
#include <optional>
#include <vector>

namespace ftd::drivers {

namespace {

using SteadyTime = std::chrono::steady_clock;

enum class SlotState { Free, Queued, Leased };

struct Slot {
    void *data = nullptr;
    std::size_t length = 0;
    SlotState state = SlotState::Free;
};

// One REQBUFS allocation, shared by the source and every frame leased from it, so that a frame
// can give its buffer back (or just unmap it) whenever it goes, whatever became of the source.
struct BufferSet {
    explicit BufferSet(std::shared_ptr<V4l2Device> d) : device(std::move(d)) {}
    ~BufferSet() {
        for (auto &s : slots)
            if (s.data != nullptr) device->munmap(s.data, s.length);
    }
    BufferSet(const BufferSet &) = delete;
    BufferSet &operator=(const BufferSet &) = delete;

    // Requires mutex held.
    int queueLocked(std::uint32_t index) {
        v4l2_buffer b{};
        b.index = index;
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        const int e = device->ioctl(VIDIOC_QBUF, &b);
        if (e == 0) slots[index].state = SlotState::Queued;
        return e;
    }

    void giveBack(std::uint32_t index) noexcept {
        std::lock_guard lock(mutex);
        Slot &slot = slots[index];
        slot.state = SlotState::Free;
        if (!current) {
            unmapLocked(slot);
            return;
        }
        // A failed QBUF (device gone) leaves the slot Free; start() queues Free slots again.
        if (streaming) queueLocked(index);
    }

    // The source lets go of this allocation: buffers nobody holds are unmapped now, held ones
    // when their frame goes.
    void retire() noexcept {
        std::lock_guard lock(mutex);
        current = false;
        streaming = false;
        for (auto &s : slots)
            if (s.state != SlotState::Leased) unmapLocked(s);
    }

    void unmapLocked(Slot &s) noexcept {
        if (s.data != nullptr) device->munmap(s.data, s.length);
        s.data = nullptr;
    }

    const std::shared_ptr<V4l2Device> device;
    std::mutex mutex;
    std::vector<Slot> slots;  // sized once, before any lease exists
    bool streaming = false;   // between STREAMON and STREAMOFF
    bool current = true;      // false once the source reallocated, closed or lost the device
};

class V4l2Lease final : public FrameBuffer {
  public:
    V4l2Lease(std::shared_ptr<BufferSet> set, std::uint32_t index)
        : set_(std::move(set)), index_(index) {}
    ~V4l2Lease() override { set_->giveBack(index_); }
    const std::uint8_t *data() const noexcept override {
        return static_cast<const std::uint8_t *>(set_->slots[index_].data);
    }
    std::size_t capacity() const noexcept override { return set_->slots[index_].length; }

  private:
    std::shared_ptr<BufferSet> set_;
    std::uint32_t index_;
};

std::string lower(std::string s) {
    for (auto &c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

}  // namespace

struct V4l2Source::Impl {
    std::shared_ptr<V4l2System> system;
    std::string device;  // as given: a path or a card name
    std::string path;    // the node in use
    std::shared_ptr<V4l2Device> dev;
    V4l2DeviceInfo info;
    std::shared_ptr<BufferSet> buffers;
    std::optional<SourceConfig> config;  // of the last successful configure()
    StreamFormat format;
    bool started = false;
    bool lost = false;           // unplugged since the last open
    bool kernelBuffers = false;  // the driver may still hold an allocation of ours
    std::uint64_t expectedSequence = 0;

    std::string label() const { return "v4l2 " + (path.empty() ? device : path); }

    Error err(ErrorCode code, const std::string &what, int e = 0) const {
        return makeError(code, label() + ": " + what, e);
    }

    // The usual meaning of an ioctl's errno for the caller.
    Error ioctlError(const char *call, int e) const {
        if (e == ENODEV) return err(ErrorCode::Disconnected, "device unplugged", e);
        if (e == EBUSY)
            return err(ErrorCode::Busy,
                       std::string(call) + ": busy (another program is capturing from it)", e);
        return err(ErrorCode::IoError, std::string(call) + " failed", e);
    }

    Result<void> checkCapture() const {
        if (info.multiplanarOnly)
            return err(ErrorCode::Unsupported,
                       "offers only the multi-planar capture API, which this driver does not use");
        if (!info.videoCapture)
            return err(ErrorCode::Unsupported, "not a video capture device (capabilities: " +
                                                   describeV4l2Capabilities(info.capabilities) +
                                                   ")");
        if (!info.streaming) return err(ErrorCode::Unsupported, "does not support mmap streaming");
        return {};
    }

    Result<void> openByPath(const std::string &p) {
        auto d = system->open(p);
        if (!d) return makeError(d.error().code, "v4l2 " + d.error().message, d.error().errnoValue);
        auto q = queryV4l2Device(**d, p);
        if (!q) {
            (*d)->close();
            return makeError(q.error().code, "v4l2 " + q.error().message, q.error().errnoValue);
        }
        dev = std::move(*d);
        info = std::move(*q);
        path = p;
        if (auto ok = checkCapture(); !ok) {
            closeDevice();
            return ok;
        }
        return {};
    }

    Result<void> openByCard() {
        std::string seen;
        for (const bool exact : {true, false}) {
            for (const auto &p : system->listDevices()) {
                auto d = system->open(p);
                if (!d) continue;
                auto q = queryV4l2Device(**d, p);
                (*d)->close();
                if (!q || !q->usable()) continue;
                if (exact && seen.find(p) == std::string::npos)
                    seen += (seen.empty() ? "" : ", ") + ("'" + q->card + "' at " + p);
                if (exact ? q->card == device : lower(q->card) == lower(device))
                    return openByPath(p);
            }
        }
        return makeError(ErrorCode::NotFound, "v4l2: no capture device with card name '" + device +
                                                  "' (found: " + (seen.empty() ? "none" : seen) +
                                                  ")");
    }

    Result<void> openDevice() {
        lost = false;
        if (!device.empty() && device.front() == '/') return openByPath(device);
        return openByCard();
    }

    // Gives up the current allocation: frames still held keep their buffers mapped.
    Result<void> freeBuffers() {
        if (buffers) {
            buffers->retire();
            buffers.reset();
            kernelBuffers = true;
        }
        if (!dev || !kernelBuffers) return {};
        v4l2_requestbuffers rb{};
        rb.count = 0;
        rb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        rb.memory = V4L2_MEMORY_MMAP;
        const int e = dev->ioctl(VIDIOC_REQBUFS, &rb);
        if (e == EBUSY)  // kept: the next configure() tries again
            return err(ErrorCode::Busy,
                       "frames of the previous configuration are still held and this kernel "
                       "cannot orphan them; release them before reconfiguring",
                       e);
        if (e != 0) return ioctlError("VIDIOC_REQBUFS(0)", e);
        kernelBuffers = false;
        return {};
    }

    void closeDevice() noexcept {
        if (buffers) buffers->retire();
        buffers.reset();
        if (dev) dev->close();
        dev.reset();
        kernelBuffers = false;  // closing the file frees the driver's queue
    }

    void markLost() noexcept {
        lost = true;
        started = false;
        closeDevice();
    }

    Result<void> setRate(double fps) {
        v4l2_streamparm parm{};
        parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (dev->ioctl(VIDIOC_G_PARM, &parm) != 0 ||
            !(parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
            format.fps = 0;  // the driver has no rate control; frames come as they come
            return {};
        }
        if (fps > 0) {
            parm.parm.capture.timeperframe.numerator = 1000;
            parm.parm.capture.timeperframe.denominator =
                static_cast<std::uint32_t>(std::lround(fps * 1000));
            const int e = dev->ioctl(VIDIOC_S_PARM, &parm);
            if (e == ENODEV || e == EBUSY) return ioctlError("VIDIOC_S_PARM", e);
        }
        const auto &t = parm.parm.capture.timeperframe;
        format.fps = t.numerator ? static_cast<double>(t.denominator) / t.numerator : 0.0;
        return {};
    }

    Result<void> allocate(int count) {
        v4l2_requestbuffers rb{};
        rb.count = static_cast<std::uint32_t>(count);
        rb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        rb.memory = V4L2_MEMORY_MMAP;
        if (const int e = dev->ioctl(VIDIOC_REQBUFS, &rb); e != 0) {
            if (e == EINVAL) return err(ErrorCode::Unsupported, "mmap streaming refused", e);
            return ioctlError("VIDIOC_REQBUFS", e);
        }
        if (rb.count == 0) return err(ErrorCode::IoError, "the driver gave no buffers");
        auto set = std::make_shared<BufferSet>(dev);
        set->slots.resize(rb.count);
        for (std::uint32_t i = 0; i < rb.count; ++i) {
            v4l2_buffer b{};
            b.index = i;
            b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
            b.memory = V4L2_MEMORY_MMAP;
            if (const int e = dev->ioctl(VIDIOC_QUERYBUF, &b); e != 0)
                return ioctlError("VIDIOC_QUERYBUF", e);
            int e = 0;
            void *p = dev->mmap(b.length, static_cast<off_t>(b.m.offset), e);
            if (p == nullptr) {
                if (e == ENODEV) return ioctlError("mmap", e);
                return err(ErrorCode::IoError, "mmap of buffer " + std::to_string(i) + " failed",
                           e);
            }
            set->slots[i].data = p;
            set->slots[i].length = b.length;
        }
        buffers = std::move(set);
        kernelBuffers = true;
        format.bufferCount = static_cast<int>(rb.count);
        return {};
    }

    Result<StreamFormat> configure(const SourceConfig &c) {
        auto r = configureDevice(c);
        if (!r && r.error().code == ErrorCode::Disconnected) markLost();
        return r;
    }

    Result<StreamFormat> configureDevice(const SourceConfig &c) {
        if (started)
            return err(ErrorCode::InvalidArgument, "configure() while streaming; stop() first");
        if (auto ok = c.validate(); !ok) return err(ErrorCode::InvalidArgument, ok.error().message);
        if (!dev) {
            if (auto ok = openDevice(); !ok) return ok.error();
        }
        if (auto ok = freeBuffers(); !ok) return ok.error();

        auto choice = chooseV4l2Format(info.formats, c);
        if (!choice) return err(choice.error().code, choice.error().message);

        v4l2_format f{};
        f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        f.fmt.pix.width = static_cast<std::uint32_t>(choice->width);
        f.fmt.pix.height = static_cast<std::uint32_t>(choice->height);
        f.fmt.pix.pixelformat = choice->fourcc;
        f.fmt.pix.field = V4L2_FIELD_NONE;
        if (const int e = dev->ioctl(VIDIOC_S_FMT, &f); e != 0) {
            if (e == EINVAL)
                return err(ErrorCode::Unsupported,
                           "VIDIOC_S_FMT refused " + std::string(toString(choice->pixelFormat)) +
                               " " + std::to_string(choice->width) + "x" +
                               std::to_string(choice->height),
                           e);
            return ioctlError("VIDIOC_S_FMT", e);
        }
        if (f.fmt.pix.pixelformat != choice->fourcc)
            return err(ErrorCode::Unsupported, "the driver replaced " +
                                                   std::string(toString(choice->pixelFormat)) +
                                                   " by " + fourccToString(f.fmt.pix.pixelformat));
        StreamFormat fmt;
        fmt.pixelFormat = choice->pixelFormat;
        fmt.width = static_cast<int>(f.fmt.pix.width);
        fmt.height = static_cast<int>(f.fmt.pix.height);
        if (fmt.width <= 0 || fmt.height <= 0)
            return err(ErrorCode::IoError, "the driver set an empty frame size");
        fmt.stride = isCompressed(fmt.pixelFormat)
                         ? 0
                         : std::max<std::size_t>(f.fmt.pix.bytesperline,
                                                 packedStride(fmt.pixelFormat, fmt.width));
        format = fmt;
        if (auto ok = setRate(choice->fps); !ok) return ok.error();
        if (auto ok = allocate(c.bufferCount); !ok) {
            (void)freeBuffers();
            return ok.error();
        }
        config = c;
        return format;
    }

    Result<void> start() {
        if (started) return {};
        if (lost || !dev || !buffers) {
            const bool wasLost = lost;
            auto r = configure(config.value_or(SourceConfig{}));
            if (!r) {
                const auto code = r.error().code;
                if (wasLost && (code == ErrorCode::NotFound || code == ErrorCode::Disconnected)) {
                    lost = true;
                    return err(ErrorCode::Disconnected,
                               "still unplugged (" + r.error().message + ")", r.error().errnoValue);
                }
                return r.error();
            }
        }
        int failed = 0;
        const char *call = "";
        {
            std::lock_guard lock(buffers->mutex);
            for (std::uint32_t i = 0; i < buffers->slots.size() && failed == 0; ++i) {
                if (buffers->slots[i].state != SlotState::Free) continue;
                failed = buffers->queueLocked(i);
                call = "VIDIOC_QBUF";
            }
            int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
            if (failed == 0) {
                failed = dev->ioctl(VIDIOC_STREAMON, &type);
                call = "VIDIOC_STREAMON";
            }
            if (failed == 0) {
                buffers->streaming = true;
            } else {
                dev->ioctl(VIDIOC_STREAMOFF, &type);  // takes back what was queued
                for (auto &sl : buffers->slots)
                    if (sl.state == SlotState::Queued) sl.state = SlotState::Free;
            }
        }
        if (failed != 0) {
            const Error error = ioctlError(call, failed);
            if (failed == ENODEV) markLost();
            return error;
        }
        started = true;
        expectedSequence = 0;  // drivers count from 0 after STREAMON
        return {};
    }

    void stop() noexcept {
        if (!started) return;
        started = false;
        if (!buffers) return;
        std::lock_guard lock(buffers->mutex);
        buffers->streaming = false;
        int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (dev) dev->ioctl(VIDIOC_STREAMOFF, &type);  // errors of a dying device do not matter
        // STREAMOFF hands every queued buffer back to us.
        for (auto &s : buffers->slots)
            if (s.state == SlotState::Queued) s.state = SlotState::Free;
    }

    Result<Frame> nextFrame(std::chrono::milliseconds timeout) {
        if (lost) return err(ErrorCode::Disconnected, "device unplugged (start() reopens it)");
        if (!started) return err(ErrorCode::InvalidArgument, "nextFrame() before start()");
        const auto deadline = SteadyTime::now() + timeout;
        std::uint64_t skipped = 0;
        std::string corrupt;
        bool pollError = false;
        for (;;) {
            v4l2_buffer b{};
            b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
            b.memory = V4L2_MEMORY_MMAP;
            int e;
            {
                std::lock_guard lock(buffers->mutex);
                e = dev->ioctl(VIDIOC_DQBUF, &b);
                if (e == 0 && b.index < buffers->slots.size())
                    buffers->slots[b.index].state = SlotState::Leased;
            }
            if (e == 0) {
                if (b.index >= buffers->slots.size())
                    return err(ErrorCode::IoError, "the driver returned buffer " +
                                                       std::to_string(b.index) + " of " +
                                                       std::to_string(buffers->slots.size()));
                const std::uint64_t seq = b.sequence;
                const std::uint64_t gap = seq > expectedSequence ? seq - expectedSequence : 0;
                expectedSequence = seq + 1;
                const Slot &slot = buffers->slots[b.index];
                std::size_t used = b.bytesused;
                if (used == 0 && !isCompressed(format.pixelFormat)) used = slot.length;
                const std::size_t need = minimumFrameBytes(format.pixelFormat, format.width,
                                                           format.height, format.stride);
                std::string why;
                if (b.flags & V4L2_BUF_FLAG_ERROR)
                    why = "the driver flagged the buffer as corrupt";
                else if (used > slot.length)
                    why = "bytesused " + std::to_string(used) + " exceeds the buffer (" +
                          std::to_string(slot.length) + ")";
                else if (used < std::max<std::size_t>(need, 1))
                    why = "short frame (" + std::to_string(used) + " of " + std::to_string(need) +
                          " bytes)";
                if (!why.empty()) {
                    buffers->giveBack(b.index);
                    skipped += gap + 1;
                    corrupt = why;
                    continue;
                }
                FrameInfo fi;
                fi.sequence = seq;
                fi.timestamp = std::chrono::seconds(b.timestamp.tv_sec) +
                               std::chrono::microseconds(b.timestamp.tv_usec);
                fi.dropped = gap + skipped;
                fi.pixelFormat = format.pixelFormat;
                fi.width = format.width;
                fi.height = format.height;
                fi.stride = format.stride;
                fi.bytesUsed = used;
                return Frame(fi, std::make_unique<V4l2Lease>(buffers, b.index));
            }
            if (e == ENODEV) {
                markLost();
                return err(ErrorCode::Disconnected, "device unplugged", e);
            }
            if (e != EAGAIN) return ioctlError("VIDIOC_DQBUF", e);
            if (pollError)
                return err(ErrorCode::IoError, "poll reports an error but no buffer is ready");
            const auto left =
                std::chrono::ceil<std::chrono::milliseconds>(deadline - SteadyTime::now());
            if (left.count() <= 0) {
                if (!corrupt.empty())
                    return err(ErrorCode::ParseError, "only corrupt frames for " +
                                                          std::to_string(timeout.count()) +
                                                          " ms (" + corrupt + ")");
                return err(ErrorCode::Timeout,
                           "no frame within " + std::to_string(timeout.count()) + " ms");
            }
            short revents = 0;
            if (const int pe = dev->poll(static_cast<int>(left.count()), revents); pe != 0)
                return err(ErrorCode::IoError, "poll failed", pe);
            // POLLERR comes with unplugging (DQBUF then says ENODEV) or a stopped queue.
            if (revents & POLLERR) pollError = true;
        }
    }
};

V4l2Source::V4l2Source(std::shared_ptr<V4l2System> system, std::string device)
    : impl_(std::make_unique<Impl>()) {
    impl_->system = std::move(system);
    impl_->device = std::move(device);
}

V4l2Source::~V4l2Source() {
    impl_->stop();
    impl_->closeDevice();
}

std::string V4l2Source::name() const {
    std::string n = "v4l2:" + (impl_->path.empty() ? impl_->device : impl_->path);
    if (!impl_->info.card.empty()) n += " (" + impl_->info.card + ")";
    return n;
}

Result<StreamFormat> V4l2Source::configure(const SourceConfig &config) {
    return impl_->configure(config);
}

Result<void> V4l2Source::start() {
    return impl_->start();
}

void V4l2Source::stop() noexcept {
    impl_->stop();
}

Result<Frame> V4l2Source::nextFrame(std::chrono::milliseconds timeout) {
    return impl_->nextFrame(timeout);
}

const V4l2DeviceInfo &V4l2Source::deviceInfo() const noexcept {
    return impl_->info;
}

}  // namespace ftd::drivers
