// The pipeline end to end on small generated clips through the fake camera (replay, realtime),
// with the fault injector, and a Renderer test double (the synthesis has its own tests): frames
// in, out and dropped; the camera unplugged and back; a slow stage that must not make the live
// path fall behind; the outputs finished on stop; a prompt stop.
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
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

Config baseConfig(const std::string &clipUri) {
    Config c;
    c.source.uri = clipUri;
    c.source.frameTimeoutMs = 300;
    c.source.retryInitialMs = 50;
    c.source.retryMaxMs = 200;
    c.tracker.landmarks = FTD_DLIB_LANDMARKS;
    c.http.port = 0;
    return c;
}

// Runs until the clip ends (or `limit`), recording every state seen.
std::set<DeviceState> runToEnd(Daemon &d, std::chrono::seconds limit) {
    std::set<DeviceState> seen;
    const auto end = std::chrono::steady_clock::now() + limit;
    while (!d.finished() && std::chrono::steady_clock::now() < end) {
        seen.insert(d.metrics().state());
        std::this_thread::sleep_for(5ms);
    }
    return seen;
}

TEST(Daemon, ReplayWithAnUnplugAndReturn) {
    ftd::test::TempDir dir;
    ASSERT_TRUE(ftd::test::writeVideo(dir / "clip.avi", 50, 25.0, {64, 48}));
    Config c = baseConfig("replay:" + (dir / "clip.avi") + "?realtime=1&faults=disconnect=20+600ms");
    c.output.video = dir / "avatar.avi";
    c.output.fap = dir / "avatar.fap";
    auto d = Daemon::create(c, ftd::testing::fakeRendererFactory());
    ASSERT_TRUE(d) << d.error().message;
    (*d)->start();
    const int port = (*d)->httpPort();
    ASSERT_GT(port, 0);
    const auto seen = runToEnd(**d, 20s);
    ASSERT_TRUE((*d)->finished());
    Metrics &m = (*d)->metrics();
    EXPECT_TRUE(seen.count(DeviceState::SourceLost));
    EXPECT_TRUE(seen.count(DeviceState::Waiting));  // no face in the clip
    // A realtime replay is a live camera: the frames due while it was unplugged (600 ms, 15 at
    // 25 fps, plus the retry backoff) never come: 50 - 15 = 35 at most (33 measured).
    EXPECT_LE(m.framesCaptured.load(), 35u);
    EXPECT_GE(m.framesCaptured.load(), 28u);
    EXPECT_EQ(m.sourceLosses.load(), 1u);
    EXPECT_EQ(m.reconnects.load(), 1u);
    EXPECT_EQ(m.framesProcessed.load() + m.framesQueueDropped.load() + m.badFrames.load(),
              m.framesCaptured.load());
    // While the camera was away the avatar kept being rendered (idle frames), so more frames
    // went out than were processed.
    EXPECT_GT(m.framesOutput.load(), m.framesProcessed.load());
    EXPECT_NE(ftd::testing::httpGet(port, "/metrics").find("ftd_source_reconnects_total 1"),
              std::string::npos);
    ASSERT_TRUE((*d)->stop());
    // The files were finished: the video has every output frame, the .fap one line pair each.
    cv::VideoCapture v(dir / "avatar.avi");
    ASSERT_TRUE(v.isOpened());
    EXPECT_EQ(static_cast<std::uint64_t>(v.get(cv::CAP_PROP_FRAME_COUNT)), m.framesOutput.load());
    std::ifstream fap(dir / "avatar.fap");
    auto seq = mpeg4::readFap(fap, "avatar.fap");
    ASSERT_TRUE(seq) << seq.error().message;
    EXPECT_EQ(seq->frames.size(), m.framesOutput.load());
}

