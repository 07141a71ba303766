// The avatar's head motion in 3D (core/synth/head_turn.hpp and TargetWarp::movedControl) on the
// synthetic portrait (label "unit": no data, runs under ASan).
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/ftd/face_geometry.hpp"
#include "core/mpeg4/head_pose_3d.hpp"
#include "core/synth/head_turn.hpp"
#include "core/synth/synthesizer.hpp"
#include "core/synth/target.hpp"
#include "core/synth/target_warp.hpp"
#include "tests/support/synthetic_portrait.hpp"

using namespace ftd;
using mpeg4::FapVector;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180;
constexpr std::size_t kFace = mpeg4::kFpCount + texture::kForeheadCount + texture::kCheekCount;

synth::TargetFace portraitTarget() { return test::syntheticPortraitTarget(); }

std::size_t fp(int group, int index) { return *mpeg4::productIndex({group, index}); }

double area2(const std::vector<Point> &p, const geometry::Triangle &t) {
    const Point a = p[static_cast<std::size_t>(t[0])], b = p[static_cast<std::size_t>(t[1])];
    const Point c = p[static_cast<std::size_t>(t[2])];
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

// The smallest share of its area any triangle keeps from `before` to `after` (negative: flipped),
// over the triangles that are not slivers in `before` (twice the area at least 0.05 of the longest
// edge squared, as the warp's fold check counts them; on this face all but the closed lips).
double smallestAreaShare(const std::vector<Point> &before, const std::vector<Point> &after,
                         const std::vector<geometry::Triangle> &triangles) {
    double m = 1e300;
    for (const auto &t : triangles) {
        double edge2 = 0;
        for (int k = 0; k < 3; ++k) {
            const Point d = before[static_cast<std::size_t>(t[k])] - before[static_cast<std::size_t>(t[(k + 1) % 3])];
            edge2 = std::max(edge2, d.x * d.x + d.y * d.y);
        }
        if (std::abs(area2(before, t)) < 0.05 * edge2) continue;
        m = std::min(m, area2(after, t) / area2(before, t));
    }
    return m;
}

}  // namespace

// The signs of FAPs 48-50 (the MPEG-4 table: head_pitch positive down, head_yaw positive to the
// face's own left, head_roll positive to its own right) in the turn's angles.
TEST(HeadTurn, FapSignsFollowTheMpeg4Table) {
    const synth::HeadPose p = synth::HeadPose::fromFaps(1000, 2000, 3000);
    EXPECT_DOUBLE_EQ(p.pitch, 1000 * mpeg4::Fapus::kAu);
    EXPECT_DOUBLE_EQ(p.yaw, -2000 * mpeg4::Fapus::kAu);
    EXPECT_DOUBLE_EQ(p.roll, -3000 * mpeg4::Fapus::kAu);
    // The same as the tracker's 3D pose reports them: a pose's angles back from its FAPs.
    mpeg4::HeadPose3d h;
    h.yaw = 0.1, h.pitch = -0.05, h.roll = 0.02;
    const synth::HeadPose q = synth::HeadPose::fromFaps(h.pitchFap(), h.yawFap(), h.rollFap());
    EXPECT_NEAR(q.yaw, h.yaw, 1e-12);
    EXPECT_NEAR(q.pitch, h.pitch, 1e-12);
    EXPECT_NEAR(q.roll, h.roll, 1e-12);

    // A head turning to its own left (head_yaw > 0) takes the portrait's nose to the image's
    // right (the face's left); nodding down (head_pitch > 0) takes it down.
    const synth::TargetFace t = portraitTarget();
    const synth::HeadTurn turn(t.fps, t.control);
    const std::size_t nose = fp(9, 3);
    const auto left = turn.turned(t.control, synth::HeadPose::fromFaps(0, 10 * kDeg / mpeg4::Fapus::kAu, 0));
    EXPECT_GT(left[nose].x - turn.pivot().x, t.control[nose].x - turn.pivot().x + 5);
    const auto down = turn.turned(t.control, synth::HeadPose::fromFaps(10 * kDeg / mpeg4::Fapus::kAu, 0, 0));
    EXPECT_GT(down[nose].y, t.control[nose].y + 2);
}

