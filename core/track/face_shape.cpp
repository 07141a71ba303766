#include "core/track/face_shape.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

namespace ftd::track {

namespace {
constexpr std::array<int, 68> kAll = [] {
    std::array<int, 68> a{};
    for (int i = 0; i < 68; ++i) a[static_cast<std::size_t>(i)] = i;
    return a;
}();

const Point &at(const IbugLandmarks &l, int i) { return l[static_cast<std::size_t>(i)]; }

double rmsAfterAlignment(const IbugLandmarks &from, const IbugLandmarks &to) {
    const mpeg4::Similarity s = alignShapes(from, to);
    double e = 0.0;
    for (std::size_t i = 0; i < from.size(); ++i) {
        const Point d = s.apply(from[i]) - to[i];
        e += d.x * d.x + d.y * d.y;
    }
    return std::sqrt(e / static_cast<double>(from.size()));
}
}  // namespace

mpeg4::Similarity alignShapes(const IbugLandmarks &from, const IbugLandmarks &to,
                              const int *indices, std::size_t count) {
    mpeg4::Similarity s;
    if (count < 2) return s;
    Point mf, mt;
    for (std::size_t k = 0; k < count; ++k) {
        mf += at(from, indices[k]);
        mt += at(to, indices[k]);
    }
    mf = mf / static_cast<double>(count);
    mt = mt / static_cast<double>(count);
    // In 2D the best rotation-scale is the complex ratio sum(conj(a) b) / sum(|a|^2) of the
    // centred point sets (as in mpeg4::fitPose).
    double re = 0.0, im = 0.0, aa = 0.0;
    for (std::size_t k = 0; k < count; ++k) {
        const Point a = at(from, indices[k]) - mf;
        const Point b = at(to, indices[k]) - mt;
        re += a.x * b.x + a.y * b.y;
        im += a.x * b.y - a.y * b.x;
        aa += a.x * a.x + a.y * a.y;
    }
    if (!(aa > 1e-12) || !std::isfinite(re) || !std::isfinite(im)) return s;
    s.scale = std::hypot(re, im) / aa;
    s.theta = std::atan2(im, re);
    const double c = std::cos(s.theta) * s.scale, sn = std::sin(s.theta) * s.scale;
    s.translation = {mt.x - (c * mf.x - sn * mf.y), mt.y - (sn * mf.x + c * mf.y)};
    return s;
}

mpeg4::Similarity alignShapes(const IbugLandmarks &from, const IbugLandmarks &to) {
    return alignShapes(from, to, kAll.data(), kAll.size());
}

double eyeCornerDistance(const IbugLandmarks &shape) { return distance(shape[36], shape[45]); }

double shapeResidual(const IbugLandmarks &shape, const IbugLandmarks &mean) {
    const double unit = eyeCornerDistance(mean);
    return unit > 0.0 ? rmsAfterAlignment(shape, mean) / unit : 0.0;
}

double nonRigidChange(const IbugLandmarks &previous, const IbugLandmarks &current) {
    const double unit = eyeCornerDistance(previous);
    return unit > 0.0 ? rmsAfterAlignment(current, previous) / unit : 0.0;
}

RigidJump rigidJump(const IbugLandmarks &previous, const IbugLandmarks &current) {
    Point cp, cc;
    for (std::size_t i = 0; i < previous.size(); ++i) {
        cp += previous[i];
        cc += current[i];
    }
    cp = cp / static_cast<double>(previous.size());
    cc = cc / static_cast<double>(current.size());
    const double unit = eyeCornerDistance(previous);
    RigidJump j;
    if (!(unit > 0.0)) return j;
    j.translation = distance(cp, cc) / unit;
    const mpeg4::Similarity s = alignShapes(current, previous);
    j.logScale = s.scale > 0.0 ? std::abs(std::log(s.scale)) : 0.0;
    return j;
}

double yawProxy(const IbugLandmarks &l) {
    const Point a = l[36], b = l[45], n = l[30];
    const double roll = std::atan2(b.y - a.y, b.x - a.x);
    const double c = std::cos(-roll), s = std::sin(-roll);
    const auto x = [&](Point p) { return c * p.x - s * p.y; };  // x once the eye line is level
    const double span = x(b) - x(a);
    if (!(span > 0.0)) return 1.0;
    return 2.0 * (x(n) - 0.5 * (x(a) + x(b))) / span;
}

IdentitySignature identitySignature(const IbugLandmarks &shape, const IbugLandmarks &mean) {
    const mpeg4::Similarity s =
        alignShapes(shape, mean, kIdentityLandmarks.data(), kIdentityLandmarks.size());
    const double unit = eyeCornerDistance(mean);
    IdentitySignature sig;
    for (std::size_t k = 0; k < kIdentityLandmarks.size(); ++k) {
        const Point p = s.apply(at(shape, kIdentityLandmarks[k])) - at(mean, kIdentityLandmarks[k]);
        sig.points[k] = unit > 0.0 ? p / unit : p;
    }
    return sig;
}

double identityDistance(const IdentitySignature &a, const IdentitySignature &b) {
    double e = 0.0;
    for (std::size_t k = 0; k < a.points.size(); ++k) {
        const Point d = a.points[k] - b.points[k];
        e += d.x * d.x + d.y * d.y;
    }
    return std::sqrt(e / static_cast<double>(a.points.size()));
}

IdentitySignature medianSignature(const IdentitySignature *signatures, std::size_t count) {
    IdentitySignature out;
    if (count == 0) return out;
    std::vector<double> xs(count), ys(count);
    for (std::size_t k = 0; k < out.points.size(); ++k) {
        for (std::size_t i = 0; i < count; ++i) {
            xs[i] = signatures[i].points[k].x;
            ys[i] = signatures[i].points[k].y;
        }
        const auto mid = static_cast<std::ptrdiff_t>(count / 2);
        std::nth_element(xs.begin(), xs.begin() + mid, xs.end());
        std::nth_element(ys.begin(), ys.begin() + mid, ys.end());
        out.points[k] = {xs[static_cast<std::size_t>(mid)], ys[static_cast<std::size_t>(mid)]};
    }
    return out;
}

}  // namespace ftd::track
