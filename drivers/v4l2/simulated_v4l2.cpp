#include "drivers/v4l2/simulated_v4l2.hpp"

#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace ftd::drivers {

namespace {

constexpr off_t kOffsetStep = 1 << 20;  // buffer i is mapped at offset i * kOffsetStep

void copyName(std::uint8_t *dst, std::size_t n, const std::string &s) {
    std::memset(dst, 0, n);
    std::memcpy(dst, s.data(), std::min(n - 1, s.size()));
}

std::size_t alignUp(std::size_t v, std::size_t a) {
    return a <= 1 ? v : (v + a - 1) / a * a;
}

std::uint8_t clip(int v) {
    return static_cast<std::uint8_t>(std::clamp(v, 0, 255));
}

int nearestStep(int want, int lo, int hi, int step) {
    step = std::max(step, 1);
    want = std::clamp(want, lo, hi);
    const int k = static_cast<int>(std::lround(static_cast<double>(want - lo) / step));
    return std::min(hi, lo + k * step);
}

}  // namespace

std::vector<SimFormatSpec> SimCameraSpec::defaultFormats() {
    return {
        {V4L2_PIX_FMT_YUYV, "YUYV 4:2:2", {{320, 240}, {640, 480}}, std::nullopt, {30, 15}},
        {V4L2_PIX_FMT_MJPEG,
         "Motion-JPEG",
         {{320, 240}, {640, 480}, {1280, 720}},
         std::nullopt,
         {30, 15}},
        {V4L2_PIX_FMT_NV12, "Y/UV 4:2:0", {{320, 240}, {640, 480}}, std::nullopt, {30, 15}},
        {V4L2_PIX_FMT_GREY, "8-bit Greyscale", {{640, 480}}, std::nullopt, {30}},
        // Listed last so that it does not shadow YUYV's 30 fps sizes above.
        {V4L2_PIX_FMT_YUYV, "YUYV 4:2:2", {{1280, 720}}, std::nullopt, {10, 5}},
    };
}

cv::Mat simulatedScene(cv::Size size, std::uint64_t sequence) {
    cv::Mat img(size, CV_8UC3);
    for (int y = 0; y < size.height; ++y) {
        auto *row = img.ptr<cv::Vec3b>(y);
        for (int x = 0; x < size.width; ++x) {
            row[x] = cv::Vec3b(static_cast<std::uint8_t>(40 + 170 * x / std::max(1, size.width)),
                               static_cast<std::uint8_t>(40 + 170 * y / std::max(1, size.height)),
                               static_cast<std::uint8_t>(120));
        }
    }
    const int side = std::max(4, size.height / 6) & ~1;
    const int span = std::max(1, size.width - side);
    const int x0 = static_cast<int>((sequence * 8) % static_cast<std::uint64_t>(span)) & ~1;
    const int y0 = (size.height - side) / 2 & ~1;
    cv::rectangle(img, cv::Rect(x0, y0, side, side), cv::Scalar(235, 235, 235), cv::FILLED);
    return img;
}

