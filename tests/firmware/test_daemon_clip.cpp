// The daemon on a real clip with the real synthesis: cap13 (not the model's performer) replayed
// in real time through the fake camera, with the camera covered for 1.6 s in the middle (black
// frames: in cap12 the real hand never fully covers the face), after a second of an empty camera. The UDP FAP stream records what
// the avatar showed, frame by frame: the state sequence, the FAPs while driving, and the ease
// back to neutral when the face is lost.
#include <filesystem>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/mpeg4/faps.hpp"
#include "core/synth/synthesizer.hpp"
#include "drivers/sinks/jpeg_encoder.hpp"
#include "firmware/daemon.hpp"
#include "firmware/renderer.hpp"
#include "tests/drivers/clip_helpers.hpp"
#include "tests/firmware/http_client.hpp"

using namespace ftd;
using namespace ftd::firmware;
using namespace std::chrono_literals;

namespace {

// Frames at 25 fps: an empty camera first (cap13's face is there from its first frame), then
// the visitor, covered, and back.
constexpr int kLead = 25, kBefore = 175, kCovered = 40, kAfter = 125;

// An MJPEG clip at 25 fps of cap13's frames in order (400x300) with runs of black frames (the
// camera covered or the visitor gone): each step is (black, n), n black frames or n of cap13's
// next ones. False when a file cannot be opened.
bool writeCap13(const std::string &path, const std::vector<std::pair<bool, int>> &plan) {
    cv::VideoCapture in(FTD_DATA_DIR "/cap13_edit2.mp4");
    cv::VideoWriter out(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0,
                        cv::Size(400, 300));
    if (!in.isOpened() || !out.isOpened()) return false;
    cv::Mat f;
    for (const auto &[black, n] : plan) {
        for (int k = 0; k < n; ++k) {
            if (black)
                out.write(cv::Mat::zeros(cv::Size(400, 300), CV_8UC3));
            else if (in.read(f))
                out.write(f);
        }
    }
    return true;
}

double norm(const mpeg4::FapVector &f) {
    double s = 0;
    for (double v : f) s += v * v;
    return std::sqrt(s);
}

// The daemon renders each frame into whichever of its pooled frames nobody holds any more
// (Daemon::freeFrame), not into the one frame before: the real renderer's pictures must not
// depend on which earlier frame they are drawn into (an open jaw, a smile, a tilt, then rest).
TEST(DaemonClip, TheRenderersPicturesDoNotDependOnTheFrameDrawnInto) {
    Config c;
    c.tracker.landmarks = FTD_DLIB_LANDMARKS;
    c.avatar.model = FTD_TEST_MODEL;
    c.avatar.target = FTD_DATA_DIR "/joconde.jpg";
    auto setup = loadSetup(c, makeRenderer);
    ASSERT_TRUE(setup) << setup.error().message;
    Renderer &r = *setup->renderer;
    cv::Mat single;
    std::vector<cv::Mat> pool(3);
    cv::Mat driven, first;
    // The daemon's avatar JPEG compares only Renderer::touched() with the previous picture: it
    // must give the bytes of comparing everything, and outside touched() every frame must still
    // be the first frame's (the target's).
    drivers::JpegEncoder all(80), part(80);
    for (int k = 0; k < 12; ++k) {
        mpeg4::FapVector f{};
        const double a = k < 9 ? k / 8.0 : 0.0;  // the last three at rest
        f[0] = 900 * a;                          // open_jaw
        f[9] = f[10] = 300 * a;                  // more of the mouth
        f[*mpeg4::productFapIndex(19)] = f[*mpeg4::productFapIndex(20)] = 1500 * a;  // the lids close
        const double roll = k < 9 ? (k % 2 ? 0.05 : -0.05) : 0.0;  // radians
        const synth::HeadPose head{roll, 2 * roll, -roll};       // a turn and a nod as well
        ASSERT_TRUE(r.render(f, head, nullptr, single));
        cv::Mat &into = pool[static_cast<std::size_t>(k) % pool.size()];
        ASSERT_TRUE(r.render(f, head, nullptr, into));
        ASSERT_EQ(into.size(), single.size());
        EXPECT_EQ(cv::norm(into, single, cv::NORM_INF), 0.0) << "frame " << k;
        if (k == 8) driven = single.clone();
        if (k == 0) first = single.clone();
        const cv::Rect touched = r.touched();
        cv::Mat outside(into.size(), CV_8UC1, cv::Scalar(255));
        outside(touched).setTo(0);
        cv::Mat diff;
        cv::absdiff(into, first, diff);
        cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
        EXPECT_EQ(cv::countNonZero(diff & outside), 0) << "frame " << k << ", touched " << touched;
        auto ja = all.encode(into), jp = part.encode(into, touched);
        ASSERT_TRUE(ja && jp);
        EXPECT_EQ(**ja, **jp) << "frame " << k;
        EXPECT_LT(touched.area(), into.size().area() / 2);  // it does leave most of the portrait out
    }
    EXPECT_GT(cv::norm(driven, single, cv::NORM_INF), 0.0) << "the FAPs changed nothing";
}

// A wide picture whose face would be too small at avatar.max_width (the Mona Lisa in the middle
// of a 3000-px canvas: 18 px between the pupils at 640) is scaled down less, from its own pixels,
// so that the face keeps about 50 px: the avatar is wider than max_width, not refused and not
// scaled down and up again.
TEST(DaemonClip, AWidePictureWithASmallFaceIsScaledDownLess) {
    ftd::test::TempDir dir;
    const cv::Mat mona = cv::imread(FTD_DATA_DIR "/joconde.jpg");
    ASSERT_FALSE(mona.empty());
    cv::Mat wide(mona.rows, 3000, CV_8UC3, cv::Scalar(128, 128, 128));
    mona.copyTo(wide(cv::Rect((wide.cols - mona.cols) / 2, 0, mona.cols, mona.rows)));
    const std::string path = dir / "wide.png";
    ASSERT_TRUE(cv::imwrite(path, wide));
    Config c;
    c.tracker.landmarks = FTD_DLIB_LANDMARKS;
    c.avatar.model = FTD_TEST_MODEL;
    c.avatar.target = path;
    c.avatar.response = false;
    auto setup = loadSetup(c, makeRenderer);
    ASSERT_TRUE(setup) << setup.error().message;
    const cv::Size size = setup->renderer->size();
    EXPECT_GT(size.width, 1500) << size;  // about 640 x 50 / 18
    EXPECT_LT(size.width, 2300) << size;
    EXPECT_EQ(size.width % 2, 0);
    // At rest the avatar is the picture at that width, from its own pixels (scaled down to 640
    // and enlarged again it would be a blur of it).
    cv::Mat frame, expected;
    ASSERT_TRUE(setup->renderer->render(mpeg4::FapVector{}, synth::HeadPose{}, nullptr, frame));
    ASSERT_EQ(frame.size(), size);
    const double s = static_cast<double>(size.width) / wide.cols;
    cv::resize(wide, expected, cv::Size(size.width, static_cast<int>(std::lround(wide.rows * s))), 0, 0, cv::INTER_AREA);
    expected = expected(cv::Rect(cv::Point(0, 0), size));
    // Over the painting (the grey canvas around it is the same either way): 0.04 grey levels;
    // scaled down to 640 and enlarged again, 4.5.
    const cv::Rect painting(static_cast<int>((wide.cols - mona.cols) / 2 * s), 0, static_cast<int>(mona.cols * s),
                            size.height);
    cv::Mat diff;
    cv::absdiff(frame(painting), expected(painting), diff);
    EXPECT_LT(cv::mean(diff)[1], 1.0) << "mean difference from the picture scaled to " << size;
    mpeg4::FapVector f{};
    f[0] = 600;  // open_jaw
    ASSERT_TRUE(setup->renderer->render(f, synth::HeadPose{}, nullptr, frame));
    EXPECT_EQ(frame.size(), size);
}

TEST(DaemonClip, WaitingCalibratingDrivingLostDrivingOnCap13) {
    ftd::test::TempDir dir;
    const std::string clip = dir / "cap13_covered.avi";
    ASSERT_TRUE(
        writeCap13(clip, {{true, kLead}, {false, kBefore}, {true, kCovered}, {false, kAfter}}));
    auto rx = UdpFapReceiver::open(0);
    ASSERT_TRUE(rx) << rx.error().message;
    Config c;
    c.source.uri = "replay:" + clip + "?realtime=1";
    c.tracker.landmarks = FTD_DLIB_LANDMARKS;
    c.avatar.model = FTD_TEST_MODEL;
    c.avatar.target = FTD_DATA_DIR "/joconde.jpg";
    c.http.port = 0;
    c.output.udp = "127.0.0.1:" + std::to_string(rx->port());
    c.output.video = dir / "avatar.mp4";
    auto d = Daemon::create(c, makeRenderer);
    ASSERT_TRUE(d) << d.error().message;

    std::vector<FapPacket> packets;
    std::atomic<bool> listening{true};
    std::thread listener([&] {
        while (listening) {
            if (auto p = rx->receive(50)) packets.push_back(*p);
        }
    });
    (*d)->start();
    const int port = (*d)->httpPort();
    std::string page, status;
    const auto end = std::chrono::steady_clock::now() + 60s;
    while (!(*d)->finished() && std::chrono::steady_clock::now() < end) {
        std::this_thread::sleep_for(50ms);
        if (status.empty() && (*d)->metrics().state() == DeviceState::Driving) {
            status = ftd::testing::httpGet(port, "/status.json");
        }
    }
    ASSERT_TRUE((*d)->finished());
    const Metrics &m = (*d)->metrics();
    ASSERT_TRUE((*d)->stop());
    std::this_thread::sleep_for(100ms);
    listening = false;
    listener.join();

    // Frames in, out, dropped.
    const std::uint64_t total = kLead + kBefore + kCovered + kAfter;
    EXPECT_EQ(m.framesCaptured.load(), total);
    EXPECT_EQ(m.framesProcessed.load() + m.framesQueueDropped.load() + m.badFrames.load(), total);
    EXPECT_LT(m.framesQueueDropped.load(), total / 10) << "this machine keeps up with 25 fps";
    EXPECT_EQ(m.framesOutput.load(), packets.size());
    EXPECT_NE(status.find("\"state\":\"driving\""), std::string::npos) << status;

    // The state sequence, each run of equal states once.
    std::vector<std::string> runs;
    for (const FapPacket &p : packets) {
        if (runs.empty() || runs.back() != p.state) runs.push_back(p.state);
    }
    std::string joined;
    for (const auto &s : runs) joined += s + " ";
    SCOPED_TRACE("states: " + joined);
    // A new visitor is driven at once (the tracker's quick neutral); the same one returning is
    // calibrating while the tracker's identity probe tells it is the same man.
    const std::vector<std::string> wanted = {"starting",  "waiting", "driving",
                                             "face_lost", "waiting", "calibrating", "driving"};
    EXPECT_EQ(runs, wanted);

    // The ease: the first face_lost packet still shows (about) the last driven expression, the
    // FAPs then fall without a snap and reach zero after about ease_seconds.
    std::size_t lost = 0;
    while (lost < packets.size() && packets[lost].state != "face_lost") ++lost;
    ASSERT_LT(lost, packets.size());
    ASSERT_GT(lost, 0u);
    const double before = norm(packets[lost - 1].faps);
    ASSERT_GT(before, 20.0) << "the visitor's face should not be at rest when covered";
    double previous = before, biggestStep = 0;
    std::size_t k = lost;
    for (; k < packets.size() && norm(packets[k].faps) > 0.5; ++k) {
        biggestStep = std::max(biggestStep, previous - norm(packets[k].faps));
        EXPECT_LE(norm(packets[k].faps), previous + 1.0);
        previous = norm(packets[k].faps);
    }
    ASSERT_LT(k, packets.size());
    const double easeTime = packets[k].time - packets[lost].time;
    EXPECT_GT(easeTime, 0.35);
    EXPECT_LT(easeTime, 0.8);
    // smoothstep's steepest slope is 1.5x the linear one: 1.5 * 40 ms / 500 ms of the start.
    EXPECT_LT(biggestStep, before * 1.5 * 0.04 / 0.5 * 1.5 + 2.0);

    // The video has every output frame.
    cv::VideoCapture v(dir / "avatar.mp4");
    ASSERT_TRUE(v.isOpened());
    EXPECT_NEAR(v.get(cv::CAP_PROP_FRAME_COUNT), static_cast<double>(m.framesOutput.load()), 1.0);
}

// The visitor's units reach the renderer with their FAPs (the mouth is retargeted by them:
// SynthOptions::mouthByEyeSeparation), and stay while the avatar eases to rest once the face is
// gone: cap13's first 150 frames, then 40 black ones.
struct Given {
    std::mutex mutex;
    int withPicture = 0, unitsOnly = 0, none = 0;
    double firstMns = 0, lastMns = 0;  // of the renders with a picture
    bool sameUnitsWhileLost = true;
};

class UnitsRecorder final : public Renderer {
  public:
    explicit UnitsRecorder(std::shared_ptr<Given> g) : g_(std::move(g)) {}
    Result<void> render(const mpeg4::FapVector &, const synth::HeadPose &,
                        const synth::PerformerFrame *performer, cv::Mat &frame) override {
        std::lock_guard<std::mutex> lock(g_->mutex);
        if (!performer) {
            ++g_->none;
        } else if (!performer->image.empty()) {
            ++g_->withPicture;
            EXPECT_TRUE(performer->fapus.has_value());
            if (performer->fapus) {
                if (g_->firstMns == 0) g_->firstMns = performer->fapus->mns;
                g_->lastMns = performer->fapus->mns;
            }
        } else {
            ++g_->unitsOnly;
            if (!performer->fapus || performer->fapus->mns != g_->lastMns)
                g_->sameUnitsWhileLost = false;
        }
        frame.create(size(), CV_8UC3);
        frame.setTo(cv::Scalar::all(128));
        return {};
    }
    cv::Size size() const override { return {96, 128}; }

