#include "core/mpeg4/head_pose.hpp"

#include <cmath>

#include "core/mpeg4/fapu.hpp"

namespace ftd::mpeg4 {

Point Similarity::apply(Point p) const {
    const double c = std::cos(theta) * scale;
    const double s = std::sin(theta) * scale;
    return {c * p.x - s * p.y + translation.x, s * p.x + c * p.y + translation.y};
}

FeaturePoints Similarity::apply(const FeaturePoints &fps) const {
    FeaturePoints out;
    for (std::size_t i = 0; i < kFpCount; ++i) out[i] = apply(fps[i]);
    return out;
}

Similarity Similarity::inverse() const {
    Similarity inv;
    inv.scale = 1.0 / scale;
    inv.theta = -theta;
    // x = R^-1 (x' - t) / s
    const Point t = translation;
    const double c = std::cos(-theta) / scale;
    const double s = std::sin(-theta) / scale;
    inv.translation = {-(c * t.x - s * t.y), -(s * t.x + c * t.y)};
    return inv;
}

Result<Similarity> fitPose(const FeaturePoints &frame, const FeaturePoints &neutral) {
    constexpr std::size_t n = kStablePoints.size();
    Point src[n], dst[n];
    Point ms, md;
    for (std::size_t i = 0; i < n; ++i) {
        src[i] = frame.at(kStablePoints[i]);
        dst[i] = neutral.at(kStablePoints[i]);
        ms += src[i];
        md += dst[i];
    }
    ms = ms / static_cast<double>(n);
    md = md / static_cast<double>(n);
    // Closed form for 2D: with centred a (src) and b (dst), the best rotation-scale is the
    // complex ratio sum(conj(a) b) / sum(|a|^2).
    double re = 0, im = 0, aa = 0, bb = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const Point a = src[i] - ms;
        const Point b = dst[i] - md;
        re += a.x * b.x + a.y * b.y;
        im += a.x * b.y - a.y * b.x;
        aa += a.x * a.x + a.y * a.y;
        bb += b.x * b.x + b.y * b.y;
    }
    if (!(aa > 1e-12) || !(bb > 1e-12) || !std::isfinite(re) || !std::isfinite(im)) {
        return makeError(ErrorCode::Degenerate,
                         "head pose: the stable points 3.7 3.8 3.11 3.12 9.15 coincide or are "
                         "not finite");
    }
    Similarity s;
    s.scale = std::hypot(re, im) / aa;
    s.theta = std::atan2(im, re);
    const double c = std::cos(s.theta) * s.scale;
    const double sn = std::sin(s.theta) * s.scale;
    s.translation = {md.x - (c * ms.x - sn * ms.y), md.y - (sn * ms.x + c * ms.y)};
    return s;
}

Result<PoseRemoved> removePose(const FeaturePoints &frame, const FeaturePoints &neutral) {
    auto sim = fitPose(frame, neutral);
    if (!sim) return sim.error();
    PoseRemoved r;
    r.toNeutral = *sim;
    r.points = sim->apply(frame);
    // The frame is rotated by -theta relative to the neutral (image frame). A head tilting to its
    // own right turns the face counter-clockwise on screen, which is a negative angle in the
    // y-down image frame, so the alignment rotates by a positive theta: roll = +theta.
    r.headRollFap = sim->theta / Fapus::kAu;
    return r;
}

}  // namespace ftd::mpeg4
