#pragma once
// Daemon: the device pipeline of ftd-puppet, from the camera to the outputs.
//
//   capture thread     source->nextFrame() -> captureQueue          (only enqueues)
//   processing thread  captureQueue -> tracker -> StateMachine -> renderQueue
//   render thread      renderQueue -> head pose, renderer -> outputQueue
//   output thread      outputQueue -> one JPEG of the avatar (JpegEncoder: only the tiles
//                      that changed) when the viewers want one or the video stores it; the
//                      HTTP channels (/stream.mjpg, /preview.mjpg), .fap recorder, UDP FAPs,
//                      the kiosk's screen (output.display: hands the frame to the display's
//                      own thread), the video (hands picture and JPEG to the recorder)
//   record thread      VideoRecorder: output.video, behind a queue of its own (a disk stall
//                      drops recorded frames, never delays the live path)
//   HTTP threads       HttpServer (accept + one per connection)
//
// Tracking and rendering are two threads so that a board's second core tracks frame n+1 while
// frame n is rendered: a frame's latency is still track + render + output, but a slow render no
// longer holds up the tracker (whose filters and calibration want every frame) and the two
// costs no longer add up against the frame period.
//
// The three queues hold PipelineSettings::queueDepth items and drop the oldest, so the avatar
// shown is always from the newest frame the stages could take: the live path never falls behind
// the camera; drops are counted (Metrics: framesQueueDropped, renderJobsDropped,
// avatarFramesDropped). The capture thread owns the source: on a stall or a disconnect it
// reports SourceLost, stops the source and restarts it with a backoff that doubles from
// source.retry_initial_ms to source.retry_max_ms. While no frames come, the processing thread
// keeps sending the render thread a few jobs a second so the avatar eases to rest and viewers
// see it.
//
// With source.uri = "udp:[HOST:]PORT" the device renders FAPs another device sends (its
// output.udp): the capture thread receives the datagrams instead of frames, the processing
// thread shows the sender's state and FAPs (no tracking), and when the packets stop for
// source.frame_timeout_ms the device reports SourceLost and the avatar eases to rest.
//
// Ownership across the threads: the processing thread alone uses the tracker (setup_), the
// StateMachine and the device state it sets; the render thread alone uses the renderer
// (renderSetup_), the frame pool and the head pose (headShown_, headRest_), so neither needs a
// lock on the frame path. Everything a render needs travels in its RenderJob, by value: the
// camera picture is moved into the job and the processing thread keeps no reference to it, so
// the render thread is the last to hold it (pixel_handoff.hpp: the other order is one TSan
// cannot see). A reload swaps the tracker on the processing thread and hands the renderer over
// in handoffs_, tagged with the generation of the first job tracked with the new tracker; the
// render thread takes it when that generation reaches it, so tracker and renderer change at
// the same frame even when the queue drops jobs (a renderer carried in a job would be lost with
// it). Each thread retires what it replaced into retired_, and only the control thread destroys
// retired setups: by then no thread uses them.
//
// start() turns OpenCV's own worker pool off for the process (cv::setNumThreads(0)): the
// pipeline's threads use the cores, OpenCV's pool only added spinning (daemon.cpp).
//
// Life cycle: create() (setup; may fail with a one-line Error), start(), then any of
// requestReload() / finished() / health(), and stop() (within about a second: every wait is
// sliced at 100-200 ms; the video and .fap files are finished). stop() ends the threads in
// pipeline order, each one downstream of capture once its input queue is closed and drained, so
// no frame already taken is lost between two of them. Exceptions never leave a
// thread: each thread body catches everything, logs it and ends the pipeline (every queue is
// closed, health() then says why). The processing and render threads each beat a heartbeat at
// every loop (at least every 100 ms while idle), so health() fails when either is stuck inside
// the tracker or the renderer, not when it merely waits.
// Thread-safety: create/start/stop/reload from one control thread (main); metrics(),
// finished() and health() from any.

#include <atomic>
#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "core/common/result.hpp"
#include "core/face/face_landmarker.hpp"
#include "core/track/face_tracker.hpp"
#include "drivers/camera/open_source.hpp"
#include "drivers/sinks/frame_sink.hpp"
#include "drivers/sinks/jpeg_encoder.hpp"
#include "firmware/bounded_queue.hpp"
#include "firmware/config.hpp"
#include "firmware/device_state.hpp"
#include "firmware/fap_outputs.hpp"
#include "firmware/http_server.hpp"
#include "firmware/metrics.hpp"
#include "firmware/renderer.hpp"
#include "firmware/video_recorder.hpp"

