// Sinks on small generated frames: video files (read back: frame count and size), PNG folders
// (read back: exact pixels), the null sink, the spec factory and the errors.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "drivers/replay/replay_source.hpp"
#include "drivers/sinks/frame_sink.hpp"
#include "drivers/sinks/jpeg_encoder.hpp"
#include "tests/drivers/clip_helpers.hpp"

using namespace ftd;
using namespace ftd::drivers;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

int countFrames(const std::string &path, cv::Size &size) {
    cv::VideoCapture cap(path, cv::CAP_FFMPEG);
    if (!cap.isOpened()) return -1;
    int n = 0;
    cv::Mat m;
    while (cap.read(m)) {
        size = m.size();
        ++n;
    }
    return n;
}

class SinkTest : public ::testing::Test {
  protected:
    test::TempDir tmp;
};

TEST_F(SinkTest, VideoFilesByExtensionReadBack) {
    for (const char *name : {"out.avi", "out.mp4", "out.mkv", "out.mov"}) {
        const std::string path = tmp / name;
        VideoFileSink sink(path);
        ASSERT_TRUE(sink.open({64, 48, 25}).ok()) << name;
        for (int k = 0; k < 20; ++k) ASSERT_TRUE(sink.write(test::flatFrame(k), k * 40ms).ok());
        EXPECT_FALSE(fs::exists(path));  // nothing at the path until close()
        ASSERT_TRUE(sink.close().ok()) << name;
        EXPECT_EQ(sink.framesWritten(), 20);
        cv::Size size;
        EXPECT_EQ(countFrames(path, size), 20) << name;
        EXPECT_EQ(size, cv::Size(64, 48)) << name;
    }
    int partial = 0;
    for (const auto &e : fs::directory_iterator(tmp.path()))
        partial += e.path().filename().string().find(".partial-") != std::string::npos;
    EXPECT_EQ(partial, 0);
}

// kill -9 left hidden ".avatar.partial-PID.mp4" files that no run ever removed.
TEST_F(SinkTest, OpenRemovesThePartialsOfDeadRunsOnly) {
    const std::string dead = ".out.partial-999999999.mp4";  // above any pid_max: no such process
    const std::string alive = ".out.partial-" + std::to_string(::getppid()) + ".mp4";
    const std::string other = ".other.partial-999999999.mp4", notPid = ".out.partial-x1.mp4";
    for (const std::string &n : {dead, alive, other, notPid}) std::ofstream(tmp / n) << "half a video";
    VideoFileSink sink(tmp / "out.mp4");
    ASSERT_TRUE(sink.open({64, 48, 25}).ok());
    EXPECT_FALSE(fs::exists(tmp / dead));
    EXPECT_TRUE(fs::exists(tmp / alive));  // its writer may still be at work
    EXPECT_TRUE(fs::exists(tmp / other));  // another output's
    EXPECT_TRUE(fs::exists(tmp / notPid));
    ASSERT_TRUE(sink.write(test::flatFrame(1), 0ms).ok());
    ASSERT_TRUE(sink.close().ok());
}

TEST_F(SinkTest, FramesFromASourceGoIntoAVideo) {
    const std::string dir = tmp / "frames";
    test::writeImageFolder(dir, 12);
    ReplaySource src({dir, false, false, 0, -1, 0}, makeSteadyClock());
    auto fmt = src.configure({});
    ASSERT_TRUE(fmt.ok());
    ASSERT_TRUE(src.start().ok());
    VideoFileSink sink(tmp / "copy.avi");
    ASSERT_TRUE(sink.open({fmt->width, fmt->height, fmt->fps}).ok());
    for (;;) {
        auto f = src.nextFrame(1s);
        if (!f) break;
        ASSERT_TRUE(sink.write(*f).ok());
    }
    ASSERT_TRUE(sink.close().ok());
    cv::VideoCapture cap(tmp / "copy.avi", cv::CAP_FFMPEG);
    std::vector<int> ids;
    cv::Mat m;
    while (cap.read(m)) ids.push_back(test::frameIdOf(m));
    EXPECT_EQ(ids, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}));
    EXPECT_DOUBLE_EQ(cap.get(cv::CAP_PROP_FPS), 25);
}

