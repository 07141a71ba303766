// The real V4L2 source over the simulated device: negotiation, streaming, buffer return, EAGAIN,
// unplug, restart, busy, absent, unsupported, dropped frames, corrupt buffers, frame lifetime.
#include <gtest/gtest.h>
#include <poll.h>

#include <atomic>
#include <deque>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "drivers/v4l2/simulated_v4l2.hpp"
#include "drivers/v4l2/v4l2_source.hpp"

using namespace ftd;
using namespace ftd::drivers;
using namespace std::chrono_literals;

namespace {

double meanAbsDiff(const cv::Mat &a, const cv::Mat &b) {
    cv::Mat d;
    cv::absdiff(a, b, d);
    const cv::Scalar m = cv::mean(d);
    return (m[0] + m[1] + m[2]) / a.channels();
}

class V4l2SourceTest : public ::testing::Test {
  protected:
    std::shared_ptr<SimV4l2System> sys = std::make_shared<SimV4l2System>();
    std::shared_ptr<SimV4l2Camera> cam;

    void SetUp() override { cam = sys->addCamera("/dev/video0"); }

    std::unique_ptr<V4l2Source> source(const std::string &dev = "/dev/video0") {
        return std::make_unique<V4l2Source>(sys, dev);
    }
};

TEST_F(V4l2SourceTest, NegotiatesTheDefaultFormat) {
    auto src = source();
    auto fmt = src->configure({});
    ASSERT_TRUE(fmt.ok()) << fmt.error().describe();
    EXPECT_EQ(fmt->pixelFormat, PixelFormat::Yuyv);
    EXPECT_EQ(fmt->width, 640);
    EXPECT_EQ(fmt->height, 480);
    EXPECT_EQ(fmt->stride, 1280u);
    EXPECT_DOUBLE_EQ(fmt->fps, 30);
    EXPECT_EQ(fmt->bufferCount, 4);
    EXPECT_EQ(cam->currentFormat().pixelformat, V4L2_PIX_FMT_YUYV);
    EXPECT_EQ(cam->stats().allocated, 4u);
    EXPECT_EQ(cam->stats().liveMappings, 4u);
    EXPECT_EQ(src->name(), "v4l2:/dev/video0 (FTD Simulated Camera)");
    EXPECT_EQ(src->deviceInfo().driver, "ftd-sim");
}

TEST_F(V4l2SourceTest, NegotiatesTheRequestedFormatSizeAndRate) {
    auto src = source();
    SourceConfig c;
    c.pixelFormat = PixelFormat::Mjpeg;
    c.width = 1280;
    c.height = 720;
    c.fps = 15;
    c.bufferCount = 6;
    auto fmt = src->configure(c);
    ASSERT_TRUE(fmt.ok()) << fmt.error().describe();
    EXPECT_EQ(fmt->pixelFormat, PixelFormat::Mjpeg);
    EXPECT_EQ(fmt->width, 1280);
    EXPECT_EQ(fmt->height, 720);
    EXPECT_EQ(fmt->stride, 0u);
    EXPECT_DOUBLE_EQ(fmt->fps, 15);
    EXPECT_EQ(fmt->bufferCount, 6);
    EXPECT_DOUBLE_EQ(cam->currentFps(), 15);
}

TEST_F(V4l2SourceTest, PicksTheNearestSizeAndRate) {
    auto src = source();
    SourceConfig c;
    c.width = 800;
    c.height = 600;
    c.fps = 25;
    c.pixelFormat = PixelFormat::Yuyv;
    auto fmt = src->configure(c);
    ASSERT_TRUE(fmt.ok()) << fmt.error().describe();
    EXPECT_EQ(fmt->width, 640);
    EXPECT_EQ(fmt->height, 480);
    EXPECT_DOUBLE_EQ(fmt->fps, 30);  // the nearest offered rate to 25
}

TEST_F(V4l2SourceTest, TheRequestedRateSteersTheFormat) {
    SourceConfig c;
    c.width = 1280;
    c.height = 720;
    c.fps = 30;
    auto fast = source()->configure(c);
    ASSERT_TRUE(fast.ok()) << fast.error().describe();
    EXPECT_EQ(fast->pixelFormat, PixelFormat::Mjpeg);  // YUYV only reaches 10 fps at 720p
    c.fps = 5;
    auto slow = source()->configure(c);
    ASSERT_TRUE(slow.ok()) << slow.error().describe();
    EXPECT_EQ(slow->pixelFormat, PixelFormat::Yuyv);  // cheaper to convert when both can
    EXPECT_DOUBLE_EQ(slow->fps, 5);
}

TEST_F(V4l2SourceTest, SteppedSizeRanges) {
    SimCameraSpec spec;
    spec.formats = {{V4L2_PIX_FMT_GREY, "grey", {}, V4l2SizeRange{64, 1024, 16, 48, 768, 8}, {60}}};
    spec.strideAlign = 64;
    sys->addCamera("/dev/video3", spec);
    auto src = source("/dev/video3");
    SourceConfig c;
    c.width = 333;
    c.height = 250;
    auto fmt = src->configure(c);
    ASSERT_TRUE(fmt.ok()) << fmt.error().describe();
    EXPECT_EQ(fmt->pixelFormat, PixelFormat::Grey);
    EXPECT_EQ(fmt->width, 336);
    EXPECT_EQ(fmt->height, 248);
    EXPECT_EQ(fmt->stride, 384u);  // padded lines
    ASSERT_TRUE(src->start().ok());
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok()) << f.error().describe();
    auto grey = f->grey();
    ASSERT_TRUE(grey.ok());
    EXPECT_EQ(grey->cols, 336);
    EXPECT_EQ(grey->rows, 248);
}