namespace ftd::drivers {
class SdlDisplay;
}

namespace ftd::firmware {

// The operator's token (http.control_token_file): its first line, trimmed; InvalidArgument when
// shorter than 16 characters, NotFound when the file cannot be read (both name the key).
Result<std::string> readControlToken(const std::string &path);

// The portraits an operator may switch among: the image files (png, jpg, jpeg, bmp, webp, tif,
// tiff; not hidden) directly in `dir`, sorted by name, at most 500. Empty when `dir` cannot be
// read.
std::vector<std::string> listPortraits(const std::string &dir);
// The folder listPortraits() is given for `avatar`: avatar.targets_dir, else the target's folder.
std::string portraitsDir(const AvatarSettings &avatar);
// What the kiosk's screen tells the visitor in each state ("" = nothing: driving).
const char *visitorBanner(DeviceState state);

// What a reload can swap between two frames: the tracker (with its landmarker) and the renderer
// (model and target). Once running, the daemon splits it in two: the processing thread keeps the
// tracker half, the render thread the renderer half (the renderer only borrowed the landmarker
// while it was made).
struct Setup {
    std::unique_ptr<face::FaceLandmarker> landmarker;
    std::unique_ptr<track::FaceTracker> tracker;
    std::unique_ptr<Renderer> renderer;
    // avatar.ease_seconds of the config it was loaded from: the render thread reads it here,
    // never from the daemon's config, which a reload rewrites from the control thread.
    double easeSeconds = 0.5;
};
// Makes the renderer for avatar.*; makeRenderer (renderer.hpp) on the device, a test double in
// the tests of the pipeline.
using RendererFactory = std::function<Result<std::unique_ptr<Renderer>>(const AvatarSettings &,
                                                                        face::FaceLandmarker &)>;
// Loads tracker.* and avatar.* of `config` (reads the dlib model, then `factory`).
Result<Setup> loadSetup(const Config &config, const RendererFactory &factory);

class Daemon {
  public:
    // Loads the setup, opens the source (a source that is absent now is retried once started,
    // except for a bad URI or a missing clip), the outputs and the HTTP server.
    static Result<std::unique_ptr<Daemon>> create(const Config &config, RendererFactory factory,
                                                  drivers::SourceEnvironment env = {});
    ~Daemon();
    Daemon(const Daemon &) = delete;
    Daemon &operator=(const Daemon &) = delete;

    void start();
    // Stops the threads, finishes the files; returns the first error closing them.
    Result<void> stop();
    // Applies a new config's tracker.* and avatar.* between two frames; on failure the running
    // setup stays and the Error says why. Other sections need a restart (logged when changed).
    // reload() = loadSetup(config, factory()) then applyReload(): the load takes seconds (dlib's
    // model, the portrait's enrolment), so ftd-puppet runs it on a thread of its own, keeping
    // its control loop (signals, watchdog) free, and calls applyReload() with the result.
    Result<void> reload(const Config &config);
    Result<void> applyReload(const Config &config, Setup setup);
    const RendererFactory &factory() const { return factory_; }

    // The operator's controls (POST /control/..., http_server.hpp), when http.control_token_file
    // is set. "recalibrate" is the daemon's own: the next frame forgets the visitor, who is
    // calibrated afresh. The others ("reload", "target") go to `handler`, which ftd-puppet's
    // control loop sets (it owns reloads). Requires: set before start(); `handler` is called
    // from HTTP threads and must be thread-safe.
    using ControlHandler = std::function<ControlAnswer(const std::string &action, const std::string &body)>;
    void setControlHandler(ControlHandler handler) { controlHandler_ = std::move(handler); }
    // The visitor is forgotten at the next frame (any thread).
    void requestRecalibration() { recalibrate_ = true; }

    bool finished() const { return finished_; }  // a clip ended (or a thread failed)
    std::pair<bool, std::string> health() const;
    Metrics &metrics() { return metrics_; }
    int httpPort() const { return http_ ? http_->port() : 0; }
    int fapInputPort() const { return fapInput_ ? fapInput_->port() : 0; }  // a udp: source
    const Config &config() const { return config_; }

