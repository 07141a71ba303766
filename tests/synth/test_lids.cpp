// The lids in the target's warp (target_warp.hpp): a lid FAP moves its whole lid contour, and
// nothing else bends (label "unit": no data).
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/ftd/face_geometry.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/synth/curve.hpp"
#include "core/synth/eyelids.hpp"
#include "core/synth/skin.hpp"
#include "core/synth/target.hpp"
#include "core/synth/target_warp.hpp"
#include "tests/support/synthetic_portrait.hpp"

using namespace ftd;

namespace {

struct Lid {
    int fap;
    mpeg4::FeaturePointId fp, outer, inner;
    std::size_t firstLandmark;  // its two points in TargetFace::lids
};
// FAPs 19-22: the upper and lower lids of the face's left eye, then of its right eye.
const Lid kLids[4] = {
    {19, {3, 1}, {3, 7}, {3, 11}, 0},
    {21, {3, 3}, {3, 7}, {3, 11}, 2},
    {20, {3, 2}, {3, 8}, {3, 12}, 4},
    {22, {3, 4}, {3, 8}, {3, 12}, 6},
};

// The source point a map shows at a destination point (region coordinates), bilinear.
Point shownAt(const cv::Mat &mx, const cv::Mat &my, Point p) {
    const int x = static_cast<int>(std::floor(p.x)), y = static_cast<int>(std::floor(p.y));
    const double fx = p.x - x, fy = p.y - y;
    auto at = [&](const cv::Mat &m) {
        return (1 - fy) * ((1 - fx) * m.at<float>(y, x) + fx * m.at<float>(y, x + 1)) +
               fy * ((1 - fx) * m.at<float>(y + 1, x) + fx * m.at<float>(y + 1, x + 1));
    };
    return {at(mx), at(my)};
}

// Dlib-like lid landmarks for the synthetic face: a little off the thirds and off the FP's
// height (their mean is not the FP, as dlib's on a real lid is not exactly a parabola's).
std::vector<Point> landmarkLids(const synth::TargetFace &t) {
    std::vector<Point> out;
    for (const Lid &l : kLids) {
        const Point a = t.fps.at(l.outer), b = t.fps.at(l.inner), h = t.fps.at(l.fp) - 0.5 * (a + b);
        out.push_back(a + 0.31 * (b - a) + 1.1 * h);
        out.push_back(a + 0.64 * (b - a) + 0.9 * h);
    }
    return out;
}

// The lid's contour at rest: outer corner, its two lid points, inner corner (image coordinates).
std::vector<Point> contour(const synth::TargetFace &t, const Lid &l) {
    const Point a = t.fps.at(l.outer), b = t.fps.at(l.inner), h = t.fps.at(l.fp) - 0.5 * (a + b);
    if (t.lids.size() == 8) return {a, t.lids[l.firstLandmark], t.lids[l.firstLandmark + 1], b};
    return {a, a + (1.0 / 3) * (b - a) + h, a + (2.0 / 3) * (b - a) + h, b};
}

// The synthetic portrait enrolled at twice its size, so that a band of a few percent of the eye
// distance (the lashes, a lid's shading) is several pixels thick.
Result<synth::TargetFace> enrolBigSyntheticPortrait() {
    cv::Mat big;
    cv::resize(test::syntheticPortrait(), big, cv::Size(), 2, 2, cv::INTER_LINEAR);
    mpeg4::FeaturePoints fps = test::syntheticPortraitFps();
    for (auto &p : fps.points()) p = 2.0 * p;
    return synth::enrolTarget(big, fps);
}

}  // namespace

