#include "firmware/daemon.hpp"

#include <pthread.h>
#include <time.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/mpeg4/fap_file.hpp"
#include "core/synth/synthesizer.hpp"
#include "drivers/camera/source_uri.hpp"
#include "drivers/display/sdl_display.hpp"
#include "drivers/files/file_io.hpp"
#include "firmware/frame_screen.hpp"
#include "firmware/log.hpp"

namespace ftd::firmware {
namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kSlice = std::chrono::milliseconds(100);
// While the source is lost the avatar keeps being rendered at this period (eases to rest).
constexpr double kIdlePeriod = 0.1;
// /healthz fails when the processing thread has not looped for this long.
constexpr double kStaleSeconds = 5.0;

track::TrackerConfig trackerConfig(const TrackerSettings &s) {
    track::TrackerConfig c;
    c.tracking.verifyEvery = s.redetectEvery;
    c.quality.lostAfter = s.lostAfter;
    c.search.searchWidth = s.searchWidth;
    c.search.pick = s.pick == "central" ? track::FacePick::MostCentral : track::FacePick::Largest;
    c.smoothing.enabled = s.smoothing;
    return c;
}

// The time a frame was taken, for the latency: its driver time stamp when that is on this
// clock (V4L2 and libcamera stamp CLOCK_MONOTONIC, which steady_clock is on Linux, and so does a
// real-time replay), else `arrival`. A stamp on another time base (a clip's media time, a test
// clock) is not within a few seconds before `arrival`, so it is recognised and not used.
Clock::time_point captureTime(std::chrono::nanoseconds stamp, Clock::time_point arrival) {
    const Clock::time_point t{std::chrono::duration_cast<Clock::duration>(stamp)};
    if (t <= arrival && arrival - t < std::chrono::seconds(2)) return t;
    return arrival;
}

// The calling thread's CPU time (seconds): what a stage costs, whoever else wants the cores.
double threadCpu() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

// Names the calling thread (top -H, /proc/PID/task/TID/comm; at most 15 characters). Threads it
// starts (the video encoder's) inherit the name, so their cost shows under this stage.
void nameThread(const char *name) { pthread_setname_np(pthread_self(), name); }

// Sleeps up to `d`, waking early when `stop` turns true.
void sleepUnless(const std::atomic<bool> &stop, std::chrono::milliseconds d) {
    const auto end = Clock::now() + d;
    while (!stop && Clock::now() < end) {
        std::this_thread::sleep_for(std::min<Clock::duration>(kSlice, end - Clock::now()));
    }
}

}  // namespace

// The operator's token: the first line of http.control_token_file, trimmed. Short ones are
// refused: the controls are reachable from the network.
Result<std::string> readControlToken(const std::string &path) {
    auto text = drivers::readFile(path);
    if (!text) return makeError(ErrorCode::NotFound, "http.control_token_file: " + path + ": " + text.error().message);
    std::string token = text->substr(0, text->find('\n'));
    while (!token.empty() && std::isspace(static_cast<unsigned char>(token.back()))) token.pop_back();
    while (!token.empty() && std::isspace(static_cast<unsigned char>(token.front()))) token.erase(0, 1);
    if (token.size() < 16) {
        return makeError(ErrorCode::InvalidArgument,
                         "http.control_token_file: " + path + ": the token (its first line) must "
                         "have at least 16 characters, has " + std::to_string(token.size()));
    }
    return token;
}

std::vector<std::string> listPortraits(const std::string &dir) {
    std::vector<std::string> names;
    std::error_code ec;
    for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        std::string ext = it->path().extension().string();
        for (char &c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        std::error_code fe;
        if (name.empty() || name[0] == '.' || !it->is_regular_file(fe)) continue;
        if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".webp" ||
            ext == ".tif" || ext == ".tiff") {
            names.push_back(name);
        }
    }
    std::sort(names.begin(), names.end());
    if (names.size() > 500) names.resize(500);
    return names;
}