  private:
    struct Captured {
        drivers::Frame frame;  // empty for a FAP packet
        std::optional<FapPacket> packet;
        // When the frame was taken: the driver's time stamp when it is on this clock (cameras,
        // real-time replay), else the time it reached the capture thread. Latency counts from it.
        std::chrono::steady_clock::time_point arrival;
    };
    // One avatar frame to render: what the processing thread knew of it (the render thread
    // reads nothing of the processing thread's own state).
    struct RenderJob {
        mpeg4::FapVector faps{};
        cv::Mat camera;  // the frame tracked; empty for a FAP packet or an idle render
        std::optional<track::TrackResult> result;  // the tracker's, with `camera`
        // Visitors the tracker started so far: a change resets the rest pose (headRest_). A
        // count, not the frame's newVisitor flag, which a dropped job would take with it.
        std::uint64_t visitors = 0;
        DeviceState state = DeviceState::Starting;
        std::chrono::steady_clock::time_point arrival;
        bool fromFrame = false;  // false: an idle render while the source is lost
        // The setup it was tracked with (+1 per reload): rendered with that setup's renderer.
        std::uint64_t generation = 0;
    };
    struct Output {
        cv::Mat avatar, preview;
        cv::Mat inset;  // the camera for the kiosk screen's inset (output.display_inset)
        mpeg4::FapVector faps{};
        DeviceState state = DeviceState::Starting;
        std::uint64_t sequence = 0;
        double time = 0.0;  // seconds since start
        std::chrono::steady_clock::time_point arrival;
        bool fromFrame = false;  // false: an idle render while the source is lost
        // Where the avatar may differ from the previous avatar of the same renderer
        // (Renderer::touched), and which renderer it is (counts reloads).
        cv::Rect mayDiffer;
        std::uint64_t renderer = 0;
    };

    Daemon(const Config &config, RendererFactory factory, drivers::SourceEnvironment env);
    Result<void> openFapInput();     // create(): a udp: source
    Result<void> openFrameSource();  // create(): any other source
    void captureLoop();
    void receiveLoop();  // the capture thread of a udp: source
    // The capture thread's record of a lost source (it alone writes sourceLost_): each loss and
    // each return is counted and logged once. An empty `warning` counts without logging (a
    // camera absent at boot, retried quietly). True when the state changed.
    bool markSourceLost(const std::string &warning);
    bool markSourceBack(const std::string &message);
    void processLoop();
    // A job of what the processing thread knows now (its visitors, state and setup generation);
    // the caller adds the frame's camera picture and TrackResult. The control thread before
    // start(), then the processing thread.
    RenderJob renderJob(const mpeg4::FapVector &faps, std::chrono::steady_clock::time_point arrival,
                        bool fromFrame) const;
    // Hands a job to the render thread (any thread before start(), then the processing thread).
    void queueRender(RenderJob job);
    void renderLoop();
    void render(RenderJob &job);  // the render thread: one avatar frame to the outputs
    // The render thread: takes the renderer of `generation` from handoffs_, retiring those it
    // replaces and the frames they drew.
    void useRendererOf(std::uint64_t generation);
    void outputLoop();
    // Whether the page's MJPEG viewers want a picture now, `sent` parts having gone out so far
    // (output thread).
    bool viewersWantAPicture(std::uint64_t sent, std::chrono::steady_clock::time_point now) const;
    // The avatar's JPEG (encoded once for the viewers and the video) and the preview's, to the
    // page (output thread).
    void publishForViewers(const Output &item, std::shared_ptr<const std::string> avatar,
                           std::uint64_t sent, std::chrono::steady_clock::time_point now);
    void guarded(const char *name, void (Daemon::*body)());
    void setState(DeviceState s);
    double now() const;
    ControlAnswer control(const std::string &action, const std::string &body);
    void publishAbout();