// Each lid FAP, up and down, on a target given by its FPs and on one with its own lid landmarks:
// the lid's two points move with exactly the FP's displacement and no other point of the mesh
// moves (but the pupil of a closing eye); the lid's contour, corner - point - FP - point -
// corner, is made of the mesh's edges, so the warp moves it piecewise linearly, all of it with
// the FAP and the corners not at all; and every pixel outside the moved points' triangles keeps
// its place (the other lids, the other eye, the brows, the mouth). At rest the split mesh is
// exactly the model's.
TEST(LidWarp, ALidFapMovesItsWholeContourAndNothingElse) {
    const auto model = test::syntheticLinearModel();
    for (const bool own : {false, true}) {
        synth::TargetFace t = test::syntheticPortraitTarget();
        if (own) t.lids = landmarkLids(t);
        synth::TargetWarp warp(t, model->triangles, 10);
        const std::string kind = own ? "own lids" : "from FPs";
        // 8 lid points and the jaw's (test_synth.cpp), each split adding two triangles.
        const Point origin{double(t.region.x), double(t.region.y)};
        const std::vector<Point> rest = warp.restPoints();
        ASSERT_GE(rest.size(), texture::kControlCount + 8) << kind;
        EXPECT_EQ(warp.triangles().size(),
                  model->triangles.size() + 2 * (rest.size() - texture::kControlCount))
            << kind;

        // At rest, exactly the unsplit mesh.
        std::vector<Point> region;
        for (const Point &p : t.control) region.push_back(p - origin);
        const geometry::PiecewiseAffineWarp plain(region, model->triangles, t.region.size());
        warp.setDestination(t.control);
        cv::Mat mx, my, px, py;
        warp.maps(t.control, mx, my);
        plain.maps(t.control, px, py);
        double worst = 0;
        for (int y = 0; y < mx.rows; ++y) {
            for (int x = 0; x < mx.cols; ++x) {
                if (!plain.coverage().at<uchar>(y, x)) continue;
                worst = std::max({worst, double(std::abs(mx.at<float>(y, x) - px.at<float>(y, x))),
                                  double(std::abs(my.at<float>(y, x) - py.at<float>(y, x)))});
            }
        }
        EXPECT_LT(worst, 1e-3) << kind;

        auto hasEdge = [&](std::size_t a, std::size_t b) {
            for (const geometry::Triangle &tri : warp.triangles()) {
                int hits = 0;
                for (const int v : tri) hits += (static_cast<std::size_t>(v) == a || static_cast<std::size_t>(v) == b);
                if (hits == 2) return true;
            }
            return false;
        };
        for (const Lid &l : kLids) {
            const std::size_t fp = *mpeg4::productIndex(l.fp), outer = *mpeg4::productIndex(l.outer),
                              inner = *mpeg4::productIndex(l.inner);
            const std::size_t pupil = *mpeg4::productIndex(l.fp.index % 2 ? mpeg4::FeaturePointId{3, 5} : mpeg4::FeaturePointId{3, 6});
            // Its two points: the mesh points nearest to its landmarks (a lower lid's are on an
            // edge of the mesh, within a pixel or two of them).
            const std::vector<Point> c = contour(t, l);
            std::size_t side[2] = {0, 0};
            for (int s = 0; s < 2; ++s) {
                double best = 1e9;
                for (std::size_t i = texture::kControlCount; i < rest.size(); ++i) {
                    const double dd = distance(rest[i] + origin, c[1 + static_cast<std::size_t>(s)]);
                    if (dd < best) best = dd, side[s] = i;
                }
                EXPECT_LT(best, 0.06 * t.eyeDistance) << kind << ", FAP " << l.fap;
            }
            ASSERT_NE(side[0], side[1]);
            // The contour is made of mesh edges.
            EXPECT_TRUE(hasEdge(outer, side[0]) && hasEdge(side[0], fp) && hasEdge(fp, side[1]) && hasEdge(side[1], inner))
                << kind << ", FAP " << l.fap;

            // Opening (the upper lid up, the lower one down) and closing by 0.3 IRISD.
            for (const double v : {-300.0, 300.0}) {
                mpeg4::FapVector f{};
                f[*mpeg4::productFapIndex(l.fap)] = v;
                const std::vector<Point> moved = warp.movedControl(f);
                const Point d = moved[fp] - t.control[fp];
                ASSERT_NEAR(std::abs(d.y), 300 * t.fapus.irisd, 1e-9);
                warp.setDestination(moved);
                const std::string what = kind + ", FAP " + std::to_string(l.fap) + " = " + std::to_string(int(v));
                const std::vector<Point> &dst = warp.destinationPoints();
                ASSERT_EQ(dst.size(), rest.size());
                for (std::size_t i = 0; i < rest.size(); ++i) {
                    const Point m = dst[i] - rest[i];
                    if (i == fp || i == side[0] || i == side[1]) {
                        EXPECT_LT(distance(m, d), 1e-9) << what << ", point " << i;
                    } else if (i == pupil && v > 0) {
                        EXPECT_GT(m.y * d.y, 0) << what;  // a closing eye's pupil moves with its lid
                    } else {
                        EXPECT_LT(norm(m), 1e-9) << what << ", point " << i;
                    }
                }
                // Nothing else bends: the pixels outside the triangles of the moved points.
                warp.maps(t.control, mx, my);
                cv::Mat touched(mx.size(), CV_8UC1, cv::Scalar(0));
                for (const geometry::Triangle &tri : warp.triangles()) {
                    bool moves = false;
                    for (const int v2 : tri) moves = moves || norm(dst[static_cast<std::size_t>(v2)] - rest[static_cast<std::size_t>(v2)]) > 0;
                    if (!moves) continue;
                    std::vector<cv::Point> poly;
                    for (const int v2 : tri) {
                        const Point &q = rest[static_cast<std::size_t>(v2)];
                        poly.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
                    }
                    cv::fillConvexPoly(touched, poly, cv::Scalar(255));
                }
                cv::dilate(touched, touched, cv::Mat::ones(5, 5, CV_8UC1));
                int far = 0;
                double bent = 0;
                for (int y = 0; y < mx.rows; ++y) {
                    for (int x = 0; x < mx.cols; ++x) {
                        if (!plain.coverage().at<uchar>(y, x) || touched.at<uchar>(y, x)) continue;
                        const Point q = Point{double(x), double(y)} + origin;
                        ++far;
                        bent = std::max(bent, distance({mx.at<float>(y, x), my.at<float>(y, x)}, q));
                    }
                }
                EXPECT_GT(far, mx.rows * mx.cols / 2) << what;
                EXPECT_LT(bent, 1e-3) << what;
                // The pixels along the contour show it moved by its share of d (bilinear sampling
                // of the maps across the contour's edges costs a little accuracy).
                const Point pts[5] = {c[0], c[1], t.fps.at(l.fp), c[2], c[3]};
                for (int s = 0; s < 4; ++s) {
                    for (int k = 0; k <= 4; ++k) {
                        const double u = k / 4.0;
                        const Point at = pts[s] + u * (pts[s + 1] - pts[s]);
                        const double share = s == 0 ? u : s == 3 ? 1 - u : 1.0;
                        EXPECT_LT(distance(shownAt(mx, my, at + share * d - origin), at), 0.4) << what << ", segment " << s << " at " << u;
                    }
                }
            }
        }
    }
}

