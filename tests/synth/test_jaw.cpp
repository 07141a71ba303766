// The jaw and the lower lip on a synthetic model and portrait (label "unit"): the chin comes down
// with a wide-open lower lip, which hangs round; the jaw line is carried round as the jaw opens;
// the composite follows the portrait's own jaw; and Btemp has the neck under a chin that sits on
// the model crop's edge.
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/ftd/face_geometry.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/synth/composite_alpha.hpp"
#include "core/synth/synthesizer.hpp"
#include "core/synth/target.hpp"
#include "core/synth/target_warp.hpp"
#include "tests/support/synthetic_portrait.hpp"

using namespace ftd;

namespace {

synth::TargetFace portraitTarget() {
    return test::syntheticPortraitTarget();
}

mpeg4::FapVector oneFap(int id, double value) {
    mpeg4::FapVector f{};
    f[*mpeg4::productFapIndex(id)] = value;
    return f;
}

constexpr std::size_t kJawL = mpeg4::kFpCount + texture::kForeheadCount + 2;
constexpr std::size_t kJawR = mpeg4::kFpCount + texture::kForeheadCount + 5;

// A jaw line for the synthetic portrait: half an ellipse from ear to ear (iBUG 0-16), through the
// jaw-side cheek points' height and a little above the chin FP.
std::vector<Point> ellipseJaw(const std::vector<Point> &c) {
    const Point chin = c[*mpeg4::productIndex({2, 1})];
    const double cx = 0.5 * (c[kJawL].x + c[kJawR].x), cy = 0.5 * (c[kJawL].y + c[kJawR].y);
    const double a = 0.55 * std::abs(c[kJawR].x - c[kJawL].x), b = chin.y - 3 - cy;
    std::vector<Point> jaw;
    for (int k = 0; k < 17; ++k) {
        const double th =
            3.14159265358979 * (k - 2) / 12.0;  // from above the ears' line round under the chin
        jaw.push_back({cx - a * std::cos(th), cy + b * std::sin(th)});
    }
    return jaw;
}

// The chin and the lower lip are on one jaw: the lower lip's middle (8.2) may drop on its own by
// a fifth of its rest distance to the chin (2.1) and to 2.10; beyond that they come down with it,
// and what the FAPs ask of the chin itself, if more, stands.
TEST(TargetWarp, TheChinGoesDownWithAWideOpenLowerLip) {
    const synth::TargetFace t = portraitTarget();
    const synth::TargetWarp warp(t, test::syntheticLinearModel()->triangles, 10);
    const std::size_t lip = *mpeg4::productIndex({8, 2}), chin = *mpeg4::productIndex({2, 1}),
                      above = *mpeg4::productIndex({2, 10});
    const double toChin = t.control[chin].y - t.control[lip].y,
                 toAbove = t.control[above].y - t.control[lip].y;
    ASSERT_GT(toAbove, 0);
    const double mns = t.fapus.mns;
    auto lipDown = [&](double px) {  // raise_b_midlip_o (52) lowering 8.2 by px
        return oneFap(52, -px / mns);
    };
    // Within its own share: nothing else moves.
    std::vector<Point> m = warp.movedControl(lipDown(0.19 * toAbove));
    EXPECT_NEAR(m[lip].y - t.control[lip].y, 0.19 * toAbove, 1e-9);
    EXPECT_DOUBLE_EQ(m[chin].y, t.control[chin].y);
    EXPECT_DOUBLE_EQ(m[above].y, t.control[above].y);
    // A yawn's lip: both come down, each keeping four fifths of its distance below the lip.
    const double d = 0.6 * toChin;
    m = warp.movedControl(lipDown(d));
    EXPECT_NEAR(m[chin].y - m[lip].y, 0.8 * toChin, 1e-9);
    EXPECT_NEAR(m[above].y - m[lip].y, 0.8 * toAbove, 1e-9);
    EXPECT_DOUBLE_EQ(m[chin].x, t.control[chin].x);
    // The jaw-side cheek points follow the chin as it moved.
    const std::size_t side = mpeg4::kFpCount + texture::kForeheadCount + 2;
    EXPECT_NEAR(m[side].y - t.control[side].y, 0.5 * (m[chin].y - t.control[chin].y), 1e-9);
    // The chin's own FAP, where it asks more, is kept.
    mpeg4::FapVector both = lipDown(d);
    both[*mpeg4::productFapIndex(3)] = 2 * d / mns;  // open_jaw: the chin down by 2 d
    m = warp.movedControl(both);
    EXPECT_NEAR(m[chin].y - t.control[chin].y, 2 * d, 1e-9);
}

// A lower lip dropped past talking's range hangs round from its corners: its sides (8.7, 8.8)
// stay within a circle's sag of its middle (8.2), or their own hang at rest if more; eased in
// from 0.1 to 0.2 eye distances of the middle's drop, and a smile (the middle where it was) keeps
// the sides where its FAPs put them.
TEST(TargetWarp, AWideOpenLowerLipHangsRoundNotInAV) {
    const synth::TargetFace t = portraitTarget();
    const synth::TargetWarp warp(t, test::syntheticLinearModel()->triangles, 10);
    const std::size_t mid = *mpeg4::productIndex({8, 2});
    const std::size_t sides[2] = {*mpeg4::productIndex({8, 7}), *mpeg4::productIndex({8, 8})};
    const double ed = t.eyeDistance, mns = t.fapus.mns;
    const double half = 0.5 * std::abs(t.control[*mpeg4::productIndex({8, 3})].x -
                                       t.control[*mpeg4::productIndex({8, 4})].x);
    auto lowered = [&](double middle,
                       double side) {  // px down: 8.2 by `middle`, 8.7 and 8.8 by `side`
        mpeg4::FapVector f{};
        f[*mpeg4::productFapIndex(52)] = -middle / mns;
        f[*mpeg4::productFapIndex(57)] = f[*mpeg4::productFapIndex(58)] = -side / mns;
        return warp.movedControl(f);
    };
    auto highest = [&](const std::vector<Point> &m, std::size_t s) {  // where a side may hang to
        const double x = std::abs(m[s].x - m[mid].x);
        const double sag = half - std::sqrt(half * half - x * x);
        return m[mid].y - std::max(sag, t.control[mid].y - t.control[s].y);
    };
    // A yawn's lip: the sides come down to the circle.
    std::vector<Point> m = lowered(0.3 * ed, 0.05 * ed);
    for (std::size_t s : sides) {
        ASSERT_LT(std::abs(m[s].x - m[mid].x), half);
        EXPECT_NEAR(m[s].y, highest(m, s), 1e-9);
        EXPECT_GT(m[s].y, t.control[s].y + 0.05 * ed + 1);
    }
    // Within talking's range: as the FAPs put them.
    m = lowered(0.09 * ed, 0.02 * ed);
    for (std::size_t s : sides) EXPECT_NEAR(m[s].y, t.control[s].y + 0.02 * ed, 1e-9);
    // Halfway in: half of the way.
    m = lowered(0.15 * ed, 0.02 * ed);
    for (std::size_t s : sides) {
        const double asked = t.control[s].y + 0.02 * ed;
        EXPECT_NEAR(m[s].y, asked + 0.5 * (highest(m, s) - asked), 1e-9);
    }
    // Sides already low enough are left alone.
    m = lowered(0.3 * ed, 0.3 * ed);
    for (std::size_t s : sides) EXPECT_NEAR(m[s].y, t.control[s].y + 0.3 * ed, 1e-9);
    // A smile: the corners and the sides up, the middle where it was.
    mpeg4::FapVector smile{};
    smile[*mpeg4::productFapIndex(59)] = smile[*mpeg4::productFapIndex(60)] = 0.1 * ed / mns;
    smile[*mpeg4::productFapIndex(57)] = smile[*mpeg4::productFapIndex(58)] = 0.06 * ed / mns;
    m = warp.movedControl(smile);
    for (std::size_t s : sides) EXPECT_NEAR(m[s].y, t.control[s].y - 0.06 * ed, 1e-9);
}

// With the portrait's own jaw line the composite follows it: opaque on and a little outside it
// (the chin's cast shadow moves with the chin), clear further out (the neck keeps its pixels),
// whatever its shape, where the rounded-jaw fallback has one shape for every face.
TEST(CompositeAlpha, FollowsThePortraitsOwnJawLine) {
    const synth::TargetFace t = portraitTarget();
    const std::vector<Point> &c = t.control;
    const Point chin = c[*mpeg4::productIndex({2, 1})];
    const double cx = 0.5 * (c[kJawL].x + c[kJawR].x), cy = 0.5 * (c[kJawL].y + c[kJawR].y);
    ASSERT_GT(chin.y - 3 - cy, 10);
    const std::vector<Point> jaw = ellipseJaw(c);
    const double sigma = 4;
    const cv::Mat withJaw = synth::compositeAlpha(c, jaw, t.image.size(), sigma);
    const cv::Mat without = synth::compositeAlpha(c, {}, t.image.size(), sigma);
    int checked = 0;
    for (int k = 5; k <= 11; ++k) {  // the lower jaw, chin included
        const Point p = jaw[static_cast<std::size_t>(k)];
        const Point out = p - Point{cx, cy};
        const Point n = out / norm(out);
        const auto at = [&](const cv::Mat &m, Point q) {
            return static_cast<int>(m.at<uchar>(cvRound(q.y), cvRound(q.x)));
        };
        EXPECT_GE(at(withJaw, p - 2 * sigma * n), 240) << k;
        EXPECT_GE(at(withJaw, p), 200) << k;
        EXPECT_LE(at(withJaw, p + 6 * sigma * n), 5) << k;
        ++checked;
    }
    EXPECT_EQ(checked, 7);
    // This jaw is wider than the fallback's rounded one: low on its side, only the jaw line's
    // hull reaches it.
    const Point side = jaw[5];
    const int w = withJaw.at<uchar>(cvRound(side.y), cvRound(side.x)),
              wo = without.at<uchar>(cvRound(side.y), cvRound(side.x));
    EXPECT_GT(w, wo + 100) << "with the jaw line " << w << ", without " << wo;
}

// As the jaw opens, the jaw line between each jaw-side cheek point and the chin (the portrait's
// own, or the rounded one of a target given by its FPs) is carried along the edge from the one to
// the other, and further down by the jaw's own opening (most halfway): it stays a convex curve and
// every point of it comes down further than the straight edge would take it. Above the jaw
// nothing moves.
TEST(TargetWarp, AnOpeningJawCarriesItsJawLineRound) {
    for (const bool own : {false, true}) {
        synth::TargetFace t = portraitTarget();
        if (own) t.jaw = ellipseJaw(t.control);
        synth::TargetWarp warp(t, test::syntheticLinearModel()->triangles, 10);
        const std::string kind = own ? "own jaw line" : "from FPs";
        const Point origin{double(t.region.x), double(t.region.y)};
        const std::size_t chin = *mpeg4::productIndex({2, 1});
        const Point c0 = t.control[chin];
        // The jaw points: the mesh points below the jaw-side points (the lids' are above).
        const std::vector<Point> &rest = warp.restPoints();
        std::vector<std::size_t> jaw;
        for (std::size_t i = texture::kControlCount; i < rest.size(); ++i) {
            if (rest[i].y + origin.y > t.control[kJawL].y) jaw.push_back(i);
        }
        EXPECT_EQ(jaw.size(), own ? 8u : 4u) << kind;  // iBUG 4-12 but the chin, or two a side

        const double d = 0.3 * t.eyeDistance;
        const std::vector<Point> moved = warp.movedControl(oneFap(3, d / t.fapus.mns));  // open_jaw
        ASSERT_NEAR(moved[chin].y - c0.y, d, 1e-9);
        warp.setDestination(moved);
        const std::vector<Point> &dst = warp.destinationPoints();
        for (std::size_t i = 0; i < rest.size(); ++i) {
            const bool jawPoint = std::find(jaw.begin(), jaw.end(), i) != jaw.end();
            if (i == chin || i == kJawL || i == kJawR || jawPoint) continue;
            EXPECT_LT(distance(dst[i], rest[i]), 1e-9) << kind << ", point " << i;
        }
        for (const std::size_t i : jaw) {
            const bool left = rest[i].x + origin.x < c0.x;
            const std::size_t side = left ? kJawL : kJawR;
            const Point s0 = t.control[side] - origin, e = c0 - origin - s0;
            const double alpha =
                ((rest[i] - s0).x * e.x + (rest[i] - s0).y * e.y) / (e.x * e.x + e.y * e.y);
            const double straight = (0.5 + 0.5 * alpha) * d;  // the side moves half the chin's way
            const double down = dst[i].y - rest[i].y;
            EXPECT_GT(down, straight + 0.05 * alpha * (1 - alpha) * d) << kind << ", point " << i;
            EXPECT_LT(down, d) << kind << ", point " << i;
        }
        // The moved jaw line, from the left jaw-side point through the jaw points to the chin and
        // on to the right one, turns one way only.
        std::vector<Point> line{dst[kJawL]};
        std::vector<std::size_t> byX = jaw;
        std::sort(byX.begin(), byX.end(),
                  [&](std::size_t a, std::size_t b) { return dst[a].x < dst[b].x; });
        for (const std::size_t i : byX) {
            if (dst[i].x < dst[chin].x) line.push_back(dst[i]);
        }
        line.push_back(dst[chin]);
        for (const std::size_t i : byX) {
            if (dst[i].x > dst[chin].x) line.push_back(dst[i]);
        }
        line.push_back(dst[kJawR]);
        for (std::size_t k = 1; k + 1 < line.size(); ++k) {
            const Point a = line[k] - line[k - 1], b = line[k + 1] - line[k];
            EXPECT_LT(a.x * b.y - a.y * b.x, 0)
                << kind << ", vertex " << k << " of the moved jaw line";
        }
    }
}

// The demo model's chin is on its crop's last row. Btemp then reaches beyond the crop, so that a
// dropped chin brings the neck under it down too: under the neutral-geometry crop alone the
// warp sampled outside Btemp there, and the composite cut the neck off in a straight line under
// the moved chin (the portrait's own pixels, unmoved, below it).
TEST(Synthesizer, BtempHasTheNeckUnderAChinOnTheModelCropsEdge) {
    auto model = std::make_shared<texture::FtdModel>(*test::syntheticLinearModel());
    const std::size_t chin = *mpeg4::productIndex({2, 1});
    const double shift = model->layout.size.height - 1 - model->neutralControl[chin].y;
    ASSERT_GT(shift, 0);
    for (Point &p : model->neutralControl) p.y += shift;
    synth::SynthOptions o;
    o.method = synth::Method::Geometry;
    // The portrait's chin casts a shadow on its neck: a dark band just under the chin.
    synth::TargetFace t = portraitTarget();
    const Point c0 = t.control[chin];
    cv::line(t.image, cv::Point(cvRound(c0.x) - 30, cvRound(c0.y) + 4),
             cv::Point(cvRound(c0.x) + 30, cvRound(c0.y) + 4), cv::Scalar(40, 40, 60), 3);
    auto s = synth::Synthesizer::create(model, t, o);
    ASSERT_TRUE(s.ok()) << s.error().message;
    const double es = texture::controlEyeDistance(model->neutralControl);
    EXPECT_GE(s->btemp().rows, (model->neutralControl[chin].y + 0.6 * es) * s->btempScale() - 1);

    const double d = 0.3 * t.eyeDistance;
    cv::Mat frame;
    ASSERT_TRUE(s->render(oneFap(3, d / t.fapus.mns), frame).ok());
    const Point moved = s->lastControl()[chin];
    ASSERT_NEAR(moved.y - c0.y, d, 1e-9);
    // The shadow has come down with the chin: dark just under the moved chin, and gone from
    // where it was (the chin's skin is there now).
    auto grey = [&](double y) {
        const cv::Vec3b p = frame.at<cv::Vec3b>(cvRound(y), cvRound(c0.x));
        return (p[0] + p[1] + p[2]) / 3.0;
    };
    const double skin = grey(moved.y - 0.1 * t.eyeDistance);
    double darkest = 255;
    for (double y = moved.y; y <= moved.y + 0.1 * t.eyeDistance; ++y)
        darkest = std::min(darkest, grey(y));
    EXPECT_LT(darkest, skin - 40) << "under the moved chin, against its skin " << skin;
    EXPECT_GT(grey(c0.y + 4), skin - 20) << "where the shadow was";
}

}  // namespace