struct FormatCase {
    std::uint32_t fourcc;
    PixelFormat format;
    double tolerance;  // mean absolute difference to the scene, in grey levels
};

class V4l2FormatTest : public V4l2SourceTest, public ::testing::WithParamInterface<FormatCase> {};

TEST_P(V4l2FormatTest, StreamsAndConvertsToBgrAndGrey) {
    SimCameraSpec spec;
    spec.formats = {{GetParam().fourcc, "", {{360, 288}}, std::nullopt, {25}}};
    spec.strideAlign = 64;  // lines padded past the pixels
    auto c = sys->addCamera("/dev/video5", spec);
    auto src = source("/dev/video5");
    auto fmt = src->configure({});
    ASSERT_TRUE(fmt.ok()) << fmt.error().describe();
    EXPECT_EQ(fmt->pixelFormat, GetParam().format);
    ASSERT_TRUE(src->start().ok());
    for (std::uint64_t i = 0; i < 5; ++i) {
        auto f = src->nextFrame(1s);
        ASSERT_TRUE(f.ok()) << f.error().describe();
        EXPECT_EQ(f->sequence(), i);
        EXPECT_EQ(f->dropped(), 0u);
        EXPECT_EQ(f->size(), cv::Size(360, 288));
        auto bgr = f->bgr();
        ASSERT_TRUE(bgr.ok()) << bgr.error().describe();
        ASSERT_EQ(bgr->type(), CV_8UC3);
        const cv::Mat scene = simulatedScene({360, 288}, i);
        EXPECT_LT(meanAbsDiff(*bgr, scene), GetParam().tolerance) << toString(GetParam().format);
        auto grey = f->grey();
        ASSERT_TRUE(grey.ok()) << grey.error().describe();
        cv::Mat sceneGrey;
        cv::cvtColor(scene, sceneGrey, cv::COLOR_BGR2GRAY);
        EXPECT_LT(meanAbsDiff(*grey, sceneGrey), GetParam().tolerance);
    }
}

INSTANTIATE_TEST_SUITE_P(
    Formats, V4l2FormatTest,
    ::testing::Values(FormatCase{V4L2_PIX_FMT_YUYV, PixelFormat::Yuyv, 3.0},
                      FormatCase{V4L2_PIX_FMT_NV12, PixelFormat::Nv12, 3.0},
                      FormatCase{V4L2_PIX_FMT_MJPEG, PixelFormat::Mjpeg, 3.0},
                      FormatCase{V4L2_PIX_FMT_GREY, PixelFormat::Grey, 60.0},  // colour is lost
                      FormatCase{V4L2_PIX_FMT_BGR24, PixelFormat::Bgr24, 0.01},
                      FormatCase{V4L2_PIX_FMT_XBGR32, PixelFormat::Bgrx32, 0.01}),
    [](const auto &info) { return std::string(toString(info.param.format)); });