// Depth per control point from the mean face at the portrait's scale: an FP's is its mean-face
// FP's; forehead and cheek points get one between the mean face's extremes.
TEST(HeadTurn, DepthsComeFromTheMeanFaceAtThePortraitsScale) {
    const synth::TargetFace t = portraitTarget();
    const synth::HeadTurn turn(t.fps, t.control);
    const auto &z = turn.depth();
    ASSERT_EQ(z.size(), texture::kControlCount);
    // The nose tip (landmark 30) against the outer eye corners (36, 45), in px: the mean face's
    // depth difference times the portrait's px per mean-face unit (outer corners 100 apart; the
    // scale is fitted on the stable FPs, and this portrait's proportions are not quite the mean
    // face's, so within 10%).
    const double pxPerUnit = distance(t.fps.at(3, 7), t.fps.at(3, 8)) / 100.0;
    const auto &m = mpeg4::kMeanFace3d;
    EXPECT_NEAR(z[fp(3, 7)] - z[fp(9, 3)], (m[45].z - m[30].z) * pxPerUnit, 0.1 * (m[45].z - m[30].z) * pxPerUnit);
    EXPECT_NEAR(z[fp(3, 7)], z[fp(3, 8)], 0.05 * pxPerUnit * 100);  // a symmetric portrait
    double lo = 1e300, hi = -1e300;
    for (const auto &p : m) lo = std::min(lo, p.z), hi = std::max(hi, p.z);
    for (std::size_t i = mpeg4::kFpCount; i < kFace; ++i) {
        EXPECT_GE(z[i], lo * pxPerUnit - 1e-9) << i;
        EXPECT_LE(z[i], hi * pxPerUnit + 1e-9) << i;
    }
    // The temples (first cheek point each side) lie behind the outer eye corners.
    const std::size_t cheeks = mpeg4::kFpCount + texture::kForeheadCount;
    EXPECT_GT(z[cheeks], z[fp(3, 8)]);
    EXPECT_GT(z[cheeks + 3], z[fp(3, 7)]);
    // The pivot's depth is the rim's (forehead and cheek points'), and the anchors have it.
    double rim = 0;
    for (std::size_t i = mpeg4::kFpCount; i < kFace; ++i) rim += z[i];
    EXPECT_NEAR(turn.pivot().z, rim / (kFace - mpeg4::kFpCount), 1e-9);
    for (std::size_t i = kFace; i < z.size(); ++i) EXPECT_EQ(z[i], turn.pivot().z);
    EXPECT_EQ(turn.pitchDepth(), z[fp(2, 1)]);  // a nod keeps the chin on the neck
}

