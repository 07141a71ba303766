// Source URIs: parsing good and bad, and the factory over the simulated V4L2 device and replay.
#include <gtest/gtest.h>

#include "drivers/camera/open_source.hpp"
#include "drivers/camera/source_uri.hpp"
#include "drivers/faults/faulty_source.hpp"
#include "drivers/v4l2/simulated_v4l2.hpp"
#include "tests/drivers/clip_helpers.hpp"

using namespace ftd;
using namespace ftd::drivers;
using namespace std::chrono_literals;

namespace {

TEST(SourceUriParse, V4l2WithEverySetting) {
    auto u = parseSourceUri("v4l2:/dev/video0?width=640&height=480&fps=30&format=mjpeg&buffers=6");
    ASSERT_TRUE(u.ok()) << u.error().describe();
    EXPECT_EQ(u->kind, SourceKind::V4l2);
    EXPECT_EQ(u->target, "/dev/video0");
    EXPECT_EQ(u->config.width, 640);
    EXPECT_EQ(u->config.height, 480);
    EXPECT_DOUBLE_EQ(u->config.fps, 30);
    EXPECT_EQ(u->config.pixelFormat, PixelFormat::Mjpeg);
    EXPECT_EQ(u->config.bufferCount, 6);
    EXPECT_FALSE(u->faults.has_value());
}

TEST(SourceUriParse, CardNamesAndPathsAreDecoded) {
    auto u = parseSourceUri("v4l2:HD%20Pro%20Webcam%20C920");
    ASSERT_TRUE(u.ok());
    EXPECT_EQ(u->target, "HD Pro Webcam C920");
    auto r = parseSourceUri("replay:/data/what%3F%26.mp4?loop=1");
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->target, "/data/what?&.mp4");
    EXPECT_EQ(r->replay.path, "/data/what?&.mp4");
}

TEST(SourceUriParse, LibcameraAndAuto) {
    auto a = parseSourceUri("libcamera:0");
    ASSERT_TRUE(a.ok());
    EXPECT_EQ(a->kind, SourceKind::Libcamera);
    EXPECT_EQ(a->target, "0");
    auto b = parseSourceUri("libcamera:");
    ASSERT_TRUE(b.ok());
    EXPECT_EQ(b->target, "");
    auto c = parseSourceUri("libcamera:/base/soc/i2c0mux/i2c@1/imx219@10?width=1280&height=720");
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c->target, "/base/soc/i2c0mux/i2c@1/imx219@10");
    EXPECT_EQ(c->config.width, 1280);
    auto d = parseSourceUri("auto");
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d->kind, SourceKind::Auto);
    auto e = parseSourceUri("auto?width=320&height=240");
    ASSERT_TRUE(e.ok());
    EXPECT_EQ(e->config.width, 320);
}

TEST(SourceUriParse, ReplayWithLoopRealtimeFirstLastAndFaults) {
    auto u = parseSourceUri(
        "replay:clips/franck.mp4?loop=1&realtime=true&first=10&last=99&fps=12.5&"
        "faults=drop=0.1,stall=500@120,disconnect=300+50f,corrupt@40");
    ASSERT_TRUE(u.ok()) << u.error().describe();
    EXPECT_EQ(u->kind, SourceKind::Replay);
    EXPECT_EQ(u->replay.path, "clips/franck.mp4");
    EXPECT_TRUE(u->replay.loop);
    EXPECT_TRUE(u->replay.realtime);
    EXPECT_EQ(u->replay.firstFrame, 10);
    EXPECT_EQ(u->replay.lastFrame, 99);
    EXPECT_DOUBLE_EQ(u->config.fps, 12.5);
    ASSERT_TRUE(u->faults.has_value());
    EXPECT_EQ(u->faults->toString(), "drop=0.1,stall=500ms@120,disconnect=300+50f,corrupt@40");
}