// The .fap header gives the rate the frames came at (a 30 fps clip), not output.video_fps (25).
TEST(Daemon, TheFapFileRecordsTheSourcesFrameRate) {
    ftd::test::TempDir dir;
    ASSERT_TRUE(ftd::test::writeVideo(dir / "clip.avi", 12, 30.0, {64, 48}));
    Config c = baseConfig("replay:" + (dir / "clip.avi") + "?realtime=0");
    c.http.enabled = false;
    c.output.fap = dir / "avatar.fap";
    ASSERT_EQ(c.output.videoFps, 25.0);
    auto d = Daemon::create(c, ftd::testing::fakeRendererFactory());
    ASSERT_TRUE(d) << d.error().message;
    (*d)->start();
    runToEnd(**d, 20s);
    ASSERT_TRUE((*d)->finished());
    ASSERT_TRUE((*d)->stop());
    std::ifstream fap(dir / "avatar.fap");
    auto seq = mpeg4::readFap(fap, "avatar.fap");
    ASSERT_TRUE(seq) << seq.error().message;
    EXPECT_EQ(seq->fps, 30.0);
    EXPECT_FALSE(seq->frames.empty());
}

TEST(Daemon, ASlowStageDropsOldFramesInsteadOfFallingBehind) {
    ftd::test::TempDir dir;
    ASSERT_TRUE(ftd::test::writeVideo(dir / "clip.avi", 75, 25.0, {64, 48}));
    Config c = baseConfig("replay:" + (dir / "clip.avi") + "?realtime=1");
    c.http.enabled = false;
    // Rendering takes 80 ms for frames 40 ms apart: half the frames must go. The renderer has a
    // thread of its own, so it is the render queue that drops them (the tracker, on frames
    // without a face, keeps up: how many it takes is left to a loaded machine).
    auto d = Daemon::create(c, ftd::testing::fakeRendererFactory(80ms));
    ASSERT_TRUE(d) << d.error().message;
    (*d)->start();
    runToEnd(**d, 20s);
    ASSERT_TRUE((*d)->finished());
    Metrics &m = (*d)->metrics();
    EXPECT_EQ(m.framesCaptured.load(), 75u);
    EXPECT_EQ(m.framesProcessed.load() + m.framesQueueDropped.load() + m.badFrames.load(), 75u);
    EXPECT_GT(m.renderJobsDropped.load(), 20u);
    EXPECT_LT(m.framesOutput.load(), 50u);
    // Latency stays bounded by the queues (2 frames each) and a few renders, not by the clip's
    // length: a pipeline that queued every frame would end about 3 s behind (75 frames at 80 ms
    // for 3 s of clip). Measured 0.2-0.3 s here; under ASan on a loaded machine more.
    const auto e2e = m.stage(Stage::EndToEnd);
    EXPECT_LT(e2e.max, 0.8) << "end-to-end latency grew: the live path fell behind";
    ASSERT_TRUE((*d)->stop());
}

