// The replay source on small generated clips: order, first/last, loop, end, errors, and
// real-time pacing against a ManualClock (no sleeps, no timing flakiness).
#include <gtest/gtest.h>

#include <fstream>

#include "drivers/camera/source_uri.hpp"
#include "drivers/replay/replay_source.hpp"
#include "tests/drivers/clip_helpers.hpp"

using namespace ftd;
using namespace ftd::drivers;
using namespace std::chrono_literals;
using ftd::test::frameIdOf;

namespace {

class ReplayTest : public ::testing::Test {
  protected:
    test::TempDir tmp;
    std::shared_ptr<ManualClock> clock = std::make_shared<ManualClock>();

    std::string folder(int n = 10) {
        const std::string dir = tmp / "frames";
        test::writeImageFolder(dir, n);
        return dir;
    }
    std::string video(int n = 60, double fps = 30) {
        const std::string path = tmp / "clip.avi";
        EXPECT_TRUE(test::writeVideo(path, n, fps));
        return path;
    }
    std::unique_ptr<ReplaySource> replay(ReplayOptions o) {
        return std::make_unique<ReplaySource>(std::move(o), clock);
    }
};

std::vector<int> playAll(FrameSource &src, int max = 1000) {
    std::vector<int> ids;
    for (int i = 0; i < max; ++i) {
        auto f = src.nextFrame(1s);
        if (!f.ok()) break;
        ids.push_back(frameIdOf(*f->bgr()));
    }
    return ids;
}

TEST_F(ReplayTest, PlaysAFolderInNumericOrderThenEnds) {
    auto src = replay({folder(), false, false, 0, -1, 0});
    auto fmt = src->configure({});
    ASSERT_TRUE(fmt.ok()) << fmt.error().describe();
    EXPECT_EQ(fmt->pixelFormat, PixelFormat::Bgr24);
    EXPECT_EQ(fmt->width, 64);
    EXPECT_EQ(fmt->height, 48);
    EXPECT_DOUBLE_EQ(fmt->fps, 25);  // images have no rate of their own
    EXPECT_EQ(src->clipFrameCount(), 10);
    ASSERT_TRUE(src->start().ok());
    for (int k = 0; k < 10; ++k) {
        auto f = src->nextFrame(1s);
        ASSERT_TRUE(f.ok()) << f.error().describe();
        EXPECT_EQ(f->sequence(), static_cast<std::uint64_t>(k));
        EXPECT_EQ(f->dropped(), 0u);
        EXPECT_EQ(f->timestamp(), k * 40ms);  // media time
        EXPECT_EQ(frameIdOf(*f->bgr()), k);
    }
    EXPECT_FALSE(src->endOfStream());
    auto end = src->nextFrame(1s);
    ASSERT_FALSE(end.ok());
    EXPECT_EQ(end.error().code, ErrorCode::Disconnected);
    EXPECT_NE(end.error().message.find("end of " + tmp / "frames" + " after 10 frames"),
              std::string::npos)
        << end.error().message;
    EXPECT_TRUE(src->endOfStream());
    EXPECT_EQ(clock->sleepCount(), 0);  // as fast as possible never waits
    // configure() rewinds.
    src->stop();
    ASSERT_TRUE(src->configure({}).ok());
    EXPECT_FALSE(src->endOfStream());
    ASSERT_TRUE(src->start().ok());
    EXPECT_EQ(playAll(*src).size(), 10u);
}

TEST_F(ReplayTest, FirstAndLastFrame) {
    auto src = replay({folder(), false, false, 2, 5, 0});
    ASSERT_TRUE(src->start().ok());
    EXPECT_EQ(playAll(*src), (std::vector<int>{2, 3, 4, 5}));
}

TEST_F(ReplayTest, LoopsFromFirstToLast) {
    auto src = replay({folder(), true, false, 1, 3, 0});
    ASSERT_TRUE(src->start().ok());
    EXPECT_EQ(playAll(*src, 8), (std::vector<int>{1, 2, 3, 1, 2, 3, 1, 2}));
    EXPECT_FALSE(src->endOfStream());
}

TEST_F(ReplayTest, PlaysAVideoFileAtItsOwnRate) {
    auto src = replay({video(60, 30), false, false, 0, -1, 0});
    auto fmt = src->configure({});
    ASSERT_TRUE(fmt.ok()) << fmt.error().describe();
    EXPECT_DOUBLE_EQ(fmt->fps, 30);
    EXPECT_EQ(src->clipFrameCount(), 60);
    ASSERT_TRUE(src->start().ok());
    std::vector<int> want(60);
    for (int k = 0; k < 60; ++k) want[static_cast<std::size_t>(k)] = k;
    EXPECT_EQ(playAll(*src), want);
    EXPECT_TRUE(src->endOfStream());
}

TEST_F(ReplayTest, SeeksAVideoToTheFirstFrameExactly) {
    auto src = replay({video(60, 30), true, false, 53, 57, 0});
    ASSERT_TRUE(src->start().ok());
    EXPECT_EQ(playAll(*src, 12),
              (std::vector<int>{53, 54, 55, 56, 57, 53, 54, 55, 56, 57, 53, 54}));
}

TEST_F(ReplayTest, LoopsAWholeVideo) {
    auto src = replay({video(5, 30), true, false, 0, -1, 0});
    ASSERT_TRUE(src->start().ok());
    EXPECT_EQ(playAll(*src, 12), (std::vector<int>{0, 1, 2, 3, 4, 0, 1, 2, 3, 4, 0, 1}));
}

TEST_F(ReplayTest, RealTimeWaitsOnTheClockForEachFrame) {
    auto src = replay({folder(), false, true, 0, -1, 0});  // 25 fps: a frame every 40 ms
    ASSERT_TRUE(src->start().ok());
    const auto t0 = clock->now();
    auto f0 = src->nextFrame(1s);
    ASSERT_TRUE(f0.ok());
    EXPECT_EQ(f0->sequence(), 0u);
    EXPECT_EQ(f0->timestamp(), t0);
    EXPECT_EQ(clock->now(), t0);  // frame 0 was due at once
    auto f1 = src->nextFrame(1s);
    ASSERT_TRUE(f1.ok());
    EXPECT_EQ(f1->sequence(), 1u);
    EXPECT_EQ(clock->now(), t0 + 40ms);  // waited exactly until it was due
    EXPECT_EQ(f1->timestamp(), t0 + 40ms);
    EXPECT_EQ(frameIdOf(*f1->bgr()), 1);
    auto f2 = src->nextFrame(1s);
    ASSERT_TRUE(f2.ok());
    EXPECT_EQ(clock->now(), t0 + 80ms);
    EXPECT_EQ(f2->dropped(), 0u);
}

TEST_F(ReplayTest, RealTimeDropsFramesForASlowConsumer) {
    auto src = replay({folder(), false, true, 0, -1, 0});
    ASSERT_TRUE(src->start().ok());
    const auto t0 = clock->now();
    ASSERT_TRUE(src->nextFrame(1s).ok());
    clock->advance(130ms);  // the consumer took 130 ms: frames 1 and 2 went by; 3 is current
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->sequence(), 3u);
    EXPECT_EQ(f->dropped(), 2u);
    EXPECT_EQ(f->timestamp(), t0 + 120ms);
    EXPECT_EQ(frameIdOf(*f->bgr()), 3);
    EXPECT_EQ(clock->now(), t0 + 130ms);  // no wait: it was already due
    auto g = src->nextFrame(1s);
    ASSERT_TRUE(g.ok());
    EXPECT_EQ(g->sequence(), 4u);
    EXPECT_EQ(g->dropped(), 0u);
    EXPECT_EQ(clock->now(), t0 + 160ms);
}

