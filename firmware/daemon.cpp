// The daemon's life: create, start, control, reload, stop and health. Its threads' loops are in
// daemon_threads.cpp, what it loads in daemon_setup.cpp.
#include "firmware/daemon.hpp"

#include <pthread.h>

#include <algorithm>

#include <opencv2/core/utility.hpp>

#include "drivers/camera/source_uri.hpp"
#include "drivers/display/sdl_display.hpp"
#include "firmware/log.hpp"

namespace ftd::firmware {
namespace {

using Clock = std::chrono::steady_clock;
// /healthz fails when the processing or the render thread has not looped for this long.
constexpr double kStaleSeconds = 5.0;

// Names the calling thread (top -H, /proc/PID/task/TID/comm; at most 15 characters). Threads it
// starts (the video encoder's) inherit the name, so their cost shows under this stage.
void nameThread(const char *name) { pthread_setname_np(pthread_self(), name); }

}  // namespace

Daemon::Daemon(const Config &config, RendererFactory factory, drivers::SourceEnvironment env)
    : config_(config),
      factory_(std::move(factory)),
      env_(std::move(env)),
      machine_(config.avatar.easeSeconds),
      captureQueue_(static_cast<std::size_t>(config.pipeline.queueDepth)),
      renderQueue_(static_cast<std::size_t>(config.pipeline.queueDepth)),
      outputQueue_(static_cast<std::size_t>(config.pipeline.queueDepth)) {}

Daemon::~Daemon() { (void)stop(); }

Result<std::unique_ptr<Daemon>> Daemon::create(const Config &config, RendererFactory factory,
                                               drivers::SourceEnvironment env) {
    std::unique_ptr<Daemon> d(new Daemon(config, std::move(factory), std::move(env)));
    auto setup = loadSetup(config, d->factory_);
    if (!setup) return setup.error();
    d->setup_ = std::move(*setup);
    d->avatarSize_ = d->setup_.renderer->size();
    d->renderSetup_.renderer = std::move(d->setup_.renderer);
    d->renderSetup_.easeSeconds = d->setup_.easeSeconds;

    if (isUdpSourceUri(config.source.uri)) {
        if (auto r = d->openFapInput(); !r) return r.error();
    } else if (auto r = d->openFrameSource(); !r) {
        return r.error();
    }

    if (!config.output.video.empty()) {
        auto sink = drivers::makeSink(config.output.video);
        if (!sink) return makeError(sink.error().code, "output.video: " + sink.error().message);
        drivers::SinkFormat f;
        const cv::Size size = d->avatarSize_;
        f.width = size.width;
        f.height = size.height;
        f.fps = config.output.videoFps;
        f.jpegQuality = config.output.videoQuality;
        if (auto opened = (*sink)->open(f); !opened) {
            return makeError(opened.error().code, "output.video: " + opened.error().message);
        }
        d->video_ = std::make_unique<VideoRecorder>(std::move(*sink));
    }
    d->avatarEncoder_ = std::make_unique<drivers::JpegEncoder>(config.http.jpegQuality);
    d->previewEncoder_ = std::make_unique<drivers::JpegEncoder>(config.http.jpegQuality);
    if (!config.output.fap.empty()) {
        const double fps = d->sourceFps_ > 0.0 ? d->sourceFps_ : config.output.videoFps;
        auto recorder = FapRecorder::open(config.output.fap, fps);
        if (!recorder) return makeError(recorder.error().code, "output.fap: " + recorder.error().message);
        d->fapRecorder_.emplace(std::move(*recorder));
    }
    if (!config.output.udp.empty()) {
        auto udp = UdpFapSender::open(config.output.udp);
        if (!udp) return makeError(udp.error().code, "output.udp: " + udp.error().message);
        d->udp_.emplace(std::move(*udp));
    }
    if (config.http.enabled) {
        HttpContent content;
        Daemon *self = d.get();
        content.statusJson = [self] { return self->metrics_.statusJson(); };
        content.health = [self] { return self->health(); };
        content.avatar = &d->avatarJpeg_;
        content.preview = config.http.preview ? &d->previewJpeg_ : nullptr;
        if (!config.http.controlTokenFile.empty()) {
            auto token = readControlToken(config.http.controlTokenFile);
            if (!token) return token.error();
            content.controlToken = std::move(*token);
            content.control = [self](const std::string &action, const std::string &body) {
                return self->control(action, body);
            };
        }
        auto http = HttpServer::start(config.http, std::move(content), d->metrics_);
        if (!http) return http.error();
        d->http_ = std::move(*http);
    }
    if (config.output.display) {
        drivers::DisplaySettings ds;
        ds.driver = config.output.displayDriver == "auto" ? "" : config.output.displayDriver;
        ds.size = cv::Size(config.output.displayWidth, config.output.displayHeight);
        ds.layout.inset = config.output.displayInset;
        ds.layout.banner = config.output.displayBanner;
        auto display = drivers::SdlDisplay::open(ds);
        if (!display) return display.error();
        d->display_ = std::move(*display);
        const cv::Size screen = d->display_->screenSize();
        log::info("output.display: " + std::to_string(screen.width) + "x" + std::to_string(screen.height) +
                  " through SDL's " + d->display_->driverName() + " driver");
    }
    d->publishAbout();
    return d;
}

void Daemon::publishAbout() {
    std::vector<std::pair<std::string, std::string>> about = {
        {"source", config_.source.uri},
        {"model", config_.avatar.model},
        {"target", config_.avatar.target},
        {"controls", config_.http.controlTokenFile.empty() ? "off" : "on"}};
    if (!config_.http.controlTokenFile.empty()) {
        std::string names;
        for (const std::string &n : listPortraits(portraitsDir(config_.avatar))) names += n + "\n";
        about.emplace_back("targets", names);
    }
    metrics_.setAbout(std::move(about));
}

ControlAnswer Daemon::control(const std::string &action, const std::string &body) {
    if (action == "recalibrate") {
        requestRecalibration();
        log::info("control: recalibrate the visitor (operator)");
        return {202, "the visitor is calibrated afresh from the next frame"};
    }
    if ((action == "reload" || action == "target") && controlHandler_) return controlHandler_(action, body);
    return {404, "no such control: " + action.substr(0, 40) + " (recalibrate, reload, target)"};
}

Result<void> Daemon::openFapInput() {
    auto local = parseUdpSourceUri(config_.source.uri);
    if (!local) return makeError(local.error().code, "source.uri: " + local.error().message);
    auto rx = UdpFapReceiver::open(*local);
    if (!rx) return makeError(rx.error().code, "source.uri: " + rx.error().message);
    fapInput_.emplace(std::move(*rx));
    log::info("source: listening for FAP packets on udp " + local->host + ":" +
              std::to_string(fapInput_->port()));
    return {};
}

Result<void> Daemon::openFrameSource() {
    auto uri = drivers::parseSourceUri(config_.source.uri);
    if (!uri) return makeError(uri.error().code, "source.uri: " + uri.error().message);
    auto source = drivers::openSource(config_.source.uri, env_);
    if (source) {
        source_ = std::move(*source);
        // openSource configured it; configuring again (same settings) tells the rate, which
        // the .fap header records (a 30 fps clip is not a 25 fps one).
        if (auto format = source_->configure(uri->config);
            format && format->fps > 0.0 && format->fps <= mpeg4::kMaxFapFps) {
            sourceFps_ = format->fps;
        }
        return {};
    }
    // A camera absent at boot (not plugged in yet, busy) is waited for by the capture thread,
    // with the same backoff as an unplug; a missing clip is a setup error.
    const ErrorCode c = source.error().code;
    const bool camera = uri->kind != drivers::SourceKind::Replay;
    if (!camera || (c != ErrorCode::NotFound && c != ErrorCode::Disconnected && c != ErrorCode::Busy)) {
        return source.error();
    }
    log::warn(source.error().message + "; waiting for the camera");
    return {};
}

double Daemon::now() const {
    return std::chrono::duration<double>(Clock::now() - t0_).count();
}

void Daemon::setState(DeviceState s) {
    DeviceState before = metrics_.state();
    // Frames still in flight while stopping do not take the state back. A compare-and-swap:
    // stop() sets Stopping on the control thread while the processing thread may be here.
    do {
        if (before == s || before == DeviceState::Stopping) return;
    } while (!metrics_.changeState(before, s));
    log::info(std::string("state: ") + toString(before) + " -> " + toString(s));
}

void Daemon::guarded(const char *name, void (Daemon::*body)()) {
    try {
        (this->*body)();
    } catch (const std::exception &e) {
        std::lock_guard<std::mutex> lock(failureMutex_);
        failure_ = std::string(name) + " thread failed: " + e.what();
        log::error(failure_);
    } catch (...) {
        std::lock_guard<std::mutex> lock(failureMutex_);
        failure_ = std::string(name) + " thread failed";
        log::error(failure_);
    }
    bool failed = false;
    {
        std::lock_guard<std::mutex> lock(failureMutex_);
        failed = !failure_.empty();
    }
    if (failed) {
        // A dead stage ends the pipeline (systemd restarts the service: Restart=on-failure).
        captureQueue_.close();
        renderQueue_.close();
        outputQueue_.close();
        finished_ = true;
    }
}

void Daemon::start() {
    if (started_) return;
    started_ = true;
    // OpenCV's own worker pool (TBB in Debian's build) split each remap and resize with one
    // worker that spent about a third of its time spinning and yielding between the small jobs
    // of a frame: 1.0% of a core for the worker in ftd_bench_firmware. The pipeline's threads
    // already keep the cores busy, so OpenCV runs on the calling thread: 3.98-4.07 -> 3.76-3.87
    // ms of CPU a frame, latency unchanged (benchmarks/README.md, change 19). Process-wide.
    cv::setNumThreads(0);
    t0_ = Clock::now();
    heartbeatNs_ = Clock::now().time_since_epoch().count();
    renderHeartbeatNs_ = heartbeatNs_.load();
    // The target at rest before the first frame, so viewers see something at once: the render
    // thread's first job (it alone uses the renderer).
    queueRender(renderJob({}, Clock::now(), false));
    capture_ = std::thread([this] {
        nameThread("ftd-capture");
        guarded("capture", &Daemon::captureLoop);
    });
    process_ = std::thread([this] {
        nameThread("ftd-process");
        guarded("processing", &Daemon::processLoop);
    });
    render_ = std::thread([this] {
        nameThread("ftd-render");
        guarded("render", &Daemon::renderLoop);
    });
    output_ = std::thread([this] {
        nameThread("ftd-output");
        guarded("output", &Daemon::outputLoop);
    });
}

bool Daemon::markSourceLost(const std::string &warning) {
    if (sourceLost_) return false;
    sourceLost_ = true;
    ++metrics_.sourceLosses;
    if (!warning.empty()) log::warn(warning);
    return true;
}

bool Daemon::markSourceBack(const std::string &message) {
    if (!sourceLost_) return false;
    sourceLost_ = false;
    ++metrics_.reconnects;
    log::info(message);
    return true;
}


Result<void> Daemon::stop() {
    if (!started_) return {};
    started_ = false;
    stopping_ = true;
    setState(DeviceState::Stopping);
    if (capture_.joinable()) capture_.join();
    captureQueue_.close();
    if (process_.joinable()) process_.join();
    renderQueue_.close();
    if (render_.joinable()) render_.join();
    outputQueue_.close();
    if (output_.joinable()) output_.join();
    if (http_) http_->stop();
    display_.reset();
    Result<void> first;
    if (video_) {
        if (auto c = video_->close(); !c) first = makeError(c.error().code, "output.video: " + c.error().message);
    }
    if (fapRecorder_) {
        if (auto c = fapRecorder_->close(); !c && first) {
            first = makeError(c.error().code, "output.fap: " + c.error().message);
        }
    }
    {
        std::lock_guard<std::mutex> lock(pendingMutex_);
        handoffs_.clear();  // renderers of reloads no job reached
        retired_.clear();
    }
    return first;
}

Result<void> Daemon::reload(const Config &config) {
    auto setup = loadSetup(config, factory_);
    if (!setup) return setup.error();
    return applyReload(config, std::move(*setup));
}

Result<void> Daemon::applyReload(const Config &config, Setup fresh) {
    if (fresh.renderer->size() != avatarSize_ && video_) {
        return makeError(ErrorCode::InvalidArgument,
                         "avatar.target: the new portrait's size differs from the video being "
                         "written; restart to change it");
    }
    auto describe = [](const auto &a, const auto &b, const char *what) {
        if (a != b) log::warn(std::string("reload: ") + what + " changed: applied at the next restart");
    };
    describe(config.source.uri, config_.source.uri, "source.uri");
    describe(config.http.port, config_.http.port, "http.port");
    describe(config.output.video, config_.output.video, "output.video");
    {
        // Halves the processing and render threads retired are no longer used: destroyed here,
        // off the frame path. A pending setup never taken is simply replaced.
        std::lock_guard<std::mutex> lock(pendingMutex_);
        retired_.clear();
        pending_ = std::move(fresh);
    }
    config_.tracker = config.tracker;
    config_.avatar = config.avatar;
    ++metrics_.reloads;
    publishAbout();
    return {};
}

std::pair<bool, std::string> Daemon::health() const {
    {
        std::lock_guard<std::mutex> lock(failureMutex_);
        if (!failure_.empty()) return {false, failure_};
    }
    auto age = [](const std::atomic<std::int64_t> &beat) {
        return std::chrono::duration<double>(Clock::now().time_since_epoch() - Clock::duration(beat.load()))
            .count();
    };
    // Both threads loop at least every 100 ms while they wait, so only one stuck in the tracker
    // or the renderer goes stale; each is checked, as either alone would freeze the avatar.
    if (const double a = age(heartbeatNs_); started_ && a > kStaleSeconds) {
        return {false, "processing stalled for " + std::to_string(static_cast<int>(a)) + " s"};
    }
    if (const double a = age(renderHeartbeatNs_); started_ && a > kStaleSeconds) {
        return {false, "rendering stalled for " + std::to_string(static_cast<int>(a)) + " s"};
    }
    return {true, toString(metrics_.state())};
}

}  // namespace ftd::firmware
