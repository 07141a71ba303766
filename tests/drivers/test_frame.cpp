// Frame ownership and caching, pixel-format names, and the raw-buffer conversions' checks.
#include <gtest/gtest.h>

#include <linux/videodev2.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "drivers/camera/convert.hpp"
#include "drivers/camera/frame.hpp"
#include "drivers/v4l2/simulated_v4l2.hpp"

using namespace ftd;
using namespace ftd::drivers;
using namespace std::chrono_literals;

namespace {

// A buffer that records when it is given back, and can keep NV12's planes apart.
class CountingBuffer final : public FrameBuffer {
  public:
    CountingBuffer(std::vector<std::uint8_t> y, int &returned, std::vector<std::uint8_t> uv = {})
        : y_(std::move(y)), uv_(std::move(uv)), returned_(returned) {}
    ~CountingBuffer() override { ++returned_; }
    const std::uint8_t *data() const noexcept override { return y_.data(); }
    std::size_t capacity() const noexcept override { return y_.size(); }
    const std::uint8_t *uvPlane() const noexcept override {
        return uv_.empty() ? nullptr : uv_.data();
    }

  private:
    std::vector<std::uint8_t> y_, uv_;
    int &returned_;
};

double meanAbsDiff(const cv::Mat &a, const cv::Mat &b) {
    cv::Mat d;
    cv::absdiff(a, b, d);
    const cv::Scalar m = cv::mean(d);
    return (m[0] + m[1] + m[2]) / a.channels();
}

FrameInfo infoFor(PixelFormat f, int w, int h, std::size_t stride, std::size_t bytes) {
    FrameInfo i;
    i.pixelFormat = f;
    i.width = w;
    i.height = h;
    i.stride = stride;
    i.bytesUsed = bytes;
    return i;
}

TEST(PixelFormatNames, ParseAndPrint) {
    for (PixelFormat p : kAllPixelFormats) EXPECT_EQ(*parsePixelFormat(toString(p)), p);
    EXPECT_EQ(*parsePixelFormat("MJPG"), PixelFormat::Mjpeg);
    EXPECT_EQ(*parsePixelFormat("gray"), PixelFormat::Grey);
    EXPECT_EQ(*parsePixelFormat("YUY2"), PixelFormat::Yuyv);
    EXPECT_EQ(parsePixelFormat("rgb565").error().message,
              "unknown pixel format 'rgb565' (expected bgr, bgrx, grey, yuyv, nv12 or mjpeg)");
    EXPECT_EQ(fromV4l2Fourcc(V4L2_PIX_FMT_JPEG), PixelFormat::Mjpeg);
    EXPECT_FALSE(fromV4l2Fourcc(V4L2_PIX_FMT_H264).has_value());
    for (PixelFormat p : kAllPixelFormats) EXPECT_EQ(fromV4l2Fourcc(toV4l2Fourcc(p)), p);
    EXPECT_EQ(fourccToString(V4L2_PIX_FMT_H264), "H264");
    EXPECT_EQ(fourccToString(V4L2_PIX_FMT_GREY), "GREY");
    EXPECT_EQ(minimumFrameBytes(PixelFormat::Nv12, 4, 4, 8), 8u * 5 + 4);
    StreamFormat s{PixelFormat::Yuyv, 640, 480, 1280, 30, 4};
    EXPECT_EQ(s.describe(), "YUYV 640x480 @ 30 fps, 4 buffers");
}

TEST(FrameTest, TheBufferGoesBackExactlyOnce) {
    int returned = 0;
    {
        Frame f(infoFor(PixelFormat::Grey, 4, 2, 4, 8),
                std::make_unique<CountingBuffer>(std::vector<std::uint8_t>(8, 7), returned));
        EXPECT_FALSE(f.empty());
        Frame g = std::move(f);
        EXPECT_TRUE(f.empty());
        EXPECT_EQ(returned, 0);
        Frame h;
        h = std::move(g);
        EXPECT_EQ(returned, 0);
        auto grey = h.grey();
        ASSERT_TRUE(grey.ok());
        h.release();
        EXPECT_EQ(returned, 1);
        EXPECT_TRUE(h.empty());
        EXPECT_EQ(h.data(), nullptr);
        EXPECT_EQ(grey->at<std::uint8_t>(1, 3), 7);  // the Mat owns its pixels
        auto cached = h.grey();                      // a released frame still has what it converted
        ASSERT_TRUE(cached.ok());
        auto bgr = h.bgr();
        ASSERT_FALSE(bgr.ok());
        EXPECT_EQ(bgr.error().message, "bgr() of an empty or released frame");
    }
    EXPECT_EQ(returned, 1);
    int second = 0;
    {
        Frame a(infoFor(PixelFormat::Grey, 4, 2, 4, 8),
                std::make_unique<CountingBuffer>(std::vector<std::uint8_t>(8, 1), second));
        Frame b(infoFor(PixelFormat::Grey, 4, 2, 4, 8),
                std::make_unique<CountingBuffer>(std::vector<std::uint8_t>(8, 2), second));
        a = std::move(b);  // a's old buffer goes back now
        EXPECT_EQ(second, 1);
    }
    EXPECT_EQ(second, 2);
}

TEST(FrameTest, BgrFramesShareTheirMatAndCacheConversions) {
    const cv::Mat img = simulatedScene({64, 48}, 3);
    Frame f = Frame::fromMat(img, 9, 5ms);
    EXPECT_EQ(f.sequence(), 9u);
    EXPECT_EQ(f.timestamp(), 5ms);
    EXPECT_EQ(f.pixelFormat(), PixelFormat::Bgr24);
    auto bgr = f.bgr();
    ASSERT_TRUE(bgr.ok());
    EXPECT_EQ(bgr->data, img.data);  // no copy for BGR images
    auto grey1 = f.grey();
    auto grey2 = f.grey();
    ASSERT_TRUE(grey1.ok() && grey2.ok());
    EXPECT_EQ(grey1->data, grey2->data);  // converted once
    EXPECT_TRUE(Frame::fromMat(cv::Mat(4, 4, CV_32FC1), 0, 0ns).empty());
    EXPECT_TRUE(Frame::fromMat(cv::Mat(), 0, 0ns).empty());
    Frame released = Frame::fromMat(img, 0, 0ns);
    ASSERT_TRUE(released.bgr().ok());
    released.release();
    auto g = released.grey();  // made from the cached BGR picture
    ASSERT_TRUE(g.ok());
    EXPECT_EQ(g->size(), cv::Size(64, 48));
}

TEST(FrameTest, CloneIsADeepCopy) {
    std::vector<std::uint8_t> yuyv =
        encodeForV4l2(simulatedScene({32, 16}, 1), V4L2_PIX_FMT_YUYV, 64);
    int returned = 0;
    FrameInfo info = infoFor(PixelFormat::Yuyv, 32, 16, 64, yuyv.size());
    info.sequence = 4;
    Frame f(info, std::make_unique<CountingBuffer>(yuyv, returned));
    Frame c = f.clone();
    EXPECT_NE(c.data(), f.data());
    EXPECT_EQ(c.sequence(), 4u);
    f.release();
    EXPECT_EQ(returned, 1);
    auto bgr = c.bgr();
    ASSERT_TRUE(bgr.ok());
    EXPECT_LT(meanAbsDiff(*bgr, simulatedScene({32, 16}, 1)), 3.0);
}

TEST(FrameTest, Nv12WithASeparateUvPlane) {
    const cv::Mat scene = simulatedScene({32, 16}, 2);
    std::vector<std::uint8_t> nv12 = encodeForV4l2(scene, V4L2_PIX_FMT_NV12, 48);
    std::vector<std::uint8_t> y(nv12.begin(), nv12.begin() + 48 * 16);
    std::vector<std::uint8_t> uv(nv12.begin() + 48 * 16, nv12.end());
    int returned = 0;
    Frame f(infoFor(PixelFormat::Nv12, 32, 16, 48, y.size()),
            std::make_unique<CountingBuffer>(y, returned, uv));
    auto bgr = f.bgr();
    ASSERT_TRUE(bgr.ok()) << bgr.error().describe();
    EXPECT_LT(meanAbsDiff(*bgr, scene), 3.0);
    Frame c = f.clone();  // the copy puts the planes together
    c.setDropped(0);
    Frame fresh = Frame::fromBytes(
        c.info(), std::vector<std::uint8_t>(c.data(), c.data() + c.info().bytesUsed));
    auto again = fresh.bgr();
    ASSERT_TRUE(again.ok()) << again.error().describe();
    EXPECT_LT(meanAbsDiff(*again, scene), 3.0);
}

TEST(ConvertTest, RejectsBuffersThatCannotHoldTheFrame) {
    std::vector<std::uint8_t> bytes(100, 0);
    cv::Mat out;
    const auto check = [&](ImageView v, const std::string &msg) {
        auto r = convertToBgr(v, out);
        ASSERT_FALSE(r.ok()) << msg;
        EXPECT_EQ(r.error().code, ErrorCode::ParseError);
        EXPECT_EQ(r.error().message, msg);
        auto g = convertToGrey(v, out);
        ASSERT_FALSE(g.ok());
    };
    check({PixelFormat::Yuyv, 640, 480, 1280, bytes.data(), bytes.size(), nullptr},
          "YUYV 640x480 frame: has 100 bytes, needs 614400");
    check({PixelFormat::Yuyv, 5, 2, 10, bytes.data(), bytes.size(), nullptr},
          "YUYV 5x2 frame: odd width");
    check({PixelFormat::Nv12, 4, 3, 4, bytes.data(), bytes.size(), nullptr},
          "NV12 4x3 frame: odd height");
    check({PixelFormat::Bgr24, 10, 2, 20, bytes.data(), bytes.size(), nullptr},
          "BGR24 10x2 frame: stride 20 is narrower than a line (30 bytes)");
    check({PixelFormat::Grey, 0, 2, 20, bytes.data(), bytes.size(), nullptr},
          "GREY 0x2 frame: empty size");
    check({PixelFormat::Grey, 2, 2, 2, nullptr, 4, nullptr}, "GREY 2x2 frame: no data");
    check({PixelFormat::Mjpeg, 8, 8, 0, bytes.data(), 2, nullptr},
          "MJPEG 8x8 frame: 2 bytes is too short for a JPEG");
    check({PixelFormat::Mjpeg, 8, 8, 0, bytes.data(), bytes.size(), nullptr},
          "MJPEG 8x8 frame: 100 bytes do not decode as JPEG");
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", simulatedScene({32, 16}, 0), jpeg);
    check({PixelFormat::Mjpeg, 64, 48, 0, jpeg.data(), jpeg.size(), nullptr},
          "MJPEG 64x48 frame: the JPEG decodes to 32x16");
}

// Found by the frame fuzz target (tests/fuzz/regressions/frame/): the decoder allocated what a
// JPEG's header claims (2.7 GB) before the size check. The header is now read first.
TEST(ConvertTest, MjpegHeaderSizeIsCheckedBeforeDecoding) {
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", simulatedScene({32, 16}, 0), jpeg);
    cv::Mat out;
    ASSERT_TRUE(convertToBgr({PixelFormat::Mjpeg, 32, 16, 0, jpeg.data(), jpeg.size(), nullptr}, out));
    EXPECT_EQ(out.size(), cv::Size(32, 16));
    // The same JPEG with its frame header saying 60000 x 50000.
    std::size_t sof = 2;
    while (!(jpeg[sof] == 0xFF && jpeg[sof + 1] == 0xC0)) sof += 2 + (jpeg[sof + 2] << 8 | jpeg[sof + 3]);
    auto big = jpeg;
    big[sof + 5] = 50000 >> 8;
    big[sof + 6] = 50000 & 255;
    big[sof + 7] = 60000 >> 8;
    big[sof + 8] = 60000 & 255;
    auto r = convertToBgr({PixelFormat::Mjpeg, 32, 16, 0, big.data(), big.size(), nullptr}, out);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "MJPEG 32x16 frame: the JPEG decodes to 60000x50000");
    EXPECT_TRUE(out.empty());
    // Cut before the frame header: not a JPEG we can use.
    r = convertToGrey({PixelFormat::Mjpeg, 32, 16, 0, jpeg.data(), sof + 4, nullptr}, out);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "MJPEG 32x16 frame: " + std::to_string(sof + 4) +
                                     " bytes do not decode as JPEG");
    // Another format imdecode knows (PNG) is not taken for a JPEG.
    std::vector<std::uint8_t> png;
    cv::imencode(".png", simulatedScene({32, 16}, 0), png);
    r = convertToBgr({PixelFormat::Mjpeg, 32, 16, 0, png.data(), png.size(), nullptr}, out);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message,
              "MJPEG 32x16 frame: " + std::to_string(png.size()) + " bytes do not decode as JPEG");
}

