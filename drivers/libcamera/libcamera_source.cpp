// The translation unit that includes libcamera's camera headers (libcamera_log.cpp has its logging.h).
#include "drivers/libcamera/libcamera_source.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <optional>

#include <libcamera/libcamera.h>

#include "drivers/libcamera/libcamera_config.hpp"

namespace ftd::drivers {

namespace lc = libcamera;

namespace {

// libcamera aborts the process when a second CameraManager is constructed. This flag turns
// that into an error; it mirrors a process-wide rule of the library, so it is process-wide too.
std::atomic<bool> gContextAlive{false};

using SteadyTime = std::chrono::steady_clock;

std::string rangeText(const lc::SizeRange &r) {
    if (r.min == r.max) return r.min.toString();
    return r.min.toString() + "-" + r.max.toString();
}

bool allDigits(const std::string &s) {
    return !s.empty() &&
           std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
}

struct CameraHandle {
    std::shared_ptr<LibcameraContext> context;  // the manager outlives its cameras
    std::shared_ptr<lc::Camera> camera;
    ~CameraHandle() {
        if (camera) camera->release();
    }
};

enum class ReqState { Free, Queued, Completed, Leased };

// One configuration of the camera: its buffers, their mappings and one Request per buffer.
// Shared by the source and the frames leased from it.
struct Session {
    std::shared_ptr<CameraHandle> handle;
    lc::Stream *stream = nullptr;
    std::unique_ptr<lc::FrameBufferAllocator> allocator;
    std::vector<std::unique_ptr<lc::Request>> requests;
    struct Planes {
        const std::uint8_t *data = nullptr;
        std::size_t length = 0;
        const std::uint8_t *uv = nullptr;  // NV12 UV plane when not right after Y
        bool uvContiguous = false;
    };
    std::vector<Planes> planes;
    std::vector<std::pair<void *, std::size_t>> mappings;

    std::mutex mutex;
    std::condition_variable completedCv;
    std::deque<std::size_t> completed;
    std::vector<ReqState> state;
    bool running = false;
    bool current = true;
    bool disconnected = false;
    bool signalsConnected = false;

    ~Session() {
        disconnectSignals();
        requests.clear();
        for (auto &[p, n] : mappings) ::munmap(p, n);
        if (allocator && stream) allocator->free(stream);
        allocator.reset();
    }

    void connectSignals() {
        handle->camera->requestCompleted.connect(this, &Session::onRequestCompleted);
        handle->camera->disconnected.connect(this, &Session::onDisconnected);
        signalsConnected = true;
    }
    void disconnectSignals() {
        if (!signalsConnected) return;
        handle->camera->requestCompleted.disconnect(this);
        handle->camera->disconnected.disconnect(this);
        signalsConnected = false;
    }

    // Runs on libcamera's thread: only hands the request over.
    void onRequestCompleted(lc::Request *r) {
        std::lock_guard lock(mutex);
        const auto i = static_cast<std::size_t>(r->cookie());
        if (i >= state.size()) return;
        if (r->status() == lc::Request::RequestCancelled) {
            state[i] = ReqState::Free;
        } else {
            state[i] = ReqState::Completed;
            completed.push_back(i);
        }
        completedCv.notify_all();
    }
    void onDisconnected() {
        std::lock_guard lock(mutex);
        disconnected = true;
        completedCv.notify_all();
    }

    // Requires mutex held. Queueing is asynchronous in libcamera (the pipeline thread takes it),
    // so holding our mutex here cannot deadlock with onRequestCompleted.
    int queueLocked(std::size_t i) {
        lc::Request *r = requests[i].get();
        r->reuse(lc::Request::ReuseBuffers);
        const int e = handle->camera->queueRequest(r);
        if (e == 0) state[i] = ReqState::Queued;
        return e;
    }
    void giveBack(std::size_t i) noexcept {
        std::lock_guard lock(mutex);
        state[i] = ReqState::Free;
        if (running && current && !disconnected) queueLocked(i);
    }
    bool anyLeased() {
        std::lock_guard lock(mutex);
        return std::any_of(state.begin(), state.end(),
                           [](ReqState s) { return s == ReqState::Leased; });
    }
};

class LibcameraLease final : public FrameBuffer {
  public:
    LibcameraLease(std::shared_ptr<Session> s, std::size_t i) : s_(std::move(s)), i_(i) {}
    ~LibcameraLease() override { s_->giveBack(i_); }
    const std::uint8_t *data() const noexcept override { return s_->planes[i_].data; }
    std::size_t capacity() const noexcept override { return s_->planes[i_].length; }
    const std::uint8_t *uvPlane() const noexcept override { return s_->planes[i_].uv; }

