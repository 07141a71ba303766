// The mouth's interior (core/synth/mouth.hpp) on a synthetic model and portrait (label "unit").
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/mpeg4/faps.hpp"
#include "core/synth/curve.hpp"
#include "core/synth/mouth.hpp"
#include "core/synth/synthesizer.hpp"
#include "core/synth/target.hpp"
#include "tests/support/synthetic_portrait.hpp"

using namespace ftd;
using mpeg4::FapVector;

namespace {

synth::TargetFace portraitTarget() { return test::syntheticPortraitTarget(); }

// The mouth's inner outline through its corners (8.4, 8.3) and inner-lip middles (2.2, 2.3), as
// MouthCavity draws it; `at` gives a feature point's position.
template <typename At>
std::vector<cv::Point> innerOutline(At at) {
    std::vector<cv::Point> o;
    synth::quadraticThrough(at({8, 4}), at({2, 2}), at({8, 3}), 16, 0, o);
    synth::quadraticThrough(at({8, 3}), at({2, 3}), at({8, 4}), 16, 0, o);
    return o;
}

// The jaw and the lower inner lip opened by 800 MNS units.
FapVector openMouth() {
    FapVector open{};
    open[*mpeg4::productFapIndex(3)] = 800;   // open_jaw
    open[*mpeg4::productFapIndex(5)] = -800;  // the lower inner lip down
    return open;
}

// Fills the four-point inner outline (corners, inner-lip middles) of `fps` in `image`.
void paintInterior(cv::Mat &image, const mpeg4::FeaturePoints &fps, const cv::Scalar &colour) {
    std::vector<cv::Point> inner;
    for (auto id : {mpeg4::FeaturePointId{8, 4}, {2, 2}, {8, 3}, {2, 3}})
        inner.emplace_back(cvRound(fps.at(id).x), cvRound(fps.at(id).y));
    cv::fillConvexPoly(image, inner, colour);
}

// A small box at the middle of the last rendered frame's opening (between 2.2 and 2.3).
cv::Rect openingMiddle(const synth::Synthesizer &s) {
    const Point top = s.lastControl()[*mpeg4::productIndex({2, 2})],
                bottom = s.lastControl()[*mpeg4::productIndex({2, 3})];
    return {cvRound(top.x) - 4, cvRound(0.5 * (top.y + bottom.y)) - 2, 9, 5};
}

}  // namespace

// Live driving: an opened mouth shows the performer's own mouth interior (here painted pure
// green between their parted lips), colour-matched to the target, not the drawn cavity.
TEST(MouthCavity, LiveDrivingShowsThePerformersOwnMouth) {
    const synth::TargetFace t = portraitTarget();
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t);
    ASSERT_TRUE(s.ok());
    const FapVector open = openMouth();
    // The performer: the same face with the mouth opened by the same FAPs, its interior green.
    synth::PerformerFrame performer{test::syntheticPortrait(), mpeg4::applyFaps(t.fps, t.fapus, open)};
    paintInterior(performer.image, performer.fps, cv::Scalar(0, 255, 0));
    const cv::Mat live = *s->render(open, &performer);
    const cv::Mat drawn = *s->render(open);
    const cv::Rect middle = openingMiddle(*s);
    const cv::Scalar l = cv::mean(live(middle)), d = cv::mean(drawn(middle));
    EXPECT_GT(l[1], l[0] + 60) << l;  // green dominates
    EXPECT_GT(l[1], l[2] + 60) << l;
    EXPECT_LT(std::abs(d[1] - d[2]), 60) << d;  // the drawn cavity is not green
    // Closed, the performer frame changes nothing.
    EXPECT_EQ(cv::norm(*s->render(FapVector{}, &performer), *s->render(FapVector{}), cv::NORM_INF), 0.0);
}

