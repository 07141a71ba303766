// The piecewise-affine warp: Delaunay, exactness on vertices and identity, folds, its span
// rasteriser against a brute-force reference, and maps composed from a fixed and a moving part.
#include <gtest/gtest.h>

#include <random>

#include <opencv2/imgproc.hpp>

#include "core/geometry/piecewise_affine.hpp"

using namespace ftd;
using namespace ftd::geometry;
using geometry::PiecewiseAffineWarp;
using geometry::Triangle;

namespace {
std::vector<Point> square() { return {{10, 10}, {50, 10}, {50, 50}, {10, 50}, {30, 30}}; }
}  // namespace

TEST(Delaunay, TrianglesCoverASquareWithItsCentre) {
    auto t = delaunay(square());
    ASSERT_TRUE(t.ok());
    EXPECT_EQ(t->size(), 4u);  // four triangles around the centre
    double area = 0;
    for (const auto &tri : *t) {
        const auto p = square();
        const double a = signedArea2(p[tri[0]], p[tri[1]], p[tri[2]]);
        EXPECT_GT(a, 0);  // all the same orientation
        area += a / 2;
    }
    EXPECT_NEAR(area, 40 * 40, 1e-9);
}

TEST(Delaunay, CollinearOrTooFewPointsAreDegenerate) {
    EXPECT_FALSE(delaunay({{0, 0}, {1, 1}}).ok());
    EXPECT_FALSE(delaunay({{0, 0}, {1, 1}, {2, 2}, {3, 3}}).ok());
}

TEST(PiecewiseAffineWarp, IdentityGivesTheImageBack) {
    cv::Mat img(60, 60, CV_8UC3);
    cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(255));
    const auto pts = square();
    const PiecewiseAffineWarp w(pts, *delaunay(pts), img.size());
    const cv::Mat out = w.apply(img, pts);
    const cv::Mat inside = w.coverage();
    EXPECT_EQ(cv::countNonZero(inside), 41 * 41);  // pixels 10..50 in both axes
    cv::Mat diff;
    cv::absdiff(out, img, diff);
    double maxDiff = 0;
    cv::Mat d1;
    cv::cvtColor(diff, d1, cv::COLOR_BGR2GRAY);
    cv::minMaxLoc(d1, nullptr, &maxDiff, nullptr, nullptr, inside);
    EXPECT_LE(maxDiff, 1.0);
    // Outside the triangles: the fill value.
    EXPECT_EQ(out.at<cv::Vec3b>(5, 5), cv::Vec3b(0, 0, 0));
}

TEST(PiecewiseAffineWarp, VerticesLandExactlyOnTheirSources) {
    const auto dst = square();
    std::vector<Point> src = {{3, 7}, {61.5, 2}, {70, 66}, {1, 40.25}, {33, 21}};
    const PiecewiseAffineWarp w(dst, *delaunay(dst), cv::Size(64, 64));
    cv::Mat mx, my;
    w.maps(src, mx, my);
    for (std::size_t i = 0; i < dst.size(); ++i) {
        const int x = static_cast<int>(dst[i].x), y = static_cast<int>(dst[i].y);
        EXPECT_NEAR(mx.at<float>(y, x), src[i].x, 1e-4) << i;
        EXPECT_NEAR(my.at<float>(y, x), src[i].y, 1e-4) << i;
    }
    // Inside a triangle the map is affine: the midpoint of an edge maps to the midpoint.
    EXPECT_NEAR(mx.at<float>(10, 30), 0.5 * (src[0].x + src[1].x), 1e-4);
    EXPECT_NEAR(my.at<float>(10, 30), 0.5 * (src[0].y + src[1].y), 1e-4);
}

TEST(PiecewiseAffineWarp, ShiftMovesContentByTheShift) {
    cv::Mat img(80, 80, CV_8UC1, cv::Scalar(0));
    cv::rectangle(img, cv::Rect(30, 30, 4, 4), cv::Scalar(255), cv::FILLED);
    const auto dst = square();
    std::vector<Point> src;
    for (const Point &p : dst) src.push_back(p + Point{7, 3});
    const PiecewiseAffineWarp w(dst, *delaunay(dst), cv::Size(60, 60));
    const cv::Mat out = w.apply(img, src);
    EXPECT_EQ(out.at<uchar>(27, 23), 255);  // (30,30) - (7,3)
    EXPECT_EQ(out.at<uchar>(30, 30), 0);
}

TEST(FlippedTriangles, DetectsAFold) {
    const auto ref = square();
    auto tris = *delaunay(ref);
    auto moved = ref;
    EXPECT_TRUE(flippedTriangles(tris, ref, moved).empty());
    moved[4] = {70, 30};  // the centre pushed past the right edge folds the triangles there
    EXPECT_FALSE(flippedTriangles(tris, ref, moved).empty());
}