TEST(SourceUriParse, BadUrisNameThePartAtFault) {
    const std::pair<const char *, const char *> cases[] = {
        {"v4l2:/dev/video0?fps=abc",
         "source: v4l2:/dev/video0?fps=abc: 'fps' expects a number, got 'abc'"},
        {"v4l2:/dev/video0?fps=0",
         "source: v4l2:/dev/video0?fps=0: 'fps' expects a number in (0, 1000], got '0'"},
        {"v4l2:/dev/video0?width=-5",
         "source: v4l2:/dev/video0?width=-5: 'width' expects an integer in 1..16384, got '-5'"},
        {"v4l2:/dev/video0?height=4k",
         "source: v4l2:/dev/video0?height=4k: 'height' expects an integer in 1..16384, got '4k'"},
        {"v4l2:/dev/video0?format=h264",
         "source: v4l2:/dev/video0?format=h264: 'format': unknown pixel format 'h264' (expected "
         "bgr, bgrx, grey, yuyv, nv12 or mjpeg)"},
        {"v4l2:/dev/video0?buffers=1",
         "source: v4l2:/dev/video0?buffers=1: 'buffers' expects an integer in 2..32, got '1'"},
        {"v4l2:/dev/video0?wdth=640",
         "source: v4l2:/dev/video0?wdth=640: unknown key 'wdth' (expected width, height, fps, "
         "format, buffers, faults)"},
        {"v4l2:/dev/video0?loop=1",
         "source: v4l2:/dev/video0?loop=1: 'loop' applies to replay: sources only"},
        {"v4l2:/dev/video0?width=1&width=2",
         "source: v4l2:/dev/video0?width=1&width=2: 'width' given twice"},
        {"v4l2:/dev/video0?width",
         "source: v4l2:/dev/video0?width: parameter 'width' has no '=VALUE'"},
        {"v4l2:/dev/video0?width=640&", "source: v4l2:/dev/video0?width=640&: empty parameter"},
        {"v4l2:", "source: v4l2:: no device after 'v4l2:' (e.g. v4l2:/dev/video0)"},
        {"v4l2:/dev/vid%zz", "source: v4l2:/dev/vid%zz: bad escape '%zz'"},
        {"replay:", "source: replay:: no path after 'replay:' (e.g. replay:clip.mp4)"},
        {"replay:a.mp4?loop=maybe",
         "source: replay:a.mp4?loop=maybe: 'loop' expects 0, 1, true, false, yes or no, got "
         "'maybe'"},
        {"replay:a.mp4?first=-1",
         "source: replay:a.mp4?first=-1: 'first' expects a frame index >= 0, got '-1'"},
        {"replay:a.mp4?first=9&last=3",
         "source: replay:a.mp4?first=9&last=3: 'last' (3) is before 'first' (9)"},
        {"replay:a.mp4?faults=stall=abc@3",
         "source: replay:a.mp4?faults=stall=abc@3: faults: 'stall=abc@3': 'stall' expects a "
         "duration (500, 500ms or 2s), got 'abc'"},
        {"replay:a.mp4?speed=2",
         "source: replay:a.mp4?speed=2: unknown key 'speed' (expected width, height, fps, format, "
         "buffers, faults, loop, realtime, first, last, max_megapixels)"},
        {"webcam:0",
         "source: webcam:0: unknown scheme 'webcam' (expected auto, v4l2, libcamera or replay)"},
        {"/dev/video0",
         "source: /dev/video0: no scheme (expected auto, v4l2:DEVICE, libcamera:[CAMERA] or "
         "replay:PATH)"},
        {"", "source: : empty URI (expected auto, v4l2:DEVICE, libcamera:[CAMERA] or replay:PATH)"},
    };
    for (const auto &[text, message] : cases) {
        auto u = parseSourceUri(text);
        ASSERT_FALSE(u.ok()) << text;
        EXPECT_EQ(u.error().code, ErrorCode::InvalidArgument) << text;
        EXPECT_EQ(u.error().message, message);
    }
}

class OpenSourceTest : public ::testing::Test {
  protected:
    std::shared_ptr<SimV4l2System> sim = std::make_shared<SimV4l2System>();
    SourceEnvironment env;
    test::TempDir tmp;

    void SetUp() override {
        env.v4l2 = sim;
        env.useLibcamera = false;
        env.clock = std::make_shared<ManualClock>();
    }
};

TEST_F(OpenSourceTest, OpensAConfiguredV4l2Source) {
    sim->addCamera("/dev/video0");
    auto src = openSource("v4l2:/dev/video0?width=320&height=240&format=nv12&fps=15", env);
    ASSERT_TRUE(src.ok()) << src.error().describe();
    EXPECT_EQ((*src)->name(), "v4l2:/dev/video0 (FTD Simulated Camera)");
    ASSERT_TRUE((*src)->start().ok());
    auto f = (*src)->nextFrame(1s);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->pixelFormat(), PixelFormat::Nv12);
    EXPECT_EQ(f->size(), cv::Size(320, 240));
    EXPECT_DOUBLE_EQ(sim->camera("/dev/video0")->currentFps(), 15);
}

