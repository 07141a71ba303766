#pragma once
// The facial outlines synthesis draws (inner lips, lids, lash lines) as quadratic curves through
// three landmarks: the two ends and the middle one, sampled into fixed-point points for OpenCV's
// sub-pixel polygon drawing (`shift` fractional bits). Header-only; pure.

#include <cmath>
#include <vector>

#include <opencv2/core.hpp>

#include "core/common/point.hpp"

namespace ftd::synth {

// The point at t (0 at a, 1 at b) of the quadratic from a to b whose middle (t = 1/2) is m.
inline Point quadraticAt(Point a, Point m, Point b, double t) {
    const Point c = 2.0 * m - 0.5 * (a + b);  // the control point that puts t = 1/2 on m
    return (1 - t) * (1 - t) * a + 2 * t * (1 - t) * c + t * t * b;
}

// Appends curve(t) at t = 0, 1/n, ..., 1, in units of 2^-shift px.
template <typename Curve>
inline void sampleCurve(const Curve &curve, int n, int shift, std::vector<cv::Point> &out) {
    const double k = 1 << shift;
    for (int i = 0; i <= n; ++i) {
        const Point p = curve(static_cast<double>(i) / n);
        out.emplace_back(cvRound(p.x * k), cvRound(p.y * k));
    }
}

// Appends n + 1 points from a to b whose middle (t = 1/2) is m, in units of 2^-shift px.
inline void quadraticThrough(Point a, Point m, Point b, int n, int shift, std::vector<cv::Point> &out) {
    sampleCurve([&](double t) { return quadraticAt(a, m, b, t); }, n, shift, out);
}

// The curve from a to b whose offset from the chord ab is (4 t (1 - t))^fullness times m's
// offset from the chord's middle: fullness 1 is the quadratic through a, m and b; under 1 the
// curve leaves its ends more steeply and keeps more of its height towards them (0.5 at t = 0.15
// keeps 0.71 of the middle's height, the quadratic 0.51).
inline Point bulgeAt(Point a, Point m, Point b, double t, double fullness) {
    const double w = 4 * t * (1 - t);
    return a + t * (b - a) + (w > 0 ? std::pow(w, fullness) : 0.0) * (m - 0.5 * (a + b));
}

// Appends n + 1 points of bulgeAt from a to b, in units of 2^-shift px.
inline void bulgeThrough(Point a, Point m, Point b, double fullness, int n, int shift, std::vector<cv::Point> &out) {
    sampleCurve([&](double t) { return bulgeAt(a, m, b, t, fullness); }, n, shift, out);
}

}  // namespace ftd::synth