std::vector<std::uint8_t> encodeForV4l2(const cv::Mat &bgr, std::uint32_t fourcc, std::size_t bpl) {
    const int w = bgr.cols, h = bgr.rows;
    const auto H = static_cast<std::size_t>(h);
    std::vector<std::uint8_t> out;
    auto rows = [&](const cv::Mat &m, std::size_t lineBytes) {
        out.assign(bpl * H, 0);
        for (int y = 0; y < h; ++y)
            std::memcpy(out.data() + bpl * static_cast<std::size_t>(y), m.ptr(y), lineBytes);
    };
    switch (fourcc) {
        case V4L2_PIX_FMT_BGR24:
            rows(bgr, 3 * static_cast<std::size_t>(w));
            break;
        case V4L2_PIX_FMT_XBGR32: {
            cv::Mat bgra;
            cv::cvtColor(bgr, bgra, cv::COLOR_BGR2BGRA);
            rows(bgra, 4 * static_cast<std::size_t>(w));
            break;
        }
        case V4L2_PIX_FMT_GREY: {
            cv::Mat g;
            cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
            rows(g, static_cast<std::size_t>(w));
            break;
        }
        case V4L2_PIX_FMT_YUYV: {
            // BT.601 studio range, the inverse of what OpenCV's YUV2BGR_YUYV applies.
            out.assign(bpl * H, 0);
            for (int y = 0; y < h; ++y) {
                const auto *src = bgr.ptr<cv::Vec3b>(y);
                std::uint8_t *dst = out.data() + bpl * static_cast<std::size_t>(y);
                for (int x = 0; x + 1 < w; x += 2) {
                    int yy[2];
                    int r = 0, g = 0, b = 0;
                    for (int k = 0; k < 2; ++k) {
                        const cv::Vec3b p = src[x + k];
                        yy[k] = ((66 * p[2] + 129 * p[1] + 25 * p[0] + 128) >> 8) + 16;
                        b += p[0];
                        g += p[1];
                        r += p[2];
                    }
                    b /= 2;
                    g /= 2;
                    r /= 2;
                    const int u = ((-38 * r - 74 * g + 112 * b + 128) >> 8) + 128;
                    const int v = ((112 * r - 94 * g - 18 * b + 128) >> 8) + 128;
                    dst[2 * x + 0] = clip(yy[0]);
                    dst[2 * x + 1] = clip(u);
                    dst[2 * x + 2] = clip(yy[1]);
                    dst[2 * x + 3] = clip(v);
                }
            }
            break;
        }
        case V4L2_PIX_FMT_NV12: {
            cv::Mat i420;
            cv::cvtColor(bgr, i420, cv::COLOR_BGR2YUV_I420);  // Y, then U, then V planes
            out.assign(bpl * (H + H / 2), 0);
            const std::uint8_t *yp = i420.data;
            const std::uint8_t *up = yp + static_cast<std::size_t>(w) * H;
            const std::uint8_t *vp = up + static_cast<std::size_t>(w / 2) * (H / 2);
            for (std::size_t y = 0; y < H; ++y)
                std::memcpy(out.data() + bpl * y, yp + static_cast<std::size_t>(w) * y,
                            static_cast<std::size_t>(w));
            for (std::size_t y = 0; y < H / 2; ++y) {
                std::uint8_t *dst = out.data() + bpl * (H + y);
                for (int x = 0; x < w / 2; ++x) {
                    dst[2 * x] =
                        up[static_cast<std::size_t>(w / 2) * y + static_cast<std::size_t>(x)];
                    dst[2 * x + 1] =
                        vp[static_cast<std::size_t>(w / 2) * y + static_cast<std::size_t>(x)];
                }
            }
            break;
        }
        case V4L2_PIX_FMT_MJPEG:
        case V4L2_PIX_FMT_JPEG:
            cv::imencode(".jpg", bgr, out, {cv::IMWRITE_JPEG_QUALITY, 90});
            break;
        default:
            out.assign(bpl * H, 0x80);
            break;
    }
    return out;
}

// One open file of a simulated node.
class SimV4l2Device final : public V4l2Device {
  public:
    SimV4l2Device(std::shared_ptr<SimV4l2Camera> cam, int file, std::uint64_t generation)
        : cam_(std::move(cam)), file_(file), generation_(generation) {}
    ~SimV4l2Device() override {
        close();
        std::lock_guard lock(mutex_);
        for (auto &m : mappings_) cam_->unmapped(std::move(m.second));
        mappings_.clear();
    }

    int ioctl(unsigned long request, void *arg) noexcept override {
        if (closed()) return EBADF;
        return cam_->ioctl(file_, generation_, request, arg);
    }
    void *mmap(std::size_t length, off_t offset, int &error) noexcept override {
        if (closed()) {
            error = EBADF;
            return nullptr;
        }
        auto mem = cam_->map(file_, generation_, length, offset, error);
        if (!mem) return nullptr;
        void *p = mem->data();
        std::lock_guard lock(mutex_);
        mappings_.emplace(p, std::move(mem));
        return p;
    }
    int munmap(void *address, std::size_t) noexcept override {
        std::shared_ptr<std::vector<std::uint8_t>> mem;
        {
            std::lock_guard lock(mutex_);
            const auto it = mappings_.find(address);
            if (it == mappings_.end()) return EINVAL;
            mem = std::move(it->second);
            mappings_.erase(it);
        }
        cam_->unmapped(std::move(mem));
        return 0;
    }
    int poll(int timeoutMs, short &revents) noexcept override {
        if (closed()) return EBADF;
        return cam_->poll(file_, generation_, timeoutMs, revents);
    }
    void close() noexcept override {
        bool was;
        {
            std::lock_guard lock(mutex_);
            was = closed_;
            closed_ = true;
        }
        if (!was) cam_->closeFile(file_, generation_);
    }

