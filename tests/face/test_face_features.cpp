// The follow meter's features on hand-made landmarks, where each number can be checked by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "core/face/face_features.hpp"
#include "core/mpeg4/ibug68.hpp"

using namespace ftd;
using face::Feature;

namespace {

double at(const face::FeatureVector &f, Feature k) { return f[static_cast<std::size_t>(k)]; }

// A level face: the eye centres 100 px apart at y = 100 (the corner line at y = 100 too), lids
// 10 px apart, brows 30 px above, the mouth 40 px wide at y = 180 with inner lips `open` apart,
// the chin at y = 240.
mpeg4::IbugLandmarks levelFace(double open = 0, double eyeL = 10, double eyeR = 10) {
    mpeg4::IbugLandmarks l{};
    auto eye = [&](int first, double cx, double lid) {
        l[first] = {cx - 15, 100};      // outer or inner corner
        l[first + 3] = {cx + 15, 100};
        l[first + 1] = {cx - 5, 100 - lid / 2};
        l[first + 2] = {cx + 5, 100 - lid / 2};
        l[first + 4] = {cx + 5, 100 + lid / 2};
        l[first + 5] = {cx - 5, 100 + lid / 2};
    };
    eye(36, 150, eyeR);  // the face's right eye, image left
    eye(42, 250, eyeL);
    for (int i = 0; i < 5; ++i) l[static_cast<std::size_t>(17 + i)] = {120.0 + 15 * i, 70};
    for (int i = 0; i < 5; ++i) l[static_cast<std::size_t>(22 + i)] = {220.0 + 15 * i, 70};
    l[8] = {200, 240};
    l[33] = {200, 150};
    l[48] = {180, 180};
    l[54] = {220, 180};
    l[57] = {200, 190};
    for (int i : {61, 62, 63}) l[static_cast<std::size_t>(i)] = {195.0 + 5 * (i - 61), 180 - open / 2};
    for (int i : {65, 66, 67}) l[static_cast<std::size_t>(i)] = {205.0 - 5 * (i - 65), 180 + open / 2};
    return l;
}

}  // namespace

TEST(FaceFeatures, LengthsAreInEyeDistancesOfTheFace) {
    const auto f = face::measureFeatures(levelFace(20, 12, 8));
    ASSERT_TRUE(f);
    EXPECT_NEAR(at(*f, Feature::EyeLeft), 0.12, 1e-12);
    EXPECT_NEAR(at(*f, Feature::EyeRight), 0.08, 1e-12);
    EXPECT_NEAR(at(*f, Feature::EyeBoth), 0.10, 1e-12);
    EXPECT_NEAR(at(*f, Feature::BrowInner), 0.30, 1e-12);
    EXPECT_NEAR(at(*f, Feature::BrowLeft), 0.30, 1e-12);
    EXPECT_NEAR(at(*f, Feature::MouthOpen), 0.20, 1e-12);
    EXPECT_NEAR(at(*f, Feature::MouthWidth), 0.40, 1e-12);
    EXPECT_NEAR(at(*f, Feature::MouthCorners), -0.80, 1e-12);
    EXPECT_NEAR(at(*f, Feature::JawDrop), 1.40, 1e-12);
    EXPECT_NEAR(at(*f, Feature::HeadRoll), 0.0, 1e-12);
}

// A face turned in the image plane and scaled reads the same, but for its roll.
TEST(FaceFeatures, RollAndScaleDoNotChangeTheExpression) {
    const auto base = face::measureFeatures(levelFace(14, 9, 11));
    mpeg4::IbugLandmarks turned = levelFace(14, 9, 11);
    const double a = 20.0 * 3.14159265358979323846 / 180, k = 1.7;
    for (Point &p : turned) p = {k * (std::cos(a) * p.x - std::sin(a) * p.y) + 31, k * (std::sin(a) * p.x + std::cos(a) * p.y) - 4};
    const auto f = face::measureFeatures(turned);
    ASSERT_TRUE(base && f);
    for (std::size_t i = 0; i + 1 < face::kFeatureCount; ++i) EXPECT_NEAR((*f)[i], (*base)[i], 1e-9) << face::featureName(i);
    EXPECT_NEAR(at(*f, Feature::HeadRoll), 20.0, 1e-9);
}

