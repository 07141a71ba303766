// JpegEncoder: after any change (a few pixels, a block, a corner, every pixel, none) its JPEG is
// byte for byte the whole picture encoded afresh (encodeJpeg), it re-encodes only the tiles that
// changed, and the JPEG decodes back to the picture.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "drivers/sinks/jpeg_encoder.hpp"

using namespace ftd;
using namespace ftd::drivers;

namespace {

// A smooth picture with some texture (gradients and circles), like a portrait more than noise.
cv::Mat picture(cv::Size size, int seed) {
    cv::Mat m(size, CV_8UC3);
    for (int y = 0; y < m.rows; ++y) {
        for (int x = 0; x < m.cols; ++x) {
            m.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>((x + seed) % 256), static_cast<uchar>((y * 2) % 256),
                                              static_cast<uchar>((x + y) / 3 % 256));
        }
    }
    cv::circle(m, {m.cols / 2, m.rows / 3}, m.rows / 5, cv::Scalar(40, 90, 200), cv::FILLED, cv::LINE_AA);
    return m;
}

std::string whole(const cv::Mat &m, int quality) {
    auto j = encodeJpeg(m, quality);
    EXPECT_TRUE(j.ok());
    return j ? *j : std::string();
}

int restartMarkers(const std::string &j) {
    int n = 0;
    for (std::size_t i = 0; i + 1 < j.size(); ++i)
        n += static_cast<unsigned char>(j[i]) == 0xFF && (static_cast<unsigned char>(j[i + 1]) & 0xF8) == 0xD0;
    return n;
}

}  // namespace

TEST(JpegEncoder, TilesDivideTheMcuRow) {
    EXPECT_EQ(JpegEncoder::tileWidth(640), 128);    // 40 MCUs: 5 tiles of 8
    EXPECT_EQ(JpegEncoder::tileWidth(64), 64);      // 4 MCUs: one tile
    EXPECT_EQ(JpegEncoder::tileWidth(360), 368);    // 23 MCUs, the last partial: prime, a whole row
    EXPECT_EQ(JpegEncoder::tileWidth(1280), 128);   // 80 MCUs: 10 tiles of 8
    EXPECT_EQ(JpegEncoder::tileWidth(1000), 112);   // 63 MCUs: 9 tiles of 7
}

TEST(JpegEncoder, EveryChangeGivesTheWholePicturesBytes) {
    for (const cv::Size size : {cv::Size(640, 994), cv::Size(643, 397), cv::Size(200, 120)}) {
        JpegEncoder enc(80);
        cv::Mat m = picture(size, 0);
        auto first = enc.encode(m);
        ASSERT_TRUE(first.ok());
        EXPECT_EQ(**first, whole(m, 80));
        const int tiles = enc.tiles();
        EXPECT_EQ(enc.tilesEncoded(), tiles);
        EXPECT_EQ(restartMarkers(**first), tiles - 1);

        struct Change {
            const char *what;
            cv::Rect box;
            int expectTiles;  // -1: do not check
        };
        const int tw = JpegEncoder::tileWidth(size.width);
        const std::vector<Change> changes = {
            {"one pixel", {(tw + 3) % size.width, 17, 1, 1}, 1},
            {"a face-sized block", {size.width / 3, size.height / 4, size.width / 3, size.height / 3}, -1},
            {"the bottom-right pixel", {size.width - 1, size.height - 1, 1, 1}, 1},
            {"the top-left pixel", {0, 0, 1, 1}, 1},
            {"two far corners", {0, 0, size.width, size.height}, tiles},
            {"nothing", {0, 0, 0, 0}, 0},
        };
        for (const Change &c : changes) {
            if (c.box.area() > 0) {
                if (std::string(c.what) == "two far corners") {
                    m = picture(size, 7);
                } else {
                    m(c.box) += cv::Scalar(9, 3, 5);
                }
            }
            auto j = enc.encode(m);
            ASSERT_TRUE(j.ok()) << c.what;
            EXPECT_EQ(**j, whole(m, 80)) << size << " " << c.what;
            if (c.expectTiles >= 0) {
                EXPECT_EQ(enc.tilesEncoded(), c.expectTiles) << size << " " << c.what;
            }
            EXPECT_LT(enc.tilesEncoded(), tiles + 1);
        }
        // A picture of another size starts afresh.
        const cv::Mat other = picture(size + cv::Size(16, 0), 3);
        auto j = enc.encode(other);
        ASSERT_TRUE(j.ok());
        EXPECT_EQ(**j, whole(other, 80));
    }
}

