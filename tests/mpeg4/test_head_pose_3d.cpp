// The 3D head-pose model on synthetic faces, exact where it can be: a pose recovered from a
// projection, a mouth opening seen from the front whatever the head's turn, and a shape
// recovered by rigid factorisation of its own views.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/mpeg4/head_pose.hpp"
#include "core/mpeg4/head_pose_3d.hpp"
#include "tests/support/posed_face.hpp"

using namespace ftd;
using namespace ftd::mpeg4;

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;

// A symmetric face-like 3D shape: each landmark pair mirrored about x = 0, the midline ones on
// it, the nose tip 40 in front of the eye corners.
MeanFace3d syntheticFace() {
    const std::array<int, kIbugCount> mirror = {
        16, 15, 14, 13, 12, 11, 10, 9,  8,  7,  6,  5,  4,  3,  2,  1,  0,
        26, 25, 24, 23, 22, 21, 20, 19, 18, 17, 27, 28, 29, 30, 35, 34, 33, 32, 31,
        45, 44, 43, 42, 47, 46, 39, 38, 37, 36, 41, 40, 54, 53, 52, 51, 50, 49, 48,
        59, 58, 57, 56, 55, 64, 63, 62, 61, 60, 67, 66, 65};
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> x(5, 60), y(-60, 70), z(-20, 15);
    MeanFace3d f{};
    for (std::size_t i = 0; i < kIbugCount; ++i) {
        const auto j = static_cast<std::size_t>(mirror[i]);
        if (j < i) {
            f[i] = {-f[j].x, f[j].y, f[j].z};
        } else {
            f[i] = {j == i ? 0.0 : x(rng), y(rng), z(rng)};
        }
    }
    f[36] = {-50, 0, 0};
    f[45] = {50, 0, 0};
    f[39] = {-15, 0, 5};
    f[42] = {15, 0, 5};
    f[30] = {0, 40, -40};
    return f;
}

using test::project;
using test::Rot;
using test::rotation;
}  // namespace

TEST(HeadPose3d, RecoversTheAnglesOfAProjection) {
    const MeanFace3d face = syntheticFace();
    const double cases[][3] = {{0, 0, 0}, {30, 0, 0}, {-25, 10, 5}, {10, -20, -12}, {45, 15, 20}};
    for (const auto &c : cases) {
        const auto lm = project(face, rotation(c[0] * kDeg, c[1] * kDeg, c[2] * kDeg), 1.7, {320, 240});
        auto pose = fitHeadPose3d(lm, face);
        ASSERT_TRUE(pose.ok()) << pose.error().message;
        EXPECT_NEAR(pose->yaw / kDeg, c[0], 1e-6);
        EXPECT_NEAR(pose->pitch / kDeg, c[1], 1e-6);
        EXPECT_NEAR(pose->roll / kDeg, c[2], 1e-6);
        EXPECT_NEAR(pose->scale, 1.7, 1e-9);
        EXPECT_NEAR(pose->residual, 0.0, 1e-6);
    }
}

TEST(HeadPose3d, HeadAnglesAsFapsFollowTheStandardsDirections) {
    const MeanFace3d face = syntheticFace();
    // The nose tip moves to the image's right: the face turned to its own left (head_yaw > 0).
    const auto left = project(face, rotation(-20 * kDeg, 0, 0), 1.0, {0, 0});
    EXPECT_GT(left[30].x, 0.0);
    EXPECT_NEAR(fitHeadPose3d(left, face)->yawFap(), 20 * kDeg / 1e-5, 1e-3);
    // The nose tip moves down: the head pitched down (head_pitch > 0).
    const auto down = project(face, rotation(0, 15 * kDeg, 0), 1.0, {0, 0});
    EXPECT_GT(down[30].y, 40.0);
    EXPECT_NEAR(fitHeadPose3d(down, face)->pitchFap(), 15 * kDeg / 1e-5, 1e-3);
    // The top of the head moves to the image's left: tilted to its own right (head_roll > 0).
    const auto right = project(face, rotation(0, 0, -10 * kDeg), 1.0, {0, 0});
    EXPECT_LT(right[45].y, right[36].y);  // the face's left eye (image right) rises
    EXPECT_NEAR(fitHeadPose3d(right, face)->rollFap(), 10 * kDeg / 1e-5, 1e-3);
}

