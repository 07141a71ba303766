#include "core/geometry/piecewise_affine.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <opencv2/imgproc.hpp>

namespace ftd::geometry {

double signedArea2(const Point &a, const Point &b, const Point &c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

Result<std::vector<Triangle>> delaunay(const std::vector<Point> &points) {
    if (points.size() < 3) {
        return makeError(ErrorCode::Degenerate, "triangulation needs at least three points");
    }
    double minX = points[0].x, maxX = minX, minY = points[0].y, maxY = minY;
    for (const Point &p : points) {
        if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
            return makeError(ErrorCode::Degenerate, "triangulation: a point is not finite");
        }
        minX = std::min(minX, p.x);
        maxX = std::max(maxX, p.x);
        minY = std::min(minY, p.y);
        maxY = std::max(maxY, p.y);
    }
    const double pad = 1.0 + 0.1 * std::max(maxX - minX, maxY - minY);
    cv::Subdiv2D subdiv(cv::Rect(static_cast<int>(std::floor(minX - pad)),
                                 static_cast<int>(std::floor(minY - pad)),
                                 static_cast<int>(std::ceil(maxX - minX + 2 * pad)) + 1,
                                 static_cast<int>(std::ceil(maxY - minY + 2 * pad)) + 1));
    std::map<int, int> vertexToIndex;  // Subdiv2D vertex id -> our index
    for (std::size_t i = 0; i < points.size(); ++i) {
        const int v = subdiv.insert(
            cv::Point2f(static_cast<float>(points[i].x), static_cast<float>(points[i].y)));
        vertexToIndex.emplace(v, static_cast<int>(i));  // duplicates keep the first index
    }
    std::vector<cv::Vec6f> tl;
    subdiv.getTriangleList(tl);
    std::vector<Triangle> out;
    for (const cv::Vec6f &t : tl) {
        Triangle tri{};
        bool ok = true;
        for (int k = 0; k < 3 && ok; ++k) {
            int edge = 0, vertex = 0;
            const cv::Point2f p(t[2 * k], t[2 * k + 1]);
            const int loc = subdiv.locate(p, edge, vertex);
            ok = loc == cv::Subdiv2D::PTLOC_VERTEX && vertexToIndex.count(vertex);
            if (ok) tri[static_cast<std::size_t>(k)] = vertexToIndex[vertex];
        }
        if (!ok) continue;  // a triangle touching Subdiv2D's outer virtual vertices
        const double a = signedArea2(points[tri[0]], points[tri[1]], points[tri[2]]);
        if (std::abs(a) < 1e-9) continue;
        if (a < 0) std::swap(tri[1], tri[2]);
        out.push_back(tri);
    }
    if (out.empty()) return makeError(ErrorCode::Degenerate, "triangulation: points are collinear");
    return out;
}

std::vector<int> flippedTriangles(const std::vector<Triangle> &triangles,
                                  const std::vector<Point> &reference,
                                  const std::vector<Point> &moved, double minAreaFraction) {
    std::vector<int> out;
    for (std::size_t i = 0; i < triangles.size(); ++i) {
        const Triangle &t = triangles[i];
        const double a0 = signedArea2(reference[t[0]], reference[t[1]], reference[t[2]]);
        const double a1 = signedArea2(moved[t[0]], moved[t[1]], moved[t[2]]);
        if (a0 * a1 <= 0 || std::abs(a1) < minAreaFraction * std::abs(a0)) {
            out.push_back(static_cast<int>(i));
        }
    }
    return out;
}

PiecewiseAffineWarp::PiecewiseAffineWarp(std::vector<Point> dstPoints,
                                         std::vector<Triangle> triangles, cv::Size size)
    : dst_(std::move(dstPoints)), tris_(std::move(triangles)), size_(size) {
    cv::Mat owner(size_, CV_32SC1, cv::Scalar(-1));
    // The covered rows and columns, so that the sample pass below skips the empty margin (a warp
    // over a few moving triangles in a large region is built every frame).
    int minX = size_.width, maxX = -1, minY = size_.height, maxY = -1;
    for (std::size_t ti = 0; ti < tris_.size(); ++ti) {
        const Point &a = dst_[tris_[ti][0]], &b = dst_[tris_[ti][1]], &c = dst_[tris_[ti][2]];
        const double det = signedArea2(a, b, c);
        if (std::abs(det) < 1e-12) continue;
        const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x, b.x, c.x}))));
        const int x1 = std::min(size_.width - 1, static_cast<int>(std::ceil(std::max({a.x, b.x, c.x}))));
        const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y, b.y, c.y}))));
        const int y1 = std::min(size_.height - 1, static_cast<int>(std::ceil(std::max({a.y, b.y, c.y}))));
        if (x0 > x1 || y0 > y1) continue;
        // Each barycentric weight is affine in x along a row: w = gx x + h(y). Its span where
        // w >= kEdge bounds the pixels to test; the test itself is the exact one, so the pixels
        // taken are the same as testing the whole bounding box.
        constexpr double kEdge = -1e-9;  // pixels on a shared edge belong to one side
        const double g0 = (b.y - c.y) / det, g1 = (c.y - a.y) / det;
        for (int y = y0; y <= y1; ++y) {
            const Point left{static_cast<double>(x0), static_cast<double>(y)};
            const double h0 = signedArea2(left, b, c) / det, h1 = signedArea2(a, left, c) / det;
            double lo = 0, hi = x1 - x0;  // in offsets from x0
            auto clip = [&](double w, double g) {  // keeps the offsets t where w + g t >= kEdge
                if (g > 0) lo = std::max(lo, (kEdge - w) / g);
                else if (g < 0) hi = std::min(hi, (kEdge - w) / g);
                else if (w < kEdge) hi = -1;
            };
            clip(h0, g0);
            clip(h1, g1);
            clip(1.0 - h0 - h1, -g0 - g1);
            if (!(lo <= hi + 2)) continue;
            const int xs = std::max(x0, x0 + static_cast<int>(std::floor(lo)) - 1);
            const int xe = std::min(x1, x0 + static_cast<int>(std::ceil(hi)) + 1);
            int *row = owner.ptr<int>(y);
            for (int x = xs; x <= xe; ++x) {
                const Point p{static_cast<double>(x), static_cast<double>(y)};
                const double w0 = signedArea2(p, b, c) / det;
                const double w1 = signedArea2(a, p, c) / det;
                const double w2 = 1.0 - w0 - w1;
                if (w0 >= kEdge && w1 >= kEdge && w2 >= kEdge) {
                    row[x] = static_cast<int>(ti);
                    minX = std::min(minX, x);
                    maxX = std::max(maxX, x);
                    minY = std::min(minY, y);
                    maxY = std::max(maxY, y);
                }
            }
        }
    }
    coverage_ = cv::Mat(size_, CV_8UC1, cv::Scalar(0));
    if (maxX < 0) return;
    samples_.reserve(static_cast<std::size_t>((maxX - minX + 1) * (maxY - minY + 1)));
    for (int y = minY; y <= maxY; ++y) {
        const int *row = owner.ptr<int>(y);
        uchar *cov = coverage_.ptr<uchar>(y);
        for (int x = minX; x <= maxX; ++x) {
            const int ti = row[x];
            if (ti < 0) continue;
            const Point &a = dst_[tris_[ti][0]], &b = dst_[tris_[ti][1]], &c = dst_[tris_[ti][2]];
            const Point p{static_cast<double>(x), static_cast<double>(y)};
            const double det = signedArea2(a, b, c);
            const double w0 = signedArea2(p, b, c) / det;
            const double w1 = signedArea2(a, p, c) / det;
            samples_.push_back(Sample{y * size_.width + x, ti, static_cast<float>(w0),
                                      static_cast<float>(w1), static_cast<float>(1 - w0 - w1)});
            cov[x] = 255;
        }
    }
}

