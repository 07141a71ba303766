// The daemon's control thread against its HTTP threads: what a viewer or systemd's watchdog may
// ask while the control thread stops the pipeline; and the processing thread against the render
// thread: tracking while a render is busy, a reload between the two, a render that never ends.
// Meant for ThreadSanitizer (the tsan preset) as much as for the plain build: the assertions are
// loose, the races are what TSan looks for. No assertion depends on how fast anything runs: the
// renderer doubles wait for what the other threads did, and every wait's deadline only turns a
// hang into a failure.
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include <opencv2/videoio.hpp>

#include <gtest/gtest.h>

#include "firmware/daemon.hpp"
#include "tests/drivers/clip_helpers.hpp"
#include "tests/firmware/fake_renderer.hpp"
#include "tests/firmware/http_client.hpp"

using namespace ftd;
using namespace ftd::firmware;
using namespace std::chrono_literals;

namespace {

using SteadyClock = std::chrono::steady_clock;

// Waits (polling) until `done()` or `limit` passed; returns done().
template <typename F>
bool waitFor(F done, std::chrono::seconds limit) {
    const auto end = SteadyClock::now() + limit;
    while (!done() && SteadyClock::now() < end) std::this_thread::sleep_for(2ms);
    return done();
}

Config loopingClip(const ftd::test::TempDir &dir) {
    EXPECT_TRUE(ftd::test::writeVideo(dir / "clip.avi", 50, 25.0, {64, 48}));
    Config c;
    c.source.uri = "replay:" + (dir / "clip.avi") + "?realtime=1&loop=1";
    c.tracker.landmarks = FTD_DLIB_LANDMARKS;
    c.pipeline.queueDepth = 2;
    c.http.enabled = false;
    return c;
}

// What the OverlapRenderer saw. It holds its first render (the target at rest, queued by
// start()) until the tracker has taken kHeld frames, and each later one until the tracker has
// taken one more frame: both can only happen while the render is under way if tracking and
// rendering run on two threads (on one, each wait times out).
struct Overlap {
    static constexpr std::uint64_t kHeld = 10;
    std::atomic<const Metrics *> metrics{nullptr};
    std::atomic<bool> release{false};  // renders stop waiting
    std::atomic<int> renders{0}, overlapped{0}, timedOut{0};
    std::atomic<std::uint64_t> droppedWhileHeld{0};
};

class OverlapRenderer final : public Renderer {
  public:
    explicit OverlapRenderer(std::shared_ptr<Overlap> o) : o_(std::move(o)) {}
    Result<void> render(const mpeg4::FapVector &, const synth::HeadPose &, const synth::PerformerFrame *,
                        cv::Mat &frame) override {
        const Metrics &m = *o_->metrics.load();
        const std::uint64_t before = m.framesProcessed.load();
        const std::uint64_t want = ++o_->renders == 1 ? Overlap::kHeld : before + 1;
        if (!o_->release) {
            if (waitFor([&] { return o_->release || m.framesProcessed.load() >= want; }, 10s)) {
                if (o_->renders == 1) {
                    o_->droppedWhileHeld = m.renderJobsDropped.load();
                } else {
                    ++o_->overlapped;
                }
            } else {
                ++o_->timedOut;
                o_->release = true;
            }
        }
        frame.create(size(), CV_8UC3);
        frame.setTo(cv::Scalar::all(128));
        return {};
    }
    cv::Size size() const override { return {96, 128}; }

