// Pictures from files: the size from each format's header, before decoding, and the limits.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "drivers/files/file_io.hpp"
#include "drivers/files/image_file.hpp"

using namespace ftd;
using namespace ftd::drivers;

namespace {

std::string slurp(const std::string &path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

class ImageFileTest : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = ::testing::TempDir() + "ftd_image_file_test";
        std::filesystem::create_directories(dir_);
    }
    std::string dir_;
};

TEST_F(ImageFileTest, EveryFormatsHeaderGivesItsSize) {
    const cv::Mat img(37, 53, CV_8UC3, cv::Scalar(10, 120, 200));
    for (const char *ext : {".png", ".jpg", ".bmp", ".ppm", ".pgm", ".tif", ".webp"}) {
        SCOPED_TRACE(ext);
        const std::string path = dir_ + "/a" + ext;
        cv::Mat grey;
        cv::extractChannel(img, grey, 1);
        ASSERT_TRUE(cv::imwrite(path, std::string(ext) == ".pgm" ? grey : img));
        const auto h = readImageHeader(slurp(path));
        ASSERT_TRUE(h);
        EXPECT_EQ(h->size, cv::Size(53, 37));
        auto read = readImageFile(path, ImageLimits{});
        ASSERT_TRUE(read) << read.error().message;
        EXPECT_EQ(read->size(), cv::Size(53, 37));
        EXPECT_EQ(read->type(), CV_8UC3);
    }
    // Lossless WebP (VP8L) and a PNM with a comment in its header.
    const std::string ll = dir_ + "/l.webp";
    ASSERT_TRUE(cv::imwrite(ll, img, {cv::IMWRITE_WEBP_QUALITY, 101}));
    EXPECT_EQ(readImageHeader(slurp(ll))->size, cv::Size(53, 37));
    EXPECT_EQ(readImageHeader("P6\n# made by hand\n640 480\n255\n")->size, cv::Size(640, 480));
}

TEST_F(ImageFileTest, TheLimitIsCheckedFromTheHeaderAndNamesWhatRaisesIt) {
    const std::string path = dir_ + "/big.png";
    ASSERT_TRUE(cv::imwrite(path, cv::Mat(300, 400, CV_8UC3, cv::Scalar::all(0))));
    ImageLimits l;
    l.maxPixels = 100'000;
    l.raisedBy = "--max-target-megapixels";
    auto r = readImageFile(path, l);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
    EXPECT_EQ(r.error().message, path + ": 400x300 pixels (0.1 megapixels) is larger than the 0.1 megapixels "
                                        "allowed (--max-target-megapixels raises it)");
    l.maxPixels = 120'000;
    EXPECT_TRUE(readImageFile(path, l));
    l.maxFileBytes = 10;
    auto b = readImageFile(path, l);
    ASSERT_FALSE(b);
    EXPECT_NE(b.error().message.find("allowed (--max-target-megapixels raises it)"), std::string::npos);
}

TEST_F(ImageFileTest, WhatIsNotAPictureIsNamed) {
    const std::string junk = dir_ + "/junk.png";
    std::ofstream(junk) << "not a png";
    auto r = readImageFile(junk, ImageLimits{});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::ParseError);
    EXPECT_EQ(r.error().message, junk + ": not an image whose size can be read before decoding it (PNG, JPEG, "
                                        "BMP, WebP, TIFF or PNM expected)");
    EXPECT_EQ(readImageFile(dir_ + "/none.png", ImageLimits{}).error().code, ErrorCode::NotFound);
    EXPECT_FALSE(readImageHeader(""));
    EXPECT_FALSE(readImageHeader("\xFF\xD8\xFF"));  // a JPEG cut before its frame header
    EXPECT_FALSE(readImageHeader("P6\n99999999999 1\n255\n"));  // a side of 11 digits is not read as 9
    EXPECT_FALSE(readImageHeader(std::string("II*\0\xff\xff\xff\x7f", 8)));  // its IFD beyond the end
    // A PNG whose data stop after the header: the size is known, the decode fails.
    std::string png = slurp(dir_ + "/a.png");
    if (png.empty()) {
        ASSERT_TRUE(cv::imwrite(dir_ + "/a.png", cv::Mat(37, 53, CV_8UC3, cv::Scalar::all(9))));
        png = slurp(dir_ + "/a.png");
    }
    const std::string cut = dir_ + "/cut.png";
    std::ofstream(cut, std::ios::binary) << png.substr(0, 40);
    auto c = readImageFile(cut, ImageLimits{});
    ASSERT_FALSE(c);
    EXPECT_EQ(c.error().code, ErrorCode::ParseError);
}

// A picture, a model or a config named by a FIFO that nobody writes: open() alone would block
// for ever. The read waits up to its limit, then fails naming the path and the limit; a FIFO
// whose writer does write is read whole.
TEST_F(ImageFileTest, AFifoNobodyWritesFailsAtTheStallLimit) {
    const std::string fifo = dir_ + "/silent.png";
    ::unlink(fifo.c_str());
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    const auto t0 = std::chrono::steady_clock::now();
    auto r = readFile(fifo, 1 << 20, std::chrono::milliseconds(200));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Timeout);
    EXPECT_EQ(r.error().message, fifo + ": no data within 200 ms (it is a pipe or a device, not a "
                                        "file; the limit is fixed: give a file)");
    EXPECT_GE(s, 0.19);
    EXPECT_LT(s, 3.0);
    auto w = waitForInput(fifo, std::chrono::milliseconds(100));
    ASSERT_FALSE(w);
    EXPECT_EQ(w.error().code, ErrorCode::Timeout);
    // The default limit is what the pictures' reader uses.
    EXPECT_EQ(kInputStallLimit, std::chrono::milliseconds(5000));
    EXPECT_TRUE(waitForInput(dir_).ok());  // a folder: the stream refuses it, not this
    EXPECT_EQ(waitForInput(dir_ + "/none").error().code, ErrorCode::NotFound);

    std::thread writer([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        std::ofstream(fifo) << "hello from a pipe";
    });
    auto got = readFile(fifo, 1 << 20, std::chrono::milliseconds(3000));
    writer.join();
    ASSERT_TRUE(got) << got.error().message;
    EXPECT_EQ(*got, "hello from a pipe");
    ::unlink(fifo.c_str());
}

}  // namespace