// A pure yaw of theta: x - px becomes (x - px) cos theta + (z - pz) sin theta, y stays; a pure
// pitch: y - py becomes (y - py) cos phi - (z - pz') sin phi, x stays (pz' the chin's depth). Zero angles change nothing
// and the far anchors never move.
// With the portrait's landmarks, the depths are those of the mean face posed as its head is: a
// three-quarter face's far eye corner is deeper than its near one by the corners' spread times
// sin(yaw), where the frontal depths (and a frontal portrait's) have them level.
TEST(HeadTurn, AThreeQuarterPortraitsFarSideIsDeeper) {
    auto landmarksAt = [](double yaw) {
        mpeg4::HeadPose3d pose;  // Ry(yaw), 3 px per mean-face unit, centred at (320, 300)
        pose.rotation[0][0] = std::cos(yaw), pose.rotation[0][2] = std::sin(yaw);
        pose.rotation[2][0] = -std::sin(yaw), pose.rotation[2][2] = std::cos(yaw);
        pose.scale = 3;
        pose.translation = {320, 300};
        mpeg4::IbugLandmarks lm{};
        for (std::size_t i = 0; i < mpeg4::kIbugCount; ++i) lm[i] = pose.project(mpeg4::kMeanFace3d[i]);
        return lm;
    };
    const auto &m = mpeg4::kMeanFace3d;
    for (const double yaw : {0.0, 25 * kDeg}) {
        const mpeg4::IbugLandmarks lm = landmarksAt(yaw);
        const mpeg4::FeaturePoints fps = mpeg4::fromIbug68(lm);
        const std::vector<Point> control = texture::neutralControlPoints(fps);
        const synth::HeadTurn posed(fps, control, &lm), frontal(fps, control);
        // FP 3.7 is landmark 45, 3.8 landmark 36: depth = 3 (-sin(yaw) x + cos(yaw) z).
        const double expected = 3 * (-std::sin(yaw) * (m[45].x - m[36].x) + std::cos(yaw) * (m[45].z - m[36].z));
        EXPECT_NEAR(posed.depth()[fp(3, 7)] - posed.depth()[fp(3, 8)], expected, 0.02 * 3 * 100) << yaw;
        EXPECT_NEAR(frontal.depth()[fp(3, 7)] - frontal.depth()[fp(3, 8)], 0, 0.05 * 3 * 100) << yaw;
        if (yaw > 0) {
            EXPECT_GT(std::abs(expected), 0.3 * 3 * 100);  // the case tells them apart
            EXPECT_NEAR(posed.ownYaw(), yaw, 1e-6);
        }
        // A nod turns the head about its own ear-to-ear axis, along which the eye corners lie:
        // both move down alike (about the camera's x axis the deeper one would move more, a tilt).
        const auto nod = posed.turned(control, synth::HeadPose{0, 0, 8 * kDeg});
        const double down7 = nod[fp(3, 7)].y - control[fp(3, 7)].y, down8 = nod[fp(3, 8)].y - control[fp(3, 8)].y;
        EXPECT_GT(std::abs(down7), 1.0) << yaw;
        EXPECT_NEAR(down7, down8, 0.02 * std::abs(down7)) << yaw;
        // Every face point's depth lies within the posed landmarks' (no wild interpolation).
        double lo = 1e300, hi = -1e300;
        for (const auto &p : m) {
            const double z = 3 * (-std::sin(yaw) * p.x + std::cos(yaw) * p.z);
            lo = std::min(lo, z), hi = std::max(hi, z);
        }
        for (std::size_t i = 0; i < kFace; ++i) {
            EXPECT_GE(posed.depth()[i], lo - 1e-6) << i;
            EXPECT_LE(posed.depth()[i], hi + 1e-6) << i;
        }
    }
}

// A tilted portrait turns about its own axes: the same head tilted by q on the canvas, turned by
// the same pose, is the upright one's turn tilted by q, point for point (about the camera's
// vertical, a shake of the tilted head slid its features along its face's down and moved its chin
// against its eyes). With landmarks (the 3D fit's roll) and without (the eye line's).
TEST(HeadTurn, ATiltedPortraitTurnsAboutItsOwnAxes) {
    const Point centre{320, 300};
    const double q = 12 * kDeg;
    auto tilt = [&](Point p) {
        const Point d = p - centre;
        return Point{centre.x + std::cos(q) * d.x - std::sin(q) * d.y, centre.y + std::sin(q) * d.x + std::cos(q) * d.y};
    };
    for (const double yaw : {0.0, 25 * kDeg}) {
        mpeg4::HeadPose3d pose;  // Ry(yaw), 3 px per mean-face unit, centred at `centre`
        pose.rotation[0][0] = std::cos(yaw), pose.rotation[0][2] = std::sin(yaw);
        pose.rotation[2][0] = -std::sin(yaw), pose.rotation[2][2] = std::cos(yaw);
        pose.scale = 3;
        pose.translation = centre;
        mpeg4::IbugLandmarks upright{}, tilted{};
        for (std::size_t i = 0; i < mpeg4::kIbugCount; ++i) {
            upright[i] = pose.project(mpeg4::kMeanFace3d[i]);
            tilted[i] = tilt(upright[i]);
        }
        const mpeg4::FeaturePoints fpsU = mpeg4::fromIbug68(upright), fpsT = mpeg4::fromIbug68(tilted);
        const std::vector<Point> controlU = texture::neutralControlPoints(fpsU);
        std::vector<Point> controlT;
        for (const Point &p : controlU) controlT.push_back(tilt(p));
        for (const bool withLandmarks : {true, false}) {
            const synth::HeadTurn u = withLandmarks ? synth::HeadTurn(fpsU, controlU, &upright) : synth::HeadTurn(fpsU, controlU);
            const synth::HeadTurn t = withLandmarks ? synth::HeadTurn(fpsT, controlT, &tilted) : synth::HeadTurn(fpsT, controlT);
            EXPECT_NEAR(t.ownRoll() - u.ownRoll(), q, 1e-6) << yaw << " " << withLandmarks;
            EXPECT_NEAR(u.ownRoll(), 0, 1e-6) << yaw << " " << withLandmarks;
            for (const synth::HeadPose &p : {synth::HeadPose{0, 10 * kDeg, 0}, synth::HeadPose{0, 0, 8 * kDeg},
                                             synth::HeadPose{-0.05, -12 * kDeg, 5 * kDeg}}) {
                const auto a = u.turned(controlU, p), b = t.turned(controlT, p);
                double moved = 0;
                for (std::size_t i = 0; i < kFace; ++i) {
                    moved = std::max(moved, distance(a[i], controlU[i]));
                    const Point want = tilt(a[i]);
                    EXPECT_NEAR(b[i].x, want.x, 1e-3) << i << " yaw " << yaw << " " << withLandmarks;
                    EXPECT_NEAR(b[i].y, want.y, 1e-3) << i << " yaw " << yaw << " " << withLandmarks;
                }
                EXPECT_GT(moved, 3.0);  // the pose does move the face
            }
        }
    }
}