TEST_F(V4l2SourceTest, GreyFramesMatchTheSceneLuma) {
    SimCameraSpec spec;
    spec.formats = {{V4L2_PIX_FMT_GREY, "", {{320, 240}}, std::nullopt, {30}}};
    sys->addCamera("/dev/video6", spec);
    auto src = source("/dev/video6");
    ASSERT_TRUE(src->start().ok());  // start() without configure() uses the defaults
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok());
    cv::Mat want;
    cv::cvtColor(simulatedScene({320, 240}, 0), want, cv::COLOR_BGR2GRAY);
    EXPECT_LT(meanAbsDiff(*f->grey(), want), 0.01);
}

TEST_F(V4l2SourceTest, FramesReturnTheirBuffersWhenReleased) {
    auto src = source();
    SourceConfig c;
    c.bufferCount = 3;
    ASSERT_TRUE(src->configure(c).ok());
    ASSERT_TRUE(src->start().ok());
    EXPECT_EQ(cam->stats().qbufs, 3);
    std::vector<Frame> held;
    for (int i = 0; i < 3; ++i) {
        auto f = src->nextFrame(1s);
        ASSERT_TRUE(f.ok()) << f.error().describe();
        held.push_back(std::move(*f));
    }
    EXPECT_EQ(cam->stats().queued, 0u);
    // Every buffer is held: nothing can arrive (DQBUF says EAGAIN, poll times out).
    auto none = src->nextFrame(30ms);
    ASSERT_FALSE(none.ok());
    EXPECT_EQ(none.error().code, ErrorCode::Timeout);
    EXPECT_NE(none.error().message.find("no frame within 30 ms"), std::string::npos);
    held.erase(held.begin());  // the oldest frame goes: its buffer is queued again
    EXPECT_EQ(cam->stats().qbufs, 4);
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok()) << f.error().describe();
    EXPECT_EQ(f->sequence(), 3u);
    // A moved-from frame no longer owns the buffer; the moved-to one returns it once.
    Frame moved = std::move(*f);
    Frame again = std::move(moved);
    EXPECT_TRUE(moved.empty());
    again.release();
    EXPECT_EQ(cam->stats().qbufs, 5);
    again.release();
    EXPECT_EQ(cam->stats().qbufs, 5);
}

TEST_F(V4l2SourceTest, WaitsThroughEagainUntilAFrameArrives) {
    cam->setAutoCapture(false);
    auto src = source();
    ASSERT_TRUE(src->start().ok());
    auto none = src->nextFrame(20ms);
    ASSERT_FALSE(none.ok());
    EXPECT_EQ(none.error().code, ErrorCode::Timeout);
    std::thread sensor([&] {
        std::this_thread::sleep_for(20ms);
        cam->capture();
    });
    auto f = src->nextFrame(5s);
    sensor.join();
    ASSERT_TRUE(f.ok()) << f.error().describe();
    EXPECT_EQ(f->sequence(), 0u);
}

TEST_F(V4l2SourceTest, DetectsDroppedFramesFromSequenceGaps) {
    cam->setAutoCapture(false);
    auto src = source();
    SourceConfig c;
    c.bufferCount = 2;
    ASSERT_TRUE(src->configure(c).ok());
    ASSERT_TRUE(src->start().ok());
    ASSERT_TRUE(cam->capture());
    ASSERT_TRUE(cam->capture());
    auto a = src->nextFrame(1s);
    auto b = src->nextFrame(1s);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a->sequence(), 0u);
    EXPECT_EQ(b->sequence(), 1u);
    // The consumer holds both buffers: the sensor drops three frames.
    EXPECT_FALSE(cam->capture());
    EXPECT_FALSE(cam->capture());
    EXPECT_FALSE(cam->capture());
    EXPECT_EQ(cam->stats().droppedByHardware, 3u);
    a->release();
    ASSERT_TRUE(cam->capture());
    auto c2 = src->nextFrame(1s);
    ASSERT_TRUE(c2.ok());
    EXPECT_EQ(c2->sequence(), 5u);
    EXPECT_EQ(c2->dropped(), 3u);
    const auto dt =
        std::chrono::duration_cast<std::chrono::microseconds>(c2->timestamp() - b->timestamp());
    EXPECT_NEAR(static_cast<double>(dt.count()), 4e6 / 30, 2.0);
}

TEST_F(V4l2SourceTest, TimestampsFollowTheFrameRate) {
    auto src = source();
    ASSERT_TRUE(src->start().ok());
    auto a = src->nextFrame(1s);
    auto b = src->nextFrame(1s);
    ASSERT_TRUE(a.ok() && b.ok());
    const auto dt =
        std::chrono::duration_cast<std::chrono::microseconds>(b->timestamp() - a->timestamp());
    EXPECT_NEAR(static_cast<double>(dt.count()), 1e6 / 30, 1.0);
}

