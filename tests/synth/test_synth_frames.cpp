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