TEST(HeadTurn, YawAndPitchMoveEachPointByItsDepth) {
    const synth::TargetFace t = portraitTarget();
    const synth::HeadTurn turn(t.fps, t.control);
    const auto &z = turn.depth();
    const synth::Point3d c = turn.pivot();
    EXPECT_EQ(turn.turned(t.control, {}), t.control);
    for (const double a : {0.2, -0.12}) {
        const auto yawed = turn.turned(t.control, {0, a, 0});
        const auto pitched = turn.turned(t.control, {0, 0, a});
        for (std::size_t i = 0; i < t.control.size(); ++i) {
            const Point p = t.control[i];
            if (i >= kFace) {
                EXPECT_EQ(yawed[i], p) << i;
                EXPECT_EQ(pitched[i], p) << i;
                continue;
            }
            EXPECT_NEAR(yawed[i].x, c.x + (p.x - c.x) * std::cos(a) + (z[i] - c.z) * std::sin(a), 1e-9) << i;
            EXPECT_NEAR(yawed[i].y, p.y, 1e-9) << i;
            EXPECT_NEAR(pitched[i].x, p.x, 1e-9) << i;
            EXPECT_NEAR(pitched[i].y, c.y + (p.y - c.y) * std::cos(a) - (z[i] - turn.pitchDepth()) * std::sin(a), 1e-9) << i;
        }
        // Anchors stay under any pose, roll included.
        const auto all = turn.turned(t.control, {0.1, a, -a});
        for (std::size_t i = kFace; i < t.control.size(); ++i) EXPECT_EQ(all[i], t.control[i]) << i;
    }
    // The roll alone is the in-plane turn about the pivot, whatever the depths.
    const auto rolled = turn.turned(t.control, {0.1, 0, 0});
    for (std::size_t i = 0; i < kFace; ++i) {
        const double dx = t.control[i].x - c.x, dy = t.control[i].y - c.y;
        EXPECT_NEAR(rolled[i].x, c.x + std::cos(0.1) * dx - std::sin(0.1) * dy, 1e-9);
        EXPECT_NEAR(rolled[i].y, c.y + std::sin(0.1) * dx + std::cos(0.1) * dy, 1e-9);
    }
}

// The far side of a turned face narrows and the near side widens: with the nose to the image's
// right, the distance from the right outer eye corner to the nose shrinks and the left's grows.
TEST(HeadTurn, TheFarSideNarrowsAndTheNearSideWidens) {
    const synth::TargetFace t = portraitTarget();
    const synth::HeadTurn turn(t.fps, t.control);
    const auto y = turn.turned(t.control, {0, -15 * kDeg, 0});  // nose to the image's right
    const std::size_t nose = fp(9, 3), right = fp(3, 7), left = fp(3, 8);  // 3.7: image right
    EXPECT_LT(y[right].x - y[nose].x, 0.9 * (t.control[right].x - t.control[nose].x));
    EXPECT_GT(y[nose].x - y[left].x, 1.1 * (t.control[nose].x - t.control[left].x));
}