TEST_F(OpenSourceTest, DeviceErrorsCarryTheUri) {
    auto absent = openSource("v4l2:/dev/video3", env);
    ASSERT_FALSE(absent.ok());
    EXPECT_EQ(absent.error().code, ErrorCode::NotFound);
    EXPECT_EQ(absent.error().message,
              "source: v4l2:/dev/video3: v4l2 /dev/video3: no such video device");
    sim->addCamera("/dev/video0");
    auto unsupported = openSource("v4l2:/dev/video0?format=bgr", env);
    ASSERT_FALSE(unsupported.ok());
    EXPECT_EQ(unsupported.error().code, ErrorCode::Unsupported);
    auto bad = openSource("v4l2:/dev/video0?fps=abc", env);
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().message,
              "source: v4l2:/dev/video0?fps=abc: 'fps' expects a number, got 'abc'");
}

TEST_F(OpenSourceTest, AutoTakesTheFirstUsableCamera) {
    SimCameraSpec meta;
    meta.deviceCaps = V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING;
    sim->addCamera("/dev/video0", meta);
    sim->addCamera("/dev/video2");
    auto src = openSource("auto?width=320&height=240", env);
    ASSERT_TRUE(src.ok()) << src.error().describe();
    EXPECT_EQ((*src)->name(), "v4l2:/dev/video2 (FTD Simulated Camera)");
}

TEST_F(OpenSourceTest, AutoWithNoCameraSaysWhatItLookedAt) {
    auto none = openSource("auto", env);
    ASSERT_FALSE(none.ok());
    EXPECT_EQ(none.error().code, ErrorCode::NotFound);
    EXPECT_EQ(none.error().message,
              "source: auto: no camera found (libcamera: switched off; V4L2: no video devices)");
    SimCameraSpec meta;
    meta.deviceCaps = V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING;
    sim->addCamera("/dev/video1", meta);
    auto useless = openSource("auto", env);
    ASSERT_FALSE(useless.ok());
    EXPECT_NE(useless.error().message.find("/dev/video1 (not a usable capture node)"),
              std::string::npos)
        << useless.error().message;
}

TEST_F(OpenSourceTest, ReplayWithFaults) {
    const std::string dir = tmp / "frames";
    test::writeImageFolder(dir, 10);
    auto src = openSource("replay:" + dir + "?faults=drop@1,dup@3", env);
    ASSERT_TRUE(src.ok()) << src.error().describe();
    auto *faulty = dynamic_cast<FaultySource *>(src->get());
    ASSERT_NE(faulty, nullptr);
    EXPECT_EQ((*src)->name(), "replay:" + dir + " [faults: drop@1,dup@3]");
    ASSERT_TRUE((*src)->start().ok());
    std::vector<std::uint64_t> seqs;
    for (int i = 0; i < 5; ++i) seqs.push_back((*src)->nextFrame(1s)->sequence());
    EXPECT_EQ(seqs, (std::vector<std::uint64_t>{0, 2, 3, 3, 4}));
}

TEST_F(OpenSourceTest, ReplayFirstLastLoopAndRealtimeUseTheEnvironmentClock) {
    const std::string dir = tmp / "frames";
    test::writeImageFolder(dir, 10);
    auto src = openSource("replay:" + dir + "?first=2&last=3&loop=1&realtime=1&fps=10", env);
    ASSERT_TRUE(src.ok()) << src.error().describe();
    ASSERT_TRUE((*src)->start().ok());
    auto clock = std::static_pointer_cast<ManualClock>(env.clock);
    const auto t0 = clock->now();
    std::vector<int> ids;
    for (int i = 0; i < 4; ++i) ids.push_back(test::frameIdOf(*(*src)->nextFrame(1s)->bgr()));
    EXPECT_EQ(ids, (std::vector<int>{2, 3, 2, 3}));
    EXPECT_EQ(clock->now(), t0 + 300ms);  // paced at 10 fps on the injected clock
}

TEST_F(OpenSourceTest, ReplayErrorsCarryTheUri) {
    auto missing = openSource("replay:" + tmp / "none.mp4", env);
    ASSERT_FALSE(missing.ok());
    EXPECT_EQ(missing.error().code, ErrorCode::NotFound);
    EXPECT_EQ(missing.error().message, "source: replay:" + tmp / "none.mp4" +
                                           ": replay: no such file or folder: " + tmp / "none.mp4");
}

TEST_F(OpenSourceTest, LibcameraSwitchedOffIsUnsupported) {
    auto r = openSource("libcamera:0", env);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::Unsupported);
    EXPECT_EQ(r.error().message,
              "source: libcamera:0: libcamera is switched off in this environment");
}

}  // namespace