TEST_F(V4l2SourceTest, UnplugIsDisconnectedAndStartReopensAfterReplug) {
    auto src = source();
    ASSERT_TRUE(src->start().ok());
    ASSERT_TRUE(src->nextFrame(1s).ok());
    ASSERT_TRUE(src->nextFrame(1s).ok());
    cam->unplug();
    auto gone = src->nextFrame(1s);
    ASSERT_FALSE(gone.ok());
    EXPECT_EQ(gone.error().code, ErrorCode::Disconnected);
    EXPECT_NE(gone.error().message.find("/dev/video0: device unplugged"), std::string::npos)
        << gone.error().message;
    auto still = src->nextFrame(1s);  // stays disconnected, without touching the device
    ASSERT_FALSE(still.ok());
    EXPECT_EQ(still.error().code, ErrorCode::Disconnected);
    src->stop();
    auto absent = src->start();
    ASSERT_FALSE(absent.ok());
    EXPECT_EQ(absent.error().code, ErrorCode::Disconnected);
    EXPECT_NE(absent.error().message.find("still unplugged"), std::string::npos);
    cam->replug();
    auto back = src->start();
    ASSERT_TRUE(back.ok()) << back.error().describe();
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok()) << f.error().describe();
    EXPECT_EQ(f->sequence(), 0u);  // a new stream
    EXPECT_EQ(cam->stats().opens, 2);
}

TEST_F(V4l2SourceTest, UnplugWhileStreamingIsSeenByPoll) {
    cam->setAutoCapture(false);
    auto src = source();
    ASSERT_TRUE(src->start().ok());
    std::thread yank([&] {
        std::this_thread::sleep_for(20ms);
        cam->unplug();
    });
    auto gone = src->nextFrame(5s);
    yank.join();
    ASSERT_FALSE(gone.ok());
    EXPECT_EQ(gone.error().code, ErrorCode::Disconnected);
}

TEST_F(V4l2SourceTest, AFrameHeldAcrossAnUnplugStaysReadable) {
    auto src = source();
    ASSERT_TRUE(src->start().ok());
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok());
    cam->unplug();
    EXPECT_EQ(src->nextFrame(1s).error().code, ErrorCode::Disconnected);
    auto bgr = f->bgr();
    ASSERT_TRUE(bgr.ok());
    EXPECT_LT(meanAbsDiff(*bgr, simulatedScene({640, 480}, 0)), 3.0);
    f->release();
    src.reset();
    EXPECT_EQ(cam->stats().liveMappings, 0u);
}

TEST_F(V4l2SourceTest, StopAndRestart) {
    auto src = source();
    ASSERT_TRUE(src->start().ok());
    auto held = src->nextFrame(1s);
    ASSERT_TRUE(held.ok());
    ASSERT_TRUE(src->nextFrame(1s).ok());
    src->stop();
    src->stop();  // idempotent
    EXPECT_FALSE(cam->stats().streaming);
    EXPECT_EQ(src->nextFrame(10ms).error().code, ErrorCode::InvalidArgument);
    const int qbufs = cam->stats().qbufs;
    held->release();  // after stop(): not queued while stopped
    EXPECT_EQ(cam->stats().qbufs, qbufs);
    ASSERT_TRUE(src->start().ok());
    EXPECT_EQ(cam->stats().qbufs, qbufs + 4);  // every buffer queued again, the held one too
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->sequence(), 0u);
    EXPECT_EQ(f->dropped(), 0u);
    EXPECT_EQ(cam->stats().streamOns, 2);
}

TEST_F(V4l2SourceTest, ConfigureWhileStreamingIsRefused) {
    auto src = source();
    ASSERT_TRUE(src->start().ok());
    auto r = src->configure({});
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
    EXPECT_NE(r.error().message.find("stop() first"), std::string::npos);
}

TEST_F(V4l2SourceTest, NextFrameBeforeStartIsRefused) {
    auto src = source();
    auto r = src->nextFrame(10ms);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
}

TEST_F(V4l2SourceTest, BadConfigNamesTheField) {
    SourceConfig c;
    c.bufferCount = 1;
    auto r = source()->configure(c);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
    EXPECT_NE(r.error().message.find("buffer count 1"), std::string::npos);
}