namespace {

// The rule the warp documents, tested on every pixel of the bounding box: the owner of a pixel
// is the last triangle whose barycentric weights are all >= -1e-9.
cv::Mat bruteOwner(const std::vector<Point> &p, const std::vector<Triangle> &tris, cv::Size size) {
    cv::Mat owner(size, CV_32SC1, cv::Scalar(-1));
    for (std::size_t ti = 0; ti < tris.size(); ++ti) {
        const Point &a = p[tris[ti][0]], &b = p[tris[ti][1]], &c = p[tris[ti][2]];
        const double det = geometry::signedArea2(a, b, c);
        if (std::abs(det) < 1e-12) continue;
        for (int y = 0; y < size.height; ++y) {
            for (int x = 0; x < size.width; ++x) {
                const Point q{double(x), double(y)};
                const double w0 = geometry::signedArea2(q, b, c) / det;
                const double w1 = geometry::signedArea2(a, q, c) / det;
                if (w0 >= -1e-9 && w1 >= -1e-9 && 1 - w0 - w1 >= -1e-9) owner.at<int>(y, x) = int(ti);
            }
        }
    }
    return owner;
}

std::vector<Point> randomPoints(std::mt19937 &rng, int n, double w, double h) {
    std::uniform_real_distribution<double> ux(-0.2 * w, 1.2 * w), uy(-0.2 * h, 1.2 * h);
    std::vector<Point> p;
    for (int i = 0; i < n; ++i) p.push_back({ux(rng), uy(rng)});
    // Some points exactly on pixel centres and grid lines, where edge cases live.
    p.push_back({10, 10});
    p.push_back({30, 10});
    p.push_back({10, 30});
    p.push_back({30, 30});
    return p;
}

}  // namespace

TEST(PiecewiseAffineWarp, SpanRasteriserCoversExactlyTheBruteForcePixels) {
    std::mt19937 rng(7);
    for (int trial = 0; trial < 20; ++trial) {
        const cv::Size size(61 + trial, 47 + 2 * trial);
        auto pts = randomPoints(rng, 25, size.width, size.height);
        auto tris = geometry::delaunay(pts);
        ASSERT_TRUE(tris.ok());
        // Fold a few triangles on purpose: move points randomly so triangles overlap.
        std::vector<Point> moved = pts;
        std::normal_distribution<double> jitter(0, 6);
        for (auto &q : moved) q += Point{jitter(rng), jitter(rng)};
        for (const auto *dst : {&pts, &moved}) {
            const PiecewiseAffineWarp warp(*dst, *tris, size);
            const cv::Mat owner = bruteOwner(*dst, *tris, size);
            const cv::Mat expected = owner >= 0;
            EXPECT_EQ(cv::countNonZero(expected != warp.coverage()), 0) << "trial " << trial;
            // The maps follow the owner's affine map (a source shifted by a constant here).
            std::vector<Point> src;
            for (const Point &q : *dst) src.push_back(q + Point{3.5, -2.25});
            cv::Mat mx, my;
            warp.maps(src, mx, my);
            for (int y = 0; y < size.height; ++y) {
                for (int x = 0; x < size.width; ++x) {
                    if (owner.at<int>(y, x) < 0) {
                        EXPECT_LT(mx.at<float>(y, x), -1e5f);
                        continue;
                    }
                    EXPECT_NEAR(mx.at<float>(y, x), x + 3.5, 1e-3);
                    EXPECT_NEAR(my.at<float>(y, x), y - 2.25, 1e-3);
                }
            }
        }
    }
}

TEST(PiecewiseAffineWarp, MapsIntoWritesOnlyCoveredPixelsOfAView) {
    const std::vector<Point> dst = {{2, 2}, {12, 2}, {2, 12}};
    const PiecewiseAffineWarp warp(dst, {Triangle{0, 1, 2}}, cv::Size(16, 16));
    cv::Mat bigX(40, 40, CV_32FC1, cv::Scalar(7)), bigY(40, 40, CV_32FC1, cv::Scalar(7));
    cv::Mat vx = bigX(cv::Rect(10, 20, 16, 16)), vy = bigY(cv::Rect(10, 20, 16, 16));
    const std::vector<Point> src = {{102, 202}, {112, 202}, {102, 212}};
    warp.mapsInto(src, vx, vy);
    cv::Mat fullX, fullY;
    warp.maps(src, fullX, fullY);
    int written = 0;
    for (int y = 0; y < 40; ++y) {
        for (int x = 0; x < 40; ++x) {
            const bool inView = x >= 10 && x < 26 && y >= 20 && y < 36;
            const bool covered = inView && warp.coverage().at<uchar>(y - 20, x - 10);
            if (covered) {
                ++written;
                EXPECT_EQ(bigX.at<float>(y, x), fullX.at<float>(y - 20, x - 10));
                EXPECT_EQ(bigY.at<float>(y, x), fullY.at<float>(y - 20, x - 10));
            } else {
                EXPECT_EQ(bigX.at<float>(y, x), 7.0f);
                EXPECT_EQ(bigY.at<float>(y, x), 7.0f);
            }
        }
    }
    EXPECT_EQ(written, 66);  // the lattice points of the right triangle with legs of 10 px
}

// A point keeps its barycentric place: the mesh doubled in size and shifted carries it to twice
// its position plus the shift; outside every triangle there is nothing to carry.
TEST(CarryThroughMesh, APointKeepsItsPlaceInItsTriangle) {
    const std::vector<Point> from{{0, 0}, {10, 0}, {0, 10}, {10, 10}};
    std::vector<Point> to;
    for (const Point &p : from) to.push_back(2.0 * p + Point{5, -3});
    const std::vector<Triangle> tris{{0, 1, 2}, {1, 3, 2}};
    for (const Point p : {Point{2, 3}, Point{7, 8}, Point{10, 10}, Point{5, 5}}) {
        const auto q = carryThroughMesh(p, from, to, tris);
        ASSERT_TRUE(q.has_value()) << p.x << "," << p.y;
        EXPECT_NEAR(q->x, 2 * p.x + 5, 1e-9);
        EXPECT_NEAR(q->y, 2 * p.y - 3, 1e-9);
    }
    EXPECT_FALSE(carryThroughMesh({11, 5}, from, to, tris).has_value());
    EXPECT_FALSE(carryThroughMesh({-0.5, 2}, from, to, tris).has_value());
}