TEST(Daemon, EncodesThePagesJpegsOnlyWhileAViewerWatches) {
    ftd::test::TempDir dir;
    ASSERT_TRUE(ftd::test::writeVideo(dir / "clip.avi", 50, 25.0, {64, 48}));
    Config c = baseConfig("replay:" + (dir / "clip.avi") + "?realtime=1&loop=1");
    auto d = Daemon::create(c, ftd::testing::fakeRendererFactory());
    ASSERT_TRUE(d) << d.error().message;
    (*d)->start();
    Metrics &m = (*d)->metrics();
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (m.framesOutput.load() < 10 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(10ms);
    ASSERT_GE(m.framesOutput.load(), 10u);
    EXPECT_EQ(m.pageJpegsEncoded.load(), 0u) << "pictures encoded for nobody";
    std::string stream;
    std::thread viewer([&] { stream = ftd::testing::httpGet((*d)->httpPort(), "/stream.mjpg"); });
    while (m.streamFramesSent.load() < 5 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(10ms);
    ASSERT_TRUE((*d)->stop());  // ends the stream
    viewer.join();
    EXPECT_GE(m.streamFramesSent.load(), 5u);
    EXPECT_GE(m.pageJpegsEncoded.load(), 5u);
    // Each part the viewer got was encoded once; frames before it connected were not encoded.
    EXPECT_LE(m.pageJpegsEncoded.load(), m.framesOutput.load() - 10);
    EXPECT_GE(ftd::testing::countOf(stream, "Content-Type: image/jpeg"), 5);
}

// With an MJPEG video of the page's quality, each frame is encoded once and the viewers are
// given the very JPEG the video stores (another quality: VideoRecorder's tests).
TEST(Daemon, TheVideoAndTheViewersShareOneJpegPerFrame) {
    ftd::test::TempDir dir;
    ASSERT_TRUE(ftd::test::writeVideo(dir / "clip.avi", 40, 25.0, {64, 48}));
    Config c = baseConfig("replay:" + (dir / "clip.avi") + "?realtime=1");
    c.output.video = dir / "avatar.avi";
    ASSERT_EQ(c.output.videoQuality, c.http.jpegQuality);
    auto d = Daemon::create(c, ftd::testing::fakeRendererFactory());
    ASSERT_TRUE(d) << d.error().message;
    (*d)->start();
    std::string stream;
    std::thread viewer([&] { stream = ftd::testing::httpGet((*d)->httpPort(), "/stream.mjpg"); });
    runToEnd(**d, 20s);
    ASSERT_TRUE((*d)->finished());
    ASSERT_TRUE((*d)->stop());
    viewer.join();
    Metrics &m = (*d)->metrics();
    EXPECT_EQ(m.pageJpegsEncoded.load(), m.framesOutput.load()) << "one JPEG per frame, for both";
    EXPECT_EQ(m.videoFramesDropped.load(), 0u);
    cv::VideoCapture v(dir / "avatar.avi");
    ASSERT_TRUE(v.isOpened());
    EXPECT_EQ(static_cast<std::uint64_t>(v.get(cv::CAP_PROP_FRAME_COUNT)), m.framesOutput.load());
    // The last part the viewer got is, byte for byte, one of the video's frames.
    const auto soi = stream.rfind("\xff\xd8");
    ASSERT_NE(soi, std::string::npos);
    const auto eoi = stream.find("\xff\xd9", soi);
    ASSERT_NE(eoi, std::string::npos);
    const std::string part = stream.substr(soi, eoi + 2 - soi);
    std::ifstream in(dir / "avatar.avi", std::ios::binary);
    const std::string video((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(video.find(part), std::string::npos);

}

TEST(Daemon, StopsPromptlyWhileTheCameraIsAway) {
    ftd::test::TempDir dir;
    ASSERT_TRUE(ftd::test::writeVideo(dir / "clip.avi", 30, 25.0, {64, 48}));
    Config c = baseConfig("replay:" + (dir / "clip.avi") + "?realtime=1&faults=disconnect=5+30s");
    c.http.enabled = false;
    auto d = Daemon::create(c, ftd::testing::fakeRendererFactory());
    ASSERT_TRUE(d) << d.error().message;
    (*d)->start();
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while ((*d)->metrics().state() != DeviceState::SourceLost &&
           std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(10ms);
    }
    ASSERT_EQ((*d)->metrics().state(), DeviceState::SourceLost);
    EXPECT_TRUE((*d)->health().first);  // a lost camera is not a dead daemon
    const auto t = std::chrono::steady_clock::now();
    ASSERT_TRUE((*d)->stop());
    EXPECT_LT(std::chrono::steady_clock::now() - t, 1s);
}

TEST(Daemon, SetupErrorsAreOneLine) {
    Config c = baseConfig("replay:/nonexistent/clip.mp4");
    auto d = Daemon::create(c, ftd::testing::fakeRendererFactory());
    ASSERT_FALSE(d);
    EXPECT_NE(d.error().message.find("/nonexistent/clip.mp4"), std::string::npos) << d.error().message;
    EXPECT_EQ(d.error().message.find('\n'), std::string::npos);
}

TEST(Daemon, AFailedReloadKeepsTheRunningSetup) {
    ftd::test::TempDir dir;
    ASSERT_TRUE(ftd::test::writeVideo(dir / "clip.avi", 40, 25.0, {64, 48}));
    Config c = baseConfig("replay:" + (dir / "clip.avi") + "?realtime=1");
    c.http.enabled = false;
    int made = 0;
    auto factory = [&made](const AvatarSettings &s, face::FaceLandmarker &l)
        -> Result<std::unique_ptr<Renderer>> {
        if (s.target == "broken.jpg") return makeError(ErrorCode::NotFound, "avatar.target: no face in broken.jpg");
        ++made;
        return ftd::testing::fakeRendererFactory()(s, l);
    };
    auto d = Daemon::create(c, factory);
    ASSERT_TRUE(d) << d.error().message;
    (*d)->start();
    Config bad = c;
    bad.avatar.target = "broken.jpg";
    auto r = (*d)->reload(bad);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "avatar.target: no face in broken.jpg");
    auto ok = (*d)->reload(c);
    EXPECT_TRUE(ok);
    EXPECT_EQ(made, 2);
    runToEnd(**d, 20s);
    Metrics &m = (*d)->metrics();
    // The stream never stopped: every frame captured was processed (or dropped by a queue)
    // across the reload. A realtime replay skips a frame the capture thread was late for, as a
    // camera would (39 of 40 seen under ASan).
    EXPECT_EQ(m.framesProcessed.load() + m.framesQueueDropped.load() + m.badFrames.load(),
              m.framesCaptured.load());
    EXPECT_GE(m.framesCaptured.load(), 36u);
    EXPECT_EQ(m.reloads.load(), 1u);
    ASSERT_TRUE((*d)->stop());
}

}  // namespace

namespace {

TEST(Daemon, WaitsForACameraAbsentAtBoot) {
    Config c = baseConfig("v4l2:/dev/video99");
    c.http.enabled = false;
    drivers::SourceEnvironment env;
    env.useLibcamera = false;
    auto d = Daemon::create(c, ftd::testing::fakeRendererFactory(), env);
    ASSERT_TRUE(d) << d.error().message;
    (*d)->start();
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    while ((*d)->metrics().state() != DeviceState::SourceLost &&
           std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(10ms);
    }
    EXPECT_EQ((*d)->metrics().state(), DeviceState::SourceLost);
    // The target at rest is still shown while waiting for the camera (rendered every 100 ms
    // while the source is lost, so wait for a second frame rather than expect it at once).
    while ((*d)->metrics().framesOutput.load() < 2 && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(10ms);
    }
    EXPECT_EQ((*d)->metrics().framesCaptured.load(), 0u);
    EXPECT_GT((*d)->metrics().framesOutput.load(), 1u);
    const auto t = std::chrono::steady_clock::now();
    ASSERT_TRUE((*d)->stop());
    EXPECT_LT(std::chrono::steady_clock::now() - t, 1s);
}

// One device captures, another renders: a daemon on "udp:127.0.0.1:0" fed by a hand-made sender
// (the real capture-to-render pair on a real clip is in test_daemon_clip.cpp).
TEST(Daemon, RendersTheFapsAnotherDeviceSends) {
    ftd::test::TempDir dir;
    Config c = baseConfig("udp:127.0.0.1:0");
    // Longer than the test's own pauses between packets can take on a slow (TSan) build, so the
    // only silence is the one the test makes.
    c.source.frameTimeoutMs = 1000;
    c.output.fap = dir / "received.fap";
    auto d = Daemon::create(c, ftd::testing::fakeRendererFactory());
    ASSERT_TRUE(d) << d.error().message;
    ASSERT_GT((*d)->fapInputPort(), 0);
    (*d)->start();
    Metrics &m = (*d)->metrics();
    auto tx = UdpFapSender::open("127.0.0.1:" + std::to_string((*d)->fapInputPort()));
    ASSERT_TRUE(tx) << tx.error().message;
    auto waitFor = [&](auto done, std::chrono::seconds limit) {
        const auto end = std::chrono::steady_clock::now() + limit;
        while (!done() && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(2ms);
        return done();
    };

    FapPacket p;
    p.state = "waiting";
    std::uint64_t seq = 0;
    for (int i = 0; i < 3; ++i, ++seq) {
        p.sequence = seq;
        ASSERT_TRUE(tx->send(p));
        std::this_thread::sleep_for(10ms);
    }
    ASSERT_TRUE(waitFor([&] { return m.state() == DeviceState::Waiting; }, 5s));
    p.state = "driving";
    p.faps[0] = 400;
    for (int i = 0; i < 20; ++i, ++seq) {
        p.sequence = seq;
        ASSERT_TRUE(tx->send(p));
        std::this_thread::sleep_for(10ms);
    }
    ASSERT_TRUE(waitFor([&] { return m.framesProcessed.load() >= 23; }, 5s))
        << m.framesProcessed.load();
    EXPECT_EQ(m.state(), DeviceState::Driving);
    EXPECT_EQ(m.faps()[0], 400.0);
    // A late (reordered) packet and garbage are refused and counted; nothing else changes.
    p.sequence = 5;
    p.faps[0] = -400;
    ASSERT_TRUE(tx->send(p));
    ASSERT_TRUE(waitFor([&] { return m.fapPacketsIgnored.load() >= 1; }, 5s));
    EXPECT_EQ(m.faps()[0], 400.0);
    EXPECT_EQ(m.framesCaptured.load(), 23u);

    // The sender goes quiet: source lost after frame_timeout_ms, and the avatar eases
    // from 400 to rest, through values in between.
    double between = -1;
    ASSERT_TRUE(waitFor(
        [&] {
            const double v = m.faps()[0];
            if (v > 0 && v < 400) between = v;
            return m.state() == DeviceState::SourceLost && v == 0.0;
        },
        5s));
    EXPECT_GT(between, 0.0);
    EXPECT_EQ(m.sourceLosses.load(), 1u);
    EXPECT_TRUE((*d)->health().first);

    // The sender restarts (its sequence from 0 again, after more than a second of silence).
    std::this_thread::sleep_for(1100ms);
    p.sequence = 0;
    p.faps[0] = 100;
    ASSERT_TRUE(tx->send(p));
    ASSERT_TRUE(waitFor([&] { return m.state() == DeviceState::Driving; }, 5s));
    EXPECT_EQ(m.reconnects.load(), 1u);
    EXPECT_EQ(m.faps()[0], 100.0);

    // A stray datagram far ahead (what "-1" used to be read as: 2^64-1) is refused, and the
    // sender's next packet is still taken at once (it was refused for a second).
    const auto ignored = m.fapPacketsIgnored.load();
    const auto captured = m.framesCaptured.load();
    p.sequence = std::numeric_limits<std::uint64_t>::max();
    p.faps[0] = -400;
    ASSERT_TRUE(tx->send(p));
    ASSERT_TRUE(waitFor([&] { return m.fapPacketsIgnored.load() > ignored; }, 5s));
    p.sequence = 1;
    p.faps[0] = 200;
    ASSERT_TRUE(tx->send(p));
    ASSERT_TRUE(waitFor([&] { return m.faps()[0] == 200.0; }, 5s)) << m.faps()[0];
    EXPECT_EQ(m.framesCaptured.load(), captured + 1);
    ASSERT_TRUE((*d)->stop());

    std::ifstream fap(dir / "received.fap");
    auto rec = mpeg4::readFap(fap, "received.fap");
    ASSERT_TRUE(rec) << rec.error().message;
    EXPECT_EQ(rec->frames.size(), m.framesOutput.load());
}

TEST(Daemon, AUdpSourceOnABusyPortIsASetupError) {
    auto first = UdpFapReceiver::open(0);
    ASSERT_TRUE(first);
    Config c = baseConfig("udp:127.0.0.1:" + std::to_string(first->port()));
    auto d = Daemon::create(c, ftd::testing::fakeRendererFactory());
    ASSERT_FALSE(d);
    EXPECT_EQ(d.error().message.rfind("source.uri: udp: bind 127.0.0.1:", 0), 0u) << d.error().message;
}

}  // namespace