  private:
    bool closed() {
        std::lock_guard lock(mutex_);
        return closed_;
    }
    const std::shared_ptr<SimV4l2Camera> cam_;
    const int file_;
    const std::uint64_t generation_;
    std::mutex mutex_;
    bool closed_ = false;
    std::multimap<void *, std::shared_ptr<std::vector<std::uint8_t>>> mappings_;
};

SimV4l2Camera::SimV4l2Camera(SimCameraSpec spec)
    : spec_(std::move(spec)), autoCapture_(spec_.autoCapture) {
    resetState();
}

void SimV4l2Camera::resetState() {
    owner_ = 0;
    streaming_ = false;
    buffers_.clear();
    queued_.clear();
    done_.clear();
    sequence_ = 0;
    format_ = {};
    if (!spec_.formats.empty()) {
        const auto &f = spec_.formats.front();
        format_.pixelformat = f.fourcc;
        if (!f.sizes.empty()) {
            format_.width = static_cast<std::uint32_t>(f.sizes.front().first);
            format_.height = static_cast<std::uint32_t>(f.sizes.front().second);
        } else if (f.range) {
            format_.width = static_cast<std::uint32_t>(f.range->minWidth);
            format_.height = static_cast<std::uint32_t>(f.range->minHeight);
        }
    }
    adjustFormat(format_);
    fps_ = nearestFps(30);
}

Result<std::pair<int, std::uint64_t>> SimV4l2Camera::openFile() {
    std::lock_guard lock(mutex_);
    if (!present_) return makeError(ErrorCode::NotFound, "no such video device", ENOENT);
    if (spec_.exclusiveOpen && stats_.openFiles > 0)
        return makeError(ErrorCode::Busy, "busy (used by another program)", EBUSY);
    ++stats_.opens;
    ++stats_.openFiles;
    return std::make_pair(nextFile_++, generation_);
}

void SimV4l2Camera::closeFile(int file, std::uint64_t generation) {
    std::lock_guard lock(mutex_);
    if (generation != generation_) return;  // a file of an unplugged device: nothing left
    --stats_.openFiles;
    if (owner_ == file) {
        // Closing the owner releases the queue; mapped buffers live on until unmapped.
        streaming_ = false;
        freeBuffers();
        owner_ = 0;
        changed_.notify_all();
    }
}

void SimV4l2Camera::freeBuffers() {
    buffers_.clear();
    queued_.clear();
    done_.clear();
}

const SimFormatSpec *SimV4l2Camera::findFormat(std::uint32_t fourcc) const {
    for (const auto &f : spec_.formats)
        if (f.fourcc == fourcc) return &f;
    return nullptr;
}

bool SimV4l2Camera::sizeOffered(const SimFormatSpec &f, int w, int h) const {
    for (const auto &g : spec_.formats) {
        if (g.fourcc != f.fourcc) continue;
        for (const auto &s : g.sizes)
            if (s.first == w && s.second == h) return true;
        if (g.sizes.empty() && g.range && w >= g.range->minWidth && w <= g.range->maxWidth &&
            h >= g.range->minHeight && h <= g.range->maxHeight)
            return true;
    }
    return false;
}

