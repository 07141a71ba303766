// FAPs with the head's pose taken out (pose_free_faps.hpp), on exact views of the 3D mean face:
// a pure head turn must give no FAPs, an expression the same FAPs turned or not. The 2D
// similarity (roll only) reads a turn as lip and brow movement; the 3D mean face does not.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/mpeg4/pose_free_faps.hpp"
#include "tests/support/posed_face.hpp"

using namespace ftd;
using namespace ftd::mpeg4;

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
const Point kAt{320, 240};
constexpr double kScale = 2.0;

// A view of `face` with its landmarks slid over it by tan(yaw) * slide in its own plane, as
// dlib places a turned face's landmarks (kTurnSlide is that slide, learned from clips: the nose
// and eye corners the pose is fitted on slide too, so the fitted pose is not the true one); a
// null slide is the rigid turn.
IbugLandmarks view(const MeanFace3d &face, double yaw, double pitch, double roll, const TurnSlide *slide) {
    MeanFace3d slid = face;
    if (slide) {
        for (std::size_t i = 0; i < kIbugCount; ++i) {
            slid[i].x += std::tan(yaw) * (*slide)[i].x;
            slid[i].y += std::tan(yaw) * (*slide)[i].y;
        }
    }
    return test::project(slid, test::rotation(yaw, pitch, roll), kScale, kAt);
}

// The FAPs' length, FAP units: what the avatar would move.
double length(const FapVector &f) {
    double s = 0.0;
    for (double v : f) s += v * v;
    return std::sqrt(s);
}

FapVector fapsOf(PoseRemoval removal, const IbugLandmarks &neutral, const IbugLandmarks &frame) {
    auto m = PoseFreeFapMeasure::create(fromIbug68(neutral), &neutral, removal);
    EXPECT_TRUE(m.ok());
    auto f = m->measure(fromIbug68(frame), &frame);
    EXPECT_TRUE(f.ok());
    return f ? f->faps : FapVector{};
}

// The jaw dropped (chin and lower lip down) and the mouth corners pulled apart, in the face's
// own plane.
MeanFace3d withExpression(MeanFace3d f) {
    for (int i : {7, 8, 9, 56, 57, 58, 65, 66, 67}) f[static_cast<std::size_t>(i)].y += 12;
    f[48].x -= 5;
    f[60].x -= 4;
    f[54].x += 5;
    f[64].x += 4;
    return f;
}
}  // namespace

TEST(PoseFreeFaps, PoseRemovalNamesParse) {
    EXPECT_EQ(*parsePoseRemoval("3d"), PoseRemoval::MeanFace3dSlide);
    EXPECT_EQ(*parsePoseRemoval("3d-rigid"), PoseRemoval::MeanFace3d);
    EXPECT_EQ(*parsePoseRemoval("2d"), PoseRemoval::Similarity2d);
    auto bad = parsePoseRemoval("3D");
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.error().message.find("'3D'"), std::string::npos);
}