  private:
    std::shared_ptr<Session> s_;
    std::size_t i_;
};

}  // namespace

struct LibcameraContext::Impl {
    std::unique_ptr<lc::CameraManager> manager;
};

LibcameraContext::LibcameraContext() : impl_(std::make_unique<Impl>()) {}

LibcameraContext::~LibcameraContext() {
    if (impl_->manager) {
        impl_->manager->stop();
        impl_->manager.reset();
    }
    gContextAlive = false;
}

Result<std::shared_ptr<LibcameraContext>> LibcameraContext::create() {
    bool expected = false;
    if (!gContextAlive.compare_exchange_strong(expected, true))
        return makeError(ErrorCode::Busy,
                         "libcamera: a camera manager already runs in this process (libcamera "
                         "allows one; share the LibcameraContext)");
    std::shared_ptr<LibcameraContext> ctx(new LibcameraContext());
    ctx->impl_->manager = std::make_unique<lc::CameraManager>();
    if (const int r = ctx->impl_->manager->start(); r < 0) {
        ctx->impl_->manager.reset();
        return makeError(ErrorCode::IoError, "libcamera: the camera manager did not start", -r);
    }
    return ctx;
}

std::string LibcameraContext::version() {
    return lc::CameraManager::version();
}

std::string LibcameraContext::headerVersion() {
    return std::to_string(LIBCAMERA_VERSION_MAJOR) + "." + std::to_string(LIBCAMERA_VERSION_MINOR) +
           "." + std::to_string(LIBCAMERA_VERSION_PATCH);
}

std::vector<LibcameraCameraInfo> LibcameraContext::cameras() const {
    std::vector<LibcameraCameraInfo> out;
    for (const auto &cam : impl_->manager->cameras()) {
        LibcameraCameraInfo info;
        info.id = cam->id();
        const auto &props = cam->properties();
        if (auto model = props.get(lc::properties::Model)) info.model = *model;
        if (auto loc = props.get(lc::properties::Location)) {
            switch (*loc) {
                case lc::properties::CameraLocationFront:
                    info.location = "front";
                    break;
                case lc::properties::CameraLocationBack:
                    info.location = "back";
                    break;
                case lc::properties::CameraLocationExternal:
                    info.location = "external";
                    break;
                default:
                    break;
            }
        }
        if (auto cfg = cam->generateConfiguration({lc::StreamRole::Viewfinder});
            cfg && !cfg->empty()) {
            const auto &formats = cfg->at(0).formats();
            for (const auto &pf : formats.pixelformats())
                info.formats.push_back(pf.toString() + " " + rangeText(formats.range(pf)));
        }
        out.push_back(std::move(info));
    }
    return out;
}

struct LibcameraSource::Impl {
    std::shared_ptr<LibcameraContext> context;
    std::string spec;  // as given
    std::string id;    // the camera's id once found
    std::shared_ptr<CameraHandle> handle;
    std::shared_ptr<Session> session;
    std::optional<SourceConfig> config;
    StreamFormat format;
    std::optional<std::array<std::int64_t, 2>> frameDuration;
    bool started = false;
    bool lost = false;
    bool firstFrame = true;
    std::uint64_t expectedSequence = 0;

    std::string label() const {
        return "libcamera " +
               (id.empty() ? (spec.empty() ? std::string("(first camera)") : spec) : id);
    }
    Error err(ErrorCode code, const std::string &what, int e = 0) const {
        return makeError(code, label() + ": " + what, e);
    }
    Error callError(const char *call, int r) const {
        if (r == -ENODEV) return err(ErrorCode::Disconnected, "camera unplugged", ENODEV);
        if (r == -EBUSY) return err(ErrorCode::Busy, std::string(call) + ": busy", EBUSY);
        return err(ErrorCode::IoError, std::string(call) + " failed", r < 0 ? -r : r);
    }