TEST_F(ReplayTest, RealTimeTimesOutBeforeTheNextFrameIsDue) {
    auto src = replay({folder(), false, true, 0, -1, 0});
    ASSERT_TRUE(src->start().ok());
    const auto t0 = clock->now();
    ASSERT_TRUE(src->nextFrame(1s).ok());
    auto r = src->nextFrame(10ms);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::Timeout);
    EXPECT_EQ(clock->now(), t0 + 10ms);  // waited the whole timeout, no more
    auto f = src->nextFrame(100ms);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->sequence(), 1u);
    EXPECT_EQ(clock->now(), t0 + 40ms);
}

TEST_F(ReplayTest, RealTimeRunsOnWhileStopped) {
    auto src = replay({folder(), false, true, 0, -1, 0});
    ASSERT_TRUE(src->start().ok());
    ASSERT_TRUE(src->nextFrame(1s).ok());
    src->stop();
    clock->advance(200ms);  // a camera keeps running while nobody reads it
    ASSERT_TRUE(src->start().ok());
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->sequence(), 5u);
    EXPECT_EQ(f->dropped(), 0u);  // the first frame of a new run reports no gap
}

TEST_F(ReplayTest, RealTimeLoopsAndEnds) {
    auto looping = replay({folder(3), true, true, 0, -1, 50});  // fps option: 20 ms a frame
    ASSERT_TRUE(looping->start().ok());
    clock->advance(100ms);  // play index 5 is due: frame 5 % 3 = 2
    auto f = looping->nextFrame(1s);
    ASSERT_TRUE(f.ok()) << f.error().describe();
    EXPECT_EQ(f->sequence(), 5u);
    EXPECT_EQ(frameIdOf(*f->bgr()), 2);

    auto once = replay({folder(3), false, true, 0, -1, 0});
    ASSERT_TRUE(once->start().ok());
    clock->advance(1s);
    auto end = once->nextFrame(1s);
    ASSERT_FALSE(end.ok());
    EXPECT_EQ(end.error().code, ErrorCode::Disconnected);
    EXPECT_TRUE(once->endOfStream());
}

