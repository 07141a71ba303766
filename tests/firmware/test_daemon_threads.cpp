// The daemon's control thread against its HTTP threads: what a viewer or systemd's watchdog may
// ask while the control thread stops the pipeline. Meant for ThreadSanitizer
// (the tsan preset) as much as for the plain build: the assertions are loose, the races are what
// TSan looks for.
#include <atomic>
#include <thread>

#include <gtest/gtest.h>

#include "firmware/daemon.hpp"
#include "tests/drivers/clip_helpers.hpp"
#include "tests/firmware/fake_renderer.hpp"
#include "tests/firmware/http_client.hpp"

using namespace ftd;
using namespace ftd::firmware;
using namespace std::chrono_literals;

namespace {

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
// reload (the processing thread swaps the setup) and a stop with the viewers still connected.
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

}  // namespace
