#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/mpeg4/fap_table.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/mpeg4/fapu.hpp"
#include "core/mpeg4/head_pose.hpp"
#include "tests/support/synthetic_face.hpp"

using namespace ftd;
using namespace ftd::mpeg4;

namespace {
double fap(const FapVector &v, int id) { return v[*productFapIndex(id)]; }
}  // namespace

TEST(Fapu, ComputedByHandOnTheSyntheticFace) {
    auto f = measureFapus(test::syntheticNeutralFace());
    ASSERT_TRUE(f.ok()) << f.error().describe();
    EXPECT_DOUBLE_EQ(f->irisd, 10.0 / 1024);
    EXPECT_DOUBLE_EQ(f->es, 100.0 / 1024);
    EXPECT_DOUBLE_EQ(f->ens, 60.0 / 1024);
    EXPECT_DOUBLE_EQ(f->mns, 20.0 / 1024);
    EXPECT_DOUBLE_EQ(f->mw, 60.0 / 1024);
    EXPECT_DOUBLE_EQ(f->of(Fapu::AU), 1e-5);
}

TEST(Fapu, DegenerateFacesAreRejectedNamingTheDistance) {
    auto face = test::syntheticNeutralFace();
    face.at(3, 3) = face.at(3, 1);  // closed eye: IRISD = 0
    auto r = measureFapus(face);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::Degenerate);
    EXPECT_NE(r.error().message.find("IRISD"), std::string::npos) << r.error().message;

    face = test::syntheticNeutralFace();
    std::swap(face.at(8, 3), face.at(8, 4));  // mirrored mouth: MW < 0
    r = measureFapus(face);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("MW"), std::string::npos);

    face = test::syntheticNeutralFace();
    face.at(3, 5).x = std::nan("");
    EXPECT_FALSE(measureFapus(face).ok());
}

TEST(Faps, OpenJawByHand) {
    const auto n = test::syntheticNeutralFace();
    const auto u = *measureFapus(n);
    auto e = n;
    e.at(2, 1).y += 10;  // the chin drops 10 px (image y down) = half of MNS (20 px)
    const FapVector v = extractFaps(e, n, u);
    EXPECT_NEAR(fap(v, 3), 512.0, 1e-9);  // open_jaw is positive downwards
    for (int id : kProductFaps) {
        if (id != 3) {
            EXPECT_EQ(fap(v, id), 0.0) << "FAP " << id;
        }
    }
}

TEST(Faps, FaceLeftIsImageRight) {
    const auto n = test::syntheticNeutralFace();
    const auto u = *measureFapus(n);
    auto e = n;
    e.at(8, 3).x += 6;  // the face's left mouth corner moves to the image's right = outwards
    e.at(8, 4).x -= 6;  // the right corner moves to the image's left = outwards
    const FapVector v = extractFaps(e, n, u);
    EXPECT_NEAR(fap(v, 53), 6 / u.mw, 1e-9);  // stretch_l_cornerlip_o, positive left
    EXPECT_NEAR(fap(v, 54), 6 / u.mw, 1e-9);  // stretch_r_cornerlip_o, positive right
    EXPECT_GT(fap(v, 53), 0);
    EXPECT_GT(fap(v, 54), 0);
}

TEST(Faps, ModelYUpIsImageYDown) {
    const auto n = test::syntheticNeutralFace();
    const auto u = *measureFapus(n);
    auto e = n;
    e.at(4, 1).y -= 6;  // left inner brow rises: image y decreases
    e.at(3, 1).y += 2;  // left upper eyelid closes: moves down in the image
    e.at(8, 2).y -= 3;  // bottom lip rises
    const FapVector v = extractFaps(e, n, u);
    EXPECT_NEAR(fap(v, 31), 6 / u.ens, 1e-9);   // raise_l_i_eyebrow, up
    EXPECT_NEAR(fap(v, 19), 2 / u.irisd, 1e-9);  // close_t_l_eyelid, down
    EXPECT_NEAR(fap(v, 52), 3 / u.mns, 1e-9);    // raise_b_midlip_o, up
    EXPECT_GT(fap(v, 31), 0);
}

