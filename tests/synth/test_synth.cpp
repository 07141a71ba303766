// Expression synthesis on a synthetic model and portrait (label "unit": no data, runs under ASan).
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/ftd/face_geometry.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/synth/curve.hpp"
#include "core/synth/synthesizer.hpp"
#include "core/synth/target.hpp"
#include "core/synth/target_warp.hpp"
#include "tests/support/synthetic_portrait.hpp"

using namespace ftd;
using mpeg4::FapVector;

namespace {

synth::TargetFace portraitTarget() { return test::syntheticPortraitTarget(); }

// Each lip corner and the lips' sides on its side (upper, lower).
struct LipSide {
    mpeg4::FeaturePointId corner, upper, lower;
};
const LipSide kLipSides[2] = {{{8, 3}, {8, 5}, {8, 7}}, {{8, 4}, {8, 6}, {8, 8}}};

FapVector oneFap(int id, double value) {
    FapVector f{};
    f[*mpeg4::productFapIndex(id)] = value;
    return f;
}

// A moderate expression: jaw a little open, lip corners out, brows up.
FapVector expression() {
    FapVector f{};
    f[*mpeg4::productFapIndex(3)] = 120;   // open_jaw
    f[*mpeg4::productFapIndex(53)] = 90;   // stretch_l_cornerlip
    f[*mpeg4::productFapIndex(54)] = 90;   // stretch_r_cornerlip
    f[*mpeg4::productFapIndex(33)] = 100;  // raise_l_m_eyebrow
    f[*mpeg4::productFapIndex(34)] = 100;  // raise_r_m_eyebrow
    return f;
}

double psnr(const cv::Mat &a, const cv::Mat &b) {
    const double mse = cv::norm(a, b, cv::NORM_L2SQR) / static_cast<double>(a.total() * a.channels());
    return mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : 99;
}

}  // namespace

TEST(Enrolment, GivenFpsMakeATargetWithItsRegionInside) {
    const synth::TargetFace t = portraitTarget();
    EXPECT_NEAR(t.eyeDistance, 100, 1e-9);
    EXPECT_NEAR(t.fapus.es * 1024, 100, 1e-9);
    EXPECT_EQ(t.control.size(), texture::kControlCount);
    EXPECT_EQ(t.region & cv::Rect(0, 0, t.image.cols, t.image.rows), t.region);
    // The region holds the face hull with room to move: the chin plus most of an eye distance.
    EXPECT_GE(t.region.br().y, std::min(t.image.rows, static_cast<int>(t.fps.at(2, 1).y + 80)));
}

TEST(Enrolment, RejectsATooSmallFaceAFaceOffTheImageAndDegenerateFps) {
    const cv::Mat img = test::syntheticPortrait();
    mpeg4::FeaturePoints small = test::syntheticPortraitFps();
    const Point c = small.at(9, 15);
    for (auto &p : small.points()) p = c + 0.3 * (p - c);  // 30 px between the pupils
    auto r = synth::enrolTarget(img, small);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
    EXPECT_NE(r.error().message.find("too small"), std::string::npos) << r.error().message;
    synth::EnrolOptions lenient;
    lenient.minEyeDistance = 20;
    EXPECT_TRUE(synth::enrolTarget(img, small, lenient).ok());

    // More than half an eye distance off the edge (nearer is driven: test_synth_frames.cpp).
    mpeg4::FeaturePoints off = test::syntheticPortraitFps({-220, 20});
    r = synth::enrolTarget(img, off);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("leaves the image"), std::string::npos) << r.error().message;

    mpeg4::FeaturePoints flat = test::syntheticPortraitFps();
    for (auto &p : flat.points()) p.y = 250;  // eyelids on one line: IRISD = 0
    r = synth::enrolTarget(img, flat, lenient);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::Degenerate);

    EXPECT_EQ(synth::enrolTarget(cv::Mat(), test::syntheticPortraitFps()).error().code, ErrorCode::InvalidArgument);
}

