// Geometry on 68-point shapes: alignment, residuals, jumps, yaw, identity signatures.
#include <gtest/gtest.h>

#include <cmath>

#include "core/track/face_shape.hpp"

using namespace ftd;
using track::IbugLandmarks;

namespace {
// 68 distinct, non-collinear points (not a face: the functions here are pure geometry), with the
// eye corners 36 and 45 100 px apart and the nose tip 30 between them.
IbugLandmarks shape() {
    IbugLandmarks l{};
    for (std::size_t i = 0; i < l.size(); ++i) {
        const double k = static_cast<double>(i);
        l[i] = {200 + 60 * std::cos(0.37 * k) + k, 200 + 50 * std::sin(0.91 * k) + 0.5 * k};
    }
    l[36] = {150, 180};
    l[45] = {250, 180};
    l[30] = {200, 230};
    return l;
}

IbugLandmarks transformed(const IbugLandmarks &l, const mpeg4::Similarity &s) {
    IbugLandmarks out{};
    for (std::size_t i = 0; i < l.size(); ++i) out[i] = s.apply(l[i]);
    return out;
}

mpeg4::Similarity similarity(double scale, double theta, Point t) {
    mpeg4::Similarity s;
    s.scale = scale;
    s.theta = theta;
    s.translation = t;
    return s;
}
}  // namespace

TEST(FaceShape, AlignmentRecoversASimilarity) {
    const IbugLandmarks a = shape();
    const auto s = similarity(1.7, 0.3, {12, -40});
    const IbugLandmarks b = transformed(a, s);
    const mpeg4::Similarity fit = track::alignShapes(a, b);
    EXPECT_NEAR(fit.scale, 1.7, 1e-9);
    EXPECT_NEAR(fit.theta, 0.3, 1e-9);
    EXPECT_NEAR(fit.translation.x, 12, 1e-6);
    EXPECT_NEAR(fit.translation.y, -40, 1e-6);
}

TEST(FaceShape, AlignmentOfTooFewPointsIsTheIdentity) {
    const IbugLandmarks a = shape();
    const int one[] = {5};
    const mpeg4::Similarity fit = track::alignShapes(a, a, one, 1);
    EXPECT_EQ(fit.scale, 1.0);
    EXPECT_EQ(fit.theta, 0.0);
}

TEST(FaceShape, ResidualIgnoresPoseAndMeasuresShape) {
    const IbugLandmarks mean = shape();
    // The mean shape moved, scaled and turned is still the mean shape.
    EXPECT_NEAR(track::shapeResidual(transformed(mean, similarity(0.4, -1.0, {3, 4})), mean), 0.0,
                1e-9);
    // One point moved by 68 px: without alignment the residual would be sqrt(68^2 / 68) = 8.25 px
    // = 0.0825 eye distances; the best similarity absorbs a little of it, not much.
    IbugLandmarks bent = mean;
    bent[10].x += 68.0;
    const double r = track::shapeResidual(bent, mean);
    EXPECT_GT(r, 0.07);
    EXPECT_LT(r, 0.0825);
}

TEST(FaceShape, NonRigidChangeExcludesHeadMotion) {
    const IbugLandmarks a = shape();
    EXPECT_NEAR(track::nonRigidChange(a, transformed(a, similarity(1.1, 0.1, {30, 5}))), 0.0, 1e-9);
    IbugLandmarks b = a;
    for (int i = 48; i < 68; ++i) b[static_cast<std::size_t>(i)].y += 10.0;  // a mouth opening
    EXPECT_GT(track::nonRigidChange(a, b), 0.01);
}

TEST(FaceShape, RigidJumpIsInEyeDistances) {
    const IbugLandmarks a = shape();
    const auto j = track::rigidJump(a, transformed(a, similarity(1.0, 0.0, {30, 40})));
    EXPECT_NEAR(j.translation, 0.5, 1e-9);  // 50 px with the eye corners 100 px apart
    EXPECT_NEAR(j.logScale, 0.0, 1e-9);
    const auto k = track::rigidJump(a, transformed(a, similarity(2.0, 0.0, {0, 0})));
    EXPECT_NEAR(k.logScale, std::log(2.0), 1e-9);
}

TEST(FaceShape, YawProxyIsTheNoseTipBetweenTheEyeCorners) {
    IbugLandmarks a = shape();
    EXPECT_NEAR(track::yawProxy(a), 0.0, 1e-12);
    a[30] = {225, 230};  // halfway to the image-right corner
    EXPECT_NEAR(track::yawProxy(a), 0.5, 1e-12);
    // Unchanged by an in-plane tilt of the head.
    EXPECT_NEAR(track::yawProxy(transformed(a, similarity(1.3, 0.4, {7, 9}))), 0.5, 1e-9);
}

TEST(FaceShape, IdentitySignaturesComparePeopleNotPoses) {
    const IbugLandmarks mean = shape();
    IbugLandmarks person = mean;
    for (int i : track::kIdentityLandmarks) person[static_cast<std::size_t>(i)].x *= 1.05;
    const auto s1 = track::identitySignature(person, mean);
    const auto s2 = track::identitySignature(transformed(person, similarity(0.7, 0.2, {50, 0})),
                                             mean);
    EXPECT_NEAR(track::identityDistance(s1, s2), 0.0, 1e-9);
    const auto other = track::identitySignature(mean, mean);
    EXPECT_GT(track::identityDistance(s1, other), 0.01);
    // Expression landmarks (the mouth) do not enter the signature.
    IbugLandmarks smiling = person;
    for (int i = 48; i < 68; ++i) smiling[static_cast<std::size_t>(i)].x += 15.0;
    EXPECT_NEAR(track::identityDistance(track::identitySignature(smiling, mean), s1), 0.0, 1e-9);
}

TEST(FaceShape, MedianSignatureIsPerCoordinate) {
    track::IdentitySignature a, b, c;
    a.points[0] = {1, 10};
    b.points[0] = {3, -5};
    c.points[0] = {2, 7};
    const track::IdentitySignature all[] = {a, b, c};
    const auto m = track::medianSignature(all, 3);
    EXPECT_EQ(m.points[0].x, 2);
    EXPECT_EQ(m.points[0].y, 7);
}