// A closing upper lid slides over an eyeball that stays: between the moved lids the eye at rest
// is shown (not the warp's squeezed one), the lid band the lid came down over keeps what the
// warp put there, and the other eye is not touched; at rest nothing is drawn.
TEST(EyeLids, AClosingLidShowsTheRestingEyeBelowIt) {
    const synth::TargetFace t = test::syntheticPortraitTarget();
    const synth::EyeLids lids = synth::EyeLids::create(t);
    cv::Mat frame(t.image.size(), CV_8UC3, cv::Scalar(0, 0, 0));  // the "warp's" picture: black
    lids.draw(t.fps, frame);
    EXPECT_EQ(cv::countNonZero(frame.reshape(1)), 0);  // at rest: nothing

    mpeg4::FapVector f{};
    f[*mpeg4::productFapIndex(19)] = 150;  // the face's left upper lid down by 0.15 IRISD (no lid drawn yet)
    const mpeg4::FeaturePoints moved = mpeg4::applyFaps(t.fps, t.fapus, f);
    cv::Rect touched;
    lids.draw(moved, frame, &touched);
    const Point o = t.fps.at(3, 7), i = t.fps.at(3, 11), u0 = t.fps.at(3, 1), u = moved.at(3, 1), lo = t.fps.at(3, 3);
    ASSERT_GT(u.y - u0.y, 1.0);
    const double lash = std::max(1.0, 0.018 * t.eyeDistance);
    auto curve = [&](double x, double mid) {  // the parabola through the corners (same height) and mid
        const double s = (x - o.x) / (i.x - o.x);
        return o.y + 4 * s * (1 - s) * (mid - o.y);
    };
    int shown = 0, kept = 0;
    for (int x = static_cast<int>(std::min(o.x, i.x)) + 6; x <= static_cast<int>(std::max(o.x, i.x)) - 6; ++x) {
        for (int y = static_cast<int>(u0.y) - 2; y <= static_cast<int>(lo.y) + 2; ++y) {
            const cv::Vec3b got = frame.at<cv::Vec3b>(y, x), was = t.image.at<cv::Vec3b>(y, x);
            if (y >= curve(x, u.y + lash) + 1 && y <= curve(x, lo.y) - 1) {
                ++shown;
                for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(got[ch], was[ch], 1) << x << "," << y;
            } else if (y >= curve(x, u0.y) + 0.5 && y <= curve(x, u.y + lash) - 2) {
                ++kept;
                EXPECT_EQ(got, cv::Vec3b(0, 0, 0)) << x << "," << y;
            }
        }
    }
    EXPECT_GT(shown, 100);
    EXPECT_GT(kept, 5);
    // The other eye: untouched.
    const Point ro = t.fps.at(3, 8), ri = t.fps.at(3, 12);
    const cv::Rect other(cv::Point(static_cast<int>(std::min(ro.x, ri.x)) - 5, static_cast<int>(ro.y) - 15),
                         cv::Point(static_cast<int>(std::max(ro.x, ri.x)) + 5, static_cast<int>(ro.y) + 15));
    EXPECT_EQ(cv::countNonZero(frame(other).reshape(1)), 0);
    EXPECT_TRUE((touched & other).empty());
}