// With the area the picture may differ in (the avatar's face region), only the tiles meeting it
// are compared: changes inside it give the whole picture's bytes, as without the area.
TEST(JpegEncoder, AChangeInsideTheGivenAreaGivesTheWholePicturesBytes) {
    for (const cv::Size size : {cv::Size(640, 994), cv::Size(643, 397)}) {
        const int tw = JpegEncoder::tileWidth(size.width);
        // Not on tile boundaries: the tiles it meets are compared whole.
        const cv::Rect area(133, 37, 170, size.height / 3);
        ASSERT_EQ(area & cv::Rect(cv::Point(0, 0), size), area);
        const int meeting = ((area.x + area.width - 1) / tw - area.x / tw + 1) * ((area.y + area.height - 1) / 16 - area.y / 16 + 1);
        JpegEncoder enc(80);
        cv::Mat m = picture(size, 0);
        auto first = enc.encode(m, area);  // the first picture is encoded whole
        ASSERT_TRUE(first.ok());
        EXPECT_EQ(**first, whole(m, 80));
        for (const cv::Rect &change : {cv::Rect(area.x, area.y, 1, 1), cv::Rect(area.br() - cv::Point(1, 1), cv::Size(1, 1)),
                                       cv::Rect(area.x + 20, area.y + 30, 90, 60), area, cv::Rect()}) {
            if (!change.empty()) m(change) += cv::Scalar(9, 3, 5);
            auto j = enc.encode(m, area);
            ASSERT_TRUE(j.ok());
            EXPECT_EQ(**j, whole(m, 80)) << size << " " << change;
            EXPECT_LE(enc.tilesEncoded(), meeting) << change;
        }
    }
}

TEST(JpegEncoder, ComparesOnlyTheGivenArea) {
    // The contract's other side, so that a test sees the area is used: a change outside it is
    // not looked for (its tiles keep the bytes they had).
    const cv::Size size(640, 480);
    JpegEncoder enc(80);
    cv::Mat m = picture(size, 0);
    const std::string before = whole(m, 80);
    ASSERT_TRUE(enc.encode(m).ok());
    m(cv::Rect(600, 400, 8, 8)) += cv::Scalar(40, 40, 40);
    auto j = enc.encode(m, cv::Rect(0, 0, 300, 200));
    ASSERT_TRUE(j.ok());
    EXPECT_EQ(**j, before);
    EXPECT_EQ(enc.tilesEncoded(), 0);
    // Without the area the change is found.
    auto k = enc.encode(m);
    ASSERT_TRUE(k.ok());
    EXPECT_EQ(**k, whole(m, 80));
    EXPECT_EQ(enc.tilesEncoded(), 1);
}

TEST(JpegEncoder, AnOddlyStridedRegionEncodesAsItsCopy) {
    const cv::Mat big = picture({700, 500}, 1);
    const cv::Mat view = big(cv::Rect(13, 7, 640, 480));  // not contiguous
    JpegEncoder enc(90);
    auto j = enc.encode(view);
    ASSERT_TRUE(j.ok());
    EXPECT_EQ(**j, whole(view.clone(), 90));
}

TEST(JpegEncoder, DecodesBackCloseToThePicture) {
    const cv::Mat m = picture({640, 480}, 2);
    JpegEncoder enc(90);
    auto j = enc.encode(m);
    ASSERT_TRUE(j.ok());
    const cv::Mat back = cv::imdecode(std::vector<uchar>((*j)->begin(), (*j)->end()), cv::IMREAD_COLOR);
    ASSERT_EQ(back.size(), m.size());
    EXPECT_GT(cv::PSNR(back, m), 30.0);
}

TEST(JpegEncoder, RefusesWhatItCannotEncode) {
    JpegEncoder enc(80);
    EXPECT_EQ(enc.encode(cv::Mat()).error().message, "JPEG encoder: empty picture");
    EXPECT_EQ(enc.encode(cv::Mat(8, 8, CV_8UC1)).error().message,
              "JPEG encoder: pictures must be 8-bit BGR, got type 0");
    EXPECT_EQ(encodeJpeg(cv::Mat(8, 8, CV_32FC3), 80).error().code, ErrorCode::InvalidArgument);
}