  private:
    std::shared_ptr<Overlap> o_;
};

// Renderers that tell which of them drew each frame (a grey level each), what each was given to
// draw into and where they were destroyed; one of them can be held inside render().
struct Tags {
    const std::thread::id control = std::this_thread::get_id();  // the test's: the control thread
    std::mutex mutex;
    std::condition_variable changed;
    std::vector<int> rendered;  // the renderer of each render, in order
    int held = 0;               // the renderer whose render() waits while this is its id
    bool holding = false;       // it is waiting
    int made = 0, destroyed = 0;
    std::atomic<int> inside{0};    // the renderer in render() now
    std::atomic<int> foreign{0};   // frames given to draw into that another renderer drew
    std::atomic<int> destroyedInUse{0}, destroyedElsewhere{0};
    int count(int id) {
        std::lock_guard<std::mutex> lock(mutex);
        return static_cast<int>(std::count(rendered.begin(), rendered.end(), id));
    }
    void hold(int id) {
        std::lock_guard<std::mutex> lock(mutex);
        held = id;
        changed.notify_all();
    }
    bool waitHolding(std::chrono::seconds limit) {
        std::unique_lock<std::mutex> lock(mutex);
        return changed.wait_for(lock, limit, [&] { return holding; });
    }
};
constexpr int kLevelStep = 40;  // renderer n draws grey n * 40

class TaggedRenderer final : public Renderer {
  public:
    TaggedRenderer(std::shared_ptr<Tags> t, int id) : t_(std::move(t)), id_(id) {}
    ~TaggedRenderer() override {
        if (t_->inside == id_) ++t_->destroyedInUse;
        if (std::this_thread::get_id() != t_->control) ++t_->destroyedElsewhere;
        std::lock_guard<std::mutex> lock(t_->mutex);
        ++t_->destroyed;
    }
    Result<void> render(const mpeg4::FapVector &, const synth::HeadPose &, const synth::PerformerFrame *,
                        cv::Mat &frame) override {
        t_->inside = id_;
        const int level = id_ * kLevelStep;
        if (!frame.empty() && frame.at<cv::Vec3b>(0, 0)[0] != level) ++t_->foreign;
        {
            std::unique_lock<std::mutex> lock(t_->mutex);
            if (t_->held == id_) {
                t_->holding = true;
                t_->changed.notify_all();
                t_->changed.wait_for(lock, 30s, [&] { return t_->held != id_; });
                t_->holding = false;
            }
        }
        frame.create(size(), CV_8UC3);
        frame.setTo(cv::Scalar::all(level));
        {
            std::lock_guard<std::mutex> lock(t_->mutex);
            t_->rendered.push_back(id_);
        }
        t_->inside = 0;
        return {};
    }
    cv::Size size() const override { return {96, 128}; }

