#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/geometry/piecewise_affine.hpp"

using namespace ftd;
using namespace ftd::geometry;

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