// FAP k moves exactly its FP by FAP x FAPU along its axis, and nothing else moves but the
// points the FAPs carry along (target_warp.hpp): the pupil of a closing eye keeps its fraction
// of the way between the lids, and the jaw-side cheek points take half of the chin's move (the
// chin's coming down with a wide-open lower lip, and the lip's rounding, are beyond these FAPs'
// size: the next tests).
TEST(TargetWarp, OneFapMovesExactlyItsFpByFapTimesFapu) {
    const synth::TargetFace t = portraitTarget();
    const synth::TargetWarp warp(t, test::syntheticLinearModel()->triangles, 10);
    const std::size_t chin = *mpeg4::productIndex({2, 1});
    const std::size_t jawSides[2] = {mpeg4::kFpCount + texture::kForeheadCount + 2,
                                     mpeg4::kFpCount + texture::kForeheadCount + 5};
    struct Eye { mpeg4::FeaturePointId upper, lower, pupil; };
    const Eye eyes[2] = {{{3, 1}, {3, 3}, {3, 5}}, {{3, 2}, {3, 4}, {3, 6}}};
    for (const double v : {60.0, -60.0}) {
        for (const auto &g : mpeg4::kProductFapGeometry) {
            const std::vector<Point> moved = warp.movedControl(oneFap(g.fapId, v));
            std::vector<Point> expected = t.control;
            const Point step = (v * t.fapus.of(g.unit)) * g.axis;
            expected[g.fpIndex] += step;
            if (g.fpIndex == chin) {
                for (std::size_t j : jawSides) expected[j] += 0.5 * step;
            }
            // A corner's sideways FAP takes the lips' sides on its side along, each in proportion
            // to how far out it sits from the lips' middle.
            const double mid = 0.5 * (t.fps.at(8, 1).x + t.fps.at(8, 2).x);
            for (const auto &[corner, a, b] : kLipSides) {
                if (g.fpIndex != *mpeg4::productIndex(corner) || step.x == 0) continue;
                for (const mpeg4::FeaturePointId id : {a, b}) {
                    const double share = (t.fps.at(id).x - mid) / (t.fps.at(corner).x - mid);
                    ASSERT_GT(share, 0.2);
                    ASSERT_LT(share, 0.9);
                    expected[*mpeg4::productIndex(id)].x += share * step.x;
                }
            }
            for (const Eye &e : eyes) {
                const std::size_t u = *mpeg4::productIndex(e.upper), l = *mpeg4::productIndex(e.lower),
                                  c = *mpeg4::productIndex(e.pupil);
                const double u0 = t.control[u].y, l0 = t.control[l].y, c0 = t.control[c].y;
                const double u1 = expected[u].y, l1 = expected[l].y;
                if (l1 - u1 < l0 - u0) expected[c].y = u1 + (c0 - u0) / (l0 - u0) * (l1 - u1);  // closing
            }
            for (std::size_t i = 0; i < moved.size(); ++i) {
                EXPECT_NEAR(moved[i].x, expected[i].x, 1e-9) << "FAP " << g.fapId << " = " << v << ", point " << i;
                EXPECT_NEAR(moved[i].y, expected[i].y, 1e-9) << "FAP " << g.fapId << " = " << v << ", point " << i;
            }
        }
    }
}

// A pucker draws the corners in: as far as asked up to 0.325 of their distance from the lips'
// middle, then eased towards 0.65 of it at most (tanh), so the mouth keeps a third of its width
// however far the FAPs (and the response gain) ask. The sides come in with them, so along each
// lip the points stay in their order from corner to middle (the lip does not fold over itself at
// the corner), and the middle stays.
TEST(TargetWarp, APuckerDrawsTheLipsSidesInWithTheCorners) {
    const synth::TargetFace t = portraitTarget();
    const synth::TargetWarp warp(t, test::syntheticLinearModel()->triangles, 10);
    auto x = [&](const std::vector<Point> &c, mpeg4::FeaturePointId id) {
        return c[*mpeg4::productIndex(id)].x;
    };
    const double mid = 0.5 * (t.fps.at(8, 1).x + t.fps.at(8, 2).x);
    const double half = t.fps.at(8, 3).x - mid;  // the left corner's, signed
    auto pucker = [&](double share) {            // each corner asked `share` of the way in
        FapVector f{};
        f[*mpeg4::productFapIndex(53)] =
            -share * std::abs(half) / t.fapus.mw;  // stretch_l_cornerlip_o
        f[*mpeg4::productFapIndex(54)] = -share * std::abs(t.fps.at(8, 4).x - mid) / t.fapus.mw;
        return warp.movedControl(f);
    };
    auto movedIn = [&](const std::vector<Point> &m) {
        return (x(t.control, {8, 3}) - x(m, {8, 3})) / half;
    };
    EXPECT_NEAR(movedIn(pucker(0.3)), 0.3, 1e-9);  // under the knee: as asked
    const std::vector<Point> m = pucker(0.7);
    EXPECT_NEAR(movedIn(m), 0.325 + 0.325 * std::tanh((0.7 - 0.325) / 0.325), 1e-9);
    double last = movedIn(m);
    for (const double share : {1.0, 1.5, 3.0}) {
        const double in = movedIn(pucker(share));
        EXPECT_GT(in, last) << share;
        EXPECT_LT(in, 0.65) << share;
        last = in;
    }
    ASSERT_GT(std::abs(x(m, {8, 3}) - x(t.control, {8, 3})),
              std::abs(x(t.control, {8, 3}) - x(t.control, {8, 5})))
        << "the corner must pass where the side was for this test";
    for (const auto &[corner, a, b] : kLipSides) {
        const double s0 = x(t.control, corner) - x(t.control, {8, 1});
        for (const mpeg4::FeaturePointId id : {a, b}) {
            // Still between its corner and the middle, the same way round as at rest.
            EXPECT_GT((x(m, corner) - x(m, id)) * s0, 0) << "side " << id.toString();
            EXPECT_GT((x(m, id) - x(m, {8, 1})) * s0, 0) << "side " << id.toString();
        }
    }
    EXPECT_DOUBLE_EQ(x(m, {8, 1}), x(t.control, {8, 1}));
    EXPECT_DOUBLE_EQ(x(m, {8, 2}), x(t.control, {8, 2}));
}

