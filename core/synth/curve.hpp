#pragma once
// The facial outlines synthesis draws (inner lips, lids, lash lines) as quadratic curves through
// three landmarks: the two ends and the middle one, sampled into fixed-point points for OpenCV's
// sub-pixel polygon drawing (`shift` fractional bits). Header-only; pure.

#include <vector>

#include <opencv2/core.hpp>

#include "core/common/point.hpp"

namespace ftd::synth {

// The point at t (0 at a, 1 at b) of the quadratic from a to b whose middle (t = 1/2) is m.
inline Point quadraticAt(Point a, Point m, Point b, double t) {
    const Point c = 2.0 * m - 0.5 * (a + b);  // the control point that puts t = 1/2 on m
    return (1 - t) * (1 - t) * a + 2 * t * (1 - t) * c + t * t * b;
}

// Appends n + 1 points from a to b whose middle (t = 1/2) is m, in units of 2^-shift px.
inline void quadraticThrough(Point a, Point m, Point b, int n, int shift, std::vector<cv::Point> &out) {
    const double k = 1 << shift;
    for (int i = 0; i <= n; ++i) {
        const Point p = quadraticAt(a, m, b, static_cast<double>(i) / n);
        out.emplace_back(cvRound(p.x * k), cvRound(p.y * k));
    }
}

}  // namespace ftd::synth