std::string portraitsDir(const AvatarSettings &avatar) {
    if (!avatar.targetsDir.empty()) return avatar.targetsDir;
    const std::string parent = std::filesystem::path(avatar.target).parent_path().string();
    return parent.empty() ? "." : parent;
}

const char *visitorBanner(DeviceState state) {
    switch (state) {
        case DeviceState::Waiting: return "Look at the camera";
        case DeviceState::Calibrating: return "Hold still, with a neutral face...";
        case DeviceState::FaceLost: return "Look at the camera";
        case DeviceState::SourceLost: return "The camera is away - back soon";
        case DeviceState::Starting: return "Starting...";
        case DeviceState::Driving:
        case DeviceState::Stopping: return "";
    }
    return "";
}

Result<Setup> loadSetup(const Config &config, const RendererFactory &factory) {
    Setup s;
    if (auto ready = drivers::waitForInput(config.tracker.landmarks); !ready)
        return makeError(ready.error().code, "tracker.landmarks: " + ready.error().message);
    std::ifstream in(config.tracker.landmarks, std::ios::binary);
    if (!in) {
        return makeError(ErrorCode::NotFound,
                         "tracker.landmarks: cannot read " + config.tracker.landmarks);
    }
    auto landmarker = face::FaceLandmarker::create(in, config.tracker.landmarks);
    if (!landmarker) return landmarker.error();
    s.landmarker = std::make_unique<face::FaceLandmarker>(std::move(*landmarker));
    auto renderer = factory(config.avatar, *s.landmarker);
    if (!renderer) return renderer.error();
    s.renderer = std::move(*renderer);
    s.tracker = std::make_unique<track::FaceTracker>(*s.landmarker, trackerConfig(config.tracker));
    s.easeSeconds = config.avatar.easeSeconds;
    return s;
}

Daemon::Daemon(const Config &config, RendererFactory factory, drivers::SourceEnvironment env)
    : config_(config),
      factory_(std::move(factory)),
      env_(std::move(env)),
      machine_(config.avatar.easeSeconds),
      captureQueue_(static_cast<std::size_t>(config.pipeline.queueDepth)),
      outputQueue_(static_cast<std::size_t>(config.pipeline.queueDepth)) {}

Daemon::~Daemon() { (void)stop(); }

Result<std::unique_ptr<Daemon>> Daemon::create(const Config &config, RendererFactory factory,
                                               drivers::SourceEnvironment env) {
    std::unique_ptr<Daemon> d(new Daemon(config, std::move(factory), std::move(env)));
    auto setup = loadSetup(config, d->factory_);
    if (!setup) return setup.error();
    d->setup_ = std::move(*setup);
    d->avatarSize_ = d->setup_.renderer->size();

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
        outputQueue_.close();
        finished_ = true;
    }
}