void PiecewiseAffineWarp::maps(const std::vector<Point> &srcPoints, cv::Mat &mapX,
                               cv::Mat &mapY) const {
    mapX.create(size_, CV_32FC1);
    mapY.create(size_, CV_32FC1);
    mapX.setTo(-1e6f);  // far outside: remap's constant border gives `outside`
    mapY.setTo(-1e6f);
    mapsInto(srcPoints, mapX, mapY);
}

void PiecewiseAffineWarp::mapsInto(const std::vector<Point> &srcPoints, cv::Mat &mapX,
                                   cv::Mat &mapY) const {
    // Per triangle, the affine map from destination pixel to source: x_src = A (x, y, 1).
    // Evaluating it from the barycentric weights keeps the values those of maps() exactly.
    const int w = size_.width;
    int rowIndex = -1;
    float *mx = nullptr, *my = nullptr;
    for (const Sample &s : samples_) {
        const int y = s.offset / w;
        if (y != rowIndex) {
            rowIndex = y;
            mx = mapX.ptr<float>(y);
            my = mapY.ptr<float>(y);
        }
        const int x = s.offset - y * w;
        const Triangle &t = tris_[static_cast<std::size_t>(s.triangle)];
        const Point &a = srcPoints[t[0]], &b = srcPoints[t[1]], &c = srcPoints[t[2]];
        mx[x] = static_cast<float>(s.w0 * a.x + s.w1 * b.x + s.w2 * c.x);
        my[x] = static_cast<float>(s.w0 * a.y + s.w1 * b.y + s.w2 * c.y);
    }
}

cv::Mat PiecewiseAffineWarp::apply(const cv::Mat &src, const std::vector<Point> &srcPoints,
                                   const cv::Scalar &outside) const {
    cv::Mat mapX, mapY, out;
    maps(srcPoints, mapX, mapY);
    // Edge replication for anchors beyond the image, then the uncovered pixels set apart.
    cv::remap(src, out, mapX, mapY, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    out.setTo(outside, coverage_ == 0);
    return out;
}

}  // namespace ftd::geometry