  private:
    std::shared_ptr<Tags> t_;
    int id_;
};

RendererFactory taggedFactory(std::shared_ptr<Tags> t) {
    return [t](const AvatarSettings &, face::FaceLandmarker &) -> Result<std::unique_ptr<Renderer>> {
        int id = 0;
        {
            std::lock_guard<std::mutex> lock(t->mutex);
            id = ++t->made;
        }
        return std::unique_ptr<Renderer>(new TaggedRenderer(t, id));
    };
}

TEST(DaemonThreads, HealthAndStatusAreServedWhileTheDaemonStops) {
    ftd::test::TempDir dir;
    ASSERT_TRUE(ftd::test::writeVideo(dir / "clip.avi", 250, 25.0, {64, 48}));
    Config c;
    c.source.uri = "replay:" + (dir / "clip.avi") + "?realtime=1";
    c.tracker.landmarks = FTD_DLIB_LANDMARKS;
    c.http.port = 0;
    auto d = Daemon::create(c, ftd::testing::fakeRendererFactory());
    ASSERT_TRUE(d) << d.error().message;
    (*d)->start();
    const int port = (*d)->httpPort();
    ASSERT_GT(port, 0);

    // Polls the routes that read the daemon's own state (not only Metrics) until told to stop.
    std::atomic<bool> done{false};
    std::atomic<int> answered{0};
    std::thread poller([&] {
        while (!done) {
            if (!ftd::testing::httpGet(port, "/healthz").empty()) ++answered;
            ftd::testing::httpGet(port, "/status.json");
        }
    });
    // And health() called directly, as the header allows from any thread: TSan treats socket
    // I/O as synchronisation, so the HTTP route alone can hide a race with the control thread.
    std::atomic<int> healthy{0};
    std::thread watchdog([&] {
        while (!done) {
            if ((*d)->health().first) ++healthy;
            std::this_thread::sleep_for(1ms);
        }
    });
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (answered < 3 && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(10ms);
    }
    EXPECT_GE(answered.load(), 3);
    ASSERT_TRUE((*d)->stop());
    done = true;
    poller.join();
    watchdog.join();
    EXPECT_GT(healthy.load(), 0);
    // Stopping is final: frames still in flight did not take the state back.
    EXPECT_EQ((*d)->metrics().state(), DeviceState::Stopping);
}

// Every thread at work at once: the camera unplugged and back (the capture thread reopens it),
// viewers on both MJPEG streams (the output thread publishes, connection threads send), a
// reload (the processing thread swaps the tracker, the render thread the renderer) and a stop with
// the viewers still connected.
// The counts are not checked: under TSan a realtime replay skips many frames.
TEST(DaemonThreads, ReloadUnplugAndViewersAllAtOnce) {
    ftd::test::TempDir dir;
    ASSERT_TRUE(ftd::test::writeVideo(dir / "clip.avi", 50, 25.0, {64, 48}));
    Config c;
    // Looping: the clip must outlast the reload, which reads dlib's model again.
    c.source.uri = "replay:" + (dir / "clip.avi") + "?realtime=1&loop=1&faults=disconnect=10+300ms";
    c.source.frameTimeoutMs = 300;
    c.source.retryInitialMs = 50;
    c.source.retryMaxMs = 200;
    c.tracker.landmarks = FTD_DLIB_LANDMARKS;
    c.http.port = 0;
    c.http.preview = true;
    c.output.fap = dir / "avatar.fap";
    auto d = Daemon::create(c, ftd::testing::fakeRendererFactory());
    ASSERT_TRUE(d) << d.error().message;
    (*d)->start();
    const int port = (*d)->httpPort();
    ASSERT_GT(port, 0);
    std::string avatar, preview;
    std::thread va([&] { avatar = ftd::testing::httpGet(port, "/stream.mjpg"); });
    std::thread vp([&] { preview = ftd::testing::httpGet(port, "/preview.mjpg"); });
    Metrics &m = (*d)->metrics();
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (m.streamFramesSent.load() < 4 && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(10ms);
    }
    EXPECT_TRUE((*d)->reload(c));
    // A few frames through the new setup (the processing thread takes it before its next frame).
    const auto processed = m.framesProcessed.load();
    const auto swapDeadline = std::chrono::steady_clock::now() + 30s;
    while (m.framesProcessed.load() < processed + 5 && !(*d)->finished() &&
           std::chrono::steady_clock::now() < swapDeadline) {
        std::this_thread::sleep_for(10ms);
    }
    ASSERT_TRUE((*d)->stop());  // ends both streams
    va.join();
    vp.join();
    EXPECT_EQ(m.reloads.load(), 1u);
    EXPECT_NE(avatar.find("--ftdframe"), std::string::npos);
    EXPECT_NE(preview.find("--ftdframe"), std::string::npos);
}

// Tracking frame n+1 overlaps rendering frame n: while a render waits, the tracker goes on, and
// the jobs it hands over meanwhile drop the oldest from the render queue and are counted.
TEST(DaemonThreads, TrackingGoesOnWhileARenderIsUnderWay) {
    ftd::test::TempDir dir;
    const Config c = loopingClip(dir);
    auto o = std::make_shared<Overlap>();
    auto d = Daemon::create(c, [o](const AvatarSettings &, face::FaceLandmarker &) -> Result<std::unique_ptr<Renderer>> {
        return std::unique_ptr<Renderer>(new OverlapRenderer(o));
    });
    ASSERT_TRUE(d) << d.error().message;
    Metrics &m = (*d)->metrics();
    o->metrics = &m;
    (*d)->start();
    EXPECT_TRUE(waitFor([&] { return o->overlapped >= 5 || o->timedOut > 0; }, 90s));
    o->release = true;
    ASSERT_TRUE((*d)->stop());
    EXPECT_EQ(o->timedOut.load(), 0) << "a render held up the tracker";
    EXPECT_GE(o->overlapped.load(), 5);
    // kHeld frames tracked during one render: all but the queue's two (and the one the render
    // thread may not have counted yet) were dropped, oldest first, and counted.
    EXPECT_GE(o->droppedWhileHeld.load(), Overlap::kHeld - 1 - 2);
    EXPECT_GE(m.renderJobsDropped.load(), o->droppedWhileHeld.load());
    EXPECT_NE(m.prometheus().find("\nftd_render_jobs_dropped_total " + std::to_string(m.renderJobsDropped.load()) + "\n"),
              std::string::npos);
}

// A reload while the render thread is busy with the old renderer and its queue drops jobs, and a
// second reload right after the first: the render thread changes renderer at one frame (never
// back), the new renderer never draws into the old one's frames, the last reload's renderer is
// the one left drawing, and every renderer is destroyed on the control thread, none while in use.
TEST(DaemonThreads, AReloadWhileRenderingChangesTheRendererAtOneFrame) {
    ftd::test::TempDir dir;
    Config c = loopingClip(dir);
    c.output.video = dir / "avatar.avi";  // what reached the outputs, in order
    auto t = std::make_shared<Tags>();
    const RendererFactory factory = taggedFactory(t);
    {
        auto d = Daemon::create(c, factory);
        ASSERT_TRUE(d) << d.error().message;
        // The setups of the two reloads, loaded beforehand (renderers 2 and 3) so that the second
        // is applied while the first is still on its way to the render thread.
        auto second = loadSetup(c, factory);
        auto third = loadSetup(c, factory);
        ASSERT_TRUE(second && third);
        Metrics &m = (*d)->metrics();
        (*d)->start();
        ASSERT_TRUE(waitFor([&] { return t->count(1) >= 3; }, 60s));  // frames of renderer 1 pooled
        t->hold(1);
        ASSERT_TRUE(t->waitHolding(60s));  // the render thread is inside renderer 1
        const auto dropped = m.renderJobsDropped.load();
        ASSERT_TRUE((*d)->applyReload(c, std::move(*second)));
        // Frames tracked after the reload: the processing thread has taken it.
        auto processed = m.framesProcessed.load();
        ASSERT_TRUE(waitFor([&] { return m.framesProcessed.load() >= processed + 3; }, 60s));
        // Destroys what the threads retired so far; renderer 1 is still drawing.
        ASSERT_TRUE((*d)->applyReload(c, std::move(*third)));
        processed = m.framesProcessed.load();
        ASSERT_TRUE(waitFor([&] { return m.framesProcessed.load() >= processed + 3; }, 60s));
        EXPECT_GT(m.renderJobsDropped.load(), dropped) << "the render queue was not full";
        t->hold(0);
        EXPECT_TRUE(waitFor([&] { return t->count(3) >= 5; }, 60s)) << "the last reload's renderer is not drawing";
        ASSERT_TRUE((*d)->stop());
        EXPECT_EQ(m.reloads.load(), 2u);
    }
    EXPECT_EQ(t->foreign.load(), 0) << "a renderer was given another renderer's frame";
    EXPECT_EQ(t->destroyedInUse.load(), 0) << "a renderer was destroyed while it rendered";
    EXPECT_EQ(t->destroyedElsewhere.load(), 0) << "a renderer was destroyed off the control thread";
    EXPECT_EQ(t->destroyed, t->made);
    ASSERT_FALSE(t->rendered.empty());
    EXPECT_TRUE(std::is_sorted(t->rendered.begin(), t->rendered.end())) << "an older renderer drew after a newer one";
    EXPECT_EQ(t->rendered.front(), 1);
    EXPECT_EQ(t->rendered.back(), 3);
    // At the outputs too (the video, written by the output and record threads): each frame's
    // renderer from its grey level, never an older one after a newer one.
    cv::VideoCapture v(dir / "avatar.avi");
    ASSERT_TRUE(v.isOpened());
    std::vector<int> shown;
    for (cv::Mat f; v.read(f);) shown.push_back(static_cast<int>(std::lround(cv::mean(f)[0] / kLevelStep)));
    ASSERT_FALSE(shown.empty());
    EXPECT_TRUE(std::is_sorted(shown.begin(), shown.end()));
    EXPECT_EQ(shown.back(), 3);
}

// A render that never ends freezes the avatar while the processing thread goes on: health()
// says so (the watchdog then restarts the service), and is well again once the render returns.
TEST(DaemonThreads, AStuckRenderIsUnhealthy) {
    ftd::test::TempDir dir;
    const Config c = loopingClip(dir);
    auto t = std::make_shared<Tags>();
    t->held = 1;  // from the first render on
    auto d = Daemon::create(c, taggedFactory(t));
    ASSERT_TRUE(d) << d.error().message;
    (*d)->start();
    ASSERT_TRUE(t->waitHolding(60s));
    const auto processed = (*d)->metrics().framesProcessed.load();
    std::string why;
    EXPECT_TRUE(waitFor(
        [&] {
            auto [ok, message] = (*d)->health();
            why = message;
            return !ok;
        },
        60s));
    EXPECT_NE(why.find("rendering stalled"), std::string::npos) << why;
    EXPECT_GT((*d)->metrics().framesProcessed.load(), processed) << "the tracker stopped too";
    t->hold(0);
    EXPECT_TRUE(waitFor([&] { return (*d)->health().first; }, 60s));
    ASSERT_TRUE((*d)->stop());
}

}  // namespace
