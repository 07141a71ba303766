#pragma once
// Head-pose removal by a 2D similarity (translation, uniform scale, in-plane roll) fitted on the
// stable points 3.7 3.8 3.11 3.12 9.15, which move with the head and not with expression.
// A 2D similarity cannot remove pitch or yaw; those leak into FAPs (see FINDINGS.md).

#include "core/common/point.hpp"
#include "core/common/result.hpp"
#include "core/mpeg4/feature_points.hpp"

namespace ftd::mpeg4 {

// x' = s R(theta) x + t, in image coordinates (theta counter-clockwise in the image's own x-right
// y-down frame, i.e. clockwise as seen on screen).
struct Similarity {
    double scale = 1.0;
    double theta = 0.0;  // radians
    Point translation;

    Point apply(Point p) const;
    FeaturePoints apply(const FeaturePoints &fps) const;
    Similarity inverse() const;
};

// The least-squares similarity that maps `frame`'s stable points onto `neutral`'s (Umeyama,
// no reflection). Fails (Degenerate) when the stable points of either face coincide.
Result<Similarity> fitPose(const FeaturePoints &frame, const FeaturePoints &neutral);

// `frame` mapped into the neutral face's pose: fitPose then apply.
struct PoseRemoved {
    FeaturePoints points;   // the frame's FPs in the neutral pose
    Similarity toNeutral;   // frame -> neutral
    // Head roll as MPEG-4 FAP 50 (head_roll, AU, positive when the head tilts to its own right:
    // the top of the head moves to the image's left).
    double headRollFap = 0.0;
};
Result<PoseRemoved> removePose(const FeaturePoints &frame, const FeaturePoints &neutral);

}  // namespace ftd::mpeg4