  private:
    std::shared_ptr<Given> g_;
};

TEST(DaemonClip, TheVisitorsUnitsReachTheRendererAndStayWhileTheAvatarEases) {
    ftd::test::TempDir dir;
    const std::string clip = dir / "cap13_then_gone.avi";
    ASSERT_TRUE(writeCap13(clip, {{false, 150}, {true, 40}}));
    Config c;
    c.source.uri = "replay:" + clip + "?realtime=1";
    c.tracker.landmarks = FTD_DLIB_LANDMARKS;
    c.http.port = 0;
    auto given = std::make_shared<Given>();
    auto d = Daemon::create(c,
                            [given](const AvatarSettings &,
                                    face::FaceLandmarker &) -> Result<std::unique_ptr<Renderer>> {
                                return std::unique_ptr<Renderer>(new UnitsRecorder(given));
                            });
    ASSERT_TRUE(d) << d.error().message;
    (*d)->start();
    const auto end = std::chrono::steady_clock::now() + 60s;
    while (!(*d)->finished() && std::chrono::steady_clock::now() < end)
        std::this_thread::sleep_for(50ms);
    ASSERT_TRUE((*d)->finished());
    ASSERT_TRUE((*d)->stop());
    std::lock_guard<std::mutex> lock(given->mutex);
    EXPECT_GT(given->withPicture, 50) << "driven frames";
    EXPECT_GT(given->none, 0) << "frames before the visitor was calibrated";
    EXPECT_GT(given->unitsOnly, 10) << "frames after the face went";
    EXPECT_TRUE(given->sameUnitsWhileLost);
    // The visitor's mouth-nose separation, in px / 1024: his face is about 110 px wide here.
    EXPECT_GT(given->lastMns, 5.0 / 1024);
    EXPECT_LT(given->lastMns, 60.0 / 1024);
}

}  // namespace