// A closing lid never folds over the pupil: shut (the upper lid on the lower one) the pupil lies
// between them, and opened wide it stays where it was.
TEST(TargetWarp, ThePupilStaysBetweenTheLids) {
    const synth::TargetFace t = portraitTarget();
    const synth::TargetWarp warp(t, test::syntheticLinearModel()->triangles, 10);
    const std::size_t u = *mpeg4::productIndex({3, 1}), l = *mpeg4::productIndex({3, 3}), c = *mpeg4::productIndex({3, 5});
    mpeg4::FapVector shut{};
    shut[*mpeg4::productFapIndex(19)] = 1024;  // the upper lid down by the whole IRISD
    std::vector<Point> m = warp.movedControl(shut);
    EXPECT_NEAR(m[u].y, t.control[l].y, 1e-6);
    EXPECT_GE(m[c].y, m[u].y - 1e-9);
    EXPECT_LE(m[c].y, m[l].y + 1e-9);
    mpeg4::FapVector wide{};
    wide[*mpeg4::productFapIndex(19)] = -500;
    m = warp.movedControl(wide);
    EXPECT_LT(m[u].y, t.control[u].y);
    EXPECT_DOUBLE_EQ(m[c].y, t.control[c].y);
}

TEST(TargetWarp, FixedAndMovingPartsGiveTheFullWarpsMaps) {
    const synth::TargetFace t = portraitTarget();
    const auto model = test::syntheticLinearModel();
    synth::TargetWarp warp(t, model->triangles, 10);
    const std::vector<Point> moved = warp.movedControl(expression());
    warp.setDestination(moved);
    std::vector<Point> source;  // any source: the model's shape
    for (const Point &p : model->neutralControl) source.push_back(1.7 * p);
    cv::Mat mx, my, cx, cy;
    warp.maps(source, mx, my);
    const synth::CachedMaps cached = warp.cache(source);
    warp.maps(cached, cx, cy);
    // The warp's own mesh (the model's, split at the lid and jaw points) at its destination.
    const std::vector<Point> &dst = warp.destinationPoints();
    const geometry::PiecewiseAffineWarp full(dst, warp.triangles(), t.region.size());
    cv::Mat fx, fy;
    full.maps(cached.source, fx, fy);
    // Without folds (checked), the composed maps are the full warp's maps.
    ASSERT_TRUE(geometry::flippedTriangles(warp.triangles(), warp.restPoints(), dst).empty());
    double worst = 0;
    for (int y = 0; y < fx.rows; ++y) {
        for (int x = 0; x < fx.cols; ++x) {
            if (!full.coverage().at<uchar>(y, x)) continue;
            worst = std::max({worst, double(std::abs(mx.at<float>(y, x) - fx.at<float>(y, x))),
                              double(std::abs(my.at<float>(y, x) - fy.at<float>(y, x))),
                              double(std::abs(cx.at<float>(y, x) - fx.at<float>(y, x))),
                              double(std::abs(cy.at<float>(y, x) - fy.at<float>(y, x)))});
        }
    }
    EXPECT_LT(worst, 1e-3);  // float maps of the same affine pieces
    EXPECT_FALSE(warp.movingTriangles().empty());
    EXPECT_LT(warp.movingTriangles().size(), warp.triangles().size());
}

TEST(TargetWarp, CompositeTakesBaseAtZeroAlphaWarpedAtFullAndMixesBetween) {
    cv::Mat warped(1, 3, CV_8UC4), base(1, 3, CV_8UC3, cv::Scalar(10, 20, 30)), out(1, 3, CV_8UC3);
    warped.at<cv::Vec4b>(0, 0) = {200, 200, 200, 0};
    warped.at<cv::Vec4b>(0, 1) = {200, 200, 200, 255};
    warped.at<cv::Vec4b>(0, 2) = {210, 220, 230, 128};
    synth::compositeRegion(warped, base, out);
    EXPECT_EQ(out.at<cv::Vec3b>(0, 0), cv::Vec3b(10, 20, 30));
    EXPECT_EQ(out.at<cv::Vec3b>(0, 1), cv::Vec3b(200, 200, 200));
    EXPECT_EQ(out.at<cv::Vec3b>(0, 2), cv::Vec3b(110, 120, 130));  // (10*127 + 210*128)/255 = 110.4
}

TEST(Synthesizer, ZeroFapsGiveBackTheTarget) {
    const synth::TargetFace t = portraitTarget();
    for (synth::Method m : {synth::Method::Ftd, synth::Method::Geometry}) {
        synth::SynthOptions o;
        o.method = m;
        auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t, o);
        ASSERT_TRUE(s.ok()) << s.error().message;
        auto f = s->render(FapVector{});
        ASSERT_TRUE(f.ok());
        // Outside the region: the same bytes. Inside: the target resampled twice (Btemp at 2x
        // the target's scale); measured 57.2 dB on this smooth texture (the Mona Lisa's
        // craquelure: 41.0 dB, see the data tests).
        cv::Mat outside = cv::Mat::ones(t.image.size(), CV_8UC1);
        outside(t.region).setTo(0);
        cv::Mat diff;
        cv::absdiff(*f, t.image, diff);
        cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
        EXPECT_EQ(cv::countNonZero(diff & outside), 0);
        EXPECT_GT(psnr((*f)(t.region), t.image(t.region)), 50.0) << synth::toString(m);
        // The ratio at zero FAPs is exactly 1: FTD equals geometry-only.
        if (m == synth::Method::Ftd) {
            double lo = 0, hi = 0;
            cv::minMaxLoc(s->lastRatio().reshape(1), &lo, &hi);
            EXPECT_EQ(lo, 1.0);
            EXPECT_EQ(hi, 1.0);
        }
    }
}

