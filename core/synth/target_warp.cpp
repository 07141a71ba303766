#include "core/synth/target_warp.hpp"

#include <algorithm>
#include <cmath>

#include "core/ftd/face_geometry.hpp"

namespace ftd::synth {

namespace {

// Per control point: whether some FAP moves it (directly, or as it carries it along below).
std::vector<bool> movingPoints() {
    std::vector<bool> m(texture::kControlCount, false);
    for (const auto &g : mpeg4::kProductFapGeometry) m[g.fpIndex] = true;
    m[*mpeg4::productIndex({3, 5})] = m[*mpeg4::productIndex({3, 6})] = true;  // they follow the lids
    m[mpeg4::kFpCount + texture::kForeheadCount + 2] = m[mpeg4::kFpCount + texture::kForeheadCount + 5] = true;  // the jaw
    return m;
}

// The control points FAPs carry along without being their FP. The pupils (3.5, 3.6) sit between
// the lids in the mesh: left where they are, a closing upper lid would cross them and fold its
// triangles, which reads as an eye opening (a blink measured as the opposite, r -0.5 on d14). So
// while an eye is less open than at rest, its pupil keeps its fraction of the way from the upper
// to the lower lid and the eye closes by compressing. The jaw-side cheek points follow half of the
// chin's movement, so the lower face turns down about the ear instead of the chin alone dropping
// into a V.
constexpr double kJawSideShare = 0.5;

void followLids(std::vector<Point> &out, const mpeg4::FeaturePoints &neutral, mpeg4::FeaturePointId upper,
                mpeg4::FeaturePointId lower, mpeg4::FeaturePointId pupil) {
    const std::size_t iu = *mpeg4::productIndex(upper), il = *mpeg4::productIndex(lower), ic = *mpeg4::productIndex(pupil);
    const double u0 = neutral[iu].y, l0 = neutral[il].y, c0 = neutral[ic].y;
    const double u = out[iu].y, l = out[il].y;
    if (!(l0 - u0 > 0)) return;
    if (l - u < l0 - u0) {
        const double f = std::clamp((c0 - u0) / (l0 - u0), 0.0, 1.0);
        out[ic].y = u + f * std::max(0.0, l - u);
    } else {
        out[ic].y = std::clamp(c0, std::min(u, l), std::max(u, l));
    }
}

std::vector<Point> shifted(const std::vector<Point> &p, cv::Point by) {
    std::vector<Point> out;
    out.reserve(p.size());
    for (const Point &q : p) out.push_back({q.x - by.x, q.y - by.y});
    return out;
}

}  // namespace

TargetWarp::TargetWarp(const TargetFace &target, std::vector<geometry::Triangle> triangles, double border)
    : region_(target.region),
      fps_(target.fps),
      fapus_(target.fapus),
      neutral_(shifted(target.control, target.region.tl())),
      base_(neutral_, std::move(triangles), target.region.size()),
      frame_(neutral_, {}, target.region.size()),
      turn_(target.fps, target.control) {
    const int b = static_cast<int>(std::ceil(border));
    inner_ = cv::Rect(b, b, std::max(1, region_.width - 2 * b), std::max(1, region_.height - 2 * b));
    movingPoint_ = movingPoints();
    const std::vector<bool> &moving = movingPoint_;
    const auto &tris = base_.triangles();
    for (std::size_t i = 0; i < tris.size(); ++i) {
        bool m = false;
        for (int v : tris[i]) m = m || (static_cast<std::size_t>(v) < moving.size() && moving[static_cast<std::size_t>(v)]);
        if (m) {
            moving_.push_back(static_cast<int>(i));
            movingTris_.push_back(tris[i]);
        }
    }
    frame_ = geometry::PiecewiseAffineWarp(neutral_, movingTris_, region_.size());
}

std::vector<Point> TargetWarp::movedControl(const mpeg4::FapVector &faps) const {
    const mpeg4::FeaturePoints moved = mpeg4::applyFaps(fps_, fapus_, faps);
    std::vector<Point> out = neutral_;
    const double x0 = region_.x + inner_.x, y0 = region_.y + inner_.y;
    const double x1 = x0 + inner_.width - 1, y1 = y0 + inner_.height - 1;
    for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) {
        const Point n = fps_[i];
        Point p = moved[i];
        // Held inside the region's interior, but never pulled from where the neutral FP is.
        p.x = std::clamp(p.x, std::min(x0, n.x), std::max(x1, n.x));
        p.y = std::clamp(p.y, std::min(y0, n.y), std::max(y1, n.y));
        out[i] = p;
    }
    followLids(out, fps_, {3, 1}, {3, 3}, {3, 5});
    followLids(out, fps_, {3, 2}, {3, 4}, {3, 6});
    for (std::size_t i = mpeg4::kFpCount; i < out.size(); ++i) out[i] = {out[i].x + region_.x, out[i].y + region_.y};
    const std::size_t chin = *mpeg4::productIndex({2, 1});
    const Point jaw = kJawSideShare * (out[chin] - fps_[chin]);
    for (std::size_t j : {mpeg4::kFpCount + texture::kForeheadCount + 2, mpeg4::kFpCount + texture::kForeheadCount + 5}) {
        out[j] += jaw;
    }
    return out;
}