TEST_F(V4l2SourceTest, ASecondUserIsBusy) {
    auto first = source();
    ASSERT_TRUE(first->start().ok());
    auto second = source();
    auto r = second->configure({});
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::Busy);
    EXPECT_NE(r.error().message.find("busy"), std::string::npos);
    first.reset();  // closing the owner frees the queue
    auto again = second->configure({});
    EXPECT_TRUE(again.ok()) << again.error().describe();
}

TEST_F(V4l2SourceTest, AnExclusiveDeviceInUseIsBusyAtOpen) {
    SimCameraSpec spec;
    spec.exclusiveOpen = true;
    sys->addCamera("/dev/video2", spec);
    auto first = source("/dev/video2");
    ASSERT_TRUE(first->configure({}).ok());
    auto r = source("/dev/video2")->configure({});
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::Busy);
    EXPECT_NE(r.error().message.find("/dev/video2"), std::string::npos);
}

TEST_F(V4l2SourceTest, AnAbsentDeviceIsNotFound) {
    auto r = source("/dev/video9")->configure({});
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::NotFound);
    EXPECT_EQ(r.error().message, "v4l2 /dev/video9: no such video device");
    auto s = source("/dev/video9")->start();
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().code, ErrorCode::NotFound);
}

TEST_F(V4l2SourceTest, AnUnofferedFormatIsUnsupported) {
    SourceConfig c;
    c.pixelFormat = PixelFormat::Bgr24;
    auto r = source()->configure(c);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::Unsupported);
    EXPECT_NE(r.error().message.find("format BGR24 is not offered (the device offers YUYV, MJPEG, "
                                     "NV12, GREY)"),
              std::string::npos)
        << r.error().message;
}

TEST_F(V4l2SourceTest, ADeviceWithNoConvertibleFormatIsUnsupported) {
    SimCameraSpec spec;
    spec.formats = {{V4L2_PIX_FMT_H264, "H.264", {{1920, 1080}}, std::nullopt, {30}}};
    sys->addCamera("/dev/video4", spec);
    auto r = source("/dev/video4")->configure({});
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::Unsupported);
    EXPECT_NE(r.error().message.find("no format this driver can convert (the device offers H264)"),
              std::string::npos)
        << r.error().message;
}

TEST_F(V4l2SourceTest, NodesThatAreNotCaptureDevicesAreUnsupported) {
    SimCameraSpec meta;
    meta.deviceCaps = V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING;
    sys->addCamera("/dev/video1", meta);
    auto r = source("/dev/video1")->configure({});
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::Unsupported);
    EXPECT_NE(r.error().message.find("not a video capture device (capabilities: metadata-capture "
                                     "streaming)"),
              std::string::npos)
        << r.error().message;

    SimCameraSpec mplane;
    mplane.deviceCaps = V4L2_CAP_VIDEO_CAPTURE_MPLANE | V4L2_CAP_STREAMING;
    sys->addCamera("/dev/video7", mplane);
    auto m = source("/dev/video7")->configure({});
    ASSERT_FALSE(m.ok());
    EXPECT_NE(m.error().message.find("multi-planar"), std::string::npos);

    SimCameraSpec other;
    other.notV4l2 = true;
    sys->addCamera("/dev/video8", other);
    auto o = source("/dev/video8")->configure({});
    ASSERT_FALSE(o.ok());
    EXPECT_EQ(o.error().code, ErrorCode::Unsupported);
    EXPECT_NE(o.error().message.find("not a V4L2 device"), std::string::npos);

    SimCameraSpec noStream;
    noStream.deviceCaps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_READWRITE;
    sys->addCamera("/dev/video10", noStream);
    auto n = source("/dev/video10")->configure({});
    ASSERT_FALSE(n.ok());
    EXPECT_NE(n.error().message.find("does not support mmap streaming"), std::string::npos);
}