TEST(Synthesizer, OneFapMovesItsFeatureOnTheImage) {
    // raise_l_m_eyebrow (FAP 33, ENS = 60/1024 px) of 204.8 lifts the left brow's middle (4.3,
    // at (260, 190)) by exactly 12 px, onto a pixel centre.
    cv::Mat img = test::syntheticPortrait();
    const mpeg4::FeaturePoints fps = test::syntheticPortraitFps();
    const Point brow = fps.at(4, 3);
    ASSERT_EQ(brow, (Point{260, 190}));
    cv::circle(img, cv::Point(260, 190), 3, cv::Scalar(255, 255, 255), -1, cv::LINE_AA);
    auto t = synth::enrolTarget(img, fps);
    ASSERT_TRUE(t.ok());
    synth::SynthOptions o;
    o.method = synth::Method::Geometry;
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), *t, o);
    ASSERT_TRUE(s.ok());
    auto centroid = [&](const cv::Mat &frame) {
        cv::Mat grey, bright;
        cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
        const cv::Rect box(248, 166, 25, 37);
        cv::threshold(grey(box), bright, 200, 255, cv::THRESH_TOZERO);
        const cv::Moments mo = cv::moments(bright);
        return Point{box.x + mo.m10 / mo.m00, box.y + mo.m01 / mo.m00};
    };
    const Point before = centroid(*s->render(FapVector{}));
    const FapVector lift = oneFap(33, 204.8);
    const Point after = centroid(*s->render(lift));
    // The FP itself: the warp maps its new position exactly onto the neutral one in the target.
    EXPECT_NEAR(s->lastControl()[*mpeg4::productIndex({4, 3})].x, 260, 1e-9);
    EXPECT_NEAR(s->lastControl()[*mpeg4::productIndex({4, 3})].y, 178, 1e-9);
    cv::Mat mx, my;
    s->warp().maps(t->control, mx, my);
    const cv::Point q(260 - t->region.x, 178 - t->region.y);
    EXPECT_NEAR(mx.at<float>(q), 260, 1e-3);
    EXPECT_NEAR(my.at<float>(q), 190, 1e-3);
    // The dot around it follows: its pixels off the vertex move less (the neighbouring brow
    // points stay), measured 10.2 of the 12 px.
    EXPECT_NEAR(after.x - before.x, 0.0, 0.3);
    EXPECT_LT(after.y - before.y, -0.75 * 12);
    EXPECT_GT(after.y - before.y, -12.0 - 0.3);
}

TEST(MouthByEyeSeparation, APerformersUnitsMoveTheJawByTheFacesSizesAndTheModelSeesTheFaps) {
    // A performer whose mouth sits twice as far under the nose, for their eye separation, as the
    // portrait's: their jaw FAP of 100 drops the portrait's chin 200 of its MNS units (the
    // factor's bound), and the texture model is asked with the 100 (the same ratio).
    const synth::TargetFace t = test::syntheticPortraitTarget();
    const auto model = test::syntheticLinearModel();
    synth::SynthOptions on;
    on.transfer = synth::TransferOptions::raw(*model);
    synth::SynthOptions off = on;
    off.mouthByEyeSeparation = false;
    auto a = synth::Synthesizer::create(model, t, on);
    auto b = synth::Synthesizer::create(model, t, off);
    ASSERT_TRUE(a.ok() && b.ok());
    mpeg4::Fapus performer = t.fapus;
    performer.mns *= 2.5;
    const synth::PerformerFrame units{cv::Mat(), {}, performer};  // the units alone: a drawn mouth
    FapVector f{};
    f[*mpeg4::productFapIndex(3)] = 100;
    f[*mpeg4::productFapIndex(31)] = 50;  // a brow (ENS) is not rescaled
    const std::size_t chin = *mpeg4::productIndex({2, 1}), brow = *mpeg4::productIndex({4, 1});
    const double mns = t.fapus.mns, ens = t.fapus.ens;
    ASSERT_TRUE(a->render(f, &units).ok());
    EXPECT_NEAR(a->lastControl()[chin].y - t.fps.at(2, 1).y, 200 * mns, 1e-9);
    EXPECT_NEAR(t.fps.at(4, 1).y - a->lastControl()[brow].y, 50 * ens, 1e-9);
    const cv::Mat scaled = a->lastRatio().clone();
    // Without a performer's units (a .fap file), or with the option off: MPEG-4's units.
    ASSERT_TRUE(a->render(f).ok());
    EXPECT_NEAR(a->lastControl()[chin].y - t.fps.at(2, 1).y, 100 * mns, 1e-9);
    ASSERT_TRUE(b->render(f, &units).ok());
    EXPECT_NEAR(b->lastControl()[chin].y - t.fps.at(2, 1).y, 100 * mns, 1e-9);
    cv::Mat diff;
    cv::absdiff(scaled, b->lastRatio(), diff);
    EXPECT_EQ(cv::countNonZero(diff.reshape(1) > 0), 0);
    // The same FAPs in other units are not "the same frame again": the mesh moves.
    performer.mns = t.fapus.mns * 1.5;
    const synth::PerformerFrame other{cv::Mat(), {}, performer};
    ASSERT_TRUE(a->render(f, &units).ok());
    ASSERT_TRUE(a->render(f, &other).ok());
    EXPECT_NEAR(a->lastControl()[chin].y - t.fps.at(2, 1).y, 150 * mns, 1e-9);
}