TEST(Faps, SqueezeDirectionsPointInwards) {
    const auto n = test::syntheticNeutralFace();
    const auto u = *measureFapus(n);
    auto e = n;
    e.at(4, 1).x -= 4;  // left inner brow (image right) moves towards the nose: image left = face right
    e.at(4, 2).x += 4;  // right inner brow moves towards the nose: image right = face left
    const FapVector v = extractFaps(e, n, u);
    EXPECT_NEAR(fap(v, 37), 4 / u.es, 1e-9);  // squeeze_l_eyebrow, positive right
    EXPECT_NEAR(fap(v, 38), 4 / u.es, 1e-9);  // squeeze_r_eyebrow, positive left
}

TEST(Faps, ExtractInvertsApplyForRandomVectors) {
    const auto n = test::syntheticNeutralFace();
    const auto u = *measureFapus(n);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> d(-800, 800);
    for (int trial = 0; trial < 200; ++trial) {
        FapVector f;
        for (double &x : f) x = d(rng);
        const FapVector back = extractFaps(applyFaps(n, u, f), n, u);
        for (std::size_t i = 0; i < f.size(); ++i) ASSERT_NEAR(back[i], f[i], 1e-6);
    }
}

TEST(Faps, ApplyMovesExactlyOneFpByFapTimesFapu) {
    const auto n = test::syntheticNeutralFace();
    const auto u = *measureFapus(n);
    FapVector f{};
    f[*productFapIndex(63)] = 100;  // raise_nose: 9.3 up by 100 ENS
    const auto moved = applyFaps(n, u, f);
    for (std::size_t i = 0; i < kFpCount; ++i) {
        if (kProductFps[i] == FeaturePointId{9, 3}) {
            EXPECT_NEAR(moved[i].y, n[i].y - 100 * u.ens, 1e-12);
            EXPECT_EQ(moved[i].x, n[i].x);
        } else {
            EXPECT_EQ(moved[i], n[i]) << kProductFps[i].toString();
        }
    }
}

TEST(Faps, MnsByEyeSeparationRescalesTheMouthsVerticalsAlone) {
    // The performer's mouth sits 0.4 of their eye separation under the nose, the portrait's 0.25:
    // their MNS FAPs are worth 1.6 of the portrait's.
    Fapus from, to;
    from.irisd = 3, from.es = 10, from.ens = 7, from.mns = 4, from.mw = 8;
    to.irisd = 1, to.es = 20, to.ens = 16, to.mns = 5, to.mw = 12;
    FapVector f;
    for (std::size_t i = 0; i < f.size(); ++i) f[i] = 10.0 * static_cast<double>(i) - 100;
    const FapVector out = mnsByEyeSeparation(f, from, to);
    for (std::size_t i = 0; i < f.size(); ++i) {
        const bool mns = kProductFapGeometry[i].unit == Fapu::MNS;
        EXPECT_DOUBLE_EQ(out[i], mns ? 1.6 * f[i] : f[i]) << "FAP " << kProductFaps[i];
    }
    // The 12 of them: the jaw (3), the inner lips' middles (4, 5), the chin (18), the outer lip
    // (51, 52, 55-58) and the corners' rise (59, 60).
    int n = 0;
    for (int id : {3, 4, 5, 18, 51, 52, 55, 56, 57, 58, 59, 60})
        n += kProductFapGeometry[*productFapIndex(id)].unit == Fapu::MNS;
    EXPECT_EQ(n, 12);
    // Applied in the portrait's units, a FAP of 100 in the performer's (4 px a unit: 400 px of
    // jaw drop) moves its chin 400 px times the eye separations' ratio 20 / 10.
    FapVector jaw{};
    jaw[*productFapIndex(3)] = 100;
    const FeaturePoints neutral = test::syntheticNeutralFace();
    const FeaturePoints moved = applyFaps(neutral, to, mnsByEyeSeparation(jaw, from, to));
    EXPECT_NEAR(moved.at(2, 1).y - neutral.at(2, 1).y, 100 * 4 * 20.0 / 10, 1e-9);
    // The factor is held to 0.5-2, and units not measured leave the FAPs as they are.
    from.mns = 40;
    EXPECT_DOUBLE_EQ(mnsByEyeSeparation(jaw, from, to)[*productFapIndex(3)], 200);
    from.mns = 0.1;
    EXPECT_DOUBLE_EQ(mnsByEyeSeparation(jaw, from, to)[*productFapIndex(3)], 50);
    EXPECT_EQ(mnsByEyeSeparation(f, Fapus{}, to), f);
    EXPECT_EQ(mnsByEyeSeparation(f, from, Fapus{}), f);
}