namespace {

// Whether every triangle of `turned` keeps the orientation it has in `before`: a flipped
// triangle is a fold in the picture. A triangle may get thin: the side of the nose the face
// turns away from does, as a real one hides behind the tip. Slivers at rest are left out (the
// lips of a closed mouth, whose height is a few hundredths of their width): their flip shows
// nothing (the mouth is drawn over them when it opens).
bool keepsItsTriangles(const std::vector<Point> &before, const std::vector<Point> &turned,
                       const std::vector<geometry::Triangle> &triangles) {
    constexpr double kSliver = 0.05;  // twice the area over the longest edge squared
    auto area2 = [](const std::vector<Point> &p, const geometry::Triangle &t) {
        const Point a = p[static_cast<std::size_t>(t[0])], b = p[static_cast<std::size_t>(t[1])];
        const Point c = p[static_cast<std::size_t>(t[2])];
        return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    };
    for (const geometry::Triangle &t : triangles) {
        const double a0 = area2(before, t), a1 = area2(turned, t);
        double edge2 = 0;
        for (int k = 0; k < 3; ++k) {
            const Point d = before[static_cast<std::size_t>(t[k])] - before[static_cast<std::size_t>(t[(k + 1) % 3])];
            edge2 = std::max(edge2, d.x * d.x + d.y * d.y);
        }
        if (!(std::abs(a0) > kSliver * edge2)) continue;  // a sliver already
        if (!(a1 / a0 > 0)) return false;
    }
    return true;
}

}  // namespace

std::vector<Point> TargetWarp::movedControl(const mpeg4::FapVector &faps, const HeadPose &head) const {
    std::vector<Point> out = movedControl(faps);
    turnScale_ = 1;
    if (head.still()) return out;
    std::vector<Point> turned = turn_.turned(out, head);
    const auto &tris = base_.triangles();
    if (keepsItsTriangles(out, turned, tris)) return turned;
    // The largest share of the yaw and pitch that folds nothing, to 1/1024.
    double lo = 0, hi = 1;
    for (int i = 0; i < 10; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (keepsItsTriangles(out, turn_.turned(out, {head.roll, mid * head.yaw, mid * head.pitch}), tris)) lo = mid;
        else hi = mid;
    }
    turnScale_ = lo;
    return turn_.turned(out, {head.roll, lo * head.yaw, lo * head.pitch});
}

void TargetWarp::setDestination(const std::vector<Point> &control) {
    const std::vector<Point> dst = shifted(control, region_.tl());
    moved_ = fullWarp_ = false;
    for (std::size_t i = 0; i < dst.size(); ++i) {
        if (dst[i] == neutral_[i]) continue;
        moved_ = true;
        if (i >= movingPoint_.size() || !movingPoint_[i]) fullWarp_ = true;
    }
    if (fullWarp_) {
        if (!full_) full_.emplace(dst, base_.triangles(), region_.size());
        else full_->rebuild(dst);
    } else if (moved_) {
        frame_.rebuild(dst);
    }
}

CachedMaps TargetWarp::cache(std::vector<Point> source) const {
    CachedMaps c;
    c.source = std::move(source);
    base_.maps(c.source, c.x, c.y);
    return c;
}

void TargetWarp::maps(const CachedMaps &cached, cv::Mat &mapX, cv::Mat &mapY) const {
    if (fullWarp_) return full_->maps(cached.source, mapX, mapY);
    cached.x.copyTo(mapX);
    cached.y.copyTo(mapY);
    if (moved_) frame_.mapsInto(cached.source, mapX, mapY);
}

void TargetWarp::maps(const std::vector<Point> &source, cv::Mat &mapX, cv::Mat &mapY) const {
    if (fullWarp_) return full_->maps(source, mapX, mapY);
    base_.maps(source, mapX, mapY);
    if (moved_) frame_.mapsInto(source, mapX, mapY);
}

void compositeRegion(const cv::Mat &warped, const cv::Mat &base, cv::Mat &out) {
    for (int y = 0; y < base.rows; ++y) {
        const uchar *w = warped.ptr<uchar>(y), *b = base.ptr<uchar>(y);
        uchar *o = out.ptr<uchar>(y);
        for (int x = 0; x < base.cols; ++x) {
            const unsigned a = w[4 * x + 3];
            // Most of the region is outside the face (0) or inside it (255).
            if (a == 0) {
                o[3 * x] = b[3 * x], o[3 * x + 1] = b[3 * x + 1], o[3 * x + 2] = b[3 * x + 2];
                continue;
            }
            if (a == 255) {
                o[3 * x] = w[4 * x], o[3 * x + 1] = w[4 * x + 1], o[3 * x + 2] = w[4 * x + 2];
                continue;
            }
            for (int c = 0; c < 3; ++c) {
                // (v + 128 + ((v + 128) >> 8)) >> 8 is v / 255 rounded, exactly, for v <= 65025.
                const unsigned v = b[3 * x + c] * (255 - a) + w[4 * x + c] * a + 128;
                o[3 * x + c] = static_cast<uchar>((v + (v >> 8)) >> 8);
            }
        }
    }
}

}  // namespace ftd::synth