// An upper lid raised above its rest place: the band it uncovers shows the eye's own colours
// (from the clean part of the eye at rest below it, column by column: below the lash shadow of
// the rest lid), not the lid's edge and lashes drawn again at their old place; the rest of the
// opening is the eye at rest; the other eye is not touched.
TEST(EyeLids, ARaisedLidUncoversTheEyesOwnColours) {
    const synth::TargetFace t = test::syntheticPortraitTarget();
    const synth::EyeLids lids = synth::EyeLids::create(t);
    cv::Mat frame(t.image.size(), CV_8UC3, cv::Scalar(0, 0, 0));
    mpeg4::FapVector f{};
    f[*mpeg4::productFapIndex(19)] = -300;  // the face's left upper lid up by 0.29 IRISD
    const mpeg4::FeaturePoints moved = mpeg4::applyFaps(t.fps, t.fapus, f);
    cv::Rect touched;
    lids.draw(moved, frame, &touched);
    const Point o = t.fps.at(3, 7), i = t.fps.at(3, 11), u0 = t.fps.at(3, 1), u = moved.at(3, 1), lo = t.fps.at(3, 3);
    ASSERT_LT(u.y - u0.y, -2.0);
    const double lash = std::max(1.0, 0.018 * t.eyeDistance);
    auto curve = [&](double x, double mid) {
        const double s = (x - o.x) / (i.x - o.x);
        return o.y + 4 * s * (1 - s) * (mid - o.y);
    };
    auto bright = [](const cv::Vec3b &v) { return v[0] + v[1] + v[2]; };
    int uncovered = 0, shown = 0;
    for (int x = static_cast<int>(std::min(o.x, i.x)) + 8; x <= static_cast<int>(std::max(o.x, i.x)) - 8; ++x) {
        // The column's clean part at rest, and its darkest and brightest there.
        const double cleanTop = curve(x, u0.y) + 1.5 * lash, cleanBottom = curve(x, lo.y);
        int darkest = 3 * 255, brightest = 0;
        for (int y = static_cast<int>(std::floor(cleanTop)); y <= static_cast<int>(std::ceil(cleanBottom)); ++y) {
            darkest = std::min(darkest, bright(t.image.at<cv::Vec3b>(y, x)));
            brightest = std::max(brightest, bright(t.image.at<cv::Vec3b>(y, x)));
        }
        for (int y = static_cast<int>(u.y) - 2; y <= static_cast<int>(lo.y) + 2; ++y) {
            const cv::Vec3b got = frame.at<cv::Vec3b>(y, x);
            if (y >= curve(x, u.y + lash) + 1 && y <= cleanTop - 1) {
                ++uncovered;  // uncovered: within the colours of the column's clean part
                EXPECT_GE(bright(got), darkest - 6) << x << "," << y;
                EXPECT_LE(bright(got), brightest + 6) << x << "," << y;
            } else if (y >= cleanTop + 1 && y <= cleanBottom - 1) {
                ++shown;  // the eye at rest
                const cv::Vec3b was = t.image.at<cv::Vec3b>(y, x);
                for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(got[ch], was[ch], 1) << x << "," << y;
            }
        }
    }
    EXPECT_GT(uncovered, 20);
    EXPECT_GT(shown, 50);
    const Point ro = t.fps.at(3, 8), ri = t.fps.at(3, 12);
    const cv::Rect other(cv::Point(static_cast<int>(std::min(ro.x, ri.x)) - 5, static_cast<int>(ro.y) - 15),
                         cv::Point(static_cast<int>(std::max(ro.x, ri.x)) + 5, static_cast<int>(ro.y) + 15));
    EXPECT_EQ(cv::countNonZero(frame(other).reshape(1)), 0);
    EXPECT_TRUE((touched & other).empty());
}

