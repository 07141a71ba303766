#pragma once
// The composite's alpha: where the warped face covers the portrait, in the geometry of Btemp (the
// portrait in the model's neutral shape), so it moves with the face when warped.
//
// The face hull (FPs, forehead, cheeks) filled, grown by one feather sigma and feathered, so the
// composite is fully opaque on the hull and fades out beyond it. Below the mouth the hull would
// run straight from the jaw-side cheek points to the chin and cut a V-shaped chin out of the
// portrait when the jaw drops. With the portrait's own jaw line (`jaw`, the same frame as
// `control`) the hull follows it from the jaw-side cheek points down, pushed out by one feather
// sigma so that the shadow the chin casts on the neck moves down with the chin (faded on the
// portrait's own edge instead, the dropped chin had no edge under it, and dlib read its drop
// at 0.70 of before on d18 x s42). Without it (FPs given, no landmarks), a rounded jaw (a
// quadratic from each jaw point to the chin, halfway between the straight edge and the corner
// below the jaw point), which does not fit a long, a wide or a three-quarter face.
//
// Pure; thread-safe.

#include <vector>

#include <opencv2/core.hpp>

#include "core/common/point.hpp"

namespace ftd::synth {

// `control`: kControlCount control points; `jaw`: the portrait's lower jaw line (at least 3
// points, e.g. iBUG 4-12; those above the jaw-side cheek points are not used) in the same frame,
// or empty; `sigma`: the feather in px. Returns CV_8UC1 of `size`, 255 on the
// face, 0 away from it.
cv::Mat compositeAlpha(const std::vector<Point> &control, const std::vector<Point> &jaw, cv::Size size, double sigma);

}  // namespace ftd::synth