TEST(Faps, EnsByEyeSeparationRescalesTheBrowsAndTheOtherEnsFapsAlone) {
    // The performer's eyes sit 0.7 of their eye separation above the nose, the portrait's 0.8:
    // their ENS FAPs are worth 0.875 of the portrait's.
    Fapus from, to;
    from.irisd = 3, from.es = 10, from.ens = 7, from.mns = 4, from.mw = 8;
    to.irisd = 1, to.es = 20, to.ens = 16, to.mns = 5, to.mw = 12;
    FapVector f;
    for (std::size_t i = 0; i < f.size(); ++i) f[i] = 10.0 * static_cast<double>(i) - 100;
    const FapVector out = ensByEyeSeparation(f, from, to);
    for (std::size_t i = 0; i < f.size(); ++i) {
        const bool ens = kProductFapGeometry[i].unit == Fapu::ENS;
        EXPECT_DOUBLE_EQ(out[i], ens ? 0.875 * f[i] : f[i]) << "FAP " << kProductFaps[i];
    }
    for (int id : {31, 32, 33, 34, 35, 36})
        EXPECT_EQ(kProductFapGeometry[*productFapIndex(id)].unit, Fapu::ENS) << id;
    // Applied in the portrait's units, a brow FAP of 100 in the performer's (7 px a unit: 700 px)
    // raises its brow 700 px times the eye separations' ratio 20 / 10.
    FapVector brow{};
    brow[*productFapIndex(31)] = 100;
    const FeaturePoints neutral = test::syntheticNeutralFace();
    const FeaturePoints moved = applyFaps(neutral, to, ensByEyeSeparation(brow, from, to));
    EXPECT_NEAR(neutral.at(4, 1).y - moved.at(4, 1).y, 100 * 7 * 20.0 / 10, 1e-9);
    // Held to 0.5-2; units not measured leave the FAPs as they are.
    from.ens = 70;
    EXPECT_DOUBLE_EQ(ensByEyeSeparation(brow, from, to)[*productFapIndex(31)], 200);
    from.ens = 0.1;
    EXPECT_DOUBLE_EQ(ensByEyeSeparation(brow, from, to)[*productFapIndex(31)], 50);
    EXPECT_EQ(ensByEyeSeparation(f, Fapus{}, to), f);
    EXPECT_EQ(ensByEyeSeparation(f, from, Fapus{}), f);
}