TEST_F(ReplayTest, ConfigResizesConvertsToGreyAndOverridesTheRate) {
    auto src = replay({folder(), false, false, 0, -1, 0});
    SourceConfig c;
    c.width = 32;
    c.pixelFormat = PixelFormat::Grey;
    c.fps = 10;
    auto fmt = src->configure(c);
    ASSERT_TRUE(fmt.ok()) << fmt.error().describe();
    EXPECT_EQ(fmt->width, 32);
    EXPECT_EQ(fmt->height, 24);  // aspect kept
    EXPECT_EQ(fmt->pixelFormat, PixelFormat::Grey);
    EXPECT_DOUBLE_EQ(fmt->fps, 10);
    ASSERT_TRUE(src->start().ok());
    src->nextFrame(1s).value().release();
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->pixelFormat(), PixelFormat::Grey);
    EXPECT_EQ(f->size(), cv::Size(32, 24));
    EXPECT_EQ(f->timestamp(), 100ms);
    auto g = f->grey();
    ASSERT_TRUE(g.ok());
    EXPECT_EQ(g->type(), CV_8UC1);
    EXPECT_EQ(frameIdOf(*f->bgr()), 1);
}

TEST_F(ReplayTest, APlainImageIsAStillCamera) {
    const std::string path = tmp / "still.png";
    cv::imwrite(path, test::flatFrame(7));
    auto src = replay({path, true, false, 0, -1, 0});
    ASSERT_TRUE(src->start().ok());
    EXPECT_EQ(playAll(*src, 3), (std::vector<int>{7, 7, 7}));
}

TEST_F(ReplayTest, AnUnreadableImageIsAnErrorAndPlayGoesOn) {
    const std::string dir = folder(4);
    { std::ofstream(dir + "/f2.png") << "not a png"; }
    auto src = replay({dir, false, false, 0, -1, 0});
    ASSERT_TRUE(src->start().ok());
    ASSERT_TRUE(src->nextFrame(1s).ok());
    auto bad = src->nextFrame(1s);
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().code, ErrorCode::ParseError);
    EXPECT_EQ(bad.error().message.rfind("replay: cannot read image: " + dir + "/f2.png: ", 0), 0u)
        << bad.error().message;
    auto next = src->nextFrame(1s);
    ASSERT_TRUE(next.ok());
    EXPECT_EQ(frameIdOf(*next->bgr()), 2);
    EXPECT_EQ(next->dropped(), 1u);
}

TEST_F(ReplayTest, AnImageOfAnotherSizeIsAnError) {
    const std::string dir = folder(3);
    cv::imwrite(dir + "/f2.png", test::flatFrame(1, {10, 10}));
    auto src = replay({dir, false, false, 0, -1, 0});
    ASSERT_TRUE(src->start().ok());
    ASSERT_TRUE(src->nextFrame(1s).ok());
    auto bad = src->nextFrame(1s);
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().message, "replay: " + dir + "/f2.png is 10x10, the clip is 64x48");
}

// Frames beyond the size bound are refused at configure(), from the container's header, so a
// clip of huge frames never streams them into memory; the error names the size, the limit and
// the URI key. 1200x900 is 1.08 MP: over a 1 MP bound, under the default 40.
TEST_F(ReplayTest, RefusesAVideoWhoseFramesAreLargerThanTheBound) {
    const std::string path = tmp / "big.avi";
    ASSERT_TRUE(test::writeVideo(path, 3, 25, {1200, 900}));
    auto uri = parseSourceUri("replay:" + path + "?max_megapixels=1");
    ASSERT_TRUE(uri.ok()) << uri.error().message;
    EXPECT_EQ(uri->replay.maxFramePixels, 1'000'000);
    auto refused = replay(uri->replay)->configure({});
    ASSERT_FALSE(refused.ok());
    EXPECT_EQ(refused.error().code, ErrorCode::InvalidArgument);
    EXPECT_EQ(refused.error().message,
              "replay: " + path + ": frames of 1200x900 (1.1 megapixels) are larger than the 1.0 "
              "allowed (the source URI's max_megapixels=N raises the limit)");
    // The default bound (40 MP) plays it.
    auto src = replay({path, false, false, 0, -1, 0});
    auto format = src->configure({});
    ASSERT_TRUE(format.ok()) << format.error().message;
    EXPECT_EQ(format->width, 1200);
    EXPECT_EQ(ReplayOptions{}.maxFramePixels, 40'000'000);
}