// An MJPEG video stores the caller's JPEGs as they are (the daemon's, shared with the page):
// read back, each frame is the one encoded; an MPEG-4 video takes pictures only.
TEST_F(SinkTest, AnMjpegVideoStoresTheCallersJpegs) {
    for (const char *name : {"j.avi", "j.mkv"}) {
        VideoFileSink sink(tmp / name);
        EXPECT_EQ(sink.storesJpegAt(), 0);  // not open
        SinkFormat f{64, 48, 30};
        f.jpegQuality = 90;
        ASSERT_TRUE(sink.open(f).ok()) << name;
        EXPECT_EQ(sink.storesJpegAt(), 90);
        JpegEncoder enc(90);
        for (int k = 0; k < 12; ++k) {
            auto j = enc.encode(test::flatFrame(k));
            ASSERT_TRUE(j.ok());
            ASSERT_TRUE(sink.writeJpeg(**j, k * 33ms).ok()) << name;
        }
        EXPECT_EQ(sink.writeJpeg("", 0ns).error().message, "video sink " + tmp / name + ": empty JPEG");
        ASSERT_TRUE(sink.close().ok()) << name;
        EXPECT_EQ(sink.framesWritten(), 12);
        cv::VideoCapture cap(tmp / name, cv::CAP_FFMPEG);
        std::vector<int> ids;
        cv::Mat m;
        while (cap.read(m)) ids.push_back(test::frameIdOf(m));
        EXPECT_EQ(ids, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11})) << name;
        EXPECT_DOUBLE_EQ(cap.get(cv::CAP_PROP_FPS), 30) << name;
    }
    VideoFileSink mp4(tmp / "j.mp4");
    ASSERT_TRUE(mp4.open({64, 48, 30}).ok());
    EXPECT_EQ(mp4.storesJpegAt(), 0);
    EXPECT_EQ(mp4.writeJpeg("\xff\xd8\xff\xd9", 0ns).error().message,
              "video sink " + tmp / "j.mp4" + ": an MPEG-4 video does not store JPEGs");
    ASSERT_TRUE(mp4.write(test::flatFrame(0), 0ns).ok());
    ASSERT_TRUE(mp4.close().ok());
    SinkFormat bad{64, 48, 30};
    bad.jpegQuality = 0;
    EXPECT_EQ(VideoFileSink(tmp / "q.avi").open(bad).error().message,
              "video sink " + tmp / "q.avi" + ": JPEG quality 0 is not in 1..100");
    EXPECT_EQ(NullSink().writeJpeg("x", 0ns).error().message, "null: does not store JPEGs");
}

TEST_F(SinkTest, GreyImagesAreWrittenAsBgr) {
    VideoFileSink sink(tmp / "grey.avi");
    ASSERT_TRUE(sink.open({64, 48, 10}).ok());
    cv::Mat grey(48, 64, CV_8UC1, cv::Scalar(90));
    ASSERT_TRUE(sink.write(grey, 0ns).ok());
    ASSERT_TRUE(sink.close().ok());
    cv::Size size;
    EXPECT_EQ(countFrames(tmp / "grey.avi", size), 1);
}

