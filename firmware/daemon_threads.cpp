// The daemon's threads (Daemon::start() starts them): capture (frames from the source, or
// FAPs from a .fap input), processing (tracking and the state machine), render (the avatar) and
// output (the page's JPEG, the video, the FAP outputs, the screen). Each stage's CPU is timed on
// its own thread.
#include "firmware/daemon.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/mpeg4/fap_file.hpp"
#include "core/synth/synthesizer.hpp"
#include "drivers/display/sdl_display.hpp"
#include "firmware/frame_screen.hpp"
#include "firmware/log.hpp"
#include "firmware/pixel_handoff.hpp"

namespace ftd::firmware {
namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kSlice = std::chrono::milliseconds(100);
// While the source is lost the avatar keeps being rendered at this period (eases to rest).
constexpr double kIdlePeriod = 0.1;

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

// Sleeps up to `d`, waking early when `stop` turns true.
void sleepUnless(const std::atomic<bool> &stop, std::chrono::milliseconds d) {
    const auto end = Clock::now() + d;
    while (!stop && Clock::now() < end) {
        std::this_thread::sleep_for(std::min<Clock::duration>(kSlice, end - Clock::now()));
    }
}

}  // namespace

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

Daemon::RenderJob Daemon::renderJob(const mpeg4::FapVector &faps, Clock::time_point arrival,
                                     bool fromFrame) const {
    RenderJob j;
    j.faps = faps;
    j.visitors = visitors_;
    j.state = machine_.state();
    j.arrival = arrival;
    j.fromFrame = fromFrame;
    j.generation = trackGeneration_;
    return j;
}

void Daemon::queueRender(RenderJob job) {
    if (renderQueue_.push(std::move(job))) ++metrics_.renderJobsDropped;
}

void Daemon::renderLoop() {
    while (true) {
        renderHeartbeatNs_ = Clock::now().time_since_epoch().count();
        auto job = renderQueue_.pop(kSlice);
        if (!job) {
            if (renderQueue_.closed()) break;
            continue;
        }
        if (job->generation != rendererGeneration_) useRendererOf(job->generation);
        render(*job);
    }
    outputQueue_.close();
}

void Daemon::useRendererOf(std::uint64_t generation) {
    {
        std::lock_guard<std::mutex> lock(pendingMutex_);
        // Every handoff up to this generation: a reload followed by another before any of its
        // jobs was rendered (or all were dropped) leaves a renderer that is never used.
        while (!handoffs_.empty() && handoffs_.front().first <= generation) {
            std::swap(renderSetup_, handoffs_.front().second);
            retired_.push_back(std::move(handoffs_.front().second));
            handoffs_.pop_front();
        }
    }
    // Frames of the old renderer: the new one starts its own from its target.
    for (const cv::Mat &m : framePool_) takePixelsBack(m);
    framePool_.clear();
    rendererGeneration_ = generation;
}

void Daemon::render(RenderJob &job) {
    Output out;
    const auto t = Clock::now();
    const double cpu0 = threadCpu();
    const cv::Mat *camera = job.camera.empty() ? nullptr : &job.camera;
    const track::TrackResult *result = job.result ? &*job.result : nullptr;
    // The head eases to the front and upright like the FAPs (about 95% of the way within
    // avatar.ease_seconds): roll, yaw and pitch alike.
    // Turns are shown from the visitor's own rest pose (HeadRest), not from the camera's axis.
    const double tn = now();
    if (job.visitors != headVisitors_) {
        headRest_.reset();
        visitorUnits_.reset();
        headVisitors_ = job.visitors;
    }
    if (result && result->hasFaps) {
        headShown_ = headRest_.relative(synth::HeadPose::fromFaps(result->hasHeadPitchYaw ? result->headPitch : 0.0,
                                                                  result->hasHeadPitchYaw ? result->headYaw : 0.0,
                                                                  result->headRoll));
    } else {
        headShown_ = synth::easedToRest(headShown_, tn - headTime_, renderSetup_.easeSeconds);
    }
    headTime_ = tn;
    std::optional<synth::PerformerFrame> performer;
    if (result && result->hasFaps) {
        visitorUnits_ = result->fapus;
        if (camera) performer = synth::PerformerFrame{*camera, result->fps, visitorUnits_};
    } else if (visitorUnits_ && (result || !job.fromFrame)) {
        // While the face is lost or the source gone, the easing to rest keeps the visitor's units
        // (a drawn mouth: no picture); a remote FAP packet is in its sender's units, MPEG-4's.
        performer = synth::PerformerFrame{cv::Mat(), {}, visitorUnits_};
    }
    cv::Mat &frame = freeFrame();
    if (auto r = renderSetup_.renderer->render(job.faps, headShown_, performer ? &*performer : nullptr, frame); !r) {
        log::warn("render: " + r.error().message);
        return;
    }
    metrics_.addTiming(Stage::Render, std::chrono::duration<double>(Clock::now() - t).count());
    metrics_.addCpu(Stage::Render, threadCpu() - cpu0);
    out.avatar = frame;  // shared, not copied: the pool does not hand it out while it is held
    out.mayDiffer = renderSetup_.renderer->touched();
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
    out.faps = job.faps;
    out.state = job.state;
    out.sequence = outputSequence_++;
    out.time = now();
    out.arrival = job.arrival;
    out.fromFrame = job.fromFrame;
    if (outputQueue_.push(std::move(out))) ++metrics_.avatarFramesDropped;
}