    Result<void> acquire() {
        lc::CameraManager &m = *context->impl().manager;
        const auto cams = m.cameras();
        std::string ids;
        for (const auto &c : cams) ids += (ids.empty() ? "" : ", ") + c->id();
        const std::string there = cams.empty() ? "no cameras found" : "cameras: " + ids;
        std::shared_ptr<lc::Camera> cam;
        if (!id.empty()) {
            cam = m.get(id);
            if (!cam) return err(ErrorCode::NotFound, "camera not present (" + there + ")");
        } else if (spec.empty()) {
            if (cams.empty()) return makeError(ErrorCode::NotFound, "libcamera: no cameras found");
            cam = cams.front();
        } else if (allDigits(spec)) {
            const auto index = std::stoul(spec);
            if (index >= cams.size())
                return makeError(ErrorCode::NotFound,
                                 "libcamera: no camera #" + spec + " (" + there + ")");
            cam = cams[index];
        } else {
            cam = m.get(spec);
            if (!cam)
                return makeError(ErrorCode::NotFound,
                                 "libcamera: no camera '" + spec + "' (" + there + ")");
        }
        if (const int r = cam->acquire(); r < 0) {
            id = cam->id();
            if (r == -EBUSY) return err(ErrorCode::Busy, "in use by another program", EBUSY);
            return callError("acquire", r);
        }
        auto h = std::make_shared<CameraHandle>();
        h->context = context;
        h->camera = std::move(cam);
        id = h->camera->id();
        handle = std::move(h);
        return {};
    }

    // Lets go of the session; frames still held keep it (and the camera) until released.
    void retireSession() noexcept {
        if (!session) return;
        {
            std::lock_guard lock(session->mutex);
            session->running = false;
            session->current = false;
        }
        session->disconnectSignals();
        session.reset();
    }

    void markLost() noexcept {
        lost = true;
        if (started && handle) handle->camera->stop();
        started = false;
        retireSession();
        handle.reset();
    }

    Result<void> mapBuffers(Session &s, const lc::StreamConfiguration &sc) {
        const auto &buffers = s.allocator->buffers(s.stream);
        s.planes.resize(buffers.size());
        for (std::size_t i = 0; i < buffers.size(); ++i) {
            const auto &pl = buffers[i]->planes();
            if (pl.empty()) return err(ErrorCode::IoError, "a buffer without planes");
            std::map<int, std::size_t> span;  // fd -> bytes to map
            for (const auto &p : pl)
                span[p.fd.get()] =
                    std::max<std::size_t>(span[p.fd.get()], std::size_t{p.offset} + p.length);
            std::map<int, std::uint8_t *> base;
            for (const auto &[fd, n] : span) {
                void *addr = ::mmap(nullptr, n, PROT_READ, MAP_SHARED, fd, 0);
                if (addr == MAP_FAILED)
                    return err(ErrorCode::IoError, "mmap of a buffer failed", errno);
                s.mappings.emplace_back(addr, n);
                base[fd] = static_cast<std::uint8_t *>(addr);
            }
            Session::Planes &out = s.planes[i];
            out.data = base[pl[0].fd.get()] + pl[0].offset;
            out.length = pl[0].length;
            if (pl.size() >= 2 &&
                fromLibcameraFourcc(sc.pixelFormat.fourcc()) == PixelFormat::Nv12) {
                const std::uint8_t *uv = base[pl[1].fd.get()] + pl[1].offset;
                if (uv == out.data + std::size_t{sc.stride} * sc.size.height) {
                    out.uvContiguous = true;
                    out.length += pl[1].length;
                } else {
                    out.uv = uv;
                }
            }
        }
        return {};
    }

    Result<StreamFormat> configure(const SourceConfig &c) {
        auto r = configureCamera(c);
        if (!r && r.error().code == ErrorCode::Disconnected) markLost();
        return r;
    }