TEST_F(SinkTest, ImageFolderWritesExactPngs) {
    ImageFolderSink sink(tmp / "out/pngs");  // the folder is created
    ASSERT_TRUE(sink.open({64, 48, 25}).ok());
    for (int k = 0; k < 5; ++k) ASSERT_TRUE(sink.write(test::flatFrame(k), 0ns).ok());
    ASSERT_TRUE(sink.close().ok());
    EXPECT_EQ(sink.framesWritten(), 5);
    EXPECT_EQ(sink.pathOf(3), tmp / "out/pngs/frame_000003.png");
    int n = 0;
    for (const auto &e : fs::directory_iterator(tmp / "out/pngs"))
        n += e.path().extension() == ".png";
    EXPECT_EQ(n, 5);
    const cv::Mat back = cv::imread(sink.pathOf(3), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(back.empty());
    EXPECT_EQ(cv::norm(back, test::flatFrame(3), cv::NORM_INF), 0.0);
}

TEST_F(SinkTest, NullSinkCountsAndChecks) {
    NullSink sink;
    EXPECT_EQ(sink.write(test::flatFrame(0), 0ns).error().code, ErrorCode::InvalidArgument);
    ASSERT_TRUE(sink.open({64, 48, 25}).ok());
    for (int k = 0; k < 7; ++k) ASSERT_TRUE(sink.write(test::flatFrame(k), 0ns).ok());
    EXPECT_EQ(sink.framesWritten(), 7);
    auto wrong = sink.write(test::flatFrame(0, {32, 16}), 0ns);
    ASSERT_FALSE(wrong.ok());
    EXPECT_EQ(wrong.error().message, "null sink: image 32x16 does not match the sink's 64x48");
    ASSERT_TRUE(sink.close().ok());
}

TEST_F(SinkTest, ErrorsNameThePathAndTheProblem) {
    VideoFileSink ext(tmp / "out.gif");
    auto e = ext.open({64, 48, 25});
    ASSERT_FALSE(e.ok());
    EXPECT_EQ(e.error().code, ErrorCode::InvalidArgument);
    EXPECT_EQ(e.error().message, "video sink " + tmp / "out.gif" +
                                     ": unknown video extension '.gif' (expected .mp4, .m4v, "
                                     ".mov, .avi or .mkv)");
    VideoFileSink nodir(tmp / "no/such/dir/out.mp4");
    auto d = nodir.open({64, 48, 25});
    ASSERT_FALSE(d.ok());
    EXPECT_EQ(d.error().code, ErrorCode::IoError);
    EXPECT_NE(d.error().message.find("does not exist"), std::string::npos);

    VideoFileSink video(tmp / "v.avi");
    EXPECT_EQ(video.open({0, 48, 25}).error().message,
              "video sink " + tmp / "v.avi" + ": bad size 0x48");
    EXPECT_EQ(video.write(test::flatFrame(0), 0ns).error().message,
              "video sink " + tmp / "v.avi" + ": write() before open()");
    ASSERT_TRUE(video.open({64, 48, 25}).ok());
    EXPECT_EQ(video.open({64, 48, 25}).error().message,
              "video sink " + tmp / "v.avi" + ": already open");
    cv::Mat floats(48, 64, CV_32FC3);
    EXPECT_NE(video.write(floats, 0ns).error().message.find("images must be 8-bit BGR or grey"),
              std::string::npos);
    EXPECT_EQ(video.write(cv::Mat(), 0ns).error().message,
              "video sink " + tmp / "v.avi" + ": empty image");
    EXPECT_EQ(video.write(Frame()).error().code, ErrorCode::InvalidArgument);  // an empty frame
    EXPECT_EQ(video.framesWritten(), 0);
    ASSERT_TRUE(video.write(test::flatFrame(0), 0ns).ok());
    ASSERT_TRUE(video.close().ok());

    // A file where the folder should be.
    { std::ofstream(tmp / "blocker") << "x"; }
    ImageFolderSink images(tmp / "blocker/sub");
    auto i = images.open({64, 48, 25});
    ASSERT_FALSE(i.ok());
    EXPECT_EQ(i.error().code, ErrorCode::IoError);
    EXPECT_EQ(i.error().message,
              "image sink " + tmp / "blocker/sub" + ": cannot create the folder");
}

TEST_F(SinkTest, ClosingAnEmptyVideoIsAnErrorAndLeavesNoFile) {
    VideoFileSink sink(tmp / "empty.mp4");
    ASSERT_TRUE(sink.open({64, 48, 25}).ok());
    auto r = sink.close();
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().message,
              "video sink " + tmp / "empty.mp4" + ": no frames were written; no file made");
    EXPECT_TRUE(fs::is_empty(tmp.path()));  // neither the video nor its temporary
    EXPECT_TRUE(sink.close().ok());         // closing again is a no-op
}

TEST(SinkFactory, MakesSinksFromSpecs) {
    auto n = makeSink("null");
    ASSERT_TRUE(n.ok());
    EXPECT_EQ((*n)->name(), "null");
    auto v = makeSink("video:/tmp/x.mp4");
    ASSERT_TRUE(v.ok());
    EXPECT_EQ((*v)->name(), "video:/tmp/x.mp4");
    auto bare = makeSink("out/run.avi");
    ASSERT_TRUE(bare.ok());
    EXPECT_EQ((*bare)->name(), "video:out/run.avi");
    auto i = makeSink("images:out/frames");
    ASSERT_TRUE(i.ok());
    EXPECT_EQ((*i)->name(), "images:out/frames");
    EXPECT_EQ(makeSink("video:x.gif").error().message,
              "sink: video:x.gif: unknown video extension '.gif' (expected .mp4, .m4v, .mov, .avi "
              "or .mkv)");
    EXPECT_EQ(makeSink("images:").error().message, "sink: images:: no folder after 'images:'");
    EXPECT_EQ(makeSink("http://x").error().message,
              "sink: http://x: expected null, video:PATH, images:FOLDER or a .mp4/.avi path");
}

}  // namespace