// An open mouth (2.3 lowered by 12, 2.1 by 20, in the face's own plane) looks the same from the
// front whatever the turn: the 2D view sees it foreshortened and shifted.
TEST(HeadPose3d, FrontalPointsShowAnExpressionWhateverTheTurn) {
    const MeanFace3d neutral = syntheticFace();
    MeanFace3d open = neutral;
    open[66].y += 12;
    open[8].y += 20;
    for (const double yaw : {0.0, 20.0, -35.0}) {
        for (const double pitch : {0.0, 15.0, -20.0}) {
            const Rot r = rotation(yaw * kDeg, pitch * kDeg, 5 * kDeg);
            const auto lm = project(open, r, 2.0, {100, 50});
            auto pose = fitHeadPose3d(lm, neutral);
            ASSERT_TRUE(pose.ok());
            auto frontal = frontalFeaturePoints(fromIbug68(lm), *pose, neutral);
            ASSERT_TRUE(frontal.ok()) << frontal.error().message;
            IbugLandmarks flat{};
            for (std::size_t i = 0; i < kIbugCount; ++i) flat[i] = {open[i].x, open[i].y};
            const FeaturePoints want = fromIbug68(flat);
            for (std::size_t k = 0; k < kFpCount; ++k) {
                EXPECT_NEAR((*frontal)[k].x, want[k].x, 1e-6) << yaw << " " << pitch << " fp " << k;
                EXPECT_NEAR((*frontal)[k].y, want[k].y, 1e-6) << yaw << " " << pitch << " fp " << k;
            }
        }
    }
    // Seen from the side the mouth's movement cannot be told: refused, not guessed.
    const auto side = project(open, rotation(80 * kDeg, 0, 0), 1.0, {0, 0});
    auto pose = fitHeadPose3d(side, neutral);
    ASSERT_TRUE(pose.ok());
    EXPECT_FALSE(frontalFeaturePoints(fromIbug68(side), *pose, neutral).ok());
}

// A face three eye-corner spans from the camera (a webcam at ~30 cm): turned 20 degrees, its
// near half is magnified ~5% more than its far half. The frontal FPs of the turned view, against
// those of the frontal view, each after the 2D similarity that FAPs are measured after (the
// scale and centre of the fit absorb the mean magnification): with the camera's focal length
// the first-order magnification of the turn is undone. An unturned face is not changed.
// focalLengthPx from a field of view.
TEST(HeadPose3d, TheFrontalPointsOfACloseFaceLoseThePerspectiveOfItsTurn) {
    EXPECT_NEAR(focalLengthPx(640, 60), 320 / std::tan(30 * kDeg), 1e-9);
    EXPECT_EQ(focalLengthPx(640, 0), 0.0);
    EXPECT_EQ(focalLengthPx(0, 60), 0.0);
    EXPECT_EQ(focalLengthPx(640, 180), 0.0);
    const MeanFace3d face = syntheticFace();
    constexpr double kFocal = 1000, kDistance = 300;
    auto frontalOf = [&](const Rot &r, double focal) {
        const auto lm = test::projectPinhole(face, r, kFocal, kDistance, {320, 240});
        auto pose = fitHeadPose3d(lm, face);
        EXPECT_TRUE(pose.ok());
        auto f = frontalFeaturePoints(fromIbug68(lm), *pose, face, nullptr, focal);
        EXPECT_TRUE(f.ok());
        return *f;
    };
    // RMS distance of `a` from `b` after the 2D similarity FAPs are measured after
    // (head_pose.hpp: fitted on the stable points), in FP units.
    auto aligned = [](const FeaturePoints &a, const FeaturePoints &b) {
        auto posed = removePose(a, b);
        EXPECT_TRUE(posed.ok());
        double ss = 0;
        for (std::size_t k = 0; k < kFpCount; ++k) {
            const Point d = posed->points[k] - b[k];
            ss += d.x * d.x + d.y * d.y;
        }
        return std::sqrt(ss / kFpCount);
    };
    // A face that is not turned (seen orthographically here, so that the fit is exactly frontal)
    // is not changed.
    const Rot front = rotation(0, 0, 0);
    {
        const auto lm = test::project(face, front, kFocal / kDistance, {320, 240});
        auto pose = fitHeadPose3d(lm, face);
        ASSERT_TRUE(pose.ok());
        auto plain = frontalFeaturePoints(fromIbug68(lm), *pose, face);
        auto corrected = frontalFeaturePoints(fromIbug68(lm), *pose, face, nullptr, kFocal);
        ASSERT_TRUE(plain.ok() && corrected.ok());
        for (std::size_t k = 0; k < kFpCount; ++k) {
            EXPECT_NEAR((*corrected)[k].x, (*plain)[k].x, 1e-9);
            EXPECT_NEAR((*corrected)[k].y, (*plain)[k].y, 1e-9);
        }
    }
    const FeaturePoints orthoFront = frontalOf(front, 0.0), perspFront = frontalOf(front, kFocal);
    for (const double yaw : {20.0, -20.0, 10.0}) {
        const Rot turned = rotation(yaw * kDeg, 0, 0);
        const double without = aligned(frontalOf(turned, 0.0), orthoFront);
        const double with = aligned(frontalOf(turned, kFocal), perspFront);
        std::printf(
            "yaw %+.0f deg, a face %.0f from the camera: frontal FPs off the frontal "
            "view's by %.3f without the correction, %.3f with it (eye corners 100 apart)\n",
            yaw, kDistance, without, with);
        EXPECT_GT(without, 0.5) << yaw;  // the perspective is there to take out
        // The first-order magnification goes (its sign flipped, the error grows to 3.7 at 20
        // degrees); what stays is mostly the orthographic fit's own bias on a pinhole's view
        // (its rotation and scale), which the correction does not touch.
        EXPECT_LT(with, 0.65 * without) << yaw;
    }
}