void Daemon::start() {
    if (started_) return;
    started_ = true;
    t0_ = Clock::now();
    heartbeatNs_ = Clock::now().time_since_epoch().count();
    // The target at rest before the first frame, so viewers see something at once.
    emitOutput({}, nullptr, nullptr, Clock::now(), false);
    capture_ = std::thread([this] {
        nameThread("ftd-capture");
        guarded("capture", &Daemon::captureLoop);
    });
    process_ = std::thread([this] {
        nameThread("ftd-process");
        guarded("processing", &Daemon::processLoop);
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

void Daemon::captureLoop() {
    if (fapInput_) {
        receiveLoop();
        return;
    }
    bool running = false;
    auto backoff = std::chrono::milliseconds(config_.source.retryInitialMs);
    const auto maxBackoff = std::chrono::milliseconds(config_.source.retryMaxMs);
    const auto stallAfter = std::chrono::milliseconds(config_.source.frameTimeoutMs);
    auto waited = std::chrono::milliseconds(0);
    FrameScreen screen;
    auto markLost = [&](const std::string &why) {
        markSourceLost("source: " + source_->name() + ": " + why + "; reconnecting");
    };
    while (!stopping_) {
        if (!source_) {
            auto opened = drivers::openSource(config_.source.uri, env_);
            if (!opened) {
                markSourceLost("");
                log::debug("source: " + opened.error().message + "; retry in " +
                           std::to_string(backoff.count()) + " ms");
                sleepUnless(stopping_, backoff);
                backoff = std::min(backoff * 2, maxBackoff);
                continue;
            }
            source_ = std::move(*opened);
            log::info("source: " + source_->name() + ": opened");
        }
        if (!running) {
            if (auto started = source_->start(); !started) {
                markLost(started.error().message);
                log::debug("source: retry in " + std::to_string(backoff.count()) + " ms");
                sleepUnless(stopping_, backoff);
                backoff = std::min(backoff * 2, maxBackoff);
                continue;
            }
            running = true;
            waited = std::chrono::milliseconds(0);
            screen.restart();
        }
        auto next = source_->nextFrame(std::min(stallAfter, std::chrono::milliseconds(200)));
        if (!next) {
            if (source_->endOfStream()) {
                log::info("source: " + source_->name() + ": end of the clip");
                break;
            }
            if (next.error().code == ErrorCode::Timeout) {
                waited += std::chrono::milliseconds(200);
                if (waited >= stallAfter) markLost("no frame for " + std::to_string(waited.count()) +
                                                " ms (source.frame_timeout_ms)");
                continue;
            }
            // Disconnected or a device error: close it and reopen with backoff.
            markLost(next.error().message);
            source_->stop();
            running = false;
            sleepUnless(stopping_, backoff);
            backoff = std::min(backoff * 2, maxBackoff);
            continue;
        }
        waited = std::chrono::milliseconds(0);
        if (markSourceBack("source: " + source_->name() + ": frames again")) {
            backoff = std::chrono::milliseconds(config_.source.retryInitialMs);
        }
        const auto verdict = screen.check(next->sequence(), next->timestamp(), next->size());
        if (verdict == FrameScreen::Verdict::Duplicate) {
            ++metrics_.framesDuplicate;
            continue;
        }
        ++metrics_.framesCaptured;
        metrics_.framesSourceDropped += next->dropped();
        if (verdict == FrameScreen::Verdict::WrongSize) {
            ++metrics_.framesWrongSize;
            ++metrics_.badFrames;
            const cv::Size got = next->size(), want = screen.size().value_or(got);
            log::debug("frame " + std::to_string(next->sequence()) + ": " + std::to_string(got.width) +
                       "x" + std::to_string(got.height) + " in a stream of " +
                       std::to_string(want.width) + "x" + std::to_string(want.height) + ": rejected");
            continue;
        }
        if (verdict == FrameScreen::Verdict::Resized) {
            log::info("source: " + source_->name() + ": frames of " +
                      std::to_string(next->size().width) + "x" + std::to_string(next->size().height) +
                      " from now on");
        }
        const Clock::time_point taken = captureTime(next->timestamp(), Clock::now());
        if (captureQueue_.push(Captured{std::move(*next), std::nullopt, taken})) {
            ++metrics_.framesQueueDropped;
        }
    }
    if (source_) source_->stop();
    captureDone_ = true;
    captureQueue_.close();
}

void Daemon::receiveLoop() {
    const auto stallAfter = std::chrono::milliseconds(config_.source.frameTimeoutMs);
    auto last = Clock::now();
    FapSequenceGate gate;
    std::uint64_t ignoredSeen = 0;
    while (!stopping_) {
        auto packet = fapInput_->receive(100);
        const auto t = Clock::now();
        metrics_.fapPacketsIgnored += fapInput_->ignored() - ignoredSeen;
        ignoredSeen = fapInput_->ignored();
        if (!packet) {
            if (!sourceLost_ && t - last >= stallAfter) {
                markSourceLost("source: no FAP packet for " +
                               std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(t - last).count()) +
                               " ms; waiting for the sender");
            }
            continue;
        }
        // UDP may reorder or repeat: an older packet would show the past, and a stray one far
        // ahead must not lock the sender out (FapSequenceGate).
        if (!gate.accept(packet->sequence, t)) {
            ++metrics_.fapPacketsIgnored;
            continue;
        }
        last = t;
        markSourceBack("source: FAP packets again");
        ++metrics_.framesCaptured;
        if (captureQueue_.push(Captured{drivers::Frame(), std::move(packet), t})) {
            ++metrics_.framesQueueDropped;
        }
    }
    captureDone_ = true;
    captureQueue_.close();
}

void Daemon::emitOutput(const mpeg4::FapVector &faps, const cv::Mat *camera,
                        const track::TrackResult *result, Clock::time_point arrival,
                        bool fromFrame) {
    Output out;
    const auto t = Clock::now();
    const double cpu0 = threadCpu();
    // The head eases to the front and upright like the FAPs (about 95% of the way within
    // avatar.ease_seconds): roll, yaw and pitch alike.
    // Turns are shown from the visitor's own rest pose (HeadRest), not from the camera's axis.
    const double tn = now();
    if (result && result->newVisitor) headRest_.reset();
    if (result && result->hasFaps) {
        headShown_ = headRest_.relative(synth::HeadPose::fromFaps(result->hasHeadPitchYaw ? result->headPitch : 0.0,
                                                                  result->hasHeadPitchYaw ? result->headYaw : 0.0,
                                                                  result->headRoll));
    } else {
        headShown_ = synth::easedToRest(headShown_, tn - headTime_, setup_.easeSeconds);
    }
    headTime_ = tn;
    std::optional<synth::PerformerFrame> performer;
    if (camera && result && result->hasFaps) performer = synth::PerformerFrame{*camera, result->fps};
    cv::Mat &frame = freeFrame();
    if (auto r = setup_.renderer->render(faps, headShown_, performer ? &*performer : nullptr, frame); !r) {
        log::warn("render: " + r.error().message);
        return;
    }
    metrics_.addTiming(Stage::Render, std::chrono::duration<double>(Clock::now() - t).count());
    metrics_.addCpu(Stage::Render, threadCpu() - cpu0);
    out.avatar = frame;  // shared, not copied: the pool does not hand it out while it is held
    out.mayDiffer = setup_.renderer->touched();
    out.renderer = rendererGeneration_;
    // The preview (a copy of the camera frame, drawn on) only while someone watches it.
    if (camera && config_.http.preview && http_ && previewJpeg_.watchers() > 0) {
        cv::Mat p = camera->clone();
        if (result && (result->hasFace() || result->state == track::TrackState::Lost)) {
            const cv::Scalar colour = result->hasFaps ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 200, 255);
            const int radius = std::max(1, p.cols / 200);
            for (const Point &q : result->fps.points()) {
                cv::circle(p, cv::Point2d(q.x, q.y), radius, colour, cv::FILLED, cv::LINE_AA);
            }
        }
        out.preview = std::move(p);
    }
    if (camera && display_ && config_.output.displayInset) {
        out.inset = out.preview.empty() ? camera->clone() : out.preview;
    }
    out.faps = faps;
    out.state = machine_.state();
    out.sequence = outputSequence_++;
    out.time = now();
    out.arrival = arrival;
    out.fromFrame = fromFrame;
    if (outputQueue_.push(std::move(out))) ++metrics_.avatarFramesDropped;
}

cv::Mat &Daemon::freeFrame() {
    for (cv::Mat &m : framePool_) {
        // Held by the pool alone: the output queue, the output thread, the recorder and the
        // display have let it go. The acquire pairs with the release of their last reference
        // (cv::Mat::release's CV_XADD), so their reads of the pixels are done.
        if (m.empty() || !m.u || __atomic_load_n(&m.u->refcount, __ATOMIC_ACQUIRE) == 1) return m;
    }
    if (framePool_.size() < kFramePool) {
        framePool_.emplace_back();  // empty: the renderer starts it from the target
        return framePool_.back();
    }
    // Every pooled frame held (not expected: the queues hold fewer): a new one, not pooled.
    spareFrame_ = cv::Mat();
    return spareFrame_;
}

void Daemon::processLoop() {
    double lastIdle = -1.0;
    while (true) {
        heartbeatNs_ = Clock::now().time_since_epoch().count();
        {
            std::lock_guard<std::mutex> lock(pendingMutex_);
            if (pending_) {
                std::swap(setup_, *pending_);
                retired_.push_back(std::move(*pending_));
                pending_.reset();
                machine_.reset();
                framePool_.clear();  // frames of the old renderer
                ++rendererGeneration_;
                log::info("reload: new tracker, model and target in use");
            }
        }
        if (recalibrate_.exchange(false)) {
            setup_.tracker->reset();
            machine_.reset();
            log::info("recalibrate: the visitor is forgotten; the next face is calibrated afresh");
            setState(machine_.state());  // waiting, until the next frame finds the face again
        }
        auto item = captureQueue_.pop(kSlice);
        if (!item) {
            if (captureQueue_.closed()) break;
            if (sourceLost_ && now() - lastIdle >= kIdlePeriod) {
                lastIdle = now();
                const auto faps = machine_.onSourceLost(now());
                setState(machine_.state());
                metrics_.setFaps(faps);
                emitOutput(faps, nullptr, nullptr, Clock::now(), false);
            }
            continue;
        }
        if (item->packet) {
            const auto faps = machine_.onRemote(*parseDeviceState(item->packet->state), item->packet->faps);
            setState(machine_.state());
            metrics_.setFaps(faps);
            ++metrics_.framesProcessed;
            emitOutput(faps, nullptr, nullptr, item->arrival, true);
            continue;
        }
        auto bgr = item->frame.bgr();
        if (!bgr) {
            ++metrics_.badFrames;
            log::debug("frame " + std::to_string(item->frame.sequence()) + ": " + bgr.error().message);
            continue;
        }
        const cv::Mat image = *bgr;
        metrics_.addTiming(Stage::Capture, std::chrono::duration<double>(Clock::now() - item->arrival).count());
        // The tracker's filters need increasing times; a restarted source may restart its clock.
        double t = std::chrono::duration<double>(item->frame.timestamp()).count();
        if (t <= lastTrackTime_) t = lastTrackTime_ + 1e-3;
        lastTrackTime_ = t;
        const auto t1 = Clock::now();
        const double cpu1 = threadCpu();
        auto result = setup_.tracker->process(image, t);
        metrics_.addTiming(Stage::Track, std::chrono::duration<double>(Clock::now() - t1).count());
        metrics_.addCpu(Stage::Track, threadCpu() - cpu1);
        item->frame.release();  // the buffer goes back to the camera now
        if (!result) {
            ++metrics_.badFrames;
            log::debug("track: " + result.error().message);
            continue;
        }
        metrics_.fapsClamped += static_cast<std::uint64_t>(result->clampedFaps);
        const auto faps = machine_.onFrame(*result, now());
        setState(machine_.state());
        metrics_.setFaps(faps);
        ++metrics_.framesProcessed;
        emitOutput(faps, &image, &*result, item->arrival, true);
    }
    outputQueue_.close();
}

void Daemon::outputLoop() {
    while (true) {
        auto item = outputQueue_.pop(kSlice);
        if (!item) {
            if (outputQueue_.closed()) break;
            continue;
        }
        const auto t = Clock::now();
        const double cpu0 = threadCpu();
        // One JPEG of the avatar for whoever wants one: the viewers (when they took the last)
        // and an MJPEG video of the same quality (every frame).
        const std::uint64_t sent = metrics_.streamFramesSent.load();
        const bool forViewers = http_ && viewersWantAPicture(sent, t);
        const bool forVideo = video_ && video_->jpegQuality() == avatarEncoder_->quality();
        std::shared_ptr<const std::string> jpeg;
        if ((forViewers && avatarJpeg_.watchers() > 0) || forVideo) {
            // Only the part the renderer writes can differ from its previous picture (the whole
            // 640x994 avatar compared was 40% of this thread); after a reload, everything.
            const cv::Rect area = item->renderer == jpegRenderer_ ? item->mayDiffer
                                                                  : cv::Rect(0, 0, item->avatar.cols, item->avatar.rows);
            jpegRenderer_ = item->renderer;
            if (auto j = avatarEncoder_->encode(item->avatar, area); j) {
                jpeg = std::move(*j);
                ++metrics_.pageJpegsEncoded;
                metrics_.jpegTiles += static_cast<std::uint64_t>(avatarEncoder_->tiles());
                metrics_.jpegTilesEncoded += static_cast<std::uint64_t>(avatarEncoder_->tilesEncoded());
            } else {
                log::warn("output: " + j.error().message);
            }
        }
        if (video_) {
            video_->add(item->avatar, forVideo ? jpeg : nullptr);
            metrics_.videoFramesDropped = video_->dropped();
        }
        if (fapRecorder_) fapRecorder_->add(&item->faps);
        if (display_) display_->show(item->avatar, item->inset, visitorBanner(item->state));
        if (udp_) {
            FapPacket p;
            p.sequence = item->sequence;
            p.time = item->time;
            p.state = toString(item->state);
            p.faps = item->faps;
            udp_->send(p);
        }
        if (forViewers) publishForViewers(*item, std::move(jpeg), sent, t);
        const auto done = Clock::now();
        metrics_.addTiming(Stage::Output, std::chrono::duration<double>(done - t).count());
        metrics_.addCpu(Stage::Output, threadCpu() - cpu0);
        if (item->fromFrame) {
            metrics_.addTiming(Stage::EndToEnd, std::chrono::duration<double>(done - item->arrival).count());
        }
        ++metrics_.framesOutput;
        metrics_.tickOutput();
    }
    if (captureDone_ && !stopping_) finished_ = true;
}

bool Daemon::viewersWantAPicture(std::uint64_t sent, Clock::time_point now) const {
    // The page's JPEGs were the output stage's largest cost (benchmarks/README.md): they are
    // encoded only while an MJPEG viewer is connected, and only as fast as the viewers take
    // them: when no part was sent since the last picture was published, the viewers are still
    // busy with it (a slow link) and this frame is skipped; they get the next one, a frame period
    // later at most. A viewer that joins gets the last picture published at once, then the next.
    // Once a second a picture goes out regardless, so a viewer whose count was missed cannot
    // starve.
    if (avatarJpeg_.watchers() <= 0 && previewJpeg_.watchers() <= 0) return false;
    return !(jpegPublished_ && sent == jpegSentMark_ &&
             now - jpegAt_ < std::chrono::seconds(1));
}

void Daemon::publishForViewers(const Output &item, std::shared_ptr<const std::string> avatar,
                               std::uint64_t sent, Clock::time_point now) {
    if (avatar) avatarJpeg_.publish(std::move(avatar));
    if (!item.preview.empty() && previewJpeg_.watchers() > 0) {
        if (auto p = previewEncoder_->encode(item.preview); p) {
            previewJpeg_.publish(std::move(*p));
        } else {
            log::warn("output: preview: " + p.error().message);
        }
    }
    jpegPublished_ = true;
    jpegSentMark_ = sent;
    jpegAt_ = now;
}

Result<void> Daemon::stop() {
    if (!started_) return {};
    started_ = false;
    stopping_ = true;
    setState(DeviceState::Stopping);
    if (capture_.joinable()) capture_.join();
    captureQueue_.close();
    if (process_.joinable()) process_.join();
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
    retired_.clear();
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
        // Setups the processing thread retired are no longer used: destroyed here, off the frame
        // path. A pending one never taken is simply replaced.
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
    const double age =
        std::chrono::duration<double>(Clock::now().time_since_epoch() -
                                      Clock::duration(heartbeatNs_.load()))
            .count();
    if (started_ && age > kStaleSeconds) {
        return {false, "processing stalled for " + std::to_string(static_cast<int>(age)) + " s"};
    }
    return {true, toString(metrics_.state())};
}

}  // namespace ftd::firmware