TEST_F(V4l2SourceTest, OpensByCardName) {
    SimCameraSpec meta;
    meta.deviceCaps = V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING;
    sys->addCamera("/dev/video1", meta);  // same card name, but not a capture node
    SimCameraSpec other;
    other.card = "HD Pro Webcam C920";
    sys->addCamera("/dev/video2", other);
    auto exact = source("HD Pro Webcam C920");
    ASSERT_TRUE(exact->configure({}).ok());
    EXPECT_EQ(exact->name(), "v4l2:/dev/video2 (HD Pro Webcam C920)");
    auto folded = source("ftd simulated camera");
    ASSERT_TRUE(folded->configure({}).ok());
    EXPECT_EQ(folded->name(), "v4l2:/dev/video0 (FTD Simulated Camera)");
    auto missing = source("Nope Cam")->configure({});
    ASSERT_FALSE(missing.ok());
    EXPECT_EQ(missing.error().code, ErrorCode::NotFound);
    EXPECT_NE(missing.error().message.find("no capture device with card name 'Nope Cam' (found: "
                                           "'FTD Simulated Camera' at /dev/video0, 'HD Pro "
                                           "Webcam C920' at /dev/video2)"),
              std::string::npos)
        << missing.error().message;
}

TEST_F(V4l2SourceTest, AFrameOutlivesStopAndTheSource) {
    auto src = source();
    ASSERT_TRUE(src->start().ok());
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok());
    Frame frame = std::move(*f);
    src->stop();
    src.reset();
    EXPECT_EQ(cam->stats().openFiles, 0);
    EXPECT_EQ(cam->stats().liveMappings, 1u);  // only the held frame's buffer
    // The held buffer's bytes are still there to convert.
    auto bgr = frame.bgr();
    ASSERT_TRUE(bgr.ok()) << bgr.error().describe();
    EXPECT_LT(meanAbsDiff(*bgr, simulatedScene({640, 480}, 0)), 3.0);
    const std::uint8_t first = frame.data()[0];
    (void)first;
    frame.release();
    EXPECT_EQ(cam->stats().liveMappings, 0u);
    EXPECT_LT(meanAbsDiff(*bgr, simulatedScene({640, 480}, 0)), 3.0);  // the Mat owns its pixels
}

TEST_F(V4l2SourceTest, ReconfiguringOrphansHeldBuffers) {
    auto src = source();
    ASSERT_TRUE(src->start().ok());
    auto held = src->nextFrame(1s);
    ASSERT_TRUE(held.ok());
    src->stop();
    SourceConfig c;
    c.width = 320;
    c.height = 240;
    auto fmt = src->configure(c);
    ASSERT_TRUE(fmt.ok()) << fmt.error().describe();
    EXPECT_EQ(fmt->width, 320);
    ASSERT_TRUE(src->start().ok());
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->size(), cv::Size(320, 240));
    EXPECT_EQ(held->size(), cv::Size(640, 480));
    EXPECT_TRUE(held->bgr().ok());
    const int qbufs = cam->stats().qbufs;
    held->release();  // an orphan: unmapped, never queued into the new allocation
    EXPECT_EQ(cam->stats().qbufs, qbufs);
    f->release();
    src.reset();
    EXPECT_EQ(cam->stats().liveMappings, 0u);
}

TEST_F(V4l2SourceTest, OldKernelsRefuseToReconfigureWhileFramesAreHeld) {
    SimCameraSpec spec;
    spec.orphanBuffers = false;
    sys->addCamera("/dev/video2", spec);
    auto src = source("/dev/video2");
    ASSERT_TRUE(src->start().ok());
    auto held = src->nextFrame(1s);
    ASSERT_TRUE(held.ok());
    src->stop();
    auto r = src->configure({});
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::Busy);
    EXPECT_NE(r.error().message.find("still held"), std::string::npos);
    auto again = src->configure({});  // still held: the same explanation, not "another program"
    ASSERT_FALSE(again.ok());
    EXPECT_NE(again.error().message.find("still held"), std::string::npos) << again.error().message;
    held->release();
    auto ok = src->configure({});
    ASSERT_TRUE(ok.ok()) << ok.error().describe();
    ASSERT_TRUE(src->start().ok());
    EXPECT_TRUE(src->nextFrame(1s).ok());
}

TEST_F(V4l2SourceTest, CorruptBuffersAreSkippedAndCountedAsDropped) {
    cam->setAutoCapture(false);
    auto src = source();
    ASSERT_TRUE(src->start().ok());
    cam->injectFault(SimFault::ErrorFlag);
    ASSERT_TRUE(cam->capture());
    cam->injectFault(SimFault::ShortFrame);
    ASSERT_TRUE(cam->capture());
    ASSERT_TRUE(cam->capture());
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok()) << f.error().describe();
    EXPECT_EQ(f->sequence(), 2u);
    EXPECT_EQ(f->dropped(), 2u);
    EXPECT_TRUE(f->bgr().ok());
}