TEST(LidsByEyeSeparation, APerformersUnitsMoveANarrowerEyedPortraitsLidsByTheFacesSizes) {
    // A performer whose eyes open 1.4 times as wide, for their eye separation, as the
    // portrait's: their lid FAP of 200 lowers the portrait's lid 280 of its IRISD units, a blink
    // shuts it and goes no further, and without their units (a .fap file), or with the option
    // off, the lid moves in IRISD.
    const synth::TargetFace t = test::syntheticPortraitTarget();
    const auto model = test::syntheticLinearModel();
    synth::SynthOptions on;
    synth::SynthOptions off = on;
    off.lidsByEyeSeparation = false;
    auto a = synth::Synthesizer::create(model, t, on);
    auto b = synth::Synthesizer::create(model, t, off);
    ASSERT_TRUE(a.ok() && b.ok());
    mpeg4::Fapus performer = t.fapus;
    performer.irisd *= 1.4;
    const synth::PerformerFrame units{cv::Mat(), {}, performer};
    const std::size_t lid = *mpeg4::productIndex({3, 1}), lower = *mpeg4::productIndex({3, 3});
    const double irisd = t.fapus.irisd;
    const FapVector f = oneFap(19, 200);
    ASSERT_TRUE(a->render(f, &units).ok());
    EXPECT_NEAR(a->lastControl()[lid].y - t.fps.at(3, 1).y, 280 * irisd, 1e-9);
    ASSERT_TRUE(a->render(f).ok());
    EXPECT_NEAR(a->lastControl()[lid].y - t.fps.at(3, 1).y, 200 * irisd, 1e-9);
    ASSERT_TRUE(b->render(f, &units).ok());
    EXPECT_NEAR(b->lastControl()[lid].y - t.fps.at(3, 1).y, 200 * irisd, 1e-9);
    ASSERT_TRUE(a->render(oneFap(19, 1024), &units).ok());
    EXPECT_NEAR(a->lastControl()[lid].y, a->lastControl()[lower].y, 1e-9);
}

TEST(BrowsByEyeSeparation, APerformersUnitsRaiseTheBrowsByTheFacesSizesAndTheModelSeesTheFaps) {
    // A performer whose eyes sit 1.5 times as far above the nose, for their eye separation, as
    // the portrait's: their brow FAP of 100 raises the portrait's brow 150 of its ENS units; the
    // texture model is asked with the 100; without their units, or with the option off, ENS.
    const synth::TargetFace t = test::syntheticPortraitTarget();
    const auto model = test::syntheticLinearModel();
    synth::SynthOptions on;
    on.transfer = synth::TransferOptions::raw(*model);
    synth::SynthOptions off = on;
    off.browsByEyeSeparation = false;
    auto a = synth::Synthesizer::create(model, t, on);
    auto b = synth::Synthesizer::create(model, t, off);
    ASSERT_TRUE(a.ok() && b.ok());
    mpeg4::Fapus performer = t.fapus;
    performer.ens *= 1.5;
    const synth::PerformerFrame units{cv::Mat(), {}, performer};
    FapVector f{};
    f[*mpeg4::productFapIndex(31)] = 100;
    f[*mpeg4::productFapIndex(3)] = 60;  // the jaw (MNS) is not rescaled by the brows' units
    const std::size_t brow = *mpeg4::productIndex({4, 1}), chin = *mpeg4::productIndex({2, 1});
    const double ens = t.fapus.ens, mns = t.fapus.mns;
    ASSERT_TRUE(a->render(f, &units).ok());
    EXPECT_NEAR(t.fps.at(4, 1).y - a->lastControl()[brow].y, 150 * ens, 1e-9);
    EXPECT_NEAR(a->lastControl()[chin].y - t.fps.at(2, 1).y, 60 * mns, 1e-9);
    const cv::Mat scaled = a->lastRatio().clone();
    ASSERT_TRUE(a->render(f).ok());
    EXPECT_NEAR(t.fps.at(4, 1).y - a->lastControl()[brow].y, 100 * ens, 1e-9);
    ASSERT_TRUE(b->render(f, &units).ok());
    EXPECT_NEAR(t.fps.at(4, 1).y - b->lastControl()[brow].y, 100 * ens, 1e-9);
    cv::Mat diff;
    cv::absdiff(scaled, b->lastRatio(), diff);
    EXPECT_EQ(cv::countNonZero(diff.reshape(1) > 0), 0);
}