TEST(HeadPose3d, FactorisationRecoversAShapeFromItsViews) {
    const MeanFace3d truth = syntheticFace();
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> yaw(-35, 35), pitch(-20, 20), roll(-10, 10), scale(0.6, 2.0),
        shift(-100, 100);
    std::normal_distribution<double> noise(0.0, 0.2);
    std::vector<IbugLandmarks> views;
    for (int i = 0; i < 60; ++i) {
        // In pairs of opposite angles, so that the mean view is frontal.
        const double y = yaw(rng), p = pitch(rng), r = roll(rng), s = scale(rng);
        for (const double sign : {1.0, -1.0}) {
            auto lm = project(truth, rotation(sign * y * kDeg, sign * p * kDeg, sign * r * kDeg), s,
                              {shift(rng), shift(rng)});
            for (Point &q : lm) q += Point{noise(rng), noise(rng)};
            views.push_back(lm);
        }
    }
    auto face = factoriseMeanFace(views);
    ASSERT_TRUE(face.ok()) << face.error().message;
    // The truth in kMeanFace3d's units: eye corners 100 apart, rigid centroid at the origin.
    double cx = 0, cy = 0, cz = 0;
    for (int k : kRigidLandmarks) {
        cx += truth[static_cast<std::size_t>(k)].x;
        cy += truth[static_cast<std::size_t>(k)].y;
        cz += truth[static_cast<std::size_t>(k)].z;
    }
    const double n = kRigidLandmarks.size();
    double ss = 0;
    for (std::size_t i = 0; i < kIbugCount; ++i) {
        const Point3 &t = truth[i], &g = (*face)[i];
        ss += std::pow(g.x - (t.x - cx / n), 2) + std::pow(g.y - (t.y - cy / n), 2) +
              std::pow(g.z - (t.z - cz / n), 2);
    }
    const double rms = std::sqrt(ss / kIbugCount);
    std::printf("factorisation: RMS 3D error %.3f (eye corners 100 apart)\n", rms);
    EXPECT_LT(rms, 1.5);
    EXPECT_LT((*face)[30].z, (*face)[36].z - 30);  // the nose points at the camera
    // Too few views, or views that never turn, give no depth.
    EXPECT_FALSE(factoriseMeanFace({views[0], views[1]}).ok());
    std::vector<IbugLandmarks> still(10, project(truth, rotation(0, 0, 0), 1.0, {0, 0}));
    EXPECT_FALSE(factoriseMeanFace(still).ok());
}

namespace {
// Views of `face` whose landmarks slide over the face by tan(yaw) * slide (in the face's own
// plane, as dlib's do on a turned head), then posed: the pose comes from the rigid landmarks,
// which do not slide here.
IbugLandmarks slidView(const MeanFace3d &face, const TurnSlide &slide, double yaw, double pitch,
                       double roll, double scale, Point t) {
    MeanFace3d slid = face;
    for (std::size_t i = 0; i < kIbugCount; ++i) {
        if (std::find(kRigidLandmarks.begin(), kRigidLandmarks.end(), static_cast<int>(i)) !=
            kRigidLandmarks.end()) {
            continue;
        }
        slid[i].x += std::tan(yaw) * slide[i].x;
        slid[i].y += std::tan(yaw) * slide[i].y;
    }
    return project(slid, rotation(yaw, pitch, roll), scale, t);
}

// A mirror-symmetric slide on the non-rigid landmarks: the chin and jaw towards the turn, the
// outer brows likewise, the mouth corners up on one side and down on the other.
TurnSlide syntheticSlide() {
    TurnSlide s{};
    for (int i = 0; i <= 16; ++i) s[static_cast<std::size_t>(i)] = {12.0, (i - 8) * -2.0};
    s[17] = {20, -10};
    s[26] = {20, 10};
    s[48] = {-6, -4};
    s[54] = {-6, 4};
    return s;
}
}  // namespace