TEST_F(V4l2SourceTest, OnlyCorruptBuffersGiveAParseError) {
    cam->setAutoCapture(false);
    auto src = source();
    ASSERT_TRUE(src->start().ok());
    cam->injectFault(SimFault::ShortFrame);
    ASSERT_TRUE(cam->capture());
    auto f = src->nextFrame(30ms);
    ASSERT_FALSE(f.ok());
    EXPECT_EQ(f.error().code, ErrorCode::ParseError);
    EXPECT_NE(f.error().message.find("short frame (204800 of 614400 bytes)"), std::string::npos)
        << f.error().message;
}

TEST_F(V4l2SourceTest, AnUndecodableJpegIsDeliveredAndItsConversionFails) {
    auto src = source();
    SourceConfig c;
    c.pixelFormat = PixelFormat::Mjpeg;
    ASSERT_TRUE(src->configure(c).ok());
    ASSERT_TRUE(src->start().ok());
    cam->injectFault(SimFault::BadJpeg);
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok());
    auto bgr = f->bgr();
    ASSERT_FALSE(bgr.ok());
    EXPECT_EQ(bgr.error().code, ErrorCode::ParseError);
    EXPECT_NE(bgr.error().message.find("MJPEG 640x480 frame: 1000 bytes do not decode as JPEG"),
              std::string::npos)
        << bgr.error().message;
    auto next = src->nextFrame(1s);
    ASSERT_TRUE(next.ok());
    EXPECT_TRUE(next->bgr().ok());
}

TEST_F(V4l2SourceTest, FramesMayBeReleasedOnAnotherThread) {
    auto src = source();
    SourceConfig c;
    c.bufferCount = 4;
    ASSERT_TRUE(src->configure(c).ok());
    ASSERT_TRUE(src->start().ok());
    std::mutex m;
    std::condition_variable cv;
    std::deque<Frame> queue;
    bool done = false;
    std::atomic<int> released{0};
    std::thread consumer([&] {
        for (;;) {
            std::unique_lock lock(m);
            cv.wait(lock, [&] { return done || !queue.empty(); });
            if (queue.empty()) return;
            Frame f = std::move(queue.front());
            queue.pop_front();
            lock.unlock();
            if (f.bgr().ok()) ++released;
        }
    });
    int got = 0;
    std::uint64_t dropped = 0;
    while (got < 200) {
        auto f = src->nextFrame(2s);
        ASSERT_TRUE(f.ok()) << f.error().describe();
        dropped += f->dropped();
        ++got;
        std::lock_guard lock(m);
        queue.push_back(std::move(*f));
        cv.notify_one();
    }
    src->stop();
    {
        std::lock_guard lock(m);
        done = true;
        cv.notify_one();
    }
    consumer.join();
    EXPECT_EQ(released.load(), 200);
    EXPECT_EQ(dropped, 0u);  // autoCapture only captures into queued buffers
    src.reset();
    EXPECT_EQ(cam->stats().liveMappings, 0u);
}