    Result<StreamFormat> configureCamera(const SourceConfig &c) {
        if (started)
            return err(ErrorCode::InvalidArgument, "configure() while streaming; stop() first");
        if (auto ok = c.validate(); !ok) return err(ErrorCode::InvalidArgument, ok.error().message);
        if (session && session->anyLeased())
            return err(ErrorCode::Busy,
                       "frames of the previous configuration are still held; release them before "
                       "reconfiguring");
        retireSession();
        if (!handle) {
            if (auto ok = acquire(); !ok) return ok.error();
            lost = false;
        }
        lc::Camera &cam = *handle->camera;
        auto cfg = cam.generateConfiguration({lc::StreamRole::Viewfinder});
        if (!cfg || cfg->empty())
            return err(ErrorCode::Unsupported, "cannot make a viewfinder stream");
        lc::StreamConfiguration &sc = cfg->at(0);
        std::vector<std::uint32_t> offered;
        for (const auto &pf : sc.formats().pixelformats()) offered.push_back(pf.fourcc());
        auto choice = chooseLibcameraFormat(offered, sc.pixelFormat.fourcc(), c);
        if (!choice) return err(choice.error().code, choice.error().message);
        sc.pixelFormat = lc::PixelFormat(*choice);
        sc.size.width = static_cast<unsigned>(c.width > 0 ? c.width : kDefaultCameraWidth);
        sc.size.height = static_cast<unsigned>(c.height > 0 ? c.height : kDefaultCameraHeight);
        sc.bufferCount = static_cast<unsigned>(c.bufferCount);
        const auto status = cfg->validate();
        if (status == lc::CameraConfiguration::Invalid)
            return err(ErrorCode::Unsupported, "the camera rejected " + sc.toString());
        const auto chosen = fromLibcameraFourcc(sc.pixelFormat.fourcc());
        if (!chosen)
            return err(ErrorCode::Unsupported, "libcamera adjusted the format to " +
                                                   sc.pixelFormat.toString() +
                                                   ", which this driver cannot convert");
        if (const int r = cam.configure(cfg.get()); r < 0) return callError("configure", r);

        auto s = std::make_shared<Session>();
        s->handle = handle;
        s->stream = sc.stream();
        s->allocator = std::make_unique<lc::FrameBufferAllocator>(handle->camera);
        if (const int r = s->allocator->allocate(s->stream); r < 0)
            return callError("buffer allocation", r);
        const auto &buffers = s->allocator->buffers(s->stream);
        if (buffers.empty()) return err(ErrorCode::IoError, "no buffers allocated");
        for (std::size_t i = 0; i < buffers.size(); ++i) {
            auto req = cam.createRequest(i);
            if (!req) return err(ErrorCode::IoError, "cannot create a request");
            if (const int r = req->addBuffer(s->stream, buffers[i].get()); r < 0)
                return callError("Request::addBuffer", r);
            s->requests.push_back(std::move(req));
        }
        s->state.assign(buffers.size(), ReqState::Free);
        if (auto ok = mapBuffers(*s, sc); !ok) return ok.error();
        s->connectSignals();
        session = std::move(s);

        StreamFormat f;
        f.pixelFormat = *chosen;
        f.width = static_cast<int>(sc.size.width);
        f.height = static_cast<int>(sc.size.height);
        f.stride = isCompressed(f.pixelFormat)
                       ? 0
                       : std::max<std::size_t>(sc.stride, packedStride(f.pixelFormat, f.width));
        f.bufferCount = static_cast<int>(buffers.size());
        frameDuration.reset();
        if (c.fps > 0 && cam.controls().count(lc::controls::FrameDurationLimits.id()) > 0) {
            const auto [lo, hi] = frameDurationLimitsUs(c.fps);
            frameDuration = std::array<std::int64_t, 2>{lo, hi};
            f.fps = c.fps;
        }
        format = f;
        config = c;
        return format;
    }

    Result<void> start() {
        if (started) return {};
        if (lost || !handle || !session) {
            const bool wasLost = lost;
            auto r = configure(config.value_or(SourceConfig{}));
            if (!r) {
                if (wasLost && (r.error().code == ErrorCode::NotFound ||
                                r.error().code == ErrorCode::Disconnected)) {
                    lost = true;
                    return err(ErrorCode::Disconnected,
                               "still unplugged (" + r.error().message + ")");
                }
                return r.error();
            }
        }
        lc::Camera &cam = *handle->camera;
        lc::ControlList controls(cam.controls());
        if (frameDuration)
            controls.set(lc::controls::FrameDurationLimits,
                         lc::Span<const std::int64_t, 2>(*frameDuration));
        if (const int r = cam.start(&controls); r < 0) {
            const Error e = callError("start", r);
            if (r == -ENODEV) markLost();
            return e;
        }
        int failed = 0;
        {
            std::lock_guard lock(session->mutex);
            session->running = true;
            for (std::size_t i = 0; i < session->state.size() && failed == 0; ++i)
                if (session->state[i] == ReqState::Free) failed = session->queueLocked(i);
            if (failed != 0) session->running = false;
        }
        if (failed != 0) {
            cam.stop();  // not under our mutex: stopping completes the queued requests
            const Error e = callError("queueRequest", failed);
            if (failed == -ENODEV) markLost();
            return e;
        }
        started = true;
        firstFrame = true;
        return {};
    }