TEST(Synthesizer, PixelsBeyondTheFeatherAreUntouched) {
    const synth::TargetFace t = portraitTarget();
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t);
    ASSERT_TRUE(s.ok());
    cv::Mat frame;
    ASSERT_TRUE(s->render(expression(), frame).ok());
    // The moved face hull, with the corners below the jaw points that bound the rounded jaw,
    // grown by the feather's reach (alpha is 0 beyond it).
    const std::size_t hullCount = mpeg4::kFpCount + texture::kForeheadCount + texture::kCheekCount;
    const std::vector<Point> &c = s->lastControl();
    std::vector<cv::Point> pts, hull;
    for (std::size_t i = 0; i < hullCount; ++i) pts.emplace_back(cvRound(c[i].x), cvRound(c[i].y));
    for (std::size_t j : {hullCount - 4, hullCount - 1}) {  // the jaw-side cheek points
        pts.emplace_back(cvRound(c[j].x), cvRound(c[*mpeg4::productIndex({2, 1})].y));
    }
    cv::convexHull(pts, hull);
    cv::Mat reach(t.image.size(), CV_8UC1, cv::Scalar(0));
    cv::fillConvexPoly(reach, hull, cv::Scalar(255));
    const int r = static_cast<int>(std::ceil(4 * s->options().featherSigma * t.eyeDistance)) + 2;
    cv::dilate(reach, reach, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
    cv::Mat diff;
    cv::absdiff(frame, t.image, diff);
    cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
    EXPECT_EQ(cv::countNonZero(diff & ~reach), 0);
    EXPECT_GT(cv::countNonZero(diff & reach), 1000);  // and the face did change
    // A second frame into the same buffer rewrites the region only.
    ASSERT_TRUE(s->render(FapVector{}, frame).ok());
    cv::absdiff(frame, t.image, diff);
    cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
    EXPECT_EQ(cv::countNonZero(diff & ~reach), 0);
}

TEST(Synthesizer, AnOpenedMouthGetsTeethAndADarkCavityAndAClosedOneNone) {
    const synth::TargetFace t = portraitTarget();
    synth::SynthOptions with, without;
    without.mouthCavity = false;
    with.method = without.method = synth::Method::Geometry;
    auto a = synth::Synthesizer::create(test::syntheticLinearModel(), t, with);
    auto b = synth::Synthesizer::create(test::syntheticLinearModel(), t, without);
    ASSERT_TRUE(a.ok() && b.ok());
    FapVector open{};
    open[*mpeg4::productFapIndex(3)] = 800;   // open_jaw
    open[*mpeg4::productFapIndex(5)] = -800;  // raise_b_midlip < 0: the lower lip 15.6 px down
    const cv::Mat fa = *a->render(open), fb = *b->render(open);
    const Point top = a->lastControl()[*mpeg4::productIndex({2, 2})], bottom = a->lastControl()[*mpeg4::productIndex({2, 3})];
    ASSERT_NEAR(bottom.y - top.y, 2 + 800 * t.fapus.mns, 1e-9);
    const synth::MouthCavity cavity = synth::MouthCavity::create(t);
    // Teeth in the band under the upper lip (a third of the 15.6 px opening), the cavity below.
    const cv::Rect teeth(cvRound(top.x) - 6, cvRound(top.y) + 1, 13, 3), deep(cvRound(top.x) - 6, cvRound(bottom.y) - 7, 13, 4);
    const double teethG = cv::mean(fa(teeth))[1], deepG = cv::mean(fa(deep))[1];
    EXPECT_NEAR(teethG, 0.85 * cavity.teethColour()[1], 20);
    EXPECT_LT(deepG, 0.5 * cavity.lipColour()[1]);
    EXPECT_GT(teethG, deepG + 40);
    EXPECT_GT(cv::norm(fa(deep), fb(deep), cv::NORM_L1) / deep.area(), 30);  // not the stretched lips
    // Closed: the two agree exactly.
    EXPECT_EQ(cv::norm(*a->render(FapVector{}), *b->render(FapVector{}), cv::NORM_INF), 0.0);
}

TEST(Synthesizer, LiuWithThePerformerAsItsOwnNeutralIsGeometryOnly) {
    // A' = A: the ratio is 1 and Liu reduces to warping the target.
    const synth::TargetFace t = portraitTarget();
    synth::SynthOptions lo, go;
    lo.method = synth::Method::Liu;
    go.method = synth::Method::Geometry;
    auto liu = synth::Synthesizer::create(test::syntheticLinearModel(), t, lo);
    auto geo = synth::Synthesizer::create(test::syntheticLinearModel(), t, go);
    ASSERT_TRUE(liu.ok() && geo.ok());
    const synth::PerformerFrame performer{test::syntheticPortrait({420, 480}, {10, 20}, 9), test::syntheticPortraitFps()};
    EXPECT_FALSE(liu->render(expression(), &performer).ok());  // no neutral yet
    ASSERT_TRUE(liu->setPerformerNeutral(performer).ok());
    EXPECT_FALSE(liu->render(expression()).ok());  // no current frame
    auto fl = liu->render(expression(), &performer);
    ASSERT_TRUE(fl.ok()) << fl.error().message;
    double lo2 = 0, hi2 = 0;
    cv::minMaxLoc(liu->lastRatio().reshape(1), &lo2, &hi2);
    EXPECT_NEAR(lo2, 1.0, 1e-6);
    EXPECT_NEAR(hi2, 1.0, 1e-6);
    // Geometry-only warps Btemp (resampled twice), Liu the target directly: close, not equal
    // (measured 55.4 dB).
    EXPECT_GT(psnr((*fl)(t.region), (*geo->render(expression()))(t.region)), 48.0);
}

