// VideoRecorder: the video on its own thread. A stalled sink never blocks add() (the output
// thread): the oldest pictures are dropped and counted; close() writes what is queued. The
// caller's JPEG goes to a sink that stores JPEGs at its quality, the picture otherwise.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include <opencv2/videoio.hpp>

#include "drivers/sinks/jpeg_encoder.hpp"
#include "firmware/video_recorder.hpp"
#include "tests/drivers/clip_helpers.hpp"

using namespace ftd;
using namespace ftd::firmware;
using namespace std::chrono_literals;

namespace {

// A sink that records what it got and, while `hold` is set, blocks in write (a disk stall).
class StallingSink final : public drivers::FrameSink {
  public:
    explicit StallingSink(int quality) : quality_(quality) {}
    std::string name() const override { return "stalling"; }
    Result<void> open(const drivers::SinkFormat &) override { return {}; }
    Result<void> write(const cv::Mat &, std::chrono::nanoseconds) override {
        wait();
        ++pictures;
        return {};
    }
    Result<void> writeJpeg(std::string_view, std::chrono::nanoseconds) override {
        wait();
        ++jpegs;
        return {};
    }
    Result<void> close() override { return {}; }
    std::int64_t framesWritten() const noexcept override { return pictures + jpegs; }
    int storesJpegAt() const noexcept override { return quality_; }
    void release() {
        {
            std::lock_guard<std::mutex> lock(m_);
            hold_ = false;
        }
        cv_.notify_all();
    }
    std::atomic<int> pictures{0}, jpegs{0};

  private:
    void wait() {
        std::unique_lock<std::mutex> lock(m_);
        cv_.wait(lock, [&] { return !hold_; });
    }
    int quality_;
    std::mutex m_;
    std::condition_variable cv_;
    bool hold_ = true;
};

}  // namespace

TEST(VideoRecorder, AStalledDiskDropsTheOldestAndNeverBlocksTheCaller) {
    auto owned = std::make_unique<StallingSink>(80);
    StallingSink &sink = *owned;
    VideoRecorder r(std::move(owned));
    EXPECT_EQ(r.jpegQuality(), 80);
    const auto jpeg = std::make_shared<const std::string>("\xff\xd8\xff\xd9");
    const int n = static_cast<int>(VideoRecorder::kDepth) + 20;
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < n; ++k) r.add(ftd::test::flatFrame(k), jpeg);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, 500ms) << "add() waited for the sink";
    sink.release();
    ASSERT_TRUE(r.close());
    // One picture may have been in the sink's hands when it stalled; the rest queued or dropped.
    EXPECT_GE(r.dropped(), 19u);
    EXPECT_LE(r.dropped(), 20u);
    EXPECT_EQ(r.written(), n - static_cast<std::int64_t>(r.dropped()));
    EXPECT_EQ(sink.jpegs.load(), r.written());
    EXPECT_EQ(sink.pictures.load(), 0);
}

TEST(VideoRecorder, ASinkThatStoresNoJpegsGetsThePictures) {
    auto owned = std::make_unique<StallingSink>(0);
    StallingSink &sink = *owned;
    sink.release();
    VideoRecorder r(std::move(owned));
    for (int k = 0; k < 5; ++k) r.add(ftd::test::flatFrame(k), std::make_shared<const std::string>("x"));
    ASSERT_TRUE(r.close());
    EXPECT_EQ(sink.pictures.load(), 5);
    EXPECT_EQ(sink.jpegs.load(), 0);
}

// An MJPEG file at a quality of its own: the recorder is given no JPEG and the sink encodes.
TEST(VideoRecorder, WritesARealVideoFromPicturesOrJpegs) {
    ftd::test::TempDir dir;
    for (const bool withJpeg : {false, true}) {
        const std::string path = dir / (withJpeg ? "j.avi" : "p.avi");
        auto sink = drivers::makeSink(path);
        ASSERT_TRUE(sink);
        drivers::SinkFormat f{64, 48, 25};
        f.jpegQuality = 90;
        ASSERT_TRUE((*sink)->open(f));
        // The pictures outlive the recorder's thread (close() joins it): freed here while the
        // thread had just let one go, the free raced its read in TSan's eyes, since OpenCV's
        // reference count is inside the uninstrumented libopencv_core (pixel_handoff.hpp); the
        // daemon says the order with takePixelsBack, a test of the recorder need not.
        std::vector<cv::Mat> pictures;
        VideoRecorder r(std::move(*sink));
        drivers::JpegEncoder enc(90);
        for (int k = 0; k < 10; ++k) {
            pictures.push_back(ftd::test::flatFrame(k));
            r.add(pictures.back(), withJpeg ? *enc.encode(pictures.back()) : nullptr);
        }
        ASSERT_TRUE(r.close());
        EXPECT_EQ(r.written(), 10);
        cv::VideoCapture v(path);
        std::vector<int> ids;
        cv::Mat m;
        while (v.read(m)) ids.push_back(ftd::test::frameIdOf(m));
        EXPECT_EQ(ids, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9})) << path;
    }
}
