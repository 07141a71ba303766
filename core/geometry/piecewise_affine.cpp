#include "core/geometry/piecewise_affine.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <opencv2/imgproc.hpp>

namespace ftd::geometry {

double signedArea2(const Point &a, const Point &b, const Point &c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

std::optional<Point> carryThroughMesh(Point p, const std::vector<Point> &from, const std::vector<Point> &to,
                                      const std::vector<Triangle> &triangles) {
    for (const Triangle &t : triangles) {
        const Point &a = from[static_cast<std::size_t>(t[0])], &b = from[static_cast<std::size_t>(t[1])], &c = from[static_cast<std::size_t>(t[2])];
        const double area = signedArea2(a, b, c);
        if (std::abs(area) < 1e-9) continue;
        const double u = signedArea2(p, b, c) / area, v = signedArea2(a, p, c) / area, w = 1 - u - v;
        if (u < -1e-9 || v < -1e-9 || w < -1e-9) continue;
        return u * to[static_cast<std::size_t>(t[0])] + v * to[static_cast<std::size_t>(t[1])] + w * to[static_cast<std::size_t>(t[2])];
    }
    return std::nullopt;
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
    rasterise();
}

void PiecewiseAffineWarp::rebuild(const std::vector<Point> &dstPoints) {
    dst_ = dstPoints;
    rasterise();
}

PiecewiseAffineWarp::Barycentric::Barycentric(const Point &a, const Point &b, const Point &c)
    : ax(a.x), ay(a.y) {
    const double det = signedArea2(a, b, c);
    ok = std::abs(det) >= 1e-12;
    const double inv = ok ? 1.0 / det : 0.0;
    const Point v0 = b - a, v1 = c - a;
    bx = v1.y * inv, by = -v1.x * inv;
    cx = -v0.y * inv, cy = v0.x * inv;
}

void PiecewiseAffineWarp::rasterise() {
    spans_.clear();
    bary_.clear();
    bary_.reserve(tris_.size());
    if (coverage_.size() != size_) coverage_.create(size_, CV_8UC1);
    coverage_.setTo(cv::Scalar(0));
    constexpr double kEdge = -1e-9;  // pixels on a shared edge belong to one side
    for (std::size_t ti = 0; ti < tris_.size(); ++ti) {
        const Point &a = dst_[tris_[ti][0]], &b = dst_[tris_[ti][1]], &c = dst_[tris_[ti][2]];
        bary_.emplace_back(a, b, c);
        const Barycentric &w = bary_.back();
        if (!w.ok) continue;
        const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x, b.x, c.x}))));
        const int x1 = std::min(size_.width - 1, static_cast<int>(std::ceil(std::max({a.x, b.x, c.x}))));
        const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y, b.y, c.y}))));
        const int y1 = std::min(size_.height - 1, static_cast<int>(std::ceil(std::max({a.y, b.y, c.y}))));
        if (x0 > x1 || y0 > y1) continue;
        for (int y = y0; y <= y1; ++y) {
            const double dy = y - w.ay;
            auto inside = [&](int x) {
                const double dx = x - w.ax;
                const double wb = w.bx * dx + w.by * dy, wc = w.cx * dx + w.cy * dy;
                return wb >= kEdge && wc >= kEdge && 1.0 - wb - wc >= kEdge;
            };
            // Along a row each weight is affine in x, so the pixels inside form one run. Its
            // ends are bracketed analytically, then settled by the per-pixel test itself.
            const double dx0 = x0 - w.ax;
            const double hb = w.bx * dx0 + w.by * dy, hc = w.cx * dx0 + w.cy * dy;
            double lo = 0, hi = x1 - x0;  // in offsets from x0
            auto clip = [&](double h, double g) {  // keeps the offsets t where h + g t >= kEdge
                if (g > 0) lo = std::max(lo, (kEdge - h) / g);
                else if (g < 0) hi = std::min(hi, (kEdge - h) / g);
                else if (h < kEdge) hi = -1;
            };
            clip(hb, w.bx);
            clip(hc, w.cx);
            clip(1.0 - hb - hc, -w.bx - w.cx);
            if (!(lo <= hi + 2)) continue;
            int xs = std::max(x0, x0 + static_cast<int>(std::floor(lo)) - 1);
            int xe = std::min(x1, x0 + static_cast<int>(std::ceil(hi)) + 1);
            while (xs <= xe && !inside(xs)) ++xs;
            while (xe >= xs && !inside(xe)) --xe;
            if (xs > xe) continue;
            spans_.push_back(Span{y, xs, xe, static_cast<int>(ti)});
            std::fill(coverage_.ptr<uchar>(y) + xs, coverage_.ptr<uchar>(y) + xe + 1, uchar{255});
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
    // Per triangle, the affine map from destination pixel to source, from the barycentric
    // weights: src = A + (B - A) wb + (C - A) wc = k0 + kx x + ky y.
    struct Affine {
        double x0, xx, xy, y0, yx, yy;
    };
    std::vector<Affine> aff(tris_.size());
    for (std::size_t i = 0; i < tris_.size(); ++i) {
        const Barycentric &w = bary_[i];
        if (!w.ok) continue;
        const Point &A = srcPoints[tris_[i][0]], &B = srcPoints[tris_[i][1]], &C = srcPoints[tris_[i][2]];
        const Point u = B - A, v = C - A;
        Affine &f = aff[i];
        f.xx = u.x * w.bx + v.x * w.cx;
        f.xy = u.x * w.by + v.x * w.cy;
        f.x0 = A.x - f.xx * w.ax - f.xy * w.ay;
        f.yx = u.y * w.bx + v.y * w.cx;
        f.yy = u.y * w.by + v.y * w.cy;
        f.y0 = A.y - f.yx * w.ax - f.yy * w.ay;
    }
    for (const Span &s : spans_) {
        const Affine &f = aff[static_cast<std::size_t>(s.triangle)];
        float *mx = mapX.ptr<float>(s.y), *my = mapY.ptr<float>(s.y);
        const double bx = f.x0 + f.xy * s.y, by = f.y0 + f.yy * s.y;
        for (int x = s.x0; x <= s.x1; ++x) {
            mx[x] = static_cast<float>(bx + f.xx * x);
            my[x] = static_cast<float>(by + f.yx * x);
        }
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