// FAPs from the network are bounded (firmware's kMaxPacketFap = 1e5) but absurd for a face: the
// warp folds and flies off the image, and the render must still be a frame of the right size
// with everything outside the face region untouched.
TEST(Synthesizer, AbsurdFapsStillRenderInsideTheRegion) {
    const synth::TargetFace t = portraitTarget();
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t);
    ASSERT_TRUE(s.ok());
    for (double big : {1e5, -1e5, 1e9}) {
        SCOPED_TRACE(big);
        FapVector f{};
        for (std::size_t i = 0; i < f.size(); ++i) f[i] = i % 2 ? big : -big / 3;
        auto frame = s->render(f);
        ASSERT_TRUE(frame.ok()) << frame.error().message;
        ASSERT_EQ(frame->size(), t.image.size());
        cv::Mat outside = cv::Mat::ones(t.image.size(), CV_8U);
        outside(t.region).setTo(0);
        cv::Mat diff;
        cv::absdiff(*frame, t.image, diff);
        cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
        EXPECT_EQ(cv::countNonZero(diff & outside), 0);
    }
}

TEST(Synthesizer, RejectsBadOptionsAndFaps) {
    const synth::TargetFace t = portraitTarget();
    synth::SynthOptions o;
    o.oversample = 8;
    EXPECT_FALSE(synth::Synthesizer::create(test::syntheticLinearModel(), t, o).ok());
    o = {};
    o.transfer.minRatio = 1.5;
    EXPECT_FALSE(synth::Synthesizer::create(test::syntheticLinearModel(), t, o).ok());
    EXPECT_FALSE(synth::Synthesizer::create(nullptr, t).ok());
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t);
    ASSERT_TRUE(s.ok());
    FapVector bad{};
    bad[0] = std::nan("");
    EXPECT_FALSE(s->render(bad).ok());
    EXPECT_FALSE(synth::parseMethod("warp").ok());
    EXPECT_EQ(*synth::parseRatioMode("color"), synth::RatioMode::Colour);
}

// The lid drawn over a closing eye (eyelids.hpp): nothing at rest, the eyes' boxes only when they
// open wide (the eye at rest under the raised lids), and a wink changes the winking eye's box only.
TEST(EyeLids, AWinkCoversOnlyThatEyeAndRestDrawsNothing) {
    const synth::TargetFace t = portraitTarget();
    synth::SynthOptions with, without;
    without.eyeLids = false;
    auto a = synth::Synthesizer::create(test::syntheticLinearModel(), t, with);
    auto b = synth::Synthesizer::create(test::syntheticLinearModel(), t, without);
    ASSERT_TRUE(a.ok() && b.ok());
    FapVector wide{};
    wide[*mpeg4::productFapIndex(19)] = wide[*mpeg4::productFapIndex(20)] = -300;
    EXPECT_EQ(cv::norm(*a->render(FapVector{}), *b->render(FapVector{}), cv::NORM_INF), 0.0);
    cv::Mat wd;
    cv::absdiff(*a->render(wide), *b->render(wide), wd);
    FapVector wink{};  // the face's left eye (image right) shut
    wink[*mpeg4::productFapIndex(19)] = 900;
    wink[*mpeg4::productFapIndex(21)] = 124;
    const cv::Mat fa = *a->render(wink), fb = *b->render(wink);
    cv::Mat diff;
    cv::absdiff(fa, fb, diff);
    cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
    const Point left = t.fps.at(3, 5), right = t.fps.at(3, 6);
    const double es = t.eyeDistance;
    const cv::Rect leftBox(cvRound(left.x - 0.45 * es), cvRound(left.y - 0.45 * es), cvRound(0.9 * es), cvRound(0.7 * es));
    const cv::Rect rightBox(cvRound(right.x - 0.45 * es), cvRound(right.y - 0.45 * es), cvRound(0.9 * es), cvRound(0.7 * es));
    EXPECT_GT(cv::countNonZero(diff(leftBox) > 8), 20);
    EXPECT_EQ(cv::countNonZero(diff(rightBox)), 0);
    cv::Mat outside = cv::Mat::ones(diff.size(), CV_8U);
    outside(leftBox).setTo(0);
    cv::cvtColor(wd, wd, cv::COLOR_BGR2GRAY);
    wd(rightBox).setTo(0);
    EXPECT_EQ(cv::countNonZero(wd & outside), 0);
    EXPECT_EQ(cv::countNonZero(diff & outside), 0);
    // The closure itself: 0 at rest, near 1 shut, each eye on its own.
    const synth::EyeLids lids = synth::EyeLids::create(t);
    mpeg4::FeaturePoints shut;
    for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) shut[i] = a->lastControl()[i];
    EXPECT_GT(lids.closure(shut, 0), 0.95);
    EXPECT_DOUBLE_EQ(lids.closure(shut, 1), 0.0);
    EXPECT_DOUBLE_EQ(lids.closure(t.fps, 0), 0.0);
}