// The renderer bounds each angle by its option, and the mesh never folds: at the default bounds
// (yaw 15, pitch 10, roll 12 degrees, all at once) the whole turn is applied and every triangle
// keeps its orientation; at the largest bounds allowed (30) none flips either (scaled down or
// not); a turn far past them (called on the warp directly) would flip triangles, and is scaled
// down until none does.
TEST(HeadTurn, BoundsClampAndNoTriangleFlips) {
    const synth::TargetFace t = portraitTarget();
    const auto model = test::syntheticLinearModel();
    const synth::TargetWarp warp(t, model->triangles, 10);
    const std::vector<Point> rest = warp.movedControl(FapVector{});
    for (const double yawBound : {15.0, 30.0}) {
        for (const double pitchBound : {10.0, 30.0}) {
            for (const double sy : {-1.0, 1.0}) {
                for (const double sp : {-1.0, 1.0}) {
                    const synth::HeadPose h{12 * kDeg * sy, sy * yawBound * kDeg, sp * pitchBound * kDeg};
                    const auto moved = warp.movedControl(FapVector{}, h);
                    if (yawBound == 15.0 && pitchBound == 10.0) {
                        EXPECT_EQ(warp.turnScale(), 1.0);
                    }
                    EXPECT_GT(smallestAreaShare(rest, moved, model->triangles), 0.0) << yawBound << " " << pitchBound;
                }
            }
        }
    }
    const synth::HeadPose far{0, 80 * kDeg, 0};
    const auto unguarded = warp.headTurn().turned(rest, far);
    EXPECT_LT(smallestAreaShare(rest, unguarded, model->triangles), 0.0);  // it would fold
    const auto guarded = warp.movedControl(FapVector{}, far);
    EXPECT_LT(warp.turnScale(), 1.0);
    EXPECT_GT(warp.turnScale(), 0.0);
    EXPECT_GT(smallestAreaShare(rest, guarded, model->triangles), 0.0);
    EXPECT_EQ(guarded, warp.headTurn().turned(rest, {0, warp.turnScale() * far.yaw, 0}));

    // Synthesizer: the bounds clamp, and are validated.
    synth::SynthOptions o;
    o.maxYawDegrees = 5;
    o.maxPitchDegrees = 3;
    auto s = synth::Synthesizer::create(model, t, o);
    ASSERT_TRUE(s.ok()) << s.error().message;
    cv::Mat frame;
    ASSERT_TRUE(s->render(FapVector{}, frame, nullptr, synth::HeadPose{0, 0.5, -0.5}).ok());
    EXPECT_EQ(s->lastControl(), warp.movedControl(FapVector{}, {0, 5 * kDeg, -3 * kDeg}));
    ASSERT_TRUE(s->render(FapVector{}, frame, nullptr, synth::HeadPose{0, 0.02, 0.01}).ok());
    EXPECT_EQ(s->lastControl(), warp.movedControl(FapVector{}, {0, 0.02, 0.01}));
    EXPECT_FALSE(s->render(FapVector{}, frame, nullptr, synth::HeadPose{0, std::nan(""), 0}).ok());
    for (const auto &[yaw, pitch] : {std::pair{31.0, 10.0}, std::pair{15.0, -1.0}}) {
        synth::SynthOptions bad;
        bad.maxYawDegrees = yaw;
        bad.maxPitchDegrees = pitch;
        auto r = synth::Synthesizer::create(model, t, bad);
        ASSERT_FALSE(r.ok());
        EXPECT_NE(r.error().message.find(yaw > 30 ? "yaw" : "pitch"), std::string::npos) << r.error().message;
    }
}