TEST(Faps, LidsByEyeSeparationWhereThePortraitsEyesAreNarrower) {
    // The performer's eyes open 0.3 of their eye separation, the portrait's 0.2: their lid FAPs
    // are worth 1.5 of the portrait's.
    Fapus from, to;
    from.irisd = 3, from.es = 10, from.ens = 7, from.mns = 4, from.mw = 8;
    to.irisd = 4, to.es = 20, to.ens = 16, to.mns = 5, to.mw = 12;
    const std::size_t upL = *productFapIndex(19), upR = *productFapIndex(20);
    const std::size_t loL = *productFapIndex(21), loR = *productFapIndex(22);
    FapVector f;
    for (std::size_t i = 0; i < f.size(); ++i) f[i] = 10.0 * static_cast<double>(i) - 100;
    f[upL] = 200, f[loL] = 100;   // the face's left eye a little closed
    f[upR] = -300, f[loR] = -50;  // its right eye opened wide
    const FapVector out = lidsByEyeSeparation(f, from, to);
    for (std::size_t i = 0; i < f.size(); ++i) {
        const bool lid = i == upL || i == upR || i == loL || i == loR;
        EXPECT_DOUBLE_EQ(out[i], lid ? 1.5 * f[i] : f[i]) << "FAP " << kProductFaps[i];
    }
    // Applied in the portrait's units, the upper lid moves by the performer's movement (200 of
    // 3 px a unit) times the eye separations' ratio 20 / 10.
    const FeaturePoints neutral = test::syntheticNeutralFace();
    const FeaturePoints moved = applyFaps(neutral, to, out);
    EXPECT_NEAR(moved.at(3, 1).y - neutral.at(3, 1).y, 200 * 3 * 20.0 / 10, 1e-9);
    // An eye's closing is held to shut: a blink (1024) stays 1024; upper and lower lid together
    // past 1024 are scaled back to meet, in the share each had; an opening lid is not held.
    FapVector blink{};
    blink[upL] = 1024, blink[upR] = 800, blink[loR] = 300;
    const FapVector b = lidsByEyeSeparation(blink, from, to);
    EXPECT_DOUBLE_EQ(b[upL], 1024);
    EXPECT_DOUBLE_EQ(b[loL], 0);
    EXPECT_NEAR(b[upR] + b[loR], 1024, 1e-9);
    EXPECT_NEAR(b[upR] / b[loR], 800.0 / 300, 1e-9);
    FapVector mixed{};
    // The lower lid down: only the upper lid's closing counts.
    mixed[upL] = 1000, mixed[loL] = -100;
    const FapVector m = lidsByEyeSeparation(mixed, from, to);
    EXPECT_DOUBLE_EQ(m[upL], 1024);
    EXPECT_DOUBLE_EQ(m[loL], -150);
    // The factor is held to 2; where the portrait's eyes are the wider, and with units not
    // measured, the FAPs are as they were (IRISD: a blink shuts any eye).
    from.irisd = 30;
    EXPECT_DOUBLE_EQ(lidsByEyeSeparation(f, from, to)[upL], 400);
    from.irisd = 1;
    EXPECT_EQ(lidsByEyeSeparation(f, from, to), f);
    EXPECT_EQ(lidsByEyeSeparation(f, Fapus{}, to), f);
    EXPECT_EQ(lidsByEyeSeparation(f, from, Fapus{}), f);
}

TEST(HeadPose, RemovedExactlyFromARotatedScaledShiftedCopy) {
    const auto n = test::syntheticNeutralFace();
    const auto u = *measureFapus(n);
    // An expression, then a head moved: rotated 0.3 rad, scaled 1.7, shifted.
    FapVector f{};
    f[*productFapIndex(3)] = 300;
    f[*productFapIndex(31)] = -120;
    const auto expressive = applyFaps(n, u, f);
    Similarity head;
    head.scale = 1.7;
    head.theta = 0.3;
    head.translation = {-40, 55};
    const auto frame = head.apply(expressive);

    auto posed = removePose(frame, n);
    ASSERT_TRUE(posed.ok());
    for (std::size_t i = 0; i < kFpCount; ++i) {
        EXPECT_NEAR(posed->points[i].x, expressive[i].x, 1e-9);
        EXPECT_NEAR(posed->points[i].y, expressive[i].y, 1e-9);
    }
    EXPECT_NEAR(posed->toNeutral.scale, 1 / 1.7, 1e-12);
    const auto back = extractFapsFromFrame(frame, n, u);
    ASSERT_TRUE(back.ok());
    for (std::size_t i = 0; i < f.size(); ++i) EXPECT_NEAR((*back)[i], f[i], 1e-6);
}

TEST(HeadPose, RollToTheHeadsOwnRightIsPositiveFap50) {
    // Tilting to its own right, the head's top moves to the image's left: on screen that is a
    // counter-clockwise turn, a negative angle in the y-down image frame.
    const auto n = test::syntheticNeutralFace();
    Similarity tilt;
    tilt.theta = -0.1;
    const auto frame = tilt.apply(n);
    EXPECT_LT(frame.at(3, 7).y, frame.at(3, 8).y);  // the face's left eye (image right) rises
    auto posed = removePose(frame, n);
    ASSERT_TRUE(posed.ok());
    EXPECT_NEAR(posed->headRollFap, 0.1 / 1e-5, 1e-3);
}

TEST(HeadPose, CoincidentStablePointsAreDegenerate) {
    mpeg4::FeaturePoints zero;
    auto r = fitPose(zero, test::syntheticNeutralFace());
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::Degenerate);
}

TEST(HeadPose, InverseUndoesApply) {
    Similarity s{0.8, -1.1, {12, -3}};
    const Point p{5, 7};
    const Point q = s.inverse().apply(s.apply(p));
    EXPECT_NEAR(q.x, p.x, 1e-12);
    EXPECT_NEAR(q.y, p.y, 1e-12);
}