TEST(ConvertTest, ReusesTheOutputButNeverOneThatIsShared) {
    std::vector<std::uint8_t> grey(64 * 48, 50);
    const ImageView v{PixelFormat::Grey, 64, 48, 64, grey.data(), grey.size(), nullptr};
    cv::Mat out;
    ASSERT_TRUE(convertToBgr(v, out).ok());
    const std::uint8_t *first = out.data;
    ASSERT_TRUE(convertToBgr(v, out).ok());
    EXPECT_EQ(out.data, first);  // same size: no new allocation
    cv::Mat held = out;          // a consumer still holds the last picture
    grey.assign(grey.size(), 200);
    ASSERT_TRUE(convertToBgr(v, out).ok());
    EXPECT_NE(out.data, held.data);
    EXPECT_EQ(held.at<cv::Vec3b>(0, 0)[0], 50);  // untouched
    EXPECT_EQ(out.at<cv::Vec3b>(0, 0)[0], 200);
}

TEST(ConvertTest, GreyOfYuvMatchesTheGreyOfItsBgr) {
    const cv::Mat scene = simulatedScene({64, 48}, 5);
    for (std::uint32_t fourcc : {V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_NV12}) {
        std::vector<std::uint8_t> raw =
            encodeForV4l2(scene, fourcc, 64 * (fourcc == V4L2_PIX_FMT_YUYV ? 2 : 1));
        const ImageView v{*fromV4l2Fourcc(fourcc),
                          64,
                          48,
                          64u * (fourcc == V4L2_PIX_FMT_YUYV ? 2 : 1),
                          raw.data(),
                          raw.size(),
                          nullptr};
        cv::Mat bgr, grey, greyOfBgr;
        ASSERT_TRUE(convertToBgr(v, bgr).ok());
        ASSERT_TRUE(convertToGrey(v, grey).ok());
        cv::cvtColor(bgr, greyOfBgr, cv::COLOR_BGR2GRAY);
        EXPECT_LT(meanAbsDiff(grey, greyOfBgr), 1.5) << fourccToString(fourcc);
    }
}

}  // namespace