// A zero pose renders the very pixels of no pose; a turned one changes the region and nothing
// outside it (background, shoulders).
TEST(HeadTurn, AZeroPoseIsNoTurnAndOnlyTheRegionChanges) {
    const synth::TargetFace t = portraitTarget();
    const auto model = test::syntheticLinearModel();
    auto s = synth::Synthesizer::create(model, t);
    ASSERT_TRUE(s.ok());
    cv::Mat a, b;
    ASSERT_TRUE(s->render(FapVector{}, a, nullptr).ok());
    ASSERT_TRUE(s->render(FapVector{}, b, nullptr, synth::HeadPose{}).ok());
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
    cv::Mat turned;
    ASSERT_TRUE(s->render(FapVector{}, turned, nullptr, synth::HeadPose{0, 10 * kDeg, 5 * kDeg}).ok());
    EXPECT_GT(cv::norm(a, turned, cv::NORM_INF), 20.0);  // the face moved
    // Outside the region nothing changed (background, shoulders).
    cv::Mat outside = cv::Mat::ones(a.size(), CV_8U);
    outside(t.region).setTo(0);
    cv::Mat d;
    cv::absdiff(a, turned, d);
    cv::cvtColor(d, d, cv::COLOR_BGR2GRAY);
    EXPECT_EQ(cv::countNonZero(d & outside), 0);
}

// The rest pose is the median of the window: a visitor seen pitched by the camera is shown
// level, a turn that comes and goes is shown whole, and a new visitor starts afresh.
TEST(HeadRest, TurnsAreShownFromTheMedianPose) {
    synth::HeadRest rest(5);
    const synth::HeadPose first = rest.relative({0.01, 0.02, -0.12});
    EXPECT_EQ(first.roll, 0.0);
    EXPECT_EQ(first.yaw, 0.0);
    EXPECT_EQ(first.pitch, 0.0);
    rest.relative({0.01, 0.02, -0.12});
    rest.relative({0.01, 0.02, -0.12});
    const synth::HeadPose turn = rest.relative({0.01, 0.22, -0.12});  // window: 3 at rest, 1 turned
    EXPECT_NEAR(turn.yaw, 0.2, 1e-12);
    EXPECT_NEAR(turn.pitch, 0.0, 1e-12);
    EXPECT_NEAR(turn.roll, 0.0, 1e-12);
    // Even counts take the mean of the two middle values: {0, 0.02 x3, 0.22} has 5, then the
    // oldest is replaced (window 5).
    rest.relative({0.01, 0.22, -0.12});
    rest.relative({0.01, 0.22, -0.12});  // window: 0.02 x2, 0.22 x3: the rest moves to the turn
    EXPECT_NEAR(rest.relative({0.01, 0.22, -0.12}).yaw, 0.0, 1e-12);
    EXPECT_EQ(rest.size(), 5u);
    rest.reset();
    EXPECT_EQ(rest.size(), 0u);
    EXPECT_EQ(rest.relative({0.3, -0.3, 0.3}).yaw, 0.0);
    synth::HeadRest two(4);
    two.relative({0, 0.0, 0});
    EXPECT_NEAR(two.relative({0, 0.1, 0}).yaw, 0.05, 1e-12);  // median of {0, 0.1}: 0.05
}

// The daemon's easing when the face leaves: roll, yaw and pitch alike, 95% of the way within
// the ease time, in any number of steps.
TEST(HeadRest, AnUndrivenHeadEasesToTheFrontAndUpright) {
    const synth::HeadPose shown{0.1, -0.2, 0.15};
    const synth::HeadPose once = synth::easedToRest(shown, 0.5, 0.5);
    EXPECT_NEAR(once.roll, 0.1 * std::exp(-3.0), 1e-12);
    EXPECT_NEAR(once.yaw, -0.2 * std::exp(-3.0), 1e-12);
    EXPECT_NEAR(once.pitch, 0.15 * std::exp(-3.0), 1e-12);
    synth::HeadPose stepped = shown;
    for (int i = 0; i < 25; ++i) stepped = synth::easedToRest(stepped, 0.02, 0.5);  // 25 frames at 50/s
    EXPECT_NEAR(stepped.yaw, once.yaw, 1e-12);
    EXPECT_NEAR(stepped.pitch, once.pitch, 1e-12);
    const synth::HeadPose same = synth::easedToRest(shown, 0.0, 0.5);
    EXPECT_EQ(same.yaw, shown.yaw);
    EXPECT_LT(std::abs(synth::easedToRest(shown, 0.01, 0.0).yaw), 1e-12);  // no ease time: at once
}