// A shut lid's lashes lie on it as a band (eyelids.cpp, kLashBand): thickest in the middle, about
// 5% of the eye distance and most of it above the lid's edge, thinning towards the corners. With
// a 1.8%-wide line alone dlib read a shut eye as mostly open.
TEST(EyeLids, AShutLidsLashesAreABandThickestInTheMiddle) {
    const auto enrolled = enrolBigSyntheticPortrait();
    ASSERT_TRUE(enrolled.ok()) << enrolled.error().message;
    const synth::TargetFace &t = *enrolled;
    const synth::EyeLids lids = synth::EyeLids::create(t);
    const cv::Vec3f lash = lids.lashColour(0);
    const double skin = 230, lashGrey = (lash[0] + lash[1] + lash[2]) / 3;
    ASSERT_LT(lashGrey, 0.6 * skin) << "the synthetic portrait's lashes must be dark for this test";
    // The "warp's" picture: even skin.
    cv::Mat frame(t.image.size(), CV_8UC3, cv::Scalar::all(skin));
    mpeg4::FapVector f{};
    f[*mpeg4::productFapIndex(19)] = 1024;  // the face's left upper lid down onto the lower one
    const mpeg4::FeaturePoints shut = mpeg4::applyFaps(t.fps, t.fapus, f);
    ASSERT_GT(lids.closure(shut, 0), 0.95);
    lids.draw(shut, frame);
    cv::Mat grey;
    cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
    // The lid's edge: through the corners and on the lower lid.
    const Point o = shut.at(3, 7), i = shut.at(3, 11), m = shut.at(3, 3);
    const double es = t.eyeDistance, dark = 0.5 * (skin + lashGrey);
    // Dark pixels above and below the lid's edge in the column at a fraction s from the outer
    // corner to the inner (the edge: the parabola through the corners and the lower lid's FP).
    auto column = [&](double s, int &above, int &below) {
        const int x = static_cast<int>(std::lround(o.x + s * (i.x - o.x)));
        const double edge =
            (1 - s) * (1 - s) * o.y + 2 * s * (1 - s) * (2 * m.y - 0.5 * (o.y + i.y)) + s * s * i.y;
        above = below = 0;
        for (int y = static_cast<int>(edge - 0.12 * es); y <= static_cast<int>(edge + 0.12 * es);
             ++y) {
            if (grey.at<uchar>(y, x) >= dark) continue;
            (y < edge ? above : below) += 1;
        }
    };
    int midAbove = 0, midBelow = 0, cornerAbove = 0, cornerBelow = 0;
    column(0.5, midAbove, midBelow);
    column(0.08, cornerAbove, cornerBelow);
    const int mid = midAbove + midBelow, corner = cornerAbove + cornerBelow;
    EXPECT_GE(mid, 0.04 * es) << "eye distance " << es;
    EXPECT_LE(mid, 0.07 * es) << "eye distance " << es;
    EXPECT_GT(midAbove, midBelow);
    EXPECT_LT(corner, 0.75 * mid) << "corner " << corner << ", middle " << mid;
    EXPECT_GE(corner, 1);
}

