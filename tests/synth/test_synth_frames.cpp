// What the synthesizer keeps from frame to frame (label "unit": the synthetic model and portrait):
// the part of the frame it writes (touched(), which the daemon's JPEG compares) and the warped
// face reused when the FAPs and head repeat.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/mpeg4/faps.hpp"
#include "core/synth/synthesizer.hpp"
#include "tests/support/synthetic_portrait.hpp"

using namespace ftd;

namespace {
// Lip corners out and brows up, the jaw a little open.
mpeg4::FapVector smile() {
    mpeg4::FapVector f{};
    f[*mpeg4::productFapIndex(3)] = 100;   // open_jaw
    f[*mpeg4::productFapIndex(53)] = 120;  // stretch_l_cornerlip
    f[*mpeg4::productFapIndex(54)] = 120;  // stretch_r_cornerlip
    f[*mpeg4::productFapIndex(31)] = 80;   // raise_l_i_eyebrow
    f[*mpeg4::productFapIndex(32)] = 80;   // raise_r_i_eyebrow
    return f;
}
}  // namespace

// touched(): the region and the boxes the lids and the mouth drew into; outside it the frame is
// the target image (the daemon's JPEG compares only touched() with the last picture).
TEST(Synthesizer, WritesNothingOutsideWhatItSaysItTouched) {
    const synth::TargetFace t = test::syntheticPortraitTarget();
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t);
    ASSERT_TRUE(s.ok());
    EXPECT_TRUE(s->touched().empty());
    mpeg4::FapVector f = smile();
    f[*mpeg4::productFapIndex(3)] = 800;    // the jaw open: the mouth is drawn
    f[*mpeg4::productFapIndex(5)] = -800;
    f[*mpeg4::productFapIndex(19)] = 1500;  // the left eye shut: its lid is drawn
    cv::Mat frame;
    for (const mpeg4::FapVector &v : {f, mpeg4::FapVector{}, smile()}) {
        ASSERT_TRUE(s->render(v, frame).ok());
        const cv::Rect touched = s->touched();
        EXPECT_EQ(touched & t.region, t.region);
        cv::Mat diff;
        cv::absdiff(frame, t.image, diff);
        cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
        diff(touched).setTo(0);
        EXPECT_EQ(cv::countNonZero(diff), 0) << touched;
    }
}

// The same FAPs and head as the last frame reuse the last warped face (the idle avatar at
// rest): every frame must be what a synthesizer rendering it afresh gives, to the bit.
TEST(Synthesizer, TheSameFapsAgainGiveExactlyTheFreshPicture) {
    const synth::TargetFace t = test::syntheticPortraitTarget();
    mpeg4::FapVector wink = smile();
    wink[*mpeg4::productFapIndex(19)] = 1500;
    const synth::HeadPose still{}, tilt{0.05, 0.08, -0.04};
    const std::vector<std::pair<mpeg4::FapVector, synth::HeadPose>> frames = {
        {smile(), still}, {smile(), still}, {wink, still}, {wink, still}, {wink, tilt},
        {wink, tilt}, {mpeg4::FapVector{}, still}, {mpeg4::FapVector{}, still}, {mpeg4::FapVector{}, still}, {smile(), tilt}};
    for (const synth::Method method : {synth::Method::Ftd, synth::Method::Geometry}) {
        synth::SynthOptions o;
        o.method = method;
        auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t, o);
        ASSERT_TRUE(s.ok());
        std::vector<cv::Mat> pool(3);  // rendered into frames of earlier renders, as the daemon does
        for (std::size_t k = 0; k < frames.size(); ++k) {
            cv::Mat &into = pool[k % pool.size()];
            ASSERT_TRUE(s->render(frames[k].first, into, nullptr, frames[k].second).ok());
            auto fresh = synth::Synthesizer::create(test::syntheticLinearModel(), t, o);
            ASSERT_TRUE(fresh.ok());
            cv::Mat expected;
            ASSERT_TRUE(fresh->render(frames[k].first, expected, nullptr, frames[k].second).ok());
            EXPECT_EQ(cv::norm(into, expected, cv::NORM_INF), 0.0) << synth::toString(method) << " frame " << k;
            EXPECT_EQ(s->lastControl(), fresh->lastControl()) << k;
        }
    }
}

// A portrait cropped tight (target.hpp, EnrolOptions::maxOutside): with its chin or one cheek
// beyond the image's edge by less than half an eye distance it is enrolled, says so, and is
// driven (every frame the image's size, written only inside it, the smile and the opened jaw
// changing the face); further out it is refused, naming the FP. Under ASan (CI) this is also
// the check that nothing reads past the edge.
TEST(Synthesizer, DrivesAFaceCroppedTightAtItsChinOrACheek) {
    const cv::Mat whole = test::syntheticPortrait();
    const mpeg4::FeaturePoints fps = test::syntheticPortraitFps();
    const double es = distance(fps.at(3, 5), fps.at(3, 6));
    const int chinRow = static_cast<int>(fps.at(2, 1).y);
    const int cheekCol = static_cast<int>(std::floor(std::min(fps.at(3, 8).x, fps.at(3, 7).x)));
    struct Crop {
        cv::Rect rect;
        const char *fp;
    };
    const Crop crops[] = {
        {cv::Rect(0, 0, whole.cols, chinRow - static_cast<int>(0.3 * es)), "2.1"},  // the chin 0.3 es off
        {cv::Rect(cheekCol + static_cast<int>(0.2 * es), 0, whole.cols - cheekCol - static_cast<int>(0.2 * es), whole.rows),
         nullptr},  // the outer eye corner 0.2 es off the left edge
    };
    for (const Crop &c : crops) {
        const cv::Mat img = whole(c.rect).clone();
        mpeg4::FeaturePoints moved = fps;
        for (auto &p : moved.points()) p = p - Point{static_cast<double>(c.rect.x), static_cast<double>(c.rect.y)};
        auto t = synth::enrolTarget(img, moved);
        ASSERT_TRUE(t.ok()) << t.error().message;
        EXPECT_NE(t->runsOff.find("runs off the image"), std::string::npos) << t->runsOff;
        if (c.fp) {
            EXPECT_NE(t->runsOff.find(c.fp), std::string::npos) << t->runsOff;
        }
        EXPECT_EQ(t->region & cv::Rect(0, 0, img.cols, img.rows), t->region);
        auto s = synth::Synthesizer::create(test::syntheticLinearModel(), *t);
        ASSERT_TRUE(s.ok()) << s.error().message;
        mpeg4::FapVector f = smile();
        f[*mpeg4::productFapIndex(3)] = 800;  // the jaw open towards (or past) the edge
        f[*mpeg4::productFapIndex(5)] = -800;
        cv::Mat frame;
        ASSERT_TRUE(s->render(f, frame).ok());
        EXPECT_EQ(frame.size(), img.size());
        EXPECT_GT(cv::norm(frame, img, cv::NORM_L1), 0.0);
        ASSERT_TRUE(s->render(mpeg4::FapVector{}, frame).ok());
    }
    // Further off than half an eye distance: refused, naming the FP and the distance.
    const cv::Mat cut = whole(cv::Rect(0, 0, whole.cols, chinRow - static_cast<int>(0.8 * es))).clone();
    auto r = synth::enrolTarget(cut, fps);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
    EXPECT_NE(r.error().message.find("leaves the image"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("2.1"), std::string::npos) << r.error().message;
}