// The copied interior takes the portrait's light, not the performer's skin: white teeth come out
// in the hue of the portrait's own drawn teeth whether the performer is ruddy (red up, blue down)
// or has the portrait's own skin; only their brightness follows the two skins' luminance. A gain
// per channel (the skins' ratio) made a ruddy performer's teeth blue here, as it made them
// mint-green on s42; with one gain for the three channels the performer's own cast stayed, and
// a child's pink mouth showed lilac on the Mona Lisa's yellow.
TEST(MouthCavity, TheCopiedInteriorTakesThePortraitsLight) {
    const synth::TargetFace t = portraitTarget();
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t);
    ASSERT_TRUE(s.ok());
    const FapVector open = openMouth();
    const auto hueOfTeeth = [&](const cv::Scalar &performerCast) {
        synth::PerformerFrame performer{test::syntheticPortrait(),
                                        mpeg4::applyFaps(t.fps, t.fapus, open)};
        cv::Mat cast;
        performer.image.convertTo(cast, CV_32FC3);
        cv::multiply(cast, performerCast, cast);
        cast.convertTo(performer.image, CV_8UC3);
        paintInterior(performer.image, performer.fps, cv::Scalar(200, 200, 200));  // white teeth
        const cv::Scalar l = cv::mean((*s->render(open, &performer))(openingMiddle(*s)));
        EXPECT_GT(l[1], 120) << l;  // bright: the performer's teeth, not the drawn dark cavity
        return cv::Vec2d(l[0] / l[1], l[2] / l[1]);  // blue and red over green
    };
    const cv::Vec2d own = hueOfTeeth(cv::Scalar(1, 1, 1)),
                    ruddy = hueOfTeeth(cv::Scalar(0.7, 1.0, 1.3));
    const cv::Vec3f drawn = synth::MouthCavity::create(t).teethColour();
    const cv::Vec2d portrait(drawn[0] / drawn[1], drawn[2] / drawn[1]);
    ASSERT_LT(portrait[0], 0.95);  // the synthetic portrait is warm: its teeth are not grey
    ASSERT_GT(portrait[1], 1.05);
    for (const cv::Vec2d &h : {own, ruddy}) {
        EXPECT_NEAR(h[0], portrait[0], 0.04)
            << "blue/green " << h[0] << " vs the drawn teeth's " << portrait[0];
        EXPECT_NEAR(h[1], portrait[1], 0.04)
            << "red/green " << h[1] << " vs the drawn teeth's " << portrait[1];
    }
    EXPECT_NEAR(own[0], ruddy[0], 0.02);  // the performer's skin does not tint them
    EXPECT_NEAR(own[1], ruddy[1], 0.02);
}

// A smile lifts the performer's mouth corners to the height of their upper inner lip, so the
// four points (corners, inner-lip mid-points) no longer make a quadrilateral, and the target's
// corners above its upper lip's middle (a concave outline; d0 x s1 on the real clips). The whole
// of the target's cavity still shows the performer's interior (green here), not a smear of the
// lips around it (the four points' perspective map gave none of it green here).
TEST(MouthCavity, ASmilingPerformersMouthFillsTheWholeCavity) {
    const synth::TargetFace t = portraitTarget();
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t);
    ASSERT_TRUE(s.ok());
    FapVector open{};
    open[*mpeg4::productFapIndex(3)] = 500;   // open_jaw
    open[*mpeg4::productFapIndex(4)] = -300;  // the upper inner lip up
    open[*mpeg4::productFapIndex(5)] = -500;  // the lower inner lip down
    FapVector smile = open;
    const mpeg4::FeaturePoints rest = t.fps;
    // The corners up to the upper inner lip's height: the degenerate case.
    const double lift = rest.at(8, 3).y - mpeg4::applyFaps(t.fps, t.fapus, open).at(2, 2).y;
    ASSERT_GT(lift, 2.0);
    smile[*mpeg4::productFapIndex(59)] = smile[*mpeg4::productFapIndex(60)] = lift / t.fapus.mns;
    synth::PerformerFrame performer{test::syntheticPortrait(), mpeg4::applyFaps(t.fps, t.fapus, smile)};
    // On whole pixels, as dlib's landmarks are: the three points exactly in line.
    for (Point &q : performer.fps.points()) q = {std::round(q.x), std::round(q.y)};
    performer.fps.at(8, 3).y = performer.fps.at(8, 4).y = performer.fps.at(2, 2).y;
    const mpeg4::FeaturePoints &pf = performer.fps;
    const std::vector<cv::Point> inner = innerOutline([&](mpeg4::FeaturePointId id) { return pf.at(id); });
    cv::fillPoly(performer.image, std::vector<std::vector<cv::Point>>{inner}, cv::Scalar(0, 255, 0));
    // Their lips' edges magenta: a map that collapses onto the corners' line samples only these.
    cv::polylines(performer.image, std::vector<std::vector<cv::Point>>{inner}, true, cv::Scalar(255, 0, 255), 1);
    FapVector wide = smile;  // the target's corners higher still
    wide[*mpeg4::productFapIndex(59)] = wide[*mpeg4::productFapIndex(60)] = 1.5 * smile[*mpeg4::productFapIndex(59)];
    const cv::Mat live = *s->render(wide, &performer);
    const auto &c = s->lastControl();
    const auto at = [&](mpeg4::FeaturePointId id) { return c[*mpeg4::productIndex(id)]; };
    const std::vector<cv::Point> cavity = innerOutline(at);
    cv::Mat mask(live.size(), CV_8UC1, cv::Scalar(0));
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{cavity}, cv::Scalar(255));
    cv::erode(mask, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
    ASSERT_GT(cv::countNonZero(mask), 50);
    ASSERT_LT(at({8, 3}).y, at({2, 2}).y - 1) << "the target's outline is not concave";
    int green = 0, all = 0;
    for (int y = 0; y < live.rows; ++y) {
        for (int x = 0; x < live.cols; ++x) {
            if (!mask.at<uchar>(y, x)) continue;
            const cv::Vec3b v = live.at<cv::Vec3b>(y, x);
            ++all;
            green += v[1] > v[0] + 60 && v[1] > v[2] + 60;
        }
    }
    EXPECT_GT(green, 0.9 * all) << green << " of " << all << " cavity pixels are the performer's interior";
}