cv::Mat &Daemon::freeFrame() {
    for (cv::Mat &m : framePool_) {
        // Held by the pool alone: the output queue, the output thread, the recorder and the
        // display have let it go. The acquire pairs with the release of their last reference
        // (cv::Mat::release's CV_XADD), so their reads of the pixels are done.
        if (m.empty() || !m.u || __atomic_load_n(&m.u->refcount, __ATOMIC_ACQUIRE) == 1) {
            takePixelsBack(m);
            return m;
        }
    }
    if (framePool_.size() < kFramePool) {
        framePool_.emplace_back();  // empty: the renderer starts it from the target
        return framePool_.back();
    }
    // Every pooled frame held (not expected: the queues hold fewer): a new one, not pooled.
    takePixelsBack(spareFrame_);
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
                // The renderer goes to the render thread, which takes it with the first job of
                // the new tracker: jobs already queued are still rendered with the old one.
                Setup part;
                part.renderer = std::move(pending_->renderer);
                part.easeSeconds = pending_->easeSeconds;
                handoffs_.emplace_back(++trackGeneration_, std::move(part));
                std::swap(setup_, *pending_);
                retired_.push_back(std::move(*pending_));
                pending_.reset();
                machine_.reset();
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
                queueRender(renderJob(faps, Clock::now(), false));
            }
            continue;
        }
        if (item->packet) {
            const auto faps = machine_.onRemote(*parseDeviceState(item->packet->state), item->packet->faps);
            setState(machine_.state());
            metrics_.setFaps(faps);
            ++metrics_.framesProcessed;
            queueRender(renderJob(faps, item->arrival, true));
            continue;
        }
        cv::Mat image;
        {
            auto bgr = item->frame.bgr();
            if (!bgr) {
                ++metrics_.badFrames;
                log::debug("frame " + std::to_string(item->frame.sequence()) + ": " + bgr.error().message);
                continue;
            }
            image = *bgr;
        }
        const auto arrival = item->arrival;
        metrics_.addTiming(Stage::Capture, std::chrono::duration<double>(Clock::now() - arrival).count());
        // The tracker's filters need increasing times; a restarted source may restart its clock.
        double t = std::chrono::duration<double>(item->frame.timestamp()).count();
        if (t <= lastTrackTime_) t = lastTrackTime_ + 1e-3;
        lastTrackTime_ = t;
        const auto t1 = Clock::now();
        const double cpu1 = threadCpu();
        auto result = setup_.tracker->process(image, t);
        metrics_.addTiming(Stage::Track, std::chrono::duration<double>(Clock::now() - t1).count());
        metrics_.addCpu(Stage::Track, threadCpu() - cpu1);
        // The buffer goes back to the camera now, and the frame's cached picture with it: from
        // here `image` is the only reference, moved into the job, so the render thread is the
        // last to let the pixels go (pixel_handoff.hpp).
        item.reset();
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
        if (result->newVisitor) ++visitors_;
        RenderJob j = renderJob(faps, arrival, true);
        j.camera = std::move(image);
        j.result = std::move(*result);
        queueRender(std::move(j));
    }
    renderQueue_.close();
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
        donePixels(item->avatar);  // the render thread may render into it once we let it go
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

}  // namespace ftd::firmware