    Config config_;
    RendererFactory factory_;
    drivers::SourceEnvironment env_;
    std::unique_ptr<drivers::FrameSource> source_;
    double sourceFps_ = 0.0;  // the frame rate the source reported when opened; 0 unknown
    std::optional<UdpFapReceiver> fapInput_;  // a udp: source, instead of source_
    Setup setup_;        // the processing thread's half: landmarker and tracker
    Setup renderSetup_;  // the render thread's half: renderer and easeSeconds
    std::mutex pendingMutex_;  // guards pending_, handoffs_ and retired_
    std::optional<Setup> pending_;  // a reloaded setup, taken by the processing thread
    // Renderer halves of the setups the processing thread took, oldest first, each with the
    // generation of the first job to render with it; taken by the render thread.
    std::deque<std::pair<std::uint64_t, Setup>> handoffs_;
    std::vector<Setup> retired_;    // halves replaced, destroyed by the control thread
    std::uint64_t trackGeneration_ = 0;  // processing thread: +1 per reload taken
    std::uint64_t visitors_ = 0;         // processing thread: visitors the tracker started

    Metrics metrics_;
    StateMachine machine_;
    BoundedQueue<Captured> captureQueue_;
    BoundedQueue<RenderJob> renderQueue_;
    BoundedQueue<Output> outputQueue_;
    JpegChannel avatarJpeg_, previewJpeg_;
    std::unique_ptr<HttpServer> http_;
    std::unique_ptr<VideoRecorder> video_;
    // The output thread's encoders at http.jpeg_quality: the avatar's (shared by the viewers and
    // an MJPEG video of the same quality) and the camera preview's.
    std::unique_ptr<drivers::JpegEncoder> avatarEncoder_, previewEncoder_;
    std::optional<FapRecorder> fapRecorder_;
    std::optional<UdpFapSender> udp_;
    std::unique_ptr<drivers::SdlDisplay> display_;
    ControlHandler controlHandler_;
    std::atomic<bool> recalibrate_{false};
    Result<void> outputError_;

    std::atomic<bool> stopping_{false};
    std::atomic<bool> finished_{false};
    std::atomic<bool> sourceLost_{false};
    std::atomic<bool> captureDone_{false};
    // Steady-clock times (ns) the processing and the render thread last looped: health().
    std::atomic<std::int64_t> heartbeatNs_{0}, renderHeartbeatNs_{0};
    mutable std::mutex failureMutex_;
    std::string failure_;
    std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
    std::thread capture_, process_, render_, output_;
    // The avatar frames rendered into (render thread). Renderer::render takes any earlier
    // frame of the renderer and rewrites what differs from the target, so a frame nobody holds
    // any more is rendered into again: no full-frame copy per frame (a 640x994 portrait is 1.9 MB).
    static constexpr std::size_t kFramePool = 24;
    cv::Mat &freeFrame();
    std::vector<cv::Mat> framePool_;
    cv::Mat spareFrame_;
    std::uint64_t rendererGeneration_ = 0;  // render thread: the generation of renderSetup_
    // Output thread: the renderer of the last avatar JPEG (its picture is the encoder's previous
    // one; another renderer's is compared whole). None yet: the first is encoded whole anyway.
    std::uint64_t jpegRenderer_ = ~std::uint64_t{0};
    // The head pose the avatar shows: the visitor's while driving, else easing back to the front
    // and upright (render thread only).
    synth::HeadPose headShown_;
    double headTime_ = 0;
    synth::HeadRest headRest_;  // the visitor's rest pose: the avatar shows turns from it
    std::uint64_t headVisitors_ = 0;  // RenderJob::visitors when headRest_ was last reset
    // The visitor's FAPUs from their last tracked frame, kept while the avatar eases to rest
    // after losing them (the mouth keeps their proportion: SynthOptions::mouthByEyeSeparation);
    // reset with headRest_.
    std::optional<mpeg4::Fapus> visitorUnits_;
    cv::Size avatarSize_;
    std::uint64_t outputSequence_ = 0;  // render thread
    double lastTrackTime_ = -1.0;       // processing thread
    // publishForViewers() (output thread only): metrics_.streamFramesSent when the last picture
    // was published, and when.
    bool jpegPublished_ = false;
    std::uint64_t jpegSentMark_ = 0;
    std::chrono::steady_clock::time_point jpegAt_{};
    // Written by start()/stop() on the control thread, read by health() from the HTTP threads
    // (and the watchdog): atomic, or /healthz during a stop is a data race (TSan saw it).
    std::atomic<bool> started_{false};
};

}  // namespace ftd::firmware