// A frontal FP less tan(yaw) times its slide is the face's own, exactly, whatever the turn; with
// no slide given the slide shows as an offset.
TEST(HeadPose3d, TheTurnSlideIsTakenOutOfTheFrontalPoints) {
    const MeanFace3d face = syntheticFace();
    const TurnSlide slide = syntheticSlide();
    IbugLandmarks flat{};
    for (std::size_t i = 0; i < kIbugCount; ++i) flat[i] = {face[i].x, face[i].y};
    const FeaturePoints want = fromIbug68(flat);
    for (const double yaw : {0.0, 15.0, -30.0}) {
        const auto lm = slidView(face, slide, yaw * kDeg, 10 * kDeg, -4 * kDeg, 1.5, {200, 100});
        auto pose = fitHeadPose3d(lm, face);
        ASSERT_TRUE(pose.ok());
        auto frontal = frontalFeaturePoints(fromIbug68(lm), *pose, face, &slide);
        ASSERT_TRUE(frontal.ok());
        for (std::size_t k = 0; k < kFpCount; ++k) {
            EXPECT_NEAR((*frontal)[k].x, want[k].x, 1e-6) << yaw << " fp " << k;
            EXPECT_NEAR((*frontal)[k].y, want[k].y, 1e-6) << yaw << " fp " << k;
        }
        auto unslid = frontalFeaturePoints(fromIbug68(lm), *pose, face);
        ASSERT_TRUE(unslid.ok());
        // The chin (landmark 8) slid by 12 tan(yaw) in x.
        EXPECT_NEAR(unslid->at(2, 1).x - want.at(2, 1).x, 12.0 * std::tan(yaw * kDeg), 1e-6) << yaw;
    }
}

// Learned from clips of slid views, the slide is the one they were made with; an asymmetric
// slide comes out mirror-symmetric (its mean with its mirror image), and clips that never turn
// teach nothing.
TEST(HeadPose3d, TheTurnSlideIsLearnedFromTurningClips) {
    const MeanFace3d face = syntheticFace();
    const TurnSlide truth = syntheticSlide();
    TurnSlide lopsided = truth;
    lopsided[48] = {-10, -4};  // the right mouth corner slides more than the left (-6)
    lopsided[54] = {-2, 4};
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> yaw(-25, 25), pitch(-12, 12), roll(-8, 8);
    std::vector<std::vector<IbugLandmarks>> clips(3);
    for (std::size_t c = 0; c < clips.size(); ++c) {
        for (int i = 0; i < 40; ++i) {
            clips[c].push_back(slidView(face, c == 2 ? lopsided : truth, yaw(rng) * kDeg,
                                        pitch(rng) * kDeg, roll(rng) * kDeg, 1.0 + 0.3 * c,
                                        {50.0 * c, 0}));
        }
    }
    auto learned = learnTurnSlide(clips, face);
    ASSERT_TRUE(learned.ok()) << learned.error().message;
    for (std::size_t i = 0; i < kIbugCount; ++i) {
        if (i == 48 || i == 54) continue;
        EXPECT_NEAR((*learned)[i].x, truth[i].x, 1e-6) << i;
        EXPECT_NEAR((*learned)[i].y, truth[i].y, 1e-6) << i;
    }
    // Each clip weighs alike: the corners are the mean of -6, -6 and the lopsided clip's
    // symmetric part -6; y as the truth.
    EXPECT_NEAR((*learned)[48].x, -6.0, 1e-6);
    EXPECT_NEAR((*learned)[54].x, -6.0, 1e-6);
    EXPECT_NEAR((*learned)[48].y, -4.0, 1e-6);
    EXPECT_NEAR((*learned)[54].y, 4.0, 1e-6);
    // One clip alone with the lopsided slide: x is the two corners' mean, -6 on both.
    auto alone = learnTurnSlide({clips[2]}, face);
    ASSERT_TRUE(alone.ok());
    EXPECT_NEAR((*alone)[48].x, -6.0, 1e-6);
    EXPECT_NEAR((*alone)[54].x, -6.0, 1e-6);

    std::vector<IbugLandmarks> still(30, project(face, rotation(0, 5 * kDeg, 0), 1.0, {0, 0}));
    EXPECT_FALSE(learnTurnSlide({still}, face).ok());
    // One camera per clip, or none.
    auto mismatched = learnTurnSlide(clips, face, {1000.0});
    ASSERT_FALSE(mismatched.ok());
    EXPECT_EQ(mismatched.error().code, ErrorCode::InvalidArgument);
    EXPECT_FALSE(learnTurnSlide({std::vector<IbugLandmarks>(clips[0].begin(), clips[0].begin() + 10)}, face).ok());
}