    void stop() noexcept {
        if (!started) return;
        started = false;
        {
            std::lock_guard lock(session->mutex);
            session->running = false;
        }
        handle->camera->stop();  // cancelled requests come back through onRequestCompleted
        std::lock_guard lock(session->mutex);
        for (std::size_t i : session->completed) session->state[i] = ReqState::Free;
        session->completed.clear();
        for (auto &s : session->state)
            if (s == ReqState::Queued) s = ReqState::Free;
    }

    Result<Frame> nextFrame(std::chrono::milliseconds timeout) {
        if (lost)
            return err(ErrorCode::Disconnected, "camera unplugged (start() looks for it again)");
        if (!started) return err(ErrorCode::InvalidArgument, "nextFrame() before start()");
        const auto deadline = SteadyTime::now() + timeout;
        std::uint64_t skipped = 0;
        std::unique_lock lock(session->mutex);
        for (;;) {
            const bool ready = session->completedCv.wait_until(lock, deadline, [&] {
                return !session->completed.empty() || session->disconnected;
            });
            if (session->disconnected) {
                lock.unlock();
                markLost();
                return err(ErrorCode::Disconnected, "camera unplugged");
            }
            if (!ready)
                return err(ErrorCode::Timeout,
                           "no frame within " + std::to_string(timeout.count()) + " ms");
            const std::size_t i = session->completed.front();
            session->completed.pop_front();
            const lc::FrameBuffer *buffer = session->requests[i]->findBuffer(session->stream);
            if (buffer == nullptr || buffer->metadata().status != lc::FrameMetadata::FrameSuccess) {
                session->state[i] = ReqState::Free;
                if (session->running) session->queueLocked(i);
                ++skipped;
                continue;
            }
            session->state[i] = ReqState::Leased;
            const lc::FrameMetadata &md = buffer->metadata();
            const std::uint64_t seq = md.sequence;
            std::uint64_t gap = 0;
            if (!firstFrame && seq > expectedSequence) gap = seq - expectedSequence;
            firstFrame = false;
            expectedSequence = seq + 1;
            const Session::Planes &p = session->planes[i];
            std::size_t used = md.planes().empty() ? p.length : md.planes()[0].bytesused;
            if (p.uvContiguous && md.planes().size() >= 2) used += md.planes()[1].bytesused;
            if (used == 0 || used > p.length) used = p.length;
            FrameInfo fi;
            fi.sequence = seq;
            fi.timestamp = std::chrono::nanoseconds(static_cast<std::int64_t>(md.timestamp));
            fi.dropped = gap + skipped;
            fi.pixelFormat = format.pixelFormat;
            fi.width = format.width;
            fi.height = format.height;
            fi.stride = format.stride;
            fi.bytesUsed = used;
            lock.unlock();
            return Frame(fi, std::make_unique<LibcameraLease>(session, i));
        }
    }
};

LibcameraSource::LibcameraSource(std::shared_ptr<LibcameraContext> context, std::string camera)
    : impl_(std::make_unique<Impl>()) {
    impl_->context = std::move(context);
    impl_->spec = std::move(camera);
}

LibcameraSource::~LibcameraSource() {
    impl_->stop();
    impl_->retireSession();
    impl_->handle.reset();
}

std::string LibcameraSource::name() const {
    return "libcamera:" + (impl_->id.empty() ? impl_->spec : impl_->id);
}

Result<StreamFormat> LibcameraSource::configure(const SourceConfig &config) {
    return impl_->configure(config);
}

Result<void> LibcameraSource::start() {
    return impl_->start();
}

void LibcameraSource::stop() noexcept {
    impl_->stop();
}

Result<Frame> LibcameraSource::nextFrame(std::chrono::milliseconds timeout) {
    return impl_->nextFrame(timeout);
}

}  // namespace ftd::drivers