// Copied at the portrait's size and matched to its skin, the performer's interior lost the
// shadow their lips cast just inside them, and the cavity read as more lip (dlib placed the inner
// lips inside it: on d18 x Mona Lisa it read a quarter of the opening the warp made). The copy
// is darker along its outline than well inside, and untouched in its middle.
TEST(MouthCavity, TheCopiedInteriorLiesInTheLipsShadowAlongItsOutline) {
    const synth::TargetFace t = portraitTarget();
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t);
    ASSERT_TRUE(s.ok());
    FapVector open{};
    open[*mpeg4::productFapIndex(3)] = 900;    // open_jaw
    open[*mpeg4::productFapIndex(4)] = -300;   // the upper inner lip up
    open[*mpeg4::productFapIndex(5)] = -1100;  // the lower inner lip down
    synth::PerformerFrame performer{test::syntheticPortrait(), mpeg4::applyFaps(t.fps, t.fapus, open)};
    const mpeg4::FeaturePoints &pf = performer.fps;
    const std::vector<cv::Point> inner = innerOutline([&](mpeg4::FeaturePointId id) { return pf.at(id); });
    cv::fillPoly(performer.image, std::vector<std::vector<cv::Point>>{inner}, cv::Scalar(0, 200, 0));
    const cv::Mat live = *s->render(open, &performer);
    const auto &c = s->lastControl();
    const auto at = [&](mpeg4::FeaturePointId id) { return c[*mpeg4::productIndex(id)]; };
    const std::vector<cv::Point> cavity = innerOutline(at);
    cv::Mat mask(live.size(), CV_8UC1, cv::Scalar(0)), rim, core;
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{cavity}, cv::Scalar(255));
    const auto disc = [](int d) { return cv::getStructuringElement(cv::MORPH_ELLIPSE, {d, d}); };
    // The band 1-2 px inside the outline (where the soft edge is already opaque), and the middle.
    cv::Mat in1, in2;
    cv::erode(mask, in1, disc(3));
    cv::erode(mask, in2, disc(5));
    cv::subtract(in1, in2, rim);
    cv::erode(mask, core, disc(15));
    ASSERT_GT(cv::countNonZero(rim), 40);
    ASSERT_GT(cv::countNonZero(core), 20);
    const double rimGreen = cv::mean(live, rim)[1], coreGreen = cv::mean(live, core)[1];
    EXPECT_GT(coreGreen, 180.0) << "the middle shows the performer's interior as it is";
    EXPECT_LT(rimGreen, 0.85 * coreGreen) << "rim " << rimGreen << " against the middle's " << coreGreen;
}
