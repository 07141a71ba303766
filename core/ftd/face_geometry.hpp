#pragma once
// The face geometry the FTD model works in: the warp's control points (the 32 FPs plus points
// rigid with the head), the model crop, its fixed triangulation and the face mask.
//
// Why extra points: the 32 FPs stop at the brows and have no cheek outline, so a warp over them
// alone has no forehead (no frown wrinkles; FINDINGS.md pitfall 2) and folds the chin when the
// jaw drops (pitfall 3). Forehead rows at 0.55 and 0.9 of the eye-to-nose distance above the
// brows, cheek points and far anchors (1.5x the face's half-width, 1.8x its lower extent) are
// placed in a head-aligned frame built from the stable points only, so they follow pose and
// never expression.
//
// All values here are plain data; thread-safe to read.

#include <vector>

#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "core/geometry/piecewise_affine.hpp"
#include "core/mpeg4/feature_points.hpp"
#include "core/mpeg4/head_pose.hpp"

namespace ftd::texture {

// Indices of the extra points after the 32 FPs in a control-point vector.
constexpr std::size_t kForeheadCount = 10;
constexpr std::size_t kCheekCount = 6;
constexpr std::size_t kAnchorCount = 8;
constexpr std::size_t kControlCount = mpeg4::kFpCount + kForeheadCount + kCheekCount + kAnchorCount;

// The head-rigid points of a face, built from its own FPs: the 32 FPs first, then forehead,
// cheek and anchor points (in that order). Use on a neutral face.
std::vector<Point> neutralControlPoints(const mpeg4::FeaturePoints &neutral);
// The distance between the pupils (3.5, 3.6) of control points (neutralControlPoints order).
double controlEyeDistance(const std::vector<Point> &control);

// The control points of an expressive frame of the same person: its own 32 FPs, and the rigid
// points of `neutralControl` carried by the head pose (frame's stable points onto neutral's).
Result<std::vector<Point>> frameControlPoints(const mpeg4::FeaturePoints &frame,
                                              const mpeg4::FeaturePoints &neutral,
                                              const std::vector<Point> &neutralControl);

// The model crop: where a neutral face sits in the fixed-size image the model lives in.
struct CropLayout {
    cv::Size size{200, 240};     // the paper's crop
    double eyeCentreX = 0.50;    // mid-point of the pupils, as fractions of the crop size
    double eyeCentreY = 0.42;
    double eyeSpacing = 0.33;    // ES as a fraction of the crop width
};

// The similarity that places `neutral` in the crop: eyes level, centred, scaled.
mpeg4::Similarity cropTransform(const mpeg4::FeaturePoints &neutral, const CropLayout &layout);

// The face mask in crop coordinates, CV_32FC1 in [0,1]: the hull of the face's control points
// (FPs, forehead, cheeks), minus the eyes and the mouth interior where a ratio means nothing
// (eyeballs, teeth), with edges feathered by a Gaussian of `featherSigma` px.
cv::Mat faceMask(const std::vector<Point> &cropControl, cv::Size size, double featherSigma);

// Regions of the crop for the evaluation, CV_8UC1 0/255, inside the face hull.
cv::Mat browRegion(const std::vector<Point> &cropControl, cv::Size size);   // brows and forehead
cv::Mat cheekRegion(const std::vector<Point> &cropControl, cv::Size size);  // cheeks, nasolabial

}  // namespace ftd::texture