// A folder of images is held to the same bound, from the first image's header.
TEST_F(ReplayTest, RefusesAFolderWhoseImagesAreLargerThanTheBound) {
    const std::string dir = tmp / "big";
    test::writeImageFolder(dir, 2, {1200, 900});
    ReplayOptions o{dir, false, false, 0, -1, 0};
    o.maxFramePixels = 1'000'000;
    auto refused = replay(o)->configure({});
    ASSERT_FALSE(refused.ok());
    EXPECT_EQ(refused.error().code, ErrorCode::InvalidArgument);
    EXPECT_NE(refused.error().message.find("the source URI's max_megapixels=N"), std::string::npos)
        << refused.error().message;
}

TEST_F(ReplayTest, ClearErrorsForBadClipsAndOptions) {
    auto missing = replay({tmp / "nope.mp4", false, false, 0, -1, 0})->configure({});
    ASSERT_FALSE(missing.ok());
    EXPECT_EQ(missing.error().code, ErrorCode::NotFound);
    EXPECT_EQ(missing.error().message, "replay: no such file or folder: " + tmp / "nope.mp4");

    std::filesystem::create_directories(tmp / "empty");
    auto empty = replay({tmp / "empty", false, false, 0, -1, 0})->configure({});
    ASSERT_FALSE(empty.ok());
    EXPECT_EQ(empty.error().code, ErrorCode::NotFound);
    EXPECT_NE(empty.error().message.find("no images"), std::string::npos);

    { std::ofstream(tmp / "text.mp4") << "this is not a video\n"; }
    auto text = replay({tmp / "text.mp4", false, false, 0, -1, 0})->configure({});
    ASSERT_FALSE(text.ok());
    EXPECT_EQ(text.error().code, ErrorCode::ParseError);
    EXPECT_NE(text.error().message.find("text.mp4 is not a video"), std::string::npos);

    const std::string dir = folder(10);
    auto past = replay({dir, false, false, 10, -1, 0})->configure({});
    ASSERT_FALSE(past.ok());
    EXPECT_EQ(past.error().code, ErrorCode::InvalidArgument);
    EXPECT_EQ(past.error().message, "replay: first=10 is past the end of " + dir + " (10 frames)");
    auto lastPast = replay({dir, false, false, 0, 12, 0})->configure({});
    EXPECT_EQ(lastPast.error().message,
              "replay: last=12 is past the end of " + dir + " (10 frames)");
    auto backwards = replay({dir, false, false, 5, 3, 0})->configure({});
    EXPECT_EQ(backwards.error().message, "replay: last=3 is before first=5");

    SourceConfig yuyv;
    yuyv.pixelFormat = PixelFormat::Yuyv;
    auto fmt = replay({dir, false, false, 0, -1, 0})->configure(yuyv);
    ASSERT_FALSE(fmt.ok());
    EXPECT_EQ(fmt.error().code, ErrorCode::Unsupported);
    EXPECT_EQ(fmt.error().message, "replay: produces BGR24 or GREY frames, not YUYV");

    auto notStarted = replay({dir, false, false, 0, -1, 0})->nextFrame(1s);
    EXPECT_EQ(notStarted.error().code, ErrorCode::InvalidArgument);
}

TEST_F(ReplayTest, FramesOwnTheirPixelsAfterTheSourceIsGone) {
    auto src = replay({folder(), false, false, 0, -1, 0});
    ASSERT_TRUE(src->start().ok());
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok());
    Frame frame = std::move(*f);
    auto next = src->nextFrame(1s);  // decoding on must not overwrite the held frame
    ASSERT_TRUE(next.ok());
    src.reset();
    EXPECT_EQ(frameIdOf(*frame.bgr()), 0);
    EXPECT_EQ(frameIdOf(*next->bgr()), 1);
}

}  // namespace