void SimV4l2Camera::adjustFormat(v4l2_pix_format &pix) const {
    const SimFormatSpec *f = findFormat(pix.pixelformat);
    if (f == nullptr && !spec_.formats.empty()) f = &spec_.formats.front();
    if (f == nullptr) return;
    pix.pixelformat = f->fourcc;
    // Nearest size over every entry of this fourcc (a format may be listed in several entries).
    long best = -1;
    int bw = 0, bh = 0;
    for (const auto &g : spec_.formats) {
        if (g.fourcc != f->fourcc) continue;
        for (const auto &s : g.sizes) {
            const long d = std::labs(s.first - static_cast<int>(pix.width)) +
                           std::labs(s.second - static_cast<int>(pix.height));
            if (best < 0 || d < best) {
                best = d;
                bw = s.first;
                bh = s.second;
            }
        }
        if (g.sizes.empty() && g.range) {
            const int w = nearestStep(static_cast<int>(pix.width), g.range->minWidth,
                                      g.range->maxWidth, g.range->stepWidth);
            const int h = nearestStep(static_cast<int>(pix.height), g.range->minHeight,
                                      g.range->maxHeight, g.range->stepHeight);
            const long d = std::labs(w - static_cast<int>(pix.width)) +
                           std::labs(h - static_cast<int>(pix.height));
            if (best < 0 || d < best) {
                best = d;
                bw = w;
                bh = h;
            }
        }
    }
    pix.width = static_cast<std::uint32_t>(bw);
    pix.height = static_cast<std::uint32_t>(bh);
    pix.field = V4L2_FIELD_NONE;
    const auto w = static_cast<std::size_t>(bw), h = static_cast<std::size_t>(bh);
    switch (pix.pixelformat) {
        case V4L2_PIX_FMT_MJPEG:
        case V4L2_PIX_FMT_JPEG:
            pix.bytesperline = 0;
            pix.sizeimage = static_cast<std::uint32_t>(w * h * 2);
            pix.colorspace = V4L2_COLORSPACE_JPEG;
            break;
        default: {
            std::size_t bpp = 2;
            if (pix.pixelformat == V4L2_PIX_FMT_GREY || pix.pixelformat == V4L2_PIX_FMT_NV12)
                bpp = 1;
            if (pix.pixelformat == V4L2_PIX_FMT_BGR24) bpp = 3;
            if (pix.pixelformat == V4L2_PIX_FMT_XBGR32) bpp = 4;
            const std::size_t bpl = alignUp(w * bpp, spec_.strideAlign);
            pix.bytesperline = static_cast<std::uint32_t>(bpl);
            pix.sizeimage = static_cast<std::uint32_t>(
                pix.pixelformat == V4L2_PIX_FMT_NV12 ? bpl * (h + h / 2) : bpl * h);
            pix.colorspace = V4L2_COLORSPACE_SRGB;
        }
    }
}

double SimV4l2Camera::nearestFps(double want) const {
    double best = 0;
    for (const auto &g : spec_.formats) {
        if (g.fourcc != format_.pixelformat ||
            !sizeOffered(g, static_cast<int>(format_.width), static_cast<int>(format_.height)))
            continue;
        bool hasSize = false;
        for (const auto &s : g.sizes)
            hasSize |= s.first == static_cast<int>(format_.width) &&
                       s.second == static_cast<int>(format_.height);
        if (!hasSize && !g.sizes.empty()) continue;
        for (double f : g.fps)
            if (best == 0 || std::fabs(f - want) < std::fabs(best - want)) best = f;
    }
    return best;
}