// The head's roll turns the face (every control point but the far anchors) rigidly about the
// point between the nose base and the chin, and the renderer bounds it.
TEST(TargetWarp, HeadRollTurnsTheFaceAndLeavesTheAnchors) {
    const synth::TargetFace t = portraitTarget();
    synth::TargetWarp warp(t, test::syntheticLinearModel()->triangles, 10);
    const double roll = 0.1;
    const std::vector<Point> still = warp.movedControl(expression()), turned = warp.movedControl(expression(), synth::HeadPose{roll});
    const Point pivot = 0.5 * (t.fps.at(9, 15) + t.fps.at(2, 1));
    const std::size_t face = mpeg4::kFpCount + texture::kForeheadCount + texture::kCheekCount;
    for (std::size_t i = 0; i < still.size(); ++i) {
        Point expected = still[i];
        if (i < face) {
            const Point d = still[i] - pivot;
            expected = pivot + Point{std::cos(roll) * d.x - std::sin(roll) * d.y, std::sin(roll) * d.x + std::cos(roll) * d.y};
        }
        EXPECT_NEAR(turned[i].x, expected.x, 1e-9) << i;
        EXPECT_NEAR(turned[i].y, expected.y, 1e-9) << i;
    }
    // The eye line of the rendered control points turns by the roll, up to the bound.
    synth::SynthOptions o;
    o.maxRollDegrees = 5;
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t, o);
    ASSERT_TRUE(s.ok());
    cv::Mat frame;
    for (const double r : {0.05, 0.5}) {
        ASSERT_TRUE(s->render(FapVector{}, frame, nullptr, synth::HeadPose{r}).ok());
        const Point a = s->lastControl()[*mpeg4::productIndex({3, 7})], b = s->lastControl()[*mpeg4::productIndex({3, 8})];
        const Point a0 = t.fps.at(3, 7), b0 = t.fps.at(3, 8);
        const double turnedBy = std::atan2((a - b).y, (a - b).x) - std::atan2((a0 - b0).y, (a0 - b0).x);
        EXPECT_NEAR(turnedBy, std::min(r, 5 * 3.14159265358979323846 / 180), 1e-9);
    }
    // The whole warp per frame gives what a fresh warp to the same points gives.
    warp.setDestination(still);
    const std::vector<Point> stillMesh = warp.destinationPoints();
    warp.setDestination(turned);
    const auto model = test::syntheticLinearModel();  // held: the loop below reads into it
    std::vector<Point> source;
    for (const Point &p : model->neutralControl) source.push_back(1.7 * p);
    cv::Mat mx, my, fx, fy;
    const synth::CachedMaps cached = warp.cache(source);
    warp.maps(cached, mx, my);
    geometry::PiecewiseAffineWarp(warp.destinationPoints(), warp.triangles(), t.region.size())
        .maps(cached.source, fx, fy);
    EXPECT_EQ(cv::norm(mx, fx, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(my, fy, cv::NORM_INF), 0.0);
    // The mesh's own points (lids, jaw) turn with the face as rigidly as its FPs do.
    const Point origin{double(t.region.x), double(t.region.y)};
    ASSERT_GT(stillMesh.size(), texture::kControlCount);
    for (std::size_t i = texture::kControlCount; i < stillMesh.size(); ++i) {
        const Point d = stillMesh[i] + origin - pivot;
        const Point expected = pivot + Point{std::cos(roll) * d.x - std::sin(roll) * d.y,
                                             std::sin(roll) * d.x + std::cos(roll) * d.y};
        EXPECT_LT(distance(warp.destinationPoints()[i] + origin, expected), 1e-6) << i;
    }
}

// A shut eye is covered by skin: the lid is filled from the skin around the eye, not from the
// iris and the lashes of the squeezed eye under it (they bled up into it as a dark smear: the
// grey just above a lid most of the way down was 114.8 against the cheek's 150.8, now 149.7).
TEST(EyeLids, AShutLidIsSkinNotTheIrisSmearedUp) {
    const synth::TargetFace t = portraitTarget();
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t);
    ASSERT_TRUE(s.ok());
    FapVector shut{};
    shut[*mpeg4::productFapIndex(19)] = 700;  // the face's left eye, most of the way closed
    const cv::Mat f = *s->render(shut);
    cv::Mat grey;
    cv::cvtColor(f, grey, cv::COLOR_BGR2GRAY);
    const auto &c = s->lastControl();
    const Point lid = c[*mpeg4::productIndex({3, 1})], pupil = t.fps.at(3, 5);
    const double es = t.eyeDistance;
    // Just above the shut lid's edge, where the iris was; and the cheek under the eye.
    const cv::Rect covered(cvRound(pupil.x - 0.06 * es), cvRound(lid.y - 0.09 * es), cvRound(0.12 * es), cvRound(0.05 * es));
    const cv::Rect cheek(cvRound(pupil.x - 0.06 * es), cvRound(pupil.y + 0.35 * es), cvRound(0.12 * es), cvRound(0.05 * es));
    const double lidGrey = cv::mean(grey(covered))[0], skinGrey = cv::mean(grey(cheek))[0];
    cv::Mat rest;
    cv::cvtColor(t.image, rest, cv::COLOR_BGR2GRAY);
    const double irisGrey = cv::mean(rest(cv::Rect(cvRound(pupil.x) - 2, cvRound(pupil.y) - 2, 5, 5)))[0];
    ASSERT_LT(irisGrey, 0.6 * skinGrey) << "the synthetic eye must be darker than its skin for this test";
    EXPECT_GT(lidGrey, 0.85 * skinGrey) << "lid " << lidGrey << ", skin " << skinGrey << ", iris " << irisGrey;
}