// Read off the face's 32 FPs (what a synthesiser asks of an avatar), the features are the
// landmarks' exactly where the FPs are those landmarks or their means, and near them elsewhere.
TEST(FaceFeatures, TheFpsGiveTheSameFeatures) {
    mpeg4::IbugLandmarks l = levelFace(14, 9, 11);
    // Uneven brows and lips, a tilt: the exact features must not depend on a level, flat face.
    for (int i = 17; i <= 26; ++i) l[static_cast<std::size_t>(i)].y -= 0.7 * (i % 5);
    l[61].y -= 3, l[65].y += 2;
    const double a = 8.0 * 3.14159265358979323846 / 180;
    for (Point &p : l) p = {std::cos(a) * p.x - std::sin(a) * p.y + 5, std::sin(a) * p.x + std::cos(a) * p.y};
    const auto dlib = face::measureFeatures(l), fps = face::featuresOfFps(mpeg4::fromIbug68(l));
    ASSERT_TRUE(dlib && fps);
    for (Feature k : {Feature::EyeLeft, Feature::EyeRight, Feature::EyeBoth, Feature::BrowInner, Feature::BrowOuter,
                      Feature::MouthWidth, Feature::MouthCorners, Feature::JawDrop, Feature::HeadRoll}) {
        EXPECT_NEAR(at(*fps, k), at(*dlib, k), 1e-9) << face::featureName(k);
    }
    // The side brows from 3 of their 5 points, the opening from the lips' middles alone.
    for (Feature k : {Feature::BrowLeft, Feature::BrowRight, Feature::MouthOpen}) {
        EXPECT_NEAR(at(*fps, k), at(*dlib, k), 0.03) << face::featureName(k);
    }
    EXPECT_FALSE(face::featuresOfFps(mpeg4::FeaturePoints{}));
}

TEST(FaceFeatures, ADegenerateFaceIsRefused) {
    mpeg4::IbugLandmarks l{};
    EXPECT_FALSE(face::measureFeatures(l));
}

TEST(FollowStats, RAndGainOfAnExactCopyScaledAndShifted) {
    std::vector<std::optional<face::FeatureVector>> p, a;
    for (int i = 0; i < 50; ++i) {
        face::FeatureVector x{}, y{};
        for (std::size_t k = 0; k < face::kFeatureCount; ++k) {
            x[k] = 0.05 * std::sin(0.3 * i + static_cast<double>(k));
            y[k] = 0.5 * x[k] + 0.2;
        }
        p.emplace_back(x);
        a.emplace_back(i == 7 ? std::nullopt : std::optional<face::FeatureVector>(y));  // a frame without a face
    }
    const auto s = face::followStats(p, a);
    for (std::size_t k = 0; k < face::kFeatureCount; ++k) {
        EXPECT_EQ(s[k].frames, 49);
        EXPECT_NEAR(s[k].r, 1.0, 1e-9);
        EXPECT_NEAR(s[k].gain, 0.5, 1e-9);
    }
    EXPECT_TRUE(s[0].moved);                                                  // sd 0.035 >= 0.01
    EXPECT_FALSE(s[static_cast<std::size_t>(Feature::HeadRoll)].moved);      // 0.035 degrees is still
}

TEST(FollowStats, AnInvertedFollowerHasNegativeR) {
    std::vector<std::optional<face::FeatureVector>> p, a;
    for (int i = 0; i < 20; ++i) {
        face::FeatureVector x{}, y{};
        x[0] = 0.01 * i;
        y[0] = -0.02 * i;
        p.emplace_back(x);
        a.emplace_back(y);
    }
    const auto s = face::followStats(p, a);
    EXPECT_NEAR(s[0].r, -1.0, 1e-9);
    EXPECT_NEAR(s[0].gain, -2.0, 1e-9);
    EXPECT_EQ(s[1].r, 0.0);  // neither side varies
}