int SimV4l2Camera::ioctl(int file, std::uint64_t generation, unsigned long request, void *arg) {
    std::lock_guard lock(mutex_);
    if (generation != generation_ || !present_) return ENODEV;
    const bool capture = (spec_.deviceCaps & V4L2_CAP_VIDEO_CAPTURE) != 0;
    auto notOwner = [&] { return owner_ != 0 && owner_ != file; };
    switch (request) {
        case VIDIOC_QUERYCAP: {
            if (spec_.notV4l2) return ENOTTY;
            auto *c = static_cast<v4l2_capability *>(arg);
            std::memset(c, 0, sizeof *c);
            copyName(c->driver, sizeof c->driver, spec_.driver);
            copyName(c->card, sizeof c->card, spec_.card);
            copyName(c->bus_info, sizeof c->bus_info, spec_.busInfo);
            c->version = (6u << 16) | (1u << 8);
            c->device_caps = spec_.deviceCaps;
            c->capabilities = spec_.deviceCaps | V4L2_CAP_DEVICE_CAPS;
            return 0;
        }
        case VIDIOC_ENUM_FMT: {
            auto *d = static_cast<v4l2_fmtdesc *>(arg);
            if (!capture || d->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
            // Each fourcc once, in the order of first appearance.
            std::vector<const SimFormatSpec *> unique;
            for (const auto &f : spec_.formats) {
                if (std::none_of(unique.begin(), unique.end(),
                                 [&](const SimFormatSpec *u) { return u->fourcc == f.fourcc; }))
                    unique.push_back(&f);
            }
            if (d->index >= unique.size()) return EINVAL;
            const auto *f = unique[d->index];
            const std::uint32_t index = d->index, type = d->type;
            std::memset(d, 0, sizeof *d);
            d->index = index;
            d->type = type;
            d->pixelformat = f->fourcc;
            d->flags = f->fourcc == V4L2_PIX_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0;
            copyName(d->description, sizeof d->description,
                     f->description.empty() ? fourccToString(f->fourcc) : f->description);
            return 0;
        }
        case VIDIOC_ENUM_FRAMESIZES: {
            auto *s = static_cast<v4l2_frmsizeenum *>(arg);
            if (!capture || findFormat(s->pixel_format) == nullptr) return EINVAL;
            std::vector<std::pair<int, int>> sizes;
            std::optional<V4l2SizeRange> range;
            for (const auto &g : spec_.formats) {
                if (g.fourcc != s->pixel_format) continue;
                sizes.insert(sizes.end(), g.sizes.begin(), g.sizes.end());
                if (g.sizes.empty() && g.range) range = g.range;
            }
            if (sizes.empty() && range) {
                if (s->index != 0) return EINVAL;
                s->type = V4L2_FRMSIZE_TYPE_STEPWISE;
                s->stepwise.min_width = static_cast<std::uint32_t>(range->minWidth);
                s->stepwise.max_width = static_cast<std::uint32_t>(range->maxWidth);
                s->stepwise.step_width = static_cast<std::uint32_t>(range->stepWidth);
                s->stepwise.min_height = static_cast<std::uint32_t>(range->minHeight);
                s->stepwise.max_height = static_cast<std::uint32_t>(range->maxHeight);
                s->stepwise.step_height = static_cast<std::uint32_t>(range->stepHeight);
                return 0;
            }
            if (s->index >= sizes.size()) return EINVAL;
            s->type = V4L2_FRMSIZE_TYPE_DISCRETE;
            s->discrete.width = static_cast<std::uint32_t>(sizes[s->index].first);
            s->discrete.height = static_cast<std::uint32_t>(sizes[s->index].second);
            return 0;
        }
        case VIDIOC_ENUM_FRAMEINTERVALS: {
            auto *iv = static_cast<v4l2_frmivalenum *>(arg);
            if (!capture) return EINVAL;
            std::vector<double> rates;
            for (const auto &g : spec_.formats) {
                if (g.fourcc != iv->pixel_format) continue;
                bool has = false;
                for (const auto &s : g.sizes)
                    has |= s.first == static_cast<int>(iv->width) &&
                           s.second == static_cast<int>(iv->height);
                if (g.sizes.empty() && g.range)
                    has = sizeOffered(g, static_cast<int>(iv->width), static_cast<int>(iv->height));
                if (has) rates.insert(rates.end(), g.fps.begin(), g.fps.end());
            }
            if (iv->index >= rates.size()) return EINVAL;
            iv->type = V4L2_FRMIVAL_TYPE_DISCRETE;
            iv->discrete.numerator = 1000;
            iv->discrete.denominator =
                static_cast<std::uint32_t>(std::lround(rates[iv->index] * 1000));
            return 0;
        }
        case VIDIOC_G_FMT:
        case VIDIOC_TRY_FMT:
        case VIDIOC_S_FMT: {
            auto *f = static_cast<v4l2_format *>(arg);
            if (!capture || f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
            if (request == VIDIOC_G_FMT) {
                f->fmt.pix = format_;
                return 0;
            }
            v4l2_pix_format pix = f->fmt.pix;
            adjustFormat(pix);
            if (request == VIDIOC_S_FMT) {
                if (notOwner() || streaming_ || !buffers_.empty()) return EBUSY;
                format_ = pix;
                fps_ = nearestFps(fps_ > 0 ? fps_ : 30);
            }
            f->fmt.pix = pix;
            return 0;
        }
        case VIDIOC_G_PARM:
        case VIDIOC_S_PARM: {
            auto *p = static_cast<v4l2_streamparm *>(arg);
            if (!capture || p->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
            if (request == VIDIOC_S_PARM) {
                if (streaming_ || notOwner()) return EBUSY;
                const auto &t = p->parm.capture.timeperframe;
                if (t.numerator != 0 && t.denominator != 0)
                    fps_ = nearestFps(static_cast<double>(t.denominator) / t.numerator);
            }
            std::memset(&p->parm, 0, sizeof p->parm);
            p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
            p->parm.capture.timeperframe.numerator = 1000;
            p->parm.capture.timeperframe.denominator =
                static_cast<std::uint32_t>(std::lround(fps_ * 1000));
            p->parm.capture.readbuffers = 0;
            return 0;
        }
        case VIDIOC_REQBUFS: {
            auto *rb = static_cast<v4l2_requestbuffers *>(arg);
            if (!capture || rb->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
            if (rb->memory != V4L2_MEMORY_MMAP) return EINVAL;
            if (notOwner() || streaming_) return EBUSY;
            rb->capabilities = V4L2_BUF_CAP_SUPPORTS_MMAP |
                               (spec_.orphanBuffers ? V4L2_BUF_CAP_SUPPORTS_ORPHANED_BUFS : 0);
            if (!spec_.orphanBuffers && std::any_of(buffers_.begin(), buffers_.end(),
                                                    [](const Buffer &b) { return b.mapped > 0; }))
                return EBUSY;
            freeBuffers();
            if (rb->count == 0) {
                owner_ = 0;
                return 0;
            }
            const std::uint32_t n = std::clamp<std::uint32_t>(rb->count, 2, spec_.maxBuffers);
            buffers_.resize(n);
            for (auto &b : buffers_)
                b.memory = std::make_shared<std::vector<std::uint8_t>>(format_.sizeimage, 0);
            rb->count = n;
            owner_ = file;
            return 0;
        }
        case VIDIOC_QUERYBUF:
        case VIDIOC_QBUF:
        case VIDIOC_DQBUF: {
            auto *b = static_cast<v4l2_buffer *>(arg);
            if (!capture || b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
            if (request != VIDIOC_QUERYBUF && notOwner()) return EBUSY;
            if (b->memory != V4L2_MEMORY_MMAP && request != VIDIOC_QUERYBUF) return EINVAL;
            auto fill = [&](std::uint32_t index) {
                const Buffer &buf = buffers_[index];
                std::memset(b, 0, sizeof *b);
                b->index = index;
                b->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
                b->memory = V4L2_MEMORY_MMAP;
                b->length = static_cast<std::uint32_t>(buf.memory->size());
                b->m.offset = static_cast<std::uint32_t>(index * kOffsetStep);
                b->bytesused = buf.bytesUsed;
                b->field = V4L2_FIELD_NONE;
                b->flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | buf.flags;
                if (buf.mapped > 0) b->flags |= V4L2_BUF_FLAG_MAPPED;
                if (buf.state == Buffer::State::Queued) b->flags |= V4L2_BUF_FLAG_QUEUED;
                if (buf.state == Buffer::State::Done) b->flags |= V4L2_BUF_FLAG_DONE;
                b->sequence = buf.sequence;
                b->timestamp = buf.timestamp;
            };
            if (request == VIDIOC_QUERYBUF) {
                if (b->index >= buffers_.size()) return EINVAL;
                fill(b->index);
                return 0;
            }
            if (request == VIDIOC_QBUF) {
                if (b->index >= buffers_.size()) return EINVAL;
                Buffer &buf = buffers_[b->index];
                if (buf.state != Buffer::State::Dequeued) return EINVAL;
                buf.state = Buffer::State::Queued;
                buf.flags = 0;
                queued_.push_back(b->index);
                ++stats_.qbufs;
                changed_.notify_all();  // a poll() with autoCapture may now capture
                fill(b->index);
                return 0;
            }
            if (!streaming_) return EINVAL;
            if (done_.empty()) return EAGAIN;
            const std::uint32_t index = done_.front();
            done_.pop_front();
            buffers_[index].state = Buffer::State::Dequeued;
            ++stats_.dqbufs;
            fill(index);
            b->flags &= ~static_cast<std::uint32_t>(V4L2_BUF_FLAG_DONE);
            return 0;
        }
        case VIDIOC_STREAMON:
        case VIDIOC_STREAMOFF: {
            const int *type = static_cast<const int *>(arg);
            if (!capture || *type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
            if (notOwner()) return EBUSY;
            if (request == VIDIOC_STREAMON) {
                if (buffers_.empty()) return EINVAL;
                if (streaming_) return 0;
                streaming_ = true;
                sequence_ = 0;
                ++stats_.streamOns;
                return 0;
            }
            streaming_ = false;
            for (auto &b : buffers_) b.state = Buffer::State::Dequeued;
            queued_.clear();
            done_.clear();
            ++stats_.streamOffs;
            changed_.notify_all();
            return 0;
        }
        default:
            return ENOTTY;
    }
}

std::shared_ptr<std::vector<std::uint8_t>> SimV4l2Camera::map(int, std::uint64_t generation,
                                                              std::size_t length, off_t offset,
                                                              int &error) {
    std::lock_guard lock(mutex_);
    if (generation != generation_ || !present_) {
        error = ENODEV;
        return nullptr;
    }
    const auto index = static_cast<std::size_t>(offset / kOffsetStep);
    if (offset % kOffsetStep != 0 || index >= buffers_.size() ||
        length > buffers_[index].memory->size() || length == 0) {
        error = EINVAL;
        return nullptr;
    }
    ++buffers_[index].mapped;
    ++stats_.liveMappings;
    error = 0;
    return buffers_[index].memory;
}

void SimV4l2Camera::unmapped(std::shared_ptr<std::vector<std::uint8_t>> memory) {
    std::lock_guard lock(mutex_);
    for (auto &b : buffers_)
        if (b.memory == memory && b.mapped > 0) --b.mapped;
    if (stats_.liveMappings > 0) --stats_.liveMappings;
}

int SimV4l2Camera::poll(int file, std::uint64_t generation, int timeoutMs, short &revents) {
    std::unique_lock lock(mutex_);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeoutMs);
    for (;;) {
        revents = 0;
        if (generation != generation_ || !present_) {
            revents = POLLERR | POLLHUP;
            return 0;
        }
        if (!streaming_ || owner_ != file) {
            revents = POLLERR;
            return 0;
        }
        if (done_.empty() && autoCapture_ && !queued_.empty()) captureLocked();
        if (!done_.empty()) {
            revents = POLLIN | POLLRDNORM;
            return 0;
        }
        if (timeoutMs >= 0 && changed_.wait_until(lock, deadline) == std::cv_status::timeout) {
            if (!done_.empty()) continue;
            return 0;
        }
        if (timeoutMs < 0) changed_.wait(lock);
    }
}

bool SimV4l2Camera::capture() {
    std::lock_guard lock(mutex_);
    return captureLocked();
}

bool SimV4l2Camera::captureLocked() {
    if (!present_ || !streaming_) return false;
    const std::uint32_t seq = sequence_++;
    if (queued_.empty()) {
        ++stats_.droppedByHardware;
        return false;
    }
    const std::uint32_t index = queued_.front();
    queued_.pop_front();
    Buffer &buf = buffers_[index];
    std::vector<std::uint8_t> bytes;
    const auto fault = fault_;
    fault_.reset();
    if (fault == SimFault::BadJpeg) {
        bytes.assign(std::min<std::size_t>(1000, buf.memory->size()), 0xab);
    } else {
        const cv::Mat scene = simulatedScene(
            {static_cast<int>(format_.width), static_cast<int>(format_.height)}, seq);
        bytes = encodeForV4l2(scene, format_.pixelformat, format_.bytesperline);
    }
    const std::size_t n = std::min(bytes.size(), buf.memory->size());
    std::memcpy(buf.memory->data(), bytes.data(), n);
    buf.bytesUsed = static_cast<std::uint32_t>(n);
    if (fault == SimFault::ShortFrame) buf.bytesUsed = static_cast<std::uint32_t>(n / 3);
    buf.flags = fault == SimFault::ErrorFlag ? V4L2_BUF_FLAG_ERROR : 0;
    buf.sequence = seq;
    // Time stamps as a sensor running at the configured rate would give them.
    const double period = fps_ > 0 ? 1.0 / fps_ : 1.0 / 30;
    const auto t =
        std::chrono::seconds(100) + std::chrono::duration_cast<std::chrono::microseconds>(
                                        std::chrono::duration<double>(period * seq));
    buf.timestamp.tv_sec = static_cast<time_t>(t.count() / 1000000);
    buf.timestamp.tv_usec = static_cast<suseconds_t>(t.count() % 1000000);
    buf.state = Buffer::State::Done;
    done_.push_back(index);
    ++stats_.captured;
    changed_.notify_all();
    return true;
}

void SimV4l2Camera::unplug() {
    std::lock_guard lock(mutex_);
    if (!present_) return;
    present_ = false;
    ++generation_;  // open files now belong to a device that is gone
    stats_.openFiles = 0;
    resetState();
    changed_.notify_all();
}

void SimV4l2Camera::replug() {
    std::lock_guard lock(mutex_);
    if (present_) return;
    present_ = true;
    resetState();
    changed_.notify_all();
}

void SimV4l2Camera::injectFault(SimFault fault) {
    std::lock_guard lock(mutex_);
    fault_ = fault;
}

void SimV4l2Camera::setAutoCapture(bool on) {
    std::lock_guard lock(mutex_);
    autoCapture_ = on;
    changed_.notify_all();
}

SimV4l2Camera::Stats SimV4l2Camera::stats() const {
    std::lock_guard lock(mutex_);
    Stats s = stats_;
    s.allocated = static_cast<std::uint32_t>(buffers_.size());
    s.queued = static_cast<std::uint32_t>(queued_.size());
    s.done = static_cast<std::uint32_t>(done_.size());
    s.streaming = streaming_;
    s.present = present_;
    return s;
}

v4l2_pix_format SimV4l2Camera::currentFormat() const {
    std::lock_guard lock(mutex_);
    return format_;
}

double SimV4l2Camera::currentFps() const {
    std::lock_guard lock(mutex_);
    return fps_;
}

cv::Mat SimV4l2Camera::expectedScene(std::uint64_t sequence) const {
    const auto f = currentFormat();
    return simulatedScene({static_cast<int>(f.width), static_cast<int>(f.height)}, sequence);
}

std::shared_ptr<SimV4l2Camera> SimV4l2System::addCamera(const std::string &path,
                                                        SimCameraSpec spec) {
    auto cam = std::make_shared<SimV4l2Camera>(std::move(spec));
    std::lock_guard lock(mutex_);
    cameras_[path] = cam;
    return cam;
}

std::shared_ptr<SimV4l2Camera> SimV4l2System::camera(const std::string &path) const {
    std::lock_guard lock(mutex_);
    const auto it = cameras_.find(path);
    return it == cameras_.end() ? nullptr : it->second;
}

Result<std::shared_ptr<V4l2Device>> SimV4l2System::open(const std::string &path) {
    auto cam = camera(path);
    if (!cam) return makeError(ErrorCode::NotFound, path + ": no such video device", ENOENT);
    auto file = cam->openFile();
    if (!file)
        return makeError(file.error().code, path + ": " + file.error().message,
                         file.error().errnoValue);
    return std::shared_ptr<V4l2Device>(
        std::make_shared<SimV4l2Device>(cam, file->first, file->second));
}

std::vector<std::string> SimV4l2System::listDevices() {
    std::lock_guard lock(mutex_);
    std::vector<std::pair<long, std::string>> found;
    for (const auto &[path, cam] : cameras_) {
        if (!cam->stats().present) continue;
        const auto pos = path.find("video");
        const long n = pos == std::string::npos ? 1L << 30 : std::atol(path.c_str() + pos + 5);
        found.emplace_back(n, path);
    }
    std::sort(found.begin(), found.end());
    std::vector<std::string> out;
    for (auto &f : found) out.push_back(std::move(f.second));
    return out;
}

}  // namespace ftd::drivers