TEST(SimulatedV4l2, FollowsTheKernelsStreamingSemantics) {
    SimV4l2System sys;
    auto cam = sys.addCamera("/dev/video0");
    cam->setAutoCapture(false);
    auto a = sys.open("/dev/video0");
    auto b = sys.open("/dev/video0");
    ASSERT_TRUE(a.ok() && b.ok());
    V4l2Device &da = **a, &db = **b;

    v4l2_requestbuffers rb{};
    rb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    rb.memory = V4L2_MEMORY_USERPTR;
    EXPECT_EQ(da.ioctl(VIDIOC_REQBUFS, &rb), EINVAL);  // MMAP only
    rb.memory = V4L2_MEMORY_MMAP;
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    EXPECT_EQ(da.ioctl(VIDIOC_STREAMON, &type), EINVAL);  // no buffers yet
    rb.count = 2;
    ASSERT_EQ(da.ioctl(VIDIOC_REQBUFS, &rb), 0);
    EXPECT_EQ(rb.count, 2u);
    EXPECT_TRUE(rb.capabilities & V4L2_BUF_CAP_SUPPORTS_ORPHANED_BUFS);
    EXPECT_EQ(db.ioctl(VIDIOC_REQBUFS, &rb), EBUSY);  // a owns the queue
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f.fmt.pix.pixelformat = V4L2_PIX_FMT_H264;  // unknown: TRY_FMT picks the first format
    f.fmt.pix.width = 10000;
    f.fmt.pix.height = 10000;
    EXPECT_EQ(db.ioctl(VIDIOC_TRY_FMT, &f), 0);
    EXPECT_EQ(f.fmt.pix.pixelformat, V4L2_PIX_FMT_YUYV);
    EXPECT_EQ(f.fmt.pix.width, 1280u);
    EXPECT_EQ(db.ioctl(VIDIOC_S_FMT, &f), EBUSY);

    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    buf.index = 0;
    EXPECT_EQ(da.ioctl(VIDIOC_QBUF, &buf), 0);
    EXPECT_EQ(da.ioctl(VIDIOC_QBUF, &buf), EINVAL);  // already queued
    buf.index = 7;
    EXPECT_EQ(da.ioctl(VIDIOC_QBUF, &buf), EINVAL);
    short rev = 0;
    EXPECT_EQ(da.poll(0, rev), 0);
    EXPECT_TRUE(rev & POLLERR);                       // not streaming
    EXPECT_EQ(da.ioctl(VIDIOC_DQBUF, &buf), EINVAL);  // not streaming
    ASSERT_EQ(da.ioctl(VIDIOC_STREAMON, &type), 0);
    EXPECT_EQ(da.ioctl(VIDIOC_DQBUF, &buf), EAGAIN);
    EXPECT_EQ(da.poll(10, rev), 0);
    EXPECT_EQ(rev, 0);  // timed out
    ASSERT_TRUE(cam->capture());
    EXPECT_EQ(da.poll(10, rev), 0);
    EXPECT_TRUE(rev & POLLIN);
    ASSERT_EQ(da.ioctl(VIDIOC_DQBUF, &buf), 0);
    EXPECT_EQ(buf.index, 0u);
    EXPECT_EQ(buf.sequence, 0u);
    EXPECT_EQ(buf.bytesused, 320u * 240 * 2);  // the driver's default format: YUYV 320x240
    EXPECT_TRUE(buf.flags & V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC);

    cam->unplug();
    EXPECT_EQ(da.ioctl(VIDIOC_QBUF, &buf), ENODEV);
    EXPECT_EQ(da.poll(10, rev), 0);
    EXPECT_EQ(rev, POLLERR | POLLHUP);
    int err = 0;
    EXPECT_EQ(da.mmap(4096, 0, err), nullptr);
    EXPECT_EQ(err, ENODEV);
    auto c = sys.open("/dev/video0");
    ASSERT_FALSE(c.ok());
    EXPECT_EQ(c.error().code, ErrorCode::NotFound);
    EXPECT_TRUE(sys.listDevices().empty());
    cam->replug();
    EXPECT_EQ(sys.listDevices(), std::vector<std::string>{"/dev/video0"});
    EXPECT_EQ(da.ioctl(VIDIOC_QUERYCAP, &buf), ENODEV);  // old files stay dead
    da.close();
    EXPECT_EQ(da.ioctl(VIDIOC_QUERYCAP, &buf), EBADF);
}

TEST(SimulatedV4l2, ProbeListsFormatsSizesAndRates) {
    SimV4l2System sys;
    sys.addCamera("/dev/video0");
    SimCameraSpec meta;
    meta.deviceCaps = V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING;
    sys.addCamera("/dev/video1", meta);
    const auto entries = probeV4l2Devices(sys);
    ASSERT_EQ(entries.size(), 2u);
    ASSERT_TRUE(entries[0].info.has_value());
    const auto &info = *entries[0].info;
    EXPECT_TRUE(info.usable());
    EXPECT_EQ(info.card, "FTD Simulated Camera");
    ASSERT_EQ(info.formats.size(), 4u);
    EXPECT_EQ(info.formats[0].pixelFormat, PixelFormat::Yuyv);
    ASSERT_EQ(info.formats[0].sizes.size(), 3u);
    EXPECT_EQ(info.formats[0].sizes[2].width, 1280);
    EXPECT_EQ(info.formats[0].sizes[2].fps, (std::vector<double>{10, 5}));
    EXPECT_TRUE(info.formats[1].compressed);
    EXPECT_EQ(info.formats[1].pixelFormat, PixelFormat::Mjpeg);
    ASSERT_TRUE(entries[1].info.has_value());
    EXPECT_FALSE(entries[1].info->usable());
    EXPECT_TRUE(entries[1].info->formats.empty());
}

}  // namespace