// Under a deep-set brow the lid's fill comes from the orbit's shadow: a shut eye was a dark
// smudge that dlib read as still half open. Near its lashes the shut lid is no darker than 0.8 of
// its lit skin at rest, in the skin's hue (EyeLids::litLidColour), and it darkens towards the
// crease into the orbit's shadow rather than ending there in an edge.
TEST(EyeLids, AShutLidUnderADeepBrowIsLitNearItsLashesAndShadedToTheCrease) {
    const auto enrolled = enrolBigSyntheticPortrait();
    ASSERT_TRUE(enrolled.ok()) << enrolled.error().message;
    const synth::TargetFace &t = *enrolled;
    const synth::EyeLids lids = synth::EyeLids::create(t);
    const cv::Vec3f lit = lids.litLidColour(0);
    EXPECT_NEAR(synth::luma(lit), synth::luma(lids.lidColour(0)), 1.0);
    // The "warp's" picture: light skin, and the orbit's shadow from the upper lid to the brow.
    cv::Mat frame(t.image.size(), CV_8UC3, cv::Scalar(170, 190, 215));
    const Point u = t.fps.at(3, 1), brow = t.fps.at(4, 3), o = t.fps.at(3, 7), i = t.fps.at(3, 11);
    const std::vector<cv::Point> orbit{{cvRound(o.x), cvRound(o.y)},
                                       {cvRound(o.x), cvRound(brow.y)},
                                       {cvRound(i.x), cvRound(brow.y)},
                                       {cvRound(i.x), cvRound(i.y)},
                                       {cvRound(u.x), cvRound(u.y)}};
    cv::fillPoly(frame, std::vector<std::vector<cv::Point>>{orbit}, cv::Scalar(30, 35, 45));
    mpeg4::FapVector f{};
    f[*mpeg4::productFapIndex(19)] = 1024;  // the face's left upper lid shut
    const mpeg4::FeaturePoints shut = mpeg4::applyFaps(t.fps, t.fapus, f);
    ASSERT_GT(lids.closure(shut, 0), 0.95);
    lids.draw(shut, frame);
    // The mean colour at a share of the way from the lid's edge (on the lower lid) to the crease.
    const Point edge = shut.at(3, 3),
                crease = shut.at(3, 1) + 0.75 * (shut.at(4, 3) - shut.at(3, 1));
    auto at = [&](double share) {
        const Point p = edge + share * (crease - edge);
        return cv::mean(frame(cv::Rect(cvRound(p.x) - 3, cvRound(p.y) - 1, 7, 3)));
    };
    // Half way up it is lifted (the fill alone: 0.42 of the lit lid's luminance), and takes the
    // skin's colour, not a brightened shadow: blue over red as the skin's (the fill's: 0.7-0.8).
    const cv::Scalar mid = at(0.5), upper = at(0.6), high = at(0.9);
    EXPECT_GE(synth::luma(mid), 0.7 * synth::luma(lit)) << mid << " against the lit lid " << lit;
    EXPECT_NEAR(upper[0] / upper[2], lit[0] / lit[2], 0.06)
        << upper << " against the lit lid " << lit;
    // Towards the crease it goes into the orbit's shadow (lit to the crease: 0.8 of the lid's).
    EXPECT_LT(synth::luma(high), 0.6 * synth::luma(mid))
        << high << " near the crease, " << mid << " half way";
}