// A pure head turn (yaw, with and without a nod) of an unmoving face, seen two ways: rigid (the
// mean face turned) and slid as dlib's landmarks slide over a turning face (kTurnSlide). The
// 2D similarity reads either as 330-970 FAP units of expression. The rigid 3D removal takes the
// rigid turn out exactly; the 3D removal with the slide (ftd-synth --drive's default) leaves
// under 9% on the slid views, which is what it is for (the slide moves rigid landmarks too, so
// the pose fitted to a slid view is a little off), and about a quarter on the rigid ones (the
// slide it subtracts is not there), under 36% of what the rigid removal leaves on the slid ones.
// (With the slide learned before the perspective correction: 5%, a fifth and a quarter.)
TEST(PoseFreeFaps, TheThreeDPoseTakesAPureHeadTurnOutOfTheFaps) {
    const IbugLandmarks neutral = view(kMeanFace3d, 0, 0, 0, nullptr);
    for (const double yaw : {8.0, 15.0, -20.0}) {
        for (const double pitch : {0.0, 6.0}) {
            const IbugLandmarks rigid = view(kMeanFace3d, yaw * kDeg, pitch * kDeg, 0, nullptr);
            const IbugLandmarks slid = view(kMeanFace3d, yaw * kDeg, pitch * kDeg, 0, &kTurnSlide);
            for (const IbugLandmarks *v : {&rigid, &slid}) {
                const double twoD = length(fapsOf(PoseRemoval::Similarity2d, neutral, *v));
                const double threeD = length(fapsOf(PoseRemoval::MeanFace3dSlide, neutral, *v));
                const double threeDRigid = length(fapsOf(PoseRemoval::MeanFace3d, neutral, *v));
                std::printf("yaw %+5.1f pitch %4.1f %s view: |FAPs| 2d %7.1f, 3d %7.1f, 3d-rigid %7.1f\n",
                            yaw, pitch, v == &rigid ? "rigid" : "slid ", twoD, threeD, threeDRigid);
                EXPECT_GT(twoD, 300.0) << yaw << " " << pitch;
                if (v == &rigid) {
                    EXPECT_NEAR(threeDRigid, 0.0, 1e-6) << yaw << " " << pitch;
                    EXPECT_LT(threeD, 0.3 * twoD) << yaw << " " << pitch;
                } else {
                    EXPECT_LT(threeD, 0.09 * twoD) << yaw << " " << pitch;
                    EXPECT_LT(threeD, 0.36 * threeDRigid) << yaw << " " << pitch;
                    EXPECT_LT(threeDRigid, 0.3 * twoD) << yaw << " " << pitch;
                }
            }
        }
    }
}

// An expression turned and nodded gives the FAPs it gives seen from the front (3D); the 2D
// similarity's differ.
TEST(PoseFreeFaps, AnExpressionGivesTheSameFapsWhateverTheTurn) {
    const IbugLandmarks neutral = view(kMeanFace3d, 0, 0, 0, nullptr);
    const MeanFace3d open = withExpression(kMeanFace3d);
    const FapVector front = fapsOf(PoseRemoval::MeanFace3d, neutral, view(open, 0, 0, 0, nullptr));
    ASSERT_NEAR(length(front), length(fapsOf(PoseRemoval::Similarity2d, neutral, view(open, 0, 0, 0, nullptr))), 1e-9);
    ASSERT_GT(length(front), 100.0);
    for (const double yaw : {12.0, -18.0}) {
        const IbugLandmarks turned = view(open, yaw * kDeg, 5 * kDeg, 4 * kDeg, nullptr);
        const FapVector threeD = fapsOf(PoseRemoval::MeanFace3d, neutral, turned);
        const FapVector twoD = fapsOf(PoseRemoval::Similarity2d, neutral, turned);
        FapVector d3{}, d2{};
        for (std::size_t k = 0; k < kProductFapCount; ++k) d3[k] = threeD[k] - front[k], d2[k] = twoD[k] - front[k];
        EXPECT_LT(length(d3), 1e-6) << yaw;
        EXPECT_GT(length(d2), 0.2 * length(front)) << yaw;
    }
}

// Without landmarks (FPs from annotations) the measure is the 2D similarity's, and says so.
TEST(PoseFreeFaps, WithoutLandmarksTheFapsAreTheTwoDs) {
    const IbugLandmarks neutral = view(kMeanFace3d, 0, 0, 0, nullptr);
    const IbugLandmarks turned = view(withExpression(kMeanFace3d), 15 * kDeg, 0, 0, nullptr);
    auto m = PoseFreeFapMeasure::create(fromIbug68(neutral), nullptr, PoseRemoval::MeanFace3dSlide);
    ASSERT_TRUE(m.ok());
    EXPECT_FALSE(m->threeD());
    auto f = m->measure(fromIbug68(turned), &turned);
    ASSERT_TRUE(f.ok());
    EXPECT_FALSE(f->frontal);
    ASSERT_TRUE(f->pose.has_value());  // the avatar's head still turns
    EXPECT_NEAR(f->pose->yaw / kDeg, 15.0, 1e-6);
    const FapVector twoD = fapsOf(PoseRemoval::Similarity2d, neutral, turned);
    for (std::size_t k = 0; k < kProductFapCount; ++k) EXPECT_DOUBLE_EQ(f->faps[k], twoD[k]) << k;
}