// A shut lid covers the lid's skin near its corners too: the covered area's top is a
// half-ellipse through the corners and the crease (eyelids.cpp, kCoverFullness). As a parabola
// it thinned to a sliver there, its feather left it half transparent, and the portrait's own
// upper-lid fold, rising steeply from the inner corner, showed through a shut eye as a dark tick.
TEST(EyeLids, AShutLidCoversTheFoldNearItsInnerCorner) {
    const auto enrolled = enrolBigSyntheticPortrait();
    ASSERT_TRUE(enrolled.ok()) << enrolled.error().message;
    const synth::TargetFace &t = *enrolled;
    const synth::EyeLids lids = synth::EyeLids::create(t);
    const double skin = 220;
    cv::Mat frame(t.image.size(), CV_8UC3, cv::Scalar::all(skin));
    mpeg4::FapVector f{};
    f[*mpeg4::productFapIndex(19)] = 1024;  // the face's left upper lid shut
    const mpeg4::FeaturePoints shut = mpeg4::applyFaps(t.fps, t.fapus, f);
    ASSERT_GT(lids.closure(shut, 0), 0.95);
    // The fold: a dark stroke rising from near the inner corner, 0.40 of the crease's height over
    // the corners' chord at 0.1 of the way from the corner and 0.55 at 0.15: over the parabola's
    // top there (0.36, 0.51), well under the half-ellipse's (0.60, 0.71).
    const Point o = shut.at(3, 7), i = shut.at(3, 11), m = 0.5 * (o + i);
    const Point crease = shut.at(3, 1) + 0.75 * (shut.at(4, 3) - shut.at(3, 1));
    const Point up = crease - m;
    const Point a = i + 0.1 * (o - i) + 0.40 * up, b = i + 0.15 * (o - i) + 0.55 * up;
    cv::Mat folded = frame.clone();
    cv::line(folded, cv::Point(cvRound(a.x), cvRound(a.y)), cv::Point(cvRound(b.x), cvRound(b.y)), cv::Scalar::all(60), 2, cv::LINE_AA);
    const cv::Rect near(cv::Point(cvRound(std::min(a.x, b.x)) - 2, cvRound(std::min(a.y, b.y)) - 2),
                        cv::Point(cvRound(std::max(a.x, b.x)) + 3, cvRound(std::max(a.y, b.y)) + 3));
    auto mostApart = [&](const cv::Mat &x, const cv::Mat &y) {
        cv::Mat d, g;
        cv::absdiff(x(near), y(near), d);
        cv::cvtColor(d, g, cv::COLOR_BGR2GRAY);
        double most = 0;
        cv::minMaxLoc(g, nullptr, &most);
        return most;
    };
    ASSERT_GT(mostApart(folded, frame), 100) << "the fold must be drawn";
    // The same lid drawn over the skin with and without the fold: the fill under the cover comes
    // from the even skin around, and of the stroke's 160 grey levels only what the cover's
    // feather lets through is left (here 38; 97 under the parabola).
    lids.draw(shut, frame);
    lids.draw(shut, folded);
    EXPECT_LT(mostApart(folded, frame), 50) << "grey levels of the fold left on the shut lid";
}

// bulgeAt by hand: the ends and the middle are the three points whatever the fullness; at
// fullness 1 it is the quadratic through them; at 0.5 its offset from the chord is a
// half-ellipse's, sqrt(4 t (1 - t)) of the middle's.
TEST(Curve, ABulgeThroughThreePointsIsTheQuadraticAtFullnessOneAndAnEllipseAtAHalf) {
    const Point a{10, 20}, m{32, 4}, b{50, 24};
    for (double p : {0.5, 1.0}) {
        EXPECT_NEAR(distance(synth::bulgeAt(a, m, b, 0, p), a), 0, 1e-12);
        EXPECT_NEAR(distance(synth::bulgeAt(a, m, b, 1, p), b), 0, 1e-12);
        EXPECT_NEAR(distance(synth::bulgeAt(a, m, b, 0.5, p), m), 0, 1e-12);
    }
    for (double t : {0.05, 0.15, 0.3, 0.7, 0.9}) {
        EXPECT_NEAR(distance(synth::bulgeAt(a, m, b, t, 1), synth::quadraticAt(a, m, b, t)), 0, 1e-12) << t;
        const Point chord = a + t * (b - a), off = m - 0.5 * (a + b);
        const Point want = chord + std::sqrt(4 * t * (1 - t)) * off;
        EXPECT_NEAR(distance(synth::bulgeAt(a, m, b, t, 0.5), want), 0, 1e-12) << t;
    }
    // 0.15 of the way from an end: 0.71 of the middle's height, against the parabola's 0.51.
    const Point flat0{0, 0}, top{50, -10}, flat1{100, 0};
    EXPECT_NEAR(-synth::bulgeAt(flat0, top, flat1, 0.15, 0.5).y, 7.14, 0.01);
    EXPECT_NEAR(-synth::bulgeAt(flat0, top, flat1, 0.15, 1.0).y, 5.10, 0.01);
}
